"""Worlds without end: a seeded generator of orientation grid worlds, and families of them.

:func:`generate_map` cuts each floor's interior into rooms by recursive binary splits
(rooms of varied size: each cut falls anywhere that leaves both sides at least ``min_room``
cells wide), joins every pair of rooms that shares a wall long enough for a doorway by a
random spanning tree plus, with probability ``loops``, extra doors (so some rooms have
several), and then places obstacles, objects, trash cans and stairways on free cells while
every free cell stays reachable. The result is map text that :func:`~polhom_logic.domain.parse_map`
validates, and the same seed gives the same text.

:data:`FAMILIES` names parameter ranges (``rooms``, ``corridors``, ``open``, ``tower``, ``cells``, ...);
:func:`generate_family` draws a world's parameters from its family and its seed, so a
training curriculum can use some families and hold others out for testing transfer.

``polhom generate --seed S --rooms N --size WxH --out FILE.map`` writes one.

Examples
--------
>>> m = generate_map(seed=3, rooms=3, size=(13, 9))
>>> (m.width, m.height), len(m.doors), len({r for r in m.rooms.flat if r >= 0})
((13, 9), 3, 3)
>>> generate_map(seed=3, rooms=3, size=(13, 9)).text == m.text
True
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from ...exceptions import MapError, ParameterError
from .maps import COLOURS, MAX_FLOORS, MAX_SIDE, GridMap, parse_map

__all__ = ["generate_map", "generate_family", "FAMILIES", "Family"]

#: Object symbols by colour (the default legend's).
_OBJECT = {"red": "r", "green": "g", "blue": "b", "yellow": "y", "purple": "p"}


@dataclass(frozen=True)
class Family:
    """Parameter ranges of a family of generated worlds (each ``(low, high)``, inclusive).

    Parameters
    ----------
    rooms, width, height, floors, objects, trash, tiles : (int, int)
    obstacles : (float, float)
        Share of a room's free cells that become obstacles.
    min_room : int
        The smallest room side (cells).
    loops : float
        Probability of each extra door beyond the spanning tree's.
    doc : str

    Examples
    --------
    >>> FAMILIES["corridors"].min_room
    1
    """

    rooms: tuple
    width: tuple
    height: tuple
    floors: tuple = (1, 1)
    objects: tuple = (0, 0)
    trash: tuple = (0, 0)
    tiles: tuple = (0, 0)
    obstacles: tuple = (0.0, 0.0)
    min_room: int = 3
    loops: float = 0.2
    doc: str = ""


#: The shipped families; ``corridors`` and ``tower`` are the held-out ones of the lifelong curriculum.
FAMILIES = {
    "rooms": Family((2, 5), (13, 21), (11, 19), obstacles=(0.0, 0.05), doc="rooms of varied size on one floor"),
    "corridors": Family((3, 6), (15, 23), (9, 15), min_room=1, loops=0.1,
                        doc="long thin rooms: one-cell corridors beside wider rooms"),
    "open": Family((2, 3), (15, 21), (15, 21), obstacles=(0.05, 0.12), objects=(1, 3), trash=(1, 1), loops=0.5,
                   doc="few large rooms with obstacles, objects and a trash can"),
    "tower": Family((2, 4), (11, 17), (11, 15), floors=(2, 3), objects=(1, 2), trash=(1, 1),
                    doc="two or three floors joined by stairways"),
    "chores": Family((2, 4), (13, 19), (13, 19), objects=(1, 1), trash=(1, 1), obstacles=(0.0, 0.05),
                     doc="a few rooms with one object and a trash can (small CLEAN ROOMS tasks)"),
    "tiles": Family((2, 4), (13, 17), (11, 15), tiles=(2, 2), obstacles=(0.0, 0.05),
                    doc="a few rooms with two goal tiles (REACH TILE tasks: a stair-climbing skill's first part)"),
    "cells": Family((5, 7), (9, 11), (9, 11), min_room=1, loops=0.3,
                    doc="small worlds of one-cell-wide rooms, doorways beside doorways (MiniGrid's KeyCorridor shape)"),
}


def _split(rect, n, rng, min_room):
    """Cut ``rect = (x0, y0, x1, y1)`` (interior cells, inclusive) into ``n`` rooms; walls take the cut lines."""
    rooms = [rect]
    tries = 0
    while len(rooms) < n:
        tries += 1
        if tries > 50 * n:
            return None
        # cut the largest room that can still be cut
        order = sorted(range(len(rooms)), key=lambda i: -(rooms[i][2] - rooms[i][0] + 1) * (rooms[i][3] - rooms[i][1] + 1))
        for i in order:
            x0, y0, x1, y1 = rooms[i]
            w, h = x1 - x0 + 1, y1 - y0 + 1
            axes = [a for a, side in (("x", w), ("y", h)) if side >= 2 * min_room + 1]
            if not axes:
                continue
            axis = axes[0] if len(axes) == 1 else ("x" if rng.random() < w / (w + h) else "y")
            lo, hi = (x0, x1) if axis == "x" else (y0, y1)
            cut = int(rng.integers(lo + min_room, hi - min_room + 1))        # the wall line
            if axis == "x":
                rooms[i:i + 1] = [(x0, y0, cut - 1, y1), (cut + 1, y0, x1, y1)]
            else:
                rooms[i:i + 1] = [(x0, y0, x1, cut - 1), (x0, cut + 1, x1, y1)]
            break
        else:
            return None
    return rooms


def _shared_walls(rooms):
    """Doorway candidates between each pair of rooms: wall cells with one room on each side."""
    out = {}
    for i, (ax0, ay0, ax1, ay1) in enumerate(rooms):
        for j, (bx0, by0, bx1, by1) in enumerate(rooms):
            if j <= i:
                continue
            cells = []
            if ax1 + 2 == bx0 or bx1 + 2 == ax0:                       # side by side, a vertical wall between
                x = ax1 + 1 if ax1 + 2 == bx0 else bx1 + 1
                cells = [(x, y) for y in range(max(ay0, by0), min(ay1, by1) + 1)]
            elif ay1 + 2 == by0 or by1 + 2 == ay0:                     # one above the other
                y = ay1 + 1 if ay1 + 2 == by0 else by1 + 1
                cells = [(x, y) for x in range(max(ax0, bx0), min(ax1, bx1) + 1)]
            if cells:
                out[(i, j)] = cells
    return out


def _connected(grid, free_symbols) -> bool:
    cells = [(x, y) for y, row in enumerate(grid) for x, c in enumerate(row) if c in free_symbols]
    if not cells:
        return False
    seen = {cells[0]}
    queue = deque([cells[0]])
    while queue:
        x, y = queue.popleft()
        for nx, ny in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
            if (nx, ny) not in seen and 0 <= ny < len(grid) and 0 <= nx < len(grid[0]) and grid[ny][nx] in free_symbols:
                seen.add((nx, ny))
                queue.append((nx, ny))
    return len(seen) == len(cells)


def _floor(rng, width, height, rooms, min_room, loops, obstacles):
    """One floor's rows (lists of symbols), or None when the rooms do not fit."""
    rects = _split((1, 1, width - 2, height - 2), rooms, rng, min_room)
    if rects is None:
        return None
    grid = [["#"] * width for _ in range(height)]
    for x0, y0, x1, y1 in rects:
        for y in range(y0, y1 + 1):
            for x in range(x0, x1 + 1):
                grid[y][x] = "."
    walls = _shared_walls(rects)
    # a random spanning tree of the rooms' adjacency, then extra doors with probability `loops`
    pairs = sorted(walls)
    order = [pairs[k] for k in rng.permutation(len(pairs))]
    parent = list(range(len(rects)))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a
    chosen = []
    for i, j in order:
        if find(i) != find(j):
            parent[find(i)] = find(j)
            chosen.append((i, j))
        elif rng.random() < loops:
            chosen.append((i, j))
    if len({find(i) for i in range(len(rects))}) > 1:
        return None
    for pair in chosen:
        cells = walls[pair]
        x, y = cells[int(rng.integers(len(cells)))]
        grid[y][x] = "D"
    # obstacles inside rooms, never beside a doorway, keeping every free cell reachable
    inner = [(x, y) for y in range(height) for x in range(width) if grid[y][x] == "."]
    want = int(round(obstacles * len(inner)))
    for k in rng.permutation(len(inner)):
        if want <= 0:
            break
        x, y = inner[k]
        if any(grid[y + dy][x + dx] == "D" for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))):
            continue
        grid[y][x] = "X"
        if _connected(grid, ".D"):
            want -= 1
        else:
            grid[y][x] = "."
    return grid


