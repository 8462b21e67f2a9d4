"""The abstraction search (thesis Tables 6.1 and 6.2): maximal goal-based homomorphic subgraphs.

Start with every goal state of every policy mapped to the abstract goal, then grow
backwards, one abstract state per step:

1. **Frontier.** For each policy still in play, the unmapped non-terminal states with an
   action (one of the policy's equally good actions) whose outcomes fall into mapped
   states — entirely (partial homomorphism, ``epsilon = 0``) or up to ``epsilon`` of their
   probability (approximate). Each such state and action has a *block signature*: the
   probability of moving into each abstract state.
2. **Constraint problem** (python-constraint, ``BacktrackingSolver``). One variable per
   policy in play; its values are that policy's frontier groups ``(action, signature)``.
   Constraints: one abstract action, and signatures within ``epsilon`` of one another.
   Solutions are enumerated with ``getSolutionIter``. With ``epsilon = 0`` the
   constraint is all-equal and its solutions — the groups common to every policy — are
   listed directly.
3. **Rule.** For a solution, the union of its groups are the positives and every other
   state of every policy the negatives; :class:`~polhom_logic.rules.RuleInducer` finds one
   conjunction. The states it covers form the candidate abstract state, which must take
   states from every policy in play. Because the rule holds on no other training state,
   each mapped state satisfies its own rule and no other (C5) by construction, and
   growing backwards makes every abstract state reach the goal (C4).
4. **Score.** A *scorer* values each candidate: by default the number of states it
   newly covers; :class:`polhom_logic.utility.UtilityGain` scores the utility gain
   instead (SPEC §5–6). Candidates are tried in order of their scorer's bound (the score
   if every state of their groups were covered) and the search stops trying once no
   remaining candidate could beat the best found.

The search stops when no candidate covers every policy in play, or when no candidate's
score is positive (no extension raises utility); the result then says which maximal
subsets of policies could have gone on, and :func:`continue_search` carries a subset on
from the shared prefix (task-type identification, ``polhom_logic.utility``).

Label meaning stays out of the search: it sees action names, outcome distributions and
feature matrices, never the grid.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from itertools import combinations

import numpy as np
from constraint import BacktrackingSolver, Problem

from ..exceptions import NoHomomorphism, PolhomError
from ..features import FeatureSpace
from ..rules import Rule, RuleInducer, RuleSet
from .base import BasePolicy, prepare
from .general import GOAL_ID, AbstractState, GeneralPolicy, PolicyMapping

__all__ = ["abstract_policies", "continue_search", "SearchResult", "CoverageScore"]

TOL = 1e-9


@dataclass
class SearchResult:
    """What :func:`abstract_policies` found and why it stopped."""

    general: GeneralPolicy
    steps: list = field(default_factory=list)
    stopped: str = ""
    maximal_subsets: list = field(default_factory=list)
    seconds: float = 0.0
    in_play: list = field(default_factory=list)      # indices of the policies this general policy covers
    state: object = field(default=None, repr=False)  # the search state, for continue_search


class CoverageScore:
    """The default scorer: the number of states a candidate newly maps.

    A scorer has ``bound(groups)`` (an upper bound on the score of any candidate drawn from
    ``groups``, ``{policy index: [state ids]}``), ``gain(covered)`` (the score of mapping
    ``covered``), ``commit(covered, action)`` (the candidate was taken) and ``fork()`` (an
    independent copy, for :func:`continue_search`).
    """

    def bound(self, groups: dict) -> float:
        return float(sum(len(v) for v in groups.values()))

    def gain(self, covered: dict) -> float:
        return float(sum(len(v) for v in covered.values()))

    def commit(self, covered: dict, action: str) -> None:
        pass

    def fork(self) -> "CoverageScore":
        return self


def _linf(a: dict, b: dict) -> float:
    return max((abs(a.get(k, 0.0) - b.get(k, 0.0)) for k in set(a) | set(b)), default=0.0)


class _State:
    def __init__(self, bases: list[BasePolicy], space: FeatureSpace, eps: float, seed: int):
        self.bases, self.space, self.eps, self.seed = bases, space, eps, seed
        self.X = [space.transform(b.observations) for b in bases]
        self.offsets = np.cumsum([0] + [b.n_states for b in bases])
        self.Xall = np.vstack(self.X)
        self.h: list[dict] = [dict() for _ in bases]
        self.rules: dict[str, Rule] = {}
        self.states: list[AbstractState] = []
        self.cache: dict = {}
        self._scopes: dict = {}
        self.evaluations = 0
        # a fixed sample of states to start each rule's negatives from (see induce)
        self.order = np.random.default_rng(seed).permutation(len(self.Xall))
        # incremental frontier: mass of each (state, action) into mapped blocks, via predecessor lists
        self.pred = []
        self.mass = []
        for base in bases:
            pred: dict = {}
            for s in range(base.n_states):
                if base.terminal[s]:
                    continue
                for a, outs in base.actions[s].items():
                    for s2, t in outs.items():
                        pred.setdefault(s2, []).append((s, a, t))
            self.pred.append(pred)
            self.mass.append({})
        self._compat: dict = {}

    def fork(self) -> "_State":
        """An independent copy (rules found so far are shared; the mapping is copied)."""
        new = object.__new__(_State)
        new.__dict__.update(self.__dict__)
        new.h = [dict(h) for h in self.h]
        new.rules = dict(self.rules)
        new.states = list(self.states)
        new.mass = [{k: dict(v) for k, v in m.items()} for m in self.mass]
        return new

    def truncate(self, n: int) -> None:
        """Keep the first ``n`` abstract states only (undo the later steps)."""
        gone = {b.id for b in self.states[n:]}
        self.states = self.states[:n]
        for b in gone:
            self.rules.pop(b, None)
        old = self.h
        self.h = [dict() for _ in old]
        self.mass = [dict() for _ in old]
        for i, h in enumerate(old):
            for s, b in h.items():
                if b not in gone:
                    self.map(i, s, b)

    def map(self, i: int, s: int, b: str) -> None:
        """Map state ``s`` of policy ``i`` to ``b`` and update its predecessors' block masses."""
        self.h[i][s] = b
        mass = self.mass[i]
        for s0, a, t in self.pred[i].get(s, ()):
            m = mass.setdefault((s0, a), {})
            m[b] = m.get(b, 0.0) + t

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

    def scope(self, policies) -> tuple:
        """(rows, negatives sample order) of the states a rule for ``policies`` must tell apart."""
        key = tuple(sorted(policies))
        hit = self._scopes.get(key)
        if hit is None:
            keep = np.zeros(len(self.Xall), dtype=bool)
            for i in key:
                keep[self.offsets[i]:self.offsets[i + 1]] = True
            hit = self._scopes[key] = (key, np.flatnonzero(keep), self.order[keep[self.order]])
        return hit

    def induce(self, positives: np.ndarray, policies=None, start: int = 400, rounds: int = 6):
        """(rule, covered mask) for a global positive mask; cached on the positive set.

        The rule must hold on no other state of ``policies`` (default: all). Fitting a
        tree against every state each time is the search's main cost, so the negatives
        start as a fixed sample of ``start`` states and grow by every state a trial rule
        wrongly covers, until none is left (or, after ``rounds`` rounds, against all).
        """
        key, rows_all, order = self.scope(range(len(self.bases)) if policies is None else policies)
        ckey = (key, positives.tobytes())
        hit = self.cache.get(ckey)
        if hit is not None:
            return hit
        self.evaluations += 1
        sample = positives.copy()
        sample[order[:start]] = True
        names = self.space.names_
        rule = None
        X = self.Xall[rows_all]
        for r in range(rounds + 1):
            rows = np.flatnonzero(sample) if r < rounds else rows_all
            ind = RuleInducer(random_state=self.seed).fit(self.Xall[rows], positives[rows], features=self.space.features_)
            mask = np.zeros(len(self.Xall), dtype=bool)
            mask[rows_all] = ind.rule_.evaluate(X, names)
            wrong = mask & ~positives
            if not wrong.any():
                rule = ind.rule_
                break
            sample |= wrong
        out = (rule, mask) if rule is not None else (None, np.zeros_like(positives))
        self.cache[ckey] = out
        return out

    def frontier(self, i: int) -> dict:
        """Groups ``(action, signature) -> [state ids]`` of policy ``i``."""
        h, eps = self.h[i], self.eps
        groups: dict = {}
        for (s, a), mass in self.mass[i].items():
            if s in h or 1.0 - sum(mass.values()) > eps + TOL:
                continue
            sig = tuple(sorted((b, round(p, 9)) for b, p in mass.items()))
            groups.setdefault((a, sig), []).append(s)
        for v in groups.values():
            v.sort()
        return groups

    def candidates(self, in_play: list[int], groups: list[dict], max_solutions: int, scorer):
        """Solutions of the constraint problem with their scorer's bound, best bound first.

        With ``epsilon = 0`` the signatures must be equal, so the all-equal problem's
        solutions are exactly the groups every policy has; they are listed directly (the
        solver found the same ones, at 0.4 ms per solution on six policies). Otherwise
        python-constraint's ``BacktrackingSolver`` enumerates them under pairwise
        ``L∞ ≤ ε`` constraints.
        """
        if self.eps == 0.0:
            common = set.intersection(*[set(groups[i]) for i in in_play])
            sols = [{i: k for i in in_play} for k in sorted(common)[:max_solutions]]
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
        scored = [(scorer.bound({i: groups[i][sol[i]] for i in in_play}), sol) for sol in sols]
        scored.sort(key=lambda bs: (-bs[0], [bs[1][i] for i in in_play]))
        return scored

    def best(self, in_play: list[int], groups: list[dict], max_solutions: int, max_evaluations: int, scorer):
        best = None
        tried = 0
        for bound, sol in self.candidates(in_play, groups, max_solutions, scorer):
            if best is not None and bound <= best[0]:
                break
            if tried >= max_evaluations:
                break
            tried += 1
            pos = np.zeros(len(self.Xall), dtype=bool)
            for i in in_play:
                pos[self.offsets[i] + np.asarray(groups[i][sol[i]])] = True
            rule, mask = self.induce(pos, in_play)
            if rule is None:
                continue
            covered = {i: [s for s in groups[i][sol[i]] if mask[self.offsets[i] + s]] for i in in_play}
            if any(not covered[i] for i in in_play):
                continue
            score = scorer.gain(covered)
            if best is None or score > best[0]:
                best = (score, sol, rule, covered)
        return best, tried


