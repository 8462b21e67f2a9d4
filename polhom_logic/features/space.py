"""Enumerating a grammar's features, removing duplicates, and evaluating them at once.

:class:`FeatureSpace` follows the scikit-learn estimator contract: ``__init__`` stores
the grammar; ``fit(observations)`` enumerates the grammar's expressions to its limits,
removes duplicates twice — by canonical sympy form, then by equal values on every
observed state (a boolean and its complement count as equal; features constant on
every observed state are dropped) — keeping the simplest representative (a named one
first), and compiles the survivors once with ``sympy.lambdify``;
``transform(observations)`` evaluates every feature of every state in one call into a
numpy matrix.

Examples
--------
>>> from polhom_logic.domain import GridWorld
>>> from polhom_logic.features import FeatureSpace, observations
>>> w = GridWorld("e1_two_rooms")
>>> obs = observations(w.attributes, {"x": 8, "y": 8})
>>> space = FeatureSpace("door").fit(obs)
>>> X = space.transform(obs)
>>> s = w.state_id(6, 5, 0)
>>> {n: float(X[s, space.index(n)]) for n in ("DTF", "DTR", "ADFG", "ALHG")}
{'DTF': 2.0, 'DTR': 3.0, 'ADFG': 5.0, 'ALHG': 0.0}
"""

from __future__ import annotations

from dataclasses import dataclass
import threading

import numpy as np
import sympy
from sklearn.base import BaseEstimator, TransformerMixin

from ..exceptions import NotFittedError, ParameterError
from .enumerate import _ENUMERATED, _ENUMERATING, Expr, _enumerate, canonical_key, enumerate_expressions
from .grammar import Grammar, load_grammar
from .observe import require_attributes
from .operators import NUMPY

__all__ = ["Expr", "Feature", "FeatureSpace", "enumerate_expressions", "evaluate_reference", "feature_matrix", "canonical_key"]


@dataclass(frozen=True)
class Feature:
    """One feature: its name, sympy expression, printed forms and expression tree.

    Parameters
    ----------
    name : str
        Its name in the grammar, or a generated one.
    kind : str
        ``number`` or ``boolean``.
    expr : sympy.Expr
        Over the raw attributes.
    text, latex : str
        Printed forms.
    tree : Expr
    named : bool
        Named in the grammar.
    doc : str

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> from polhom_logic.features import observations
    >>> from polhom_logic.domain import door_binding
    >>> w = GridWorld("e4_types_open")
    >>> obs = observations(w.attributes, door_binding(w.grid, 0))
    >>> space = FeatureSpace("door").fit(obs)
    >>> f = space.features_[space.index("ADFG")]
    >>> f.name, f.kind, f.text
    ('ADFG', 'number', '‖(G − A)‖₁')
    """

    name: str
    kind: str          # "number" or "boolean"
    expr: object       # sympy expression over raw-attribute symbols
    text: str
    latex: str
    tree: Expr
    named: bool
    doc: str = ""

    @property
    def size(self) -> int:
        return self.tree.size


# ---------------------------------------------------------------------- canonical forms
# ---------------------------------------------------------------------- printing
def _print(e: Expr, g: Grammar, names: dict[str, str], latex: bool, top: bool = True) -> str:
    if not top and e.key in names:
        return names[e.key] if not latex else r"\mathit{%s}" % names[e.key]
    if e.op is None:
        if latex and isinstance(e.leaf, str):
            return r"\mathit{%s}" % e.leaf
        return str(e.leaf)
    op = g.operators[e.op]
    tmpl = op.latex if latex else op.text
    parts = [_print(a, g, names, latex, top=False) for a in e.args]
    out, i = [], 0
    while i < len(tmpl):
        c = tmpl[i]
        if c == "$" and i + 1 < len(tmpl):
            if tmpl[i + 1] == "$":
                out.append("$")
                i += 2
                continue
            j = i + 1
            while j < len(tmpl) and tmpl[j].isdigit():
                j += 1
            out.append(parts[int(tmpl[i + 1:j])])
            i = j
            continue
        out.append(c)
        i += 1
    return "".join(out)


# ---------------------------------------------------------------------- evaluation
def _np_eval(e: Expr, obs: dict, cache: dict, raw: dict):
    """The value of ``e`` on every observed state; ``raw`` maps the grammar's attributes to their raw names."""
    v = cache.get(e.key)
    if v is not None:
        return v
    if e.op is None:
        if isinstance(e.leaf, str):
            a = raw[e.leaf]
            v = tuple(obs[r] for r in a) if len(a) == 2 else obs[a[0]]
        else:
            v = e.leaf
    else:
        v = NUMPY[e.op](*[_np_eval(a, obs, cache, raw) for a in e.args])
    cache[e.key] = v
    return v


def _column(v, n: int) -> np.ndarray:
    arr = np.asarray(v, dtype=np.float64)
    return np.broadcast_to(arr, (n,)).astype(np.float64) if arr.ndim == 0 else arr.astype(np.float64)


