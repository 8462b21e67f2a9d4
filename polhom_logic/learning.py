"""Stage 2 — learning situation-specific policies (thesis Section 3.1).

* :func:`value_iteration` and :func:`policy_evaluation` work on a world's explicit
  model with numpy, over all states at once.
* :func:`q_learning` is tabular Q-learning with Boltzmann exploration. Its hot loop
  is the compiled kernel :func:`polhom_logic.kernels.q_block` over the world's arrays;
  :func:`q_block_reference` is its readable twin (see ``benchmarks/bench_core.py``).

Exploration, as the thesis has it: Boltzmann soft-max over Q with temperature
``rho_t = rho_0 * exp(-lambda * t)``, held at the floor where about 10% of choices
are non-greedy. The soft-max is sampled exactly by inverting its cumulative
distribution at one uniform draw per step (drawn in numpy batches of 1,000). Q starts optimistic (at the goal
reward, an upper bound on any return): Q initialised to 0, as in the thesis, gets
stuck under Boltzmann exploration, because untried actions fall to negligible
probability; see ``docs/learning.md`` for the evidence and the chosen defaults.

Examples
--------
>>> from polhom_logic.domain import GridWorld, ReachDoor
>>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
>>> res = q_learning(w, steps=400_000, seed=0, stop_when_optimal=True)
>>> res.optimal, res.value_gap < 1e-6
(True, True)
"""

from __future__ import annotations

import itertools
import logging
import math
import time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from scipy import sparse
from scipy.sparse.linalg import spsolve

from .domain.mdp import MDP, check_mdp, draw_outcome, terminal_states
from .exceptions import ParameterError
from .kernels import q_block

__all__ = [
    "value_iteration",
    "ValueIterationResult",
    "policy_evaluation",
    "greedy_policy",
    "value_gap",
    "q_learning",
    "QLearningResult",
    "default_tolerance",
    "greedy_return",
    "sampled_return",
    "q_block_reference",
    "ENGINES",
    "check_engine",
]

log = logging.getLogger(__name__)

ENGINES = ("compiled", "reference")


def check_engine(engine: str) -> str:
    """``engine`` if it is one of :data:`ENGINES` (the compiled kernel or its readable twin), else a ``ParameterError``.

    Every learner and scorer that has both takes this parameter and checks it here.

    Parameters
    ----------
    engine : str

    Returns
    -------
    str

    Examples
    --------
    >>> check_engine("reference")
    'reference'
    >>> check_engine("gpu")
    Traceback (most recent call last):
    ...
    polhom_logic.exceptions.ParameterError: engine: expected 'compiled' or 'reference', got 'gpu'
    """
    if engine not in ENGINES:
        raise ParameterError(f"engine: expected 'compiled' or 'reference', got {engine!r}")
    return engine


def _check_gamma(gamma: float) -> float:
    if not isinstance(gamma, (int, float)) or not 0.0 < gamma < 1.0:
        raise ParameterError(f"gamma: expected a discount in (0, 1), got {gamma!r}")
    return float(gamma)


def _backup(world: MDP, V: np.ndarray, gamma: float) -> np.ndarray:
    """Q(s, a) = sum_k p_k (r_k + gamma * (1 - done_k) * V(s'_k)) for all s, a at once."""
    return np.einsum("sak,sak->sa", world.prob, world.reward + gamma * np.where(world.done, 0.0, V[world.next_state]))


class ValueIterationResult(NamedTuple):
    """What :func:`value_iteration` returns; it unpacks as ``V, Q``, like the tuple it used to be.

    Parameters
    ----------
    v : ndarray of shape (n_states,)
        ``V*``.
    q : ndarray of shape (n_states, n_actions)
        ``Q*``.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> w = GridWorld("e1_two_rooms")
    >>> V, Q = value_iteration(w)
    >>> res = value_iteration(w)
    >>> bool((res.v == V).all()), res.q.shape == (w.n_states, w.n_actions)
    (True, True)
    """

    v: np.ndarray
    q: np.ndarray

    def __repr__(self) -> str:
        return f"ValueIterationResult(v=<{self.v.shape[0]} values>, q=<{self.q.shape[0]}x{self.q.shape[1]}>)"


