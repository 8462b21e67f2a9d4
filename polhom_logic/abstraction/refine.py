"""Refining an assembled general policy against all its base policies: safe decisions, wider rules.

A general policy with a lattice decides by the most general node whose rule holds
(:attr:`~polhom_logic.abstraction.GeneralPolicy.decision_states`). Each node is found, and
verified, against its own policies only; at run time its rules also hold on states of
policies outside its subset, where its action may be wrong. Two passes over the feature
rows of *every* base policy's states fix what an option executes:

* :func:`secure_decisions` — wherever the assembled decision (the first non-goal rule that
  holds, at a state where the goal's rule does not) takes an action the base policy does not
  take, the deciding abstract state's rule gets literals that exclude that state and keep
  every state of its own node's policies where it held. Its node's own mapping and its own
  verification are untouched (only rows of foreign policies change); the next rule may then
  decide there, and the pass repeats until no decision on any base policy's state is wrong.
  Where no conjunction can exclude a wrong state (it lies inside its own states' bounds on
  every feature: mostly the same features as a state of its own, where the two policies
  act differently), the abstract state is removed from its node, with every state of the
  node that moves into it under ``T'`` (what is left stays closed under its transitions);
  a node left with no states and none below it is dropped.
* :func:`widen_rules` — every rule's thresholds are moved outwards to the nearest state of
  any base policy the rule must keep excluding (a side with none becomes unbounded, a
  literal with neither is dropped), so a rule fitted where the training maps end does not
  stop there. Where each rule holds on the base policies' states is unchanged, so no
  decision on them changes, and what :func:`secure_decisions` made safe stays safe.

Both return a new general policy and leave the given one as it was.

References
----------
S. Rajendran, *Autonomous abstraction of policies based on policy homomorphism*,
PhD thesis, UT Arlington, 2009: Section 6.1 (general policies over policy subsets),
Section 6.3 (rules of abstract states), Chapter 8 (abstraction at several levels).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..rules import Conjunction, Literal, Rule, RuleSet
from ..rules.compiled import CompiledRules, literal_interval
from ..rules.simplify import merge_intervals, name_literals, named_conditions
from .general import TOP, GeneralPolicy, _first_and_goal

__all__ = ["decided", "secure_decisions", "widen_rules"]


def decided(general: GeneralPolicy, X: np.ndarray, columns) -> tuple[np.ndarray, np.ndarray]:
    """Per feature row: the deciding non-goal abstract state (index into ``decision_states``, -1: none) and whether the goal's rule holds.

    This is what an option of ``general`` executes at a state whose features are the row.

    Parameters
    ----------
    general : GeneralPolicy
    X : ndarray, shape (n, n_features)
    columns : list of str
        The feature names of ``X``'s columns.

    Returns
    -------
    first : ndarray of int
    arrived : ndarray of bool

    Examples
    --------
    >>> from polhom_logic.abstraction import prepare
    >>> from polhom_logic.datasets import load_reach_door_policies, load_reach_door_skill
    >>> gp, base = load_reach_door_skill(), prepare(load_reach_door_policies())[0]
    >>> X = gp.ruleset.transform(base.observations)
    >>> first, arrived = decided(gp, X, [f.name for f in gp.ruleset.features])
    >>> bool(arrived[base.goal].all()), int(first[base.goal].max())
    (True, -1)
    """
    states = general.decision_states
    rules = {b.id: general.ruleset.rules[b.id] for b in states}
    goal = next(k for k, b in enumerate(states) if b.is_goal)
    first, arrived = _first_and_goal(CompiledRules.from_matrix_columns(rules, list(columns)), X, goal)
    return np.where(arrived, -1, first), arrived


def _node_policies(general: GeneralPolicy) -> tuple[list, dict]:
    """(node id of each decision state, node id -> its policies' names)."""
    pols = {TOP: {m.name for m in general.mappings}}
    pols.update({n.id: set(n.policies) for n in general.levels})
    return general.decision_nodes, pols


def _takes(general: GeneralPolicy, base) -> dict:
    """Abstract action -> bool per state: the policy takes an action ``g`` maps to it there."""
    m = next(m for m in general.mappings if m.name == base.name)
    out = {}
    for alpha, acts in m.inverse_g().items():
        out[alpha] = np.array([any(a in base.actions[s] for a in acts) for s in range(base.n_states)], dtype=bool)
    return out


def secure_decisions(general: GeneralPolicy, bases: list, space) -> tuple[GeneralPolicy, dict]:
    """Restrict rules until the assembled decision is one of the policy's actions at every base policy's state.

    Parameters
    ----------
    general : GeneralPolicy
        A general policy with a lattice (without one it is returned as it is: its single
        node's rule-based mapping is what the verifier checks).
    bases : list of BasePolicy
        Its base policies (every one of ``general.mappings``, by name).
    space : FeatureSpace
        The fitted feature space of the search (its features may enter the rules).

    Returns
    -------
    GeneralPolicy
    report : dict
        ``rounds``, ``restricted`` (abstract states given literals), ``literals`` (added),
        ``pruned`` (abstract states removed), ``dropped`` (nodes left empty and removed),
        ``wrong_before`` (states of base policies where the assembled decision was wrong).

    Examples
    --------
    >>> from polhom_logic.abstraction import prepare
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> from polhom_logic.utility import abstract_lattice
    >>> res = abstract_lattice(load_reach_door_policies(), max_states=15)
    >>> res.general.search["secured"]["dropped"]
    []
    """
    report = {"rounds": 0, "restricted": [], "literals": 0, "pruned": 0, "dropped": [], "wrong_before": None}
    if not general.levels:
        report["wrong_before"] = 0
        return general, report
    by_name = {b.name: b for b in bases}
    bases = [by_name[m.name] for m in general.mappings]
    cols = list(space.names_)
    Xs = [space.transform(b.observations) for b in bases]
    Xall = np.vstack(Xs)
    offsets = np.cumsum([0] + [len(X) for X in Xs])
    distinct, back = np.unique(Xall, axis=0, return_inverse=True)
    back = back.ravel()
    integer = np.all(np.isnan(Xall) | (Xall == np.round(Xall)), axis=0)
    boolean = np.array([f.kind == "boolean" for f in space.features_])
    takes = [_takes(general, b) for b in bases]
    rules = dict(general.ruleset.rules)
    levels = list(general.levels)
    restricted: set = set()
    while True:
        gp = replace(general, levels=levels, ruleset=RuleSet(general.ruleset.features, rules, general.ruleset.attributes,
                                                              general.ruleset.title))
        states = gp.decision_states
        owner, pols = _node_policies(gp)
        wrong: dict = {}
        prefer: dict = {}
        n_wrong = 0
        every, _ = decided(gp, distinct, cols)       # the rules compiled once, on each distinct feature row once
        every = every[back]
        for i, b in enumerate(bases):
            first = every[offsets[i]:offsets[i + 1]]
            live = (first >= 0) & ~b.terminal & ~b.goal
            for s in np.flatnonzero(live):
                k = int(first[s])
                if b.name in pols[owner[k]]:
                    continue                       # its own node's verification covers it
                takes_k = takes[i].get(states[k].action)
                right = takes_k is not None and bool(takes_k[s])
                (prefer if right else wrong).setdefault(k, []).append((i, int(s)))
                n_wrong += not right
        if report["wrong_before"] is None:
            report["wrong_before"] = n_wrong
        if not wrong:
            break
        report["rounds"] += 1
        prune: set = set()
        for k, rows in wrong.items():
            b = states[k]
            own = pols[owner[k]]
            held = [CompiledRules.from_matrix_columns({b.id: rules[b.id]}, cols).holds_matrix(X)[:, 0]
                    if base.name in own else None for base, X in zip(bases, Xs)]
            M = np.vstack([X[h] for X, h in zip(Xs, held) if h is not None])
            N = np.array([Xs[i][s] for i, s in rows])
            P = np.array([Xs[i][s] for i, s in prefer.get(k, [])]).reshape(-1, Xall.shape[1])
            lits, left = _separate(M, N, P, cols, integer, boolean)
            if left:
                prune.add(b.id)
                continue
            rules[b.id] = Rule(tuple(Conjunction(tuple(merge_intervals(t.literals + tuple(lits)))) for t in rules[b.id].terms))
            restricted.add(b.id)
            report["literals"] += len(lits)
        if prune:
            levels, gone = _prune(levels, prune)
            for bid in gone:
                rules.pop(bid, None)
            report["pruned"] += len(gone)
    emptied = {n.id for n in levels if not n.states}
    for n in reversed(levels):                     # an empty node with no node below it goes
        if n.id in emptied and any(c.parent == n.id and c.id not in emptied for c in levels):
            emptied.discard(n.id)
    report["dropped"] = [n.id for n in levels if n.id in emptied]
    levels = [n for n in levels if n.id not in emptied]
    gp = replace(gp, levels=levels)
    report["restricted"] = sorted(restricted)
    ruleset = RuleSet.from_space(space, {b.id: rules[b.id] for b in gp.decision_states}, title=general.ruleset.title)
    search = dict(general.search)
    search["secured"] = report
    return replace(general, levels=levels, ruleset=ruleset, search=search), report


def _prune(levels: list, remove: set) -> tuple[list, set]:
    """The lattice nodes without the abstract states in ``remove`` and every node state that moves into one under ``T'``.

    States are found backwards from the goal, so a state moves only into states found
    before it: what is left of each node is still closed under its transitions, and the
    states it mapped to a removed abstract state are left out of its mapping.
    """
    gone = set(remove)
    grew = True
    while grew:
        grew = False
        for n in levels:
            for b in n.states:
                if b.id not in gone and any(t in gone for t in b.transitions):
                    gone.add(b.id)
                    grew = True
    out = []
    for n in levels:
        h = {nm: {s: a for s, a in hm.items() if a not in gone} for nm, hm in n.h.items()}
        where = {nm: {s: w for s, w in n.where.get(nm, {}).items() if s in h[nm]} for nm in h}
        out.append(replace(n, states=[b for b in n.states if b.id not in gone], h=h, where=where))
    return out, gone


def _separate(M, N, P, cols, integer, boolean) -> tuple[list, bool]:
    """Literals that hold on every row of ``M`` and fail on every row of ``N`` (greedy), and whether some row of ``N`` is left.

    Each literal is a bound on one feature just short of the nearest row it excludes (the
    most general such bound); the one excluding most of the remaining ``N`` is taken
    first, then the one excluding fewest of ``P`` (rows better kept), then the first feature.
    """
    lo = M.min(axis=0) if len(M) else np.full(N.shape[1], np.inf)
    hi = M.max(axis=0) if len(M) else np.full(N.shape[1], -np.inf)
    left = np.ones(len(N), dtype=bool)
    keep = np.ones(len(P), dtype=bool)
    lits = []
    while left.any():
        R = N[left]
        with np.errstate(invalid="ignore"):
            up, down = R > hi, R < lo
        c_up, c_down = up.sum(axis=0), down.sum(axis=0)
        best = max(c_up.max(), c_down.max())
        if best == 0:
            break
        choices = []
        for side, c, mask in (("up", c_up, up), ("down", c_down, down)):
            for j in np.flatnonzero(c == best):
                v = R[mask[:, j], j]
                thr = float(v.min()) if side == "up" else float(v.max())
                cost = int(((P[keep, j] >= thr) if side == "up" else (P[keep, j] <= thr)).sum()) if len(P) else 0
                choices.append((cost, int(j), side, thr))
        cost, j, side, thr = min(choices, key=lambda c: (c[0], c[1], c[2] != "up"))
        name = cols[j]
        if boolean[j]:
            lits.append(Literal(name, "is", side == "down"))
        else:
            lits.append(Literal(name, "<" if side == "up" else ">", thr, bool(integer[j])))
        with np.errstate(invalid="ignore"):
            out = (N[:, j] >= thr) if side == "up" else (N[:, j] <= thr)
            left &= ~out
            if len(P):
                keep &= ~((P[:, j] >= thr) if side == "up" else (P[:, j] <= thr))
    return lits, bool(left.any())


def widen_rules(general: GeneralPolicy, bases: list, space) -> tuple[GeneralPolicy, dict]:
    """Move every rule's bounds out to the nearest base-policy state it must keep excluding.

    For each rule and each feature it bounds, the states of every base policy that satisfy
    the rule's other literals but not this one are the *blockers*; each side of the
    feature's interval moves to just short of the nearest blocker on that side, or is
    dropped where there is none (a literal bounded on neither side is dropped). The
    grammar's guards (``guard`` in a grammar file) are kept: they exclude nothing on the
    training states by design. Where every rule holds on the base policies' states is
    unchanged, so no decision on them changes.

    Parameters
    ----------
    general : GeneralPolicy
    bases : list of BasePolicy
        Every base policy whose states the rules must keep telling apart (the skill's).
    space : FeatureSpace
        The fitted feature space of the search.

    Returns
    -------
    GeneralPolicy
    report : dict
        ``widened`` (bounds moved or dropped), ``dropped_literals``, ``rules`` (rules changed).

    Examples
    --------
    >>> from polhom_logic.abstraction import abstract_policies, prepare
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> bases = prepare(load_reach_door_policies())
    >>> res = abstract_policies(bases, max_states=10)
    >>> wide, rep = widen_rules(res.general, bases, res.space)
    >>> before = res.general.ruleset.evaluate(bases[0].observations)
    >>> after = wide.ruleset.evaluate(bases[0].observations)
    >>> all((before[k] == after[k]).all() for k in before)
    True
    >>> str(res.general.ruleset.rules["S7"]), str(wide.ruleset.rules["S7"])
    ('|DTR| = 0 ∧ DTB ≤ -7 ∧ IGR', '|DTR| = 0 ∧ DTB ≤ -7 ∧ IGR')
    """
    cols = list(space.names_)
    index = {c: j for j, c in enumerate(cols)}
    # a bound moves to the nearest blocker's value on each side: states with equal feature rows block alike,
    # so each row is read once (many policies of one kind share most rows: 21% are distinct at 160 policies)
    X = np.unique(np.vstack([space.transform(b.observations) for b in bases]), axis=0)
    columns = _SortedColumns(X)
    boolean = {f.name: f.kind == "boolean" for f in space.features_}
    guards = set(space.grammar_.guards)
    report = {"widened": 0, "dropped_literals": 0, "rules": 0}
    rules, conditions = {}, named_conditions(space.features_)
    nonneg = {f.name for f in space.features_ if f.kind == "number" and f.expr.is_nonnegative}
    for b in general.decision_states:
        rule = general.ruleset.rules[b.id]
        terms = []
        for term in rule.terms:
            # a never-negative feature's "= 0" is the bound "≤ 0" it was found as: widened (and counted) as that
            lits = [Literal(x.feature, "<=", 0, True) if x.op == "==" and x.value == 0 and x.feature in nonneg else x
                    for x in merge_intervals(term.literals) or term.literals]
            new, stats = _widen_term_sorted(lits, columns, index, rule, boolean, guards)
            terms.append(Conjunction(tuple(name_literals(new, space.features_, conditions))))   # as the search wrote it
            report["widened"] += stats[0]
            report["dropped_literals"] += stats[1]
        new_rule = Rule(tuple(terms))
        report["rules"] += new_rule != rule
        rules[b.id] = new_rule
    ruleset = RuleSet.from_space(space, rules, title=general.ruleset.title)
    search = dict(general.search)
    search["widened"] = report
    return replace(general, ruleset=ruleset, search=search), report


def _widen_term(lits: list, X, index, target, boolean, guards=()) -> tuple[list, tuple]:
    """One conjunction widened feature by feature (in its order); (literals, (bounds moved, literals dropped)).

    A grammar's guard (``guard IGR``: a room-aware condition) is kept as it is: it excludes
    nothing on the training states by design, and is there to stop the rule beyond them.
    """
    feats, cur = _by_feature(lits)
    moved = dropped = 0

    def passes(f):
        ok = np.ones(X.shape[0], dtype=bool)
        for lit in cur[f]:
            ok &= lit.evaluate(X[:, index[f]])
        return ok

    ok = {f: passes(f) for f in feats}
    fails = sum((~ok[f]).astype(np.int32) for f in feats) if feats else np.zeros(X.shape[0], dtype=np.int32)
    for f in feats:
        if f in guards:
            continue
        others = (fails - (~ok[f])) == 0
        col = X[:, index[f]]
        blockers = others & ~target
        v = col[blockers]
        merged, m = _widened(f, cur[f], v, boolean)
        if merged is None:
            continue
        moved += m
        dropped += not merged
        cur[f] = merged
        new_ok = passes(f)
        fails += (~new_ok).astype(np.int32) - (~ok[f]).astype(np.int32)
        ok[f] = new_ok
    return [lit for f in feats for lit in cur[f]], (moved, dropped)


class _SortedColumns:
    """Every state's feature columns, each sorted once: the rows where a feature's literals hold are one slice."""

    def __init__(self, X: np.ndarray):
        self.X = np.asfortranarray(X)           # column by column: a column's rows are gathered from one run
        self._sorted: dict = {}
        self._rows: dict = {}        # (column, interval) -> rows: rules share many literals (guards, small distances)

    def sorted(self, j: int) -> tuple:
        hit = self._sorted.get(j)
        if hit is None:
            order = np.argsort(self.X[:, j], kind="stable")
            hit = self._sorted[j] = (self.X[order, j], order)
        return hit

    def rows(self, j: int, lits) -> tuple:
        """The rows where every literal of ``lits`` (all on column ``j``) holds, and their slice of the sorted column."""
        lo, hi = -np.inf, np.inf
        for lit in lits:
            a, b = literal_interval(lit)
            lo, hi = max(lo, a), min(hi, b)
        hit = self._rows.get((j, lo, hi))
        if hit is None:
            vals, order = self.sorted(j)
            a, b = int(np.searchsorted(vals, lo, "left")), int(np.searchsorted(vals, hi, "right"))   # NaN sorts last: never in
            hit = self._rows[(j, lo, hi)] = (order[a:max(a, b)], (a, max(a, b)))
        return hit


def _all_hold(lits, col: np.ndarray) -> np.ndarray:
    """Where every literal of ``lits`` (all on the feature whose values are ``col``) holds."""
    ok = np.ones(len(col), dtype=bool)
    for lit in lits:
        ok &= lit.evaluate(col)
    return ok


def _widen_term_sorted(lits: list, columns: _SortedColumns, index, rule: Rule, boolean, guards=()) -> tuple[list, tuple]:
    """:func:`_widen_term` (the same literals and counts) reading only the states that could block each bound.

    A feature's blockers satisfy every other feature's literals, so they lie in the sorted
    slice of the most selective other feature; only those states are evaluated. A
    one-feature conjunction that is its rule's only term is blocked by every state outside
    its own slice.
    """
    X = columns.X
    feats, cur = _by_feature(lits)
    moved = dropped = 0
    for f in feats:
        if f in guards:
            continue
        j = index[f]
        others = [g for g in feats if g != f and cur[g]]        # a dropped feature constrains nothing
        if others:
            slices = [(columns.rows(index[g], cur[g])[0], g) for g in others]
            cand, first = min(slices, key=lambda t: len(t[0]))
            for _, g in slices:
                if g != first:
                    cand = cand[_all_hold(cur[g], X[cand, index[g]])]
            col = X[cand, j]
            if len(rule.terms) == 1:     # the term holds where the rule does (widening keeps that): so f decides
                v = col[~_all_hold(cur[f], col)]
            else:
                held = np.zeros(len(cand), dtype=bool)
                for term in rule.terms:
                    ok = np.ones(len(cand), dtype=bool)
                    for lit in term.literals:
                        ok &= lit.evaluate(X[cand, index[lit.feature]])
                    held |= ok
                v = col[~held]
        elif len(rule.terms) == 1:
            vals, _ = columns.sorted(j)
            a, b = columns.rows(j, cur[f])[1]
            v = np.concatenate([vals[:a], vals[b:]])
        else:
            v = X[~rule.evaluate(X, index), j]
        merged, m = _widened(f, cur[f], v, boolean)
        if merged is None:
            continue
        moved += m
        dropped += not merged
        cur[f] = merged
    return [lit for f in feats for lit in cur[f]], (moved, dropped)


def _by_feature(lits: list) -> tuple[list, dict]:
    """The features a conjunction reads, in order of first use, and each one's literals."""
    feats = list(dict.fromkeys(lit.feature for lit in lits))
    return feats, {f: [lit for lit in lits if lit.feature == f] for f in feats}


def _widened(f: str, old: list, v: np.ndarray, boolean) -> tuple[list | None, int]:
    """Feature ``f``'s literals ``old`` widened against the blocker values ``v``; (literals or ``None`` to keep ``old``, sides moved)."""
    if np.isnan(v).any():
        return None, 0                                    # a NaN is excluded only by a literal: keep it
    if boolean[f] or old[0].boolean:
        return (None, 0) if len(v) else ([], 0)           # nothing for it to exclude: dropped
    return _widen_interval(f, old, v)


def _widen_interval(f: str, old: list, v: np.ndarray) -> tuple[list, int]:
    """A number feature's literals moved out to just short of the blocker values ``v`` on each side; (literals, sides moved)."""
    integer = any(lit.integer for lit in old)
    lower = [lit for lit in old if lit.op in (">", ">=", "==")]
    low_ok = np.ones(len(v), dtype=bool)
    for lit in lower:
        low_ok &= (v > lit.value) if lit.op == ">" else (v >= lit.value)
    below, above = v[~low_ok], v[low_ok]            # every blocker fails one side of f's interval
    new = []
    if len(below):
        new.append(Literal(f, ">", float(below.max()), integer))
    if len(above):
        new.append(Literal(f, "<", float(above.min()), integer))
    merged = merge_intervals(new) if new else []

    def sides(lits):
        low = [str(x) for x in lits if x.op in (">", ">=", "==")]
        return low, [str(x) for x in lits if x.op in ("<", "<=", "==")]

    moved = sum(a != b for a, b in zip(sides(old), sides(merged)))
    return merged, moved
