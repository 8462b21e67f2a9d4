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
   instead (thesis Chapters 4–5). Candidates are tried in order of their scorer's bound (the score
   if every state of their groups were covered) and the search stops trying once no
   remaining candidate could beat the best found.

The search stops when no candidate covers every policy in play, or when no candidate's
score is positive (no extension raises utility); the result then says which maximal
subsets of policies could have gone on, and :func:`continue_search` carries a subset on
from the shared prefix (task-type identification, ``polhom_logic.utility``).

Label meaning stays out of the search: it decides with action names, outcome
distributions and feature matrices only. The raw ``x, y, o, floor`` of each mapped state
are copied into the skill file afterwards, for a reader of the mapping (region plots, the
thesis' Table 7.1), and play no part in any choice.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from itertools import combinations, count

import numpy as np

from .._text import counted
from ..exceptions import NoHomomorphism, ParameterError
from ..features import FeatureSpace
from ..rules import RuleSet
from ..rules.compiled import CompiledRules
from .base import check_converged, prepare
from .frontier import TOL, _State
from .general import GOAL_ID, AbstractState, GeneralPolicy, PolicyMapping
from .refine import widen_rules
from .scoring import CoverageScore, check_scorer

__all__ = ["abstract_policies", "continue_search", "SearchResult"]

log = logging.getLogger(__name__)
_BEFORE = count(1)     # tags the rows a continued search starts from (forks share their scope cache)


@dataclass
class SearchResult:
    """What :func:`abstract_policies` found and why it stopped.

    Parameters
    ----------
    general : GeneralPolicy
        The general policy of the policies in play.
    steps : list of dict
        One record per abstract state added: id, action, rule, states mapped per policy,
        candidates tried, score.
    stopped : str
        Why the search stopped.
    maximal_subsets : list of list of str
        Where no extension covered every policy: the largest subsets of policies that could
        go on (names), for :func:`continue_search`.
    seconds : float
    in_play : list of int
        Indices of the policies this general policy covers.
    _state : object
        The search's own state, for :func:`continue_search` (not a public field).

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> res = abstract_policies(load_reach_door_policies(), max_states=5)
    >>> len(res.general.states), res.stopped, res.in_play
    (6, 'reached max_states = 5', [0, 1])
    """

    general: GeneralPolicy
    steps: list = field(default_factory=list)
    stopped: str = ""
    maximal_subsets: list = field(default_factory=list)
    seconds: float = 0.0
    in_play: list = field(default_factory=list)      # indices of the policies this general policy covers
    _state: object = field(default=None, repr=False, compare=False)   # the search's own state, for continue_search

    @property
    def space(self):
        """The feature space the search fitted (shared by every search continued from it)."""
        return None if self._state is None else self._state.space

    @property
    def scorer(self):
        """The scorer as the search left it (its running total is the general policy's score)."""
        return None if self._state is None else self._state.scorer

    def uncovered(self) -> list[tuple]:
        """Per policy of the search: ``(base policy, uncovered live state ids, their feature rows)``.

        What the general policy leaves to be learned — e.g. for the conflicts between
        policies that identify task types (:func:`polhom_logic.utility.conflicts`).
        """
        if self._state is None:
            raise ParameterError("result: the search result carries no search state")
        st = self._state
        out = []
        for i, b in enumerate(st.bases):
            live = np.array([s for s in range(b.n_states) if not b.terminal[s] and s not in st.h[i]], dtype=np.int64)
            out.append((b, live, st.Xall[st.offsets[i] + live]))
        return out


def abstract_policies(policies, *, grammar="door", epsilon: float = 0.0, max_states: int | None = None,
                      seed: int = 0, max_solutions: int = 5000, max_evaluations: int = 25,
                      report_subsets: bool = True, scorer=None, allow_unconverged: bool = False,
                      widen: bool = False) -> SearchResult:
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
    max_solutions : int
        At most this many solutions of each step's constraint problem are listed.
    max_evaluations : int
        At most this many candidates get a rule induced per step (best bound first).
    report_subsets : bool
        Where the search stops for want of an extension covering every policy, find the
        maximal subsets that could go on (``SearchResult.maximal_subsets``).
    scorer : object, optional
        Values candidate extensions: a :class:`~polhom_logic.abstraction.scoring.Scorer`
        (:class:`~polhom_logic.abstraction.scoring.CoverageScore`, the default, or
        :class:`polhom_logic.utility.UtilityGain`, whose tasks must be these policies in
        this order).
    allow_unconverged : bool
        A policy its learner recorded as not converged is refused (a ``ParameterError``
        naming it) unless this is set; it is then listed in the skill's
        ``search["unconverged"]``.
    widen : bool
        Move every rule's bounds out to the nearest state of any of the policies it must keep
        excluding (:func:`~polhom_logic.abstraction.refine.widen_rules`: where each rule holds
        on the policies' states is unchanged). By default the trees' thresholds are kept,
        which stop where the training states end; a lattice
        (:func:`polhom_logic.utility.abstract_lattice`) always widens its rules once assembled.

    Returns
    -------
    SearchResult

    Raises
    ------
    NoHomomorphism
        When no rule tells the goal states from the others.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> res = abstract_policies(load_reach_door_policies(), max_states=3)
    >>> [(b.id, b.action) for b in res.general.states]
    [('goal', None), ('S1', 'FORWARD'), ('S2', 'FORWARD'), ('S3', 'FORWARD')]

    References
    ----------
    Rajendran (2009), Tables 6.1 and 6.2 (the search), Chapter 4 (Definitions 3 and 4).
    """
    if not 0 <= epsilon < 1:
        raise ParameterError(f"epsilon: expected a number in [0, 1), got {epsilon!r}")
    tic = time.perf_counter()
    bases = prepare(policies)
    if not bases:
        raise ParameterError("policies: expected at least one policy")
    unconverged = check_converged(bases, allow_unconverged)
    scorer = CoverageScore() if scorer is None else scorer
    check_scorer(scorer)
    scorer.check(bases)
    obs = {k: np.concatenate([b.observations[k] for b in bases]) for k in bases[0].observations}
    space = FeatureSpace(grammar).fit(obs)
    st = _State(bases, space, float(epsilon), seed, grammar if isinstance(grammar, str) else space.grammar_.name)
    st.unconverged = unconverged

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
    res = _grow(st, list(range(len(bases))), scorer, [], tic, max_states=max_states, max_solutions=max_solutions,
                max_evaluations=max_evaluations, report_subsets=report_subsets)
    if widen:
        res.general = widen_rules(res.general, bases, space)[0]
        res.seconds = time.perf_counter() - tic
    why = _nothing_covered(res.general, epsilon)
    if why:
        log.warning(why)
    return res


def _nothing_covered(general: GeneralPolicy, epsilon: float) -> str | None:
    """Why a general policy decides nowhere beyond the goal, with what to try; ``None`` if it decides somewhere.

    An exact homomorphism (``epsilon`` 0) of stochastic policies groups states only where
    their outcome distributions over abstract states agree exactly, which slips rarely
    allow; a stochastic and a deterministic policy never agree.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> res = abstract_policies(load_reach_door_policies(), max_states=3)
    >>> _nothing_covered(res.general, 0.0) is None
    True
    """
    cov = general.coverage()
    if any(c["mapped"] for c in cov):
        return None
    kinds = {m.name: m.info.get("stochastic") for m in general.mappings}
    stoch = [n for n, k in kinds.items() if k]
    det = [n for n, k in kinds.items() if k is False]
    head = ("the general policy covers no state beyond the goal" if len(cov) == 1 else
            f"the general policy of all {counted(len(cov), 'policy')} covers no state beyond the goal")
    if stoch and det:
        return (f"{head}: {', '.join(stoch)} {'is' if len(stoch) == 1 else 'are'} stochastic and {', '.join(det)} "
                f"deterministic, and no abstract state maps both kinds; abstract each kind on its own")
    if stoch and epsilon == 0:
        return (f"{head}: the policies are stochastic, and an exact homomorphism (epsilon=0) groups states only where "
                f"their outcome probabilities agree exactly; an approximate one allows for the slips, e.g. epsilon=0.2 "
                f"(the thesis' 80/20 dynamics)")
    return f"{head}: no rule over the grammar's features groups states that act alike; try another grammar"


def continue_search(result: SearchResult, subset, *, scorer=None, max_states: int | None = None,
                    max_solutions: int = 5000, max_evaluations: int = 25, report_subsets: bool = True,
                    batch: bool = False, foreign: bool = False) -> SearchResult:
    """Carry the search of ``result`` on with a subset of its policies, from the shared prefix.

    The abstract states found so far are kept; new ones need only hold on the subset's
    policies, whose states alone their rules must tell apart. The general policy returned
    covers the subset's policies only.

    Parameters
    ----------
    result : SearchResult
        A result of :func:`abstract_policies` or of this function.
    subset : list of int or str
        Policy indices (into the policies given to :func:`abstract_policies`) or names.
    scorer : object, optional
        Default: a fork of the scorer the search left.
    max_states : int, optional
        Stop when the general policy has this many non-goal abstract states in all.
    max_solutions, max_evaluations, report_subsets
        As for :func:`abstract_policies`.
    batch : bool
        Take, per step, every candidate tried whose states are disjoint from those taken
        and whose score is still positive (C5 holds as before); the lattice uses it for single policies.
    foreign : bool
        Each new rule must also fail on every state of the *other* policies where its action
        is not theirs (unless a rule found before holds there): the policies a lattice
        node was not fitted to meet its rules when the lattice runs as one option
        (:func:`polhom_logic.utility.abstract_lattice` sets it).

    Returns
    -------
    SearchResult

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> res = abstract_policies(load_reach_door_policies(), max_states=3)
    >>> more = continue_search(res, ["open_door0"], max_states=6)
    >>> len(more.general.states), [m.name for m in more.general.mappings]
    (7, ['open_door0'])
    """
    if result._state is None:
        raise ParameterError("result: the search result carries no search state to continue from")
    st0 = result._state
    names = [b.name for b in st0.bases]
    idx = []
    for p in subset:
        if isinstance(p, str):
            if p not in names:
                raise ParameterError(f"subset: no policy named {p!r}; expected one of {names}")
            p = names.index(p)
        if not isinstance(p, (int, np.integer)) or not 0 <= p < len(names) or p not in result.in_play:
            raise ParameterError(f"subset: {p!r} is not a policy of this search (in play: {result.in_play})")
        idx.append(int(p))
    idx = sorted(set(idx))
    if not idx:
        raise ParameterError("subset: expected at least one policy")
    tic = time.perf_counter()
    st = st0.fork()
    st.foreign = bool(foreign) and len(idx) < len(names)
    if st.foreign:
        st.before = _prefix_held(st0)
    scorer = scorer if scorer is not None else st0.scorer.fork()
    return _grow(st, idx, scorer, list(result.steps), tic, max_states=max_states,
                 max_solutions=max_solutions, max_evaluations=max_evaluations, report_subsets=report_subsets, batch=batch)


def _prefix_held(st: _State) -> tuple:
    """(tag, mask) of the rows where a rule of ``st``'s abstract states holds, computed once per search state.

    Every search continued from ``st`` with ``foreign`` starts from these rows (see
    :meth:`~polhom_logic.abstraction.fitting.RuleFitter.scope`): a lattice's single-policy
    searches share a few parents, so the parent's rules are evaluated on every state once,
    not once per child (at 80 policies that was 21 s of a 197 s profiled lattice).
    """
    ids = tuple(st.rules)
    hit = st.__dict__.get("_held")
    if hit is None or hit[0] != ids:
        held = CompiledRules.from_matrix_columns(dict(st.rules), st.space.names_).first_matrix(st.Xall) >= 0
        hit = st._held = (ids, (next(_BEFORE), held))
    return hit[1]


def _grow(st: _State, in_play: list[int], scorer, steps: list, tic: float, *, max_states, max_solutions,
          max_evaluations, report_subsets, patience: int = 10, batch: bool = False) -> SearchResult:
    """Grow the general policy over ``in_play`` while an extension raises the score.

    Each step takes the best candidate even when its score is not positive (a utility
    gain is ≤ 0 for the first step from the goal: an option reproducing one step saves
    no decision). The search stops when no extension exists, or when ``patience`` steps
    in a row have not raised the total score above its best, and then returns the
    prefix with the best total.

    With ``batch``, a step also takes every other candidate it tried whose states are
    disjoint from those taken and whose score, given those taken, is still positive.
    Their rules were each fitted against every other state in scope, so each holds on its
    own states only (C5 holds as before), and their signatures point into blocks mapped
    before the step; the order of the abstract states is then a step's, not one at a time.
    """
    bases = st.bases
    stopped, subsets = "", []
    total = best_total = 0.0
    best_len, best_scorer = len(st.states), scorer.fork()

    def take(score, sol, rule, covered):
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
        steps.append({"id": bid, "action": action, "rule": str(rule), "mapped": {bases[i].name: len(covered[i]) for i in in_play},
                      "candidates_tried": tried, "score": round(float(score), 9)})

    logged = len(st.states) - len(st.states) % 10
    while True:
        if max_states is not None and len(st.states) - 1 >= max_states:
            stopped = f"reached max_states = {max_states}"
            break
        if len(st.states) - best_len > patience:
            stopped = f"no extension raised the score in {patience} steps"
            break
        groups = [st.frontier(i) if i in in_play else {} for i in range(len(bases))]
        found, tried, others = st.best(in_play, groups, max_solutions, max_evaluations, scorer, keep_all=batch)
        if found is None:
            stopped = "no extension covers every policy in play"
            if report_subsets and len(in_play) > 1:
                subsets = _maximal_subsets(st, in_play, groups, max_solutions, max_evaluations, scorer)
            break
        take(*found)
        total += found.score
        used = {(i, s) for i in in_play for s in found.covered[i]}
        for cand in others:
            if cand is found or (max_states is not None and len(st.states) - 1 >= max_states):
                continue
            cov = cand.covered
            if any((i, s) in used for i in in_play for s in cov[i]):
                continue
            score = scorer.gain(cov)
            if score <= TOL:
                continue
            take(score, cand.solution, cand.rule, cov)
            total += score
            used.update((i, s) for i in in_play for s in cov[i])
        if total > best_total + TOL:
            best_total, best_len, best_scorer = total, len(st.states), scorer.fork()
        if len(st.states) >= logged + 10:                    # progress, for -v
            logged = len(st.states) - len(st.states) % 10
            log.info("  %s so far over %s (%.1f s)", counted(len(st.states), "abstract state"),
                     counted(len(in_play), "policy"), time.perf_counter() - tic)
    if best_len < len(st.states):
        # the last steps did not pay: return the best prefix
        drop = len(st.states) - best_len
        st.truncate(best_len)
        del steps[len(steps) - drop:]
        scorer, subsets = best_scorer, []
        stopped += f"; the last {drop} did not pay and were undone"
    st.scorer = scorer

    gp = _general_policy(st, in_play, steps, stopped, subsets)
    seconds = time.perf_counter() - tic
    log.info("general policy of %s: %s in %.1f s (%s)", counted(len(in_play), "policy"),
             counted(len(gp.states), "abstract state"), seconds, stopped)
    return SearchResult(gp, steps, stopped, gp.search["maximal_subsets"], seconds, list(in_play), st)


def _general_policy(st: _State, in_play: list[int], steps: list, stopped: str, subsets: list) -> GeneralPolicy:
    """The general policy a search state holds over ``in_play``: its abstract states, rules and each policy's mapping."""
    bases = st.bases
    space = st.space
    ruleset = RuleSet.from_space(space, st.rules, title="general policy")
    mappings = []
    for i in in_play:
        b = bases[i]
        acts = sorted({a for s in range(b.n_states) for a in b.actions[s]})
        info = dict(b.info)
        info["live_states"] = int((~b.terminal).sum())
        info["states"] = b.n_states
        # mapped states where the policy had several equally good actions (the search took one of them)
        info["tied_states"] = sum(1 for s in st.h[i] if len(b.actions[s]) > 1)
        where = {s: b.where(s) for s in st.h[i]}
        mappings.append(PolicyMapping(b.name, dict(st.h[i]), {a: a for a in acts}, b.file, b.sha256, info, where))
    named = [[bases[i].name for i in sub] for sub in subsets]
    search = {"stopped": stopped, "steps": len(steps), "rule_evaluations": st.evaluations,
              "maximal_subsets": named, "features": len(space.features_), "scorer": type(st.scorer).__name__,
              "ties": "where a policy has several equally good actions, the abstract action is the one its state's "
                      "frontier group was formed with (groups are (action, signature) pairs, tried best bound first, "
                      "then in sorted order); info.tied_states counts such mapped states per policy",
              "unconverged": [n for n in st.unconverged if n in {bases[i].name for i in in_play}]}
    return GeneralPolicy(list(st.states), ruleset, mappings, float(st.eps), st.grammar, search)


#: Within a support of at most this many policies whose whole set has no extension, every subset is
#: tried (largest first); in a larger one, one maximal subset is built greedily (see _maximal_subsets).
EXACT_SUPPORT = 12


def _supports(st: _State, in_play, groups) -> list[tuple]:
    """The policy sets of the largest compatible group choices: every subset with an extension lies in one.

    An extension for a subset picks one frontier group per policy, all of one action and,
    pairwise, of signatures within ε (equal at ε = 0). The choices form cliques of the
    graph whose nodes are ``(policy, group)`` and whose edges join compatible groups of
    different policies; a subset with an extension is inside the policy set of a maximal
    clique. At ε = 0 compatibility is equality, and the cliques are the groups themselves.
    Returned maximal by inclusion, each as a tuple in ``in_play``'s order.
    """
    order = {i: n for n, i in enumerate(in_play)}
    sets = set()
    if st.eps == 0.0:
        holders: dict = {}
        for i in in_play:
            for k in groups[i]:
                holders.setdefault(k, []).append(i)
        sets = {tuple(h) for h in holders.values()}
    else:
        import networkx as nx
        by_action: dict = {}
        for i in in_play:
            for k in groups[i]:
                by_action.setdefault(k[0], []).append((i, k))
        for nodes in by_action.values():
            g = nx.Graph()
            g.add_nodes_from(range(len(nodes)))
            g.add_edges_from((a, b) for a in range(len(nodes)) for b in range(a + 1, len(nodes))
                             if nodes[a][0] != nodes[b][0] and st.compatible(nodes[a][1], nodes[b][1]))
            for clique in nx.find_cliques(g):
                sets.add(tuple(sorted({nodes[c][0] for c in clique}, key=order.get)))
    return _maximal_first(sets, order)


def _maximal_first(sets, order: dict) -> list[tuple]:
    """The sets no other contains, largest first, then in ``order`` (as an enumeration of all subsets lists them)."""
    out: list[tuple] = []
    for t in sorted(set(sets), key=lambda t: (-len(t), [order[i] for i in t])):
        if not any(set(t) <= set(u) for u in out):
            out.append(t)
    return out


def _maximal_subsets(st: _State, in_play, groups, max_solutions, max_evaluations, scorer) -> list:
    """The largest subsets of the policies in play for which some extension exists (maximal by inclusion).

    Without enumerating the subsets of ``in_play``: each subset with an extension lies in
    a support (:func:`_supports`), so a support that has one is maximal, and only inside a
    support that has none (the whole set in play has none: the search stopped) are its
    subsets tried — all of them, largest first, in a support of at most
    :data:`EXACT_SUPPORT` policies; in a larger one a single maximal subset, grown a
    policy at a time in ``in_play``'s order. Listed largest first, then in ``in_play``'s
    order (as an enumeration of all subsets would list them).
    """
    order = {i: n for n, i in enumerate(in_play)}
    full = tuple(in_play)

    def extends(sub) -> bool:
        return st.best(list(sub), groups, max_solutions, max_evaluations, scorer).best is not None

    found: list[tuple] = []
    for support in _supports(st, in_play, groups):
        if support != full and extends(support):
            found.append(support)
        elif len(support) <= EXACT_SUPPORT:
            for size in range(len(support) - 1, 0, -1):
                for sub in combinations(support, size):
                    if not any(set(sub) <= set(f) for f in found) and extends(sub):
                        found.append(sub)
        else:
            grown: list = []
            for i in support:
                if extends(grown + [i]):
                    grown.append(i)
            if grown:
                found.append(tuple(grown))
    return [list(t) for t in _maximal_first(found, order)]
