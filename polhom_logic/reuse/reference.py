"""Readable twins of the compiled SMDP kernels: the learner, the planning sweep and the greedy rollouts.

Each takes exactly the arguments of its kernel in :mod:`polhom_logic.kernels.smdp` or
:mod:`polhom_logic.kernels.options` and gives the same result; ``tests/test_kernels.py`` pins
them together, and ``smdp_q_learning(..., engine="reference")`` runs the learner's twin.

References
----------
S. Rajendran, *Autonomous abstraction of policies based on policy homomorphism*,
PhD thesis, UT Arlington, 2009: Section 7.1 (SMDP Q-learning with options).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from ..domain.mdp import draw_outcome as outcome
from .options import Option, run_option

NEG = -math.inf

__all__ = ["sweep_reference", "smdp_reference", "rollout_reference"]

def smdp_reference(Q, visits, act_ptr, act_idx, act_cum, weights, uniform_w, starts,
                   nxt, cum, rew, dne, stochastic,
                   tn, tr, tdone, ttau, path_ptr, path_s, path_a, path_r, path_s2, path_d,
                   opt_action, opt_avail, opt_arrived, bound,
                   gamma, gpow, epsilon, rho, alpha, omega, counting, intra, max_ep, steps, stop_t, buf, need, st, seen,
                   model, counts, ends, wts, rsum, n_opt):
    """The readable twin of :func:`polhom_logic.kernels.smdp_run` (same arguments, same result to the last bit).

    It runs options with :func:`~polhom_logic.reuse.run_option`, reading the random
    buffer through a small stream object, and keeps the kernel's state vector ``st``.
    ``smdp_q_learning(..., engine="reference")`` runs it; ``tests/test_kernels.py`` pins the
    kernel to it.

    Parameters
    ----------
    Q, visits : ndarray, shape (S, A + K)
        The Q-table and the visit counts (updated in place).
    act_ptr, act_idx, act_cum : ndarray
        Each state's available actions (CSR) and their cumulative exploration weights.
    weights : ndarray
        Every action's exploration weight.
    uniform_w : bool
        All weights are 1.
    starts : ndarray of int
        Where episodes begin.
    nxt, cum, rew, dne : ndarray, shape (S, A, 3)
        The world's outcomes, cumulative probabilities, rewards and episode ends.
    stochastic : bool
    tn, tr, tdone, ttau : ndarray
        Deterministic worlds: the options' macro table.
    path_ptr, path_s, path_a, path_r, path_s2, path_d : ndarray
        Deterministic worlds: the options' primitive paths (CSR).
    opt_action, opt_avail, opt_arrived : ndarray, shape (K, S)
        Stochastic worlds: the options' tables.
    bound : ndarray of int
        The options' step caps.
    gamma : float
    gpow : ndarray
        ``γ^k``.
    epsilon, rho, alpha, omega : float
        Exploration rate, Boltzmann temperature (``rho > 0``: Boltzmann exploration,
        ``epsilon`` unused), constant rate, visit-count exponent.
    counting : bool
        Visit-count rate.
    intra : int
        Intra-option learning: 0 none, 1 along the executed option's path, 2 also every
        option consistent with each primitive step.
    max_ep, steps, stop_t : int
        Episode cap, budget, and where to stop this call.
    buf : ndarray
        Uniform draws.
    need : int
        Draws one decision may use.
    st : ndarray of int
        The state vector (:data:`polhom_logic.kernels.SMDP_STATE`).
    seen : ndarray of int, shape (S, 2)
        Visit stamps and counts of the option being run.
    model : bool
        Model backups (see ``backup`` of :func:`smdp_q_learning`).
    counts : ndarray of int, shape (S, A, 3)
        How often each outcome followed each primitive action (``visits``: their sums).
    ends, wts, rsum, n_opt : ndarray
        The options' models: end states and their summed discounts (shape
        ``(S, K, MODEL_ENDS)``), summed discounted rewards and executions (``(S, K)``).

    Returns
    -------
    None
        ``Q``, ``visits``, ``st``, ``seen`` and the model's arrays are updated in place.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.reuse import smdp_q_learning
    >>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
    >>> a = smdp_q_learning(w, steps=1500, eval_every=500, engine="reference")
    >>> b = smdp_q_learning(w, steps=1500, eval_every=500)
    >>> bool((a.q == b.q).all())
    True
    """
    A = nxt.shape[1]
    K = Q.shape[1] - A
    s, ep_t, episodes, calls, opt_steps, t, bi, in_ep = (int(v) for v in st[:8])
    decisions, nongreedy = int(st[9]), int(st[10])
    world = _ArrayWorld(nxt, cum, rew, dne, stochastic)
    options = [Option("", opt_avail[k], opt_action[k], opt_arrived[k], 1.0, int(bound[k])) for k in range(K)]

    def rate(ps, pa):
        if not counting:
            return alpha
        visits[ps, pa] += 1
        return (1.0 + visits[ps, pa]) ** -omega

    def best(x):
        return Q[x].max()

    def consistent(ps, pa, pr, ps2, pd, skip):
        """Every other option that takes ``pa`` at ``ps`` learns from the step (kernels.consistent_update)."""
        for k in range(K):
            c = A + k
            if k == skip or opt_action[k, ps] != pa or Q[ps, c] == NEG:
                continue
            ends_here = opt_arrived[k, ps2] or not opt_avail[k, ps2] or Q[ps2, c] == NEG
            tgt = pr if pd else pr + gamma * (best(ps2) if ends_here else Q[ps2, c])
            Q[ps, c] += rate(ps, c) * (tgt - Q[ps, c])

    def primitive_model(ps, pa, slot):
        """The expected backup of ``pa`` at ``ps`` once outcome ``slot`` is counted."""
        visits[ps, pa] += 1
        counts[ps, pa, slot] += 1
        total = 0.0
        for j in range(nxt.shape[2]):
            if counts[ps, pa, j] > 0:
                v = rew[ps, pa, j] if dne[ps, pa, j] else rew[ps, pa, j] + gamma * best(nxt[ps, pa, j])
                total += counts[ps, pa, j] * v
        return total / visits[ps, pa]

    def option_model(x, k, ret, disc, end, done):
        """The option's model from ``x`` once this execution is added: its mean of ``r + γ^τ max Q(end)``."""
        n_opt[x, k] += 1
        rsum[x, k] += ret
        if not done:
            row = list(ends[x, k])
            slot = row.index(end) if end in row else (row.index(-1) if -1 in row else len(row) - 1)
            if ends[x, k, slot] == -1:
                ends[x, k, slot] = end
            elif ends[x, k, slot] != end:
                st[8] += 1
            wts[x, k, slot] += disc
        total = rsum[x, k]
        for m in range(ends.shape[2]):
            if ends[x, k, m] < 0:
                break
            total += wts[x, k, m] * best(ends[x, k, m])
        return total / n_opt[x, k]

    while t < stop_t and t < steps and bi + need <= len(buf):
        if not in_ep:
            s, ep_t, episodes, in_ep = int(starts[int(buf[bi] * len(starts))]), 0, episodes + 1, 1
            bi += 1
        acts = act_idx[act_ptr[s]:act_ptr[s + 1]]
        decisions += 1
        if rho > 0.0:                  # Boltzmann: p(b) ∝ weight(b) · exp((Q(s, b) − max Q(s)) / ρ)
            soft = [weights[c] * math.exp((Q[s, c] - best(s)) / rho) for c in acts]
            cw = list(itertools.accumulate(soft))
            b = int(next((c for c, w in zip(acts, cw) if buf[bi] * cw[-1] < w), acts[-1]))
            nongreedy += Q[s, b] < best(s)
        elif buf[bi] < epsilon:        # explore: an available action, in proportion to its weight
            cw = act_cum[act_ptr[s]:act_ptr[s + 1]]
            b = int(acts[min(np.searchsorted(cw, buf[bi + 1], side="right"), len(acts) - 1)])
            nongreedy += Q[s, b] < best(s)
        else:                          # greedy; ties drawn in proportion to the weights
            ties = np.flatnonzero(Q[s] == best(s))
            if len(ties) == 1:
                b = int(ties[0])
            elif uniform_w:
                b = int(ties[int(buf[bi + 1] * len(ties))])
            else:
                cw = np.cumsum(weights[ties])
                b = int(ties[min(np.searchsorted(cw, buf[bi + 1] * cw[-1], side="right"), len(ties) - 1)])
        bi += 2
        if b < A:
            k = 0
            if stochastic:
                k = 0 if buf[bi] < cum[s, b, 0] else (1 if buf[bi] < cum[s, b, 1] else 2)
                bi += 1
            s2, r, d = int(nxt[s, b, k]), rew[s, b, k], bool(dne[s, b, k])
            if model:
                Q[s, b] = primitive_model(s, b, k)
            else:
                Q[s, b] += rate(s, b) * ((r if d else r + gamma * best(s2)) - Q[s, b])
                if intra == 2:
                    consistent(s, b, r, s2, d, -1)
            tau = 1
        else:
            calls += 1
            if stochastic:
                stream = _Stream(buf, bi)
                path = []
                s2, r, tau, d = run_option(world, options[b - A], s, gamma, stream, path)
                bi = stream.i
            else:
                s2, r, d, tau = int(tn[s, b]), tr[s, b], bool(tdone[s, b]), int(ttau[s, b])
                lo, hi = path_ptr[s * K + b - A], path_ptr[s * K + b - A + 1]
                path = list(zip(path_s[lo:hi], path_a[lo:hi], path_r[lo:hi], path_s2[lo:hi], path_d[lo:hi]))
            opt_steps += tau
            if intra and path:
                # intra-option learning, last step first (see smdp_q_learning)
                tail = 0.0 if d else best(s2)
                ret = 0.0
                for j in range(len(path) - 1, -1, -1):
                    ps, pa, pr, ps2, pd = path[j]
                    if model:       # the first outcome slot that gave this step (equal slots back up alike)
                        slot = next(i for i in range(nxt.shape[2]) if nxt[ps, pa, i] == ps2 and rew[ps, pa, i] == pr)
                        Q[ps, pa] = primitive_model(ps, pa, slot)
                        ret = pr + gamma * ret
                        if j > 0 and Q[ps, b] != NEG:
                            Q[ps, b] = option_model(ps, b - A, ret, gpow[len(path) - j], s2, d)
                        continue
                    a_ = rate(ps, pa)
                    Q[ps, pa] += a_ * ((pr if pd else pr + gamma * best(ps2)) - Q[ps, pa])
                    if intra == 2:
                        consistent(ps, pa, pr, ps2, pd, b - A)
                    ret = pr + gamma * ret
                    if j > 0 and Q[ps, b] != NEG:
                        Q[ps, b] += a_ * (ret + gpow[len(path) - j] * tail - Q[ps, b])
            if model:
                Q[s, b] = option_model(s, b - A, r, gpow[tau], s2, d)
            else:
                Q[s, b] += rate(s, b) * ((r if d else r + gpow[tau] * best(s2)) - Q[s, b])
        t += tau
        ep_t += tau
        s = s2
        if d or ep_t >= max_ep or t >= steps:
            in_ep = 0
    st[:8] = (s, ep_t, episodes, calls, opt_steps, t, bi, in_ep)
    st[9:11] = (decisions, nongreedy)
    return t


