"""Evaluation a reviewer can trust: a schedule that resolves the first steps, censored runs, intervals, tests.

A learning curve is measured at evaluation points; what it reports must be set by the
learner, not by where the points fall or by which runs happened to finish.

* :func:`evaluation_schedule` — every 500 steps up to 10,000, then log-spaced, and every
  1% of the budget, whichever is finer; step 0 is evaluated too (the zero-shot return,
  *jumpstart*).
* :func:`censored_times` — steps to a level per run; a run that never reaches it is
  *censored* at the last evaluation (its time is at least that).
* :func:`bootstrap_interval` — a seeded 95% percentile bootstrap interval
  (:func:`scipy.stats.bootstrap`).
* :func:`compare_times` — one condition against a baseline: the ratio of censored means
  with its bound ("≥" when the condition has censored runs, "≤" when the baseline has),
  its interval, the Kaplan–Meier medians (:func:`scipy.stats.ecdf`), a Mann–Whitney test
  (:func:`scipy.stats.mannwhitneyu`) and the probability of improvement.
* :func:`interquartile_mean` — the aggregate of normalised scores across runs and worlds
  (Agarwal et al. 2021), :func:`scipy.stats.trim_mean` of the middle half.

Steps to a level with censoring at a common budget are ordered correctly by their
censored values (a run censored at the budget took at least as long as any run that got
there), so rank tests on them are valid; means of censored values are lower bounds.

References
----------
S. Rajendran, "Autonomous abstraction of policies based on policy homomorphism",
PhD thesis, UT Arlington, 2009, Section 7.1 (learning curves of SMDP Q-learning).

M. E. Taylor and P. Stone, "Transfer learning for reinforcement learning domains:
a survey", JMLR 10, 2009, Section 2.1 (jumpstart, asymptotic performance, total
reward, transfer ratio, time to threshold).

R. Agarwal, M. Schwarzer, P. S. Castro, A. Courville and M. G. Bellemare, "Deep
reinforcement learning at the edge of the statistical precipice", NeurIPS 2021
(interquartile mean, probability of improvement, performance profiles).
"""

from __future__ import annotations

import warnings

import numpy as np

from ..exceptions import ParameterError

# scipy.stats (about 1 s to import) is imported by the functions that test and bootstrap,
# not here: the processes that learn build curves (:mod:`.curves`) and never summarise them

__all__ = ["LEVELS", "evaluation_schedule", "censored_times", "bootstrap_interval", "bootstrap_band", "kaplan_meier_median",
           "compare_times", "ratio_bound", "interquartile_mean", "performance_profile", "CONFIDENCE", "RESAMPLES"]

#: The levels every summary reports: steps to 50%, 90% and 99% of the optimal return.
LEVELS = (0.5, 0.9, 0.99)
#: The confidence of every interval, and the bootstrap's resamples.
CONFIDENCE, RESAMPLES = 0.95, 2000


def evaluation_schedule(steps: int, *, fine_every: int = 500, fine_until: int = 10_000, share: float = 0.01,
                        per_decade: int = 20) -> np.ndarray:
    """The primitive steps at which a learner of budget ``steps`` is evaluated.

    The union of step 0 (the policy before any learning), every ``fine_every`` steps up
    to ``fine_until``, every ``share`` of the budget, and ``per_decade`` log-spaced points
    per decade from ``fine_until`` to the budget (rounded to multiples of ``fine_every``), and the budget
    itself. So a level reached within the first 10,000 steps is resolved to 500 steps,
    and a long run is never resolved more coarsely than 1% of its budget.

    Parameters
    ----------
    steps : int
        The budget of primitive steps.
    fine_every, fine_until : int
        The fine spacing at the start and where it ends.
    share : float
        The spacing everywhere, as a share of the budget.
    per_decade : int
        Log-spaced points per decade after ``fine_until``.

    Returns
    -------
    ndarray of int
        Increasing, from 0 to ``steps``.

    Examples
    --------
    >>> evaluation_schedule(3000).tolist()[:8]
    [0, 30, 60, 90, 120, 150, 180, 210]
    >>> s = evaluation_schedule(150_000)
    >>> s[:4].tolist(), int(np.diff(s).max()), len(s)
    ([0, 500, 1000, 1500], 1500, 134)
    """
    for name, val in (("steps", steps), ("fine_every", fine_every), ("fine_until", fine_until),
                      ("per_decade", per_decade)):
        if not isinstance(val, (int, np.integer)) or isinstance(val, bool) or val < 1:
            raise ParameterError(f"{name}: expected a positive int, got {val!r}")
    if not 0 < share <= 1:
        raise ParameterError(f"share: expected a share of the budget in (0, 1], got {share!r}")
    points = {0, int(steps)}
    points.update(range(fine_every, min(fine_until, steps) + 1, fine_every))
    every = max(1, int(round(steps * share)))
    points.update(range(every, steps + 1, every))
    if steps > fine_until:
        n = max(2, int(np.ceil(per_decade * np.log10(steps / fine_until))) + 1)
        points.update(min(int(steps), fine_every * int(round(p / fine_every))) for p in np.geomspace(fine_until, steps, n))
    return np.array(sorted(points), dtype=np.int64)


