"""Goal bindings of the grid domain: the door, object, trash can, goal tile or stairway a task's goal names.

A binding is a plain dict of named attributes (``x``, ``y``, ``floor``, ``rooms``, ...) that the
features of ``(s, G)`` read; the grid world supplies them, the core only passes them on.

References
----------
S. Rajendran, *Autonomous abstraction of policies based on policy homomorphism*,
PhD thesis, UT Arlington, 2009: Section 3.1 (goal-based policies, the goal position G).
"""

from __future__ import annotations

import numpy as np

from ...exceptions import ParameterError
from .maps import Cell
from .world import GridWorld

__all__ = ["BINDING_KINDS", "grid_bindings", "goal_binding", "door_binding", "object_binding", "trash_binding", "tile_binding", "stair_binding"]

def door_binding(grid, index: int) -> dict:
    """The goal binding ``G`` of door ``index``: its position, passage axis ``ax, ay`` and the ``rooms`` it joins.

    Parameters
    ----------
    grid : GridMap
    index : int

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> b = door_binding(load_map("e3_clean_rooms"), 0)
    >>> b["kind"], b["index"], (b["x"], b["y"])
    ('door', 0, (7, 5))
    """
    d = grid.doors[index]
    ax, ay = grid.door_axis(d.index)
    return _binding(grid, "door", d.index, d, ax=ax, ay=ay)


def object_binding(grid, index: int) -> dict:
    """The goal binding ``G`` of object ``index`` (where it lies at the start).

    Parameters
    ----------
    grid : GridMap
    index : int

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> b = object_binding(load_map("e3_clean_rooms"), 1)
    >>> b["kind"], (b["x"], b["y"])
    ('object', (16, 15))
    """
    o = grid.objects[index]
    return _binding(grid, "object", o.index, o)


def trash_binding(grid, index: int = 0) -> dict:
    """The goal binding ``G`` of trash can ``index``.

    Parameters
    ----------
    grid : GridMap
    index : int

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> b = trash_binding(load_map("e3_clean_rooms"))
    >>> b["kind"], (b["x"], b["y"])
    ('trash', (15, 3))
    """
    return _binding(grid, "trash", index, grid.trash[index])


def tile_binding(grid, index: int = 0) -> dict:
    """The goal binding ``G`` of goal tile ``index`` (no passage axis: ``ax = ay = 0``).

    Parameters
    ----------
    grid : GridMap
    index : int

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.domain import parse_map
    >>> b = tile_binding(parse_map("floor 0:\\n#####\\n#..*#\\n#####\\n"))
    >>> b["kind"], (b["x"], b["y"]), b["rooms"]
    ('tile', (3, 1), [0])
    """
    t = grid.tiles[index]
    return _binding(grid, "tile", t.index, t, ax=0, ay=0)


def stair_binding(grid, index: int = 0) -> dict:
    """The goal binding ``G`` of stairway end ``index``: ``2i`` is the ``^`` of stairway ``i``, ``2i + 1`` the ``v`` above it.

    Stairways are numbered by floor, then row, then column of their ``^``. A stairway
    end joins the rooms of both its cells, as a door joins two rooms (``rooms``), and has
    no passage axis (``ax = ay = 0``).

    Parameters
    ----------
    grid : GridMap
    index : int

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.domain import parse_map
    >>> m = parse_map("floor 0:\\n#####\\n#..^#\\n#####\\nfloor 1:\\n#####\\n#..v#\\n#####\\n")
    >>> [(b["floor"], b["x"], b["rooms"]) for b in (stair_binding(m, 0), stair_binding(m, 1))]
    [(0, 3, [0, 1]), (1, 3, [0, 1])]
    """
    ups = sorted((int(f), int(y), int(x)) for f, y, x in np.argwhere(grid.cells == Cell.UP))
    if not 0 <= index < 2 * len(ups):
        raise ParameterError(f"index: expected a stairway end in 0..{2 * len(ups) - 1}, got {index!r}")
    f, y, x = ups[index // 2]
    rooms = sorted(set(grid.rooms_at(x, y, f)) | set(grid.rooms_at(x, y, f + 1)))
    where = {"x": x, "y": y, "floor": f + index % 2}
    return {"kind": "stair", "index": index, **where, "ax": 0, "ay": 0, "rooms": rooms, "room_hops": grid.room_hops(rooms)}


#: What a goal binding binds.
BINDING_KINDS = ("door", "object", "trash", "tile", "stair")


def grid_bindings(grid, kind: str = "door") -> list[dict]:
    """Every goal binding of a kind in a map: each door, object, trash can or goal tile, in index order.

    Parameters
    ----------
    grid : GridMap
    kind : {"door", "object", "trash", "tile", "stair"}

    Returns
    -------
    list of dict

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> [b["index"] for b in grid_bindings(load_map("e1_novel_three_rooms"))]
    [0, 1, 2]
    """
    if kind == "door":
        return [door_binding(grid, d.index) for d in grid.doors]
    if kind == "object":
        return [object_binding(grid, o.index) for o in grid.objects]
    if kind == "trash":
        return [trash_binding(grid, i) for i in range(len(grid.trash))]
    if kind == "tile":
        return [tile_binding(grid, t.index) for t in grid.tiles]
    if kind == "stair":
        return [stair_binding(grid, i) for i in range(2 * int((grid.cells == Cell.UP).sum()))]
    raise ParameterError(f"kind: expected 'door', 'object', 'trash', 'tile' or 'stair', got {kind!r}")


def _binding(grid, kind: str, index: int, thing, **extra) -> dict:
    """A goal binding: what it binds, where it is, the rooms there, doorways from them to each room, and any ``extra`` keys."""
    where = {"x": thing.x, "y": thing.y, "floor": thing.floor}
    rooms = list(grid.rooms_at(thing.x, thing.y, thing.floor))
    return {"kind": kind, "index": index, **where, **extra, "rooms": rooms, "room_hops": grid.room_hops(rooms)}


def goal_binding(world: GridWorld) -> dict:
    """The goal parameter ``G`` of the world's task: the position features are computed against.

    Reach-door tasks bind the goal door (with its passage axis ``ax, ay``, see
    :meth:`~polhom_logic.domain.GridMap.door_axis`), reach-tile tasks the tile, object tasks the object (pick) or
    the nearest trash can (drop, clean rooms).

    Parameters
    ----------
    world : GridWorld

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> goal_binding(GridWorld("e1_two_rooms", ReachDoor(goal=0)))["kind"]
    'door'
    """
    g, t = world.grid, world.task
    if t.kind == "reach_door":
        return door_binding(g, t.goal)
    if t.kind == "reach_tile":
        return tile_binding(g, t.tile)
    if t.kind == "pick_object":
        return object_binding(g, t.obj)
    return trash_binding(g, 0)