def abstract_policies(policies, *, grammar="door", epsilon: float = 0.0, max_states: int | None = None,
                      seed: int = 0, max_solutions: int = 5000, max_evaluations: int = 25,
                      report_subsets: bool = True, scorer=None) -> SearchResult:
    """Abstract one general policy from several situation-specific ones.

    Parameters
    ----------
    policies : list
        Policy graphs, policy files, or prepared base policies.
    grammar : str, Path or Grammar
        The feature grammar; the feature space is fitted on the states of all policies.
    epsilon : float
        0 for a partial homomorphism (Def. 3), > 0 for an approximate one (Def. 4).
    max_states : int, optional
        Stop after this many non-goal abstract states.
    seed : int
        Seeds the rule inducer's trees.
    scorer : object, optional
        Values candidate extensions (see :class:`CoverageScore`, the default, and
        :class:`polhom_logic.utility.UtilityGain`, whose tasks must be these policies in
        this order).

    Returns
    -------
    SearchResult
    """
    if not 0 <= epsilon < 1:
        raise PolhomError(f"epsilon: expected a number in [0, 1), got {epsilon!r}")
    tic = time.perf_counter()
    bases = prepare(policies)
    if not bases:
        raise PolhomError("policies: expected at least one policy")
    if scorer is None:
        scorer = CoverageScore()
    elif hasattr(scorer, "check"):
        scorer.check(bases)
    obs = {k: np.concatenate([b.observations[k] for b in bases]) for k in bases[0].observations}
    space = FeatureSpace(grammar).fit(obs)
    st = _State(bases, space, float(epsilon), seed)
    st.grammar = grammar if isinstance(grammar, str) else space.grammar_.name

    goal_pos = np.concatenate([b.goal for b in bases])
    if not goal_pos.any():
        raise NoHomomorphism("the policies have no goal state")
    rule, mask = st.induce(goal_pos)
    if rule is None or not mask[goal_pos].all():
        raise NoHomomorphism("no single rule tells the goal states from the other states (C4 cannot hold)")
    st.rules[GOAL_ID] = rule
    st.states.append(AbstractState(GOAL_ID, None, {}, True))
    for i, b in enumerate(bases):
        for s in np.flatnonzero(b.goal):
            st.map(i, int(s), GOAL_ID)
    return _grow(st, list(range(len(bases))), scorer, [], tic, max_states=max_states, max_solutions=max_solutions,
                 max_evaluations=max_evaluations, report_subsets=report_subsets)


