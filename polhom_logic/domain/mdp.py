"""Any tabular MDP with named state attributes: the interface every stage takes.

The pipeline needs little of a domain: integer states and actions, an explicit model
(for each state and action up to ``K`` outcomes: next state, probability, reward,
whether the episode ends), the names of the actions, where episodes start, which
states are goals, and a table of named raw attributes per state that the feature
grammar reads. :class:`MDP` states that as a :class:`typing.Protocol`;
:class:`TabularMDP` is the general implementation and
:class:`~polhom_logic.domain.GridWorld` (the thesis' grid worlds) another one.

A :class:`TabularMDP` is built from

* arrays (:meth:`TabularMDP.from_arrays`),
* a Gymnasium environment with discrete spaces and a ``P`` model — the toy-text
  ones: Taxi, FrozenLake (also on generated random maps), CliffWalking
  (:meth:`TabularMDP.from_gymnasium`),
* a networkx graph whose nodes carry attribute dicts and whose edges carry an
  ``action``, a ``prob`` and a ``reward`` (:meth:`TabularMDP.from_networkx`).

A task is a *goal binding*: a dict of attribute values, ``{"row": 0, "col": 4}``;
:meth:`TabularMDP.with_goal` makes the states where it holds goals (terminal,
absorbing). The binding is what features read as ``goal_row``, ``goal_col``
(:func:`polhom_logic.features.observe.observations`).

Examples
--------
A corridor of four cells, the goal at the east end:

>>> import numpy as np
>>> nxt = np.array([[[max(s - 1, 0)], [min(s + 1, 3)]] for s in range(4)])
>>> mdp = TabularMDP.from_arrays(nxt, reward=-1.0, attributes={"pos": np.arange(4)},
...                              action_names=["WEST", "EAST"], name="corridor").with_goal({"pos": 3})
>>> mdp
TabularMDP('corridor', goal {'pos': 3}, 4 states, 2 actions, deterministic)
>>> mdp.goal_mask.tolist(), mdp.start_states.tolist()
([False, False, False, True], [0, 1, 2])
>>> from polhom_logic.learning import value_iteration
>>> [round(v, 4) for v in value_iteration(mdp, gamma=0.5).v.tolist()]
[-1.75, -1.5, -1.0, 0.0]
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Callable, Protocol, runtime_checkable

import numpy as np

from ..exceptions import ParameterError

__all__ = ["MDP", "TabularMDP", "TabularModel", "check_mdp", "MODEL_ATTRIBUTES", "binding_mask", "draw_outcome",
           "terminal_states", "blocked_attributes", "parse_binding", "gymnasium_mdp", "DomainHooks", "register_domain",
           "domain_of", "rebuild_mdp", "domain_bindings", "domain_observations"]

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
    initial action value). :class:`TabularMDP` and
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


@dataclass(frozen=True)
class DomainHooks:
    """What a domain adds to the generic pipeline, registered with :func:`register_domain`.

    The stages after the domain read a policy graph's MDP, its goal bindings and its
    observations through these hooks, never by importing a domain's modules.

    Parameters
    ----------
    name : str
    claims : callable
        ``claims(graph_attributes) -> bool``: whether a policy graph's attributes (``graph.graph``) are this domain's.
    rebuild : callable
        ``rebuild(graph) -> MDP``: the MDP the policy graph embeds.
    bindings : callable, optional
        ``bindings(graph, kind) -> list of dict``: every goal binding of a kind in the graph's world.
    observe : callable, optional
        ``observe(attributes, goal) -> dict or None``: the observations of many states when the
        domain's derived observations apply to this goal (``None``: they do not).
    observe_one : callable, optional
        The same for one state's scalar attributes.
    upgrade : callable, optional
        ``upgrade(graph, attributes, goal) -> (attributes, goal)``: what a file of an older version lacks.

    Examples
    --------
    >>> [d.name for d in _DOMAINS]
    ['tabular', 'grid']
    """

    name: str
    claims: Callable
    rebuild: Callable
    bindings: Callable | None = None
    observe: Callable | None = None
    observe_one: Callable | None = None
    upgrade: Callable | None = None


_DOMAINS: list = []


def register_domain(hooks: DomainHooks) -> None:
    """Add a domain's hooks (a later registration of the same name replaces it).

    Parameters
    ----------
    hooks : DomainHooks

    Examples
    --------
    >>> register_domain(DomainHooks("tabular", _DOMAINS[0].claims, _DOMAINS[0].rebuild))
    >>> [d.name for d in _DOMAINS]
    ['tabular', 'grid']
    """
    for i, d in enumerate(_DOMAINS):
        if d.name == hooks.name:
            _DOMAINS[i] = hooks
            return
    _DOMAINS.append(hooks)


def domain_of(meta: dict) -> DomainHooks | None:
    """The registered domain whose policy graphs have these graph attributes (``None``: none claims them).

    Parameters
    ----------
    meta : dict
        A policy graph's ``graph.graph``.

    Returns
    -------
    DomainHooks or None

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> domain_of(load_reach_door_policies()[0].graph).name
    'grid'
    """
    return next((d for d in _DOMAINS if d.claims(meta)), None)


def rebuild_mdp(graph):
    """The MDP a policy graph embeds, rebuilt by the domain that claims it.

    Parameters
    ----------
    graph : networkx.MultiDiGraph

    Returns
    -------
    MDP

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> rebuild_mdp(load_reach_door_policies()[0]).n_states
    846
    """
    d = domain_of(graph.graph)
    if d is None:
        raise ParameterError("graph: expected a policy graph that embeds its world (a map in 'map_text' or a model "
                             "in 'mdp'), got neither")
    return d.rebuild(graph)


def domain_bindings(graph, kind: str) -> list:
    """Every goal binding of ``kind`` in a policy graph's world, as its domain lists them (``[]``: none).

    Parameters
    ----------
    graph : networkx.MultiDiGraph
    kind : str

    Returns
    -------
    list of dict

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> [b["index"] for b in domain_bindings(load_reach_door_policies()[0], "door")]
    [0, 1]
    """
    d = domain_of(graph.graph)
    return [] if d is None or d.bindings is None else d.bindings(graph, kind)


def domain_observations(attributes: dict, goal, *, one: bool = False):
    """A registered domain's derived observations of ``(s, G)``, or ``None`` when no domain's apply.

    Parameters
    ----------
    attributes : dict
        Raw attributes of many states (arrays), or of one state (scalars) with ``one=True``.
    goal : dict
    one : bool

    Returns
    -------
    dict or None

    Examples
    --------
    >>> domain_observations({"row": np.array([0])}, {"row": 1}) is None
    True
    """
    for d in _DOMAINS:
        fn = d.observe_one if one else d.observe
        if fn is not None:
            out = fn(attributes, goal)
            if out is not None:
                return out
    return None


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


def gymnasium_mdp(spec: str, *, actions=None, blocked: bool = False) -> TabularMDP:
    """The MDP of a registered Gymnasium environment id (``"Taxi-v4"``, ``"gym:FrozenLake-v1"``).

    Parameters
    ----------
    spec : str
        An environment id, optionally prefixed ``gym:``.
    actions : sequence of int or str, optional
        Keep only these actions (numbers, or the names :meth:`TabularMDP.from_gymnasium` gives).
    blocked : bool
        Add :func:`blocked_attributes`.

    Returns
    -------
    TabularMDP

    Examples
    --------
    >>> lake = gymnasium_mdp("gym:FrozenLake-v1")
    >>> lake.n_states, lake.stochastic, sorted(lake.attributes)
    (16, True, ['col', 'row', 'tile'])
    """
    try:
        import gymnasium as gym
    except ImportError:
        raise ParameterError(f"{spec}: a Gymnasium environment needs Gymnasium: pip install 'polhom_logic[gym]'") from None
    env_id = spec[4:] if spec.startswith("gym:") else spec
    if env_id not in gym.registry:
        near = sorted(k for k in gym.registry if k.split("-")[0].lower() == env_id.split("-")[0].lower())
        raise ParameterError(f"{spec}: not a registered Gymnasium environment id"
                             + (f" (did you mean {', '.join(near)}?)" if near else ""))
    env = gym.make(env_id)
    keep = None
    if actions is not None:
        names = _GYM_ACTIONS.get(type(env.unwrapped).__name__, [])
        keep = []
        for a in actions:
            a = str(a).strip()
            if a.isdigit():
                keep.append(int(a))
            elif a.upper() in names:
                keep.append(names.index(a.upper()))
            else:
                raise ParameterError(f"actions: expected action numbers or names ({', '.join(names) or 'numbers only'}), "
                                     f"got {a!r}")
    mdp = TabularMDP.from_gymnasium(env, actions=keep)
    return mdp.with_attributes(blocked_attributes(mdp)) if blocked else mdp


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_)) and np.isfinite(v)


class TabularModel:
    """What an explicit model gives for free: cumulative outcome probabilities, the kernels' arrays,
    Gymnasium's ``P``, and ``reset`` / ``step`` over integer state ids.

    A subclass sets ``next_state, prob, reward, done, start_states, goal_mask``,
    ``stochastic`` and ``attributes``; :class:`TabularMDP` and
    :class:`~polhom_logic.domain.GridWorld` share these methods.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> w = GridWorld("e1_two_rooms")
    >>> w.reset(seed=0)[0] in set(w.start_states.tolist())
    True
    """

    max_episode_steps: int | None = None
    _rng: np.random.Generator | None = None
    _u_buf: list = []
    _u_i = 0
    _state: int | None = None
    _t = 0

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

    # ------------------------------------------------------------------ Gymnasium API
    def _start_from(self, start) -> int:
        if not isinstance(start, (int, np.integer)) or not 0 <= start < self.n_states:
            raise ParameterError(f"options['state']: expected a state id 0..{self.n_states - 1}, got {start!r}")
        return int(start)

    def _info(self, s: int) -> dict:
        return {"state": s}

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[int, dict]:
        """Start an episode (at a uniform start state, or ``options={"state": id}``); returns ``(obs, info)``."""
        if seed is not None:
            self.seed_generator(np.random.default_rng(seed))
        if self._rng is None:
            raise ParameterError("reset: this model has no random generator yet; pass seed= (every random choice "
                                 "flows from an explicit seed)")
        start = (options or {}).get("state")
        s = int(self.start_states[self._rng.integers(len(self.start_states))]) if start is None else self._start_from(start)
        self._state, self._t = s, 0
        return s, self._info(s)

    def step(self, action: int) -> tuple[int, float, bool, bool, dict]:
        """Take action number ``action``; returns ``(obs, reward, terminated, truncated, info)``.

        Stochastic outcomes come from uniforms drawn from the model's generator in
        blocks of 4,096 (deterministic models draw nothing).
        """
        s = self._state
        if s is None:
            raise ParameterError("step() called before reset()")
        if not isinstance(action, (int, np.integer)) or not 0 <= action < self.n_actions:
            raise ParameterError(f"action: expected an int 0..{self.n_actions - 1} ({', '.join(self.action_names)}), "
                                 f"got {action!r}")
        tables = self.__dict__.get("_step_tables")
        if tables is None:
            tables = self.__dict__["_step_tables"] = (self.next_state.tolist(), self.reward.tolist(), self.done.tolist(),
                                                      self.cum_prob.tolist())
        nxt, rew, done, cum = tables
        k = 0
        if self.stochastic:
            if self._u_i >= len(self._u_buf):
                self._u_buf, self._u_i = self._rng.random(4096).tolist(), 0
            u = self._u_buf[self._u_i]
            self._u_i += 1
            k = draw_outcome(cum[s][action], u)
        s2 = nxt[s][action][k]
        term = done[s][action][k]
        self._t += 1
        trunc = self.max_episode_steps is not None and self._t >= self.max_episode_steps and not term
        self._state = s2
        return s2, rew[s][action][k], term, trunc, self._info(s2)

    def seed_generator(self, rng: np.random.Generator) -> None:
        """Draw this model's random outcomes and starts from ``rng`` from now on (e.g. a Gymnasium env's ``np_random``)."""
        self._rng = rng
        self._u_buf, self._u_i = [], 0

    @property
    def generator(self) -> np.random.Generator | None:
        """The generator outcomes and starts are drawn from (``None`` until :meth:`reset` is given a seed)."""
        return self._rng

    @property
    def state(self) -> int | None:
        """The current episode's state (``None`` before :meth:`reset`)."""
        return self._state

    def idle(self) -> tuple[int, float, bool, bool, dict]:
        """Let one step pass where the agent is (an action the task does not have): ``step``'s tuple, with
        the model's ``step_reward`` and the episode's truncation counted as for any step."""
        s = self._state
        if s is None:
            raise ParameterError("idle() called before reset()")
        self._t += 1
        trunc = self.max_episode_steps is not None and self._t >= self.max_episode_steps
        return s, float(self.step_reward), False, bool(trunc), self._info(s)


