"""Tabular Q-learning with Boltzmann exploration (thesis Section 3.1): :func:`q_learning`, its
hot loop the compiled kernel :func:`polhom_logic.kernels.q_block`, and that kernel's
readable twin :func:`q_block_reference`."""

from __future__ import annotations

import itertools
import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..domain.mdp import MDP, check_mdp, draw_outcome, terminal_states
from ..exceptions import ParameterError
from ..kernels import q_block
from .planning import _check_gamma, check_engine, default_tolerance, value_gap, value_iteration

__all__ = ["q_learning", "QLearningResult", "q_block_reference"]

log = logging.getLogger(__name__)


@dataclass
class QLearningResult:
    """Outcome of :func:`q_learning`.

    Parameters
    ----------
    q : ndarray of shape (n_states, n_actions)
    steps : int
        Primitive steps taken.
    seconds : float
        Wall time of the learning loop, random draws included (value iteration and
        optimality checks excluded).
    value_gap : float
        Largest ``V* - V^greedy`` over start states at the end.
    optimal : bool
        ``value_gap <= tol``.
    temperature : float
        The final temperature.
    episodes : int
    tol : float
        The tolerance ``optimal`` was judged by.
    checks : list
        ``(steps, value gap)`` at each check.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> res = q_learning(GridWorld("e1_two_rooms"), steps=2000, seed=0)
    >>> res.steps, res.q.shape
    (2000, (834, 3))
    """

    q: np.ndarray
    steps: int
    seconds: float
    value_gap: float
    optimal: bool
    temperature: float
    episodes: int
    tol: float
    checks: list = field(default_factory=list)


