"""Array helpers the stages share: the sorted distinct values of integer index arrays, a matrix's sorted columns.

``np.unique`` on an integer array first builds a hash table (numpy 2.3 and later), which
on the search's row indices costs ten times a sort; :func:`sorted_unique` sorts and drops
repeats, the same result. :func:`sorted_columns` is the layout the compiled rule checks
search by bisection (``kernels.rows_where_sorted``, ``kernels.first_rules_sorted``);
:func:`distinct_rows` groups a matrix's equal rows, so a rule is checked once per distinct
row (``kernels.rows_where_distinct``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["sorted_unique", "sorted_columns", "distinct_rows"]


def sorted_unique(*arrays) -> np.ndarray:
    """The distinct values of the arrays together, ascending (``np.unique(np.concatenate(arrays))``).

    Examples
    --------
    >>> sorted_unique(np.array([5, 1, 5]), np.array([2, 1])).tolist()
    [1, 2, 5]
    >>> sorted_unique(np.zeros(0, dtype=np.intp)).tolist()
    []
    """
    x = np.concatenate(arrays) if len(arrays) > 1 else np.array(arrays[0], copy=True)
    x.sort()
    if len(x) < 2:
        return x
    keep = np.empty(len(x), dtype=bool)
    keep[0] = True
    np.not_equal(x[1:], x[:-1], out=keep[1:])
    return x[keep]


def sorted_columns(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each column of ``X`` sorted (NaNs last, ties in row order) and its rows in that order.

    Returns
    -------
    vals, order : ndarray, shape (n_features, n_rows)
        ``order[c] = argsort(X[:, c])`` (stable) and ``vals[c] = X[order[c], c]``, C-contiguous.

    Examples
    --------
    >>> vals, order = sorted_columns(np.array([[3.0, 0.0], [1.0, np.nan], [2.0, 0.0]]))
    >>> vals.tolist()[0], order.tolist()
    ([1.0, 2.0, 3.0], [[1, 2, 0], [0, 2, 1]])
    """
    order = np.ascontiguousarray(np.argsort(X, axis=0, kind="stable").T)
    return np.take_along_axis(X.T, order, axis=1), order


def distinct_rows(X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``X``'s distinct rows (equal bytes: a NaN only equals a NaN of the same bits) and the rows of each.

    Returns
    -------
    first : ndarray of int, shape (n_distinct,)
        The first row of each distinct row, so ``X[first]`` are the distinct rows.
    ptr, members : ndarray of int
        The rows equal to distinct row ``u`` are ``members[ptr[u]:ptr[u + 1]]``, ascending.

    Examples
    --------
    >>> first, ptr, members = distinct_rows(np.array([[1.0, 2.0], [0.0, 5.0], [1.0, 2.0]]))
    >>> first.tolist(), [members[ptr[u]:ptr[u + 1]].tolist() for u in range(len(first))]
    ([1, 0], [[1], [0, 2]])
    """
    X = np.ascontiguousarray(X)
    if X.shape[0] == 0:
        return np.zeros(0, dtype=np.intp), np.zeros(1, dtype=np.intp), np.zeros(0, dtype=np.intp)
    rows = X.view(np.dtype((np.void, X.dtype.itemsize * X.shape[1]))).ravel()
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    members = np.argsort(inverse, kind="stable")
    ptr = np.zeros(len(first) + 1, dtype=np.intp)
    np.cumsum(np.bincount(inverse, minlength=len(first)), out=ptr[1:])
    return first, ptr, members