class TabularMDP(TabularModel):
    """A tabular MDP with an explicit model and named raw state attributes.

    Parameters
    ----------
    next_state : array_like of int, shape (n_states, n_actions, K)
        Outcome ``k`` of action ``a`` in state ``s``.
    prob : array_like of float, same shape
        Its probability; each ``prob[s, a]`` sums to 1.
    reward : array_like of float, same shape
    done : array_like of bool, same shape
        Whether the outcome ends the episode.
    attributes : dict of array_like
        Raw attribute name to one int or float per state.
    action_names : list of str, optional
        Default ``a0, a1, ...``.
    start_states : array_like of int, optional
        Where episodes start (default: every state that is not terminal).
    goal : dict, optional
        The goal binding; its states become goals (see :meth:`with_goal`).
    name : str
    step_reward, goal_reward : float, optional
        The reward of an ordinary step (default: the most common reward of outcomes
        that do not end the episode) and an upper bound on a return (default: the
        largest reward of any outcome, at least 0).
    source : dict, optional
        Where the model came from (``{"gym": "Taxi-v3"}``), recorded in policy files.
    describe_attributes : sequence of str, optional
        The attributes that describe a state to a person (default: the first four).

    Attributes
    ----------
    goal_mask : ndarray of bool
        Goal states (terminal and absorbing).
    terminal_mask : ndarray of bool
        States where every outcome of every action stays put and ends the episode
        (goals, and ends such as FrozenLake's holes).

    Examples
    --------
    >>> mdp = TabularMDP([[[1], [0]], [[1], [1]]], done=[[[True], [False]], [[True], [True]]],
    ...                  attributes={"i": [0, 1]}, action_names=["GO", "STAY"])
    >>> mdp.n_states, mdp.n_actions, mdp.terminal_mask.tolist(), mdp.start_states.tolist()
    (2, 2, [False, True], [0])
    >>> TabularMDP([[[5]]], attributes={})
    Traceback (most recent call last):
    ...
    polhom_logic.exceptions.ParameterError: next_state: expected state ids 0..0, got 5 (state 0, action 0, outcome 0)
    """

    def __init__(self, next_state, prob=None, reward=0.0, done=False, *, attributes: dict,
                 action_names=None, start_states=None, goal: dict | None = None, name: str = "mdp",
                 step_reward: float | None = None, goal_reward: float | None = None, source: dict | None = None,
                 describe_attributes=None):
        nxt = _int_array(next_state, "next_state")
        if nxt.ndim == 2:
            nxt = nxt[:, :, None]
        if nxt.ndim != 3 or nxt.shape[0] < 1 or nxt.shape[1] < 1:
            raise ParameterError(f"next_state: expected an array of shape (n_states, n_actions, K), got shape {nxt.shape}")
        S, A, K = nxt.shape
        prob = np.ones((S, A, K)) if prob is None and K == 1 else prob
        if prob is None:
            raise ParameterError(f"prob: expected probabilities of shape {nxt.shape} (needed when K = {K} > 1)")
        prob = _float_array(prob, "prob", nxt.shape)
        reward = _float_array(reward, "reward", nxt.shape)
        done = np.broadcast_to(np.asarray(done, dtype=bool), nxt.shape).copy() if _shape_ok(done, nxt.shape, "done") else None
        bad = np.argwhere((nxt < 0) | (nxt >= S))
        if len(bad):
            s, a, k = bad[0]
            raise ParameterError(f"next_state: expected state ids 0..{S - 1}, got {nxt[s, a, k]} "
                                 f"(state {s}, action {a}, outcome {k})")
        if (prob < 0).any():
            s, a, k = np.argwhere(prob < 0)[0]
            raise ParameterError(f"prob: expected probabilities >= 0, got {prob[s, a, k]} (state {s}, action {a}, outcome {k})")
        sums = prob.sum(axis=2)
        bad = np.argwhere(np.abs(sums - 1.0) > 1e-9)
        if len(bad):
            s, a = bad[0]
            raise ParameterError(f"prob: expected the outcomes of each state and action to sum to 1, got {sums[s, a]:g} "
                                 f"(state {s}, action {a})")
        # outcomes in one canonical order (used ones first, by next state, then reward): the same model gives
        # the same arrays however it was built, so the same seed draws the same outcomes
        order = np.lexsort((reward, nxt, prob <= 0), axis=2) if K > 1 else None
        if order is not None:
            nxt, prob, reward, done = (np.take_along_axis(x, order, axis=2) for x in (nxt, prob, reward, done))
        if K < 3:       # the compiled kernels draw among at least three outcome slots
            pad = ((0, 0), (0, 0), (0, 3 - K))
            self_loop = np.repeat(np.arange(S)[:, None, None], A, axis=1)
            nxt = np.concatenate([nxt, np.repeat(self_loop, 3 - K, axis=2)], axis=2)
            prob, reward, done = np.pad(prob, pad), np.pad(reward, pad), np.pad(done, pad)
        self.next_state, self.prob, self.reward, self.done = nxt, prob, reward, done
        self.attributes = _attribute_table(attributes, S)
        names = [f"a{i}" for i in range(A)] if action_names is None else [str(n) for n in action_names]
        if len(names) != A or len(set(names)) != A:
            raise ParameterError(f"action_names: expected {A} distinct names, got {list(action_names)!r:.120}")
        self.action_names = names
        self.actions = tuple(range(A))
        self.name = str(name)
        self.source = dict(source or {})
        live = prob > 0
        stays = np.all(~live | ((nxt == np.arange(S)[:, None, None]) & done), axis=(1, 2))
        self.goal = dict(goal) if goal else {}
        self.goal_mask = binding_mask(self.attributes, self.goal) if self.goal else np.zeros(S, dtype=bool)
        self._terminal = stays | self.goal_mask
        if start_states is None:
            starts = np.flatnonzero(~self._terminal)
        else:
            starts = np.unique(_int_array(start_states, "start_states").ravel())
            if len(starts) and (starts.min() < 0 or starts.max() >= S):
                raise ParameterError(f"start_states: expected state ids 0..{S - 1}, got {starts.tolist()!r:.80}")
            starts = starts[~self._terminal[starts]]
        if len(starts) == 0:
            raise ParameterError(f"start_states: expected at least one start state that is not terminal "
                                 f"(a goal or an absorbing end), got none in {self.name!r}")
        self.start_states = starts.astype(np.int64)
        self.stochastic = bool(((prob > 0) & (prob < 1)).any())
        live_rewards = reward[live & ~done]
        self.step_reward = float(Counter(live_rewards.tolist()).most_common(1)[0][0]) if step_reward is None and live_rewards.size \
            else float(step_reward or 0.0)
        self.goal_reward = float(max(0.0, reward[live].max())) if goal_reward is None else float(goal_reward)
        desc = list(describe_attributes) if describe_attributes is not None else list(self.attributes)[:4]
        unknown = [k for k in desc if k not in self.attributes]
        if unknown:
            raise ParameterError(f"describe_attributes: names {', '.join(map(repr, unknown))}, which the states do not "
                                 f"have (they have: {', '.join(self.attributes)})")
        self.describe_attributes = tuple(desc)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_arrays(cls, next_state, prob=None, reward=0.0, done=False, *, attributes: dict, **kw) -> TabularMDP:
        """An MDP from its arrays (the constructor's arguments; ``prob`` may be left out when every action has one outcome).

        Parameters
        ----------
        next_state, prob, reward, done : array_like
            Shapes ``(S, A, K)`` (``(S, A)`` for one outcome); ``reward`` and ``done``
            may be scalars.
        attributes : dict
        **kw
            ``action_names``, ``start_states``, ``goal``, ``name``, ``step_reward``, ``goal_reward``.

        Returns
        -------
        TabularMDP

        Examples
        --------
        >>> mdp = TabularMDP.from_arrays([[1, 0], [1, 1]], attributes={"i": [0, 1]}, goal={"i": 1})
        >>> mdp.goal_mask.tolist(), mdp.next_state.shape
        ([False, True], (2, 2, 3))
        """
        return cls(next_state, prob, reward, done, attributes=attributes, **kw)

    @classmethod
    def from_gymnasium(cls, env, *, attributes=None, actions=None, goal: dict | None = None, name: str | None = None,
                       **kw) -> TabularMDP:
        """The MDP of a Gymnasium environment with discrete spaces and a ``P`` model (the toy-text ones).

        Parameters
        ----------
        env : gymnasium.Env
            Wrapped or not; its ``unwrapped.P[s][a]`` lists ``(prob, next_state, reward, terminated)``.
        attributes : dict, callable or None
            The raw attributes: a dict of arrays, or a function of a state id returning
            a dict of numbers. By default Taxi's decoded ``taxi_row, taxi_col,
            passenger, destination``, and ``row, col`` on grid maps (FrozenLake,
            CliffWalking; FrozenLake adds ``tile``, the map letter's code: ``S F H G``
            as 0 1 2 3), else ``state``.
        actions : sequence of int, optional
            Keep only these actions (for example Taxi's four moves).
        goal : dict, optional
            A goal binding (:meth:`with_goal`); by default the environment's own ends.
        name : str, optional
            Default: the environment's id.
        **kw
            Passed to the constructor (``start_states``, ``step_reward``, ``goal_reward``, ...).

        Returns
        -------
        TabularMDP

        Examples
        --------
        >>> import gymnasium as gym
        >>> taxi = TabularMDP.from_gymnasium(gym.make("Taxi-v4"), actions=[0, 1, 2, 3])
        >>> taxi.n_states, taxi.action_names, sorted(taxi.attributes)
        (500, ['SOUTH', 'NORTH', 'EAST', 'WEST'], ['destination', 'passenger', 'taxi_col', 'taxi_row'])
        """
        u = getattr(env, "unwrapped", env)
        obs_n = getattr(getattr(u, "observation_space", None), "n", None)
        act_n = getattr(getattr(u, "action_space", None), "n", None)
        P = getattr(u, "P", None)
        if obs_n is None or act_n is None or not isinstance(P, dict):
            raise ParameterError(f"env: expected a Gymnasium environment with Discrete observation and action spaces "
                                 f"and a model P[s][a] = [(prob, next_state, reward, terminated)] (the toy-text ones: "
                                 f"Taxi, FrozenLake, CliffWalking), got {type(u).__name__}")
        S, A = int(obs_n), int(act_n)
        keep = list(range(A)) if actions is None else [int(a) for a in actions]
        if not keep or any(not 0 <= a < A for a in keep) or len(set(keep)) != len(keep):
            raise ParameterError(f"actions: expected distinct action numbers 0..{A - 1}, got {actions!r}")
        K = max((len(P[s][a]) for s in range(S) for a in keep), default=1)
        nxt = np.repeat(np.arange(S)[:, None, None], len(keep), axis=1).repeat(K, axis=2)
        prob, rew = np.zeros(nxt.shape), np.zeros(nxt.shape)
        done = np.zeros(nxt.shape, dtype=bool)
        for s in range(S):
            for j, a in enumerate(keep):
                merged: dict = {}
                for p, s2, r, term in P[s][a]:
                    key = (int(s2), float(r), bool(term))
                    merged[key] = merged.get(key, 0.0) + float(p)
                for k, ((s2, r, term), p) in enumerate(merged.items()):
                    nxt[s, j, k], prob[s, j, k], rew[s, j, k], done[s, j, k] = s2, p, r, term
        spec_id = getattr(getattr(env, "spec", None), "id", None) or type(u).__name__
        starts = kw.pop("start_states", None)
        if starts is None and getattr(u, "initial_state_distrib", None) is not None:
            starts = np.flatnonzero(np.asarray(u.initial_state_distrib) > 0)
        names = _GYM_ACTIONS.get(type(u).__name__, [f"a{i}" for i in range(A)])
        mdp = cls(nxt, prob, rew, done, attributes=_gym_attributes(u, S, attributes), name=name or spec_id,
                  action_names=[names[a] for a in keep], start_states=starts,
                  source={"gym": spec_id, "actions": keep}, **kw)
        return mdp.with_goal(goal) if goal else mdp

    @classmethod
    def from_networkx(cls, G, *, start_states=None, goal: dict | None = None, name: str | None = None,
                      **kw) -> TabularMDP:
        """The MDP a networkx graph describes.

        Nodes are states (numbered in ``G``'s node order) whose attribute dicts are the
        raw attributes (numbers; every node the same names). An edge ``u -> v`` is an
        outcome of an action in ``u``: data ``action`` (a name), ``prob`` (default 1),
        ``reward`` (default 0) and ``done`` (default: whether ``v`` has no out-edges).
        A node without out-edges is terminal; every other node must have every action.
        Actions are numbered in the order ``action_names`` gives (default: as first met
        on ``G``'s edges).

        Parameters
        ----------
        G : networkx.DiGraph or networkx.MultiDiGraph
        start_states : list of nodes, optional
        goal : dict, optional
        name : str, optional
        **kw
            ``action_names`` (the actions' order), and what the constructor takes.

        Returns
        -------
        TabularMDP

        Examples
        --------
        >>> import networkx as nx
        >>> G = nx.MultiDiGraph()
        >>> G.add_nodes_from([("a", {"pos": 0}), ("b", {"pos": 1})])
        >>> G.add_edge("a", "b", action="go", reward=-1.0)
        0
        >>> G.add_edge("a", "a", action="stay", reward=-1.0)
        0
        >>> TabularMDP.from_networkx(G, goal={"pos": 1}).next_state[0, :, 0].tolist()
        [1, 0]
        """
        nodes = list(G.nodes)
        if not nodes:
            raise ParameterError("G: expected a graph with at least one node, got an empty graph")
        index = {v: i for i, v in enumerate(nodes)}
        acts: list = []
        out: dict = {}
        for u, v, d in G.edges(data=True):
            if "action" not in d:
                raise ParameterError(f"G: expected every edge to carry 'action', got edge {u!r} -> {v!r} with {sorted(d)}")
            a = str(d["action"])
            if a not in acts:
                acts.append(a)
            out.setdefault((index[u], a), []).append((index[v], float(d.get("prob", 1.0)), float(d.get("reward", 0.0)),
                                                      d.get("done")))
        order = kw.pop("action_names", None)
        if order is not None:
            if sorted(map(str, order)) != sorted(acts):
                raise ParameterError(f"action_names: expected the actions on G's edges ({', '.join(sorted(acts))}), "
                                     f"got {list(order)!r:.120}")
            acts = [str(a) for a in order]
        S, A = len(nodes), max(len(acts), 1)
        K = max((len(o) for o in out.values()), default=1)
        nxt = np.repeat(np.arange(S)[:, None, None], A, axis=1).repeat(K, axis=2)
        prob, rew = np.zeros(nxt.shape), np.zeros(nxt.shape)
        done = np.zeros(nxt.shape, dtype=bool)
        has_out = {s for s, _ in out}
        for i, v in enumerate(nodes):
            for j, a in enumerate(acts):
                outs = out.get((i, a))
                if outs is None:
                    if i in has_out:
                        raise ParameterError(f"G: node {v!r} has no edge for action {a!r}; every node with out-edges "
                                             f"needs every action ({', '.join(acts)})")
                    prob[i, j, 0], done[i, j, 0] = 1.0, True         # a node without out-edges: terminal
                    continue
                for k, (s2, p, r, dn) in enumerate(outs):
                    nxt[i, j, k], prob[i, j, k], rew[i, j, k] = s2, p, r
                    done[i, j, k] = (s2 not in has_out) if dn is None else bool(dn)
        names = list(dict.fromkeys(k for _, d in G.nodes(data=True) for k in d))      # as first met
        attrs = {}
        for k in names:
            missing = [v for v in nodes if k not in G.nodes[v]]
            if missing:
                raise ParameterError(f"G: expected every node to carry attribute {k!r}, got node {missing[0]!r} without it")
            attrs[k] = [G.nodes[v][k] for v in nodes]
        if start_states is not None:
            unknown = [v for v in start_states if v not in index]
            if unknown:
                raise ParameterError(f"start_states: expected nodes of G, got {unknown[0]!r}")
            start_states = [index[v] for v in start_states]
        return cls(nxt, prob, rew, done, attributes=attrs, action_names=acts or ["a0"], start_states=start_states,
                   goal=goal, name=name or G.graph.get("name") or "graph", **kw)

    # ------------------------------------------------------------------ derived MDPs
    def with_goal(self, goal: dict, *, goal_reward: float | None = None, step_reward: float | None = None,
                  name: str | None = None) -> TabularMDP:
        """The task "reach a state where ``goal`` holds": those states become goals, terminal and absorbing.

        Parameters
        ----------
        goal : dict
            Attribute name to value.
        goal_reward : float, optional
            Added to the reward of every outcome that enters a goal state (default 0).
        step_reward : float, optional
            When given, every reward becomes this value (plus ``goal_reward`` on entering a goal).
        name : str, optional

        Returns
        -------
        TabularMDP

        Examples
        --------
        >>> mdp = TabularMDP.from_arrays([[1, 0], [2, 0], [2, 1]], reward=-1.0, attributes={"i": [0, 1, 2]})
        >>> g = mdp.with_goal({"i": 2}, goal_reward=10.0)
        >>> float(g.reward[1, 0, 0]), bool(g.done[1, 0, 0]), g.next_state[2, :, 0].tolist()
        (9.0, True, [2, 2])
        """
        if self.goal:
            raise ParameterError(f"goal: {self.name!r} already has the goal {self.goal}; give with_goal the MDP without one")
        mask = binding_mask(self.attributes, goal)
        if not mask.any():
            raise ParameterError(f"goal: no state of {self.name!r} has {goal!r}")
        S, A, K = self.next_state.shape
        nxt, prob, rew = self.next_state.copy(), self.prob.copy(), self.reward.copy()
        if step_reward is not None:
            rew[:] = float(step_reward)
        entering = mask[nxt] & (prob > 0)
        rew = np.where(entering, rew + float(goal_reward or 0.0), rew)
        done = self.done | entering
        nxt[mask] = np.arange(S)[mask][:, None, None]
        prob[mask], rew[mask], done[mask] = 0.0, 0.0, True
        prob[mask, :, 0] = 1.0
        starts = self.start_states[~mask[self.start_states]]
        gr = None if goal_reward is None and self.goal_reward == 0 else max(self.goal_reward, float(rew.max()))
        return self._derived((nxt, prob, rew, done), start_states=starts if len(starts) else None, goal=goal,
                             name=name or self.name, goal_reward=gr,
                             step_reward=self.step_reward if step_reward is None else step_reward)

    def with_attributes(self, extra: dict) -> TabularMDP:
        """The same MDP with more raw attributes (for example :func:`blocked_attributes`).

        Parameters
        ----------
        extra : dict of array_like
            Name to one number per state; a name already there is replaced.

        Returns
        -------
        TabularMDP

        Examples
        --------
        >>> mdp = TabularMDP.from_arrays([[1], [1]], attributes={"i": [0, 1]}).with_attributes({"odd": [0, 1]})
        >>> list(mdp.attributes)
        ['i', 'odd']
        """
        return self._derived(attributes={**self.attributes, **extra})

    def restrict(self, states, *, attributes=None, name: str | None = None) -> TabularMDP:
        """The MDP over a subset of states closed under the model (renumbered in order).

        Parameters
        ----------
        states : array_like of bool or int
            A mask over the states or their ids.
        attributes : sequence of str, optional
            Keep only these raw attributes.
        name : str, optional

        Returns
        -------
        TabularMDP

        Examples
        --------
        >>> mdp = TabularMDP.from_arrays([[0], [2], [1]], attributes={"i": [0, 1, 2]})
        >>> mdp.restrict([1, 2]).attributes["i"].tolist()
        [1, 2]
        >>> mdp.restrict([1])
        Traceback (most recent call last):
        ...
        polhom_logic.exceptions.ParameterError: states: expected a set closed under the model, but state 1 (action a0) leads to state 2, outside it
        """
        sel = np.asarray(states)
        keep = np.flatnonzero(sel) if sel.dtype == bool else np.unique(sel.astype(np.int64))
        if len(keep) == 0 or keep.min() < 0 or keep.max() >= self.n_states:
            raise ParameterError(f"states: expected a non-empty mask or state ids 0..{self.n_states - 1}")
        new = np.full(self.n_states, -1, dtype=np.int64)
        new[keep] = np.arange(len(keep))
        nxt = self.next_state[keep]
        leak = np.argwhere((new[nxt] < 0) & (self.prob[keep] > 0))
        if len(leak):
            i, a, k = leak[0]
            raise ParameterError(f"states: expected a set closed under the model, but state {keep[i]} "
                                 f"(action {self.action_names[a]}) leads to state {nxt[i, a, k]}, outside it")
        names = list(self.attributes) if attributes is None else list(attributes)
        unknown = [k for k in names if k not in self.attributes]
        if unknown:
            raise ParameterError(f"attributes: names {', '.join(map(repr, unknown))}, which the states do not have")
        starts = new[self.start_states]
        model = (np.where(self.prob[keep] > 0, new[nxt], np.arange(len(keep))[:, None, None]), self.prob[keep],
                 self.reward[keep], self.done[keep])
        return self._derived(model, attributes={k: self.attributes[k][keep] for k in names},
                             start_states=starts[starts >= 0], name=name or self.name,
                             describe_attributes=[k for k in self.describe_attributes if k in names] or None)

    def _derived(self, model=None, **changes) -> TabularMDP:
        """A new MDP like this one: ``model`` (next states, probabilities, rewards, ends) and ``changes`` replaced."""
        kw = dict(attributes=self.attributes, action_names=self.action_names, start_states=self.start_states,
                  goal=self.goal or None, name=self.name, step_reward=self.step_reward, goal_reward=self.goal_reward,
                  source=self.source, describe_attributes=self.describe_attributes)
        kw.update(changes)
        return TabularMDP(*(model or (self.next_state, self.prob, self.reward, self.done)), **kw)

    @property
    def terminal_mask(self) -> np.ndarray:
        return self._terminal

    # ------------------------------------------------------------------ policy files
    def policy_record(self) -> dict:
        """What a policy graph records of this MDP (its graph attributes), enough for :meth:`from_record`.

        Returns
        -------
        dict
            ``world`` (the name), ``stochastic``, ``task`` (``{"kind": "reach", "goal": ...}``),
            ``describe`` (the attributes that describe a state) and ``mdp``: the model as
            lists (``next_state, prob, reward, done`` trimmed to the outcomes used), the
            start states, the reward scale and the source.

        Examples
        --------
        >>> mdp = TabularMDP.from_arrays([[1, 0], [1, 1]], attributes={"i": [0, 1]}, goal={"i": 1}, name="two")
        >>> rec = mdp.policy_record()
        >>> rec["task"], rec["mdp"]["next_state"]
        ({'kind': 'reach', 'goal': {'i': 1}}, [[[1], [0]], [[1], [1]]])
        """
        K = max(1, int((self.prob > 0).sum(axis=2).max()))
        order = np.argsort(self.prob <= 0, axis=2, kind="stable")[:, :, :K]       # the used outcomes first

        def take(a):
            return np.take_along_axis(a, order, axis=2).tolist()
        return {"world": self.name, "stochastic": self.stochastic, "task": {"kind": "reach", "goal": dict(self.goal)},
                "describe": list(self.describe_attributes),
                "mdp": {"next_state": take(self.next_state), "prob": take(self.prob), "reward": take(self.reward),
                        "done": take(self.done), "start_states": self.start_states.tolist(),
                        "step_reward": self.step_reward, "goal_reward": self.goal_reward, "source": dict(self.source)}}

    @classmethod
    def from_record(cls, record: dict, attributes: dict, *, actions, goal: dict | None = None,
                    name: str = "mdp", describe=None) -> TabularMDP:
        """Rebuild an MDP from :meth:`policy_record`'s ``mdp`` part and the states' attributes.

        Parameters
        ----------
        record : dict
            The ``mdp`` graph attribute of a policy graph.
        attributes : dict
            The raw attributes of the states (a policy graph's node attributes).
        actions : list of str
        goal : dict, optional
        name : str
        describe : list of str, optional

        Returns
        -------
        TabularMDP

        Examples
        --------
        >>> mdp = TabularMDP.from_arrays([[1, 0], [1, 1]], attributes={"i": [0, 1]}, goal={"i": 1}, name="two")
        >>> rec = mdp.policy_record()
        >>> TabularMDP.from_record(rec["mdp"], {"i": [0, 1]}, actions=["a0", "a1"], goal={"i": 1}).goal_mask.tolist()
        [False, True]
        """
        if not isinstance(record, dict):
            raise ParameterError(f"mdp: expected an object with next_state, prob, reward, done, got {type(record).__name__}")
        missing = [k for k in ("next_state", "prob", "reward", "done") if k not in record]
        if missing:
            raise ParameterError(f"mdp: missing {', '.join(missing)}")
        return cls(record["next_state"], record["prob"], record["reward"], record["done"], attributes=attributes,
                   action_names=actions, start_states=record.get("start_states"), goal=goal or None, name=name,
                   step_reward=record.get("step_reward"), goal_reward=record.get("goal_reward"),
                   source=record.get("source"), describe_attributes=describe)

    def describe(self, s: int) -> str:
        """State ``s`` for a person: its :attr:`describe_attributes`, ``name value``."""
        return ", ".join(f"{k} {self.attributes[k][s].item()}" for k in self.describe_attributes)

    def __repr__(self) -> str:
        goal = f", goal {self.goal}" if self.goal else ""
        kind = "stochastic" if self.stochastic else "deterministic"
        return f"TabularMDP({self.name!r}{goal}, {self.n_states} states, {self.n_actions} actions, {kind})"