def censored_times(curves, share: float) -> tuple[np.ndarray, np.ndarray]:
    """Steps to ``share`` of the optimal return per run, and which runs got there.

    Parameters
    ----------
    curves : list of Curve
        One per run.
    share : float
        The level (:meth:`Curve.level`).

    Returns
    -------
    times : ndarray of float
        The first evaluation at the level; for a run that never reached it, its last
        evaluation (it is censored there: its time is at least that).
    reached : ndarray of bool

    Examples
    --------
    >>> from polhom_logic.reuse import Curve
    >>> up = Curve(np.array([0.0, 500.0, 1000.0]), np.array([-25.0, 95.0, 95.0]), 100.0, -25.0)
    >>> flat = Curve(np.array([0.0, 500.0, 1000.0]), np.array([-25.0, -20.0, 10.0]), 100.0, -25.0)
    >>> t, ok = censored_times([up, flat], 0.9)
    >>> t.tolist(), ok.tolist()
    ([500.0, 1000.0], [True, False])
    """
    hits = [c.steps_to(share) for c in curves]
    reached = np.array([h is not None for h in hits], dtype=bool)
    times = np.array([h if h is not None else (float(c.steps[-1]) if len(c.steps) else 0.0)
                      for h, c in zip(hits, curves)], dtype=float)
    return times, reached


def bootstrap_interval(samples, statistic=np.mean, *, seed: int = 0, paired: bool = False) -> tuple[float, float] | None:
    """A 95% percentile bootstrap interval of ``statistic`` (:func:`scipy.stats.bootstrap`, seeded).

    Parameters
    ----------
    samples : array or tuple of arrays
        One sample, or several (``statistic`` then takes one argument each, resampled
        independently unless ``paired``).
    statistic : callable
        Vectorised over an ``axis`` keyword (numpy's reductions are).
    seed : int
        Seeds the resampling.
    paired : bool

    Returns
    -------
    (low, high) : tuple of float, or None
        Where every resample gives the same value (all runs equal), both ends are it;
        ``None`` where a sample has a single value (no interval can be had from one run).

    Examples
    --------
    >>> bootstrap_interval(np.array([500.0] * 10))
    (500.0, 500.0)
    >>> [round(v, 2) for v in bootstrap_interval(np.arange(1.0, 31.0))]      # the mean 15.5 of 1..30, seed 0
    [12.27, 18.57]
    """
    data = tuple(np.asarray(s, dtype=float) for s in (samples if isinstance(samples, tuple) else (samples,)))
    if any(len(d) == 0 for d in data):
        raise ParameterError("samples: expected at least one value in every sample for a bootstrap interval")
    if any(len(d) < 2 for d in data):
        return None
    point = float(statistic(*data, axis=-1))
    if all(np.ptp(d) == 0 for d in data):
        return (point, point)
    ci = _percentile_bootstrap(data, statistic, seed, paired=paired)
    return (float(ci.low), float(ci.high))


def _percentile_bootstrap(data: tuple, statistic, seed: int, **kwargs):
    """:func:`scipy.stats.bootstrap`'s seeded 95% percentile interval; degenerate resamples (0/0, columns without
    spread) are left out, not reported."""
    from scipy import stats
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return stats.bootstrap(data, statistic, confidence_level=CONFIDENCE, n_resamples=RESAMPLES, method="percentile",
                               vectorized=True, random_state=np.random.default_rng(seed), **kwargs).confidence_interval


