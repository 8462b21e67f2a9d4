"""Observations of ``(s, G)``: the raw attributes a grammar's base attributes read.

Features are functions of a raw state ``s`` and a goal binding ``G``. This module
turns the raw attributes of many states (from any MDP's ``attributes`` or a policy
graph) plus one goal binding into a dict of equal-length numpy arrays: every raw
attribute of the state, and ``goal_<name>`` for every number ``<name>`` of the goal
binding — on any MDP, a goal ``{"row": 0, "col": 4}`` gives ``goal_row`` and ``goal_col``.

A goal that binds a position ``x, y`` in states that have one (the grid worlds) gives
more, the grid domain's observations:

* ``goal_x, goal_y, goal_floor, goal_dfloor`` — the goal and its floor offset;
* ``goal_ax, goal_ay`` — the goal door's passage axis (``ax, ay`` of the binding, 0 if absent);
* ``other_x, other_y, other_present`` — the nearest door (of the four nearest, on the
  agent's floor) that is not the goal; when there is none it is placed
  ``FAR = 1000`` cells east of the agent, so distances to it are large, not zero;
* ``target_held`` — 1 when the goal binds an object the agent holds;
* ``goal_hops`` — doorways between the agent's room(s) and the goal's (0 in a goal room or
  its doorway; ``FAR`` where none leads there), from the binding's ``room_hops``;
* ``goal_room`` — 1 when the agent's cell lies in a room of the goal (a room the goal
  door joins, the goal object's or trash can's room), is a doorway into one, or is the
  goal itself: the walls' view of "near the goal", which Manhattan distances lack. It is
  there when the states carry ``room_a, room_b`` (:attr:`GridWorld.attributes`); the
  goal's rooms are the binding's ``rooms`` (the bindings of :mod:`polhom_logic.policy`
  list them), or else the rooms of the states on and beside the goal cell.

Examples
--------
>>> from polhom_logic.domain import GridWorld
>>> w = GridWorld("e1_four_rooms")
>>> obs = observations(w.attributes, {"x": 12, "y": 8, "floor": 0})
>>> s = w.state_id(14, 11, 2)
>>> int(obs["goal_x"][s]), int(obs["other_x"][s]), int(obs["other_y"][s])
(12, 8, 14)
"""

from __future__ import annotations

from functools import lru_cache

import networkx as nx
import numpy as np

from ..domain.maps import parse_map
from ..domain.world import N_NEAREST
from ..exceptions import ParameterError

__all__ = ["observations", "observe_one", "graph_observations", "graph_map", "hops_from_rooms", "FAR", "missing_hint"]

FAR = 1000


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


def _spatial(attributes: dict, goal: dict) -> bool:
    """Whether ``goal`` binds a grid position in states that have one (the grid domain's observations apply)."""
    return isinstance(goal, dict) and "x" in goal and "y" in goal and "x" in attributes and "y" in attributes


def _goal_numbers(goal) -> dict:
    """``goal_<name>`` for every number of a goal binding (any domain)."""
    if not isinstance(goal, dict):
        raise ParameterError(f"goal: expected a mapping of attribute names to values, got {goal!r:.80}")
    return {f"goal_{k}": v for k, v in goal.items() if isinstance(k, str)
            and isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))}


