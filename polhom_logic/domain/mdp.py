"""Any tabular MDP with named state attributes: the interface every stage takes.

The pipeline needs little of a domain: integer states and actions, an explicit model
(for each state and action up to ``K`` outcomes: next state, probability, reward,
whether the episode ends), the names of the actions, where episodes start, which
states are goals, and a table of named raw attributes per state that the feature
grammar reads. :class:`MDP` states that as a :class:`typing.Protocol`;
:class:`~polhom_logic.domain.tabular.TabularMDP` is the general implementation and
:class:`~polhom_logic.domain.GridWorld` (the thesis' grid worlds) another one, both on
:class:`TabularModel`. A task is a *goal binding*: a dict of attribute values,
``{"row": 0, "col": 4}`` (:func:`binding_mask`, :func:`parse_binding`).

Examples
--------
>>> from polhom_logic.domain import GridWorld, TabularMDP
>>> shop = TabularMDP.from_arrays([[1, 0], [1, 1]], attributes={"stock": [0, 1]})
>>> [isinstance(m, MDP) and isinstance(m, TabularModel) for m in (shop, GridWorld("e1_two_rooms"))]
[True, True]
"""

from __future__ import annotations

from functools import cached_property
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..exceptions import ParameterError

__all__ = ["MDP", "TabularModel", "Episode", "check_mdp", "MODEL_ATTRIBUTES", "binding_mask", "draw_outcome", "terminal_states",
           "blocked_attributes", "parse_binding"]

#: What every stage reads of an MDP (the :class:`MDP` protocol's data).
MODEL_ATTRIBUTES = ("n_states", "n_actions", "action_names", "next_state", "prob", "reward", "done",
                    "goal_mask", "start_states", "stochastic", "attributes", "step_reward", "goal_reward")


@runtime_checkable
class MDP(Protocol):
    """What the pipeline reads of a domain: a tabular MDP with named state attributes.

    ``next_state, prob, reward, done`` have shape ``(n_states, n_actions, K)``: outcome
    ``k`` of action ``a`` in ``s`` (outcomes with probability 0 are padding).
    ``attributes`` maps each raw attribute name to an array over the states (ints or
    floats). ``step_reward`` is the reward of an ordinary step (it sets the floor of
    learning curves), ``goal_reward`` an upper bound on any return (the optimistic
    initial action value). :class:`~polhom_logic.domain.tabular.TabularMDP` and
    :class:`~polhom_logic.domain.GridWorld` implement it; :func:`check_mdp` checks an
    object against it with a clear error.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> isinstance(GridWorld("e1_two_rooms"), MDP)
    True
    """

    n_states: int
    n_actions: int
    action_names: list
    next_state: np.ndarray
    prob: np.ndarray
    reward: np.ndarray
    done: np.ndarray
    goal_mask: np.ndarray
    start_states: np.ndarray
    stochastic: bool
    attributes: dict
    step_reward: float
    goal_reward: float

    @property
    def kernel_arrays(self) -> tuple: ...

    def describe(self, s: int) -> str: ...


def check_mdp(world: Any, param: str = "world") -> Any:
    """Return ``world`` if it implements :class:`MDP`, else raise a :class:`ParameterError` naming what is missing.

    Parameters
    ----------
    world : object
    param : str
        The parameter name the message uses.

    Returns
    -------
    MDP

    Raises
    ------
    ParameterError
        Naming the missing attributes; for a Gymnasium environment, how to wrap it.

    Examples
    --------
    >>> check_mdp(object())
    Traceback (most recent call last):
    ...
    polhom_logic.exceptions.ParameterError: world: expected a tabular MDP (polhom_logic.domain.TabularMDP or GridWorld), got object, which lacks n_states, n_actions, action_names, next_state, prob, reward, done, goal_mask, start_states, stochastic, attributes, step_reward, goal_reward
    """
    missing = [k for k in MODEL_ATTRIBUTES if not hasattr(world, k)]
    if not missing:
        return world
    hint = ""
    if hasattr(world, "unwrapped") or hasattr(world, "action_space"):
        hint = "; a Gymnasium environment becomes one with TabularMDP.from_gymnasium(env)"
    elif hasattr(world, "nodes") and hasattr(world, "edges"):
        hint = ("; a graph of an MDP becomes one with TabularMDP.from_networkx(G)"
                if "actions" not in getattr(world, "graph", {}) else
                "; this looks like a policy graph: polhom_logic.policy.world_of(graph) rebuilds its MDP")
    raise ParameterError(f"{param}: expected a tabular MDP (polhom_logic.domain.TabularMDP or GridWorld), got "
                         f"{type(world).__name__}, which lacks {', '.join(missing)}{hint}")


