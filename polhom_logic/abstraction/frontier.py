"""The abstraction search's working state: frontier groups, rule scopes and rule induction.

:class:`_State` holds what one search (and every search continued from it) knows: the
base policies' feature rows, the mapping found so far, each policy's *frontier groups*
(unmapped states whose outcomes fall into mapped blocks, keyed by ``(action, block
signature)``, kept up to date as states are mapped), the constraint problem over them
(:meth:`_State.candidates`), and, through its :class:`~polhom_logic.abstraction.fitting.RuleFitter`,
the rule induction for a candidate (:meth:`_State.induce`: a tree against every other state in scope). :mod:`~polhom_logic.abstraction.search` drives it (thesis Tables 6.1
and 6.2); nothing outside the abstraction stage uses it.

References
----------
S. Rajendran, *Autonomous abstraction of policies based on policy homomorphism*,
PhD thesis, UT Arlington, 2009: Tables 6.1 and 6.2, Section 6.3.
"""

from __future__ import annotations

import bisect
import heapq
from collections.abc import Mapping
from itertools import combinations

import numpy as np
from constraint import BacktrackingSolver, Problem

from ..features import FeatureSpace
from ..rules import Rule
from .base import BasePolicy
from .fitting import RuleFitter
from .general import AbstractState
from .scoring import Candidate, Choice

TOL = 1e-9


def _linf(a: dict, b: dict) -> float:
    return max((abs(a.get(k, 0.0) - b.get(k, 0.0)) for k in set(a) | set(b)), default=0.0)