def sweep_reference(Q, visits, counts, nxt, rew, dne, gamma, ends, wts, rsum, n_opt, V, backwards):
    """The readable twin of :func:`polhom_logic.kernels.model_sweep` (same arguments, same result).

    One planning sweep over a learned model: every visited (state, action) backed up from
    its outcome counts, every option from its multi-time model, in place.

    Parameters
    ----------
    Q : ndarray, shape (S, A + K)
        Action values (primitive actions, then options), updated in place.
    visits : ndarray of int, shape (S, A)
        How often each primitive was taken in each state.
    counts : ndarray of int, shape (S, A, outcomes)
        How often each outcome followed it.
    nxt, rew, dne : ndarray, shape (S, A, outcomes)
        The world's outcomes, rewards and episode ends.
    gamma : float
    ends, wts : ndarray, shape (S, K, MODEL_ENDS)
        Each option's end states (-1: unused) and their discounted weights.
    rsum : ndarray, shape (S, K)
        Summed discounted rewards of each option's calls.
    n_opt : ndarray of int, shape (S, K)
        How often each option was called in each state.
    V : ndarray, shape (S,)
        Scratch for the state values the sweep reads.
    backwards : bool
        Sweep from the last state to the first.

    Returns
    -------
    float
        The largest change of an action value.

    Examples
    --------
    >>> from polhom_logic.kernels import MODEL_ENDS
    >>> Q = np.array([[-1.0], [10.0]]); V = np.zeros(2)
    >>> visits = np.array([[1], [0]]); counts = np.array([[[1, 0, 0]], [[0, 0, 0]]])
    >>> nxt = np.ones((2, 1, 3), dtype=int); rew = -np.ones((2, 1, 3)); dne = np.zeros((2, 1, 3), dtype=bool)
    >>> ends = np.full((2, 1, MODEL_ENDS), -1); wts = np.zeros(ends.shape)
    >>> sweep_reference(Q, visits, counts, nxt, rew, dne, 0.5, ends, wts, np.zeros((2, 1)), np.zeros((2, 1), int), V, False)
    5.0
    """
    S, A = counts.shape[:2]
    V[:] = Q.max(axis=1)
    delta = 0.0
    for s in (range(S - 1, -1, -1) if backwards else range(S)):
        new = {}          # every backup reads the values from before this state's own updates
        for b in range(A):
            if visits[s, b] > 0:
                tot = 0.0
                for j in range(nxt.shape[2]):
                    if counts[s, b, j] > 0:
                        v = rew[s, b, j] + (0.0 if dne[s, b, j] else gamma * V[nxt[s, b, j]])
                        tot += counts[s, b, j] * v
                new[b] = tot / visits[s, b]
        for k in range(Q.shape[1] - A):
            if n_opt[s, k] > 0:
                tot = rsum[s, k]
                for e, w in zip(ends[s, k], wts[s, k]):
                    if e < 0:
                        break
                    tot += w * V[e]
                new[A + k] = tot / n_opt[s, k]
        for c, v in new.items():
            delta = max(delta, abs(v - Q[s, c]))
            Q[s, c] = v
        V[s] = Q[s].max()
    return float(delta)