_COMPILED: dict = {}        # feature expressions -> (numpy function, its symbols, column of each expression)
_MAX_COMPILED = 32
_COMPILING = threading.Lock()


def _clear_caches() -> None:
    """Forget every enumerated grammar and compiled feature list (benchmarks measure the work itself)."""
    with _ENUMERATING:
        _ENUMERATED.clear()
    with _COMPILING:
        _COMPILED.clear()


def _compile(exprs: tuple, symbols: tuple, available) -> tuple:
    """``(function, symbols, columns)`` computing ``exprs``: compiled once per feature set.

    A feature list whose expressions all belong to a list compiled before (a general
    policy's features are a subset of its feature space's) is computed by that list's
    function, its columns picked out: compiling costs a tenth of a second, evaluating a
    hundred features on a thousand states a millisecond. ``available`` names the raw
    attributes at hand; the larger list is used only when it needs no others.
    """
    with _COMPILING:
        hit = _COMPILED.get(exprs)
        if hit is not None:
            return hit[0], hit[1], None
        for fn, syms, column in reversed(list(_COMPILED.values())):
            if all(e in column for e in exprs) and all(sy.name in available for sy in syms):
                return fn, syms, [column[e] for e in exprs]
        fn = sympy.lambdify(list(symbols), list(exprs), modules="numpy", dummify=True, cse=True)
        if len(_COMPILED) >= _MAX_COMPILED:
            del _COMPILED[next(iter(_COMPILED))]
        _COMPILED[exprs] = (fn, symbols, {e: j for j, e in enumerate(exprs)})
        return fn, symbols, None


def feature_matrix(features: list[Feature], observations: dict) -> np.ndarray:
    """Evaluate ``features`` on every observed state at once (compiled once per feature list, then cached).

    Parameters
    ----------
    features : list of Feature
    observations : dict of ndarray

    Returns
    -------
    ndarray of float, shape (n_states, n_features)
        Booleans as 0/1.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> from polhom_logic.features import observations
    >>> from polhom_logic.domain import door_binding
    >>> w = GridWorld("e4_types_open")
    >>> obs = observations(w.attributes, door_binding(w.grid, 0))
    >>> space = FeatureSpace("door").fit(obs)
    >>> feature_matrix(space.features_[:3], obs).shape
    (846, 3)
    """
    symbols = tuple(sorted({s for f in features for s in _free(f.expr)}, key=lambda s: s.name))
    missing = [s.name for s in symbols if s.name not in observations]
    if missing:
        raise ParameterError(f"observations: raw attribute {missing[0]!r} is missing (features need: {', '.join(s.name for s in symbols)})")
    n = len(np.asarray(observations[symbols[0].name])) if symbols else len(next(iter(observations.values())))
    out = np.empty((n, len(features)), dtype=np.float64)
    if not features:
        return out
    fn, symbols, pick = _compile(tuple(f.expr for f in features), symbols, observations)
    cols = fn(*[np.asarray(observations[s.name]) for s in symbols])
    for j, c in enumerate(cols if pick is None else [cols[k] for k in pick]):
        out[:, j] = c
    return out


def evaluate_reference(features: list[Feature], state: dict) -> list[float]:
    """Slow reference: substitute one state's raw attributes into each sympy expression.

    Parameters
    ----------
    features : list of Feature
    state : dict
        One state's raw attributes (Python numbers).

    Returns
    -------
    list of float

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> from polhom_logic.features import observations
    >>> from polhom_logic.domain import door_binding
    >>> w = GridWorld("e4_types_open")
    >>> obs = observations(w.attributes, door_binding(w.grid, 0))
    >>> space = FeatureSpace("door").fit(obs)
    >>> s0 = {k: int(v[0]) for k, v in obs.items()}
    >>> evaluate_reference(space.features_[:3], s0) == feature_matrix(space.features_[:3], obs)[0].tolist()
    True
    """
    out = []
    for f in features:
        subs = {s: state[s.name] for s in f.expr.free_symbols}
        v = f.expr.subs(subs)
        out.append(float(bool(v)) if f.kind == "boolean" else float(v))
    return out


