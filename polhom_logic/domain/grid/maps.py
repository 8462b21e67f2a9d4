"""Plain-text map files for orientation grid worlds: parsing, validation and the built-in worlds.

What a parsed map is (:class:`GridMap`, its cells, doorways and objects) lives in
:mod:`~polhom_logic.domain.grid.gridmap`; every name is importable from here too.

A map file is meant to be read and edited by a person::

    ; comments start with ';' and run to the end of the line
    name: tiny
    title: One room with one door
    legend: m = object magenta      ; optional: add or override a symbol
    goal: 3,0                       ; optional: the world's marked goal door (or use 'G')
    floor 0:
    ###D###
    #.....#
    #..r..#
    #######

Default legend (see :data:`DEFAULT_LEGEND`): ``#`` wall, ``.`` empty, ``X`` obstacle,
``D`` doorway, ``G`` the marked goal doorway, ``*`` a goal tile (floor a REACH TILE task
ends on, MiniGrid's Goal), ``T`` trash can (grey), ``^`` stairway up
(the cell at the same ``x, y`` on the next floor must be ``v``), ``v`` stairway down, and
objects by colour: ``r`` red, ``g`` green, ``b`` blue, ``y`` yellow, ``p`` purple.
``x`` is the column, ``y`` the row (growing downward), floors are numbered from 0.

Every fault is a :class:`~polhom_logic.exceptions.MapError` naming file, line and column.

Examples
--------
>>> m = parse_map("floor 0:\\n#D#\\n#.#\\n###\\n", source="tiny.map")
>>> m.width, m.height, [(d.x, d.y) for d in m.doors]
(3, 3, [(1, 0)])
>>> parse_map("floor 0:\\n#D#\\n#.Q\\n###\\n", source="tiny.map")
Traceback (most recent call last):
...
polhom_logic.exceptions.MapError: tiny.map:3:3: unknown symbol 'Q' (expected one of: # . X D G * T ^ v r g b y p)
"""

from __future__ import annotations

import re
from collections import deque
from importlib import resources
from pathlib import Path

import numpy as np

from ..._io import read_user_file
from ...exceptions import MapError
from .gridmap import COLOURS, DEFAULT_LEGEND, Cell, Door, GridMap, MapObject, Tile, TrashCan

__all__ = [
    "parse_map",
    "load_map",
    "list_worlds",
    "world_path",
]


_KINDS = ("wall", "empty", "obstacle", "door", "goal", "tile", "trash", "up", "down", "object")


_KIND_CELL = {
    "wall": Cell.WALL,
    "empty": Cell.EMPTY,
    "obstacle": Cell.OBSTACLE,
    "door": Cell.DOOR,
    "goal": Cell.DOOR,
    "tile": Cell.EMPTY,
    "trash": Cell.TRASH,
    "up": Cell.UP,
    "down": Cell.DOWN,
    "object": Cell.EMPTY,
}


_HEADER_RE = re.compile(r"^([A-Za-z_]+)\s*:\s*(.*)$")
_FLOOR_RE = re.compile(r"^floor\s+(\S+?)\s*:?\s*$")
_LEGEND_RE = re.compile(r"^(\S)\s*=\s*([a-z]+)(?:\s+([a-z]+))?$")


def _strip_comment(line: str) -> str:
    i = line.find(";")
    return line if i < 0 else line[:i]


_MAP_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")
#: The largest map: cells per side of a floor, and floors (checked before any work on the cells).
MAX_SIDE = 256
MAX_FLOORS = 8