def continue_search(result: SearchResult, subset, *, scorer=None, max_states: int | None = None,
                    max_solutions: int = 5000, max_evaluations: int = 25, report_subsets: bool = True) -> SearchResult:
    """Carry the search of ``result`` on with a subset of its policies, from the shared prefix.

    ``subset`` lists policy indices (into the policies given to :func:`abstract_policies`)
    or names. The abstract states found so far are kept; new ones need only hold on the
    subset's policies, whose states alone their rules must tell apart. The general policy
    returned covers the subset's policies only.
    """
    if result.state is None:
        raise PolhomError("continue_search: the result carries no search state")
    st0 = result.state
    names = [b.name for b in st0.bases]
    idx = []
    for p in subset:
        if isinstance(p, str):
            if p not in names:
                raise PolhomError(f"subset: no policy named {p!r}; expected one of {names}")
            p = names.index(p)
        if not isinstance(p, (int, np.integer)) or not 0 <= p < len(names) or p not in result.in_play:
            raise PolhomError(f"subset: {p!r} is not a policy of this search (in play: {result.in_play})")
        idx.append(int(p))
    idx = sorted(set(idx))
    if not idx:
        raise PolhomError("subset: expected at least one policy")
    tic = time.perf_counter()
    st = st0.fork()
    scorer = scorer if scorer is not None else st0.scorer.fork()
    return _grow(st, idx, scorer, list(result.steps), tic, max_states=max_states,
                 max_solutions=max_solutions, max_evaluations=max_evaluations, report_subsets=report_subsets)


