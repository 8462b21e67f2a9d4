"""Rule induction for the abstraction search: the rule of a candidate abstract state, fitted against every
state it must keep out.

A :class:`RuleFitter` holds the base policies' feature rows and what fitting learns once and reuses:
each scope's rows (the states a rule must tell apart), each scope's matrix prepared for the tree
fits, each feature column sorted (to find where a trial rule holds by binary search), and each
positive set's rule. Every search continued from one shares its fitter; what differs between them
(the rows the rules of their shared prefix already decide) is passed in.

References
----------
S. Rajendran, *Autonomous abstraction of policies based on policy homomorphism*,
PhD thesis, UT Arlington, 2009: Section 6.3 (rules by decision-tree induction).
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from .._arrays import distinct_rows, sorted_columns, sorted_unique
from ..features import FeatureSpace
from ..kernels.rules import rows_where_distinct
from ..rules import Conjunction, Literal, Rule, RuleInducer
from ..rules.compiled import literal_arrays
from ..rules.simplify import name_literals, named_conditions
from .base import BasePolicy

__all__ = ["RuleFitter"]

#: How many scopes' prepared feature matrices a fitter keeps (see ``RuleFitter._whole``).
WHOLE_KEPT = 8


class RuleFitter:
    """The rules of candidate abstract states over ``bases``' states in ``space``'s features.

    Parameters
    ----------
    bases : list of BasePolicy
    space : FeatureSpace
        Fitted; its features are the rules' vocabulary.
    seed : int
        Seeds the fixed sample each rule's negatives start from, and the trees.

    Examples
    --------
    >>> import numpy as np
    >>> from polhom_logic.abstraction import prepare
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> from polhom_logic.features import FeatureSpace
    >>> bases = prepare(load_reach_door_policies())
    >>> space = FeatureSpace("door").fit({k: np.concatenate([b.observations[k] for b in bases]) for k in bases[0].observations})
    >>> fitter = RuleFitter(bases, space, seed=0)
    >>> goals = np.concatenate([b.goal for b in bases])
    >>> rule, covered, fitted = fitter.induce(goals, None, 400, 6, None, (0, np.zeros(len(goals), dtype=bool)))
    >>> bool((covered == goals).all()), fitted
    (True, 1)
    """

    def __init__(self, bases: list[BasePolicy], space: FeatureSpace, seed: int):
        self.bases, self.space, self.seed = bases, space, seed
        self.offsets = np.cumsum([0] + [b.n_states for b in bases])
        self.Xall = np.vstack([space.transform(b.observations) for b in bases])
        self.cache: dict = {}            # (scope key, positive rows) -> (rule, rows it holds on)
        self._scopes: dict = {}
        self._wrong: dict = {}           # (policy, action) -> its live states where it does not take the action
        # scope key -> its states' features, prepared once for the tree fits; the most recently used
        # WHOLE_KEPT only: a lattice's searches each use a few scopes of their own, which would otherwise
        # pile up (480 MB of a 40-policy lattice's 1.2 GB)
        self._whole: OrderedDict = OrderedDict()
        # a fixed sample of states to start each rule's negatives from (see induce)
        self.order = np.random.default_rng(seed).permutation(len(self.Xall))
        self.col_index = {n: j for j, n in enumerate(space.names_)}
        self.guards = [(n, self.col_index[n]) for n in space.grammar_.guards if n in self.col_index]
        self.conditions = named_conditions(space.features_)
        self._distinct = None            # the distinct feature rows, their sorted columns and rows: made on first use
        self._whole_prepared = None      # every state's features as the tree reads them (ranks too), made on first fit
        self._by_column = None           # Xall column by column (where a rule holds is checked a column at a time)

    def __getstate__(self) -> dict:
        """What a worker process needs: the feature matrix in its other layouts is rebuilt there on first use."""
        state = dict(self.__dict__)
        state["_whole_prepared"] = state["_by_column"] = state["_distinct"] = None
        return state

    def scope(self, policies, action, before) -> tuple:
        """(key, mask, rows, negatives sample order) of the states a rule for ``policies`` must tell apart.

        With ``action``, the states of the other base policies where a rule taking it would
        be wrong (live, not a goal, and the policy does not take ``action`` there) are in
        scope too: a lattice node decides on every policy's states, not only its own. Of
        those, the ones where a rule of the states this search continued from holds are
        left out: there an earlier abstract state decides (or the goal's rule ends the option).
        """
        pols = tuple(sorted(policies))
        foreign = [i for i in range(len(self.bases)) if i not in pols]
        key = (pols, action if foreign and action is not None else None)
        if key[1] is not None:
            key += (before[0],)
        hit = self._scopes.get(key)
        if hit is None:
            keep = np.zeros(len(self.Xall), dtype=bool)
            for i in pols:
                keep[self.offsets[i]:self.offsets[i + 1]] = True
            if key[1] is not None:
                for i in foreign:                 # less the rows an earlier abstract state decides (or the goal's ends)
                    part = slice(self.offsets[i], self.offsets[i + 1])
                    keep[part] = self._wrong_for(i, action) & ~before[1][part]
            hit = self._scopes[key] = (key, keep, np.flatnonzero(keep), self.order[keep[self.order]])
        return hit

    def _wrong_for(self, i: int, action) -> np.ndarray:
        """Policy ``i``'s live non-goal states where it does not take ``action`` (made once per policy and action:
        every scope of every lattice node asks it of every other policy)."""
        hit = self._wrong.get((i, action))
        if hit is None:
            b = self.bases[i]
            hit = self._wrong[(i, action)] = np.array(
                [not b.terminal[s] and not b.goal[s] and action not in b.actions[s] for s in range(b.n_states)], dtype=bool)
        return hit

    def induce(self, positives: np.ndarray, policies, start: int, rounds: int, action, before):
        """(rule, covered mask, fits made: 0 or 1) for a global positive mask; cached on the positive set.

        The rule must hold on no other state of ``policies`` (default: all), nor — given the
        candidate's ``action`` — on a state of another base policy where that action is not
        the policy's (see :meth:`scope`). Fitting a
        tree against every state each time is the search's main cost, so the negatives
        start as a fixed sample of ``start`` states and grow by every state a trial rule
        wrongly covers, until none is left (or, after ``rounds`` rounds, against all).
        Where a trial rule holds is found through sorted feature columns (its most
        selective literal first), so a check costs the rows the rule nearly holds on,
        not every state. A scope of at most ``3 * start`` states (one policy, say; ``6 * start``
        with the other policies' states it must keep out) is
        fitted whole at once: sampling would save no fit there.
        """
        key, in_scope, rows_all, order = self.scope(range(len(self.bases)) if policies is None else policies, action, before)
        pos_idx = np.flatnonzero(positives)
        ckey = (key, pos_idx.tobytes())
        hit = self.cache.get(ckey)
        fitted = hit is None
        if fitted:
            hit = self.cache[ckey] = self._induce(positives, pos_idx, in_scope, rows_all, order[:start], rounds, key)
        rule, rows = hit
        mask = np.zeros(len(self.Xall), dtype=bool)
        mask[rows] = True
        return rule, mask, int(fitted)

    def _induce(self, positives, pos_idx, in_scope, rows_all, first, rounds, key):
        rows = sorted_unique(pos_idx, first)
        small = len(rows_all) <= (6 if key[1] is not None else 3) * len(first)
        for r in range(rounds + 1):
            if r == rounds or small:
                rows = rows_all
                whole = self._whole.get(key)
                if whole is None:    # a scope fitted whole is fitted many times: its matrix is prepared once
                    whole = self._whole[key] = self._prepared(rows_all)
                    if len(self._whole) > WHOLE_KEPT:
                        self._whole.popitem(last=False)
                else:
                    self._whole.move_to_end(key)
                X, prepared = whole
            else:
                X, prepared = self._prepared(rows)
            ind = RuleInducer(random_state=self.seed).fit(X, positives[rows], features=self.space.features_,
                                                          check_input=False, prepared=prepared)
            held = self._holds(ind.rule_, in_scope, rows_all)
            wrong = held[~positives[held]]
            if not len(wrong):
                return self._guarded(ind.rule_, held), held
            if len(rows) == len(rows_all):      # fitted against every state already: a refit would be the same tree
                break
            rows = sorted_unique(rows, wrong)
        return None, np.zeros(0, dtype=np.intp)

    def _prepared(self, rows: np.ndarray) -> tuple:
        """The features of ``rows`` and :meth:`RuleInducer.prepare` of them, cut from every state's (prepared once)."""
        if self._whole_prepared is None:
            self._whole_prepared = RuleInducer.prepare(self.Xall)
        X = self.Xall[rows]
        return X, RuleInducer.prepare(X, self._whole_prepared, rows)

    def _guarded(self, rule: Rule, held: np.ndarray) -> Rule:
        """``rule`` in the grammar's names, with the guards that hold on every state it holds on conjoined.

        A threshold literal that states a named feature's condition is written as the name
        (``DTB ≤ -1`` as ``AFHG``: the same condition on every integer state,
        :func:`~polhom_logic.rules.simplify.name_literals`). A guard (``guard IGR`` in a
        grammar: a room-aware condition, say) changes nothing on the policies the rule was
        found for — it holds wherever the rule does — but keeps the rule from holding beyond
        it in a new world (through a wall, in another room).
        """
        feats = self.space.features_
        terms = [Conjunction(tuple(name_literals(t.literals, feats, self.conditions))) for t in rule.terms]
        lits = [Literal(name, "is", True) for name, j in self.guards
                if len(held) and bool(np.all(self.Xall[held, j] > 0.5))]
        terms = [Conjunction(t.literals + tuple(l for l in lits if l not in t.literals)) for t in terms]
        return Rule(tuple(terms))

    def _holds(self, rule: Rule, in_scope: np.ndarray, scope_rows: np.ndarray) -> np.ndarray:
        """Sorted row indices (within ``in_scope``, whose rows are ``scope_rows``) where ``rule`` holds.

        Each conjunction is checked on the distinct feature rows its most selective literal
        admits (a binary search on that feature's sorted column; the states of similar worlds
        share most rows: 21% of them are distinct at 160 generated policies), each row that
        holds giving its states in scope, or on the scope's rows if they are fewer, in one
        compiled call (:func:`~polhom_logic.kernels.rows_where_distinct`).
        """
        if self._by_column is None:
            self._by_column = np.asfortranarray(self.Xall)
        if self._distinct is None:
            first, ptr, members = distinct_rows(self.Xall)
            U = self.Xall[first]
            self._distinct = (np.asfortranarray(U), *sorted_columns(U), ptr, members)
        U, vals, order, ptr, members = self._distinct
        parts = []
        for term in rule.terms:
            if not term.literals:
                parts.append(np.flatnonzero(in_scope))
                continue
            parts.append(rows_where_distinct(self._by_column, U, vals, order, ptr, members, in_scope, scope_rows,
                                             *literal_arrays(term.literals, self.col_index)))
        return sorted_unique(*parts) if parts else np.zeros(0, dtype=np.intp)
