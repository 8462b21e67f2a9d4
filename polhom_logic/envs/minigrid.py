"""MiniGrid grids as this library's worlds (the ``minigrid`` extra, Farama's MiniGrid).

:func:`grid_to_map_text` turns a MiniGrid grid into map text that :func:`parse_map`
validates: walls stay walls, doors (open, closed or locked) become doorways, keys, balls
and boxes become objects of their colour, lava becomes an obstacle, and floor the agent
cannot reach (MultiRoom's space around its rooms) becomes wall; a one-cell gap in a wall
(FourRooms' passages) becomes a doorway. The Goal tile becomes a goal tile ``*`` (what a
:class:`~polhom_logic.domain.ReachTile` task reaches).
:func:`minigrid_world` converts a live env (``gym.make(ENV_ID)`` after ``reset``).
The agent model is MiniGrid's (direction 0 = +x, 1 = +y, 2 = −x, 3 = −y; forward, left,
right), so a converted state is the MiniGrid state with the same ``x, y, o``.

``polhom import-minigrid ENV-ID --seed S --out FILE.map`` writes one.

Examples
--------
>>> from minigrid.core.grid import Grid
>>> from minigrid.core.world_object import Ball, Door, Goal, Lava, Wall
>>> g = Grid(7, 5)
>>> g.wall_rect(0, 0, 7, 5)
>>> g.vert_wall(3, 0)
>>> g.set(3, 2, Door("yellow", is_locked=True))
>>> g.set(1, 1, Ball("red"))
>>> g.set(5, 3, Goal())
>>> g.set(5, 1, Lava())
>>> print(grid_to_map_text(g, agent=(1, 2), name="tiny"))
; converted from a MiniGrid grid by polhom_logic.envs.minigrid
name: tiny
title: tiny (MiniGrid, 7x5)
floor 0:
#######
#r.#.X#
#..D..#
#..#.*#
#######
<BLANKLINE>
"""

from __future__ import annotations

from collections import deque

from ..domain.grid.maps import GridMap, parse_map
from ..exceptions import MapError, ParameterError

__all__ = ["grid_to_map_text", "minigrid_world", "env_map_text", "map_from_text", "OBJECT_SYMBOLS"]

#: Map symbols for MiniGrid's object colours (keys, balls and boxes all become objects).
OBJECT_SYMBOLS = {"red": "r", "green": "g", "blue": "b", "yellow": "y", "purple": "p", "grey": "e"}


def _gaps_to_doors(cells) -> None:
    """A free cell between two walls, with open floor on its other two sides (a gap in a wall, as FourRooms has), is a doorway."""
    h, w = len(cells), len(cells[0])

    def free(x, y):
        return 0 <= x < w and 0 <= y < h and cells[y][x] not in ("#", "X", "D")

    def wall(x, y):
        return not (0 <= x < w and 0 <= y < h) or cells[y][x] == "#"

    found = []
    for y in range(h):
        for x in range(w):
            if cells[y][x] != ".":
                continue
            for (ax, ay), (bx, by) in (((1, 0), (0, 1)), ((0, 1), (1, 0))):     # walls along a, floor along b
                if not (wall(x - ax, y - ay) and wall(x + ax, y + ay) and free(x - bx, y - by) and free(x + bx, y + by)):
                    continue
                # not a corridor: beside the floor cells the wall does not go on
                open_sides = [free(x - bx + sx, y - by + sy) or free(x + bx + sx, y + by + sy)
                              for sx, sy in ((ax, ay), (-ax, -ay))]
                if any(open_sides):
                    found.append((x, y))
    for x, y in found:
        cells[y][x] = "D"


