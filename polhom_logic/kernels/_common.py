"""Helpers the compiled loops share: one outcome draw, the learning rate, a row maximum, path buffers, a heapsort.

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
def _sift(v, idx, root, end):
    """Restore the max-heap of ``v[idx[:end]]`` below ``root``."""
    while True:
        child = 2 * root + 1
        if child >= end:
            return
        if child + 1 < end and v[idx[child + 1]] > v[idx[child]]:
            child += 1
        if v[idx[root]] >= v[idx[child]]:
            return
        t = idx[root]
        idx[root] = idx[child]
        idx[child] = t
        root = child


@njit(cache=True)
def _argsort(v, m, idx):
    """``idx[:m]`` the order of ``v[:m]`` ascending (heapsort: order among equal values unspecified)."""
    for i in range(m):
        idx[i] = i
    for root in range(m // 2 - 1, -1, -1):
        _sift(v, idx, root, m)
    for end in range(m - 1, 0, -1):
        t = idx[0]
        idx[0] = idx[end]
        idx[end] = t
        _sift(v, idx, np.int64(0), end)


@njit(cache=True)
def _sorted_ints(a):
    """``a`` (ints) sorted ascending, by :func:`_argsort`'s heapsort.

    The same result as ``np.sort(a)`` (a sorted sequence of integers is unique), without
    compiling numba's quicksort into the kernels that sort: about 2 s of a fresh
    install's first run (measured with numba's compile events).
    """
    idx = np.empty(a.shape[0], np.int64)
    _argsort(a, a.shape[0], idx)
    return a[idx]