# ---------------------------------------------------------------------- helpers
_GYM_ACTIONS = {
    "TaxiEnv": ["SOUTH", "NORTH", "EAST", "WEST", "PICKUP", "DROPOFF"],
    "FrozenLakeEnv": ["LEFT", "DOWN", "RIGHT", "UP"],
    "CliffWalkingEnv": ["UP", "RIGHT", "DOWN", "LEFT"],
}


def _gym_attributes(u, S: int, attributes) -> dict:
    if isinstance(attributes, dict):
        return attributes
    if callable(attributes):
        rows = [attributes(s) for s in range(S)]
        if not all(isinstance(r, dict) for r in rows):
            raise ParameterError("attributes: expected the function to return a dict of numbers for every state")
        return {k: [r.get(k) for r in rows] for k in rows[0]}
    if attributes is not None:
        raise ParameterError(f"attributes: expected a dict of arrays, a function of a state id or None, "
                             f"got {type(attributes).__name__}")
    if hasattr(u, "decode") and type(u).__name__ == "TaxiEnv":
        rows = [tuple(u.decode(s)) for s in range(S)]
        return {k: [r[i] for r in rows] for i, k in enumerate(("taxi_row", "taxi_col", "passenger", "destination"))}
    ncol = getattr(u, "ncol", None) or (getattr(u, "shape", None) or (None, None))[1]
    if ncol:
        out = {"row": np.arange(S) // ncol, "col": np.arange(S) % ncol}
        desc = getattr(u, "desc", None)
        if desc is not None and type(u).__name__ == "FrozenLakeEnv":
            letters = np.asarray(desc).astype("U1").ravel()
            out["tile"] = np.array(["SFHG".index(c) for c in letters])
        return out
    return {"state": np.arange(S)}


def _int_array(x, name: str) -> np.ndarray:
    a = np.asarray(x)
    if a.dtype == bool or not (np.issubdtype(a.dtype, np.integer) or (np.issubdtype(a.dtype, np.floating)
                                                                      and np.all(np.mod(a, 1) == 0))):
        raise ParameterError(f"{name}: expected integer state ids, got an array of {a.dtype}")
    return a.astype(np.int64)


def _shape_ok(x, shape, name: str) -> bool:
    try:
        np.broadcast_to(np.asarray(x), shape)
    except ValueError:
        raise ParameterError(f"{name}: expected a scalar or an array of shape {shape}, got shape {np.shape(x)}") from None
    return True


def _float_array(x, name: str, shape) -> np.ndarray:
    _shape_ok(x, shape, name)
    a = np.asarray(x)
    if a.dtype == bool or not np.issubdtype(a.dtype, np.number):
        raise ParameterError(f"{name}: expected numbers, got an array of {a.dtype}")
    a = np.broadcast_to(a.astype(float), shape).copy()
    if not np.isfinite(a).all():
        raise ParameterError(f"{name}: expected finite numbers, got {a[~np.isfinite(a)][0]}")
    return a


def _attribute_table(attributes, S: int) -> dict:
    if not isinstance(attributes, dict):
        raise ParameterError(f"attributes: expected a dict of attribute name to one number per state, "
                             f"got {type(attributes).__name__}")
    out = {}
    for k, v in attributes.items():
        if not isinstance(k, str) or not k.isidentifier():
            raise ParameterError(f"attributes: expected identifier names, got {k!r}")
        try:
            a = np.asarray(v)
        except (TypeError, ValueError):
            raise ParameterError(f"attributes[{k!r}]: expected one number per state") from None
        if a.shape != (S,) or a.dtype == object or not (np.issubdtype(a.dtype, np.number) or a.dtype == bool):
            raise ParameterError(f"attributes[{k!r}]: expected {S} numbers (one per state), got "
                                 f"{'shape ' + str(a.shape) if a.shape != (S,) else 'values of type ' + str(a.dtype)}")
        if np.issubdtype(a.dtype, np.floating) and not np.isfinite(a).all():
            raise ParameterError(f"attributes[{k!r}]: expected finite numbers, got {a[~np.isfinite(a)][0]}")
        out[k] = a.astype(np.int64) if (a.dtype == bool or np.issubdtype(a.dtype, np.integer)) else a.astype(float)
    return out


def _rebuild_tabular(graph) -> TabularMDP:
    n = graph.number_of_nodes()
    skip = {"initiation", "termination", "goal", "q"}
    names = [k for k in graph.nodes[0] if k not in skip] if n else []
    attrs = {k: [graph.nodes[s][k] for s in range(n)] for k in names}
    return TabularMDP.from_record(graph.graph["mdp"], attrs, actions=graph.graph["actions"],
                                  goal=graph.graph.get("goal") or None, name=graph.graph.get("world", "mdp"),
                                  describe=graph.graph.get("describe"))


register_domain(DomainHooks("tabular", claims=lambda meta: "mdp" in meta, rebuild=_rebuild_tabular))
