"""SMDP Q-learning over primitive actions and options, with learning curves (thesis Sections 3.2 and 6.1).

``Q(s,o) ← (1−α) Q(s,o) + α [r + γ^τ max_o' Q(s',o')]`` with ``r`` the discounted reward
over the ``τ`` primitive steps of option ``o`` (``τ = 1`` for a primitive action). The
maximum runs over the actions available in ``s'``: every primitive action and each
option whose table says it is available there.

Exploration is ε-greedy; the random choice, and the choice among greedy ties, is drawn in
proportion to the actions' exploration weights (primitive actions 1, options their
:class:`~polhom_logic.reuse.Option` weight, from action-set control). Episodes start in a
uniformly drawn start state of the world and end at the goal or after
``max_episode_steps`` primitive steps.

The learning curve counts **primitive steps**. Every ``eval_every`` steps the greedy
policy is evaluated from the world's start states: exactly in deterministic worlds (each
state's greedy choice, primitive or option, is one known transition, so the returns are
sums along chains, computed by pointer doubling), by Monte Carlo rollouts from a fixed sample of starts in
stochastic ones. The hot loops (learning, option execution, rollouts) are the compiled
kernels of :mod:`polhom_logic.kernels`; :func:`smdp_reference` is the learner's readable twin.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..domain import GridWorld
from ..domain.tasks import STEP_REWARD
from ..exceptions import ParameterError
from ..kernels import MODEL_ENDS, SMDP_STATE, macro_outcomes, model_sweep, rollout_return, smdp_buffer_need, smdp_run
from .options import ChainOption, Option, outcome, run_option

__all__ = ["Curve", "SMDPResult", "smdp_q_learning", "macro_table", "MacroTable", "curve_summary", "CurveSummary",
           "LevelStats", "smdp_update",
           "smdp_reference", "rollout_reference"]

NEG = -math.inf


@dataclass
class Curve:
    """Greedy expected return after each ``eval_every`` primitive steps.

    ``floor`` is the return of never finishing (every step's cost, forever:
    ``-0.25 / (1 - γ)``). Where the optimal return is positive, "90% of optimal" is
    ``0.9 · optimal`` (as the thesis' curves, Chapter 7); where it is not (a long task whose discounted goal reward
    does not outweigh its step costs, as in E6), it is 90% of the way from ``floor`` to
    the optimum. The AUC is always the mean of ``(return − floor) / (optimal − floor)``.

    Parameters
    ----------
    steps : ndarray of float
        Primitive steps at each evaluation.
    returns : ndarray of float
        The greedy policy's expected return there.
    optimal : float
        The optimal return from the same starts.
    floor : float

    Examples
    --------
    >>> c = Curve(np.array([1000.0, 2000.0]), np.array([10.0, 95.0]), 100.0)
    >>> c.steps_to(0.9), c.level(0.9)
    (2000.0, 90.0)
    """

    steps: np.ndarray
    returns: np.ndarray
    optimal: float
    floor: float = -25.0

    def level(self, share: float) -> float:
        if self.optimal > 0:
            return share * self.optimal
        return self.floor + share * (self.optimal - self.floor)

    def steps_to(self, share: float) -> float | None:
        """Primitive steps until the greedy return first reaches ``share`` of the optimal one (None: never)."""
        hit = np.flatnonzero(self.returns >= self.level(share))
        return None if not len(hit) else float(self.steps[hit[0]])

    def normalised(self) -> np.ndarray:
        return (self.returns - self.floor) / (self.optimal - self.floor)


@dataclass
class SMDPResult:
    """What :func:`smdp_q_learning` learned.

    Parameters
    ----------
    q : ndarray, shape (n_states, n_actions + n_options)
        The Q-table (``-inf`` where an action is not available).
    curve : Curve
    steps, episodes : int
        Primitive steps taken and episodes begun.
    option_calls, option_steps : int
        How often options ran, and their primitive steps in all.
    seconds : float
    names : list of str
        The columns of ``q``: primitive actions, then options.
    model_overflow : int
        ``backup="model"``: option executions whose end state found all of the start
        state's :data:`~polhom_logic.kernels.MODEL_ENDS` model slots taken (their weight
        joined the last slot's end state, an approximation); 0 otherwise.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> r = smdp_q_learning(GridWorld("e1_two_rooms", ReachDoor(goal=0)), steps=2000, eval_every=1000)
    >>> r.q.shape[1] == len(r.names), r.steps
    (True, 2000)
    """
    q: np.ndarray
    curve: Curve
    steps: int
    episodes: int
    option_calls: int
    option_steps: int
    seconds: float
    names: list = field(default_factory=list)
    model_overflow: int = 0


def smdp_update(q_so: float, reward: float, tau: int, q_next_max: float, alpha: float, gamma: float, done: bool) -> float:
    """One SMDP backup: ``(1−α) q + α (r + γ^τ max Q(s', ·))`` (no bootstrap at the episode's end).

    Parameters
    ----------
    q_so : float
        ``Q(s, o)`` before.
    reward : float
        The discounted reward the option collected.
    tau : int
        Its primitive steps.
    q_next_max : float
        ``max Q(s', ·)`` where it ended.
    alpha, gamma : float
    done : bool
        The episode ended.

    Returns
    -------
    float

    Examples
    --------
    >>> round(smdp_update(0.0, -0.5, 2, 10.0, 0.5, 0.9, False), 6)
    3.8
    """
    target = reward + (0.0 if done else gamma ** tau * q_next_max)
    return (1.0 - alpha) * q_so + alpha * target


class MacroTable(NamedTuple):
    """Every state's outcome under every action, primitive and option, in a deterministic world.

    Arrays of shape ``(n_states, A + K)``: ``next`` (``-1`` where the option is
    unavailable), discounted ``reward``, ``discount`` (``γ^steps``), ``done`` and
    ``steps``. The options' primitive steps are kept in CSR form: ``path_ptr`` over
    ``s * K + k`` into the five arrays of ``path`` (``s, a, r, s', done`` of each step).

    Parameters
    ----------
    next, reward, discount, done, steps : ndarray, shape (n_states, A + K)
    path_ptr : ndarray of int
    path : tuple of ndarray

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> t = macro_table(GridWorld("e1_two_rooms", ReachDoor(goal=0)), [], 0.99)
    >>> t.next.shape[1], int(t.steps.max())
    (3, 1)
    """

    next: np.ndarray
    reward: np.ndarray
    discount: np.ndarray
    done: np.ndarray
    steps: np.ndarray
    path_ptr: np.ndarray
    path: tuple

    def option_path(self, k: int, s: int) -> list[tuple]:
        """The primitive steps ``(s, a, r, s', done)`` option ``k`` takes from state ``s``."""
        K = (len(self.path_ptr) - 1) // self.next.shape[0]
        lo, hi = self.path_ptr[s * K + k], self.path_ptr[s * K + k + 1]
        ps, pa, pr, ps2, pd = self.path
        return [(int(ps[j]), int(pa[j]), float(pr[j]), int(ps2[j]), bool(pd[j])) for j in range(lo, hi)]


#: ``prefer_weighted``: an action's initial value is ``q_init + TIE_BIAS · (weight − 1)`` (primitive actions weigh 1).
TIE_BIAS = 1e-9


def _option_arrays(world: GridWorld, options: list[Option]):
    """The options' tables stacked for the kernels: action, available, arrived (``(K, S)``) and bounds."""
    chain = next((o.name for o in options if isinstance(o, ChainOption)), None)
    if chain is not None and world.stochastic:
        raise ParameterError(f"option {chain!r}: a call-and-return skill runs in deterministic worlds "
                             "(build it with execution='polled' for a stochastic one)")
    S, K = world.n_states, len(options)
    act = np.full((K, S), -1, dtype=np.int64)
    avail = np.zeros((K, S), dtype=np.bool_)
    arrived = np.zeros((K, S), dtype=np.bool_)
    for k, o in enumerate(options):
        act[k], avail[k], arrived[k] = o.action, o.available, o.arrived
    bound = np.array([o.bound for o in options], dtype=np.int64)
    return act, avail, arrived, bound


def _powers(gamma: float, n: int) -> np.ndarray:
    return np.array([gamma ** k for k in range(n + 2)])


def macro_table(world: GridWorld, options: list[Option], gamma: float) -> MacroTable:
    """Deterministic worlds: every state's outcome under every action, primitive and option.

    Parameters
    ----------
    world : GridWorld
        A deterministic world.
    options : list of Option
    gamma : float

    Returns
    -------
    MacroTable

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> from polhom_logic.reuse import general_options
    >>> w = GridWorld("e4_types_open", ReachDoor(goal=0))
    >>> t = macro_table(w, general_options(load_reach_door_skill(), w), 0.99)
    >>> t.next.shape == (w.n_states, w.n_actions + 2), int(t.steps.max()) > 1
    (True, True)
    """
    if world.stochastic:
        raise ParameterError("macro_table: the world is stochastic; options must be run step by step")
    if any(isinstance(o, ChainOption) for o in options):
        return _with_chains(world, list(options), gamma)
    S, A = world.n_states, world.n_actions
    K = len(options)
    act, avail, arrived, bound = _option_arrays(world, options)
    nxt_w, cum, rew_w, done_w = world.kernel_arrays
    on, orew, otau, odone, ptr, *path = macro_outcomes(act, avail, arrived, bound, nxt_w, cum, rew_w, done_w, gamma)
    gpow = _powers(gamma, int(min(bound.max(), S + 1)) if K else 1)   # a run is at most S steps
    taus = np.concatenate([np.ones((S, A), dtype=np.int64), otau.T], axis=1)
    return MacroTable(np.concatenate([world.next_state[:, :, 0], on.T], axis=1),
                      np.concatenate([world.reward[:, :, 0], orew.T], axis=1), gpow[taus],
                      np.concatenate([world.done[:, :, 0], odone.T], axis=1), taus, ptr, tuple(path))


def _with_chains(world: GridWorld, options: list, gamma: float) -> MacroTable:
    """:func:`macro_table` when some options are :class:`ChainOption`: each one's outcome chains its called options'."""
    S, A, K = world.n_states, world.n_actions, len(options)
    flat = [o for o in options if not isinstance(o, ChainOption)]
    tables = {None: macro_table(world, flat, gamma)}
    cols = {}                   # option k -> (table key, column) for a plain option; chains are computed below
    for k, o in enumerate(options):
        if not isinstance(o, ChainOption):
            cols[k] = (None, A + flat.index(o))
        elif id(o.first) not in tables:
            tables[id(o.first)] = macro_table(world, o.first, gamma)
    nxt = np.concatenate([world.next_state[:, :, 0], np.full((S, K), -1, dtype=np.int64)], axis=1)
    rew = np.concatenate([world.reward[:, :, 0], np.zeros((S, K))], axis=1)
    dne = np.concatenate([world.done[:, :, 0], np.zeros((S, K), dtype=bool)], axis=1)
    steps = np.concatenate([np.ones((S, A), dtype=np.int64), np.ones((S, K), dtype=np.int64)], axis=1)
    segments = [[None] * K for _ in range(S)]     # per (s, k): list of (table key, s', column) path pieces
    for k, o in enumerate(options):
        if k in cols:
            key, c = cols[k]
            t = tables[key]
            nxt[:, A + k], rew[:, A + k], dne[:, A + k], steps[:, A + k] = t.next[:, c], t.reward[:, c], t.done[:, c], t.steps[:, c]
            for x in range(S):
                segments[x][k] = [(key, x, c)]
            continue
        t = tables[id(o.first)]
        for x in np.flatnonzero(o.available):
            total, disc, tau, cur, seen, pieces, done = 0.0, 1.0, 0, int(x), {int(x)}, [], False
            while True:
                ch = int(o.choose[cur])
                c = -2 - ch if ch <= -2 else A + ch
                pieces.append((id(o.first), cur, c))
                total += disc * t.reward[cur, c]
                disc *= t.discount[cur, c]
                tau += int(t.steps[cur, c])
                s2, done = int(t.next[cur, c]), bool(t.done[cur, c])
                if done or o.arrived[s2] or not o.available[s2] or tau >= o.bound or s2 in seen:
                    break
                seen.add(s2)
                cur = s2
            nxt[x, A + k], rew[x, A + k], dne[x, A + k], steps[x, A + k] = s2, total, done, tau
            segments[x][k] = pieces
    # the primitive steps of every (s, k), in CSR form over s * K + k
    pool = {key: t.path for key, t in tables.items()}
    Ks = {key: (len(t.path_ptr) - 1) // S for key, t in tables.items()}
    idx, ptr = [], [0]
    prim = []                   # a chain's primitive steps are not in any table's paths: collected here
    for x in range(S):
        for k in range(K):
            n = 0
            for key, cur, c in segments[x][k] or ():
                if c < A:           # a primitive action the chain took
                    prim.append((cur, c, float(world.reward[cur, c, 0]), int(world.next_state[cur, c, 0]),
                                 bool(world.done[cur, c, 0])))
                    idx.append(("p", len(prim) - 1, len(prim)))
                    n += 1
                    continue
                t = tables[key]
                j = cur * Ks[key] + (c - A)
                lo, hi = int(t.path_ptr[j]), int(t.path_ptr[j + 1])
                idx.append((key, lo, hi))
                n += hi - lo
            ptr.append(ptr[-1] + n)
    pool["p"] = tuple(np.asarray([p[f] for p in prim], dtype=pool[None][f].dtype) for f in range(5))
    arrays = []
    for f in range(5):
        dtype = pool[None][f].dtype
        parts = [pool[key][f][lo:hi] for key, lo, hi in idx]
        arrays.append(np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype=dtype))
    return MacroTable(nxt, rew, _powers(gamma, int(steps.max()))[steps], dne, steps, np.asarray(ptr, dtype=np.int64),
                      tuple(arrays))


def _exact_return(q: np.ndarray, table, starts: np.ndarray, doublings: int = 12) -> float:
    """The greedy policy's return from each start, averaged: exact on a deterministic world.

    Each state's greedy choice is one known transition ``(next, reward, discount)``, so the
    returns follow the chain of choices; pointer doubling sums ``2^doublings`` (4,096)
    transitions in ``doublings`` vectorised steps — beyond that the discount left is
    ``0.99^4096 < 1e-17`` (and 0 past the end of an episode).
    """
    nxt, rew, disc, done = table[:4]
    rows = np.arange(q.shape[0])
    choice = np.argmax(q, axis=1)
    N = nxt[rows, choice]
    R = rew[rows, choice].astype(float)
    D = disc[rows, choice] * ~done[rows, choice]
    N = np.where(N < 0, rows, N)
    for _ in range(doublings):
        R = R + D * R[N]
        D = D * D[N]
        N = N[N]
    return float(R[starts].mean())


def smdp_reference(Q, visits, act_ptr, act_idx, act_cum, weights, uniform_w, starts,
                   nxt, cum, rew, dne, stochastic,
                   tn, tr, tdone, ttau, path_ptr, path_s, path_a, path_r, path_s2, path_d,
                   opt_action, opt_avail, opt_arrived, bound,
                   gamma, gpow, epsilon, alpha, omega, counting, intra, max_ep, steps, stop_t, buf, need, st, seen,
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
    epsilon, alpha, omega : float
        Exploration rate, constant rate, visit-count exponent.
    counting, intra : bool
        Visit-count rate; intra-option updates.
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
    >>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
    >>> a = smdp_q_learning(w, steps=1500, eval_every=500, engine="reference")
    >>> b = smdp_q_learning(w, steps=1500, eval_every=500)
    >>> bool((a.q == b.q).all())
    True
    """
    A = nxt.shape[1]
    K = Q.shape[1] - A
    s, ep_t, episodes, calls, opt_steps, t, bi, in_ep = (int(v) for v in st[:8])
    world = _ArrayWorld(nxt, cum, rew, dne, stochastic)
    options = [Option("", opt_avail[k], opt_action[k], opt_arrived[k], 1.0, int(bound[k])) for k in range(K)]

    def rate(ps, pa):
        if not counting:
            return alpha
        visits[ps, pa] += 1
        return (1.0 + visits[ps, pa]) ** -omega

    def best(x):
        return Q[x].max()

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
        if buf[bi] < epsilon:          # explore: an available action, in proportion to its weight
            cw = act_cum[act_ptr[s]:act_ptr[s + 1]]
            b = int(acts[min(np.searchsorted(cw, buf[bi + 1], side="right"), len(acts) - 1)])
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
    return t


def sweep_reference(Q, visits, counts, nxt, rew, dne, gamma, ends, wts, rsum, n_opt, V, backwards):
    """The readable twin of :func:`polhom_logic.kernels.model_sweep` (same arguments, same result).

    Examples
    --------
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


def smdp_q_learning(world: GridWorld, options=(), *, steps: int = 150_000, gamma: float = 0.99,
                    alpha: float | None = None, omega: float = 0.55, epsilon: float = 0.1, q_init: float = 0.0,
                    seed: int | None = 0, eval_every: int = 5_000, eval_starts: int = 100, eval_cap: int = 500,
                    max_episode_steps: int = 1000, v_star: np.ndarray | None = None, table=None,
                    intra_option: bool = True, engine: str = "compiled", episode_starts: str = "task",
                    prefer_weighted: bool = False, backup: str = "sample", plan_every: int | None = None) -> SMDPResult:
    """SMDP Q-learning on ``world`` with primitive actions and ``options``.

    Parameters
    ----------
    world : GridWorld
    options : sequence of Option
    steps : int
        Budget of primitive steps (an option's steps all count).
    gamma : float
    alpha : float, optional
        Constant learning rate; default 1 in deterministic worlds, ``1/(1+n)^omega`` per
        (state, action) in stochastic ones.
    omega : float
        Exponent of the visit-count rate.
    epsilon : float
        Exploration rate of the ε-greedy choice.
    q_init : float
        Initial value of every available action.
    seed : int or None
        Seeds every random choice (episode starts, exploration, outcomes, evaluation).
    eval_every : int
        Primitive steps between evaluations of the greedy policy.
    eval_starts, eval_cap : int
        Stochastic worlds: rollouts per evaluation (from a fixed sample of start states)
        and their step cap.
    max_episode_steps : int
        An episode ends after this many primitive steps.
    v_star : ndarray, optional
        Optimal values (value iteration) for the curve's reference return.
    table : MacroTable, optional
        A precomputed :func:`macro_table` (deterministic worlds), shared across runs.
    intra_option : bool
        Also learn from the primitive steps inside each option: after an option ends,
        each of its steps updates that primitive action's value by one-step Q-learning,
        last step first, and the option's value at each later state of its path is
        updated with the rest of the path's return (intra-option learning, Sutton, Precup
        & Singh 1999). The SMDP update of the option at its start state is unchanged.
    engine : {"compiled", "reference"}
        The numba kernel :func:`polhom_logic.kernels.smdp_run` or its readable twin
        :func:`smdp_reference` (same result, for reading and testing).
    episode_starts : {"task", "any"}
        Where learning episodes begin: the task's start states, or any state that is not
        terminal (exploring starts). The greedy policy is evaluated from the task's start
        states either way.
    prefer_weighted : bool
        Among actions of equal value take the one of highest exploration weight: each
        starts at ``q_init + TIE_BIAS · (weight − 1)``, so the learner's greedy choice and
        the evaluated greedy policy both take an untried skill before an untried primitive
        action (action-set control). Without it the learner draws among tied actions in
        proportion to their weights and the evaluated policy takes the first of them (a
        primitive action). Primitive actions weigh 1 and get no bias, so a learner without
        options is unchanged bit for bit; with options the bias (10⁻⁹ per unit of weight)
        reaches other values only through the maximum over untried options.
    backup : {"sample", "model"}
        ``"sample"``: each update moves ``Q(s, a)`` a step (the rate) towards the one
        outcome just seen. ``"model"`` (stochastic worlds): the learner counts the outcomes
        it has seen and each update sets ``Q(s, a)`` to the expected backup under their
        frequencies, ``Σ_j n_j / n · (r_j + γ max Q(s'_j))``; an option keeps the
        same for its executions from each start state (its multi-time model: mean
        discounted reward, and per end state the summed ``γ^τ``). Nothing is averaged
        away with a decaying rate, so values follow the goal as fast as α = 1 does in a
        deterministic world and settle where the outcomes' frequencies do. ``alpha`` and
        ``omega`` are unused. In a deterministic world both are the same as α = 1.
    plan_every : int, optional
        ``backup="model"`` in a stochastic world: every ``plan_every`` primitive steps,
        one planning sweep backs up every tried action of every state again with the
        model learned so far (:func:`polhom_logic.kernels.model_sweep`, alternately in
        state order and backwards; Dyna, Sutton 1990). A value that improved reaches the
        states before it without waiting for the learner to come back to them. The
        primitive steps count as before; the sweeps are computation only.

    Returns
    -------
    SMDPResult

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> from polhom_logic.reuse import general_options
    >>> w = GridWorld("e1_novel_two_rooms", ReachDoor(goal=0))
    >>> res = smdp_q_learning(w, general_options(load_reach_door_skill(), w, weight=2.0), steps=20_000, eval_every=5000)
    >>> res.names[3:], res.option_calls > 0, len(res.curve.returns)
    (['reach_door[0]', 'reach_door[1]'], True, 4)

    References
    ----------
    .. [1] S. Rajendran, "Autonomous abstraction of policies based on policy
       homomorphism", PhD thesis, UT Arlington, 2009, Section 7.1.
    """
    for nm, val in (("steps", steps), ("eval_every", eval_every), ("max_episode_steps", max_episode_steps)):
        if not isinstance(val, (int, np.integer)) or val < 1:
            raise ParameterError(f"{nm}: expected a positive int, got {val!r}")
    if not 0.0 <= epsilon <= 1.0:
        raise ParameterError(f"epsilon: expected a probability in [0, 1], got {epsilon!r}")
    if alpha is not None and not 0.0 < alpha <= 1.0:
        raise ParameterError(f"alpha: expected a learning rate in (0, 1] or None, got {alpha!r}")
    if engine not in ("compiled", "reference"):
        raise ParameterError(f"engine: expected 'compiled' or 'reference', got {engine!r}")
    if backup not in ("sample", "model"):
        raise ParameterError(f"backup: expected 'sample' or 'model', got {backup!r}")
    if plan_every is not None:
        if not isinstance(plan_every, (int, np.integer)) or isinstance(plan_every, bool) or plan_every < 1:
            raise ParameterError(f"plan_every: expected a positive int or None, got {plan_every!r}")
        if backup != "model" or not world.stochastic:
            raise ParameterError("plan_every: planning sweeps need backup='model' in a stochastic world, got "
                                 f"backup={backup!r} in a {'stochastic' if world.stochastic else 'deterministic'} world")
    run = smdp_run if engine == "compiled" else smdp_reference
    sweep = model_sweep if engine == "compiled" else sweep_reference
    options = list(options)
    tic = time.perf_counter()
    S, A, K = world.n_states, world.n_actions, len(options)
    rng = np.random.default_rng(seed)
    det = not world.stochastic
    if v_star is None:
        from ..learning import value_iteration
        v_star = value_iteration(world, gamma=gamma)[0]
    if det and table is None:
        table = macro_table(world, options, gamma)

    # per state: the available actions and their normalised cumulative exploration weights
    avail = np.ones((S, A + K), dtype=bool)
    for k, o in enumerate(options):
        avail[:, A + k] = o.available
    avail[world.goal_mask] = False
    weights = np.concatenate([np.ones(A), [o.weight for o in options]])
    uniform_w = bool(np.all(weights == 1.0))
    Q = np.where(avail, float(q_init) + (TIE_BIAS * (weights - 1.0) if prefer_weighted else 0.0), NEG)
    rows, act_idx = np.nonzero(avail)
    act_ptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=S))]).astype(np.int64)
    w_of = weights[act_idx]
    act_cum = np.empty(len(act_idx))
    for x in np.flatnonzero(np.diff(act_ptr)):
        c = np.cumsum(w_of[act_ptr[x]:act_ptr[x + 1]])
        act_cum[act_ptr[x]:act_ptr[x + 1]] = c / c[-1]
    model = backup == "model" and not det
    counting = alpha is None and not det and not model
    visits = np.zeros((S, A + K), dtype=np.int64)
    const_alpha = 1.0 if alpha is None else float(alpha)
    # the learned model: outcome counts of the primitives, the options' multi-time models
    ms, mk = (S, max(K, 1)) if model else (1, 1)
    counts = np.zeros((ms, A if model else 1, 3), dtype=np.int64)
    ends = np.full((ms, mk, MODEL_ENDS if model else 1), -1, dtype=np.int64)
    wts = np.zeros(ends.shape)
    rsum = np.zeros((ms, mk))
    n_opt = np.zeros((ms, mk), dtype=np.int64)

    opt_action, opt_avail, opt_arrived, bound = _option_arrays(world, options)
    nxt_w, cum, rew_w, done_w = world.kernel_arrays
    max_bound = int(bound.max()) if K else 1
    gpow = _powers(gamma, max_bound)
    if det:
        tn, tr, tdone, ttau = (np.ascontiguousarray(x) for x in (table.next, table.reward, table.done, table.steps))
        path_ptr, path = table.path_ptr, table.path
    else:
        tn = ttau = np.zeros((1, 1), dtype=np.int64)
        tr = np.zeros((1, 1))
        tdone = np.zeros((1, 1), dtype=np.bool_)
        path_ptr = np.zeros(1, dtype=np.int64)
        path = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0, dtype=np.int64),
                np.zeros(0, dtype=np.bool_))
    if episode_starts not in ("task", "any"):
        raise ParameterError(f"episode_starts: expected 'task' or 'any', got {episode_starts!r}")
    starts = world.start_states.astype(np.int64)
    learn_from = starts if episode_starts == "task" else np.flatnonzero(~world.goal_mask).astype(np.int64)
    if det:
        optimal = float(v_star[starts].mean())
    else:
        ev_starts = np.random.default_rng([0 if seed is None else seed, 7]).choice(starts, size=min(eval_starts, len(starts)), replace=False)
        optimal = float(v_star[ev_starts].mean())

    def evaluate(k: int) -> float:
        if det:
            return _exact_return(Q, table, starts)
        draws = np.random.default_rng([0 if seed is None else seed, 11, k]).random(len(ev_starts) * (eval_cap + max_bound))
        return rollout_return(np.argmax(Q, axis=1), ev_starts, nxt_w, cum, rew_w, done_w, opt_action, opt_avail,
                              opt_arrived, bound, gamma, gpow, eval_cap, draws)

    need = smdp_buffer_need(max_bound)
    st = np.zeros(len(SMDP_STATE), dtype=np.int64)
    seen = np.zeros((S, 2), dtype=np.int64)
    buf = rng.random(max(65536, 4 * need))
    eval_pts, eval_ret = [], []
    next_eval = eval_every
    next_plan, n_plans = (plan_every or steps + 1), 0
    vwork = np.zeros(S)
    while st[5] < steps:
        if st[6] + need > len(buf):
            buf = rng.random(len(buf))
            st[6] = 0
        run(Q, visits, act_ptr, act_idx, act_cum, weights, uniform_w, learn_from, nxt_w, cum, rew_w, done_w, not det,
            tn, tr, tdone, ttau, path_ptr, *path, opt_action, opt_avail, opt_arrived, bound,
            gamma, gpow, epsilon, const_alpha, omega, counting, intra_option, max_episode_steps, steps,
            min(next_eval, next_plan, steps), buf, need, st, seen, model, counts, ends, wts, rsum, n_opt)
        while plan_every and st[5] >= next_plan:      # an option may carry t past several sweep points: one sweep each
            sweep(Q, visits, counts, nxt_w, rew_w, done_w, gamma, ends, wts, rsum, n_opt, vwork, n_plans % 2 == 1)
            n_plans += 1
            next_plan += plan_every
        while st[5] >= next_eval and next_eval <= steps:
            eval_pts.append(next_eval)
            eval_ret.append(evaluate(len(eval_pts)))
            next_eval += eval_every
    curve = Curve(np.array(eval_pts, dtype=float), np.array(eval_ret), optimal, STEP_REWARD / (1.0 - gamma))
    names = list(world.action_names) + [o.name for o in options]
    return SMDPResult(Q, curve, int(st[5]), int(st[2]), int(st[3]), int(st[4]), time.perf_counter() - tic, names, int(st[8]))


