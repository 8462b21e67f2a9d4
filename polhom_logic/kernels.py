"""Compiled step-by-step loops: Q-learning, SMDP Q-learning with options, greedy rollouts.

The learning stages hand these kernels a world's arrays (``next_state``, cumulative
outcome probabilities, ``reward``, ``done``), the learner's tables and a buffer of random
numbers drawn from the caller's seeded :class:`numpy.random.Generator`; the kernels draw
nothing themselves, so the same seed gives the same result whatever runs the loop. Each
kernel has a readable pure-Python twin beside the code that calls it
(:func:`polhom_logic.learning.q_block_reference`, :func:`polhom_logic.reuse.smdp.smdp_reference`),
and the tests pin every kernel to its twin exactly (same buffers in, same Q out).

Compiled with numba (``cache=True``: a process loads the machine code a previous one
wrote instead of compiling again; see ``docs/decisions.md`` for the first-call cost).

State vectors
-------------
Kernels that stop and resume (at an evaluation point, or when the random buffer runs
low) keep their position in a small int64 array ``st``:

* Q-learning: ``[s, episode_length, episodes]``;
* SMDP: ``[s, episode_steps, episodes, option_calls, option_steps, t, buffer_index,
  in_episode, model_overflow]`` (see :data:`SMDP_STATE`).

References
----------
S. Rajendran, "Autonomous abstraction of policies based on policy homomorphism",
PhD thesis, University of Texas at Arlington, 2009, Section 2.3 (Q-learning) and
Section 7.1 (options and SMDP Q-learning).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["q_block", "smdp_run", "option_outcome", "rollout_return", "macro_outcomes", "first_rule", "utility_delta", "utility_terms",
           "SMDP_STATE", "SLIP_VISITS", "MODEL_ENDS", "model_backup", "option_model", "option_backup", "model_sweep", "outcome_slot",
           "smdp_buffer_need"]

#: Names of the entries of the SMDP kernel's state vector, in order (``model_overflow``: samples
#: of an option's model that found all :data:`MODEL_ENDS` end-state slots taken, see :func:`option_model`).
SMDP_STATE = ("s", "ep_t", "episodes", "calls", "opt_steps", "t", "bi", "in_episode", "model_overflow")

#: End states an option's learned model keeps per start state (``backup="model"``).
MODEL_ENDS = 32


def smdp_buffer_need(max_bound: int) -> int:
    """Uniform draws one SMDP decision may consume: choice (2), a primitive's outcome or an option's steps, an episode start.

    Parameters
    ----------
    max_bound : int
        The longest option's step cap.

    Returns
    -------
    int

    Examples
    --------
    >>> smdp_buffer_need(100)
    104
    """
    return 4 + max(int(max_bound), 1)


@njit(cache=True)
def _outcome(cum_row, u):
    # which of up to three outcomes a uniform u picks, for cumulative probabilities cum_row
    if u < cum_row[0]:
        return 0
    if u < cum_row[1]:
        return 1
    return 2


@njit(cache=True)
def _rate(n, rates, omega):
    if n < rates.shape[0]:
        return rates[n]
    return (1.0 + n) ** -omega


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
    >>> from polhom_logic.reuse.smdp import _option_arrays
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
def model_backup(Q, counts, n, s, b, nxt, rew, dne, gamma):
    """Expected backup of primitive ``b`` at ``s`` under the outcome frequencies seen so far.

    ``counts[s, b, j]`` is how often outcome ``j`` (``nxt[s, b, j]``, ``rew[s, b, j]``)
    followed ``b`` in ``s``, ``n`` their sum; the value is
    ``Σ_j counts_j / n · (r_j + γ max Q(s'_j))`` (no ``max`` after an episode's end).

    Parameters
    ----------
    Q : ndarray, shape (S, B)
    counts : ndarray of int, shape (S, A, 3)
    n : int
    s, b : int
    nxt, rew, dne : ndarray, shape (S, A, 3)
    gamma : float

    Returns
    -------
    float

    Examples
    --------
    >>> Q = np.array([[0.0], [10.0]])
    >>> counts = np.array([[[3, 1, 0]], [[0, 0, 0]]])
    >>> nxt = np.array([[[1, 0, 0]], [[1, 1, 1]]]); rew = -np.ones((2, 1, 3)); dne = np.zeros((2, 1, 3), dtype=bool)
    >>> model_backup(Q, counts, 4, 0, 0, nxt, rew, dne, 0.5)     # 3/4 · (-1 + 5) + 1/4 · (-1 + 0)
    2.75
    """
    tot = 0.0
    for j in range(nxt.shape[2]):
        c = counts[s, b, j]
        if c > 0:
            v = rew[s, b, j]
            if not dne[s, b, j]:
                v += gamma * _row_max(Q, nxt[s, b, j])
            tot += c * v
    return tot / n


@njit(cache=True)
def outcome_slot(nxt, rew, s, a, s2, r):
    """Which outcome slot ``j`` of ``(s, a)`` gave next state ``s2`` and reward ``r`` (the first if several did).

    Slots with the same next state and reward back up to the same value, so counting the
    first is exact.

    Parameters
    ----------
    nxt, rew : ndarray, shape (S, A, 3)
    s, a, s2 : int
    r : float

    Returns
    -------
    int

    Examples
    --------
    >>> nxt = np.array([[[4, 5, 4]]]); rew = np.zeros((1, 1, 3))
    >>> outcome_slot(nxt, rew, 0, 0, 4, 0.0), outcome_slot(nxt, rew, 0, 0, 5, 0.0)
    (0, 1)
    """
    for j in range(nxt.shape[2]):
        if nxt[s, a, j] == s2 and rew[s, a, j] == r:
            return j
    return 0


@njit(cache=True)
def option_model(Q, ends, wts, rsum, n, s, k, r, disc, s2, d, st):
    """Add one execution of option ``k`` from ``s`` to its learned model; returns the model's backup.

    The model (the option's multi-time model, Sutton, Precup & Singh 1999) keeps per
    start state the number of executions ``n[s, k]``, the sum of their discounted rewards
    ``rsum[s, k]`` and, per end state ``ends[s, k, m]`` (``-1``: free slot), the sum of
    ``γ^τ`` over the executions that ended there (``wts``); an execution that ended the
    episode adds its reward only. The backup is
    ``(rsum + Σ_m wts_m · max Q(end_m)) / n``. When all :data:`MODEL_ENDS` slots are taken
    the new end state's weight joins the last slot and ``st[8]`` counts it.

    Parameters
    ----------
    Q : ndarray, shape (S, B)
    ends, wts : ndarray, shape (S, K, MODEL_ENDS)
    rsum : ndarray, shape (S, K)
    n : ndarray of int, shape (S, K)
    s, k : int
    r, disc : float
        The execution's discounted reward and ``γ^τ``.
    s2 : int
    d : bool
    st : ndarray of int
        The SMDP state vector.

    Returns
    -------
    float

    Examples
    --------
    >>> Q = np.array([[0.0], [10.0]])
    >>> ends = np.full((2, 1, MODEL_ENDS), -1); wts = np.zeros((2, 1, MODEL_ENDS)); rsum = np.zeros((2, 1))
    >>> n = np.zeros((2, 1), dtype=np.int64); st = np.zeros(9, dtype=np.int64)
    >>> option_model(Q, ends, wts, rsum, n, 0, 0, -2.0, 0.5, 1, False, st)      # -2 + 0.5 · 10
    3.0
    >>> option_model(Q, ends, wts, rsum, n, 0, 0, 4.0, 1.0, 1, True, st)       # (3 + 4) / 2
    3.5
    """
    n[s, k] += 1
    rsum[s, k] += r
    M = ends.shape[2]
    if not d:
        slot = M - 1
        for m in range(M):
            if ends[s, k, m] == s2:
                slot = m
                break
            if ends[s, k, m] < 0:
                ends[s, k, m] = s2
                slot = m
                break
        if ends[s, k, slot] != s2:
            st[8] += 1
        wts[s, k, slot] += disc
    return option_backup(Q, ends, wts, rsum, n, s, k)


@njit(cache=True)
def option_backup(Q, ends, wts, rsum, n, s, k):
    """The backup of option ``k``'s learned model at ``s``: ``(rsum + Σ_m wts_m · max Q(end_m)) / n``.

    Parameters
    ----------
    Q, ends, wts, rsum, n, s, k
        As for :func:`option_model`, which adds an execution first.

    Returns
    -------
    float

    Examples
    --------
    >>> Q = np.array([[0.0], [10.0]])
    >>> ends = np.full((2, 1, MODEL_ENDS), -1); ends[0, 0, 0] = 1
    >>> wts = np.zeros((2, 1, MODEL_ENDS)); wts[0, 0, 0] = 0.5
    >>> option_backup(Q, ends, wts, np.array([[-2.0], [0.0]]), np.array([[1], [0]]), 0, 0)    # -2 + 0.5 · 10
    3.0
    """
    tot = rsum[s, k]
    for m in range(ends.shape[2]):
        e = ends[s, k, m]
        if e < 0:
            break
        tot += wts[s, k, m] * _row_max(Q, e)
    return tot / n[s, k]


@njit(cache=True)
def model_sweep(Q, visits, counts, nxt, rew, dne, gamma, ends, wts, rsum, n_opt, V, backwards):
    """One planning sweep over the learned model: every tried action of every state is backed up again.

    In state order (backwards if ``backwards``), each primitive tried at ``s`` gets the
    expected backup under its outcome counts and each option executed from ``s`` the
    backup of its multi-time model, with the values as they stand (Gauss–Seidel: a
    state's new values serve the states after it). These are Dyna's planning backups
    (Sutton 1990) over the whole model at once: nothing is sampled and nothing untried
    changes, so the values stay those of the model the learner has seen.

    Parameters
    ----------
    Q : ndarray, shape (S, A + K)
    visits : ndarray of int, shape (S, A + K)
    counts : ndarray of int, shape (S, A, 3)
    nxt, rew, dne : ndarray, shape (S, A, 3)
    gamma : float
    ends, wts, rsum, n_opt
        The options' models (see :func:`option_model`).
    V : ndarray, shape (S,)
        Work space: each state's largest value, kept up to date during the sweep.
    backwards : bool

    Returns
    -------
    float
        The largest change of a value.

    Examples
    --------
    >>> Q = np.array([[-1.0], [10.0]])
    >>> visits = np.array([[1], [0]]); counts = np.array([[[1, 0, 0]], [[0, 0, 0]]])
    >>> nxt = np.array([[[1, 1, 1]], [[1, 1, 1]]]); rew = -np.ones((2, 1, 3)); dne = np.zeros((2, 1, 3), dtype=bool)
    >>> ends = np.full((2, 1, MODEL_ENDS), -1); wts = np.zeros((2, 1, MODEL_ENDS))
    >>> z = np.zeros((2, 1)); nz = np.zeros((2, 1), dtype=np.int64)
    >>> model_sweep(Q, visits, counts, nxt, rew, dne, 0.5, ends, wts, z, nz, np.zeros(2), False), float(Q[0, 0])   # -1 + 0.5 · 10
    (5.0, 4.0)
    """
    S, A = counts.shape[0], counts.shape[1]
    B = Q.shape[1]
    K = B - A
    for x in range(S):
        V[x] = _row_max(Q, x)
    # the backups of model_backup and option_backup written out over V: calling them, or helpers
    # shared with them, made a sweep of E6's model 3-4x slower (13 ms against 40-58 ms, measured)
    delta = 0.0
    for i in range(S):
        s = S - 1 - i if backwards else i
        for b in range(A):
            n = visits[s, b]
            if n > 0:
                tot = 0.0
                for j in range(nxt.shape[2]):
                    c = counts[s, b, j]
                    if c > 0:
                        v = rew[s, b, j]
                        if not dne[s, b, j]:
                            v += gamma * V[nxt[s, b, j]]
                        tot += c * v
                v = tot / n
                if abs(v - Q[s, b]) > delta:
                    delta = abs(v - Q[s, b])
                Q[s, b] = v
        for k in range(K):
            if n_opt[s, k] > 0:
                tot = rsum[s, k]
                for m in range(ends.shape[2]):
                    e = ends[s, k, m]
                    if e < 0:
                        break
                    tot += wts[s, k, m] * V[e]
                v = tot / n_opt[s, k]
                if abs(v - Q[s, A + k]) > delta:
                    delta = abs(v - Q[s, A + k])
                Q[s, A + k] = v
        V[s] = _row_max(Q, s)
    return delta


@njit(cache=True)
def smdp_run(Q, visits, act_ptr, act_idx, act_cum, weights, uniform_w, starts,
             nxt, cum, rew, dne, stochastic,
             tn, tr, tdone, ttau, path_ptr, path_s, path_a, path_r, path_s2, path_d,
             opt_action, opt_avail, opt_arrived, bound,
             gamma, gpow, epsilon, alpha, omega, counting, intra, max_ep, steps, stop_t, buf, need, st, seen,
             model, counts, ends, wts, rsum, n_opt):
    """SMDP Q-learning with ε-greedy exploration over primitive actions and options, until ``t ≥ stop_t``.

    ``Q`` has shape ``(S, A + K)`` with ``-inf`` where an action is unavailable;
    ``act_ptr``/``act_idx``/``act_cum`` list each state's available actions and their
    normalised cumulative exploration weights. Deterministic worlds pass the options'
    outcomes as a table (``tn``, ``tr``, ``tdone``, ``ttau``: shape ``(S, A + K)``) and their
    primitive paths in CSR form (``path_ptr`` over ``s * K + k``); stochastic worlds pass
    the options' arrays (``opt_action``, ``opt_avail``, ``opt_arrived``: shape ``(K, S)``)
    and the kernel runs them step by step. Stops early, resumable, when fewer than
    ``need`` entries of ``buf`` are left. ``st`` is the state vector of :data:`SMDP_STATE`;
    ``gpow[k] = γ^k``, a table so that kernel and reference discount alike.

    Parameters
    ----------
    Q, visits, act_ptr, act_idx, act_cum, weights, uniform_w, starts, nxt, cum, rew, dne, stochastic
        See :func:`polhom_logic.reuse.smdp.smdp_reference`, its readable twin (the same arguments).
    tn, tr, tdone, ttau, path_ptr, path_s, path_a, path_r, path_s2, path_d
        The options' macro table and paths (deterministic worlds).
    opt_action, opt_avail, opt_arrived, bound
        The options' tables (stochastic worlds).
    gamma, gpow, epsilon, alpha, omega, counting, intra, max_ep, steps, stop_t, buf, need, st, seen
        Discounts, exploration, rates, caps, the random buffer and the state vector.
    model, counts, ends, wts, rsum, n_opt
        Model backups (stochastic worlds): every update is the expected backup under the
        outcomes seen so far (:func:`model_backup`, :func:`option_model`) instead of a
        step towards one sample; ``counts`` holds the primitives' outcome counts
        (``visits`` their sums), the other four the options' models.

    Returns
    -------
    None
        ``Q``, ``visits``, ``st``, ``seen`` and the model's arrays are updated in place.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.reuse import smdp_q_learning
    >>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
    >>> r = smdp_q_learning(w, steps=2000, eval_every=1000)      # runs this kernel
    >>> r.steps
    2000
    """
    S, B = Q.shape
    A = nxt.shape[1]
    K = B - A
    n_starts = starts.shape[0]
    s, ep_t, episodes, calls, opt_steps, t, bi, in_ep = st[0], st[1], st[2], st[3], st[4], st[5], st[6], st[7]
    nbuf = buf.shape[0]
    ps, pa, pr, ps2, pd = _path_buffers(bound)
    stamp = 0
    for x in range(S):
        if seen[x, 0] > stamp:
            stamp = seen[x, 0]
    while t < stop_t and t < steps and bi + need <= nbuf:
        if in_ep == 0:
            s = starts[int(buf[bi] * n_starts)]
            bi += 1
            ep_t = 0
            episodes += 1
            in_ep = 1
        # choose
        lo, hi = act_ptr[s], act_ptr[s + 1]
        if buf[bi] < epsilon:
            u = buf[bi + 1]
            b = act_idx[hi - 1]
            for j in range(lo, hi):
                if u < act_cum[j]:
                    b = act_idx[j]
                    break
        else:
            m = _row_max(Q, s)
            b = -1
            n_ties = 0
            wsum = 0.0
            for c in range(B):
                if Q[s, c] == m:
                    if b < 0:
                        b = c
                    n_ties += 1
                    wsum += weights[c]
            if n_ties > 1:
                u = buf[bi + 1]
                if uniform_w:
                    pick = int(u * n_ties)
                    for c in range(B):
                        if Q[s, c] == m:
                            if pick == 0:
                                b = c
                                break
                            pick -= 1
                else:        # ties broken in proportion to the exploration weights
                    acc = 0.0
                    target = u * wsum
                    for c in range(B):
                        if Q[s, c] == m:
                            acc += weights[c]
                            b = c
                            if target < acc:
                                break
        bi += 2
        if b < A:
            if stochastic:
                kk = _outcome(cum[s, b], buf[bi])
                bi += 1
            else:
                kk = 0
            s2, r, d = nxt[s, b, kk], rew[s, b, kk], dne[s, b, kk]
            if model:
                visits[s, b] += 1
                counts[s, b, kk] += 1
                Q[s, b] = model_backup(Q, counts, visits[s, b], s, b, nxt, rew, dne, gamma)
            else:
                if counting:
                    visits[s, b] += 1
                    a_ = (1.0 + visits[s, b]) ** -omega
                else:
                    a_ = alpha
                tgt = r if d else r + gamma * _row_max(Q, s2)
                Q[s, b] += a_ * (tgt - Q[s, b])
            t += 1
            ep_t += 1
        else:
            k = b - A
            calls += 1
            if stochastic:
                stamp += 1
                s2, r, tau, d, bi = option_outcome(s, k, opt_action, opt_avail, opt_arrived, bound, nxt, cum, rew, dne,
                                                   True, gamma, buf, bi, seen, stamp, ps, pa, pr, ps2, pd)
                n_path = tau
                off = 0
                src_s, src_a, src_r, src_s2, src_d = ps, pa, pr, ps2, pd
            else:
                s2, r, d, tau = tn[s, b], tr[s, b], tdone[s, b], ttau[s, b]
                off = path_ptr[s * K + k]
                n_path = path_ptr[s * K + k + 1] - off
                src_s, src_a, src_r, src_s2, src_d = path_s, path_a, path_r, path_s2, path_d
            opt_steps += tau
            if intra and n_path > 0:
                # intra-option learning, last step first: each primitive step, and the option's own
                # value at each later state of its path (the rest of the path is what it does from there)
                tail = 0.0 if d else _row_max(Q, s2)
                ret = 0.0
                for j in range(n_path - 1, -1, -1):
                    qs, qa, qr, qs2, qd = src_s[off + j], src_a[off + j], src_r[off + j], src_s2[off + j], src_d[off + j]
                    if model:
                        visits[qs, qa] += 1
                        counts[qs, qa, outcome_slot(nxt, rew, qs, qa, qs2, qr)] += 1
                        Q[qs, qa] = model_backup(Q, counts, visits[qs, qa], qs, qa, nxt, rew, dne, gamma)
                        ret = qr + gamma * ret
                        if j > 0 and Q[qs, b] != -np.inf:
                            Q[qs, b] = option_model(Q, ends, wts, rsum, n_opt, qs, k, ret, gpow[n_path - j], s2, d, st)
                        continue
                    # the same backup as a primitive step's, written out: a shared helper made the
                    # deterministic loop 20-30% slower (measured with bench_core.py)
                    if counting:
                        visits[qs, qa] += 1
                        pa_ = (1.0 + visits[qs, qa]) ** -omega
                    else:
                        pa_ = alpha
                    tgt = qr if qd else qr + gamma * _row_max(Q, qs2)
                    Q[qs, qa] += pa_ * (tgt - Q[qs, qa])
                    ret = qr + gamma * ret
                    if j > 0 and Q[qs, b] != -np.inf:
                        Q[qs, b] += pa_ * (ret + gpow[n_path - j] * tail - Q[qs, b])
            if model:
                Q[s, b] = option_model(Q, ends, wts, rsum, n_opt, s, k, r, gpow[tau], s2, d, st)
            else:
                if counting:
                    visits[s, b] += 1
                    a_ = (1.0 + visits[s, b]) ** -omega
                else:
                    a_ = alpha
                tgt = r if d else r + gpow[tau] * _row_max(Q, s2)
                Q[s, b] += a_ * (tgt - Q[s, b])
            t += tau
            ep_t += tau
        s = s2
        if d or ep_t >= max_ep or t >= steps:
            in_ep = 0
    st[0], st[1], st[2], st[3], st[4], st[5], st[6], st[7] = s, ep_t, episodes, calls, opt_steps, t, bi, in_ep
    return t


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
                                                  True, gamma, buf, bi, seen, stamp, ps, pa, pr, ps2, pd)
                ret += g * r
                g *= gpow[tau]
                t += tau
            if d:
                break
        total += ret
    return total / starts.shape[0]


@njit(cache=True)
def _grown(a, n, cap):
    """``a``'s first ``n`` entries in a new array of ``cap``."""
    b = np.empty(cap, dtype=a.dtype)
    b[:n] = a[:n]
    return b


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
    >>> from polhom_logic.reuse.smdp import _option_arrays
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
                    path_s, path_a, path_r = _grown(path_s, n, cap), _grown(path_a, n, cap), _grown(path_r, n, cap)
                    path_s2, path_d = _grown(path_s2, n, cap), _grown(path_d, n, cap)
                stamp += 1
                s2, r, tau, d, _ = option_outcome(s, k, opt_action, opt_avail, opt_arrived, bound, nxt, cum, rew, dne,
                                                  False, gamma, buf, 0, seen, stamp, path_s[n:], path_a[n:], path_r[n:],
                                                  path_s2[n:], path_d[n:])
                out_n[k, s], out_r[k, s], out_t[k, s], out_d[k, s] = s2, r, tau, d
                n += tau
            ptr[s * K + k + 1] = n
    return out_n, out_r, out_t, out_d, ptr, path_s[:n], path_a[:n], path_r[:n], path_s2[:n], path_d[:n]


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
    hs = np.sort(hs[:nh])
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