class FeatureSpace(TransformerMixin, BaseEstimator):
    """The features a grammar yields on observed states (a scikit-learn transformer over observations).

    Its input is a mapping of raw attribute names to equal-length arrays (what
    :func:`~polhom_logic.features.observations` gives), not an anonymous 2-D array: the
    grammar reads attributes by name. Its tags declare that (``input_tags.dict``, no
    ``two_d_array``), so scikit-learn's ``check_estimator`` runs the checks that apply to
    such an estimator (cloning, parameters, fit returning self) and skips those that
    need a numeric matrix.

    Parameters
    ----------
    grammar : str, Path or Grammar, default "door"
        A shipped grammar's name, a grammar file, or a parsed grammar.

    Attributes
    ----------
    features_ : list of Feature
        The surviving features, simplest first (named ones keep their names).
    n_candidates_ : int
        Distinct expressions by canonical form, before value deduplication.
    dropped_ : dict
        ``{"duplicate": n, "constant": n, "limit": n}``: what value deduplication and
        ``limit features`` removed.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> from polhom_logic.features import observations
    >>> from polhom_logic.domain import door_binding
    >>> w = GridWorld("e4_types_open")
    >>> X = FeatureSpace("door").fit_transform(observations(w.attributes, door_binding(w.grid, 0)))
    >>> X.shape
    (846, 31)
    """

    def __init__(self, grammar="door"):
        self.grammar = grammar

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.two_d_array = False      # named raw attributes, not a numeric matrix
        tags.input_tags.dict = True
        tags.requires_fit = True
        return tags

    def _grammar(self) -> Grammar:
        return self.grammar if isinstance(self.grammar, Grammar) else load_grammar(self.grammar)

    def fit(self, observations: dict, y=None) -> "FeatureSpace":
        """Enumerate, deduplicate on ``observations`` (a dict of raw-attribute arrays) and compile."""
        g = self._grammar()
        n = _check_observations(observations, g)
        exprs, named = _enumerate(g)
        # named expressions, by canonical key, in grammar order (the first name wins)
        names_by_key: dict[str, str] = {}
        docs = {}
        for nm in g.names.values():
            names_by_key.setdefault(named[nm.name].key, nm.name)
            docs[nm.name] = nm.doc
        guards = {named[nm].key for nm in g.guards}     # kept even when constant here: they matter elsewhere
        cache: dict = {}
        groups: dict[bytes, Expr] = {}
        constant = duplicate = 0
        order = sorted(exprs, key=lambda e: (e.key not in names_by_key, e.size, e.depth, e.key))
        raw = {name: a.raw for name, a in g.attributes.items()}
        for e in order:
            col = _column(_np_eval(e, observations, cache, raw), n)
            if np.all(col == col[0]) and e.key not in guards:
                constant += 1
                continue
            kind = g.sorts[e.sort].kind
            if kind == "boolean":
                b = col.astype(bool)
                sig = b"b" + (np.packbits(~b if b[0] else b).tobytes())
            else:
                sig = b"n" + np.round(col, 9).tobytes()
            if sig in groups:
                duplicate += 1
                continue
            groups[sig] = e
        kept = list(groups.values())
        kept.sort(key=lambda e: (e.key not in names_by_key, e.size, e.depth, e.key))
        limit = g.limits["features"]
        over = max(0, len(kept) - limit)
        kept = kept[:limit]
        feats = []
        used = set()
        for e in kept:
            text = _print(e, g, names_by_key, latex=False)
            latex = _print(e, g, names_by_key, latex=True)
            name = names_by_key.get(e.key, text)
            if name in used:  # two printed forms can coincide; keep names unique
                name = f"{name} #{len(used)}"
            used.add(name)
            kind = g.sorts[e.sort].kind
            feats.append(Feature(name, kind, e.value, text, latex, e, e.key in names_by_key, docs.get(name, "")))
        self.grammar_ = g
        self.features_ = feats
        self.n_candidates_ = len(exprs)
        self.dropped_ = {"duplicate": duplicate, "constant": constant, "limit": over}
        self.n_observations_ = n
        feature_matrix(feats, observations)  # compile now, so transform only evaluates
        self._index = {f.name: i for i, f in enumerate(feats)}
        return self

    def _check_fitted(self):
        if not hasattr(self, "features_"):
            raise NotFittedError("this FeatureSpace is not fitted yet: call fit(observations) first")

    @property
    def names_(self) -> list[str]:
        self._check_fitted()
        return [f.name for f in self.features_]

    def index(self, name: str) -> int:
        """Column of the feature called ``name``."""
        self._check_fitted()
        try:
            return self._index[name]
        except KeyError:
            raise ParameterError(f"unknown feature {name!r} (named features: {', '.join(f.name for f in self.features_ if f.named)})") from None

    def transform(self, observations: dict) -> np.ndarray:
        """All features of all observed states: a float matrix ``(n_states, n_features)``; booleans are 0/1."""
        self._check_fitted()
        _check_observations(observations, self.grammar_)
        return feature_matrix(self.features_, observations)

    def fit_transform(self, observations: dict, y=None) -> np.ndarray:
        return self.fit(observations).transform(observations)


def _free(expr):
    return expr.free_symbols if isinstance(expr, sympy.Basic) else set()


def _check_observations(observations, g: Grammar) -> int:
    if not isinstance(observations, dict):
        raise ParameterError(f"observations: expected a dict of raw-attribute arrays, got {type(observations).__name__}")
    require_attributes(g, observations)
    lengths = {len(np.asarray(observations[r])) for r in g.raw_attributes()}
    if len(lengths) != 1:
        raise ParameterError(f"observations: raw attribute arrays differ in length ({sorted(lengths)})")
    n = lengths.pop()
    if n == 0:
        raise ParameterError("observations: no states to observe")
    return n
