"""Helpers the compiled loops share: one outcome draw, the learning rate, a row maximum, path buffers.

See :mod:`polhom_logic.kernels` for the conventions every kernel follows.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["SLIP_VISITS"]


@njit(cache=True)
def _outcome(cum_row, u):
    # which outcome a uniform u picks, for cumulative probabilities cum_row (the last one is inf)
    k = 0
    while k < cum_row.shape[0] - 1 and u >= cum_row[k]:
        k += 1
    return k


@njit(cache=True)
def _rate(n, rates, omega):
    if n < rates.shape[0]:
        return rates[n]
    return (1.0 + n) ** -omega


@njit(cache=True)
def _row_max(Q, s):
    m = Q[s, 0]
    for b in range(1, Q.shape[1]):
        if Q[s, b] > m:
            m = Q[s, b]
    return m


@njit(cache=True)
def _path_buffers(bound):
    """Scratch arrays ``(s, a, r, s', done)`` for the longest option path the bounds allow."""
    n = 2
    for k in range(bound.shape[0]):
        if bound[k] + 1 > n:
            n = bound[k] + 1
    return (np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64), np.empty(n),
            np.empty(n, dtype=np.int64), np.empty(n, dtype=np.bool_))


#: How often an option may visit one state in one call before it ends (it makes no
#: progress): once in deterministic worlds (any repeat is a cycle), three times in
#: stochastic ones (a slip and the corrective turn revisit a state; see run_option).
SLIP_VISITS = 3


@njit(cache=True)
def _sort_ints(a):
    """Sort the int array ``a`` in place, ascending (heapsort).

    The same result as ``a.sort()`` (a sorted sequence of integers is unique), without
    compiling numba's quicksort into every kernel that sorts: about 2 s of a fresh
    install's first run (measured with numba's compile events).
    """
    n = a.shape[0]
    for root in range(n // 2 - 1, -1, -1):
        _sift_int(a, root, n)
    for end in range(n - 1, 0, -1):
        t = a[0]
        a[0] = a[end]
        a[end] = t
        _sift_int(a, 0, end)


@njit(cache=True)
def _sift_int(a, root, end):
    """Restore the max-heap of ``a[:end]`` below ``root``."""
    while True:
        child = 2 * root + 1
        if child >= end:
            return
        if child + 1 < end and a[child + 1] > a[child]:
            child += 1
        if a[root] >= a[child]:
            return
        t = a[root]
        a[root] = a[child]
        a[child] = t
        root = child