def _grow(st: _State, in_play: list[int], scorer, steps: list, tic: float, *, max_states, max_solutions,
          max_evaluations, report_subsets, patience: int = 10) -> SearchResult:
    """Grow the general policy over ``in_play`` while an extension raises the score.

    Each step takes the best candidate even when its score is not positive (a utility
    gain is ≤ 0 for the first step from the goal: an option reproducing one step saves
    no decision). The search stops when no extension exists, or when ``patience`` steps
    in a row have not raised the total score above its best, and then returns the
    prefix with the best total.
    """
    bases = st.bases
    stopped, subsets = "", []
    total = best_total = 0.0
    best_len, best_scorer = len(st.states), scorer.fork()
    while True:
        if max_states is not None and len(st.states) - 1 >= max_states:
            stopped = f"reached max_states = {max_states}"
            break
        if len(st.states) - best_len > patience:
            stopped = f"no extension raised the score in {patience} steps"
            break
        groups = [st.frontier(i) if i in in_play else {} for i in range(len(bases))]
        found, tried = st.best(in_play, groups, max_solutions, max_evaluations, scorer)
        if found is None:
            stopped = "no extension covers every policy in play"
            if report_subsets and len(in_play) > 1:
                subsets = _maximal_subsets(st, in_play, groups, max_solutions, max_evaluations, scorer)
            break
        score, sol, rule, covered = found
        bid = f"S{len(st.states)}"
        action = sol[in_play[0]][0]
        sigs = []
        for i in in_play:
            for s in covered[i]:
                sigs.append(dict(sol[i][1]))
                st.map(i, s, bid)
        scorer.commit(covered, action)
        keys = sorted({k for sg in sigs for k in sg})
        trans = {k: float(np.mean([sg.get(k, 0.0) for sg in sigs])) for k in keys}
        st.rules[bid] = rule
        st.states.append(AbstractState(bid, action, trans, False))
        total += score
        steps.append({"id": bid, "action": action, "rule": str(rule), "mapped": {bases[i].name: len(covered[i]) for i in in_play},
                      "candidates_tried": tried, "score": round(float(score), 9)})
        if total > best_total + TOL:
            best_total, best_len, best_scorer = total, len(st.states), scorer.fork()
    if best_len < len(st.states):
        # the last steps did not pay: return the best prefix
        drop = len(st.states) - best_len
        st.truncate(best_len)
        del steps[len(steps) - drop:]
        scorer, subsets = best_scorer, []
        stopped += f"; the last {drop} did not pay and were undone"
    st.scorer = scorer

    space = st.space
    ruleset = RuleSet.from_space(space, st.rules, title="general policy")
    mappings = []
    for i in in_play:
        b = bases[i]
        acts = sorted({a for s in range(b.n_states) for a in b.actions[s]})
        info = dict(b.info)
        info["live_states"] = int((~b.terminal).sum())
        info["states"] = b.n_states
        o = b.observations
        where = {s: (int(o["x"][s]), int(o["y"][s]), int(o["o"][s]), int(o["floor"][s])) for s in st.h[i]}
        mappings.append(PolicyMapping(b.name, dict(st.h[i]), {a: a for a in acts}, b.file, b.sha256, info, where))
    named = [[bases[i].name for i in sub] for sub in subsets]
    search = {"stopped": stopped, "steps": len(steps), "rule_evaluations": st.evaluations,
              "maximal_subsets": named, "features": len(space.features_), "scorer": type(scorer).__name__}
    gp = GeneralPolicy(list(st.states), ruleset, mappings, float(st.eps), st.grammar, search)
    return SearchResult(gp, steps, stopped, named, time.perf_counter() - tic, list(in_play), st)


def _maximal_subsets(st: _State, in_play, groups, max_solutions, max_evaluations, scorer) -> list:
    """The largest subsets of the policies in play for which some extension exists (maximal by inclusion)."""
    found: list[tuple] = []
    for size in range(len(in_play) - 1, 0, -1):
        for sub in combinations(in_play, size):
            if any(set(sub) <= set(f) for f in found):
                continue
            best, _ = st.best(list(sub), groups, max_solutions, max_evaluations, scorer)
            if best is not None:
                found.append(sub)
        if found and size == 1:
            break
    return [list(f) for f in found]
