"""The allowlist of operators a grammar may declare, with their meaning in sympy.

A grammar file names operators and gives their sorts and printers; what an operator
*does* comes only from this table, never from the file. Each operator has a kind
signature over the three kinds of sort (``number``, ``boolean``, ``vector`` — a 2-D
vector is a pair of sympy scalars), whether it is commutative, and whether applying
it to one expression twice is trivial (``x - x``, ``x < x``, ``a ∧ a``, or ``x + x``,
a mere rescaling of ``x``), in which case enumeration skips that pairing.

Examples
--------
>>> import sympy
>>> x, y = sympy.symbols("x y")
>>> BUILTINS["add"].build(x, y)
x + y
>>> BUILTINS["dot"].build((x, y), (1, 0))
x
>>> sorted(BUILTINS)[:5]
['abs', 'add', 'and', 'cross', 'dot']
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import sympy

__all__ = ["Builtin", "BUILTINS", "KINDS"]

KINDS = ("number", "boolean", "vector")


@dataclass(frozen=True)
class Builtin:
    """One allowed operator: kind signature, algebraic flags and its sympy builder.

    Parameters
    ----------
    name : str
    args : tuple of str
        The kinds of its arguments (``number``, ``boolean``, ``vector``).
    result : str
        The kind of its value.
    build : callable
        Makes its sympy value from its arguments'.
    commutative : bool
        Argument order does not matter (the enumeration tries one order).
    self_trivial : bool
        ``op(a, a)`` says nothing ``a`` does not (skipped).
    doc : str

    Examples
    --------
    >>> b = BUILTINS["add"]
    >>> b.args, b.result, b.commutative
    (('number', 'number'), 'number', True)
    """

    name: str
    args: tuple[str, ...]
    result: str
    build: Callable
    commutative: bool = False
    self_trivial: bool = False
    doc: str = ""


def _vsub(a, b):
    return (a[0] - b[0], a[1] - b[1])


def _vadd(a, b):
    return (a[0] + b[0], a[1] + b[1])


def _rel(cls):
    return lambda a, b: cls(a, b)


_TABLE = [
    Builtin("add", ("number", "number"), "number", lambda a, b: a + b, True, True, "a + b (a + a = 2a is skipped: it says nothing a does not)"),
    Builtin("sub", ("number", "number"), "number", lambda a, b: a - b, False, True, "a - b"),
    Builtin("mul", ("number", "number"), "number", lambda a, b: a * b, True, False, "a × b"),
    Builtin("neg", ("number",), "number", lambda a: -a, doc="-a"),
    Builtin("abs", ("number",), "number", lambda a: sympy.Abs(a), doc="|a|"),
    Builtin("min", ("number", "number"), "number", lambda a, b: sympy.Min(a, b), True, True, "min(a, b)"),
    Builtin("max", ("number", "number"), "number", lambda a, b: sympy.Max(a, b), True, True, "max(a, b)"),
    Builtin("vadd", ("vector", "vector"), "vector", _vadd, True, False, "a + b, componentwise"),
    Builtin("vsub", ("vector", "vector"), "vector", _vsub, False, True, "a - b, componentwise"),
    Builtin("vneg", ("vector",), "vector", lambda a: (-a[0], -a[1]), doc="-a"),
    Builtin("dot", ("vector", "vector"), "number", lambda a, b: a[0] * b[0] + a[1] * b[1], True, False,
            "a · b: the projection of b on a when a is a unit vector"),
    Builtin("cross", ("vector", "vector"), "number", lambda a, b: a[0] * b[1] - a[1] * b[0], False, True,
            "a × b = a_x b_y - a_y b_x: with y growing downward, b's component along a turned clockwise"),
    Builtin("norm1", ("vector",), "number", lambda a: sympy.Abs(a[0]) + sympy.Abs(a[1]), doc="|a_x| + |a_y|"),
    Builtin("lt", ("number", "number"), "boolean", _rel(sympy.StrictLessThan), False, True, "a < b"),
    Builtin("le", ("number", "number"), "boolean", _rel(sympy.LessThan), False, True, "a ≤ b"),
    Builtin("gt", ("number", "number"), "boolean", _rel(sympy.StrictGreaterThan), False, True, "a > b"),
    Builtin("ge", ("number", "number"), "boolean", _rel(sympy.GreaterThan), False, True, "a ≥ b"),
    Builtin("eq", ("number", "number"), "boolean", _rel(sympy.Eq), True, True, "a = b"),
    Builtin("ne", ("number", "number"), "boolean", _rel(sympy.Ne), True, True, "a ≠ b"),
    Builtin("and", ("boolean", "boolean"), "boolean", lambda a, b: sympy.And(a, b), True, True, "a ∧ b"),
    Builtin("or", ("boolean", "boolean"), "boolean", lambda a, b: sympy.Or(a, b), True, True, "a ∨ b"),
    Builtin("not", ("boolean",), "boolean", lambda a: sympy.Not(a), doc="¬a"),
]

#: name -> Builtin
BUILTINS: dict[str, Builtin] = {b.name: b for b in _TABLE}


def _np_table():
    import numpy as np

    return {
        "add": lambda a, b: a + b,
        "sub": lambda a, b: a - b,
        "mul": lambda a, b: a * b,
        "neg": lambda a: -a,
        "abs": np.abs,
        "min": np.minimum,
        "max": np.maximum,
        "vadd": lambda a, b: (a[0] + b[0], a[1] + b[1]),
        "vsub": lambda a, b: (a[0] - b[0], a[1] - b[1]),
        "vneg": lambda a: (-a[0], -a[1]),
        "dot": lambda a, b: a[0] * b[0] + a[1] * b[1],
        "cross": lambda a, b: a[0] * b[1] - a[1] * b[0],
        "norm1": lambda a: np.abs(a[0]) + np.abs(a[1]),
        "lt": np.less,
        "le": np.less_equal,
        "gt": np.greater,
        "ge": np.greater_equal,
        "eq": np.equal,
        "ne": np.not_equal,
        "and": np.logical_and,
        "or": np.logical_or,
        "not": np.logical_not,
    }


#: name -> numpy implementation (vectors are pairs of arrays); used to evaluate candidates
NUMPY = _np_table()