def _place(rng, floors, symbol, count, *, passable=False):
    """Put ``count`` cells of ``symbol`` on free cells (not beside a doorway), keeping each floor connected.

    A ``passable`` symbol (a goal tile) is walked on, so it cannot disconnect a floor.
    """
    placed = 0
    cells = [(f, x, y) for f, g in enumerate(floors) for y, row in enumerate(g) for x, c in enumerate(row) if c == "."]
    for k in rng.permutation(len(cells)):
        if placed >= count:
            break
        f, x, y = cells[k]
        g = floors[f]
        if g[y][x] != "." or any(g[y + dy][x + dx] in "D^v" for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))):
            continue
        g[y][x] = symbol
        if passable or _connected(g, ".D^v"):
            placed += 1
        else:
            g[y][x] = "."
    return placed


def generate_map(*, seed: int, rooms: int = 4, size: tuple = (17, 17), floors: int = 1, objects: int = 0,
                 trash: int = 0, obstacles: float = 0.0, min_room: int = 3, loops: float = 0.2,
                 tiles: int = 0, name: str | None = None) -> GridMap:
    """A seeded random world: ``rooms`` rooms per floor joined by doorways (see the module docstring).

    Parameters
    ----------
    seed : int
    rooms : int
        Rooms per floor.
    size : (int, int)
        Width and height of each floor, walls included.
    floors : int
        Floors, joined by one stairway (``^`` above ``v``) between each two.
    objects, trash : int
        Objects (colours drawn from red, green, blue, yellow, purple) and trash cans, over
        all floors.
    obstacles : float
        Share of the rooms' cells that become obstacles (each kept only if every free cell
        stays reachable).
    min_room : int
        The smallest room side.
    loops : float
        Probability of an extra door between rooms already connected.
    tiles : int
        Goal tiles (``*``, the REACH TILE task's goals), over all floors; placed after
        everything else, so a world drawn without them is the same world with them
        minus its tiles.
    name : str, optional
        Default ``gen_S`` for seed ``S``.

    Returns
    -------
    GridMap
        Validated by :func:`~polhom_logic.domain.parse_map`; its ``text`` is the map file.

    Raises
    ------
    ParameterError
        A parameter out of range, or rooms that cannot fit the size (the message says
        how many cells they need).

    Examples
    --------
    >>> print(generate_map(seed=0, rooms=2, size=(9, 5)).render())
    #########
    #...#...#
    #...#...#
    #...D...#
    #########
    >>> generate_map(seed=0, rooms=9, size=(9, 5))
    Traceback (most recent call last):
    ...
    polhom_logic.exceptions.ParameterError: rooms: 9 rooms of side at least 3 do not fit a 9x5 floor (7x3 inside walls)
    """
    for what, v, lo, hi in (("seed", seed, 0, 2**63 - 1), ("rooms", rooms, 1, 10_000), ("floors", floors, 1, MAX_FLOORS),
                            ("objects", objects, 0, 10_000), ("trash", trash, 0, 10_000),
                            ("tiles", tiles, 0, 10_000), ("min_room", min_room, 1, MAX_SIDE)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
            raise ParameterError(f"{what}: expected an int in {lo}..{hi}, got {v!r}")
    try:
        width, height = (int(v) for v in size)
    except (TypeError, ValueError):
        raise ParameterError(f"size: expected (width, height), got {size!r}") from None
    if not (5 <= width <= MAX_SIDE and 5 <= height <= MAX_SIDE):
        raise ParameterError(f"size: expected each side in 5..{MAX_SIDE}, got {width}x{height}")
    if not 0.0 <= obstacles < 0.5:
        raise ParameterError(f"obstacles: expected a share in [0, 0.5), got {obstacles!r}")
    if not 0.0 <= loops <= 1.0:
        raise ParameterError(f"loops: expected a probability in [0, 1], got {loops!r}")
    iw, ih = width - 2, height - 2
    if rooms * min_room * min_room + (rooms - 1) * min(iw, ih) > iw * ih or min(iw, ih) < min_room:
        raise ParameterError(f"rooms: {rooms} rooms of side at least {min_room} do not fit a {width}x{height} floor "
                             f"({iw}x{ih} inside walls)")
    rng = np.random.default_rng(seed)
    name = name or f"gen_{seed}"
    for _ in range(100):
        grids = [_floor(rng, width, height, rooms, min_room, loops, obstacles) for _ in range(floors)]
        if any(g is None for g in grids):
            continue
        ok = True
        for f in range(floors - 1):      # a stairway between floor f and f + 1 on a cell free on both
            both = [(x, y) for y in range(height) for x in range(width)
                    if grids[f][y][x] == "." and grids[f + 1][y][x] == "."
                    and not any(grids[g][y + dy][x + dx] == "D" for g in (f, f + 1)
                                for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)))]
            if not both:
                ok = False
                break
            x, y = both[int(rng.integers(len(both)))]
            grids[f][y][x], grids[f + 1][y][x] = "^", "v"
        if not ok:
            continue
        colours = [c for c in COLOURS if c in _OBJECT]
        for k in range(objects):
            if _place(rng, grids, _OBJECT[colours[int(rng.integers(len(colours)))]], 1) < 1:
                ok = False
        if _place(rng, grids, "T", trash) < trash:
            ok = False
        if ok and tiles and _place(rng, grids, "*", tiles, passable=True) < tiles:
            ok = False
        if not ok:
            continue
        lines = [f"; generated by polhom_logic.domain.grid.generate (seed {seed})", f"name: {name}",
                 f"title: {rooms} rooms{f' on {floors} floors' if floors > 1 else ''} ({width}x{height}, seed {seed})"]
        for f, g in enumerate(grids):
            lines.append(f"floor {f}:")
            lines.extend("".join(row) for row in g)
        text = "\n".join(lines) + "\n"
        try:
            return parse_map(text, source=f"<generated seed {seed}>", name=name)
        except MapError:      # a layout the validator refuses (never seen; drawn again rather than returned)
            continue
    raise ParameterError(f"rooms: no valid layout of {rooms} rooms on {floors} floor(s) of {width}x{height} "
                         f"in 100 draws (seed {seed}); give more space or fewer objects")


