"""Learning runs per condition: started on the process pool, finished in order, kept in a checkpoint.

:func:`run_conditions` learns a world's task ``runs`` times under each condition (a name
and its options). E1 and E2 use its two halves apart (:class:`_ConditionRuns`): the runs
of the conditions that need no skill are sent before the abstraction, as one task that
keeps to one process (:func:`_in_one_process`), and finished after it. Run ``r`` of every
condition uses seed ``seed * 100_000 + r``, so nothing depends on where or when a run is
learned.
"""

from __future__ import annotations

from ..domain import GridWorld
from ..learning import value_iteration
from ..reuse import macro_table
from .checkpoint import condition_fingerprint, load_run, save_run
from .common import submit_map
from .tasks import in_turn, learning_runs

__all__ = ["run_conditions"]


def run_conditions(world: GridWorld, conditions: dict, *, runs: int, seed: int, jobs: int, settings: dict,
                   bar=None, backend: str = "loky", scheduler: str | None = None, checkpoint=None) -> dict:
    """Learn ``world``'s task ``runs`` times under each condition (name -> options); curves per condition.

    Runs go to the processes in chunks (a world and its option tables are sent once per
    chunk, not once per run: per-run dispatch cost as much as the runs themselves).

    Parameters
    ----------
    world : GridWorld
    conditions : dict
        Condition name -> list of options (``[]``: primitive actions only).
    runs, seed, jobs : int
        Run ``r`` uses seed ``seed * 100000 + r`` in every condition.
    settings : dict
        Keyword arguments of :func:`~polhom_logic.reuse.smdp_q_learning`.
    bar : progress bar, optional
    backend, scheduler
        See :func:`~polhom_logic.experiments.common.parallel_map`.
    checkpoint : path, optional
        A folder that keeps each finished run (:mod:`~polhom_logic.experiments.checkpoint`):
        runs found there are read back, not repeated, so a stopped experiment resumes.

    Returns
    -------
    dict
        ``curves`` and ``option_calls`` per condition, and ``v_star``.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.experiments.reuse import LEARNER
    >>> w = GridWorld("e1_novel_two_rooms", ReachDoor(goal=0))
    >>> r = run_conditions(w, {"primitive": []}, runs=2, seed=0, jobs=1, settings=dict(LEARNER, steps=2000, eval_every=1000))
    >>> len(r["curves"]["primitive"]), r["curves"]["primitive"][0].steps.tolist()
    (2, [1000.0, 2000.0])
    """
    return _ConditionRuns(world, conditions, runs=runs, seed=seed, jobs=jobs, settings=settings, bar=bar,
                          backend=backend, scheduler=scheduler, checkpoint=checkpoint).finish()


class _ConditionRuns:
    """:func:`run_conditions` in two halves: the runs start (on the local pool, in the background) when this is
    made, and :meth:`finish` waits for them and returns what :func:`run_conditions` does."""

    def __init__(self, world, conditions: dict, *, runs: int, seed: int, jobs: int, settings: dict, bar=None,
                 backend: str = "loky", scheduler: str | None = None, checkpoint=None, submit: bool = True):
        self.conditions, self.runs, self.bar, self.checkpoint = conditions, runs, bar, checkpoint
        self.v_star = value_iteration(world)[0]
        self.seeds = seeds = [seed * 100_000 + r for r in range(runs)]
        self.done = done = {}           # (condition, run) -> (curve, calls, steps), read back from the checkpoint
        self.marks = {}
        if checkpoint is not None:
            self.marks = {c: condition_fingerprint(world, opts, settings) for c, opts in conditions.items()}
            for c in conditions:
                for r in range(runs):
                    got = load_run(checkpoint, self.marks[c], seeds[r])
                    if got is not None:
                        done[c, r] = got
            if done and bar is not None:
                bar.update(len(done))
        todo = {c: [r for r in range(runs) if (c, r) not in done] for c in conditions}
        tables = {c: (None if world.stochastic or not todo[c] else macro_table(world, opts, 0.99))
                  for c, opts in conditions.items()}
        n_todo = max([len(v) for v in todo.values()] + [1])
        size = max(1, -(-n_todo // (2 * jobs))) if jobs > 1 or backend != "loky" else n_todo
        self.chunks = [(c, todo[c][i:i + size]) for c in conditions for i in range(0, len(todo[c]), size)]
        self.args = [(world, conditions[c], tables[c], self.v_star, [seeds[r] for r in rs], settings)
                     for c, rs in self.chunks]
        # submit=False: the caller sends the chunks (``args``) and sets ``pending`` (results in their order)
        self.pending = submit_map(learning_runs, self.args, jobs=jobs, backend=backend, scheduler=scheduler) if submit else None

    def finish(self) -> dict:
        done, runs = self.done, self.runs
        for (c, rs), results in zip(self.chunks, self.pending.results()):
            for r, res in zip(rs, results):
                done[c, r] = res
                if self.checkpoint is not None:
                    save_run(self.checkpoint, self.marks[c], self.seeds[r], *res)
            if self.bar is not None:
                self.bar.update(len(rs))
        out = {c: [done[c, r][0] for r in range(runs)] for c in self.conditions}
        calls = {c: [done[c, r][1] for r in range(runs)] for c in self.conditions}
        return {"curves": out, "option_calls": calls, "v_star": self.v_star}


def _in_one_process(runs: list, jobs: int, backend: str, scheduler: str | None) -> None:
    """Send the chunks of ``runs`` (``_ConditionRuns`` made with ``submit=False``) as one task, which keeps to one
    of the pool's processes (:func:`~polhom_logic.experiments.tasks.in_turn`), and give each its share of the results."""
    if not runs:
        return
    whole = _Whole(submit_map(in_turn, [(learning_runs, [a for run in runs for a in run.args])], jobs=jobs,
                              backend=backend, scheduler=scheduler))
    start = 0
    for run in runs:
        run.pending = _Share(whole, start, start + len(run.args))
        start += len(run.args)


class _Whole:
    """The one task's list of results, waited for once."""

    def __init__(self, pending):
        self.pending, self._results = pending, None

    def results(self) -> list:
        if self._results is None:
            (self._results,) = self.pending.results()
        return self._results


class _Share:
    """Results ``start:stop`` of a :class:`_Whole`: what a ``Pending`` gives :class:`_ConditionRuns`."""

    def __init__(self, whole: _Whole, start: int, stop: int):
        self.whole, self.start, self.stop = whole, start, stop

    def results(self):
        return iter(self.whole.results()[self.start:self.stop])

    def cancel(self) -> None:
        self.whole.pending.cancel()


def _finished(started: list, order) -> tuple[dict, dict]:
    """Wait for the runs of each of ``started`` (one world's); the options of every condition and the results as
    :func:`run_conditions` returns them, the conditions in the order of ``order``."""
    parts = [(run.conditions, run.finish()) for run in started]
    conds, r = {}, {"curves": {}, "option_calls": {}, "v_star": parts[0][1]["v_star"]}
    for c in order:
        for opts, res in parts:
            if c in opts:
                conds[c], r["curves"][c], r["option_calls"][c] = opts[c], res["curves"][c], res["option_calls"][c]
    return conds, r