class _State:
    def __init__(self, bases: list[BasePolicy], space: FeatureSpace, eps: float, seed: int, grammar: str):
        self.bases, self.space, self.eps, self.seed, self.grammar = bases, space, eps, seed, grammar
        self.scorer = None               # the scorer of the last growth (continue_search forks it)
        self.unconverged: list = []      # policies used although their learner said they had not converged
        self.fitter = RuleFitter(bases, space, seed)   # shared by every search continued from this one
        self.offsets, self.Xall = self.fitter.offsets, self.fitter.Xall
        self.h: list[dict] = [dict() for _ in bases]
        self.rules: dict[str, Rule] = {}
        self.states: list[AbstractState] = []
        self.evaluations = 0             # rule inductions this search (and the one it continued from) ran
        # incremental frontier: mass of each unmapped (state, action) into mapped blocks, via predecessor
        # lists, and the frontier groups kept up to date as states are mapped (see map)
        self.pred = []
        for base in bases:
            pred: dict = {}
            for s in range(base.n_states):
                if base.terminal[s]:
                    continue
                for a, outs in base.actions[s].items():
                    for s2, t in outs.items():
                        pred.setdefault(s2, []).append((s, a, t))
            self.pred.append(pred)
        self._key_version: dict = {}     # group key -> changes in any policy (never reset: caches compare it)
        self._kb: dict = {}
        self._reset_frontier()
        self._compat: dict = {}
        self._bounds: dict = {}
        self.before = (0, np.zeros(len(self.Xall), dtype=bool))   # (key, rows the rules so far hold on): see scope
        self.foreign = False             # rules must also fail where other policies' actions differ (continue_search)

    def __getstate__(self) -> dict:
        """What a worker process needs (the bound caches are keyed on a scorer's ``id``: meaningless elsewhere)."""
        state = dict(self.__dict__)
        state["_kb"], state["_bounds"] = {}, {}
        return state

    def _reset_frontier(self) -> None:
        n = len(self.bases)
        self.mass = [{} for _ in range(n)]       # (s, a) -> {block: probability}, unmapped s only
        self.key_of = [{} for _ in range(n)]     # (s, a) -> its frontier group (action, signature)
        self.groups = [{} for _ in range(n)]     # group -> set of states
        self._listed = [{} for _ in range(n)]    # group -> sorted list, while unchanged
        self._holders: dict = {}                 # group -> the policies that have it
        self._dirty: set = set()                 # groups made or emptied since the common groups were listed
        self._common = None                      # (policies in play, their common groups sorted, as a set)

    def fork(self) -> "_State":
        """An independent copy (rules found so far are shared; the mapping is copied)."""
        new = object.__new__(_State)
        new.__dict__.update(self.__dict__)
        new.h = [dict(h) for h in self.h]
        new.rules = dict(self.rules)
        new.states = list(self.states)
        new.mass = [{k: dict(v) for k, v in m.items()} for m in self.mass]
        new.key_of = [dict(k) for k in self.key_of]
        new.groups = [{k: set(v) for k, v in g.items()} for g in self.groups]
        new._listed = [dict(x) for x in self._listed]
        new._holders = {k: set(v) for k, v in self._holders.items()}
        new._dirty = set(self._dirty)
        new._common = None if self._common is None else (self._common[0], list(self._common[1]), set(self._common[2]))
        new._key_version = dict(self._key_version)
        new._kb, new._bounds = {}, {}          # caches keyed on versions: each copy keeps its own
        new.__dict__.pop("_held", None)        # where this state's rules hold (search._prefix_held): the copy's grow
        return new

    def truncate(self, n: int) -> None:
        """Keep the first ``n`` abstract states only (undo the later steps).

        Only the policies with a state mapped to an undone abstract state have their
        frontier rebuilt (by mapping their kept states again, in the order they were
        mapped); the other policies' frontier groups are what they were, since mapping a
        state changes its own policy's groups only. A lattice's single-policy search
        undoes steps of one policy among many: rebuilding every policy's frontier made it
        quadratic in the number of policies.
        """
        gone = {b.id for b in self.states[n:]}
        self.states = self.states[:n]
        for b in gone:
            self.rules.pop(b, None)
        touched = [i for i, h in enumerate(self.h) if any(b in gone for b in h.values())]
        for i in touched:
            for k in self.groups[i]:
                holders = self._holders[k]
                holders.discard(i)
                if not holders:
                    del self._holders[k]
            self.mass[i], self.key_of[i], self.groups[i], self._listed[i] = {}, {}, {}, {}
        self._common = None                      # listed again from the groups on the next step
        for i in touched:
            old, self.h[i] = self.h[i], {}
            for s, b in old.items():
                if b not in gone:
                    self.map(i, s, b)

    def map(self, i: int, s: int, b: str) -> None:
        """Map state ``s`` of policy ``i`` to ``b``; update its unmapped predecessors' block masses and groups.

        The work is local: ``s`` leaves the frontier, and each predecessor ``(s0, a)``
        moves to the group of its new signature (when its outcomes now fall into mapped
        blocks up to ``epsilon``).
        """
        h, mass = self.h[i], self.mass[i]
        h[s] = b
        for a in self.bases[i].actions[s]:
            mass.pop((s, a), None)
            self._regroup(i, s, a, None)
        eps = self.eps
        for s0, a, t in self.pred[i].get(s, ()):
            if s0 in h:
                continue
            m = mass.setdefault((s0, a), {})
            m[b] = m.get(b, 0.0) + t
            key = None
            if 1.0 - sum(m.values()) <= eps + TOL:
                key = (a, tuple(sorted((blk, round(p, 9)) for blk, p in m.items())))
            self._regroup(i, s0, a, key)

    def _regroup(self, i: int, s: int, a, key) -> None:
        old = self.key_of[i].get((s, a))
        if old == key:
            return
        groups, listed = self.groups[i], self._listed[i]
        versions = self._key_version
        for k in (old, key):
            if k is not None:
                versions[k] = versions.get(k, 0) + 1
        if old is not None:
            members = groups[old]
            members.discard(s)
            listed.pop(old, None)
            if not members:
                del groups[old]
                holders = self._holders[old]
                holders.discard(i)
                if not holders:
                    del self._holders[old]
                self._dirty.add(old)
            del self.key_of[i][(s, a)]
        if key is not None:
            members = groups.get(key)
            if members is None:
                members = groups[key] = set()
                self._holders.setdefault(key, set()).add(i)
                self._dirty.add(key)
            members.add(s)
            listed.pop(key, None)
            self.key_of[i][(s, a)] = key

    def compatible(self, ki, kj) -> bool:
        if ki[0] != kj[0]:
            return False
        if self.eps == 0.0:
            return ki[1] == kj[1]
        key = (ki[1], kj[1])
        hit = self._compat.get(key)
        if hit is None:
            hit = self._compat[key] = _linf(dict(ki[1]), dict(kj[1])) <= self.eps + TOL
        return hit

    def induce(self, positives: np.ndarray, policies=None, start: int = 400, rounds: int = 6, action=None):
        """(rule, covered mask) for a global positive mask (:meth:`RuleFitter.induce`); counts the fits it made."""
        rule, mask, fitted = self.fitter.induce(positives, policies, start, rounds, action, self.before)
        self.evaluations += fitted
        return rule, mask

    def frontier(self, i: int) -> "_Frontier":
        """Groups ``(action, signature) -> [state ids]`` of policy ``i`` (a read-only view; sorted lists, kept until changed)."""
        return _Frontier(self.groups[i], self._listed[i])

    def _common_groups(self, in_play: list[int]) -> list:
        """The frontier groups every policy in play has, sorted; kept up to date from the groups made and emptied."""
        tag = tuple(in_play)
        if self._common is None or self._common[0] != tag:
            common = set.intersection(*[set(self.groups[i]) for i in in_play])
            self._common = (tag, sorted(common), common)
        else:
            _, listed, common = self._common
            holders = self._holders
            for k in self._dirty:
                h = holders.get(k)
                now = h is not None and all(i in h for i in in_play)
                if now and k not in common:
                    bisect.insort(listed, k)
                    common.add(k)
                elif not now and k in common:
                    del listed[bisect.bisect_left(listed, k)]
                    common.discard(k)
        self._dirty = set()
        return self._common[1]

    def _key_bounds(self, scorer, in_play, keys, groups) -> list[float]:
        """Each common group's bound over the policies in play, cached until one policy's group ``key`` changes."""
        hit = self._kb.get(id(scorer))
        if hit is None or hit[0] is not scorer:
            hit = self._kb[id(scorer)] = (scorer, {})
        cache, versions, tag = hit[1], self._key_version, tuple(in_play)
        out = []
        for k in keys:
            ver = versions.get(k, 0)
            c = cache.get(k)
            if c is None or c[0] != ver or c[1] != tag:
                c = cache[k] = (ver, tag, float(sum(scorer.bound_part(i, groups[i][k]) for i in in_play)))
            out.append(c[2])
        return out

    def bound_of(self, scorer, i: int, key, states) -> float:
        """Policy ``i``'s bound term for its group ``key``, cached while the group is unchanged."""
        cache = self._bounds.get(id(scorer))
        if cache is None or cache[0] is not scorer:
            cache = self._bounds[id(scorer)] = (scorer, [{} for _ in self.bases])
        part = cache[1][i]
        hit = part.get(key)
        if hit is None or hit[0] is not states:
            hit = part[key] = (states, scorer.bound_part(i, states))
        return hit[1]

    def candidates(self, in_play: list[int], groups: list[dict], max_solutions: int, scorer):
        """Solutions of the constraint problem with their scorer's bound, best bound first.

        With ``epsilon = 0`` the signatures must be equal, so the all-equal problem's
        solutions are exactly the groups every policy has; they are listed directly (the
        solver found the same ones, at 0.4 ms per solution on six policies). Otherwise
        python-constraint's ``BacktrackingSolver`` enumerates them under pairwise
        ``L∞ ≤ ε`` constraints.
        """
        if self.eps == 0.0:
            own = all(isinstance(groups[i], _Frontier) and groups[i]._groups is self.groups[i] for i in in_play)
            if own:
                keys = self._common_groups(in_play)[:max_solutions]
                bounds = self._key_bounds(scorer, in_play, keys, groups)
            else:
                keys = sorted(set.intersection(*[set(groups[i]) for i in in_play]))[:max_solutions]
                bounds = [float(sum(scorer.bound_part(i, groups[i][k]) for i in in_play)) for k in keys]
            # best bound first (ties: the smaller group key); each solution is made when it is asked for
            heap = [(-b, k) for b, k in zip(bounds, keys)]
            heapq.heapify(heap)
            return ((-nb, {i: k for i in in_play}) for nb, k in (heapq.heappop(heap) for _ in range(len(heap))))
        else:
            problem = Problem(BacktrackingSolver())
            # prune the domains before the solver sees them: a value's action must occur in every policy
            acts = set.intersection(*[{k[0] for k in groups[i]} for i in in_play])
            for i in in_play:
                dom = sorted((k for k in groups[i] if k[0] in acts), key=lambda k: (-len(groups[i][k]), k))
                if not dom:
                    return []
                problem.addVariable(i, dom)
            for i, j in combinations(in_play, 2):
                problem.addConstraint(self.compatible, (i, j))
            sols = []
            for sol in problem.getSolutionIter():
                sols.append(sol)
                if len(sols) >= max_solutions:
                    break
        scored = [(float(sum(self.bound_of(scorer, i, sol[i], groups[i][sol[i]]) for i in in_play)), sol) for sol in sols]
        scored.sort(key=lambda bs: (-bs[0], [bs[1][i] for i in in_play]))
        return scored

    def best(self, in_play: list[int], groups: list[dict], max_solutions: int, max_evaluations: int, scorer,
             keep_all: bool = False) -> Choice:
        """The best-scoring :class:`~polhom_logic.abstraction.scoring.Candidate` and how many were tried.

        With ``keep_all`` the :class:`~polhom_logic.abstraction.scoring.Choice` also lists
        every candidate that had a rule, best first, and candidates are tried up to
        ``max_evaluations`` whatever their bound; otherwise that list is empty.
        """
        best = None
        found = []
        tried = 0
        for bound, sol in self.candidates(in_play, groups, max_solutions, scorer):
            if best is not None and bound <= best.score and not keep_all:
                break
            if tried >= max_evaluations:
                break
            tried += 1
            pos = np.zeros(len(self.Xall), dtype=bool)
            for i in in_play:
                pos[self.offsets[i] + np.asarray(groups[i][sol[i]])] = True
            rule, mask = self.induce(pos, in_play, action=sol[in_play[0]][0] if self.foreign else None)
            if rule is None:
                continue
            covered = {i: [s for s in groups[i][sol[i]] if mask[self.offsets[i] + s]] for i in in_play}
            if any(not covered[i] for i in in_play):
                continue
            found.append(Candidate(scorer.gain(covered), sol, rule, covered))
            if best is None or found[-1].score > best.score:
                best = found[-1]
        if not keep_all:
            return Choice(best, tried, [])
        found.sort(key=lambda c: -c.score)       # stable: ties keep the order they were tried in
        return Choice(best, tried, found)


class _Frontier(Mapping):
    """Policy ``i``'s frontier groups as a mapping ``group -> sorted list of states`` (lists made on demand, kept)."""

    def __init__(self, groups: dict, listed: dict):
        self._groups, self._listed = groups, listed

    def __getitem__(self, key):
        v = self._listed.get(key)
        if v is None:
            v = self._listed[key] = sorted(self._groups[key])
        return v

    def __iter__(self):
        return iter(self._groups)

    def __len__(self):
        return len(self._groups)

    def __contains__(self, key):
        return key in self._groups