def terminal_states(world) -> np.ndarray:
    """Where episodes of ``world`` end: its ``terminal_mask`` (goals and other absorbing ends), else its goals.

    Parameters
    ----------
    world : MDP

    Returns
    -------
    ndarray of bool

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> w = GridWorld("e1_two_rooms")
    >>> bool((terminal_states(w) == w.goal_mask).all())
    True
    """
    return np.asarray(getattr(world, "terminal_mask", world.goal_mask), dtype=bool)


def binding_mask(attributes: dict, binding: dict, param: str = "goal") -> np.ndarray:
    """The states whose raw attributes equal every value of ``binding``.

    Parameters
    ----------
    attributes : dict of ndarray
    binding : dict
        Attribute name to value.
    param : str

    Returns
    -------
    ndarray of bool

    Examples
    --------
    >>> binding_mask({"row": np.array([0, 0, 1]), "col": np.array([0, 1, 1])}, {"row": 0, "col": 1}).tolist()
    [False, True, False]
    >>> binding_mask({"row": np.array([0])}, {"line": 0})
    Traceback (most recent call last):
    ...
    polhom_logic.exceptions.ParameterError: goal: names attribute 'line', which the states do not have (they have: row)
    """
    if not isinstance(binding, dict) or not binding:
        raise ParameterError(f"{param}: expected a non-empty mapping of attribute names to values, got {binding!r:.80}")
    n = len(next(iter(attributes.values()))) if attributes else 0
    mask = np.ones(n, dtype=bool)
    for k, v in binding.items():
        if k not in attributes:
            raise ParameterError(f"{param}: names attribute {k!r}, which the states do not have "
                                 f"(they have: {', '.join(attributes)})")
        if not _is_number(v):
            raise ParameterError(f"{param}: expected a number for attribute {k!r}, got {v!r:.40}")
        mask &= np.asarray(attributes[k]) == v
    return mask


def draw_outcome(cum, u: float) -> int:
    """Which outcome a uniform draw ``u`` picks, for cumulative probabilities ``cum`` (the readable twin of the kernels' draw).

    The first ``k`` with ``u < cum[k]``; the last outcome when there is none.

    Parameters
    ----------
    cum : sequence of float
    u : float

    Returns
    -------
    int

    Examples
    --------
    >>> draw_outcome([0.8, 0.9, 1.0], 0.85), draw_outcome([1.0, 1.0, 1.0], 0.999)
    (1, 0)
    """
    last = len(cum) - 1
    k = 0
    while k < last and u >= cum[k]:
        k += 1
    return k


def blocked_attributes(mdp) -> dict:
    """``blocked_<action>`` for every action: 1 where it surely leaves the state unchanged (a wall, the map's edge).

    Read from the model alone, so any MDP has them: on Taxi they are the walls.

    Parameters
    ----------
    mdp : MDP

    Returns
    -------
    dict of ndarray

    Examples
    --------
    >>> from polhom_logic.domain import TabularMDP
    >>> mdp = TabularMDP.from_arrays([[0, 1], [0, 1]], attributes={"i": [0, 1]}, action_names=["WEST", "EAST"])
    >>> {k: v.tolist() for k, v in blocked_attributes(mdp).items()}
    {'blocked_west': [1, 0], 'blocked_east': [0, 1]}
    """
    S = mdp.n_states
    stays = ((mdp.next_state == np.arange(S)[:, None, None]) | (mdp.prob <= 0)).all(axis=2)
    return {f"blocked_{_slug(a)}": stays[:, i].astype(np.int64) for i, a in enumerate(mdp.action_names)}