def value_iteration(world: MDP, *, gamma: float = 0.99, tol: float = 1e-10,
                    max_iter: int = 100_000) -> ValueIterationResult:
    """Optimal values ``V*`` and action values ``Q*`` of ``world`` by value iteration.

    Parameters
    ----------
    world : MDP
        Any tabular MDP (:class:`~polhom_logic.domain.TabularMDP`, :class:`~polhom_logic.domain.GridWorld`).
    gamma : float, default 0.99
        The discount.
    tol : float
        Stop once no value changes by more than this in a sweep.
    max_iter : int
        Sweeps at most (more is an error: no convergence).

    Returns
    -------
    ValueIterationResult
        ``.v`` and ``.q`` (``V, Q = value_iteration(w)`` unpacks them).

    References
    ----------
    .. [1] S. Rajendran, "Autonomous abstraction of policies based on policy homomorphism",
       PhD thesis, UT Arlington, 2009, Section 3.1.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> w = GridWorld("e1_two_rooms")
    >>> V, Q = value_iteration(w)
    >>> s = w.state_id(8, 7, 1)           # one FORWARD from the door
    >>> round(float(V[s]), 2)
    99.75
    >>> value_iteration(w).q.shape
    (834, 3)
    """
    check_mdp(world)
    gamma = _check_gamma(gamma)
    V = np.zeros(world.n_states)
    for _ in range(max_iter):
        Q = _backup(world, V, gamma)
        V_new = Q.max(axis=1)
        if np.max(np.abs(V_new - V)) <= tol:
            return ValueIterationResult(V_new, _backup(world, V_new, gamma))
        V = V_new
    raise ParameterError(f"value_iteration: no convergence to tol={tol} within max_iter={max_iter} sweeps")


def policy_evaluation(world: MDP, pi: np.ndarray, *, gamma: float = 0.99) -> np.ndarray:
    """Exact values of the stochastic policy ``pi`` (shape ``(n_states, n_actions)``, rows sum to 1).

    Solves the linear system ``(I - gamma P_pi) V = r_pi`` with a sparse LU
    factorisation, so the values are exact up to rounding and cost milliseconds.

    Parameters
    ----------
    world : MDP
        Any tabular MDP (:class:`~polhom_logic.domain.TabularMDP`, :class:`~polhom_logic.domain.GridWorld`).
    pi : ndarray of shape (n_states, n_actions)
    gamma : float

    Returns
    -------
    ndarray of shape (n_states,)

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> w = GridWorld("e1_two_rooms")
    >>> V, Q = value_iteration(w)
    >>> bool(np.allclose(policy_evaluation(w, greedy_policy(Q)), V))
    True
    """
    check_mdp(world)
    gamma = _check_gamma(gamma)
    pi = np.asarray(pi, dtype=float)
    if pi.shape != (world.n_states, world.n_actions):
        raise ParameterError(f"pi: expected shape {(world.n_states, world.n_actions)}, got {pi.shape}")
    n = world.n_states
    w = pi[:, :, None] * world.prob                      # weight of outcome k of action a in s
    r_pi = np.einsum("sak,sak->s", w, world.reward)
    live = np.where(world.done, 0.0, w).reshape(n, -1)
    rows = np.repeat(np.arange(n), live.shape[1])
    P = sparse.csr_matrix((live.ravel(), (rows, world.next_state.reshape(n, -1).ravel())), shape=(n, n))
    return spsolve((sparse.identity(n, format="csc") - gamma * P).tocsc(), r_pi)


def greedy_policy(q: np.ndarray, *, tie_tol: float = 1e-9) -> np.ndarray:
    """The greedy policy of ``q``; actions within ``tie_tol`` of the best share its probability evenly.

    Parameters
    ----------
    q : ndarray of shape (n_states, n_actions)
    tie_tol : float

    Returns
    -------
    ndarray of shape (n_states, n_actions)

    Examples
    --------
    >>> greedy_policy(np.array([[1.0, 1.0, 0.0]]))
    array([[0.5, 0.5, 0. ]])
    """
    q = np.asarray(q, dtype=float)
    best = q >= q.max(axis=1, keepdims=True) - tie_tol
    return best / best.sum(axis=1, keepdims=True)


def value_gap(world: MDP, q: np.ndarray, *, gamma: float = 0.99, v_star: np.ndarray | None = None,
              tie_tol: float = 1e-9) -> float:
    """Largest ``V*(s) - V^pi(s)`` over start states, ``pi`` the greedy policy of ``q``.

    Parameters
    ----------
    world : MDP
        Any tabular MDP (:class:`~polhom_logic.domain.TabularMDP`, :class:`~polhom_logic.domain.GridWorld`).
    q : ndarray of shape (n_states, n_actions)
    gamma : float
    v_star : ndarray, optional
        ``V*`` (computed when not given).
    tie_tol : float

    Returns
    -------
    float

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> w = GridWorld("e1_two_rooms")
    >>> V, Q = value_iteration(w)
    >>> value_gap(w, Q) < 1e-9, value_gap(w, np.zeros_like(Q)) > 1
    (True, True)
    """
    check_mdp(world)
    if v_star is None:
        v_star, _ = value_iteration(world, gamma=gamma)
    v_pi = policy_evaluation(world, greedy_policy(q, tie_tol=tie_tol), gamma=gamma)
    starts = world.start_states
    return float(np.max(v_star[starts] - v_pi[starts]))