@dataclass(frozen=True)
class LevelStats:
    """Steps to a level of the optimal return, over runs.

    Parameters
    ----------
    mean, std, median : float or None
        Over the runs that reached it (``None`` if none did).
    reached : int
        How many runs reached it.
    runs : int

    Examples
    --------
    >>> LevelStats(1500.0, 0.0, 1500.0, 3, 3).reached
    3
    """

    mean: float | None
    std: float | None
    median: float | None
    reached: int
    runs: int


@dataclass(frozen=True)
class CurveSummary:
    """What a set of learning curves shows (:func:`curve_summary`).

    ``to_dict()`` gives the JSON form written to ``results.json``; ``to_row()`` one flat row
    of a tidy table.

    Parameters
    ----------
    steps_to_90, steps_to_99 : LevelStats
    auc : float
        Mean normalised area under the curves.
    final_return : float or None
        Mean return at the last evaluation.
    optimal_return : float

    Examples
    --------
    >>> c = Curve(np.array([1.0, 2.0]), np.array([50.0, 99.5]), 100.0)
    >>> curve_summary([c]).to_row()["steps_to_99_mean"]
    2.0
    """

    steps_to_90: LevelStats
    steps_to_99: LevelStats
    auc: float
    final_return: float | None
    optimal_return: float

    def to_dict(self) -> dict:
        return {"steps_to_90": vars(self.steps_to_90).copy(), "steps_to_99": vars(self.steps_to_99).copy(),
                "auc": self.auc, "final_return": self.final_return, "optimal_return": self.optimal_return}

    def to_row(self) -> dict:
        row = {f"{level}_{k}": v for level in ("steps_to_90", "steps_to_99") for k, v in vars(getattr(self, level)).items()}
        return {**row, "auc": self.auc, "final_return": self.final_return, "optimal_return": self.optimal_return}


