"""The grid domain's observations of ``(s, G)``: what a goal that binds a position adds to the raw attributes.

:func:`polhom_logic.features.observe.observations` gives every MDP's states their raw
attributes and ``goal_<name>`` for each number of the goal binding. In a grid world,
where the goal binds a cell ``x, y`` (and a floor), the features read more (thesis
Section 7.1 and Chapter 5):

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
  goal's rooms are the binding's ``rooms`` (the bindings of :mod:`polhom_logic.domain.grid.bindings` list them),
  or else the rooms of the states on and beside the goal cell.

These functions are the grid's hooks (:func:`polhom_logic.domain.registry.register_domain`);
the features stage calls them through the registry, never by name.

Examples
--------
>>> from polhom_logic.domain import GridWorld
>>> from polhom_logic.features import observations
>>> w = GridWorld("e1_four_rooms")
>>> obs = observations(w.attributes, {"x": 12, "y": 8, "floor": 0})
>>> s = w.state_id(14, 11, 2)
>>> int(obs["goal_x"][s]), int(obs["other_x"][s]), int(obs["other_y"][s])
(12, 8, 14)
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ...exceptions import ParameterError
from .maps import parse_map
from .world import N_NEAREST

__all__ = ["FAR", "spatial", "grid_observations", "grid_observe_one", "hops_from_rooms", "graph_map", "upgrade_observations"]

FAR = 1000


def spatial(attributes: dict, goal) -> bool:
    """Whether ``goal`` binds a grid position in states that have one (the grid's observations apply).

    Parameters
    ----------
    attributes : dict
        Raw attributes of states (or of one state).
    goal : dict

    Returns
    -------
    bool

    Examples
    --------
    >>> spatial({"x": [0], "y": [0]}, {"x": 3, "y": 4}), spatial({"row": [0]}, {"row": 1})
    (True, False)
    """
    return isinstance(goal, dict) and "x" in goal and "y" in goal and "x" in attributes and "y" in attributes


def _goal_cell(goal: dict) -> tuple[int, int, int]:
    """The goal binding's cell ``(x, y, floor)``, as ints."""
    try:
        return int(goal["x"]), int(goal["y"]), int(goal.get("floor", 0))
    except (KeyError, TypeError, ValueError):
        raise ParameterError(f"goal: expected a mapping with integer 'x' and 'y', got {goal!r}") from None


def grid_observations(attributes: dict, goal: dict):
    """The grid's observations of many states under ``goal``, or ``None`` when the goal binds no position.

    Parameters
    ----------
    attributes : dict of ndarray
    goal : dict

    Returns
    -------
    dict of ndarray or None

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, door_binding
    >>> w = GridWorld("e4_types_open")
    >>> obs = grid_observations(w.attributes, door_binding(w.grid, 0))
    >>> int(obs["goal_x"][0]) == w.grid.doors[0].x, grid_observations({"row": [0]}, {"row": 0}) is None
    (True, True)
    """
    if not spatial(attributes, goal):
        return None
    gx, gy, gf = _goal_cell(goal)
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


def grid_observe_one(raw: dict, goal: dict):
    """:func:`grid_observations` of a single state, over Python scalars (``None`` when the goal binds no position).

    Parameters
    ----------
    raw : dict
    goal : dict

    Returns
    -------
    dict or None

    Examples
    --------
    >>> grid_observe_one({"x": 1, "y": 1}, {"x": 3, "y": 1})["goal_x"]
    3
    """
    if not spatial(raw, goal):
        return None
    gx, gy, gf = _goal_cell(goal)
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


def upgrade_observations(graph, attrs: dict, goal: dict) -> tuple[dict, dict]:
    """What a grid policy file written by an older version lacks (``room_a, room_b``, the goal's ``rooms`` and
    ``room_hops``), filled in from the map it embeds.

    Parameters
    ----------
    graph : networkx.MultiDiGraph
    attrs : dict of ndarray
    goal : dict

    Returns
    -------
    attrs, goal : dict

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> g = load_reach_door_policies()[0]
    >>> attrs, goal = upgrade_observations(g, {"x": [1]}, {})
    >>> goal
    {}
    """
    if spatial(attrs, goal) and ("room_a" not in attrs or "rooms" not in goal or "room_hops" not in goal):   # an older version's file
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
    return attrs, goal


def graph_map(graph):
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
