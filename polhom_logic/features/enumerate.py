"""Enumerating a grammar's expressions to its limits (thesis Section 4.2): the expression trees
(:class:`Expr`), their canonical sympy forms (:func:`canonical_key`), and the enumeration,
kept per grammar content; :mod:`.space` turns them into features.

Examples
--------
>>> from polhom_logic.features.grammar import load_grammar
>>> exprs = enumerate_expressions(load_grammar("door"))
>>> len(exprs), [e.size for e in exprs[:3]]       # the simplest first
(32, [1, 1, 4])
"""

from __future__ import annotations

import keyword
import threading
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import sympy

from ..exceptions import GrammarError
from .grammar import App, Grammar, Lit, Ref
from .operators import BUILTINS

__all__ = ["Expr", "enumerate_expressions", "canonical_key"]


@dataclass(frozen=True, eq=False)
class Expr:
    """A node of an enumerated expression tree.

    ``op`` is an operator name (``None`` for leaves); a leaf's ``leaf`` is an attribute
    name or an integer. ``value`` is the sympy value (a pair for vectors) and ``key``
    its canonical form.

    Parameters
    ----------
    op : str or None
    args : tuple of Expr
    leaf : str, int or None
    sort : str
    depth, size : int
    value : object
    key : str

    Examples
    --------
    >>> from polhom_logic.features.grammar import load_grammar
    >>> e = enumerate_expressions(load_grammar("door"))[0]
    >>> e.op is None, e.depth
    (True, 0)
    """

    op: str | None
    args: tuple
    leaf: object
    sort: str
    depth: int
    size: int
    value: object = field(repr=False)
    key: str = field(repr=False)


def _canon(v):
    if isinstance(v, tuple):
        return tuple(_canon(c) for c in v)
    if isinstance(v, sympy.core.relational.Relational):
        diff = sympy.expand(v.lhs - v.rhs)
        r = type(v)(diff, 0)
        return r.canonical if isinstance(r, sympy.core.relational.Relational) else r
    if isinstance(v, (sympy.And, sympy.Or, sympy.Not)):
        return type(v)(*[_canon(a) for a in v.args])
    if isinstance(v, sympy.Basic):
        return sympy.expand(v)
    return sympy.Integer(v)


def canonical_key(v) -> str:
    """The canonical form of a feature's sympy value (a pair for vectors): equal keys, equal features.

    Parameters
    ----------
    v : sympy.Expr or tuple of sympy.Expr

    Returns
    -------
    str

    Examples
    --------
    >>> import sympy
    >>> x, y = sympy.symbols("x y")
    >>> canonical_key(x + y) == canonical_key(y + x)
    True
    """
    return sympy.srepr(_canon(v))



