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
   Solutions are enumerated with ``getSolutionIter``.
3. **Rule.** For a solution, the union of its groups are the positives and every other
   state of every policy the negatives; :class:`~polhom_logic.rules.RuleInducer` finds one
   conjunction. The states it covers form the candidate abstract state, which must take
   states from every policy in play. Because the rule holds on no other training state,
   each mapped state satisfies its own rule and no other (C5) by construction, and
   growing backwards makes every abstract state reach the goal (C4).
4. **Score** — states newly covered (the utility stage replaces it). Candidates are
   tried in order of their groups' size and the search stops trying once no remaining
   candidate could beat the best found.

The search stops when no candidate covers every policy in play; the result then says
which maximal subsets of policies could have gone on.

Label meaning stays out of the search: it sees action names, outcome distributions and
feature matrices, never the grid.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from itertools import combinations

import numpy as np
from constraint import AllEqualConstraint, BacktrackingSolver, Problem

from ..exceptions import NoHomomorphism, PolhomError
from ..features import FeatureSpace
from ..rules import Rule, RuleInducer, RuleSet
from .base import BasePolicy, prepare
from .general import GOAL_ID, AbstractState, GeneralPolicy, PolicyMapping

__all__ = ["abstract_policies", "SearchResult"]

TOL = 1e-9


@dataclass
class SearchResult:
    """What :func:`abstract_policies` found and why it stopped."""

    general: GeneralPolicy
    steps: list = field(default_factory=list)
    stopped: str = ""
    maximal_subsets: list = field(default_factory=list)
    seconds: float = 0.0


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

    def induce(self, positives: np.ndarray, start: int = 400, rounds: int = 6):
        """(rule, covered mask) for a global positive mask; cached on the positive set.

        The rule must hold on no other state of any policy. Fitting a tree against every
        state each time is the search's main cost, so the negatives start as a fixed
        sample of ``start`` states and grow by every state a trial rule wrongly covers,
        until none is left (or, after ``rounds`` rounds, against all of them).
        """
        key = positives.tobytes()
        hit = self.cache.get(key)
        if hit is not None:
            return hit
        self.evaluations += 1
        sample = positives.copy()
        sample[self.order[:start]] = True
        names = self.space.names_
        rule = None
        for r in range(rounds + 1):
            rows = np.flatnonzero(sample) if r < rounds else np.arange(len(self.Xall))
            ind = RuleInducer(random_state=self.seed).fit(self.Xall[rows], positives[rows], features=self.space.features_)
            mask = ind.rule_.evaluate(self.Xall, names)
            wrong = mask & ~positives
            if not wrong.any():
                rule = ind.rule_
                break
            sample |= wrong
        out = (rule, mask) if rule is not None else (None, np.zeros_like(positives))
        self.cache[key] = out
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

    def candidates(self, in_play: list[int], groups: list[dict], max_solutions: int):
        """Solutions of the constraint problem, largest first."""
        problem = Problem(BacktrackingSolver())
        # prune the domains before the solver sees them: with epsilon = 0 a value must occur in every
        # policy (signatures must be equal); otherwise its action must
        if self.eps == 0.0:
            common = set.intersection(*[set(groups[i]) for i in in_play])
            keep = {i: common for i in in_play}
        else:
            acts = set.intersection(*[{k[0] for k in groups[i]} for i in in_play])
            keep = {i: {k for k in groups[i] if k[0] in acts} for i in in_play}
        for i in in_play:
            dom = sorted(keep[i], key=lambda k: (-len(groups[i][k]), k))
            if not dom:
                return []
            problem.addVariable(i, dom)
        if self.eps == 0.0:
            # equal signatures and one action: the same value everywhere (forward checking prunes at once)
            if len(in_play) > 1:
                problem.addConstraint(AllEqualConstraint(), in_play)
        else:
            for i, j in combinations(in_play, 2):
                problem.addConstraint(self.compatible, (i, j))
        sols = []
        for sol in problem.getSolutionIter():
            sols.append(sol)
            if len(sols) >= max_solutions:
                break
        sols.sort(key=lambda sol: (-sum(len(groups[i][sol[i]]) for i in in_play), [sol[i] for i in in_play]))
        return sols

    def best(self, in_play: list[int], groups: list[dict], max_solutions: int, max_evaluations: int):
        best = None
        tried = 0
        for sol in self.candidates(in_play, groups, max_solutions):
            bound = sum(len(groups[i][sol[i]]) for i in in_play)
            if best is not None and bound <= best[0]:
                break
            if tried >= max_evaluations:
                break
            tried += 1
            pos = np.zeros(len(self.Xall), dtype=bool)
            for i in in_play:
                pos[self.offsets[i] + np.asarray(groups[i][sol[i]])] = True
            rule, mask = self.induce(pos)
            if rule is None:
                continue
            covered = {i: [s for s in groups[i][sol[i]] if mask[self.offsets[i] + s]] for i in in_play}
            if any(not covered[i] for i in in_play):
                continue
            score = sum(len(v) for v in covered.values())
            if best is None or score > best[0]:
                best = (score, sol, rule, covered)
        return best, tried