def _slug(name: str) -> str:
    out = "".join(c.lower() if c.isalnum() else "_" for c in str(name)).strip("_")
    return out or "action"


def parse_binding(text: str, param: str = "--goal") -> dict:
    """A goal binding from text: ``"taxi_row=0,taxi_col=4"`` gives ``{"taxi_row": 0, "taxi_col": 4}``.

    Parameters
    ----------
    text : str
    param : str
        Named in errors.

    Returns
    -------
    dict

    Examples
    --------
    >>> parse_binding("row=0, col=4"), parse_binding("level=2.5")
    ({'row': 0, 'col': 4}, {'level': 2.5})
    >>> parse_binding("row")
    Traceback (most recent call last):
    ...
    polhom_logic.exceptions.ParameterError: --goal: expected NAME=VALUE[,NAME=VALUE...] (e.g. row=0,col=4), got 'row'
    """
    out = {}
    for part in str(text).split(","):
        name, eq, value = part.strip().partition("=")
        name, value = name.strip(), value.strip()
        if not eq or not name.isidentifier() or not value or name in out:
            raise ParameterError(f"{param}: expected NAME=VALUE[,NAME=VALUE...] (e.g. row=0,col=4), got {text!r:.80}")
        try:
            num = int(value) if value.lstrip("+-").isdigit() and len(value) <= 18 else float(value)
        except ValueError:
            raise ParameterError(f"{param}: expected a number for {name!r}, got {value!r:.40}") from None
        if not np.isfinite(num):
            raise ParameterError(f"{param}: expected a finite number for {name!r}, got {value!r:.40}")
        out[name] = num
    return out


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_)) and np.isfinite(v)


