"""Options run to their end: one call's outcome, greedy rollouts over options, every call's outcomes at once.

See :mod:`polhom_logic.kernels` for the conventions every kernel follows.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._common import SLIP_VISITS, _outcome, _path_buffers

__all__ = ["option_outcome", "rollout_return", "macro_outcomes"]


@njit(cache=True)
def option_outcome(s, k, opt_action, opt_avail, opt_arrived, bound, nxt, cum, rew, dne, stochastic,
                   gamma, buf, bi, seen, stamp, path_s, path_a, path_r, path_s2, path_d):
    """Run option ``k`` from ``s`` to its termination (the rules of :func:`~polhom_logic.reuse.run_option`).

    Parameters
    ----------
    s, k : int
        The start state and the option.
    opt_action, opt_avail, opt_arrived : ndarray of shape (K, S)
        The options' actions, availability and goals.
    bound : ndarray of int
        Their step caps.
    nxt, cum, rew, dne : ndarray of shape (S, A, 3)
    stochastic : bool
    gamma : float
    buf : ndarray of float
        Uniform draws for the outcomes (stochastic worlds), read from ``bi`` on.
    bi : int
    seen : ndarray of int, shape (S, 2)
        ``seen[x, 0] == stamp`` marks the states this call has visited, ``seen[x, 1]``
        counts the visits.
    stamp : int
        A number no earlier call used.
    path_s, path_a, path_r, path_s2, path_d : ndarray
        Receive each primitive step.

    Returns
    -------
    tuple
        ``(s_end, discounted reward, steps, episode_done, buffer_index)``.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.reuse import general_options
    >>> from polhom_logic.reuse.macro import _option_arrays
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> w = GridWorld("e4_types_open", ReachDoor(goal=0))
    >>> act, avail, arrived, bound = _option_arrays(w, general_options(load_reach_door_skill(), w))
    >>> s = int(np.flatnonzero(avail[0])[0])
    >>> nxt, cum, rew, dne = w.kernel_arrays
    >>> path = _path_buffers(bound)
    >>> end, r, tau, done, _ = option_outcome(s, 0, act, avail, arrived, bound, nxt, cum, rew, dne, False, 0.99,
    ...                                       np.zeros(1), 0, np.zeros((w.n_states, 2), dtype=np.int64), 1, *path)
    >>> bool(done), bool(w.goal_mask[end])
    (True, True)
    """
    limit = SLIP_VISITS if stochastic else 1
    cur = s
    seen[cur, 0] = stamp
    seen[cur, 1] = 1
    total = 0.0
    disc = 1.0
    tau = 0
    while True:
        a = opt_action[k, cur]
        kk = 0
        if stochastic:
            kk = _outcome(cum[cur, a], buf[bi])
            bi += 1
        s2 = nxt[cur, a, kk]
        r = rew[cur, a, kk]
        d = dne[cur, a, kk]
        path_s[tau], path_a[tau], path_r[tau], path_s2[tau], path_d[tau] = cur, a, r, s2, d
        total += disc * r
        disc *= gamma
        tau += 1
        if d:
            return s2, total, tau, True, bi
        if opt_arrived[k, s2] or not opt_avail[k, s2] or tau >= bound[k]:
            return s2, total, tau, False, bi
        if seen[s2, 0] != stamp:
            seen[s2, 0] = stamp
            seen[s2, 1] = 0
        seen[s2, 1] += 1
        if seen[s2, 1] > limit:
            return s2, total, tau, False, bi
        cur = s2


@njit(cache=True)
def rollout_return(choice, starts, nxt, cum, rew, dne, opt_action, opt_avail, opt_arrived, bound, gamma, gpow, cap, buf):
    """Mean discounted return of fixed greedy choices (``choice[s]``: action or ``A + k`` for option ``k``) from ``starts``.

    One rollout per start, each ``cap`` primitive steps at most (an option started
    before the cap runs to its end); outcomes are drawn from ``buf`` in order, so it must
    hold ``len(starts) * (cap + max(bound))`` entries. ``gpow[k] = γ^k``.

    Parameters
    ----------
    choice : ndarray of int
        Per state: a primitive action, or ``A + k`` for option ``k``.
    starts : ndarray of int
    nxt, cum, rew, dne : ndarray of shape (S, A, 3)
    opt_action, opt_avail, opt_arrived : ndarray of shape (K, S)
    bound : ndarray of int
    gamma : float
    gpow : ndarray of float
    cap : int
    buf : ndarray of float

    Returns
    -------
    float

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.learning import value_iteration
    >>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0), stochastic=True)
    >>> nxt, cum, rew, dne = w.kernel_arrays
    >>> none = np.zeros((0, w.n_states), dtype=np.int64)
    >>> greedy = value_iteration(w).q.argmax(axis=1)
    >>> ret = rollout_return(greedy, w.start_states[:50], nxt, cum, rew, dne, none, none.astype(bool), none.astype(bool),
    ...                      np.ones(0, dtype=np.int64), 0.99, 0.99 ** np.arange(2), 500, np.random.default_rng(0).random(50 * 501))
    >>> ret > 50
    True
    """
    S = nxt.shape[0]
    A = nxt.shape[1]
    seen = np.zeros((S, 2), dtype=np.int64)
    ps, pa, pr, ps2, pd = _path_buffers(bound)
    bi = 0
    stamp = 0
    total = 0.0
    for i in range(starts.shape[0]):
        s = starts[i]
        g = 1.0
        ret = 0.0
        t = 0
        while t < cap:
            b = choice[s]
            if b < A:
                kk = _outcome(cum[s, b], buf[bi])
                bi += 1
                ret += g * rew[s, b, kk]
                g *= gamma
                t += 1
                d = dne[s, b, kk]
                s = nxt[s, b, kk]
            else:
                stamp += 1
                s, r, tau, d, bi = option_outcome(s, b - A, opt_action, opt_avail, opt_arrived, bound, nxt, cum, rew, dne,
                                                  np.bool_(True), gamma, buf, np.int64(bi), seen, stamp, ps, pa, pr,
                                                  ps2, pd)
                ret += g * r
                g *= gpow[tau]
                t += tau
            if d:
                break
        total += ret
    return total / starts.shape[0]


@njit(cache=True)
def macro_outcomes(opt_action, opt_avail, opt_arrived, bound, nxt, cum, rew, dne, gamma):
    """Deterministic worlds: every option's outcome from every state where it is available.

    Returns ``(next, reward, steps, done)`` of shape ``(K, S)`` (``next = -1`` where the
    option is unavailable) and its primitive paths in CSR form: ``ptr`` over
    ``s * K + k`` and the arrays ``(s, a, r, s', done)`` of the steps.

    Parameters
    ----------
    opt_action, opt_avail, opt_arrived : ndarray of shape (K, S)
    bound : ndarray of int
    nxt, cum, rew, dne : ndarray of shape (S, A, 3)
    gamma : float

    Returns
    -------
    tuple
        ``(next, reward, steps, done, ptr, path_s, path_a, path_r, path_s2, path_d)``.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.reuse import general_options
    >>> from polhom_logic.reuse.macro import _option_arrays
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> w = GridWorld("e4_types_open", ReachDoor(goal=0))
    >>> act, avail, arrived, bound = _option_arrays(w, general_options(load_reach_door_skill(), w))
    >>> out = macro_outcomes(act, avail, arrived, bound, *w.kernel_arrays, 0.99)
    >>> out[0].shape == (2, w.n_states), int(out[2].max()) > 1
    (True, True)
    """
    K, S = opt_action.shape
    out_n = np.full((K, S), -1, dtype=np.int64)
    out_r = np.zeros((K, S))
    out_t = np.ones((K, S), dtype=np.int64)
    out_d = np.zeros((K, S), dtype=np.bool_)
    # the paths' buffers grow as they fill, every call with room for its longest run: its step cap, or S steps (in a
    # deterministic world a run ends where a state repeats). Sized for every call at once they would take (available
    # states x cap) entries: gigabytes for a large world's own options (cap 10 x states).
    cap = 4 * S + 1
    ptr = np.zeros(S * K + 1, dtype=np.int64)
    path_s = np.empty(cap, dtype=np.int64)
    path_a = np.empty(cap, dtype=np.int64)
    path_r = np.empty(cap)
    path_s2 = np.empty(cap, dtype=np.int64)
    path_d = np.empty(cap, dtype=np.bool_)
    seen = np.zeros((S, 2), dtype=np.int64)
    buf = np.zeros(1)
    stamp = 0
    n = 0
    for s in range(S):
        for k in range(K):
            if opt_avail[k, s]:
                room = min(bound[k], S + 1)
                if n + room > cap:
                    cap = max(2 * cap, n + room)
                    grown_s, grown_a, grown_r = np.empty(cap, np.int64), np.empty(cap, np.int64), np.empty(cap, np.float64)
                    grown_s2, grown_d = np.empty(cap, np.int64), np.empty(cap, np.bool_)
                    grown_s[:n], grown_a[:n], grown_r[:n], grown_s2[:n], grown_d[:n] = (
                        path_s[:n], path_a[:n], path_r[:n], path_s2[:n], path_d[:n])
                    path_s, path_a, path_r, path_s2, path_d = grown_s, grown_a, grown_r, grown_s2, grown_d
                stamp += 1
                s2, r, tau, d, _ = option_outcome(s, k, opt_action, opt_avail, opt_arrived, bound, nxt, cum, rew, dne,
                                                  np.bool_(False), gamma, buf, np.int64(0), seen, stamp, path_s[n:],
                                                  path_a[n:], path_r[n:], path_s2[n:], path_d[n:])
                out_n[k, s], out_r[k, s], out_t[k, s], out_d[k, s] = s2, r, tau, d
                n += tau
            ptr[s * K + k + 1] = n
    return out_n, out_r, out_t, out_d, ptr, path_s[:n], path_a[:n], path_r[:n], path_s2[:n], path_d[:n]


@njit(cache=True)
def greedy_chain_returns(q, nxt, rew, disc, done, starts, doublings):
    """The greedy policy's exact return from each start of a deterministic world (the learning curve's evaluation).

    The compiled twin of :func:`polhom_logic.reuse.macro._exact_return` before its mean:
    each state's greedy choice (the first maximum of its row of ``q``) is one transition
    of the macro table (``nxt``, ``rew``, ``disc``, ``done``), and pointer doubling sums
    ``2^doublings`` of them (:func:`polhom_logic.reuse.chain_return`), operation for
    operation, so the returns are the same to the bit.

    Parameters
    ----------
    q : ndarray of float, shape (n_states, n_actions)
        The learner's values (primitive actions, then options).
    nxt, rew, disc, done : ndarray, shape (n_states, n_actions)
        The macro table's next state (``< 0``: it stays), reward, ``γ^τ`` and end flag.
    starts : ndarray of int
    doublings : int
        ``2^doublings`` transitions are summed (fewer once every chain has ended).

    Returns
    -------
    ndarray of float
        The return from each start.

    Examples
    --------
    A corridor 0 → 1 → 2, one action; entering 2 ends the episode with reward 1:

    >>> q = np.zeros((3, 1))
    >>> nxt = np.array([[1], [2], [-1]]); rew = np.array([[0.0], [1.0], [0.0]])
    >>> disc = np.full((3, 1), 0.9); done = np.array([[False], [True], [True]])
    >>> greedy_chain_returns(q, nxt, rew, disc, done, np.array([0, 1]), 12)
    array([0.9, 1. ])
    """
    n = q.shape[0]
    N = np.empty(n, dtype=np.int64)
    R = np.empty(n)
    D = np.empty(n)
    for s in range(n):
        a = 0
        best = q[s, 0]
        for b in range(1, q.shape[1]):
            if q[s, b] > best:
                best = q[s, b]
                a = b
        t = nxt[s, a]
        N[s] = s if t < 0 else t
        R[s] = float(rew[s, a])
        D[s] = disc[s, a] * (0.0 if done[s, a] else 1.0)
    R2 = np.empty(n)
    D2 = np.empty(n)
    N2 = np.empty(n, dtype=np.int64)
    for _ in range(doublings):
        if D.max() == 0.0:            # every chain has ended: more doublings add exactly nothing
            break
        for s in range(n):
            R2[s] = R[s] + D[s] * R[N[s]]
            D2[s] = D[s] * D[N[s]]
            N2[s] = N[N[s]]
        R, R2 = R2, R
        D, D2 = D2, D
        N, N2 = N2, N
    out = np.empty(len(starts))
    for i in range(len(starts)):
        out[i] = R[starts[i]]
    return out
