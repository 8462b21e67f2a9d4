"""Array helpers the stages share: the sorted distinct values of integer index arrays, a matrix's sorted columns.

``np.unique`` on an integer array first builds a hash table (numpy 2.3 and later), which
on the search's row indices costs ten times a sort; :func:`sorted_unique` sorts and drops
repeats, the same result. :func:`sorted_columns` is the layout the compiled rule checks
search by bisection (``kernels.rows_where_sorted``, ``kernels.first_rules_sorted``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["sorted_unique", "sorted_columns"]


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