class TabularModel:
    """What an explicit model gives for free: cumulative outcome probabilities, the kernels' arrays,
    Gymnasium's ``P``, and episodes (:class:`Episode`: ``reset`` / ``step`` over integer state ids).

    A subclass sets ``next_state, prob, reward, done, start_states, goal_mask``,
    ``stochastic`` and ``attributes``; :class:`~polhom_logic.domain.tabular.TabularMDP` and
    :class:`~polhom_logic.domain.GridWorld` share these methods.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> w = GridWorld("e1_two_rooms")
    >>> w.episode(seed=0).reset()[0] in set(w.start_states.tolist())
    True
    """

    max_episode_steps: int | None = None

    @property
    def n_states(self) -> int:
        return int(self.next_state.shape[0])

    @property
    def n_actions(self) -> int:
        return int(self.next_state.shape[1])

    @cached_property
    def cum_prob(self) -> np.ndarray:
        """Cumulative outcome probabilities: a uniform draw ``u`` picks the first outcome ``k`` with ``u < cum[s, a, k]``."""
        cum = np.cumsum(self.prob, axis=2)
        cum[:, :, -1] = np.inf         # rounding can leave the last sum just under 1
        return cum

    @cached_property
    def kernel_arrays(self) -> tuple:
        """``(next_state, cum_prob, reward, done)`` as the compiled kernels take them (int64, float64, bool)."""
        return (np.ascontiguousarray(self.next_state, dtype=np.int64), self.cum_prob,
                np.ascontiguousarray(self.reward, dtype=np.float64), np.ascontiguousarray(self.done, dtype=np.bool_))

    @cached_property
    def P(self) -> dict:
        """Gymnasium toy-text model: ``P[s][a] = [(prob, next_state, reward, terminated)]``."""
        K = self.prob.shape[2]
        return {s: {a: [(float(self.prob[s, a, k]), int(self.next_state[s, a, k]), float(self.reward[s, a, k]),
                         bool(self.done[s, a, k])) for k in range(K) if self.prob[s, a, k] > 0]
                    for a in range(self.n_actions)} for s in range(self.n_states)}

    @property
    def terminal_mask(self) -> np.ndarray:
        """States where episodes end (the goals, and any other absorbing end such as a hole)."""
        return self.goal_mask

    def raw_state(self, s: int) -> dict:
        """The raw attributes of state ``s`` as a dict of Python scalars."""
        return {k: v[s].item() for k, v in self.attributes.items()}

    def successor(self, s: int, a: int) -> int:
        """The most likely successor of ``s`` under action number ``a`` (the only one when deterministic)."""
        return int(self.next_state[s, a, int(np.argmax(self.prob[s, a]))])

    def describe(self, s: int) -> str:
        """State ``s`` for a person: its first few raw attributes, ``name value``."""
        return ", ".join(f"{k} {self.attributes[k][s].item()}" for k in list(self.attributes)[:4])

    # ------------------------------------------------------------------ episodes
    def _start_from(self, start) -> int:
        if not isinstance(start, (int, np.integer)) or not 0 <= start < self.n_states:
            raise ParameterError(f"options['state']: expected a state id 0..{self.n_states - 1}, got {start!r}")
        return int(start)

    def _info(self, s: int) -> dict:
        return {"state": s}

    def episode(self, *, seed: int | None = None, rng: np.random.Generator | None = None,
                max_episode_steps: int | None = None) -> "Episode":
        """A new episode of this model (Gymnasium's ``reset`` / ``step``); the model itself holds none.

        Parameters
        ----------
        seed : int, optional
            Seeds the episode's own generator (starts and stochastic outcomes).
        rng : numpy.random.Generator, optional
            Or draw from this generator (e.g. a Gymnasium env's ``np_random``).
        max_episode_steps : int, optional
            Truncate after this many steps (default: the model's ``max_episode_steps``).

        Returns
        -------
        Episode

        Examples
        --------
        >>> from polhom_logic.domain import GridWorld
        >>> w = GridWorld("e1_two_rooms")
        >>> a, b = w.episode(seed=0), w.episode(seed=0)
        >>> a.reset()[0] == b.reset()[0]          # two episodes of one world run apart
        True
        """
        return Episode(self, seed=seed, rng=rng,
                       max_episode_steps=self.max_episode_steps if max_episode_steps is None else max_episode_steps)

    def _shared_episode(self) -> "Episode":
        import warnings
        warnings.warn("a model's reset()/step() are deprecated: episodes live apart from the model; use "
                      "model.episode(seed=...) (or a Gymnasium env) and its reset()/step()", DeprecationWarning, stacklevel=3)
        ep = self.__dict__.get("_episode")
        if ep is None:
            ep = self.__dict__["_episode"] = self.episode()
        return ep

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[int, dict]:
        """Deprecated: ``model.episode(seed=...).reset()``. Starts the model's one shared episode.

        Parameters
        ----------
        seed : int, optional
        options : dict, optional

        Returns
        -------
        (int, dict)
        """
        return self._shared_episode().reset(seed=seed, options=options)

    def step(self, action: int) -> tuple[int, float, bool, bool, dict]:
        """Deprecated: ``Episode.step``. A step of the model's one shared episode.

        Parameters
        ----------
        action : int

        Returns
        -------
        tuple
        """
        return self._shared_episode().step(action)