def rollout_reference(choice, starts, nxt, cum, rew, dne, opt_action, opt_avail, opt_arrived, bound, gamma, gpow, cap, buf):
    """The readable twin of :func:`polhom_logic.kernels.rollout_return` (same arguments, same result).

    Parameters
    ----------
    choice : ndarray of int
        The greedy choice at each state: a primitive action, or ``A + k`` for option ``k``.
    starts : ndarray of int
    nxt, cum, rew, dne : ndarray, shape (S, A, 3)
    opt_action, opt_avail, opt_arrived : ndarray, shape (K, S)
    bound : ndarray of int
    gamma : float
    gpow : ndarray
        ``γ^k``.
    cap : int
        Primitive steps per rollout (an option started before it runs to its end).
    buf : ndarray
        Uniform draws, ``len(starts) * (cap + max(bound))`` of them.

    Returns
    -------
    float
        The mean discounted return.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.kernels import rollout_return
    >>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0), stochastic=True)
    >>> nxt, cum, rew, dne = w.kernel_arrays
    >>> K0 = np.zeros((0, w.n_states), dtype=np.int64)
    >>> args = (np.zeros(w.n_states, dtype=np.int64), w.start_states[:3], nxt, cum, rew, dne, K0, K0.astype(bool),
    ...         K0.astype(bool), np.ones(0, dtype=np.int64), 0.99, 0.99 ** np.arange(2), 20, np.full(60, 0.5))
    >>> bool(rollout_reference(*args) == rollout_return(*args))
    True
    """
    A = nxt.shape[1]
    world = _ArrayWorld(nxt, cum, rew, dne, True)
    stream = _Stream(buf, 0)
    total = 0.0
    for s in starts:
        s, g, ret, t = int(s), 1.0, 0.0, 0
        while t < cap:
            b = int(choice[s])
            if b < A:
                k = outcome(cum[s, b], stream.random())
                r, d, s, tau = rew[s, b, k], bool(dne[s, b, k]), int(nxt[s, b, k]), 1
            else:
                opt = Option("", opt_avail[b - A], opt_action[b - A], opt_arrived[b - A], 1.0, int(bound[b - A]))
                s, r, tau, d = run_option(world, opt, s, gamma, stream)
            ret += g * r
            g *= gpow[tau]
            t += tau
            if d:
                break
        total += ret
    return total / len(starts)


class _Stream:
    """Uniform draws read off a buffer in order (the ``rng`` :func:`run_option` asks for)."""

    def __init__(self, buf, i):
        self.buf, self.i = buf, i

    def random(self):
        self.i += 1
        return self.buf[self.i - 1]


class _ArrayWorld:
    """The few attributes of a world that :func:`run_option` reads, over the kernels' arrays."""

    def __init__(self, nxt, cum, rew, dne, stochastic):
        self.next_state, self.reward, self.done, self.stochastic = nxt, rew, dne, stochastic
        self.cum_prob = cum
