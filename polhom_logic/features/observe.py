"""Observations of ``(s, G)``: the raw attributes a grammar's base attributes read.

Features are functions of a raw state ``s`` and a goal binding ``G``. This module
turns the raw attributes of many states (from any MDP's ``attributes`` or a policy
graph) plus one goal binding into a dict of equal-length numpy arrays: every raw
attribute of the state, and ``goal_<name>`` for every number ``<name>`` of the goal
binding — on any MDP, a goal ``{"row": 0, "col": 4}`` gives ``goal_row`` and ``goal_col``.

A domain may derive more: the grid worlds, where a goal binds a cell ``x, y``, add the
nearest other door, the goal's rooms and the doorways to it
(:mod:`polhom_logic.domain.grid.observe`). Those come through the domain's registered
hooks (:func:`polhom_logic.domain.registry.domain_observations`); this stage imports no domain.

Examples
--------
>>> obs = observations({"row": np.array([0, 1]), "col": np.array([2, 3])}, {"row": 0, "col": 4})
>>> sorted(obs), obs["goal_col"].tolist()
(['col', 'goal_col', 'goal_row', 'row'], [4, 4])
>>> from polhom_logic.domain import GridWorld
>>> w = GridWorld("e1_four_rooms")
>>> obs = observations(w.attributes, {"x": 12, "y": 8, "floor": 0})
>>> s = w.state_id(14, 11, 2)
>>> int(obs["goal_x"][s]), int(obs["other_x"][s]), int(obs["other_y"][s])
(12, 8, 14)
"""

from __future__ import annotations

import networkx as nx
import numpy as np

from ..domain.registry import domain_observations, domain_of
from ..exceptions import GrammarError, ParameterError

__all__ = ["observations", "observe_one", "graph_observations", "missing_hint", "require_attributes"]


def missing_hint(name: str) -> str:
    """What to do when raw attribute ``name`` is missing from an observation (``""`` when nothing special).

    Parameters
    ----------
    name : str

    Returns
    -------
    str

    Examples
    --------
    >>> "'rooms'" in missing_hint("goal_room"), missing_hint("x")
    (True, '')
    """
    if name == "goal_room":
        return ("; goal_room needs the states' room_a, room_b (GridWorld.attributes has them) and, for one state, "
                "the goal binding's 'rooms' (door_binding and friends give them)")
    return ""


def require_attributes(g, names, what: str = "the observations") -> None:
    """Raise a located :class:`GrammarError` unless every raw attribute the grammar reads is among ``names``.

    Parameters
    ----------
    g : Grammar
    names : iterable of str
        The raw attributes on offer (an observation dict's keys, a policy file's attributes).
    what : str
        What supplies them, for the message.

    Examples
    --------
    >>> from polhom_logic.features import load_grammar
    >>> require_attributes(load_grammar("taxi"), ["taxi_row"], "the policy")
    Traceback (most recent call last):
    ...
    polhom_logic.exceptions.GrammarError: ...: attribute 'C' reads raw attribute 'taxi_col', which the policy does not supply (it has: taxi_row)
    """
    names = set(names)
    missing = [r for r in g.raw_attributes() if r not in names]
    if missing:
        attr = next(a for a in g.attributes.values() if missing[0] in a.raw)
        have = sorted(names)
        raise GrammarError(f"{g.source}:{attr.line}:{attr.col}: attribute {attr.name!r} reads raw attribute {missing[0]!r}, "
                           f"which {what} do{'es' if what != 'the observations' else ''} not supply "
                           f"({'it has' if what != 'the observations' else 'they have'}: {', '.join(have[:12])}"
                           f"{', ...' if len(have) > 12 else ''}){missing_hint(missing[0])}")


def _goal_numbers(goal) -> dict:
    """``goal_<name>`` for every number of a goal binding (any domain)."""
    if not isinstance(goal, dict):
        raise ParameterError(f"goal: expected a mapping of attribute names to values, got {goal!r:.80}")
    return {f"goal_{k}": v for k, v in goal.items() if isinstance(k, str)
            and isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))}


def observations(attributes: dict[str, np.ndarray], goal: dict) -> dict[str, np.ndarray]:
    """Raw attributes of states plus the goal binding ``goal``: ``goal_<name>`` for each of its numbers, or what
    a domain derives from such a goal (the grid's, when it binds a position ``x, y``).

    Parameters
    ----------
    attributes : dict of ndarray
        Raw attributes of states (any MDP's ``attributes``).
    goal : dict
        The goal binding (``polhom_logic.domain.door_binding`` and friends in a grid world).

    Returns
    -------
    dict of ndarray
        Every raw attribute a grammar may read, one array per name.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, door_binding
    >>> w = GridWorld("e4_types_open")
    >>> obs = observations(w.attributes, door_binding(w.grid, 0))
    >>> len(obs["x"]) == w.n_states, int(obs["goal_x"][0]) == w.grid.doors[0].x
    (True, True)
    """
    derived = domain_observations(attributes, goal)
    if derived is not None:
        return derived
    if not attributes:
        raise ParameterError("attributes: expected at least one raw attribute of the states, got none")
    n = len(next(iter(attributes.values())))
    out = {k: np.asarray(v) for k, v in attributes.items()}
    out.update({k: np.full(n, v) for k, v in _goal_numbers(goal).items()})
    return out


def observe_one(raw: dict, goal: dict) -> dict:
    """:func:`observations` of a single state, over Python scalars (for one decision at a time).

    ``raw`` maps raw attribute names to values; the result equals row ``s`` of
    :func:`observations` (a test compares them on every state of the E1 worlds).

    Parameters
    ----------
    raw : dict
        One state's raw attributes.
    goal : dict
        The goal binding.

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, door_binding
    >>> w = GridWorld("e4_types_open")
    >>> one = observe_one({k: v[5] for k, v in w.attributes.items()}, door_binding(w.grid, 0))
    >>> bool(one["goal_x"] == observations(w.attributes, door_binding(w.grid, 0))["goal_x"][5])
    True
    """
    derived = domain_observations(raw, goal, one=True)
    return derived if derived is not None else {**raw, **_goal_numbers(goal)}


def graph_observations(graph: nx.MultiDiGraph, goal: dict | None = None) -> dict[str, np.ndarray]:
    """Observations of every node of a policy graph (in node-id order) under its own goal, or ``goal``.

    A file written by an older version is completed by its domain's hook (the grid fills
    in rooms from the map it embeds).

    Parameters
    ----------
    graph : networkx.MultiDiGraph
        A policy graph.
    goal : dict, optional
        Another goal binding (default: the graph's own).

    Returns
    -------
    dict of ndarray

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> g = load_reach_door_policies()[0]
    >>> len(graph_observations(g)["x"]) == g.number_of_nodes()
    True
    """
    data = [d for _, d in sorted(graph.nodes(data=True), key=lambda nd: nd[0])]
    skip = {"initiation", "termination", "goal", "q"}
    attrs = {k: np.array([d[k] for d in data]) for k in data[0] if k not in skip}
    goal = dict(goal if goal is not None else graph.graph["goal"])
    d = domain_of(graph.graph)
    if d is not None and d.upgrade is not None:
        attrs, goal = d.upgrade(graph, attrs, goal)
    return observations(attrs, goal)
