"""The decision-reduction utility's inner loops over sampled trajectories.

See :mod:`polhom_logic.kernels` for the conventions every kernel follows.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._common import _sorted_ints

__all__ = ["utility_delta", "utility_terms"]


@njit(cache=True)
def utility_delta(states, order, indptr, m, traj, starts, ends, matched, runs, flag_q, flag_h, acc_m, acc_r):
    """What reproducing ``states`` changes in a utility's trajectory statistics (the search's scorer).

    ``order[indptr[s]:indptr[s + 1]]`` are the positions where state ``s`` was visited; ``m``
    marks the positions already reproduced; ``traj``, ``starts``, ``ends`` place positions in
    trajectories. Returns the newly reproduced positions, the trajectories they touch
    (sorted) and those trajectories' new ``matched`` and ``runs`` (positions reproduced, and
    maximal runs of them). ``flag_q``, ``flag_h`` (bool) and ``acc_m``, ``acc_r`` (float)
    are zeroed work arrays over positions and trajectories; they are zero again on return.

    Parameters
    ----------
    states, order, indptr : ndarray of int
    m : ndarray of bool
    traj, starts, ends : ndarray of int
    matched, runs : ndarray of float
    flag_q, flag_h : ndarray of bool
    acc_m, acc_r : ndarray of float

    Returns
    -------
    tuple of ndarray
        ``(pos, h, matched[h] + Δ, runs[h] + Δ)``.

    Examples
    --------
    >>> pos, h, mt, rn = utility_delta(np.array([1]), np.array([0, 1, 2]), np.array([0, 1, 2, 3]),
    ...                                np.array([True, False, False]), np.zeros(3, np.int64), np.array([0]), np.array([3]),
    ...                                np.array([1.0]), np.array([1.0]), np.zeros(3, np.bool_), np.zeros(1, np.bool_),
    ...                                np.zeros(1), np.zeros(1))
    >>> pos.tolist(), h.tolist(), mt.tolist(), rn.tolist()     # position 1 joins the run at position 0
    ([1], [0], [2.0], [1.0])
    """
    n = 0
    for s in states:
        n += indptr[s + 1] - indptr[s]
    pos = np.empty(n, dtype=np.int64)
    k = 0
    for s in states:
        for j in range(indptr[s], indptr[s + 1]):
            p = order[j]
            if not m[p]:
                pos[k] = p
                k += 1
    pos = pos[:k]
    qs = np.empty(2 * k, dtype=np.int64)
    nq = 0
    hs = np.empty(k, dtype=np.int64)
    nh = 0
    for p in pos:
        if not flag_q[p]:
            flag_q[p] = True
            qs[nq] = p
            nq += 1
        if p + 1 < ends[traj[p]] and not flag_q[p + 1]:
            flag_q[p + 1] = True
            qs[nq] = p + 1
            nq += 1
        h = traj[p]
        acc_m[h] += 1.0
        if not flag_h[h]:
            flag_h[h] = True
            hs[nh] = h
            nh += 1
    for i in range(nq):                       # the runs that start at each touched position, before ...
        q = qs[i]
        first = m[q] and (q == starts[traj[q]] or not m[q - 1])
        acc_r[traj[q]] -= 1.0 if first else 0.0
    for p in pos:
        m[p] = True
    for i in range(nq):                       # ... and after the new positions are reproduced
        q = qs[i]
        first = m[q] and (q == starts[traj[q]] or not m[q - 1])
        acc_r[traj[q]] += 1.0 if first else 0.0
    for p in pos:
        m[p] = False
    hs = _sorted_ints(hs[:nh])
    new_m = np.empty(nh)
    new_r = np.empty(nh)
    for i in range(nh):
        h = hs[i]
        new_m[i] = matched[h] + acc_m[h]
        new_r[i] = runs[h] + acc_r[h]
        acc_m[h] = 0.0
        acc_r[h] = 0.0
        flag_h[h] = False
    for i in range(nq):
        flag_q[qs[i]] = False
    return pos, hs, new_m, new_r


@njit(cache=True)
def utility_terms(h, matched, runs, seen, new_m, new_r, lengths, scale, e_dec, mean_len):
    """Per touched trajectory ``h``: its utility term with the new statistics (``seen``) minus its old one.

    The term of trajectory ``j`` is ``scale · ((matched − runs) / e_dec − seen · (1 − matched / L_j) / mean_len)``
    (:mod:`polhom_logic.utility.scoring`), evaluated in the same order as its numpy twin.

    Parameters
    ----------
    h : ndarray of int
    matched, runs : ndarray of float
    seen : ndarray of bool
    new_m, new_r : ndarray of float
        The statistics of ``h`` after the change.
    lengths : ndarray of int
    scale, e_dec, mean_len : float

    Returns
    -------
    ndarray of float

    Examples
    --------
    >>> utility_terms(np.array([0]), np.array([0.0]), np.array([0.0]), np.array([False]), np.array([2.0]), np.array([1.0]),
    ...               np.array([4]), 1.0, 2.0, 4.0).tolist()
    [0.375]
    """
    out = np.empty(h.shape[0])
    for i in range(h.shape[0]):
        j = h[i]
        L = lengths[j]
        old = scale * ((matched[j] - runs[j]) / e_dec - (1.0 if seen[j] else 0.0) * (1.0 - matched[j] / L) / mean_len)
        new = scale * ((new_m[i] - new_r[i]) / e_dec - 1.0 * (1.0 - new_m[i] / L) / mean_len)
        out[i] = new - old
    return out