def curve_summary(curves: list[Curve]) -> CurveSummary:
    """Across runs: steps to 90% / 99% of the optimal return (mean over runs that got there), AUC, final return.

    Parameters
    ----------
    curves : list of Curve
        One per run, evaluated at the same steps.

    Returns
    -------
    CurveSummary

    Examples
    --------
    >>> c = Curve(np.array([1.0, 2.0, 3.0]), np.array([-25.0, 40.0, 95.0]), 100.0)
    >>> s = curve_summary([c, c])
    >>> s.steps_to_90.mean, s.steps_to_90.reached, s.steps_to_99.reached
    (3.0, 2, 0)
    """
    if not curves:
        raise ParameterError("curves: expected at least one learning curve")

    def stat(vals):
        got = [v for v in vals if v is not None]
        return LevelStats(float(np.mean(got)) if got else None, float(np.std(got)) if got else None,
                          float(np.median(got)) if got else None, len(got), len(vals))
    R = np.array([c.returns for c in curves])
    opt = np.array([c.optimal for c in curves])
    return CurveSummary(stat([c.steps_to(0.9) for c in curves]), stat([c.steps_to(0.99) for c in curves]),
                        float(np.mean([c.normalised().mean() for c in curves])),
                        float(R[:, -1].mean()) if R.shape[1] else None, float(opt.mean()))
