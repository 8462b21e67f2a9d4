"""Learning curves and their figures of merit: steps to a share of the optimum, AUC, final return, over runs.

References
----------
S. Rajendran, *Autonomous abstraction of policies based on policy homomorphism*,
PhD thesis, UT Arlington, 2009: Section 7.1 (learning curves of SMDP Q-learning with options).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import ParameterError
from .evaluation import LEVELS, bootstrap_interval, censored_times, compare_times, kaplan_meier_median

__all__ = ["Curve", "LevelStats", "CurveSummary", "curve_summary", "level_stats", "compare_levels", "summarise_conditions", "never_finishing_return",
           "save_curves", "load_curves"]


def never_finishing_return(step_reward: float, gamma: float) -> float:
    """The discounted return of never reaching the goal: every step's reward, forever (a curve's floor).

    Parameters
    ----------
    step_reward : float
        The reward of every step that does not end the episode (``-0.25`` in the thesis'
        grid worlds, ``0`` in MiniGrid).
    gamma : float
        The discount, in (0, 1).

    Returns
    -------
    float
        ``step_reward / (1 - gamma)``.

    Examples
    --------
    >>> round(never_finishing_return(-0.25, 0.99), 9), never_finishing_return(0.0, 0.99)
    (-25.0, 0.0)
    """
    if not 0 < gamma < 1:
        raise ParameterError(f"gamma: expected a discount in (0, 1) for a curve's floor, got {gamma!r}")
    return float(step_reward) / (1.0 - float(gamma))


@dataclass
class Curve:
    """Greedy expected return after each ``eval_every`` primitive steps.

    ``floor`` is the return of never finishing (every step's cost, forever:
    :func:`never_finishing_return`, ``-0.25 / (1 - γ) = -25`` in the thesis' worlds). Where the optimal return is positive, "90% of optimal" is
    ``0.9 · optimal`` (as the thesis' curves, Chapter 7); where it is not (a long task whose discounted goal reward
    does not outweigh its step costs, as in E6), it is 90% of the way from ``floor`` to
    the optimum. The AUC is always the mean of ``(return − floor) / (optimal − floor)``.

    Parameters
    ----------
    steps : ndarray of float
        Primitive steps at each evaluation.
    returns : ndarray of float
        The greedy policy's expected return there.
    optimal : float
        The optimal return from the same starts.
    floor : float
        The return of never finishing (no default: it is the task's, see
        :func:`never_finishing_return`).

    Examples
    --------
    >>> c = Curve(np.array([1000.0, 2000.0]), np.array([10.0, 95.0]), 100.0, -25.0)
    >>> c.steps_to(0.9), c.level(0.9)
    (2000.0, 90.0)
    """

    steps: np.ndarray
    returns: np.ndarray
    optimal: float
    floor: float

    def level(self, share: float) -> float:
        if self.optimal > 0:
            return share * self.optimal
        return self.floor + share * (self.optimal - self.floor)

    def steps_to(self, share: float) -> float | None:
        """Primitive steps until the greedy return first reaches ``share`` of the optimal one (None: never)."""
        hit = np.flatnonzero(self.returns >= self.level(share))
        return None if not len(hit) else float(self.steps[hit[0]])

    def normalised(self) -> np.ndarray:
        return (self.returns - self.floor) / (self.optimal - self.floor)

    def auc(self) -> float:
        """The area under the normalised curve over the budget, each evaluation standing for the steps since the one before.

        ``Σ_k n_k (t_k − t_{k−1}) / t_last`` with ``t_{−1} = 0``: the mean of the normalised
        returns when evaluations are evenly spaced from ``eval_every``, and not weighted
        towards a finely evaluated start when they are not (an evaluation at step 0 has no
        width). ``nan`` for a curve without evaluations.
        """
        if not len(self.steps) or self.steps[-1] <= 0:
            return float("nan") if not len(self.steps) else float(self.normalised().mean())
        width = np.diff(np.concatenate([[0.0], self.steps]))
        return float((self.normalised() * width).sum() / self.steps[-1])


@dataclass(frozen=True)
class LevelStats:
    """Steps to a level of the optimal return, over runs, with the runs that never got there said.

    A run that does not reach the level is *censored* at its last evaluation (the
    budget): its steps are at least that. ``censored_mean`` counts it there, so it is the
    mean when no run is censored and a lower bound otherwise; ``km_median`` is the
    Kaplan–Meier median (``None``: beyond the budget, half the runs or more censored);
    ``ci`` is the 95% bootstrap interval of ``censored_mean``
    (:func:`~polhom_logic.reuse.evaluation.bootstrap_interval`). ``mean``, ``std`` and
    ``median`` are over the runs that reached the level only, named as such in every table.

    Parameters
    ----------
    mean, std, median : float or None
        Over the runs that reached it (``None`` if none did).
    reached : int
        How many runs reached it.
    runs : int
    budget : float, optional
        Where unreached runs are censored (their last evaluation).
    censored_mean, km_median : float, optional
    ci : tuple of float, optional

    Examples
    --------
    >>> LevelStats(1500.0, 0.0, 1500.0, 3, 3).reached
    3
    >>> LevelStats(None, None, None, 0, 10, budget=20_000.0, censored_mean=20_000.0).text()
    '≥ 20,000 (0/10 reached)'
    """

    mean: float | None
    std: float | None
    median: float | None
    reached: int
    runs: int
    budget: float | None = None
    censored_mean: float | None = None
    km_median: float | None = None
    ci: tuple | None = None

    @property
    def censored(self) -> int:
        """Runs that never reached the level."""
        return self.runs - self.reached

    def text(self, statistic: str = "censored_mean") -> str:
        """``statistic`` as a table prints it: "≥" where censored runs make it a lower bound, the reached runs counted.

        ``statistic`` is ``"censored_mean"`` or ``"km_median"`` (a median beyond the
        budget prints as "> budget").
        """
        value = getattr(self, statistic)
        if value is None:
            body = "—" if self.budget is None else f"> {self.budget:,.0f}"
        else:
            lower = self.censored > 0 and statistic == "censored_mean"
            body = f"{'≥ ' if lower else ''}{value:,.0f}"
        return f"{body} ({self.reached}/{self.runs} reached)"

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in ("mean", "std", "median", "reached", "runs", "budget", "censored_mean",
                                             "km_median")}
        return {**out, "censored": self.censored, "ci": None if self.ci is None else list(self.ci)}


@dataclass(frozen=True)
class CurveSummary:
    """What a set of learning curves shows (:func:`curve_summary`), in the transfer literature's terms.

    ``to_dict()`` gives the JSON form written to ``results.json``; ``to_row()`` one flat row
    of a tidy table.

    Parameters
    ----------
    steps_to_90, steps_to_99, steps_to_50 : LevelStats
        Time to threshold (Taylor & Stone 2009), censoring counted.
    auc : float
        Total reward: the mean over runs of :meth:`Curve.auc`, the normalised area.
    final_return : float or None
        Mean return at the last evaluation.
    optimal_return : float
    jumpstart : float, optional
        Mean normalised return of the greedy policy before any learning (the curves'
        evaluation at step 0; ``None`` where they have none).
    asymptotic : float, optional
        Asymptotic performance: the mean normalised return over the evaluations of the
        last 10% of the budget.
    auc_ci, final_return_ci : tuple of float, optional
        95% bootstrap intervals over runs.

    Examples
    --------
    >>> c = Curve(np.array([1.0, 2.0]), np.array([50.0, 99.5]), 100.0, -25.0)
    >>> curve_summary([c]).to_row()["steps_to_99_mean"]
    2.0
    """

    steps_to_90: LevelStats
    steps_to_99: LevelStats
    auc: float
    final_return: float | None
    optimal_return: float
    steps_to_50: LevelStats | None = None
    jumpstart: float | None = None
    asymptotic: float | None = None
    auc_ci: tuple | None = None
    final_return_ci: tuple | None = None

    def to_dict(self) -> dict:
        levels = {k: getattr(self, k).to_dict() for k in ("steps_to_50", "steps_to_90", "steps_to_99")
                  if getattr(self, k) is not None}
        return {**levels, "auc": self.auc, "auc_ci": _listed(self.auc_ci), "final_return": self.final_return,
                "final_return_ci": _listed(self.final_return_ci), "optimal_return": self.optimal_return,
                "jumpstart": self.jumpstart, "asymptotic": self.asymptotic}

    def to_row(self) -> dict:
        row = {}
        for level in ("steps_to_50", "steps_to_90", "steps_to_99"):
            st = getattr(self, level)
            if st is not None:
                row.update({f"{level}_{k}": v for k, v in st.to_dict().items() if k != "ci"})
                row[f"{level}_ci_low"], row[f"{level}_ci_high"] = st.ci if st.ci is not None else (None, None)
        return {**row, "auc": self.auc, "final_return": self.final_return, "optimal_return": self.optimal_return,
                "jumpstart": self.jumpstart, "asymptotic": self.asymptotic}


def _listed(ci):
    return None if ci is None else list(ci)


def level_stats(curves: list[Curve], share: float, seed: int = 0) -> LevelStats:
    """Steps to ``share`` of the optimal return (:meth:`Curve.steps_to`), over runs, censoring counted.

    Parameters
    ----------
    curves : list of Curve
        One per run.
    share : float
        The level, a share of the optimal return (see :meth:`Curve.level` for a
        non-positive optimum).
    seed : int
        Seeds the bootstrap interval.

    Returns
    -------
    LevelStats
        Mean, standard deviation and median over the runs that reached the level;
        ``reached`` of ``runs``; the censored mean with its interval and the Kaplan–Meier
        median over every run.

    Examples
    --------
    >>> up = Curve(np.array([1.0, 2.0]), np.array([10.0, 60.0]), 100.0, -25.0)
    >>> flat = Curve(np.array([1.0, 2.0]), np.array([10.0, 20.0]), 100.0, -25.0)
    >>> s = level_stats([up, flat], 0.5)
    >>> s.mean, s.reached, s.censored_mean, s.km_median, s.text()
    (2.0, 1, 2.0, 2.0, '≥ 2 (1/2 reached)')
    """
    times, reached = censored_times(curves, share)
    got = times[reached]
    budget = float(max((c.steps[-1] for c in curves if len(c.steps)), default=0.0))
    return LevelStats(float(np.mean(got)) if len(got) else None, float(np.std(got)) if len(got) else None,
                      float(np.median(got)) if len(got) else None, int(reached.sum()), len(times), budget=budget,
                      censored_mean=float(times.mean()) if len(times) else None,
                      km_median=kaplan_meier_median(times, reached) if len(times) else None,
                      ci=bootstrap_interval(times, seed=seed) if len(times) else None)


def curve_summary(curves: list[Curve], seed: int = 0) -> CurveSummary:
    """Across runs: time to 50/90/99% of the optimal return, jumpstart, total reward (AUC), asymptotic and final return.

    Parameters
    ----------
    curves : list of Curve
        One per run, evaluated at the same steps.
    seed : int
        Seeds the bootstrap intervals.

    Returns
    -------
    CurveSummary

    Examples
    --------
    >>> c = Curve(np.array([0.0, 1.0, 2.0, 3.0]), np.array([-25.0, -25.0, 40.0, 95.0]), 100.0, -25.0)
    >>> s = curve_summary([c, c])
    >>> s.steps_to_90.mean, s.steps_to_90.reached, s.steps_to_99.reached, s.jumpstart, round(s.auc, 3)
    (3.0, 2, 0, 0.0, 0.493)
    """
    if not curves:
        raise ParameterError("curves: expected at least one learning curve")
    R = np.array([c.returns for c in curves])
    opt = np.array([c.optimal for c in curves])
    aucs = np.array([c.auc() for c in curves])
    finals = R[:, -1] if R.shape[1] else None
    first = curves[0].steps
    jump = float(np.mean([c.normalised()[0] for c in curves])) if len(first) and first[0] == 0 else None
    tail = [c.normalised()[c.steps >= 0.9 * c.steps[-1]] for c in curves if len(c.steps)]
    return CurveSummary(level_stats(curves, 0.9, seed), level_stats(curves, 0.99, seed), float(np.mean(aucs)),
                        float(finals.mean()) if finals is not None else None, float(opt.mean()),
                        steps_to_50=level_stats(curves, 0.5, seed), jumpstart=jump,
                        asymptotic=float(np.mean(np.concatenate(tail))) if tail else None,
                        auc_ci=bootstrap_interval(aucs, seed=seed) if not np.isnan(aucs).any() else None,
                        final_return_ci=bootstrap_interval(finals, seed=seed) if finals is not None else None)


def compare_levels(curves: list[Curve], base: list[Curve], levels=LEVELS, seed: int = 0) -> dict:
    """Steps to each level of one condition's runs against another's, censoring said.

    Parameters
    ----------
    curves, base : list of Curve
        The compared condition's runs and the baseline's (the same seeds).
    levels : sequence of float
        Shares of the optimal return (default 50%, 90%, 99%).
    seed : int
        Seeds the bootstrap intervals.

    Returns
    -------
    dict
        ``steps_to_<percent>`` -> :func:`~polhom_logic.reuse.evaluation.compare_times`.

    Examples
    --------
    >>> fast = Curve(np.array([0.0, 500.0]), np.array([95.0, 95.0]), 100.0, -25.0)
    >>> slow = Curve(np.array([0.0, 500.0]), np.array([-25.0, 95.0]), 100.0, -25.0)
    >>> v = compare_levels([fast, fast], [slow, slow], levels=(0.5, 0.9))
    >>> sorted(v), v["steps_to_90"]["ratio"], v["steps_to_90"]["ratio_bound"]
    (['steps_to_50', 'steps_to_90'], 0.0, '=')
    """
    return {f"steps_to_{round(100 * share)}": compare_times(*censored_times(curves, share),
                                                            *censored_times(base, share), seed=seed)
            for share in levels}


def summarise_conditions(curves: dict, baseline: str | None = "primitive", seed: int = 0) -> dict:
    """Every condition's :func:`curve_summary`, and each against the baseline's in transfer terms.

    Parameters
    ----------
    curves : dict of str to list of Curve
        Per condition, one curve per run (the same seeds in every condition).
    baseline : str, optional
        The condition the others are compared with (absent: no comparison).
    seed : int
        Seeds every bootstrap interval.

    Returns
    -------
    dict
        Per condition: :meth:`CurveSummary.to_dict`, and for every condition but the
        baseline ``vs_<baseline>``: per level (``steps_to_50``, ``steps_to_90``,
        ``steps_to_99``) :func:`compare_levels`; the
        ``transfer_ratio`` (its total reward over the baseline's, minus one: Taylor & Stone
        2009); the ``jumpstart`` and ``asymptotic`` differences. ``steps_to_90_ratio`` and
        ``steps_to_99_ratio`` repeat the censored ratios (with ``..._ratio_bound``).

    Examples
    --------
    >>> fast = Curve(np.array([0.0, 500.0, 1000.0]), np.array([90.0, 95.0, 100.0]), 100.0, -25.0)
    >>> slow = Curve(np.array([0.0, 500.0, 1000.0]), np.array([-25.0, 0.0, 95.0]), 100.0, -25.0)
    >>> s = summarise_conditions({"primitive": [slow, slow], "general": [fast, fast]})
    >>> s["general"]["steps_to_90_ratio"], s["general"]["steps_to_90_ratio_bound"], s["general"]["vs_primitive"]["jumpstart"]
    (0.0, '=', 0.92)
    """
    out = {c: curve_summary(cs, seed).to_dict() for c, cs in curves.items()}
    if baseline is None or baseline not in curves:
        return out
    base = curves[baseline]
    b = out[baseline]
    for c, cs in curves.items():
        if c == baseline:
            continue
        s = out[c]
        vs = compare_levels(cs, base, seed=seed)
        vs["transfer_ratio"] = (s["auc"] / b["auc"] - 1.0) if b["auc"] else None
        vs["jumpstart"] = (None if s["jumpstart"] is None or b["jumpstart"] is None
                           else round(s["jumpstart"] - b["jumpstart"], 12))
        vs["asymptotic"] = (None if s["asymptotic"] is None or b["asymptotic"] is None
                            else s["asymptotic"] - b["asymptotic"])
        s[f"vs_{baseline}"] = vs
        for key in ("steps_to_90", "steps_to_99"):
            s[f"{key}_ratio"], s[f"{key}_ratio_bound"] = vs[key]["ratio"], vs[key]["ratio_bound"]
    return out


def save_curves(path, curves: dict) -> None:
    """Write learning curves to ``path`` (``.npz``, atomically): per condition its steps and runs' returns, and the optimum.

    Parameters
    ----------
    path : str or os.PathLike
    curves : dict of str to list of Curve
        Per condition, one curve per run; every curve of the file has the same floor
        (one task). Each run's optimum is kept (``CONDITION_optimal``): in a stochastic
        world it is the optimal return from that run's own sample of evaluation starts.

    Examples
    --------
    >>> import os, tempfile
    >>> c = Curve(np.array([1.0, 2.0]), np.array([10.0, 95.0]), 100.0, -25.0)
    >>> p = os.path.join(tempfile.mkdtemp(), "curves.npz")
    >>> save_curves(p, {"primitive": [c, c]})
    >>> back = load_curves(p)["primitive"]
    >>> len(back), back[0].optimal, back[0].steps_to(0.9)
    (2, 100.0, 2.0)
    """
    from .._io import atomic_write_npz
    first = next(iter(curves.values()))[0]
    atomic_write_npz(path, optimal=np.float64(first.optimal), floor=np.float64(first.floor),
                     **{f"{c}_steps": cs[0].steps for c, cs in curves.items()},
                     **{f"{c}_returns": np.array([k.returns for k in cs]) for c, cs in curves.items()},
                     **{f"{c}_optimal": np.array([k.optimal for k in cs], dtype=np.float64) for c, cs in curves.items()})


def load_curves(path) -> dict:
    """The learning curves :func:`save_curves` wrote (``polhom run``'s ``curves_*.npz``); nothing in the file is executed.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    dict of str to list of Curve

    Raises
    ------
    ParameterError
        A file that is not a curves file, naming it and what it lacks.

    Examples
    --------
    >>> import os, tempfile
    >>> p = os.path.join(tempfile.mkdtemp(), "curves.npz")
    >>> save_curves(p, {"general": [Curve(np.array([1.0, 2.0]), np.array([95.0, 100.0]), 100.0, -25.0)]})
    >>> {c: [k.steps_to(0.9) for k in runs] for c, runs in load_curves(p).items()}
    {'general': [1.0]}
    """
    from .._io import read_npz
    try:
        arrays = read_npz(path)
    except ParameterError:
        raise
    except (OSError, ValueError) as exc:
        raise ParameterError(f"{path}: cannot read learning curves ({getattr(exc, 'strerror', None) or exc})") from None
    if "optimal" not in arrays or "floor" not in arrays:
        raise ParameterError(f"{path}: no optimal return in the file (curve files written before it was recorded; "
                             f"rerun the experiment to write them again)")
    conds = [k[:-6] for k in arrays if k.endswith("_steps")]
    out = {}
    for c in conds:
        steps, returns = arrays[f"{c}_steps"], arrays.get(f"{c}_returns")
        if returns is None or returns.ndim != 2 or steps.ndim != 1 or returns.shape[1] != len(steps):
            raise ParameterError(f"{path}: {c}_returns: expected runs x {len(steps)} returns, got "
                                 f"{None if returns is None else returns.shape}")
        # each run's optimum; files written before it was kept have one for all runs
        optimal = arrays.get(f"{c}_optimal", np.full(len(returns), float(arrays["optimal"])))
        if optimal.shape != (len(returns),):
            raise ParameterError(f"{path}: {c}_optimal: expected one optimum per run ({len(returns)}), got "
                                 f"shape {optimal.shape}")
        out[c] = [Curve(steps.astype(float), r.astype(float), float(o), float(arrays["floor"]))
                  for r, o in zip(returns, optimal)]
    if not out:
        raise ParameterError(f"{path}: no learning curves in the file (expected CONDITION_steps and CONDITION_returns)")
    return out