def observations(attributes: dict[str, np.ndarray], goal: dict) -> dict[str, np.ndarray]:
    """Raw attributes of states plus the goal binding ``goal``: ``goal_<name>`` for each of its numbers, and the
    grid domain's observations when it binds a position ``x, y`` (optionally ``floor``, ``kind``, ``index``).

    Parameters
    ----------
    attributes : dict of ndarray
        Raw attributes of states (``GridWorld.attributes``).
    goal : dict
        The goal binding (``polhom_logic.policy.door_binding`` and friends).

    Returns
    -------
    dict of ndarray
        Every raw attribute a grammar may read, one array per name.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> from polhom_logic.policy import door_binding
    >>> w = GridWorld("e4_types_open")
    >>> obs = observations(w.attributes, door_binding(w.grid, 0))
    >>> len(obs["x"]) == w.n_states, int(obs["goal_x"][0]) == w.grid.doors[0].x
    (True, True)

    Any MDP: a goal binding's numbers become ``goal_<name>``:

    >>> obs = observations({"row": np.array([0, 1]), "col": np.array([2, 3])}, {"row": 0, "col": 4})
    >>> sorted(obs), obs["goal_col"].tolist()
    (['col', 'goal_col', 'goal_row', 'row'], [4, 4])
    """
    if not _spatial(attributes, goal):
        if not attributes:
            raise ParameterError("attributes: expected at least one raw attribute of the states, got none")
        n = len(next(iter(attributes.values())))
        out = {k: np.asarray(v) for k, v in attributes.items()}
        out.update({k: np.full(n, v) for k, v in _goal_numbers(goal).items()})
        return out
    try:
        gx, gy = int(goal["x"]), int(goal["y"])
    except (KeyError, TypeError, ValueError):
        raise ParameterError(f"goal: expected a mapping with integer 'x' and 'y', got {goal!r}") from None
    gf = int(goal.get("floor", 0))
    x = np.asarray(attributes["x"])
    n = len(x)
    out = {k: np.asarray(v) for k, v in attributes.items()}
    floor = out.get("floor", np.zeros(n, dtype=np.int64))
    out["goal_x"] = np.full(n, gx)
    out["goal_y"] = np.full(n, gy)
    out["goal_floor"] = np.full(n, gf)
    out["goal_dfloor"] = gf - floor
    out["goal_ax"] = np.full(n, int(goal.get("ax", 0)))
    out["goal_ay"] = np.full(n, int(goal.get("ay", 0)))
    ox = x + FAR
    oy = np.asarray(attributes["y"]).copy()
    present = np.zeros(n, dtype=np.int64)
    # take the nearest listed door that is on the agent's floor and is not the goal
    for i in reversed(range(N_NEAREST)):
        key = f"door{i}_x"
        if key not in out:
            continue
        dx, dy, df, dp = out[key], out[f"door{i}_y"], out[f"door{i}_floor"], out[f"door{i}_present"]
        ok = (dp == 1) & (df == floor) & ~((dx == gx) & (dy == gy) & (df == gf))
        ox = np.where(ok, dx, ox)
        oy = np.where(ok, dy, oy)
        present = np.where(ok, 1, present)
    out["other_x"], out["other_y"], out["other_present"] = ox, oy, present
    held = np.zeros(n, dtype=np.int64)
    if goal.get("kind") == "object":
        for i in range(N_NEAREST):
            if f"obj{i}_index" in out:
                held |= ((out[f"obj{i}_index"] == goal.get("index")) & (out[f"obj{i}_held"] == 1)).astype(np.int64)
    out["target_held"] = held
    if "room_a" in out:
        rooms = _goal_rooms(goal)
        if rooms is None:
            rooms = _rooms_around(out, gx, gy, gf)
        at_goal = (x == gx) & (out["y"] == gy) & (floor == gf)
        out["goal_room"] = (np.isin(out["room_a"], rooms) | np.isin(out["room_b"], rooms) | at_goal).astype(np.int64)
        hops = _room_hops(goal)
        if hops is not None:
            out["goal_hops"] = hops_from_rooms(hops, out["room_a"], out["room_b"], at_goal)
    return out


def hops_from_rooms(room_hops, room_a, room_b, at_goal) -> np.ndarray:
    """Doorways (and stairways) from each state's rooms to a binding's: the fewer of its two room ids' entries.

    Parameters
    ----------
    room_hops : sequence of int
        The binding's ``room_hops`` (``-1``: a room it does not reach).
    room_a, room_b : ndarray of int
        Each state's room ids (``-1``: none).
    at_goal : ndarray of bool
        States on the binding's cell (0 there).

    Returns
    -------
    ndarray of int
        ``FAR`` where neither room reaches the binding.

    Examples
    --------
    >>> hops_from_rooms([0, 1, -1], np.array([0, 1, 2, -1]), np.array([0, 2, 2, -1]), np.zeros(4, bool)).tolist()
    [0, 1, 1000, 1000]
    """
    hops = np.asarray(room_hops, dtype=np.int64)
    table = np.append(np.where(hops < 0, FAR, hops), FAR)                   # index -1 (no room): far
    ra, rb = np.asarray(room_a), np.asarray(room_b)
    ra, rb = np.where((ra >= 0) & (ra < len(hops)), ra, -1), np.where((rb >= 0) & (rb < len(hops)), rb, -1)
    return np.where(at_goal, 0, np.minimum(table[ra], table[rb])).astype(np.int64)


def _room_hops(goal: dict):
    """The binding's ``room_hops`` as an int array (``None`` when it has none)."""
    hops = goal.get("room_hops")
    if hops is None:
        return None
    if not isinstance(hops, (list, tuple)) or not all(isinstance(h, (int, np.integer)) and not isinstance(h, bool) for h in hops):
        raise ParameterError(f"goal: expected 'room_hops' to be a list of ints, got {hops!r:.80}")
    return np.asarray(hops, dtype=np.int64)


def _rooms_around(out: dict, gx: int, gy: int, gf: int) -> list:
    """A binding without ``rooms``: the rooms of the states standing on or next to the goal cell (inside a room, not in a doorway)."""
    x, y = np.asarray(out["x"]), np.asarray(out["y"])
    floor = out.get("floor", np.zeros(len(x), dtype=np.int64))
    ra, rb = out["room_a"], out["room_b"]
    near = (np.abs(x - gx) + np.abs(y - gy) <= 1) & (floor == gf) & (ra == rb) & (ra >= 0)
    return sorted(set(ra[near].tolist()))


