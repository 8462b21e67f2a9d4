"""Utility gain as the abstraction search's score (thesis Section 7.1: states are added while they increase the general policy's expected utility).

During the search the general policy is available exactly on the states it maps
(its rules are induced against every other state) and reproduces the policy there
(C1), so for each base policy the option table is the set of mapped non-goal states.
:class:`UtilityGain` keeps that set per policy and values a candidate extension by
``U({GP + extension}) - U({GP})`` over the sampled trajectories, with the one-option
terms of :mod:`polhom_logic.utility.estimate`.
"""

from __future__ import annotations

import numpy as np

from ..learning import check_engine
from ..exceptions import ParameterError
from ..kernels import utility_delta, utility_terms
from .estimate import TaskSample, utility

__all__ = ["UtilityGain"]


class UtilityGain:
    """Score candidate extensions by the utility they add.

    Parameters
    ----------
    tasks : list of TaskSample
        Trajectories of the policies being abstracted, in the order the search gets them
        (from :func:`~polhom_logic.utility.sample_tasks`).
    engine : {"compiled", "reference"}
        How a candidate's change to the statistics is computed: the numba kernel
        :func:`polhom_logic.kernels.utility_delta`, or its readable numpy twin (the same
        numbers; the tests pin them together).

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.learning import value_iteration
    >>> from polhom_logic.policy import policy_graph
    >>> from polhom_logic.abstraction import abstract_policies
    >>> from polhom_logic.utility import sample_tasks
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> graphs = load_reach_door_policies()      # the two doors of e4_types_open, optimal
    >>> res = abstract_policies(graphs, scorer=UtilityGain(sample_tasks(graphs, seed=0)), max_states=3)
    >>> [step["score"] > 0 for step in res.steps]    # one reproduced step saves no decision yet
    [False, True, True]
    """

    def __init__(self, tasks: list[TaskSample], engine: str = "compiled"):
        if not tasks:
            raise ParameterError("tasks: expected at least one sampled task")
        check_engine(engine)
        self.tasks = tasks
        self.engine = engine
        self.e_dec = float(sum(t.weight * t.lengths.mean() for t in tasks))
        self.m = [np.zeros(len(t.states), dtype=bool) for t in tasks]      # reproduced, per position
        self.matched = [np.zeros(t.n) for t in tasks]                     # per trajectory
        self.runs = [np.zeros(t.n) for t in tasks]
        self.seen = [np.zeros(t.n, dtype=bool) for t in tasks]
        self._own = set(range(len(tasks)))   # the policies whose four arrays above no fork shares (see fork)
        self.total = 0.0                                                  # U({GP}) so far
        self._where = []
        self._cap = []
        for t in tasks:
            order = np.argsort(t.states, kind="stable")
            indptr = np.searchsorted(t.states[order], np.arange(t.base.n_states + 1))
            self._where.append((order, indptr))
            # an upper bound on the gain of reproducing a state: each visit saves at most 2
            # decisions (it can join two runs) and lowers the penalty by at most 1 / (len(h) E[Dec|T])
            L = t.lengths[t.traj].astype(float)
            per_visit = t.weight / t.n * (2.0 / self.e_dec + 1.0 / (L * t.lengths.mean()))
            self._cap.append(np.bincount(t.states, per_visit, t.base.n_states))
        self._lengths = [(t.lengths, float(t.lengths.mean())) for t in tasks]
        # the kernel's zeroed work arrays, per task (positions and trajectories)
        self._work = [(np.zeros(len(t.states), dtype=np.bool_), np.zeros(t.n, dtype=np.bool_), np.zeros(t.n), np.zeros(t.n))
                      for t in tasks]

    def check(self, bases) -> None:
        if len(bases) != len(self.tasks) or any(b.n_states != t.base.n_states for b, t in zip(bases, self.tasks)):
            raise ParameterError("scorer: UtilityGain's tasks must be sampled from the policies being abstracted, in the same order "
                              f"(got {len(self.tasks)} tasks for {len(bases)} policies)")

    def _contribution(self, i: int, h: np.ndarray, matched, runs, seen) -> np.ndarray:
        t = self.tasks[i]
        L = t.lengths[h]
        return t.weight / t.n * ((matched - runs) / self.e_dec - seen * (1.0 - matched / L) / t.lengths.mean())

    def _delta(self, i: int, states):
        """Trajectories touched by reproducing ``states`` and their new statistics."""
        if self.engine == "reference":
            return self._delta_reference(i, states)
        t = self.tasks[i]
        order, indptr = self._where[i]
        states = np.asarray(states, dtype=np.int64)
        if not len(states):
            return None
        pos, h, matched, runs = utility_delta(states, order, indptr, self.m[i], t.traj, t.starts, t.ends, self.matched[i],
                                              self.runs[i], *self._work[i])
        return None if not len(pos) else (pos, h, matched, runs)

    def _delta_reference(self, i: int, states):
        """:meth:`_delta` in numpy: the kernel's readable twin."""
        t, m = self.tasks[i], self.m[i]
        order, indptr = self._where[i]
        states = np.asarray(states, dtype=np.int64)
        if not len(states):
            return None
        pos = np.concatenate([order[indptr[s]:indptr[s + 1]] for s in states])
        pos = pos[~m[pos]]
        if not len(pos):
            return None
        nxt = pos + 1
        q = np.unique(np.concatenate([pos, nxt[nxt < t.ends[t.traj[pos]]]]))
        is_start = q == t.starts[t.traj[q]]
        prev_old = np.where(is_start, False, m[np.maximum(q - 1, 0)])
        first_old = m[q] & ~prev_old
        m[pos] = True
        prev_new = np.where(is_start, False, m[np.maximum(q - 1, 0)])
        first_new = m[q] & ~prev_new
        m[pos] = False
        h = np.unique(t.traj[pos])
        d_matched = np.bincount(t.traj[pos], minlength=t.n)[h]
        d_runs = np.bincount(t.traj[q], first_new.astype(float) - first_old, minlength=t.n)[h]
        return pos, h, self.matched[i][h] + d_matched, self.runs[i][h] + d_runs

    def _deltas(self, covered: dict):
        """Per policy: the touched positions and trajectories, their new statistics, and the gain."""
        for i, v in covered.items():
            d = self._delta(i, v)
            if d is None:
                continue
            pos, h, matched, runs = d
            if self.engine == "reference":
                old = self._contribution(i, h, self.matched[i][h], self.runs[i][h], self.seen[i][h])
                diff = self._contribution(i, h, matched, runs, True) - old
            else:
                t = self.tasks[i]
                lengths, mean_len = self._lengths[i]
                diff = utility_terms(h, self.matched[i], self.runs[i], self.seen[i], matched, runs, lengths,
                                     t.weight / t.n, self.e_dec, mean_len)
            yield i, pos, h, matched, runs, float(diff.sum())

    def gain(self, covered: dict) -> float:
        return float(sum(g for *_, g in self._deltas(covered)))

    def bound_part(self, i: int, states) -> float:
        """Policy ``i``'s term of :meth:`bound` (fixed caps: the search caches it per frontier group)."""
        return self._cap[i][np.asarray(states, dtype=np.int64)].sum()

    def commit(self, covered: dict, action: str) -> None:
        for i, pos, h, matched, runs, g in list(self._deltas(covered)):
            if i not in self._own:              # shared with a fork: this one's own copy first
                for k in ("m", "matched", "runs", "seen"):
                    arrays = getattr(self, k)
                    arrays[i] = arrays[i].copy()
                self._own.add(i)
            self.total += g
            self.m[i][pos] = True
            self.matched[i][h], self.runs[i][h], self.seen[i][h] = matched, runs, True

    def value(self, general, names) -> float:
        """The utility of ``general`` alone over the sampled tasks of the policies ``names`` (a lattice node's worth)."""
        names = set(names)
        return utility([general], [t for t in self.tasks if t.base.name in names]).value

    def fork(self) -> "UtilityGain":
        """An independent copy. Each policy's arrays are shared until either side commits a change to them
        (copy on write): a lattice's single-policy search changes one policy's of hundreds, and copying every
        policy's at each fork made the forks' memory grow with the square of the policies."""
        new = object.__new__(UtilityGain)
        new.__dict__.update(self.__dict__)
        for k in ("m", "matched", "runs", "seen"):
            setattr(new, k, list(getattr(self, k)))
        new._own, self._own = set(), set()
        return new