class Episode:
    """One episode over a tabular model: Gymnasium's ``reset`` / ``step`` over integer state ids.

    The model (:class:`TabularModel`: a :class:`~polhom_logic.domain.TabularMDP` or a
    :class:`~polhom_logic.domain.GridWorld`) is only read; the episode holds the state, the
    step count and the generator, so any number of episodes of one model run apart.

    Parameters
    ----------
    model : TabularModel
    seed : int, optional
        Seeds the episode's generator.
    rng : numpy.random.Generator, optional
        Or draw from this one (shared with its owner, e.g. a Gymnasium env).
    max_episode_steps : int, optional
        Truncate after this many steps.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> ep = Episode(GridWorld("e1_two_rooms"), seed=0)
    >>> s, info = ep.reset(options={"state": (8, 7, 1)})
    >>> ep.step(0)[1:3]                 # FORWARD onto the door: the goal reward less a step's cost, terminated
    (99.75, True)
    """

    def __init__(self, model, *, seed: int | None = None, rng: np.random.Generator | None = None,
                 max_episode_steps: int | None = None):
        if seed is not None and rng is not None:
            raise ParameterError("seed, rng: give one of them, not both")
        self.model = model
        self.max_episode_steps = max_episode_steps
        self._rng = np.random.default_rng(seed) if seed is not None else rng
        self._u_buf: list = []
        self._u_i = 0
        self._state: int | None = None
        self._t = 0

    def seed_generator(self, rng: np.random.Generator) -> None:
        """Draw starts and outcomes from ``rng`` from now on (e.g. a Gymnasium env's ``np_random``).

        Parameters
        ----------
        rng : numpy.random.Generator
        """
        self._rng = rng
        self._u_buf, self._u_i = [], 0

    @property
    def generator(self) -> np.random.Generator | None:
        """The generator starts and outcomes are drawn from (``None`` until seeded)."""
        return self._rng

    @property
    def state(self) -> int | None:
        """The current state (``None`` before :meth:`reset`)."""
        return self._state

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[int, dict]:
        """Start the episode at a uniform start state, or at ``options={"state": ...}``.

        Parameters
        ----------
        seed : int, optional
            Reseed the generator first.
        options : dict, optional
            ``{"state": id}`` (a :class:`~polhom_logic.domain.GridWorld` also takes ``(x, y, o[, floor])``).

        Returns
        -------
        obs : int
            The state id.
        info : dict
            ``{"state": ...}`` (a grid world's ``(floor, x, y, o, status)``).
        """
        if seed is not None:
            self.seed_generator(np.random.default_rng(seed))
        start = (options or {}).get("state")
        m = self.model
        if start is None:
            if self._rng is None:
                raise ParameterError("reset: this episode has no random generator yet; pass seed= (every random "
                                     "choice flows from an explicit seed), or options={'state': ...}")
            s = int(m.start_states[self._rng.integers(len(m.start_states))])
        else:
            s = m._start_from(start)
        self._state, self._t = s, 0
        return s, m._info(s)

    def step(self, action: int) -> tuple[int, float, bool, bool, dict]:
        """Take action number ``action``.

        Stochastic outcomes come from uniforms drawn from the episode's generator in
        blocks of 4,096 (deterministic models draw nothing).

        Parameters
        ----------
        action : int

        Returns
        -------
        tuple
            ``(obs, reward, terminated, truncated, info)``.
        """
        s, m = self._state, self.model
        if s is None:
            raise ParameterError("step() called before reset()")
        if not isinstance(action, (int, np.integer)) or not 0 <= action < m.n_actions:
            raise ParameterError(f"action: expected an int 0..{m.n_actions - 1} ({', '.join(m.action_names)}), "
                                 f"got {action!r}")
        tables = m.__dict__.get("_step_tables")
        if tables is None:
            tables = m.__dict__["_step_tables"] = (m.next_state.tolist(), m.reward.tolist(), m.done.tolist(),
                                                   m.cum_prob.tolist())
        nxt, rew, done, cum = tables
        k = 0
        if m.stochastic:
            if self._rng is None:
                raise ParameterError("step: a stochastic model's outcomes need a generator; pass seed= to the episode")
            if self._u_i >= len(self._u_buf):
                self._u_buf, self._u_i = self._rng.random(4096).tolist(), 0
            u = self._u_buf[self._u_i]
            self._u_i += 1
            k = draw_outcome(cum[s][action], u)
        s2 = nxt[s][action][k]
        term = done[s][action][k]
        trunc = self._tick() and not term
        self._state = s2
        return s2, rew[s][action][k], term, trunc, m._info(s2)

    def idle(self) -> tuple[int, float, bool, bool, dict]:
        """Let one step pass where the agent is (an action the task does not have).

        Returns
        -------
        tuple
            :meth:`step`'s tuple, with the model's ``step_reward`` and the truncation counted
            as for any step.
        """
        s = self._state
        if s is None:
            raise ParameterError("idle() called before reset()")
        return s, float(self.model.step_reward), False, bool(self._tick()), self.model._info(s)

    def _tick(self) -> bool:
        """Count a step; whether the episode has now reached its step limit."""
        self._t += 1
        return self.max_episode_steps is not None and self._t >= self.max_episode_steps