def parse_map(text: str, *, source: str = "<map>", name: str | None = None) -> GridMap:
    r"""Parse and validate map text.

    Parameters
    ----------
    text : str
        The map file's contents.
    source : str
        Where the text came from; used in error messages.
    name : str, optional
        The world's name when the text has no ``name:`` line (default: the file stem).

    Returns
    -------
    GridMap

    Raises
    ------
    MapError
        On any fault, naming ``source:line:column`` and what was expected.

    Examples
    --------
    >>> m = parse_map("floor 0:\n#######\n#..#..#\n#..D..#\n#######\n", name="tiny")
    >>> m.doors, m.name
    ((Door(index=0, floor=0, x=3, y=2),), 'tiny')
    >>> parse_map("floor 0:\n#D#\n#..\n###\n", source="bad.map")
    Traceback (most recent call last):
    ...
    polhom_logic.exceptions.MapError: bad.map:3:3: border cell (2, 1) is '.' (empty); expected a wall '#' (or a doorway)
    """
    legend = dict(DEFAULT_LEGEND)
    header: dict[str, tuple[str, int, int]] = {}
    floors: list[list[tuple[str, int]]] = []  # per floor: (row text, line number)
    floor_lines: list[int] = []
    in_floor = False

    def err(line: int, col: int, msg: str) -> MapError:
        return MapError(f"{source}:{line}:{col}: {msg}")

    if text.startswith("\ufeff"):        # a byte-order mark (some editors write one): not part of the map
        text = text[1:]
    # only "\n" ends a line ("\r\n" too): str.splitlines would also split at U+001C-U+001E, U+2028, ...
    for lineno, raw in enumerate(text.split("\n"), start=1):
        raw = raw.removesuffix("\r")
        line = _strip_comment(raw).rstrip()
        if not line.strip():
            continue
        m = _FLOOR_RE.match(line)
        if m:
            want = len(floors)
            if want >= MAX_FLOORS:
                raise err(lineno, 1, f"more than {MAX_FLOORS} floors")
            if m.group(1) != str(want):
                raise err(lineno, 7, f"floor number {m.group(1)!r}: expected {want} (floors are numbered 0, 1, ... in order)")
            floors.append([])
            floor_lines.append(lineno)
            in_floor = True
            continue
        if in_floor:
            if len(line) > MAX_SIDE or len(floors[-1]) >= MAX_SIDE:
                raise err(lineno, 1, f"map rows longer than {MAX_SIDE} cells, or more than {MAX_SIDE} of them on a floor "
                                     f"(at most {MAX_SIDE}x{MAX_SIDE} cells)")
            floors[-1].append((line, lineno))
            continue
        m = _HEADER_RE.match(line.strip())
        if not m:
            raise err(lineno, 1, f"expected 'key: value' or 'floor 0:' before the map rows, got {line.strip()!r}")
        key, value = m.group(1), m.group(2).strip()
        col = raw.find(value) + 1 if value else len(raw) + 1
        if key == "legend":
            lm = _LEGEND_RE.match(value)
            if not lm:
                raise err(lineno, col, f"legend entry {value!r}: expected 'SYMBOL = KIND [COLOUR]' with KIND one of {', '.join(_KINDS)}")
            sym, kind, colour = lm.groups()
            if sym in ":;":
                raise err(lineno, col, f"legend symbol {sym!r} is reserved")
            if kind not in _KINDS:
                raise err(lineno, col + value.find(kind), f"unknown kind {kind!r} (known: {', '.join(_KINDS)})")
            if kind in ("object", "trash"):
                colour = colour or "grey"
                if colour not in COLOURS:
                    raise err(lineno, col + value.find(colour), f"unknown colour {colour!r} (known: {', '.join(COLOURS)})")
            elif colour is not None:
                raise err(lineno, col + value.find(colour), f"kind {kind!r} takes no colour, got {colour!r}")
            legend[sym] = (kind, colour)
        elif key in ("name", "title", "goal"):
            if key in header:
                raise err(lineno, 1, f"{key!r} given twice (first at line {header[key][1]})")
            if key == "name" and not _MAP_NAME.match(value):
                raise err(lineno, col, f"name {value!r}: expected letters, digits, '_', '-' or '.' "
                                       "(at most 64, starting with a letter or digit; it names output files)")
            header[key] = (value, lineno, col)
        else:
            raise err(lineno, 1, f"unknown key {key!r} (known: name, title, legend, goal)")

    if not floors:
        raise MapError(f"{source}: no map rows: expected a 'floor 0:' line followed by the rows of the map")
    width = height = None
    for f, rows in enumerate(floors):
        if not rows:
            raise err(floor_lines[f], 1, f"floor {f} has no rows")
        w = len(rows[0][0])
        if width is None:
            width, height = w, len(rows)
        for text_row, lineno in rows:
            if len(text_row) != width:
                raise err(lineno, min(len(text_row), width) + 1,
                          f"row has {len(text_row)} cells, expected {width} like the first row (line {floors[0][0][1]})")
        if len(rows) != height:
            raise err(floor_lines[f], 1, f"floor {f} has {len(rows)} rows, expected {height} like floor 0")
    assert width is not None and height is not None
    if width > MAX_SIDE or height > MAX_SIDE or len(floors) > MAX_FLOORS:
        raise err(floors[0][0][1], 1, f"map is {width}x{height} with {len(floors)} floors; at most {MAX_SIDE}x{MAX_SIDE} "
                                      f"cells and {MAX_FLOORS} floors")
    if width < 3 or height < 3:
        raise err(floors[0][0][1], 1, f"map is {width}x{height}; expected at least 3x3 (a wall border around free cells)")

    symbols = " ".join(legend)
    cells = np.zeros((len(floors), height, width), dtype=np.int8)
    doors, objects, trash, tiles = [], [], [], []
    goal_cells = []
    for f, rows in enumerate(floors):
        for y, (text_row, lineno) in enumerate(rows):
            for x, ch in enumerate(text_row):
                if ch not in legend:
                    raise err(lineno, x + 1, f"unknown symbol {ch!r} (expected one of: {symbols})")
                kind, colour = legend[ch]
                on_border = x in (0, width - 1) or y in (0, height - 1)
                if on_border and kind not in ("wall", "door", "goal"):
                    raise err(lineno, x + 1, f"border cell ({x}, {y}) is {ch!r} ({kind}); expected a wall '#' (or a doorway)")
                cells[f, y, x] = _KIND_CELL[kind]
                if kind in ("door", "goal"):
                    doors.append((f, y, x))
                    if kind == "goal":
                        goal_cells.append((f, x, y, lineno, x + 1))
                elif kind == "object":
                    objects.append((f, y, x, colour))
                elif kind == "trash":
                    trash.append(TrashCan(f, x, y, colour or "grey"))
                elif kind == "tile":
                    tiles.append((f, y, x))

    # stairways: '^' on floor f pairs with 'v' at the same x, y on floor f + 1
    for f, rows in enumerate(floors):
        for y, (text_row, lineno) in enumerate(rows):
            for x, _ in enumerate(text_row):
                c = cells[f, y, x]
                if c == Cell.UP:
                    other = cells[f + 1, y, x] if f + 1 < len(floors) else None
                    if other != Cell.DOWN:
                        found = "no such floor" if other is None else f"{floors[f + 1][y][0][x]!r}"
                        raise err(lineno, x + 1, f"stairway up at ({x}, {y}) on floor {f} has no partner: expected 'v' at ({x}, {y}) on floor {f + 1}, found {found}")
                elif c == Cell.DOWN:
                    other = cells[f - 1, y, x] if f >= 1 else None
                    if other != Cell.UP:
                        found = "no such floor" if other is None else f"{floors[f - 1][y][0][x]!r}"
                        raise err(lineno, x + 1, f"stairway down at ({x}, {y}) on floor {f} has no partner: expected '^' at ({x}, {y}) on floor {f - 1}, found {found}")

    door_list = tuple(Door(i, f, x, y) for i, (f, y, x) in enumerate(sorted(doors)))
    obj_list = tuple(MapObject(i, f, x, y, c) for i, (f, y, x, c) in enumerate(sorted(objects)))
    goal_door = None
    if len(goal_cells) > 1:
        _, x, y, lineno, col = goal_cells[1]
        raise err(lineno, col, f"second goal door 'G' at ({x}, {y}); expected at most one (first at ({goal_cells[0][1]}, {goal_cells[0][2]}))")
    if goal_cells:
        f, x, y, _, _ = goal_cells[0]
        goal_door = next(d.index for d in door_list if (d.floor, d.x, d.y) == (f, x, y))
    if "goal" in header:
        value, lineno, col = header["goal"]
        gm = re.fullmatch(r"(\d{1,9})\s*,\s*(\d{1,9})(?:\s*,\s*(\d{1,9}))?", value)
        if not gm:        # at most nine digits each: a longer number is no cell, and int() refuses 4,300 digits
            raise err(lineno, col, f"goal {value[:40]!r}{'...' if len(value) > 40 else ''}: "
                                   f"expected 'X,Y' or 'X,Y,FLOOR' (numbers of at most 9 digits)")
        gx, gy, gf = int(gm.group(1)), int(gm.group(2)), int(gm.group(3) or 0)
        d = next((d for d in door_list if (d.floor, d.x, d.y) == (gf, gx, gy)), None)
        if d is None:
            inside = gf < len(floors) and gx < width and gy < height
            what = f"the cell is {floors[gf][gy][0][gx]!r}" if inside else "it is outside the map"
            raise err(lineno, col, f"goal ({gx}, {gy}) on floor {gf} is not a door ({what})")
        if goal_door is not None and goal_door != d.index:
            raise err(lineno, col, f"goal ({gx}, {gy}) disagrees with the 'G' cell of the map")
        goal_door = d.index
    free = np.isin(cells, (Cell.EMPTY, Cell.UP, Cell.DOWN))
    for o in obj_list:
        free[o.floor, o.y, o.x] = False
    if not free.any():
        raise MapError(f"{source}: the map has no free cell for the agent to start on")

    rooms, door_rooms = _rooms(cells, door_list, obj_list)
    stem = Path(source).stem if source and not source.startswith("<") else "map"
    return GridMap(
        name=header.get("name", (name or stem,))[0],
        title=header.get("title", ("",))[0],
        source=source,
        cells=cells,
        doors=door_list,
        objects=obj_list,
        trash=tuple(trash),
        goal_door=goal_door,
        tiles=tuple(Tile(i, f, x, y) for i, (f, y, x) in enumerate(sorted(tiles))),
        text=text,
        rooms=rooms,
        door_rooms=door_rooms,
    )