def _goal_rooms(goal: dict):
    """The binding's ``rooms`` as a list of ints (``None`` when it has none)."""
    rooms = goal.get("rooms")
    if rooms is None:
        return None
    if not isinstance(rooms, (list, tuple)) or not all(isinstance(r, (int, np.integer)) and not isinstance(r, bool)
                                                       for r in rooms):
        raise ParameterError(f"goal: expected 'rooms' to be a list of room ids, got {rooms!r}")
    return [int(r) for r in rooms]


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
    >>> from polhom_logic.domain import GridWorld
    >>> from polhom_logic.policy import door_binding
    >>> w = GridWorld("e4_types_open")
    >>> one = observe_one({k: v[5] for k, v in w.attributes.items()}, door_binding(w.grid, 0))
    >>> bool(one["goal_x"] == observations(w.attributes, door_binding(w.grid, 0))["goal_x"][5])
    True
    """
    if not _spatial(raw, goal):
        return {**raw, **_goal_numbers(goal)}
    try:
        gx, gy = int(goal["x"]), int(goal["y"])
    except (KeyError, TypeError, ValueError):
        raise ParameterError(f"goal: expected a mapping with integer 'x' and 'y', got {goal!r}") from None
    gf = int(goal.get("floor", 0))
    out = dict(raw)
    floor = raw.get("floor", 0)
    out.update(goal_x=gx, goal_y=gy, goal_floor=gf, goal_dfloor=gf - floor,
               goal_ax=int(goal.get("ax", 0)), goal_ay=int(goal.get("ay", 0)),
               other_x=raw["x"] + FAR, other_y=raw["y"], other_present=0)
    for i in range(N_NEAREST):      # the nearest listed door on the agent's floor that is not the goal
        if f"door{i}_x" not in raw:
            continue
        dx, dy, df = raw[f"door{i}_x"], raw[f"door{i}_y"], raw[f"door{i}_floor"]
        if raw[f"door{i}_present"] == 1 and df == floor and not (dx == gx and dy == gy and df == gf):
            out.update(other_x=dx, other_y=dy, other_present=1)
            break
    held = 0
    if goal.get("kind") == "object":
        held = int(any(raw.get(f"obj{i}_index") == goal.get("index") and raw.get(f"obj{i}_held") == 1
                       for i in range(N_NEAREST)))
    out["target_held"] = held
    rooms = _goal_rooms(goal)
    if rooms is not None and "room_a" in raw:
        at_goal = (raw["x"], raw["y"], floor) == (gx, gy, gf)
        out["goal_room"] = int(raw["room_a"] in rooms or raw["room_b"] in rooms or at_goal)
        hops = _room_hops(goal)
        if hops is not None:
            def far(r):
                return int(hops[r]) if 0 <= r < len(hops) and hops[r] >= 0 else FAR
            out["goal_hops"] = 0 if at_goal else min(far(raw["room_a"]), far(raw["room_b"]))
    return out


def graph_observations(graph: nx.MultiDiGraph, goal: dict | None = None) -> dict[str, np.ndarray]:
    """Observations of every node of a policy graph (in node-id order) under its own goal, or ``goal``.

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
    if _spatial(attrs, goal) and ("room_a" not in attrs or "rooms" not in goal or "room_hops" not in goal):   # an older version's file
        grid = graph_map(graph)
        if grid is not None:
            if "room_a" not in attrs:
                cells = [grid.rooms_at(int(x), int(y), int(f)) or (-1,)
                         for x, y, f in zip(attrs["x"], attrs["y"], attrs["floor"])]
                attrs["room_a"] = np.array([c[0] for c in cells], dtype=np.int64)
                attrs["room_b"] = np.array([c[-1] for c in cells], dtype=np.int64)
            if "rooms" not in goal and "x" in goal and "y" in goal:
                goal["rooms"] = list(grid.rooms_at(int(goal["x"]), int(goal["y"]), int(goal.get("floor", 0))))
            if "room_hops" not in goal and "rooms" in goal:
                goal["room_hops"] = grid.room_hops(goal["rooms"])
    return observations(attrs, goal)


def graph_map(graph: nx.MultiDiGraph):
    """The map a policy graph embeds, parsed once per text.

    Parameters
    ----------
    graph : networkx.MultiDiGraph
        A policy graph.

    Returns
    -------
    GridMap or None
        ``None`` when the graph embeds no map.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> graph_map(load_reach_door_policies()[0]).name
    'e4_types_open'
    """
    text = graph.graph.get("map_text")
    if not text:
        return None
    return _parsed(text, graph.graph.get("map_source") or "<policy>", graph.graph.get("world"))


@lru_cache(maxsize=32)
def _parsed(text: str, source: str, name: str | None):
    return parse_map(text, source=source, name=name)
