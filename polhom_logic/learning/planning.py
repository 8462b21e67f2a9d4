"""Planning on a world's explicit model, over all states at once with numpy: value iteration,
policy evaluation, greedy policies, value gaps and returns, and the tolerance a learned
policy is judged by (thesis Section 3.1)."""

from __future__ import annotations

import logging
from typing import NamedTuple

import numpy as np
from scipy import sparse
from scipy.sparse.linalg import spsolve

from ..domain.mdp import MDP, check_mdp
from ..exceptions import ParameterError

__all__ = ["value_iteration", "ValueIterationResult", "policy_evaluation", "greedy_policy", "value_gap", "default_tolerance", "greedy_return", "sampled_return", "ENGINES", "check_engine"]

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
    """Largest ``V*(s) - V^pi(s)`` over start states, ``pi`` the greedy policy of ``q`` (never below 0).

    ``V*`` is value iteration's, within its tolerance, so an optimal ``pi`` can evaluate a
    rounding above it (``-3.6e-15`` on CliffWalking): the gap is then 0, as it is exactly.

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
    return max(0.0, float(np.max(v_star[starts] - v_pi[starts])))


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
    episode = world.episode(seed=int(rng.integers(2**31)))      # the caller's world keeps no state of it
    for _ in range(episodes):
        s, _ = episode.reset()
        g, disc = 0.0, 1.0
        for _ in range(max_steps):
            best = np.flatnonzero(q[s] >= q[s].max() - 1e-9)
            s, r, term, trunc, _ = episode.step(int(best[rng.integers(len(best))]))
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