def q_learning(world: MDP, *, steps: int = 1_000_000, gamma: float = 0.99, alpha: float | None = None,
               q_init: float | None = None, temperature: float = 1.0, decay: float = 2e-5,
               nongreedy_target: float = 0.10, max_episode_steps: int = 1000, seed: int | None = 0,
               stop_when_optimal: bool = False, check_every: int = 20_000, tol: float | None = None,
               v_star: np.ndarray | None = None, omega: float = 0.55, engine: str = "compiled") -> QLearningResult:
    """Tabular Q-learning with Boltzmann exploration on ``world``.

    Parameters
    ----------
    world : MDP
        Any tabular MDP (:class:`~polhom_logic.domain.TabularMDP`, :class:`~polhom_logic.domain.GridWorld`).
    steps : int
        Budget of primitive steps.
    gamma : float, default 0.99
    alpha : float, optional
        Constant learning rate; by default 1.0 in deterministic worlds and the
        visit-count rate ``(1 + visits(s, a))^-omega`` in stochastic ones.
    q_init : float, optional
        Initial Q (default: the MDP's ``goal_reward``, an optimistic upper bound on any return).
    temperature, decay : float
        ``rho_0`` and ``lambda`` of ``rho_t = rho_0 exp(-lambda t)``, in units of Q.
    nongreedy_target : float, default 0.10
        The temperature stops decaying once the share of non-greedy choices in the
        last block of 1,000 steps falls to this level, and is held there.
    max_episode_steps : int
        Episodes restart from a random start state after this many steps.
    seed : int or None
        Seeds every random choice (starts, exploration, outcomes).
    stop_when_optimal : bool
        Every ``check_every`` steps, evaluate the greedy policy on the model and stop
        once its value gap is at most ``tol`` (:func:`default_tolerance`).
    check_every : int
        Steps between checks; the loop runs in blocks of 1,000 steps, so a check falls
        at the first block's end at or after each multiple of ``check_every``.
    tol : float, optional
        Default :func:`default_tolerance`.
    v_star : ndarray, optional
        ``V*`` for the checks (computed when not given).
    omega : float
        Exponent of the visit-count rate.
    engine : {"compiled", "reference"}
        ``"compiled"`` runs the numba kernel :func:`polhom_logic.kernels.q_block`;
        ``"reference"`` its readable Python twin :func:`q_block_reference` (same
        result, about 100x slower; for reading and testing).

    Returns
    -------
    QLearningResult

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> res = q_learning(GridWorld("e1_two_rooms"), steps=400_000, seed=0, stop_when_optimal=True)
    >>> res.optimal, res.value_gap < 1e-6
    (True, True)

    References
    ----------
    Rajendran (2009), Section 2.3 (Q-learning) and Section 7.1 (Boltzmann exploration).
    """
    check_mdp(world)
    gamma = _check_gamma(gamma)
    for name, val in (("steps", steps), ("check_every", check_every), ("max_episode_steps", max_episode_steps)):
        if not isinstance(val, (int, np.integer)) or val < 1:
            raise ParameterError(f"{name}: expected a positive int, got {val!r}")
    if alpha is not None and not 0.0 < alpha <= 1.0:
        raise ParameterError(f"alpha: expected a learning rate in (0, 1] or None, got {alpha!r}")
    if temperature <= 0 or decay < 0:
        raise ParameterError(f"temperature, decay: expected temperature > 0 and decay >= 0, got {temperature!r}, {decay!r}")
    if not 0.5 < omega <= 1.0:
        raise ParameterError(f"omega: expected a visit-count exponent in (0.5, 1], got {omega!r}")
    if not 0.0 <= nongreedy_target < 1.0:
        raise ParameterError(f"nongreedy_target: expected a share in [0, 1), got {nongreedy_target!r}")
    tol = default_tolerance(world) if tol is None else float(tol)
    visit_rate = alpha is None and world.stochastic
    alpha_c = 1.0 if alpha is None else float(alpha)
    q0 = float(world.goal_reward) if q_init is None else float(q_init)

    check_engine(engine)
    block_fn = q_block if engine == "compiled" else q_block_reference

    rng = np.random.default_rng(seed)
    S, A = world.n_states, world.n_actions
    Q = np.where(terminal_states(world)[:, None], 0.0, q0) * np.ones((S, A))
    N = np.zeros((S, A), dtype=np.int64)
    nxt, cum, rew, dne = world.kernel_arrays
    rates = 1.0 / (1.0 + np.arange(1 << 16)) ** omega
    alpha_k = 0.0 if visit_rate else alpha_c          # the kernel's "0: visit-count rate"
    starts = world.start_states
    if v_star is None and stop_when_optimal:
        v_star, _ = value_iteration(world, gamma=gamma)

    block = 1000
    rho = float(temperature)
    held = False
    t = 0
    st = np.array([int(starts[rng.integers(len(starts))]), 0, 1], dtype=np.int64)
    checks = []
    next_check = check_every         # the first step count at which the greedy policy is checked
    gap = math.inf
    seconds = 0.0
    while t < steps:
        tic = time.perf_counter()
        n_block = min(block, steps - t)
        choose = rng.random(n_block)
        uni = rng.random(n_block)
        restarts = starts[rng.integers(len(starts), size=n_block)].astype(np.int64)
        nongreedy = block_fn(Q, N, nxt, cum, rew, dne, choose, uni, restarts, rho, gamma, alpha_k, rates, omega,
                             max_episode_steps, st)
        seconds += time.perf_counter() - tic
        t += n_block
        if not held:
            if nongreedy / n_block <= nongreedy_target:
                held = True
            else:
                rho *= math.exp(-decay * n_block)
        if stop_when_optimal and (t >= next_check or t >= steps):
            next_check += check_every * max(1, (t - next_check) // check_every + 1)
            gap = value_gap(world, Q, gamma=gamma, v_star=v_star)
            checks.append((t, gap))
            log.debug("q-learning: %d steps, %d episodes, value gap %.3g (tolerance %.3g)", t, int(st[2]), gap, tol)
            if gap <= tol:
                break
    if v_star is None:
        v_star, _ = value_iteration(world, gamma=gamma)
    if not checks or checks[-1][0] != t:
        gap = value_gap(world, Q, gamma=gamma, v_star=v_star)
    log.info("q-learning: %s after %d steps (%d episodes, %.2f s): value gap %.3g, tolerance %.3g",
             "optimal" if gap <= tol else "not optimal", t, int(st[2]), seconds, gap, tol)
    return QLearningResult(q=Q, steps=t, seconds=seconds, value_gap=gap, optimal=gap <= tol,
                           temperature=rho, episodes=int(st[2]), tol=tol, checks=checks)


def q_block_reference(Q, N, nxt, cum, rew, dne, choose, uni, restarts, rho, gamma, alpha, rates, omega, max_len, st):
    """The readable twin of :func:`polhom_logic.kernels.q_block`: one block of Q-learning steps.

    Same arguments, same result to the last bit (the tests compare them); the compiled
    kernel is what :func:`q_learning` runs unless ``engine="reference"``.

    Parameters
    ----------
    Q, N : ndarray of shape (n_states, n_actions)
        Action values and visit counts (updated in place).
    nxt, cum, rew, dne : ndarray of shape (n_states, n_actions, 3)
        The world's outcomes, cumulative probabilities, rewards, episode ends.
    choose, uni : ndarray
        Uniform draws for the action choice and the outcome of each step.
    restarts : ndarray of int
        Start states of the episodes that begin in this block.
    rho, gamma, alpha : float
        Temperature, discount, constant rate (``<= 0``: the visit-count rate).
    rates : ndarray
        ``(1 + n)^-omega`` for small ``n``.
    omega : float
    max_len : int
        Episode cap.
    st : ndarray of int
        ``[s, episode_length, episodes]`` (updated in place).

    Returns
    -------
    int
        How many choices were not greedy.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> w = GridWorld("e1_two_rooms")
    >>> a = q_learning(w, steps=3000, seed=1, engine="reference")
    >>> b = q_learning(w, steps=3000, seed=1)
    >>> bool((a.q == b.q).all())
    True
    """
    A = Q.shape[1]
    s, ep_len, episodes = int(st[0]), int(st[1]), int(st[2])
    restart = iter(restarts)
    nongreedy = 0
    for i, u in enumerate(uni):
        # Boltzmann exploration: invert the soft-max's cumulative distribution at choose[i]
        best = max(Q[s])
        weights = list(itertools.accumulate(math.exp((q - best) / rho) for q in Q[s]))
        a = next((b for b, c in enumerate(weights) if choose[i] * weights[-1] < c), A - 1)
        nongreedy += Q[s, a] < best
        k = draw_outcome(cum[s, a], u)
        s2, r, end = int(nxt[s, a, k]), rew[s, a, k], bool(dne[s, a, k])
        target = r if end else r + gamma * max(Q[s2])
        if alpha > 0.0:
            rate = alpha
        else:
            n = N[s, a]
            N[s, a] += 1
            rate = rates[n] if n < len(rates) else (1.0 + n) ** -omega
        Q[s, a] += rate * (target - Q[s, a])
        ep_len += 1
        if end or ep_len >= max_len:
            s, ep_len, episodes = int(next(restart)), 0, episodes + 1
        else:
            s = s2
    st[0], st[1], st[2] = s, ep_len, episodes
    return int(nongreedy)