def _rooms(cells: np.ndarray, doors: tuple[Door, ...], objects: tuple[MapObject, ...]):
    """Rooms are connected components of non-wall, non-door cells (4-neighbourhood).

    Obstacles, objects and trash cans lie inside rooms, so they count as room cells
    for connectivity; only walls and doorways separate rooms.
    """
    n_f, h, w = cells.shape
    inside = np.isin(cells, (Cell.EMPTY, Cell.OBSTACLE, Cell.TRASH, Cell.UP, Cell.DOWN))
    rooms = np.full(cells.shape, -1, dtype=np.int32)
    next_id = 0
    for f in range(n_f):
        for y in range(h):
            for x in range(w):
                if inside[f, y, x] and rooms[f, y, x] < 0:
                    rooms[f, y, x] = next_id
                    queue = deque([(x, y)])
                    while queue:
                        cx, cy = queue.popleft()
                        for nx, ny in ((cx + 1, cy), (cx - 1, cy), (cx, cy + 1), (cx, cy - 1)):
                            if 0 <= nx < w and 0 <= ny < h and inside[f, ny, nx] and rooms[f, ny, nx] < 0:
                                rooms[f, ny, nx] = next_id
                                queue.append((nx, ny))
                    next_id += 1
    door_rooms = []
    for d in doors:
        touching = set()
        for nx, ny in ((d.x + 1, d.y), (d.x - 1, d.y), (d.x, d.y + 1), (d.x, d.y - 1)):
            if 0 <= nx < w and 0 <= ny < h and rooms[d.floor, ny, nx] >= 0:
                touching.add(int(rooms[d.floor, ny, nx]))
        door_rooms.append(frozenset(touching))
    return rooms, tuple(door_rooms)


