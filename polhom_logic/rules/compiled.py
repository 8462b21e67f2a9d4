"""Rules compiled once: a rule matrix evaluated in one vectorised pass, for one state or many.

A :class:`CompiledRules` turns a :class:`~polhom_logic.rules.RuleSet` into

* the features, evaluated for many states at once over numpy columns (the feature
  space's compiled function, :func:`polhom_logic.features.space.feature_matrix`), and
  for a single state over Python scalars by one function ``sympy.lambdify`` makes on
  first use (``math``, with dummy symbol names, so no name from a file reaches
  generated code);
* every literal of every rule as an interval ``lo ≤ x[col] ≤ hi`` (strict bounds moved
  to the next float, ``is True`` as ``> 0.5``), each literal tagged with its
  conjunction and each conjunction with its rule.

A conjunction holds where none of its literals fails; a rule where one of its
conjunctions holds. For a batch both steps are one matrix product.

Examples
--------
>>> import numpy as np
>>> from polhom_logic.rules import Literal, Rule
>>> rules = {"a": Rule.conjunction([Literal("DTF", "==", 2, True), Literal("ALHG", "is", False)]),
...          "b": Rule.conjunction([Literal("DTF", "<", 2, True)])}
>>> c = CompiledRules.from_matrix_columns(rules, ["DTF", "ALHG"])
>>> c.holds_matrix(np.array([[2.0, 0.0], [1.0, 1.0], [2.0, 1.0]])).tolist()
[[True, False], [False, True], [False, False]]
>>> c.holds_vector(np.array([2.0, 0.0])).tolist()
[True, False]
>>> c.first_vector(np.array([1.0, 1.0]))
1
"""

from __future__ import annotations

import math

import numpy as np
import sympy

from .._arrays import sorted_columns
from ..exceptions import RuleError
from ..features.observe import missing_hint
from ..features.space import _free
from ..kernels import first_rule, first_rules, first_rules_sorted

__all__ = ["CompiledRules", "literal_interval", "literal_arrays"]

#: :meth:`CompiledRules.first_matrix` goes through sorted columns where rows x conjunctions exceed this (the
#: same answer). Around it the two take the same time (an E1 skill's 1,806 conjunctions over 1,692-27,072 rows:
#: 2-43 ms either way); far above it the sorted path wins (48k rules over 124k rows: 9.0 -> 1.8 s).
SORTED_ABOVE = 20_000_000


def literal_interval(lit) -> tuple[float, float]:
    """``(lo, hi)`` with ``lo ≤ x ≤ hi`` exactly where the literal holds on a finite float ``x`` (NaN: never).

    Parameters
    ----------
    lit : Literal

    Returns
    -------
    tuple of float

    Examples
    --------
    >>> from polhom_logic.rules import Literal
    >>> literal_interval(Literal("DTF", "<=", 2.0, True))
    (-inf, 2.0)
    """
    op = lit.op          # one branch per call: the search asks this of a million literals
    if op == "is":
        return _ABOVE_HALF if lit.value else _HALF_OR_BELOW
    v = float(lit.value)
    if op == "<=":
        return (-math.inf, v)
    if op == ">=":
        return (v, math.inf)
    if op == "==":
        return (v, v)
    if op == "<":
        return (-math.inf, math.nextafter(v, -math.inf))
    if op == ">":
        return (math.nextafter(v, math.inf), math.inf)
    raise RuleError(f"literal on {lit.feature!r}: unknown operator {op!r}")


_ABOVE_HALF = (math.nextafter(0.5, math.inf), math.inf)
_HALF_OR_BELOW = (-math.inf, 0.5)



