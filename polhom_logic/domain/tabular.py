"""The general tabular MDP: an explicit model and a table of named raw state attributes.

:class:`TabularMDP` implements :class:`~polhom_logic.domain.mdp.MDP` and is built from

* arrays (:meth:`TabularMDP.from_arrays`),
* a Gymnasium environment with discrete spaces and a ``P`` model — the toy-text
  ones: Taxi, FrozenLake (also on generated random maps), CliffWalking
  (:meth:`TabularMDP.from_gymnasium`, :func:`~polhom_logic.domain.gymnasium.gymnasium_mdp` by id),
* a networkx graph whose nodes carry attribute dicts and whose edges carry an
  ``action``, a ``prob`` and a ``reward`` (:meth:`TabularMDP.from_networkx`).

:meth:`TabularMDP.with_goal` makes the states where a goal binding holds goals
(terminal, absorbing); the binding is what features read as ``goal_row``, ``goal_col``
(:func:`polhom_logic.features.observe.observations`). Policy files embed the model
(:meth:`TabularMDP.policy_record`), and the hooks registered here rebuild it.

Examples
--------
A corridor of four cells, the goal at the east end:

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

import numpy as np

from ..exceptions import ParameterError
from .graphs import networkx_model
from .gymnasium import gymnasium_model
from .mdp import TabularModel, binding_mask
from .registry import DomainHooks, register_domain

__all__ = ["TabularMDP"]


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
        model = gymnasium_model(env, actions=actions, attributes=attributes)
        starts = kw.pop("start_states", None)
        mdp = cls(*model["arrays"], attributes=model["attributes"], name=name or model["id"],
                  action_names=model["action_names"], start_states=model["start_states"] if starts is None else starts,
                  source={"gym": model["id"], "actions": model["actions"]}, **kw)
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
        model = networkx_model(G, action_names=kw.pop("action_names", None), start_states=start_states)
        return cls(*model["arrays"], attributes=model["attributes"], action_names=model["action_names"],
                   start_states=model["start_states"], goal=goal, name=name or G.graph.get("name") or "graph", **kw)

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

    @property
    def policy_id(self) -> str:
        """The name a policy of this MDP goes by: its name and goal, e.g. ``shop_stock10``.

        Examples
        --------
        >>> mdp = TabularMDP.from_arrays([[1, 0], [1, 1]], attributes={"i": [0, 1]}, name="two")
        >>> mdp.policy_id, mdp.with_goal({"i": 1}).policy_id
        ('two', 'two_i1')
        """
        label = "_".join(f"{k}{v}" for k, v in self.goal.items())
        return self.name if not label or self.name.endswith(label) else f"{self.name}_{label}"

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
                "policy_id": self.policy_id, "describe": list(self.describe_attributes),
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
