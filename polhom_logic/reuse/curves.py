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

__all__ = ["Curve", "LevelStats", "CurveSummary", "curve_summary", "level_stats", "never_finishing_return",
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


@dataclass(frozen=True)
class LevelStats:
    """Steps to a level of the optimal return, over runs.

    Parameters
    ----------
    mean, std, median : float or None
        Over the runs that reached it (``None`` if none did).
    reached : int
        How many runs reached it.
    runs : int

    Examples
    --------
    >>> LevelStats(1500.0, 0.0, 1500.0, 3, 3).reached
    3
    """

    mean: float | None
    std: float | None
    median: float | None
    reached: int
    runs: int


@dataclass(frozen=True)
class CurveSummary:
    """What a set of learning curves shows (:func:`curve_summary`).

    ``to_dict()`` gives the JSON form written to ``results.json``; ``to_row()`` one flat row
    of a tidy table.

    Parameters
    ----------
    steps_to_90, steps_to_99 : LevelStats
    auc : float
        Mean normalised area under the curves.
    final_return : float or None
        Mean return at the last evaluation.
    optimal_return : float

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

    def to_dict(self) -> dict:
        return {"steps_to_90": vars(self.steps_to_90).copy(), "steps_to_99": vars(self.steps_to_99).copy(),
                "auc": self.auc, "final_return": self.final_return, "optimal_return": self.optimal_return}

    def to_row(self) -> dict:
        row = {f"{level}_{k}": v for level in ("steps_to_90", "steps_to_99") for k, v in vars(getattr(self, level)).items()}
        return {**row, "auc": self.auc, "final_return": self.final_return, "optimal_return": self.optimal_return}


def level_stats(curves: list[Curve], share: float) -> LevelStats:
    """Steps to ``share`` of the optimal return (:meth:`Curve.steps_to`), over runs: mean, spread, how many got there.

    Parameters
    ----------
    curves : list of Curve
        One per run.
    share : float
        The level, a share of the optimal return (see :meth:`Curve.level` for a
        non-positive optimum).

    Returns
    -------
    LevelStats
        Mean, standard deviation and median over the runs that reached the level;
        ``reached`` of ``runs``.

    Examples
    --------
    >>> up = Curve(np.array([1.0, 2.0]), np.array([10.0, 60.0]), 100.0, -25.0)
    >>> flat = Curve(np.array([1.0, 2.0]), np.array([10.0, 20.0]), 100.0, -25.0)
    >>> level_stats([up, flat], 0.5)
    LevelStats(mean=2.0, std=0.0, median=2.0, reached=1, runs=2)
    """
    vals = [c.steps_to(share) for c in curves]
    got = [v for v in vals if v is not None]
    return LevelStats(float(np.mean(got)) if got else None, float(np.std(got)) if got else None,
                      float(np.median(got)) if got else None, len(got), len(vals))


def curve_summary(curves: list[Curve]) -> CurveSummary:
    """Across runs: steps to 90% / 99% of the optimal return (mean over runs that got there), AUC, final return.

    Parameters
    ----------
    curves : list of Curve
        One per run, evaluated at the same steps.

    Returns
    -------
    CurveSummary

    Examples
    --------
    >>> c = Curve(np.array([1.0, 2.0, 3.0]), np.array([-25.0, 40.0, 95.0]), 100.0, -25.0)
    >>> s = curve_summary([c, c])
    >>> s.steps_to_90.mean, s.steps_to_90.reached, s.steps_to_99.reached
    (3.0, 2, 0)
    """
    if not curves:
        raise ParameterError("curves: expected at least one learning curve")
    R = np.array([c.returns for c in curves])
    opt = np.array([c.optimal for c in curves])
    return CurveSummary(level_stats(curves, 0.9), level_stats(curves, 0.99),
                        float(np.mean([c.normalised().mean() for c in curves])),
                        float(R[:, -1].mean()) if R.shape[1] else None, float(opt.mean()))


def save_curves(path, curves: dict) -> None:
    """Write learning curves to ``path`` (``.npz``, atomically): per condition its steps and runs' returns, and the optimum.

    Parameters
    ----------
    path : str or os.PathLike
    curves : dict of str to list of Curve
        Per condition, one curve per run; every curve of the file has the same optimum
        and floor (one task).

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
                     **{f"{c}_returns": np.array([k.returns for k in cs]) for c, cs in curves.items()})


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
        out[c] = [Curve(steps.astype(float), r.astype(float), float(arrays["optimal"]), float(arrays["floor"]))
                  for r in returns]
    if not out:
        raise ParameterError(f"{path}: no learning curves in the file (expected CONDITION_steps and CONDITION_returns)")
    return out
