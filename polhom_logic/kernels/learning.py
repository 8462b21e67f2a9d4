"""Q-learning with Boltzmann exploration, compiled (its readable twin: :func:`polhom_logic.learning.q_block_reference`).

See :mod:`polhom_logic.kernels` for the conventions every kernel follows.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._common import _outcome, _rate

__all__ = ["q_block"]


@njit(cache=True)
def q_block(Q, N, nxt, cum, rew, dne, choose, uni, restarts, rho, gamma, alpha, rates, omega, max_len, st):
    """One block of tabular Q-learning steps with Boltzmann exploration at temperature ``rho``.

    ``Q`` and ``N`` have shape ``(S, A)``; ``nxt``, ``cum``, ``rew``, ``dne`` shape
    ``(S, A, 3)``. Step ``i`` of the block draws its action from the soft-max
    ``p(a) ∝ exp((Q(s, a) − max Q(s, ·)) / rho)`` by inverting its distribution at
    ``choose[i]``, draws the outcome with ``uni[i]``, and backs up
    ``Q(s, a) += rate (r + γ max Q(s', ·) − Q(s, a))``; the rate is ``alpha`` when
    ``alpha > 0``, else the visit-count rate ``rates[n]`` (``(1 + n)^−ω`` past the table).
    An episode that ends or reaches ``max_len`` steps restarts at the next entry of
    ``restarts``.

    Parameters
    ----------
    Q, N : ndarray of shape (S, A)
        Action values and visit counts (updated in place).
    nxt, cum, rew, dne : ndarray of shape (S, A, 3)
        The world's outcomes, cumulative probabilities, rewards, episode ends.
    choose, uni : ndarray of float
        One uniform draw per step for the choice and for the outcome.
    restarts : ndarray of int
        Start states of the episodes that begin in this block.
    rho, gamma, alpha : float
    rates : ndarray of float
        ``(1 + n)^−ω`` for small ``n``.
    omega : float
    max_len : int
    st : ndarray of int
        ``[s, episode_length, episodes]`` (updated in place).

    Returns
    -------
    int
        How many choices were not greedy.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
    >>> nxt, cum, rew, dne = w.kernel_arrays
    >>> Q, N = np.zeros((w.n_states, 3)), np.zeros((w.n_states, 3), dtype=np.int64)
    >>> st = np.array([w.start_states[0], 0, 1], dtype=np.int64)
    >>> u = np.full(100, 0.5)
    >>> n = q_block(Q, N, nxt, cum, rew, dne, u, u, w.start_states[:4], 1.0, 0.99, 1.0, np.ones(1), 0.55, 1000, st)
    >>> 0 <= n <= 100, bool((Q != 0).any())          # a constant rate: N is left alone
    (True, True)
    """
    A = Q.shape[1]
    s, ep_len, episodes = st[0], st[1], st[2]
    r_i = 0
    nongreedy = 0
    w = np.empty(A)
    for i in range(uni.shape[0]):
        mq = Q[s, 0]
        for a in range(1, A):
            if Q[s, a] > mq:
                mq = Q[s, a]
        total = 0.0
        for a in range(A):
            w[a] = math.exp((Q[s, a] - mq) / rho)
            total += w[a]
        target_w = choose[i] * total
        best = A - 1
        acc = 0.0
        for a in range(A):
            acc += w[a]
            if target_w < acc:
                best = a
                break
        qa = Q[s, best]
        if qa < mq:
            nongreedy += 1
        k = _outcome(cum[s, best], uni[i])
        s2 = nxt[s, best, k]
        end = dne[s, best, k]
        if end:
            target = rew[s, best, k]
        else:
            m = Q[s2, 0]
            for a in range(1, A):
                if Q[s2, a] > m:
                    m = Q[s2, a]
            target = rew[s, best, k] + gamma * m
        if alpha > 0.0:
            rate = alpha
        else:
            n = N[s, best]
            N[s, best] = n + 1
            rate = _rate(n, rates, omega)
        Q[s, best] = qa + rate * (target - qa)
        ep_len += 1
        if end or ep_len >= max_len:
            s = restarts[r_i]
            r_i += 1
            ep_len = 0
            episodes += 1
        else:
            s = s2
    st[0], st[1], st[2] = s, ep_len, episodes
    return nongreedy