def grid_to_map_text(grid, *, agent: tuple, name: str = "minigrid", title: str | None = None,
                     gaps_as_doors: bool = True) -> str:
    """Map text for a MiniGrid ``Grid`` (see the module docstring).

    Parameters
    ----------
    grid : minigrid.core.grid.Grid
    agent : (int, int)
        The agent's cell; floor it cannot reach becomes wall.
    name : str
        The world's name (letters, digits, ``_``, ``-``, ``.``).
    title : str, optional
    gaps_as_doors : bool
        A one-cell gap in a wall (FourRooms has no door objects) becomes a doorway.

    Returns
    -------
    str

    Raises
    ------
    ParameterError
        An object type this converter does not know, or an agent outside the grid.

    Examples
    --------
    >>> from minigrid.core.grid import Grid
    >>> g = Grid(4, 3)
    >>> g.wall_rect(0, 0, 4, 3)
    >>> grid_to_map_text(g, agent=(1, 1)).splitlines()[-3:]
    ['####', '#..#', '####']
    """
    w, h = grid.width, grid.height
    ax, ay = int(agent[0]), int(agent[1])
    if not (0 <= ax < w and 0 <= ay < h):
        raise ParameterError(f"agent: expected a cell of the {w}x{h} grid, got {agent!r}")
    cells = [["." for _ in range(w)] for _ in range(h)]
    for y in range(h):
        for x in range(w):
            obj = grid.get(x, y)
            if obj is None:
                continue
            kind = obj.type
            if kind == "wall":
                cells[y][x] = "#"
            elif kind == "door":
                cells[y][x] = "D"
            elif kind in ("key", "ball", "box"):
                if obj.color not in OBJECT_SYMBOLS:
                    raise ParameterError(f"grid: a {obj.color} {kind} at ({x}, {y}); expected one of "
                                         f"{', '.join(OBJECT_SYMBOLS)}")
                cells[y][x] = OBJECT_SYMBOLS[obj.color]
            elif kind == "lava":
                cells[y][x] = "X"
            elif kind == "goal":
                cells[y][x] = "*"
            elif kind == "floor":
                pass
            else:
                raise ParameterError(f"grid: a {kind!r} at ({x}, {y}) has no counterpart here "
                                     "(expected wall, door, key, ball, box, lava, goal, floor)")
    # what the agent can reach (doors and objects do not block the flood: a door opens, an object is picked up)
    seen = [[False] * w for _ in range(h)]
    queue = deque([(ax, ay)])
    seen[ay][ax] = True
    while queue:
        x, y = queue.popleft()
        for nx, ny in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
            if 0 <= nx < w and 0 <= ny < h and not seen[ny][nx] and cells[ny][nx] not in ("#", "X"):
                seen[ny][nx] = True
                queue.append((nx, ny))
    for y in range(h):
        for x in range(w):
            if not seen[y][x] and cells[y][x] != "X":
                cells[y][x] = "#"
    # an obstacle nobody can reach is wall too
    for y in range(h):
        for x in range(w):
            if cells[y][x] == "X" and not any(0 <= x + dx < w and 0 <= y + dy < h and seen[y + dy][x + dx]
                                              for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))):
                cells[y][x] = "#"
    if gaps_as_doors:
        _gaps_to_doors(cells)
    lines = ["; converted from a MiniGrid grid by polhom_logic.envs.minigrid"]
    lines += [f"name: {name}", f"title: {title or f'{name} (MiniGrid, {w}x{h})'}"]
    if any("e" in row for row in cells):
        lines.append("legend: e = object grey")
    lines.append("floor 0:")
    lines += ["".join(row) for row in cells]
    return "\n".join(lines) + "\n"


def minigrid_world(env, *, name: str | None = None) -> GridMap:
    """The world of a live MiniGrid env (after ``reset``), as a validated :class:`~polhom_logic.domain.GridMap`.

    Parameters
    ----------
    env : gymnasium.Env
        A MiniGrid env (wrapped or not).
    name : str, optional
        Default: the env's id with ``/`` and ``:`` as ``_``.

    Returns
    -------
    GridMap

    Raises
    ------
    MapError
        When the converted map breaks a rule of this library's maps (the message names it).

    Examples
    --------
    >>> import gymnasium as gym
    >>> env = gym.make("MiniGrid-FourRooms-v0")
    >>> _ = env.reset(seed=1)
    >>> m = minigrid_world(env)
    >>> m.name, (m.width, m.height), len(m.doors)
    ('MiniGrid-FourRooms-v0', (19, 19), 4)
    """
    return map_from_text(*env_map_text(env, name=name))


def map_from_text(name: str, text: str) -> GridMap:
    """Parse converted map text (what :func:`env_map_text` gives), naming the world in any fault.

    Parameters
    ----------
    name : str
        The world's name.
    text : str
        The converted map text.

    Returns
    -------
    GridMap

    Raises
    ------
    MapError
        When the converted map breaks a rule of this library's maps (the message names it).

    Examples
    --------
    >>> map_from_text("strip", "floor 0:\\n#####\\n#..*#\\n#####\\n").tiles
    (Tile(index=0, floor=0, x=3, y=1),)
    """
    try:
        return parse_map(text, source=f"<{name}>", name=name)
    except MapError as exc:
        raise MapError(f"{name}: the converted grid is not a valid map here: {exc}") from None


def env_map_text(env, *, name: str | None = None) -> tuple[str, str]:
    """The world's name and map text of a live MiniGrid env (what :func:`minigrid_world` parses).

    Parameters
    ----------
    env : gymnasium.Env
        A MiniGrid env after ``reset``.
    name : str, optional
        Default: the env's id with ``/`` and ``:`` as ``_``.

    Returns
    -------
    (str, str)

    Examples
    --------
    >>> import gymnasium as gym
    >>> env = gym.make("MiniGrid-Empty-5x5-v0")
    >>> _ = env.reset(seed=0)
    >>> name, text = env_map_text(env)
    >>> name, text.splitlines()[-5:]
    ('MiniGrid-Empty-5x5-v0', ['#####', '#...#', '#...#', '#...#', '#####'])
    """
    u = env.unwrapped
    if not hasattr(u, "grid") or getattr(u, "agent_pos", None) is None:
        raise ParameterError("env: expected a MiniGrid env after reset() (it has no grid or agent position)")
    spec = getattr(env, "spec", None) or getattr(u, "spec", None)
    name = name or (spec.id if spec is not None else "minigrid").replace("/", "_").replace(":", "_")
    return name, grid_to_map_text(u.grid, agent=tuple(u.agent_pos), name=name)
