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