def world_path(name: str) -> Path:
    """Path of a built-in world's map file.

    Parameters
    ----------
    name : str

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> world_path("e1_two_rooms").name
    'e1_two_rooms.map'
    """
    res = resources.files("polhom_logic.domain") / "worlds" / f"{name}.map"
    return Path(str(res))


def list_worlds() -> list[str]:
    """Names of the built-in worlds, sorted.

    Returns
    -------
    list of str

    Examples
    --------
    >>> "e1_two_rooms" in list_worlds()
    True
    """
    folder = resources.files("polhom_logic.domain") / "worlds"
    return sorted(p.name[:-4] for p in folder.iterdir() if p.name.endswith(".map"))


def load_map(name_or_path: str | Path) -> GridMap:
    """Load a built-in world by name, or a map file by path.

    Parameters
    ----------
    name_or_path : str or Path
        A built-in world (``polhom worlds`` lists them) or a ``.map`` file.

    Returns
    -------
    GridMap

    Raises
    ------
    MapError
        An unknown name, an unreadable file, or a map with faults.

    Examples
    --------
    >>> m = load_map("e1_two_rooms")
    >>> (m.width, m.height, len(m.doors))
    (17, 17, 1)
    """
    user = read_user_file(name_or_path, ".map", MapError, "map file")
    if user is not None:
        return parse_map(user[0], source=user[1])
    names = list_worlds()
    if str(name_or_path) not in names:
        raise MapError(f"unknown world {str(name_or_path)!r}: expected a built-in world ({', '.join(names)}) or a path to a .map file")
    path = world_path(str(name_or_path))
    return parse_map(path.read_text(encoding="utf-8"), source=f"{name_or_path}.map", name=str(name_or_path))