def generate_family(family: str, seed: int, *, name: str | None = None, floors: int | None = None) -> GridMap:
    """A world of family ``family`` (:data:`FAMILIES`), its parameters drawn from the seed too.

    Parameters
    ----------
    family : str
    seed : int
    name : str, optional
        Default ``FAMILY_S``.
    floors : int, optional
        The number of floors, in place of the family's draw (every other parameter is drawn
        as without it).

    Returns
    -------
    GridMap

    Examples
    --------
    >>> m = generate_family("tower", 4)
    >>> m.name, m.n_floors >= 2, len(m.trash)
    ('tower_4', True, 1)
    >>> generate_family("tower", 4, floors=3).n_floors
    3
    """
    if family not in FAMILIES:
        raise ParameterError(f"family: expected one of {', '.join(FAMILIES)}, got {family!r}")
    fam = FAMILIES[family]
    rng = np.random.default_rng([seed, 7919])

    def draw(r):
        return int(rng.integers(r[0], r[1] + 1))
    w, h = draw(fam.width), draw(fam.height)
    kw = dict(rooms=draw(fam.rooms), size=(w, h), floors=draw(fam.floors), objects=draw(fam.objects),
              trash=draw(fam.trash), obstacles=float(rng.uniform(*fam.obstacles)) if fam.obstacles[1] > 0 else 0.0)
    if fam.tiles[1] > 0:           # drawn last, and only where a family has tiles: the other families' worlds stay as they were
        kw["tiles"] = draw(fam.tiles)
    if floors is not None:         # after every draw, so the other parameters are the family's
        kw["floors"] = floors
    return generate_map(seed=seed, min_room=fam.min_room, loops=fam.loops, name=name or f"{family}_{seed}", **kw)
