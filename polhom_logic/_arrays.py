"""Array helpers the stages share: the sorted distinct values of integer index arrays.

``np.unique`` on an integer array first builds a hash table (numpy 2.3 and later), which
on the search's row indices costs ten times a sort; :func:`sorted_unique` sorts and drops
repeats, the same result.
"""

from __future__ import annotations

import numpy as np

__all__ = ["sorted_unique"]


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