def greedy_return(world: MDP, q: np.ndarray, *, gamma: float = 0.99, tie_tol: float = 1e-9) -> float:
    """Expected discounted return of the greedy policy of ``q``, averaged over start states (exact, on the model).

    This is the y value of a learning curve: cheap and free of sampling noise.

    Parameters
    ----------
    world : MDP
        Any tabular MDP (:class:`~polhom_logic.domain.TabularMDP`, :class:`~polhom_logic.domain.GridWorld`).
    q : ndarray of shape (n_states, n_actions)
    gamma, tie_tol : float

    Returns
    -------
    float

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> w = GridWorld("e1_two_rooms")
    >>> V, Q = value_iteration(w)
    >>> round(greedy_return(w, Q), 3) == round(float(V[w.start_states].mean()), 3)
    True
    """
    check_mdp(world)
    v = policy_evaluation(world, greedy_policy(q, tie_tol=tie_tol), gamma=gamma)
    return float(v[world.start_states].mean())


def sampled_return(world: MDP, q: np.ndarray, *, episodes: int = 100, gamma: float = 0.99,
                   max_steps: int = 1000, seed: int | None = 0) -> tuple[float, float]:
    """Mean and standard error of the discounted return of the greedy policy of ``q`` over sampled episodes.

    For worlds whose model is not used; episodes start uniformly over the start states
    and run through the Gymnasium API (``reset`` / ``step``). Greedy ties are broken
    uniformly at random.

    Parameters
    ----------
    world : MDP
        Any tabular MDP (:class:`~polhom_logic.domain.TabularMDP`, :class:`~polhom_logic.domain.GridWorld`).
    q : ndarray of shape (n_states, n_actions)
    episodes : int
    gamma : float
    max_steps : int
    seed : int or None

    Returns
    -------
    mean, stderr : float

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> w = GridWorld("e1_two_rooms")
    >>> V, Q = value_iteration(w)
    >>> mean, se = sampled_return(w, Q, episodes=20)
    >>> abs(mean - greedy_return(w, Q)) < 20, se >= 0
    (True, True)
    """
    check_mdp(world)
    if not isinstance(episodes, int) or episodes < 1:
        raise ParameterError(f"episodes: expected a positive int, got {episodes!r}")
    rng = np.random.default_rng(seed)
    q = np.asarray(q, dtype=float)
    returns = []
    world.reset(seed=int(rng.integers(2**31)))
    for _ in range(episodes):
        s, _ = world.reset()
        g, disc = 0.0, 1.0
        for _ in range(max_steps):
            best = np.flatnonzero(q[s] >= q[s].max() - 1e-9)
            s, r, term, trunc, _ = world.step(int(best[rng.integers(len(best))]))
            g += disc * r
            disc *= gamma
            if term or trunc:
                break
        returns.append(g)
    arr = np.asarray(returns)
    return float(arr.mean()), float(arr.std(ddof=1) / np.sqrt(len(arr))) if len(arr) > 1 else 0.0


def default_tolerance(world: MDP) -> float:
    """The value-gap tolerance under which a learned policy counts as optimal.

    ``1e-6`` (exact up to rounding) in deterministic worlds; in stochastic ones, where
    tabular Q-learning with visit-count step sizes converges slowly, two primitive
    steps' cost, ``2 |step_reward|`` (0.5 in the grid worlds, see ``docs/learning.md``),
    or where steps cost nothing (FrozenLake) half a percent of ``goal_reward``.

    Parameters
    ----------
    world : MDP
        Any tabular MDP (:class:`~polhom_logic.domain.TabularMDP`, :class:`~polhom_logic.domain.GridWorld`).

    Returns
    -------
    float

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> default_tolerance(GridWorld("e1_two_rooms")), default_tolerance(GridWorld("e1_two_rooms", stochastic=True))
    (1e-06, 0.5)
    """
    check_mdp(world)
    if not world.stochastic:
        return 1e-6
    return 2.0 * abs(float(world.step_reward)) or 0.005 * abs(float(world.goal_reward)) or 1e-6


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