def literal_arrays(literals, columns) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The columns and :func:`literal_interval` bounds of a conjunction's literals, as the kernels read them.

    Parameters
    ----------
    literals : sequence of Literal
    columns : list of str or dict of str to int
        The feature matrix's column names (or name -> column).

    Returns
    -------
    col : ndarray of int
    lo, hi : ndarray of float

    Examples
    --------
    >>> from polhom_logic.rules import Literal
    >>> col, lo, hi = literal_arrays([Literal("DTF", "<=", 2.0, True)], ["ADFG", "DTF"])
    >>> col.tolist(), lo.tolist(), hi.tolist()
    ([1], [-inf], [2.0])
    """
    idx = columns if isinstance(columns, dict) else {n: i for i, n in enumerate(columns)}
    bounds = [literal_interval(lit) for lit in literals]
    return (np.array([idx[lit.feature] for lit in literals], dtype=np.intp),
            np.array([b[0] for b in bounds], dtype=np.float64), np.array([b[1] for b in bounds], dtype=np.float64))

class CompiledRules:
    """Named rules over named feature columns, compiled to interval arrays (see the module docstring).

    Parameters
    ----------
    rules : dict of str to Rule
        The rules, in the order their results are reported.
    columns : list of str
        The feature names, in the order of the feature vector or matrix columns.
    features : list of Feature, optional
        The features' expressions, in ``columns`` order; needed by :meth:`features_one`
        (see :meth:`from_ruleset`).

    Examples
    --------
    >>> import numpy as np
    >>> from polhom_logic.rules import Literal, Rule
    >>> c = CompiledRules({"near": Rule.conjunction([Literal("DTF", "<=", 2.0, True)])}, ["DTF"])
    >>> c.holds_matrix(np.array([[1.0], [3.0]]))[:, 0].tolist(), c.first_vector(np.array([1.0]))
    ([True, False], 0)
    """

    def __init__(self, rules: dict, columns: list, features: list | None = None):
        self.names = list(rules)
        self.columns = list(columns)
        index = {c: j for j, c in enumerate(self.columns)}
        cols, lo, hi, lit_term, term_rule = [], [], [], [], []
        for r_i, rid in enumerate(self.names):
            for term in rules[rid].terms:
                t_i = len(term_rule)
                term_rule.append(r_i)
                for lit in term.literals:
                    if lit.feature not in index:
                        raise RuleError(f"rule {rid!r} uses feature {lit.feature!r}, which the feature columns lack")
                    a, b = literal_interval(lit)
                    cols.append(index[lit.feature])
                    lo.append(a)
                    hi.append(b)
                    lit_term.append(t_i)
        self.col = np.array(cols, dtype=np.intp)
        self.lo = np.array(lo, dtype=np.float64)
        self.hi = np.array(hi, dtype=np.float64)
        self.lit_term = np.array(lit_term, dtype=np.intp)
        self.term_rule = np.array(term_rule, dtype=np.intp)
        self.term_ptr = np.searchsorted(self.lit_term, np.arange(len(term_rule) + 1)).astype(np.intp)
        n_rules = len(self.names)
        # literals are grouped by conjunction and conjunctions by rule, in order: a conjunction fails
        # where any of its literals fails, a rule holds where any of its conjunctions holds (segment
        # reductions over the columns; empty segments are set apart, as reduceat does not skip them)
        self._empty_term = np.diff(self.term_ptr) == 0
        self._rule_ptr = np.searchsorted(self.term_rule, np.arange(n_rules + 1)).astype(np.intp)
        self._no_term = np.diff(self._rule_ptr) == 0
        self.features = features
        self._one = None
        self.symbols = [] if features is None else sorted({s for f in features for s in _free(f.expr)}, key=lambda s: s.name)

    @classmethod
    def from_ruleset(cls, ruleset) -> "CompiledRules":
        """Compile a :class:`~polhom_logic.rules.RuleSet`: its rules over its features."""
        return cls(ruleset.rules, [f.name for f in ruleset.features], list(ruleset.features))

    @classmethod
    def from_matrix_columns(cls, rules: dict, columns: list) -> "CompiledRules":
        """Compile rules over an already computed feature matrix's columns (no feature functions)."""
        return cls(rules, columns)

    # ---------------------------------------------------------------- evaluation
    def holds_matrix(self, X: np.ndarray) -> np.ndarray:
        """Boolean ``(n_states, n_rules)``: each rule on each row of the feature matrix ``X``."""
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != len(self.columns):
            raise RuleError(f"X: expected a feature matrix with {len(self.columns)} columns, got shape {X.shape}")
        n, n_terms = X.shape[0], len(self.term_rule)
        if not n_terms:
            return np.zeros((n, len(self.names)), dtype=bool)
        # one padding column each, so that every segment start is a valid index
        vals = X[:, self.col]
        fails = np.zeros((n, len(self.col) + 1), dtype=bool)
        fails[:, :-1] = ~((vals >= self.lo) & (vals <= self.hi))
        term_ok = np.ones((n, n_terms + 1), dtype=bool)
        term_ok[:, :-1] = ~np.logical_or.reduceat(fails, self.term_ptr[:-1], axis=1)
        term_ok[:, :-1][:, self._empty_term] = True
        term_ok[:, -1] = False
        out = np.logical_or.reduceat(term_ok, self._rule_ptr[:-1], axis=1)
        out[:, self._no_term] = False
        return out

    def holds_vector(self, x: np.ndarray) -> np.ndarray:
        """Boolean ``(n_rules,)``: each rule on one feature vector ``x``."""
        vals = x[self.col]
        failed = self.lit_term[~((vals >= self.lo) & (vals <= self.hi))]
        term_ok = np.ones(len(self.term_rule), dtype=bool)
        term_ok[failed] = False
        out = np.zeros(len(self.names), dtype=bool)
        out[self.term_rule[term_ok]] = True
        return out

    def first_matrix(self, X: np.ndarray, allowed: np.ndarray | None = None) -> np.ndarray:
        """Per row of the feature matrix ``X``: the index of the first rule (in order; only ``allowed`` ones) that holds; -1: none.

        The same as the first ``True`` of each row of :meth:`holds_matrix`, without
        evaluating the rules after it.
        """
        X = np.ascontiguousarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != len(self.columns):
            raise RuleError(f"X: expected a feature matrix with {len(self.columns)} columns, got shape {X.shape}")
        if allowed is None:
            allowed = np.ones(len(self.names), dtype=np.bool_)
        allowed = np.asarray(allowed, dtype=np.bool_)
        if X.shape[0] * (len(self.term_rule) + 1) <= SORTED_ABOVE:
            return first_rules(X, self.term_ptr, self.col, self.lo, self.hi, self.term_rule, allowed)
        # many rules over many rows (a lattice's over all its policies' states): through sorted columns
        vals, order = sorted_columns(X)
        return first_rules_sorted(X, vals, order, self.term_ptr, self.col, self.lo, self.hi, self.term_rule, allowed)

    def first_vector(self, x: np.ndarray, allowed: np.ndarray | None = None) -> int:
        """Index of the first rule (in order; only ``allowed`` ones) that holds on one feature vector ``x``; -1: none."""
        if allowed is None:
            allowed = np.ones(len(self.names), dtype=np.bool_)
        return int(first_rule(x, self.term_ptr, self.col, self.lo, self.hi, self.term_rule, allowed))

    def features_one(self, observation: dict) -> np.ndarray:
        """The feature vector of one state from its scalar observation (a dict of raw attribute values)."""
        if self.features is None:
            raise RuleError("features_one: these rules were compiled without their features")
        if self._one is None:     # made on first use: batches never need it
            self._one = sympy.lambdify(self.symbols, [f.expr for f in self.features], modules="math", dummify=True, cse=True)
        try:
            args = [observation[s.name] for s in self.symbols]
        except KeyError as exc:
            raise RuleError(f"observation: raw attribute {exc.args[0]!r} is missing "
                            f"(features need: {', '.join(s.name for s in self.symbols)}){missing_hint(exc.args[0])}") from None
        return np.array(self._one(*args), dtype=np.float64)
