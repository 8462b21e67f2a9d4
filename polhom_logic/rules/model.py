"""Rules: conjunctions of literals over features, and unions of them (DNF).

A :class:`Literal` compares one feature with a threshold (number features: ``<=``,
``<``, ``>=``, ``>``, ``==``) or fixes a boolean feature (``is`` True/False). A
:class:`Rule` is a disjunction of conjunctions; the rules of abstract states are single
conjunctions. Rules are evaluated on a whole feature matrix at once.

Examples
--------
>>> import numpy as np
>>> r = Rule.conjunction([Literal("DTF", "==", 2, integer=True), Literal("ALHG", "is", False)])
>>> X = np.array([[2, 0], [2, 1], [3, 0]], dtype=float)
>>> r.evaluate(X, ["DTF", "ALHG"]).tolist()
[True, False, False]
>>> str(r)
'DTF = 2 ∧ ¬ALHG'
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass

import numpy as np
import sympy

from ..exceptions import RuleError

__all__ = ["Literal", "Conjunction", "Rule", "NUMBER_OPS", "boolean_of"]

NUMBER_OPS = ("<=", "<", ">=", ">", "==")


@dataclass(frozen=True)
class Literal:
    """``feature op value``; ``op`` is one of :data:`NUMBER_OPS`, or ``"is"`` for a boolean feature.

    ``integer`` marks a feature whose values are integers (for interval arithmetic and
    printing: ``DTF > 1.5`` on an integer feature is ``DTF ≥ 2``).

    Parameters
    ----------
    feature : str
        The feature's name.
    op : str
        ``"<="``, ``">"``, ``"<"``, ``">="``, ``"=="`` or ``"is"``.
    value : float or bool
    integer : bool

    Examples
    --------
    >>> import numpy as np
    >>> lit = Literal("DTF", "<=", 2.0, True)
    >>> str(lit), lit.evaluate(np.array([1.0, 3.0])).tolist()
    ('DTF ≤ 2', [True, False])
    """

    feature: str
    op: str
    value: float | bool
    integer: bool = False

    def __post_init__(self):
        if not isinstance(self.feature, str) or not self.feature:
            raise RuleError(f"literal: feature must be a non-empty name, got {self.feature!r}")
        if self.op == "is":
            if not isinstance(self.value, (bool, np.bool_)):
                raise RuleError(f"literal on {self.feature!r}: 'is' takes True or False, got {self.value!r}")
        elif self.op in NUMBER_OPS:
            if isinstance(self.value, bool) or not isinstance(self.value, (int, float, np.integer, np.floating)) or not math.isfinite(self.value):
                raise RuleError(f"literal on {self.feature!r}: expected a finite number after {self.op!r}, got {self.value!r}")
        else:
            raise RuleError(f"literal on {self.feature!r}: unknown operator {self.op!r} (known: {', '.join(NUMBER_OPS)}, is)")

    @property
    def boolean(self) -> bool:
        return self.op == "is"

    def evaluate(self, col: np.ndarray) -> np.ndarray:
        """The literal on one feature column."""
        if self.op == "is":
            return (col > 0.5) if self.value else (col <= 0.5)
        return _COMPARE[self.op](col, self.value)

    def text(self, *, ascii: bool = False) -> str:
        name = _ascii_text(self.feature) if ascii else self.feature
        if self.op == "is":
            if self.value:
                return name
            if " " in name and not _enclosed(name):       # ¬(DTF < 0), not ¬DTF < 0
                name = f"({name})"
            return ("not " if ascii else "¬") + name
        sym = {"<=": "<=" if ascii else "≤", "<": "<", ">=": ">=" if ascii else "≥", ">": ">", "==": "="}[self.op]
        return f"{name} {sym} {_num(self.value)}"

    def __str__(self) -> str:
        return self.text()


_COMPARE = {"<=": operator.le, "<": operator.lt, ">=": operator.ge, ">": operator.gt, "==": operator.eq}

_ASCII = {"∧": "and", "∨": "or", "¬": "not ", "−": "-", "≤": "<=", "≥": ">=", "≠": "!=", "‖": "||", "·": "*",
          "×": "x", "→": "->"}


def _ascii_text(text: str) -> str:
    """A feature name or rule in ASCII: ``(BF ∧ AFHG)`` is ``(BF and AFHG)``, ``(DTF − DTR)`` is ``(DTF - DTR)``.

    Examples
    --------
    >>> _ascii_text("(DTF − DTR) ≥ 1 ∧ ¬(BF ∧ AFHG) ∧ ‖G − A‖₁")
    '(DTF - DTR) >= 1 and not (BF and AFHG) and ||G - A||1'
    """
    out = "".join(_ASCII.get(c, c) for c in text)
    return out.translate(str.maketrans("₀₁₂₃₄₅₆₇₈₉", "0123456789"))


def _enclosed(text: str) -> bool:
    """Whether ``text`` is one parenthesised whole: ``(BF ∧ AFHG)`` is, ``(DTF + DTR) = 0`` is not."""
    if not (text.startswith("(") and text.endswith(")")):
        return False
    depth = 0
    for i, c in enumerate(text):
        depth += (c == "(") - (c == ")")
        if depth == 0 and i < len(text) - 1:
            return False
    return True


def _num(v) -> str:
    f = float(v)
    return str(int(f)) if f.is_integer() else repr(f)


def boolean_of(terms, atom):
    """The disjunction of ``terms`` (conjunctions) as one sympy boolean, each literal mapped by ``atom``.

    The one translation of a rule's structure into sympy: with relational atoms it is the
    rule's meaning (:func:`~polhom_logic.rules.printers.to_sympy`), with propositional
    atoms the form :func:`~polhom_logic.rules.simplify.simplify_rule` minimises.

    Parameters
    ----------
    terms : iterable of Conjunction
    atom : callable
        ``Literal -> sympy boolean``.

    Returns
    -------
    sympy.logic.boolalg.Boolean

    Examples
    --------
    >>> import sympy
    >>> t = Conjunction((Literal("DTF", "<=", 2.0, True), Literal("AFHG", "is", True)))
    >>> boolean_of([t], lambda lit: sympy.Symbol(lit.feature))
    AFHG & DTF
    """
    return sympy.Or(*[sympy.And(*[atom(lit) for lit in t.literals]) for t in terms])


@dataclass(frozen=True)
class Conjunction:
    """A conjunction of literals (the empty conjunction is ``True``).

    Parameters
    ----------
    literals : tuple of Literal

    Examples
    --------
    >>> c = Conjunction((Literal("DTF", "<=", 2.0, True), Literal("AFHG", "is", True)))
    >>> str(c), c.features
    ('DTF ≤ 2 ∧ AFHG', ['DTF', 'AFHG'])
    """

    literals: tuple[Literal, ...]

    def evaluate(self, X: np.ndarray, columns) -> np.ndarray:
        idx = _index(columns)
        out = np.ones(X.shape[0], dtype=bool)
        for lit in self.literals:
            if lit.feature not in idx:
                raise RuleError(f"rule uses feature {lit.feature!r}, which the feature matrix lacks")
            out &= lit.evaluate(X[:, idx[lit.feature]])
        return out

    @property
    def features(self) -> list[str]:
        seen = []
        for lit in self.literals:
            if lit.feature not in seen:
                seen.append(lit.feature)
        return seen

    def text(self, *, ascii: bool = False) -> str:
        if not self.literals:
            return "True"
        return (" and " if ascii else " ∧ ").join(lit.text(ascii=ascii) for lit in self.literals)

    def __str__(self) -> str:
        return self.text()


@dataclass(frozen=True)
class Rule:
    """A union of conjunctions. ``Rule.conjunction(literals)`` makes the one-term case.

    Parameters
    ----------
    terms : tuple of Conjunction

    Examples
    --------
    >>> import numpy as np
    >>> r = Rule.conjunction([Literal("DTF", "<=", 2.0, True), Literal("AFHG", "is", True)])
    >>> r.is_conjunction, r.evaluate(np.array([[1.0, 1.0], [3.0, 1.0]]), ["DTF", "AFHG"]).tolist()
    (True, [True, False])
    """

    terms: tuple[Conjunction, ...]

    @classmethod
    def conjunction(cls, literals) -> "Rule":
        return cls((Conjunction(tuple(literals)),))

    @property
    def is_conjunction(self) -> bool:
        return len(self.terms) == 1

    @property
    def literals(self) -> tuple[Literal, ...]:
        """The literals of a one-term rule."""
        if not self.is_conjunction:
            raise RuleError(f"rule has {len(self.terms)} terms; literals are defined for a single conjunction")
        return self.terms[0].literals

    @property
    def features(self) -> list[str]:
        seen = []
        for t in self.terms:
            for f in t.features:
                if f not in seen:
                    seen.append(f)
        return seen

    def evaluate(self, X: np.ndarray, columns) -> np.ndarray:
        """The rule's truth value on every row of the feature matrix ``X`` (columns named by ``columns``)."""
        X = np.asarray(X, dtype=float)
        if X.ndim != 2:
            raise RuleError(f"X: expected a 2-D feature matrix, got shape {X.shape}")
        if not self.terms:
            return np.zeros(X.shape[0], dtype=bool)
        out = np.zeros(X.shape[0], dtype=bool)
        for t in self.terms:
            out |= t.evaluate(X, columns)
        return out

    def text(self, *, ascii: bool = False) -> str:
        if not self.terms:
            return "False"
        if self.is_conjunction:
            return self.terms[0].text(ascii=ascii)
        sep = " or " if ascii else " ∨ "
        return sep.join(f"({t.text(ascii=ascii)})" if len(t.literals) > 1 else t.text(ascii=ascii) for t in self.terms)

    def __str__(self) -> str:
        return self.text()


def _index(columns) -> dict[str, int]:
    if isinstance(columns, dict):
        return columns
    return {name: i for i, name in enumerate(columns)}