def bootstrap_band(returns: np.ndarray, *, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A 95% percentile bootstrap interval of the mean return at every evaluation, over runs (a curve's band).

    Parameters
    ----------
    returns : ndarray, shape (runs, evaluations)
    seed : int

    Returns
    -------
    (low, high) : tuple of ndarray
        The mean itself where there is a single run or no spread.

    Examples
    --------
    >>> lo, hi = bootstrap_band(np.array([[0.0, 1.0], [0.0, 3.0], [0.0, 2.0]]))
    >>> lo.tolist()[0], hi.tolist()[0], bool(lo[1] < 2.0 < hi[1])
    (0.0, 0.0, True)
    """
    R = np.asarray(returns, dtype=float)
    mean = R.mean(axis=0)
    if R.shape[0] < 2 or not np.ptp(R, axis=0).any():
        return mean.copy(), mean.copy()
    ci = _percentile_bootstrap((R,), np.mean, seed, axis=0)
    flat = np.ptp(R, axis=0) == 0
    return np.where(flat, mean, ci.low), np.where(flat, mean, ci.high)


def kaplan_meier_median(times: np.ndarray, reached: np.ndarray) -> float | None:
    """The Kaplan–Meier median time to a level (:func:`scipy.stats.ecdf` of censored data); None: beyond the budget.

    With every run censored at the same last evaluation, it is the median of the
    censored times whenever fewer than half of the runs are censored.

    Parameters
    ----------
    times : ndarray of float
        Steps to the level per run; the censoring time for runs that did not reach it.
    reached : ndarray of bool

    Returns
    -------
    float or None
        The smallest time by which the estimated share of runs at the level is at least
        one half.

    Examples
    --------
    >>> kaplan_meier_median(np.array([500.0, 1000.0, 3000.0]), np.array([True, True, False]))
    1000.0
    >>> kaplan_meier_median(np.array([500.0, 3000.0, 3000.0]), np.array([True, False, False])) is None
    True
    """
    from scipy import stats
    times, reached = np.asarray(times, dtype=float), np.asarray(reached, dtype=bool)
    if not reached.any():
        return None
    if reached.all():
        data = times
    else:
        data = stats.CensoredData(uncensored=times[reached], right=times[~reached])
    cdf = stats.ecdf(data).cdf
    at = np.flatnonzero(cdf.probabilities >= 0.5 - 1e-12)
    return float(cdf.quantiles[at[0]]) if len(at) else None


def ratio_bound(censored, base_censored) -> str:
    """How a ratio of censored means bounds the true ratio, given whether (or how many) runs each side censored.

    Parameters
    ----------
    censored, base_censored : int or bool
        The numerator's and the denominator's censored runs (a count, or whether any).

    Returns
    -------
    str
        ``"="`` neither side censored; ``"≥"`` only the numerator's (its true mean is
        larger); ``"≤"`` only the denominator's; ``"?"`` both.

    Examples
    --------
    >>> ratio_bound(0, 0), ratio_bound(2, 0), ratio_bound(0, 1), ratio_bound(True, True)
    ('=', '≥', '≤', '?')
    """
    return "=" if not censored and not base_censored else "≥" if not base_censored else "≤" if not censored else "?"


def _ratio_of_means(a, b, axis=-1):
    return np.mean(a, axis=axis) / np.mean(b, axis=axis)


def compare_times(times: np.ndarray, reached: np.ndarray, base_times: np.ndarray, base_reached: np.ndarray, *,
                  seed: int = 0) -> dict:
    """Steps to a level of a condition against a baseline's, censoring said.

    Parameters
    ----------
    times, reached : ndarray
        The condition's runs (:func:`censored_times`).
    base_times, base_reached : ndarray
        The baseline's runs.
    seed : int
        Seeds the bootstrap.

    Returns
    -------
    dict
        ``ratio`` (censored mean over censored mean), ``ratio_bound`` (``"="`` when no run
        is censored; ``"≥"`` when only the condition has censored runs, so its true mean is
        larger; ``"≤"`` when only the baseline has; ``"?"`` when both have), ``ratio_ci``
        (95% bootstrap interval, two independent samples), ``median_ratio`` (Kaplan–Meier
        medians; None where a median lies beyond the budget), ``runs`` and ``base_runs``,
        ``censored`` and ``base_censored``, ``mannwhitney_p`` (two-sided, on the censored
        times), ``p_faster`` (the probability that a run of the condition reaches the
        level in fewer steps than one of the baseline, ties counted half).

    Examples
    --------
    >>> g = np.array([500.0, 500.0, 1000.0]); p = np.array([4000.0, 5000.0, 6000.0])
    >>> c = compare_times(g, np.array([True] * 3), p, np.array([True, True, False]))
    >>> round(c["ratio"], 3), c["ratio_bound"], c["p_faster"], c["base_censored"]
    (0.133, '≤', 1.0, 1)
    """
    from scipy import stats
    times, base_times = np.asarray(times, dtype=float), np.asarray(base_times, dtype=float)
    reached, base_reached = np.asarray(reached, dtype=bool), np.asarray(base_reached, dtype=bool)
    cens, base_cens = int((~reached).sum()), int((~base_reached).sum())
    bound = ratio_bound(cens, base_cens)
    denom = float(base_times.mean())
    ratio = float(times.mean()) / denom if denom > 0 else None
    ci = bootstrap_interval((times, base_times), _ratio_of_means, seed=seed) if base_times.min() > 0 else None
    med, base_med = kaplan_meier_median(times, reached), kaplan_meier_median(base_times, base_reached)
    if np.ptp(np.concatenate([times, base_times])) == 0:      # every run the same: no difference to test
        p_value, p_faster = 1.0, 0.5
    else:
        test = stats.mannwhitneyu(times, base_times, alternative="two-sided")
        p_value = float(test.pvalue)
        p_faster = 1.0 - float(test.statistic) / (len(times) * len(base_times))   # U counts the condition's slower pairs
    return {"ratio": ratio, "ratio_bound": bound, "ratio_ci": None if ci is None else list(ci),
            "median_ratio": None if med is None or not base_med else med / base_med,
            "runs": len(times), "base_runs": len(base_times), "censored": cens, "base_censored": base_cens,
            "mannwhitney_p": p_value, "p_faster": p_faster}


def interquartile_mean(scores, *, seed: int = 0) -> dict:
    """The interquartile mean of normalised scores with its 95% bootstrap interval (Agarwal et al. 2021).

    Parameters
    ----------
    scores : array
        Normalised scores of every run (of every world), e.g. AUCs in [0, 1].
    seed : int

    Returns
    -------
    dict
        ``iqm``, ``ci`` and ``n``.

    Examples
    --------
    >>> r = interquartile_mean(np.array([0.0, 0.5, 0.6, 0.7, 1.0, 0.55, 0.65, 0.6]))
    >>> round(r["iqm"], 3), r["n"]
    (0.6, 8)
    """
    from scipy import stats
    x = np.asarray(scores, dtype=float).ravel()
    if not len(x):
        raise ParameterError("scores: expected at least one score for an interquartile mean")

    def iqm(v, axis=-1):
        return stats.trim_mean(v, 0.25, axis=axis)
    ci = bootstrap_interval(x, iqm, seed=seed)
    return {"iqm": float(iqm(x)), "ci": None if ci is None else list(ci), "n": int(len(x))}


def performance_profile(scores, taus=None, *, seed: int = 0) -> dict:
    """The share of runs whose normalised score is above each threshold τ, with 95% bootstrap bands (Agarwal et al. 2021).

    Parameters
    ----------
    scores : array
        Normalised scores of every run (of every world), e.g. AUCs in [0, 1].
    taus : array, optional
        The thresholds (default 101 from 0 to 1).
    seed : int

    Returns
    -------
    dict
        ``tau``, ``share`` (the score distribution's survival function at each τ), ``low``
        and ``high`` (its 95% interval over runs), ``n``.

    Examples
    --------
    >>> p = performance_profile(np.array([0.2, 0.6, 0.9, 1.0]), taus=np.array([0.0, 0.5, 0.95]))
    >>> p["share"].tolist(), p["n"]
    ([1.0, 0.75, 0.25], 4)
    """
    x = np.asarray(scores, dtype=float).ravel()
    if not len(x):
        raise ParameterError("scores: expected at least one score for a performance profile")
    tau = np.linspace(0.0, 1.0, 101) if taus is None else np.asarray(taus, dtype=float)
    above = (x[:, None] > tau[None, :]).astype(float)
    lo, hi = bootstrap_band(above, seed=seed)
    return {"tau": tau, "share": above.mean(axis=0), "low": lo, "high": hi, "n": int(len(x))}
