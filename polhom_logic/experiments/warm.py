"""Compile the reuse stage's kernels in the background while an experiment learns and abstracts.

A fresh install has no numba cache: the first ``polhom run E1 --jobs 2`` compiled the SMDP
kernels in both worker processes at once, after the abstraction, on the run's critical
path. :func:`warm_reuse_kernels` starts one process that runs a tiny SMDP learner in a
deterministic and a stochastic world (every code path the experiments' learners take:
options, intra-option updates, model backups, planning sweeps, Boltzmann exploration, the
exact and the Monte Carlo evaluation), so numba compiles those kernels into its cache
while the main process learns the base policies and abstracts them; the workers then load
them. With a filled cache the process only loads them (about a second of the other core).
Nothing it computes is used: results never depend on it.
"""

from __future__ import annotations

import multiprocessing
import os

__all__ = ["warm_reuse_kernels", "reuse_kernels_cached"]

TINY = "floor 0:\n#######\n#..#..#\n#..D..#\n#..#..#\n#######\n"


def _warm() -> None:
    import numpy as np

    from ..domain import GridWorld, ReachDoor, parse_map
    from ..reuse import Option, smdp_q_learning

    for stochastic in (False, True):
        w = GridWorld(parse_map(TINY, source="warm.map"), ReachDoor(goal=0), stochastic=stochastic)
        avail = ~w.goal_mask
        opt = Option("o", avail, np.where(avail, 0, -1), w.goal_mask.copy(), 2.0, 5)
        runs = [dict(), dict(prefer_weighted=True), dict(exploration="boltzmann", omega=1.0)]
        if stochastic:
            runs += [dict(backup="model", plan_every=500, prefer_weighted=True)]
        for kw in runs:
            smdp_q_learning(w, [opt], steps=1000, eval_at="fine", eval_starts=5, eval_cap=20, **kw)


def reuse_kernels_cached() -> bool:
    """Whether numba's cache already holds the reuse kernels for this source.

    Then a warm-up would only cost the other core a second (measured: E1 with a filled
    cache 23.7-27.8 s without it, 27.0-27.8 s with it), and E1 may start its runs while
    it abstracts (:func:`~polhom_logic.experiments.run_reuse`).

    Returns
    -------
    bool
        False when in doubt (numba's cache internals are not public API).

    Examples
    --------
    >>> isinstance(reuse_kernels_cached(), bool)
    True
    """
    from ..kernels import greedy_chain_returns, macro_outcomes, model_sweep, rollout_return, smdp_run
    try:
        return all(bool(k._cache._cache_file._load_index())
                   for k in (smdp_run, rollout_return, greedy_chain_returns, model_sweep, macro_outcomes))
    except Exception:          # numba's cache internals (private API): when in doubt, warm up
        return False


def warm_reuse_kernels(force: bool = False) -> multiprocessing.process.BaseProcess | None:
    """Start the background compile (a daemon process); None when numba's cache already holds the kernels, numba
    is off, or ``POLHOM_NO_WARM=1``.

    Parameters
    ----------
    force : bool
        Start it anyway (even with a filled cache, or ``POLHOM_NO_WARM=1``, which the
        test suite sets).

    Returns
    -------
    multiprocessing.Process or None
        Already started; it ends by itself (or with the main process).

    Examples
    --------
    >>> p = warm_reuse_kernels(force=True)
    >>> p.join(300); p.daemon, p.exitcode
    (True, 0)
    """
    if os.environ.get("NUMBA_DISABLE_JIT") == "1" or (not force and (os.environ.get("POLHOM_NO_WARM") == "1"
                                                                      or reuse_kernels_cached())):
        return None
    proc = multiprocessing.get_context("spawn").Process(target=_warm, name="polhom-warm", daemon=True)
    proc.start()
    return proc