def abstract_policies(policies, *, grammar="door", epsilon: float = 0.0, max_states: int | None = None,
                      seed: int = 0, max_solutions: int = 5000, max_evaluations: int = 25,
                      report_subsets: bool = True) -> SearchResult:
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
    obs = {k: np.concatenate([b.observations[k] for b in bases]) for k in bases[0].observations}
    space = FeatureSpace(grammar).fit(obs)
    st = _State(bases, space, float(epsilon), seed)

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

    in_play = list(range(len(bases)))
    steps, stopped, subsets = [], "", []
    while True:
        if max_states is not None and len(st.states) - 1 >= max_states:
            stopped = f"reached max_states = {max_states}"
            break
        groups = [st.frontier(i) if i in in_play else {} for i in range(len(bases))]
        found, tried = st.best(in_play, groups, max_solutions, max_evaluations)
        if found is None:
            stopped = "no extension covers every policy in play"
            if report_subsets and len(in_play) > 1:
                subsets = _maximal_subsets(st, in_play, groups, max_solutions, max_evaluations)
            break
        score, sol, rule, covered = found
        bid = f"S{len(st.states)}"
        action = sol[in_play[0]][0]
        sigs = []
        for i in in_play:
            for s in covered[i]:
                sigs.append(dict(sol[i][1]))
                st.map(i, s, bid)
        keys = sorted({k for sg in sigs for k in sg})
        trans = {k: float(np.mean([sg.get(k, 0.0) for sg in sigs])) for k in keys}
        st.rules[bid] = rule
        st.states.append(AbstractState(bid, action, trans, False))
        steps.append({"id": bid, "action": action, "rule": str(rule), "mapped": {bases[i].name: len(covered[i]) for i in in_play},
                      "candidates_tried": tried})

    ruleset = RuleSet.from_space(space, st.rules, title="general policy")
    mappings = []
    for i, b in enumerate(bases):
        acts = sorted({a for s in range(b.n_states) for a in b.actions[s]})
        info = dict(b.info)
        info["live_states"] = int((~b.terminal).sum())
        info["states"] = b.n_states
        o = b.observations
        where = {s: (int(o["x"][s]), int(o["y"][s]), int(o["o"][s]), int(o["floor"][s])) for s in st.h[i]}
        mappings.append(PolicyMapping(b.name, dict(st.h[i]), {a: a for a in acts}, b.file, b.sha256, info, where))
    search = {"stopped": stopped, "steps": len(steps), "rule_evaluations": st.evaluations,
              "maximal_subsets": [[bases[i].name for i in sub] for sub in subsets], "features": len(space.features_)}
    gp = GeneralPolicy(st.states, ruleset, mappings, float(epsilon), grammar if isinstance(grammar, str) else space.grammar_.name, search)
    return SearchResult(gp, steps, stopped, [[bases[i].name for i in sub] for sub in subsets], time.perf_counter() - tic)


def _maximal_subsets(st: _State, in_play, groups, max_solutions, max_evaluations) -> list:
    """The largest subsets of the policies in play for which some extension exists (maximal by inclusion)."""
    found: list[tuple] = []
    for size in range(len(in_play) - 1, 0, -1):
        for sub in combinations(in_play, size):
            if any(set(sub) <= set(f) for f in found):
                continue
            best, _ = st.best(list(sub), groups, max_solutions, max_evaluations)
            if best is not None:
                found.append(sub)
        if found and size == 1:
            break
    return [list(f) for f in found]
