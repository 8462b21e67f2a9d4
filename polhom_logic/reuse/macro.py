"""Macro tables: every state's outcome under every action, primitive and option, in a deterministic world.

With them the greedy policy's return from every start is exact (:func:`_exact_return`, pointer
doubling along chains), and a call-and-return skill is a chain of its called options' outcomes.

References
----------
S. Rajendran, *Autonomous abstraction of policies based on policy homomorphism*,
PhD thesis, UT Arlington, 2009: Sections 3.2 and 7.1 (options as temporally extended actions).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..domain.mdp import MDP
from ..exceptions import ParameterError
from ..kernels import macro_outcomes
from .options import ChainOption, Option

__all__ = ["MacroTable", "macro_table", "chain_return"]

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


def _option_arrays(world: MDP, options: list[Option]):
    """The options' tables stacked for the kernels: action, where each may run, arrived (``(K, S)``) and bounds.

    The kernels read ``opt_avail`` as where an option may go on (:attr:`Option.may_run`);
    where it may start is the learner's Q-table (``-inf`` elsewhere)."""
    chain = next((o.name for o in options if isinstance(o, ChainOption)), None)
    if chain is not None and world.stochastic:
        raise ParameterError(f"option {chain!r}: a call-and-return skill runs in deterministic worlds "
                             "(build it with execution='polled' for a stochastic one)")
    S, K = world.n_states, len(options)
    act = np.full((K, S), -1, dtype=np.int64)
    avail = np.zeros((K, S), dtype=np.bool_)
    arrived = np.zeros((K, S), dtype=np.bool_)
    for k, o in enumerate(options):
        act[k], avail[k], arrived[k] = o.action, o.may_run, o.arrived
    bound = np.array([o.bound for o in options], dtype=np.int64)
    return act, avail, arrived, bound


def _powers(gamma: float, n: int) -> np.ndarray:
    return np.array([gamma ** k for k in range(n + 2)])


def macro_table(world: MDP, options: list[Option], gamma: float) -> MacroTable:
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


def _with_chains(world: MDP, options: list, gamma: float) -> MacroTable:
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
                if done or o.arrived[s2] or not o.may_run[s2] or tau >= o.bound or s2 in seen:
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

    Each state's greedy choice (``argmax``, ties to the first) is one known transition
    ``(next, reward, discount)`` of the macro table; :func:`chain_return` follows them.
    """
    nxt, rew, disc, done = table[:4]
    rows = np.arange(q.shape[0])
    choice = np.argmax(q, axis=1)
    N = nxt[rows, choice]
    R = rew[rows, choice].astype(float)
    D = disc[rows, choice] * ~done[rows, choice]
    return float(chain_return(N, R, D, starts, doublings).mean())


def chain_return(nxt: np.ndarray, rew: np.ndarray, disc: np.ndarray, starts, doublings: int = 12) -> np.ndarray:
    """The discounted return from each start of a deterministic policy given as one transition per state.

    The one computation of a fixed choice's exact return in a deterministic world: the
    greedy return of a learning curve and the return of an SMDP policy graph both use it.
    Pointer doubling sums ``2^doublings`` (4,096) transitions in ``doublings`` vectorised
    steps — beyond that the discount left is ``0.99^4096 < 1e-17``; a policy that cycles
    is summed round its cycle as its return is.

    Parameters
    ----------
    nxt : ndarray of int, shape (n_states,)
        The state each state's choice leads to (``< 0``: it stays, a self-loop at ``disc``).
    rew : ndarray of float, shape (n_states,)
        The (discounted) reward of that choice.
    disc : ndarray of float, shape (n_states,)
        ``γ^τ`` of that choice, ``0`` where it ends the episode (or the state has no choice).
    starts : array-like of int
    doublings : int

    Returns
    -------
    ndarray of float
        The return from each start.

    Examples
    --------
    A corridor 0 → 1 → 2 (the goal, reward 1 on entering it):

    >>> chain_return(np.array([1, 2, -1]), np.array([0.0, 1.0, 0.0]), np.array([0.9, 0.0, 0.0]), [0, 1, 2])
    array([0.9, 1. , 0. ])
    """
    rows = np.arange(len(nxt))
    N = np.where(np.asarray(nxt) < 0, rows, nxt)
    R = np.asarray(rew, dtype=float)
    D = np.asarray(disc, dtype=float)
    for _ in range(doublings):
        R = R + D * R[N]
        D = D * D[N]
        N = N[N]
    return R[np.asarray(starts, dtype=np.int64)]
