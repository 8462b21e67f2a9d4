"""Simplifying rules: intervals per feature, integer awareness, implied literals, sympy for the logic.

* Literals on one feature merge into one interval; on an integer feature the bounds
  become closed integer bounds (``DTF > 1.5 ∧ DTF ≤ 2.5`` is ``DTF = 2``), and an
  interval holding one integer is written as an equality.
* A literal whose removal leaves the rule's value unchanged on every training state is
  implied by the others and dropped (``training=`` gives the states; without it only
  the interval work is done).
* The boolean structure of a union of conjunctions goes through sympy's
  ``simplify_logic`` when it has at most 8 atoms; with more, ``force=True`` must be
  given — sympy would otherwise skip the minimisation silently.

Interval work is done here, not by sympy: measured in this project, sympy's
``simplify()`` and ``as_set()`` took 40–130 ms on a five-literal conjunction and did not
find ``x = 2``; plain bound tracking takes well under a millisecond.

Examples
--------
>>> from polhom_logic.rules import Literal, Rule, simplify_rule
>>> raw = Rule.conjunction([Literal("DTF", ">", 1, True), Literal("DTF", "<=", 2, True),
...                         Literal("ADFG", ">", 4, True), Literal("ADFG", "<=", 5, True),
...                         Literal("ALHG", "is", False)])
>>> str(simplify_rule(raw))
'DTF = 2 ∧ ADFG = 5 ∧ ¬ALHG'
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import sympy
from sympy.logic.boolalg import simplify_logic

from ..exceptions import RuleError
from ..kernels.rules import implied_literals
from .compiled import literal_arrays
from .model import Conjunction, Literal, Rule, boolean_of

__all__ = ["simplify_conjunction", "simplify_rule", "merge_intervals", "named_conditions", "name_literals"]

SIMPLIFY_LOGIC_MAX_ATOMS = 8


def merge_intervals(literals) -> list[Literal] | None:
    """Merge literals feature by feature into intervals; ``None`` if the conjunction is unsatisfiable.

    Features keep the order of their first literal.

    Parameters
    ----------
    literals : iterable of Literal

    Returns
    -------
    list of Literal or None

    Examples
    --------
    >>> from polhom_logic.rules import Literal
    >>> [str(l) for l in merge_intervals([Literal("DTF", "<=", 3.0, True), Literal("DTF", "<=", 2.0, True)])]
    ['DTF ≤ 2']
    >>> merge_intervals([Literal("DTF", "<=", 1.0, True), Literal("DTF", ">", 2.0, True)]) is None
    True
    """
    order: list[str] = []
    lo: dict = {}
    hi: dict = {}
    boolv: dict = {}
    integer: dict = {}
    for lit in literals:
        f = lit.feature
        if f not in order:
            order.append(f)
        if lit.boolean:
            if f in boolv and boolv[f] != bool(lit.value):
                return None
            boolv[f] = bool(lit.value)
            continue
        integer[f] = integer.get(f, False) or lit.integer
        v = float(lit.value)
        if lit.op in (">", ">=", "=="):
            cand = (v, lit.op == ">")  # (bound, strict)
            cur = lo.get(f)
            if cur is None or cand[0] > cur[0] or (cand[0] == cur[0] and cand[1]):
                lo[f] = cand
        if lit.op in ("<", "<=", "=="):
            cand = (v, lit.op == "<")
            cur = hi.get(f)
            if cur is None or cand[0] < cur[0] or (cand[0] == cur[0] and cand[1]):
                hi[f] = cand
    out: list[Literal] = []
    for f in order:
        if f in boolv:
            out.append(Literal(f, "is", boolv[f]))
            if f in lo or f in hi:
                raise RuleError(f"feature {f!r} is used both as a boolean and as a number")
            continue
        a, b = lo.get(f), hi.get(f)
        if integer.get(f):
            # closed integer bounds: the least integer above a lower bound, the greatest below an upper one
            ia = None if a is None else (math.floor(a[0]) + 1 if a[1] else math.ceil(a[0]))
            ib = None if b is None else (math.ceil(b[0]) - 1 if b[1] else math.floor(b[0]))
            if ia is not None and ib is not None:
                if ia > ib:
                    return None
                if ia == ib:
                    out.append(Literal(f, "==", ia, True))
                    continue
            if ia is not None:
                out.append(Literal(f, ">=", ia, True))
            if ib is not None:
                out.append(Literal(f, "<=", ib, True))
            continue
        if a is not None and b is not None:
            if a[0] > b[0] or (a[0] == b[0] and (a[1] or b[1])):
                return None
            if a[0] == b[0]:
                out.append(Literal(f, "==", a[0]))
                continue
        if a is not None:
            out.append(Literal(f, ">" if a[1] else ">=", a[0]))
        if b is not None:
            out.append(Literal(f, "<" if b[1] else "<=", b[0]))
    return out


def _drop_implied(literals: list[Literal], X: np.ndarray, columns) -> list[Literal]:
    """Drop literals (last first) whose removal keeps the conjunction's value on every row of ``X``
    (compiled: :func:`~polhom_logic.kernels.implied_literals`)."""
    idx = columns if isinstance(columns, dict) else {name: i for i, name in enumerate(columns)}
    missing = next((lit.feature for lit in literals if lit.feature not in idx), None)
    if missing is not None:
        raise RuleError(f"rule uses feature {missing!r}, which the feature matrix lacks")
    if not literals:
        return []
    keep = implied_literals(np.asarray(X, dtype=np.float64), *literal_arrays(literals, idx))
    return [lit for lit, k in zip(literals, keep) if k]


def simplify_conjunction(conj: Conjunction, *, training: tuple | None = None) -> Conjunction | None:
    """Interval-merge a conjunction and (given ``training=(X, columns)``) drop implied literals.

    Parameters
    ----------
    conj : Conjunction
    training : (X, columns), optional
        Training states; a literal is dropped only where that keeps the conjunction's value
        on every one of them.

    Returns
    -------
    Conjunction or None
        ``None`` when the conjunction can never hold.

    Examples
    --------
    >>> from polhom_logic.rules import Literal
    >>> from polhom_logic.rules.model import Conjunction
    >>> str(simplify_conjunction(Conjunction((Literal("DTF", "<=", 3.0, True), Literal("DTF", "<=", 2.0, True)))))
    'DTF ≤ 2'
    """
    merged = merge_intervals(conj.literals)
    if merged is None:
        return None
    if training is not None:
        X, columns = training
        merged = _drop_implied(merged, np.asarray(X, dtype=float), columns)
    return Conjunction(tuple(merged))


def simplify_rule(rule: Rule, *, training: tuple | None = None, force: bool = False) -> Rule:
    """Simplify every term, then minimise the union's boolean structure with sympy.

    Parameters
    ----------
    rule : Rule
    training : (X, columns), optional
        Training states; implied literals are dropped only where this keeps the
        rule's value on every one of them.
    force : bool
        Allow ``simplify_logic`` on more than 8 atoms (it is exponential in the atoms).

    Returns
    -------
    Rule

    Raises
    ------
    RuleError
        When the union has more than 8 atoms and ``force`` is not set.

    Examples
    --------
    >>> from polhom_logic.rules import Literal, Rule
    >>> from polhom_logic.rules.model import Conjunction
    >>> a, b = Literal("DTF", "<=", 2.0, True), Literal("AFHG", "is", True)
    >>> str(simplify_rule(Rule((Conjunction((a, b)), Conjunction((a,))))))      # (a ∧ b) ∨ a = a
    'DTF ≤ 2'
    """
    terms = []
    for t in rule.terms:
        s = simplify_conjunction(t, training=training)
        if s is not None and s not in terms:
            terms.append(s)
    if len(terms) <= 1:
        return Rule(tuple(terms))
    atoms: dict[Literal, sympy.Symbol] = {}
    for t in terms:
        for lit in t.literals:
            atoms.setdefault(lit, sympy.Symbol(f"a{len(atoms)}"))
    if len(atoms) > SIMPLIFY_LOGIC_MAX_ATOMS and not force:
        raise RuleError(f"the rule's union has {len(atoms)} atoms; sympy's simplify_logic minimises only up to "
                        f"{SIMPLIFY_LOGIC_MAX_ATOMS} unless forced: pass force=True (cost grows exponentially)")
    expr = boolean_of(terms, atoms.__getitem__)
    simple = simplify_logic(expr, form="dnf", force=force)
    back = {v: k for k, v in atoms.items()}
    out_terms = []
    for disj in (simple.args if isinstance(simple, sympy.Or) else (simple,)):
        if disj is sympy.true:
            return Rule((Conjunction(()),))
        lits = disj.args if isinstance(disj, sympy.And) else (disj,)
        conj_lits = []
        for a in lits:
            if isinstance(a, sympy.Not):  # cannot arise from a positive DNF; kept for safety
                raise RuleError("simplify_logic produced a negated atom; the rule is not monotone in its literals")
            conj_lits.append(back[a])
        # keep the literals in the order they first appeared
        order = {lit: i for i, lit in enumerate(atoms)}
        out_terms.append(Conjunction(tuple(sorted(conj_lits, key=order.get))))
    return Rule(tuple(out_terms))


# ------------------------------------------------------------------ named conditions
_INF = math.inf


@lru_cache(maxsize=1024)
def _linear(expr) -> tuple | None:
    """An integer-valued ``expr`` as ``(key, sign, c)``: ``expr = sign * e + c``, ``e`` without a constant term.

    ``key`` names ``e``; of ``e`` and ``-e`` the one sympy sorts first is ``e``, so a
    feature and its negation (``DTF``, ``DTB``) share it. ``None`` when sympy cannot show
    ``expr`` takes integer values. Cached: one expansion per feature expression.
    """
    d = sympy.expand(expr)
    if d.is_integer is not True:
        return None
    c, e = d.as_coeff_Add()
    if e == 0 or not c.is_integer:
        return None
    neg = sympy.expand(-e)
    if sympy.default_sort_key(neg) < sympy.default_sort_key(e):
        return sympy.srepr(neg), -1, int(c)
    return sympy.srepr(e), 1, int(c)


def _interval(lin: tuple | None, rel: str, k: int) -> tuple | None:
    """``expr rel k`` for ``expr`` of :func:`_linear` form ``lin`` as ``(key, lo, hi)``: ``lo <= e <= hi``."""
    if lin is None:
        return None
    key, sign, c = lin
    t = k - c                                   # sign * e  rel  t
    lo, hi = {">": (t + 1, _INF), ">=": (t, _INF), "<": (-_INF, t - 1), "<=": (-_INF, t), "==": (t, t)}[rel]
    return (key, lo, hi) if sign == 1 else (key, -hi, -lo)


_RELATIONS = {sympy.StrictGreaterThan: ">", sympy.GreaterThan: ">=", sympy.StrictLessThan: "<",
              sympy.LessThan: "<=", sympy.Equality: "=="}


def named_conditions(features) -> dict:
    """The named boolean features that state an integer condition, by that condition.

    A named boolean feature such as ``AFHG = DTF > 0`` over integer-valued attributes is
    the condition ``DTF ≥ 1``; a threshold literal that states the same condition (``DTB ≤
    -1``, ``DTF > 0.5``) can be written as the name (:func:`name_literals`).

    Parameters
    ----------
    features : list of Feature
        A fitted feature space's ``features_``.

    Returns
    -------
    dict
        ``(expression, lo, hi)`` -> feature name, the first named feature of each condition.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> from polhom_logic.features import FeatureSpace, observations
    >>> from polhom_logic.domain import door_binding
    >>> w = GridWorld("e1_four_rooms")
    >>> space = FeatureSpace("door").fit(observations(w.attributes, door_binding(w.grid, 0)))
    >>> sorted(named_conditions(space.features_).values())
    ['AFHG', 'ALHG', 'FADA', 'GCTO']
    """
    out: dict = {}
    for f in features:
        rel = _RELATIONS.get(type(f.expr))
        if f.kind != "boolean" or not f.named or rel is None:
            continue
        cond = _interval(_linear(f.expr.lhs - f.expr.rhs), rel, 0)
        if cond is not None:
            out.setdefault(cond, f.name)
    return out


def name_literals(literals, features, conditions: dict | None = None) -> list[Literal]:
    """Write each threshold literal that states a named feature's condition as that feature (or its negation).

    The two are the same condition on every integer state, not only on the states a rule
    was fitted to: both sides are reduced to ``lo ≤ e ≤ hi`` for one integer-valued sympy
    expression ``e`` (the literal on ``DTB = −DTF`` with ``DTB ≤ −1`` is ``DTF ≥ 1``, which
    is ``AFHG = DTF > 0``), so a rule's value never changes. A name already in the
    conjunction is not repeated. A bound ``≤ 0`` on a feature sympy shows is never
    negative (``|DTR|``, ``ADFG``) is the equality ``= 0``.

    Parameters
    ----------
    literals : iterable of Literal
    features : list of Feature
        The features the literals name (a fitted space's ``features_``).
    conditions : dict, optional
        :func:`named_conditions` of ``features`` (computed when not given).

    Returns
    -------
    list of Literal

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> features = load_reach_door_skill().ruleset.features      # a fitted door space's, as a skill keeps them
    >>> lits = [Literal("ADFG", "<=", 1, True), Literal("DTB", "<=", -1, True), Literal("DTL", ">", 0, True)]
    >>> [str(l) for l in name_literals(lits, features)]
    ['ADFG ≤ 1', 'AFHG', 'ALHG']
    """
    conditions = named_conditions(features) if conditions is None else conditions
    by_name = {f.name: f for f in features}
    out: list[Literal] = []
    for lit in literals:
        new = _named(lit, by_name.get(lit.feature), conditions)
        if new not in out:
            out.append(new)
    return out


def _threshold(lit: Literal) -> tuple | None:
    """A threshold literal on an integer feature as ``(op, k)``: ``op`` one of ``<=``, ``>=``, ``==``, ``k`` an int."""
    v = lit.value
    if lit.op == "==":
        return ("==", int(v)) if float(v).is_integer() else None
    if lit.op in ("<=", "<"):
        return "<=", math.floor(v) if lit.op == "<=" else math.ceil(v) - 1
    return ">=", math.ceil(v) if lit.op == ">=" else math.floor(v) + 1


def _named(lit: Literal, f, conditions: dict) -> Literal:
    """``lit`` as the named feature (or its negation) that states its condition; ``lit`` itself if none does."""
    if f is None or lit.boolean or not lit.integer or f.kind != "number":
        return lit
    th = _threshold(lit)
    if th == ("<=", 0) and f.expr.is_nonnegative:           # |DTR| ≤ 0 on a feature that is never negative: |DTR| = 0
        return Literal(lit.feature, "==", 0, True)
    cond = None if th is None else _interval(_linear(f.expr), *th)
    if cond is None:
        return lit
    if cond in conditions:
        return Literal(conditions[cond], "is", True)
    e, lo, hi = cond            # a half-line's complement is the other half-line
    comp = (e, -_INF, lo - 1) if hi == _INF else (e, hi + 1, _INF) if lo == -_INF else None
    return Literal(conditions[comp], "is", False) if comp in conditions else lit