# ---------------------------------------------------------------------- enumeration
class _Enumerator:
    def __init__(self, g: Grammar):
        self.g = g
        self.symbols = {}
        for a in g.attributes.values():
            for r in a.raw:
                if keyword.iskeyword(r):
                    raise GrammarError(f"{g.source}:{a.line}:{a.col}: raw attribute name {r!r} is a Python keyword")
                self.symbols.setdefault(r, sympy.Symbol(r, integer=True))
        self.count = self.examined = 0
        self.limit = g.limits["candidates"]
        self.named: dict[str, Expr] = {}
        self.max_size = 10**9  # names are given, not enumerated: no size limit
        for nm in g.names.values():
            self.named[nm.name] = self.expand(nm.term, 64, {}, nm.sort)[0]
        self.max_size = g.limits["size"]

    def leaf_attr(self, name: str) -> Expr:
        a = self.g.attributes[name]
        syms = tuple(self.symbols[r] for r in a.raw)
        value = syms if len(syms) == 2 else syms[0]
        return Expr(None, (), name, a.sort, 0, 1, value, canonical_key(value))

    def leaf_lit(self, value: int, sort: str) -> Expr:
        return Expr(None, (), value, sort, 0, 1, sympy.Integer(value), canonical_key(sympy.Integer(value)))

    def expand(self, term, depth: int, table: dict, expected: str | None) -> list[Expr]:
        g = self.g
        if isinstance(term, Lit):
            return [self.leaf_lit(term.value, expected or g.number_sort())]
        if isinstance(term, Ref):
            if term.name in g.attributes:
                return [self.leaf_attr(term.name)]
            if term.name in self.named:
                return [self.named[term.name]]
            return list(table.get(term.name, {}).values())
        assert isinstance(term, App)
        if depth < 1:
            return []
        op = g.operators[term.op]
        b = BUILTINS[term.op]
        pools = [self.expand(a, depth - 1, table, s) for a, s in zip(term.args, op.args)]
        out = []
        pairs: set = set()
        if len(pools) == 1:
            combos = ((e,) for e in pools[0])
        else:
            combos = ((a, c) for a in pools[0] for c in pools[1])
        for args in combos:
            self.examined += 1
            if self.examined > 100 * self.limit:
                raise GrammarError(f"{g.source}:{term.line}:{term.col}: enumeration examined {100 * self.limit:,} combinations "
                                   f"(expanding {term.op}) for {self.count:,} candidates; lower 'limit depth' or 'limit size', "
                                   "or narrow the rules")
            if len(args) == 2:
                if b.self_trivial and args[0].key == args[1].key:
                    continue
                if op.commutative:  # take the arguments of a commutative operator as a set
                    pair = (args[0].key, args[1].key) if args[0].key <= args[1].key else (args[1].key, args[0].key)
                    if pair in pairs:
                        continue
                    pairs.add(pair)
            size = 1 + sum(a.size for a in args)
            if size > self.max_size:
                continue
            self.count += 1
            if self.count > self.limit:
                raise GrammarError(f"{g.source}:{term.line}:{term.col}: enumeration passed limit candidates = {self.limit:,} "
                                   f"(expanding {term.op}; about 1 ms each); lower 'limit depth' or 'limit size', "
                                   "or narrow the rules")
            value = b.build(*[a.value for a in args])
            out.append(Expr(term.op, args, None, op.result, 1 + max(a.depth for a in args), size, value, canonical_key(value)))
        return out

    def run(self) -> dict[str, dict[str, Expr]]:
        g = self.g
        table: dict[str, dict[str, Expr]] = {r: {} for r in g.rules}
        for depth in range(g.limits["depth"] + 1):
            changed = True
            while changed:
                changed = False
                for r in g.rules.values():
                    pool = table[r.name]
                    for alt in r.alternatives:
                        for e in self.expand(alt, depth, table, r.sort):
                            old = pool.get(e.key)
                            if old is None or (e.size, e.depth) < (old.size, old.depth):
                                if old is None:
                                    changed = True
                                pool[e.key] = e
        return table


def enumerate_expressions(grammar: Grammar) -> list[Expr]:
    """Every distinct (by canonical sympy form) feature expression of the grammar, simplest first.

    The features are the expansions of the rules named in ``features``, plus every
    name of a number or boolean sort.

    Parameters
    ----------
    grammar : Grammar

    Returns
    -------
    list of Expr

    Examples
    --------
    >>> from polhom_logic.features.grammar import load_grammar
    >>> len(enumerate_expressions(load_grammar("door")))
    32
    """
    return list(_enumerate(grammar)[0])


_ENUMERATED: dict = {}        # the grammar's whole content -> its enumeration
_MAX_ENUMERATED = 16
_ENUMERATING = threading.Lock()


def _enumerate(grammar: Grammar) -> tuple[tuple[Expr, ...], Mapping[str, Expr]]:
    """The grammar's expressions and named expressions; enumerated once per grammar content.

    The enumeration reads nothing but the grammar (its canonical forms cost about a second
    for the door grammar), and every abstraction fits a feature space of its grammar anew:
    it is kept, keyed on the grammar's whole parsed content (``repr``), so an edited
    grammar is enumerated again. What it hands out cannot be changed (a tuple of frozen
    expressions and a read-only mapping), so no caller can alter another's enumeration.
    """
    key = repr(grammar)
    with _ENUMERATING:
        hit = _ENUMERATED.get(key)
    if hit is None:
        hit = _enumerate_now(grammar)
        with _ENUMERATING:
            if len(_ENUMERATED) >= _MAX_ENUMERATED:
                del _ENUMERATED[next(iter(_ENUMERATED))]
            _ENUMERATED[key] = hit
    return hit


def _enumerate_now(grammar: Grammar) -> tuple[tuple[Expr, ...], Mapping[str, Expr]]:
    en = _Enumerator(grammar)
    table = en.run()
    seen: dict[str, Expr] = {}
    for nm in grammar.names.values():
        e = en.named[nm.name]
        if grammar.sorts[e.sort].kind != "vector":
            seen.setdefault(e.key, e)
    for r in grammar.features:
        for e in table[r].values():
            old = seen.get(e.key)
            if old is None:
                seen[e.key] = e
    return tuple(sorted(seen.values(), key=lambda e: (e.size, e.depth, e.key))), MappingProxyType(dict(en.named))
