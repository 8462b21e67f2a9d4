"""SMDP Q-learning with options, compiled: model backups, option models, the planning sweep (readable twins in :mod:`polhom_logic.reuse.smdp`).

See :mod:`polhom_logic.kernels` for the conventions every kernel follows.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._common import _outcome, _path_buffers, _row_max
from .options import option_outcome

__all__ = ["SMDP_STATE", "MODEL_ENDS", "smdp_buffer_need", "model_backup", "outcome_slot", "option_model", "option_backup",
           "model_sweep", "consistent_update", "smdp_run"]


#: Names of the entries of the SMDP kernel's state vector, in order (``model_overflow``: samples
#: of an option's model that found all :data:`MODEL_ENDS` end-state slots taken, see :func:`option_model`;
#: ``decisions``, ``nongreedy``: choices made, and those of an action below the state's best value).
SMDP_STATE = ("s", "ep_t", "episodes", "calls", "opt_steps", "t", "bi", "in_episode", "model_overflow", "decisions",
              "nongreedy")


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
def consistent_update(Q, visits, s, a, r, s2, d, skip, opt_action, opt_avail, opt_arrived, gamma, alpha, omega, counting):
    """Intra-option Q-learning from one primitive step: every option whose action at ``s`` is ``a`` learns from it.

    For each option ``k`` other than ``skip`` that may start at ``s`` (``Q[s, A + k]``
    finite) and takes ``a`` there, ``Q(s, k)`` moves towards ``r + γ U(s2, k)``, where
    ``U`` is ``Q(s2, k)`` if the option goes on from ``s2`` and ``max Q(s2)`` if it ends
    there (it arrives, it may not run there, or could not start there); ``r`` alone when
    the step ends the episode (Sutton, Precup & Singh 1999, Eq. 20). An option's step cap
    and its end on repeating a state are not part of ``U``.

    Parameters
    ----------
    Q, visits : ndarray, shape (S, A + K)
    s, a : int
        The step's state and primitive action.
    r : float
    s2 : int
    d : bool
        Whether the step ended the episode.
    skip : int
        An option not to update (the one executing the step; -1: none).
    opt_action, opt_avail, opt_arrived : ndarray, shape (K, S)
    gamma, alpha, omega : float
    counting : bool
        Visit-count rate ``(1 + n)^-omega`` instead of ``alpha``.

    Returns
    -------
    int
        How many options were updated.

    Examples
    --------
    >>> Q = np.array([[0.0, 0.0, 5.0], [0.0, 4.0, 7.0]])           # one primitive, two options
    >>> act = np.array([[0, 0], [0, 0]]); avail = np.ones((2, 2), dtype=bool); arrived = np.zeros((2, 2), dtype=bool)
    >>> consistent_update(Q, np.zeros((2, 3), dtype=np.int64), 0, 0, -1.0, 1, False, 1, act, avail, arrived,
    ...                   0.5, 1.0, 0.55, False), float(Q[0, 1])      # option 0 goes on: -1 + 0.5 · Q(1, option 0)
    (1, 1.0)
    """
    A = Q.shape[1] - opt_action.shape[0]
    n = 0
    for k in range(opt_action.shape[0]):
        c = A + k
        if k == skip or opt_action[k, s] != a or Q[s, c] == -np.inf:
            continue
        if d:
            tgt = r
        elif opt_arrived[k, s2] or not opt_avail[k, s2] or Q[s2, c] == -np.inf:
            tgt = r + gamma * _row_max(Q, s2)
        else:
            tgt = r + gamma * Q[s2, c]
        if counting:
            visits[s, c] += 1
            a_ = (1.0 + visits[s, c]) ** -omega
        else:
            a_ = alpha
        Q[s, c] += a_ * (tgt - Q[s, c])
        n += 1
    return n


@njit(cache=True)
def smdp_run(Q, visits, act_ptr, act_idx, act_cum, weights, uniform_w, starts,
             nxt, cum, rew, dne, stochastic,
             tn, tr, tdone, ttau, path_ptr, path_s, path_a, path_r, path_s2, path_d,
             opt_action, opt_avail, opt_arrived, bound,
             gamma, gpow, epsilon, rho, alpha, omega, counting, intra, max_ep, steps, stop_t, buf, need, st, seen,
             model, counts, ends, wts, rsum, n_opt):
    """SMDP Q-learning with ε-greedy or Boltzmann exploration over primitive actions and options, until ``t ≥ stop_t``.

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
        See :func:`polhom_logic.reuse.reference.smdp_reference`, its readable twin (the same arguments).
    tn, tr, tdone, ttau, path_ptr, path_s, path_a, path_r, path_s2, path_d
        The options' macro table and paths (deterministic worlds).
    opt_action, opt_avail, opt_arrived, bound
        The options' tables (stochastic worlds).
    gamma, gpow, epsilon, rho, alpha, omega, counting, intra, max_ep, steps, stop_t, buf, need, st, seen
        Discounts, exploration (``rho > 0``: Boltzmann at temperature ``rho``, else ε-greedy), rates,
        intra-option learning (0 none, 1 along the executed option's path, 2 also every option
        consistent with each primitive step: :func:`consistent_update`), caps, the random buffer
        and the state vector.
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
    decisions, nongreedy = st[9], st[10]
    soft = np.empty(B)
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
        decisions += 1
        if rho > 0.0:
            # Boltzmann: an available action with probability ∝ weight · exp((Q − max Q) / ρ)
            m = _row_max(Q, s)
            total = 0.0
            for j in range(lo, hi):
                total += weights[act_idx[j]] * math.exp((Q[s, act_idx[j]] - m) / rho)
                soft[j - lo] = total              # the cumulative terms, each computed once
            target = buf[bi] * total
            b = act_idx[hi - 1]
            for j in range(lo, hi):
                if target < soft[j - lo]:
                    b = act_idx[j]
                    break
            if Q[s, b] < m:
                nongreedy += 1
        elif buf[bi] < epsilon:
            u = buf[bi + 1]
            b = act_idx[hi - 1]
            for j in range(lo, hi):
                if u < act_cum[j]:
                    b = act_idx[j]
                    break
            if Q[s, b] < _row_max(Q, s):
                nongreedy += 1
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
                if intra == 2:
                    consistent_update(Q, visits, s, b, r, s2, d, np.int64(-1), opt_action, opt_avail, opt_arrived, gamma,
                                      alpha, omega, counting)
            t += 1
            ep_t += 1
        else:
            k = b - A
            calls += 1
            if stochastic:
                stamp += 1
                s2, r, tau, d, bi = option_outcome(s, k, opt_action, opt_avail, opt_arrived, bound, nxt, cum, rew, dne,
                                                   np.bool_(True), gamma, buf, np.int64(bi), seen, stamp, ps, pa, pr,
                                                   ps2, pd)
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
                    if intra == 2:
                        consistent_update(Q, visits, qs, qa, qr, qs2, qd, k, opt_action, opt_avail, opt_arrived, gamma,
                                          alpha, omega, counting)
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
    st[9], st[10] = decisions, nongreedy
    return t


@njit(cache=True)
def cumulative_weights(weights, ptr):
    """Per state, the normalised cumulative exploration weights of its available actions.

    ``weights[ptr[s]:ptr[s + 1]]`` are state ``s``'s; each segment becomes its running sum
    over its total (the same sums, in the same order, as ``np.cumsum(w) / np.cumsum(w)[-1]``
    per state). Empty segments stay empty.

    Parameters
    ----------
    weights : ndarray of float
        The available actions' weights, state after state.
    ptr : ndarray of int
        Where each state's segment begins (``len(ptr) = n_states + 1``).

    Returns
    -------
    ndarray of float

    Examples
    --------
    >>> cumulative_weights(np.array([1.0, 1.0, 2.0, 5.0]), np.array([0, 3, 3, 4]))
    array([0.25, 0.5 , 1.  , 1.  ])
    """
    out = np.empty(weights.shape[0])
    for s in range(ptr.shape[0] - 1):
        lo, hi = ptr[s], ptr[s + 1]
        if hi == lo:
            continue
        acc = 0.0
        for j in range(lo, hi):
            acc += weights[j]
            out[j] = acc
        for j in range(lo, hi):
            out[j] = out[j] / acc
    return out
