"""Rules over compiled interval arrays: the first rule that holds at a feature vector, the rows where a conjunction holds,
and the literals rule induction keeps (its greedy prune, its implied-literal drop).

See :mod:`polhom_logic.kernels` for the conventions every kernel follows.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._common import _sorted_ints

__all__ = ["first_rule", "first_rules", "first_rules_sorted", "rows_where", "rows_where_sorted", "rows_where_distinct",
           "any_in_box", "prune_literals", "implied_literals"]


@njit(cache=True)
def first_rule(x, term_ptr, col, lo, hi, term_rule, allowed):
    """The first rule (in order) one of whose conjunctions holds on the feature vector ``x``; -1: none.

    Conjunction ``t`` is the literals ``term_ptr[t]:term_ptr[t + 1]``, each
    ``lo ≤ x[col] ≤ hi``; conjunctions are ordered by their rule ``term_rule[t]``;
    rules with ``allowed[r]`` false are skipped.

    Parameters
    ----------
    x : ndarray of float
        One state's feature vector.
    term_ptr, col : ndarray of int
    lo, hi : ndarray of float
    term_rule : ndarray of int
    allowed : ndarray of bool

    Returns
    -------
    int

    Examples
    --------
    >>> import numpy as np
    >>> from polhom_logic.rules import Literal, Rule
    >>> from polhom_logic.rules.compiled import CompiledRules
    >>> c = CompiledRules({"near": Rule.conjunction([Literal("DTF", "<=", 2.0, True)])}, ["DTF"])
    >>> int(first_rule(np.array([1.0]), c.term_ptr, c.col, c.lo, c.hi, c.term_rule, np.ones(1, dtype=bool)))
    0
    """
    for t in range(term_ptr.shape[0] - 1):
        r = term_rule[t]
        if not allowed[r]:
            continue
        ok = True
        for j in range(term_ptr[t], term_ptr[t + 1]):
            v = x[col[j]]
            if not (v >= lo[j] and v <= hi[j]):
                ok = False
                break
        if ok:
            return r
    return -1


@njit(cache=True)
def _row_holds(X, row, col, lo, hi, j0, j1):
    """Whether every literal ``j0:j1`` (``lo[j] ≤ X[row, col[j]] ≤ hi[j]``; NaN never) holds on ``row``."""
    for j in range(j0, j1):
        v = X[row, col[j]]
        if not (v >= lo[j] and v <= hi[j]):
            return False
    return True


@njit(cache=True)
def rows_where(X, cand, in_scope, col, lo, hi):
    """The rows of ``cand`` in scope where every literal ``lo[j] ≤ X[row, col[j]] ≤ hi[j]`` holds, sorted.

    The abstraction search finds where a trial rule holds this way: ``cand`` are the rows
    its most selective literal admits (from a sorted column), the other literals are
    checked row by row.

    Parameters
    ----------
    X : ndarray of float, shape (n_rows, n_features)
    cand : ndarray of int
        Candidate rows, any order, no repeats.
    in_scope : ndarray of bool, shape (n_rows,)
    col : ndarray of int
    lo, hi : ndarray of float

    Returns
    -------
    ndarray of int64

    Examples
    --------
    >>> import numpy as np
    >>> X = np.array([[0.0], [1.0], [2.0], [3.0]])
    >>> rows_where(X, np.array([3, 1, 2]), np.array([True, True, True, False]),
    ...            np.array([0]), np.array([1.0]), np.array([np.inf])).tolist()
    [1, 2]
    """
    out = np.empty(cand.shape[0], np.int64)
    n = 0
    for i in range(cand.shape[0]):
        r = cand[i]
        if in_scope[r] and _row_holds(X, r, col, lo, hi, 0, col.shape[0]):
            out[n] = r
            n += 1
    return _sorted_ints(out[:n])


@njit(cache=True)
def rows_where_sorted(X, vals, order, in_scope, scope_rows, col, lo, hi):
    """:func:`rows_where` over the rows of the conjunction's most selective literal, found by binary search.

    The literal whose interval admits the fewest rows of the sorted columns (the first such)
    gives the candidates, unless ``scope_rows`` are fewer; then every literal is checked on
    them. The abstraction search checks each trial rule this way.

    Parameters
    ----------
    X, in_scope, col, lo, hi
        As for :func:`rows_where` (at least one literal).
    vals, order : ndarray, shape (n_features, n_rows)
        Each column's values sorted (NaNs last) and the rows in that order.
    scope_rows : ndarray of int
        The rows where ``in_scope`` holds.

    Returns
    -------
    ndarray of int64, sorted

    Examples
    --------
    >>> import numpy as np
    >>> X = np.array([[0.0, 5.0], [1.0, 5.0], [2.0, 6.0], [3.0, 5.0]])
    >>> order = np.argsort(X.T, axis=1, kind="stable")
    >>> rows_where_sorted(X, np.take_along_axis(X.T, order, 1), order, np.ones(4, dtype=bool), np.arange(4),
    ...                   np.array([0, 1]), np.array([1.0, 5.0]), np.array([np.inf, 5.0])).tolist()
    [1, 3]
    """
    a, b, best = _narrowest(vals, col, lo, hi, 0, col.shape[0])
    cand = scope_rows if scope_rows.shape[0] <= b - a else order[best, a:b]
    return rows_where(X, cand, in_scope, col, lo, hi)


@njit(cache=True)
def rows_where_distinct(X, U, vals, order, ptr, members, in_scope, scope_rows, col, lo, hi):
    """:func:`rows_where_sorted`, the conjunction checked once per distinct row of ``X``.

    Equal rows hold alike, so the candidates are the distinct rows ``U`` the most selective
    literal admits (from ``U``'s sorted columns); each that holds contributes its rows in
    scope. When the scope has fewer rows than that, they are checked directly. The same
    rows as :func:`rows_where_sorted`; on the states of many similar worlds, which share most
    feature rows, a fraction of its work.

    Parameters
    ----------
    X, in_scope, scope_rows, col, lo, hi
        As for :func:`rows_where_sorted` (at least one literal).
    U : ndarray of float, shape (n_distinct, n_features)
        ``X``'s distinct rows.
    vals, order : ndarray, shape (n_features, n_distinct)
        ``U``'s columns sorted and its rows in that order.
    ptr, members : ndarray of int
        The rows of ``X`` equal to ``U[u]`` are ``members[ptr[u]:ptr[u + 1]]``.

    Returns
    -------
    ndarray of int64, sorted

    Examples
    --------
    >>> import numpy as np
    >>> X = np.array([[0.0, 5.0], [1.0, 5.0], [2.0, 6.0], [1.0, 5.0]])
    >>> U = np.array([[0.0, 5.0], [1.0, 5.0], [2.0, 6.0]])
    >>> order = np.argsort(U.T, axis=1, kind="stable")
    >>> rows_where_distinct(X, U, np.take_along_axis(U.T, order, 1), order, np.array([0, 1, 3, 4]),
    ...                     np.array([0, 1, 3, 2]), np.ones(4, dtype=bool), np.arange(4),
    ...                     np.array([0, 1]), np.array([1.0, 5.0]), np.array([np.inf, 5.0])).tolist()
    [1, 3]
    """
    a, b, best = _narrowest(vals, col, lo, hi, 0, col.shape[0])
    if scope_rows.shape[0] <= b - a:
        return rows_where(X, scope_rows, in_scope, col, lo, hi)
    out = np.empty(in_scope.shape[0], np.int64)
    n = 0
    for i in range(a, b):
        u = order[best, i]
        if _row_holds(U, u, col, lo, hi, 0, col.shape[0]):
            for m in range(ptr[u], ptr[u + 1]):
                r = members[m]
                if in_scope[r]:
                    out[n] = r
                    n += 1
    return _sorted_ints(out[:n])


@njit(cache=True)
def any_in_box(X, rows, num_cols, los, his, bool_cols, truth):
    """Whether some row of ``rows`` lies in the box: ``los[j] ≤ X[r, num_cols[j]] ≤ his[j]`` for every numeric
    column and ``X[r, bool_cols[k]] > 0.5`` equal to ``truth[k]`` (NaN: neither) for every boolean one.

    The rule inducer's fallback, the bounding box of the positives, is kept only if no
    negative lies in it; a negative usually leaves the box on its first columns, so this
    stops there.

    Parameters
    ----------
    X : ndarray of float, shape (n_rows, n_features)
    rows : ndarray of int
    num_cols : ndarray of int
    los, his : ndarray of float
        Per numeric column (NaN bounds admit nothing).
    bool_cols : ndarray of int
    truth : ndarray of bool

    Returns
    -------
    bool

    Examples
    --------
    >>> import numpy as np
    >>> X = np.array([[1.0, 1.0], [5.0, 0.0], [2.0, 0.0]])
    >>> (any_in_box(X, np.array([1, 2]), np.array([0]), np.array([1.0]), np.array([3.0]), np.array([1]),
    ...             np.array([True])),
    ...  any_in_box(X, np.array([1, 2]), np.array([0]), np.array([1.0]), np.array([3.0]), np.zeros(0, np.int64),
    ...             np.zeros(0, np.bool_)))
    (False, True)
    """
    for i in range(rows.shape[0]):
        r = rows[i]
        inside = True
        for j in range(num_cols.shape[0]):
            v = X[r, num_cols[j]]
            if not (v >= los[j] and v <= his[j]):
                inside = False
                break
        if inside:
            for k in range(bool_cols.shape[0]):
                v = X[r, bool_cols[k]]
                if not ((v > 0.5) if truth[k] else (v <= 0.5)):
                    inside = False
                    break
        if inside:
            return True
    return False


@njit(cache=True)
def first_rules(X, term_ptr, col, lo, hi, term_rule, allowed):
    """:func:`first_rule` of every row of the feature matrix ``X``: the first allowed rule that holds there (-1: none).

    Parameters
    ----------
    X : ndarray of float, shape (n_rows, n_features)
    term_ptr, col : ndarray of int
    lo, hi : ndarray of float
    term_rule : ndarray of int
    allowed : ndarray of bool

    Returns
    -------
    ndarray of int64, shape (n_rows,)

    Examples
    --------
    >>> import numpy as np
    >>> from polhom_logic.rules import Literal, Rule
    >>> from polhom_logic.rules.compiled import CompiledRules
    >>> c = CompiledRules({"near": Rule.conjunction([Literal("DTF", "<=", 2.0, True)]),
    ...                    "far": Rule.conjunction([Literal("DTF", ">=", 2.0, True)])}, ["DTF"])
    >>> first_rules(np.array([[1.0], [2.0], [3.0]]), c.term_ptr, c.col, c.lo, c.hi, c.term_rule,
    ...             np.ones(2, dtype=bool)).tolist()
    [0, 0, 1]
    """
    out = np.empty(X.shape[0], np.int64)
    for i in range(X.shape[0]):
        out[i] = first_rule(X[i], term_ptr, col, lo, hi, term_rule, allowed)
    return out


@njit(cache=True)
def _bisect(a, v, right):
    """Insertion point of ``v`` in the sorted ``a`` (NaNs last): after equal values with ``right``, before them without."""
    lo, hi = 0, a.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if a[mid] < v or (right and a[mid] == v):
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True)
def _narrowest(vals, col, lo, hi, j0, j1):
    """(start, stop, column) of the sorted slice that literals ``j0:j1``'s narrowest admits (the first such);
    column -1 and every row where there is no literal."""
    a, b, best = 0, vals.shape[1], -1
    for j in range(j0, j1):
        c = col[j]
        ja = _bisect(vals[c], lo[j], np.bool_(False))
        jb = _bisect(vals[c], hi[j], np.bool_(True))
        if best < 0 or jb - ja < b - a:
            a, b, best = ja, max(ja, jb), c
    return a, b, best


@njit(cache=True)
def first_rules_sorted(X, vals, order, term_ptr, col, lo, hi, term_rule, allowed):
    """:func:`first_rules` through sorted columns: each conjunction visits only the rows its most selective literal admits.

    Conjunctions are taken in order, and each claims the rows not yet claimed where it
    holds, so a row ends with the first rule that holds there, as in :func:`first_rules`;
    the work is the rows each conjunction's narrowest literal admits, not every row times
    every rule (thousands of narrow rules over a hundred thousand rows, in a lattice).

    Parameters
    ----------
    X, term_ptr, col, lo, hi, term_rule, allowed
        As for :func:`first_rules`.
    vals, order : ndarray, shape (n_features, n_rows)
        Each column's values sorted (NaNs last) and the rows in that order
        (``order[c] = argsort(X[:, c])``, ``vals[c] = X[order[c], c]``).

    Returns
    -------
    ndarray of int64, shape (n_rows,)

    Examples
    --------
    Two one-literal rules over one feature, ``x ≤ 2`` then ``x ≥ 2``:

    >>> import numpy as np
    >>> X = np.array([[3.0], [1.0], [2.0]])
    >>> order = np.argsort(X.T, axis=1, kind="stable")
    >>> first_rules_sorted(X, np.take_along_axis(X.T, order, 1), order, np.array([0, 1, 2]), np.array([0, 0]),
    ...                    np.array([-np.inf, 2.0]), np.array([2.0, np.inf]), np.array([0, 1]),
    ...                    np.ones(2, dtype=bool)).tolist()
    [1, 0, 0]
    """
    n = X.shape[0]
    out = np.full(n, -1, np.int64)
    left = n
    for t in range(term_ptr.shape[0] - 1):
        if left == 0:
            break
        r = term_rule[t]
        if not allowed[r]:
            continue
        a, b, best = _narrowest(vals, col, lo, hi, term_ptr[t], term_ptr[t + 1])
        for k in range(a, b):
            row = order[best, k] if best >= 0 else k
            if out[row] < 0 and _row_holds(X, row, col, lo, hi, term_ptr[t], term_ptr[t + 1]):
                out[row] = r
                left -= 1
    return out


@njit(cache=True)
def _literal_holds(X, col, lo, hi):
    """Where each literal holds (literals by rows), and how many literals fail on each row."""
    n_lits, n = col.shape[0], X.shape[0]
    holds = np.empty((n_lits, n), np.bool_)
    failing = np.zeros(n, np.int64)
    for i in range(n_lits):
        c = col[i]
        for s in range(n):
            v = X[s, c]
            h = v >= lo[i] and v <= hi[i]
            holds[i, s] = h
            if not h:
                failing[s] += 1
    return holds, failing


@njit(cache=True)
def prune_literals(X, col, lo, hi, pos, neg):
    """Which literals of a conjunction survive the greedy prune of rule induction (``True``: kept).

    Literal ``i`` holds where ``lo[i] ≤ X[row, col[i]] ≤ hi[i]``. Each round drops, among
    the kept literals whose removal lets no ``neg`` row satisfy the conjunction, the one
    that lets the most ``pos`` rows in (ties: the later literal); it stops when none may
    go. If a ``neg`` row satisfies the whole conjunction, none goes.

    Parameters
    ----------
    X : ndarray of float, shape (n_rows, n_features)
    col : ndarray of int
    lo, hi : ndarray of float
    pos, neg : ndarray of bool, shape (n_rows,)

    Returns
    -------
    ndarray of bool

    Examples
    --------
    >>> import numpy as np
    >>> X = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    >>> prune_literals(X, np.array([0, 1]), np.array([0.5, 0.5]), np.array([np.inf, np.inf]),
    ...                np.array([False, True, True]), np.array([True, False, False])).tolist()
    [True, False]
    """
    n_lits, n = col.shape[0], X.shape[0]
    holds, viol = _literal_holds(X, col, lo, hi)
    fails = ~holds
    keep = np.ones(n_lits, np.bool_)
    for s in range(n):
        if neg[s] and viol[s] == 0:
            return keep
    left = n_lits
    while left > 0:
        base = 0
        for s in range(n):
            if pos[s] and viol[s] == 0:
                base += 1
        best, best_in = -1, -1
        for i in range(n_lits):
            if not keep[i]:
                continue
            admitted, bad = base, False
            for s in range(n):
                if viol[s] == 1 and fails[i, s]:
                    if neg[s]:
                        bad = True
                        break
                    if pos[s]:
                        admitted += 1
            if not bad and admitted >= best_in:
                best, best_in = i, admitted
        if best < 0:
            break
        keep[best] = False
        left -= 1
        for s in range(n):
            if fails[best, s]:
                viol[s] -= 1
    return keep


@njit(cache=True)
def implied_literals(X, col, lo, hi):
    """Which literals of a conjunction to keep when, last first, each is dropped that the others imply on every row.

    A literal goes when the conjunction of the kept others has the same value as the whole
    conjunction on every row of ``X`` (literals as in :func:`prune_literals`).

    Parameters
    ----------
    X : ndarray of float, shape (n_rows, n_features)
    col : ndarray of int
    lo, hi : ndarray of float

    Returns
    -------
    ndarray of bool

    Examples
    --------
    >>> import numpy as np
    >>> X = np.array([[0.0], [1.0], [2.0]])
    >>> implied_literals(X, np.array([0, 0]), np.array([1.0, 0.5]), np.array([np.inf, np.inf])).tolist()
    [True, False]
    """
    n_lits, n = col.shape[0], X.shape[0]
    holds, failing = _literal_holds(X, col, lo, hi)
    target = failing == 0
    keep = np.ones(n_lits, np.bool_)
    for i in range(n_lits - 1, -1, -1):
        same = True
        for s in range(n):
            rest = failing[s] - (0 if holds[i, s] else 1)
            if (rest == 0) != target[s]:
                same = False
                break
        if same:
            keep[i] = False
            for s in range(n):
                if not holds[i, s]:
                    failing[s] -= 1
    return keep
