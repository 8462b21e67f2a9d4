"""A validated map of an orientation grid world: cells, doorways, goal tiles, objects, trash cans, rooms.

What :func:`polhom_logic.domain.grid.maps.parse_map` returns; every part is immutable.

References
----------
S. Rajendran, *Autonomous abstraction of policies based on policy homomorphism*,
PhD thesis, UT Arlington, 2009: Section 7.1 (the grid worlds of the experiments).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

__all__ = ["Cell", "COLOURS", "DEFAULT_LEGEND", "Door", "Tile", "MapObject", "TrashCan", "GridMap"]

class Cell(IntEnum):
    """Kinds of grid cells. Objects lie on ``EMPTY`` cells and are kept apart.

    Parameters
    ----------
    value : int
        The cell code stored in :attr:`GridMap.cells`.

    Examples
    --------
    >>> Cell.WALL, Cell(3)
    (<Cell.WALL: 0>, <Cell.DOOR: 3>)
    """

    WALL = 0
    EMPTY = 1
    OBSTACLE = 2
    DOOR = 3
    TRASH = 4
    UP = 5
    DOWN = 6


#: Colour names, in the order used for the colour attribute's integer code.
COLOURS = ("red", "green", "blue", "yellow", "purple", "grey", "white", "orange", "black")


#: symbol -> (kind, colour or None)
DEFAULT_LEGEND: dict[str, tuple[str, str | None]] = {
    "#": ("wall", None),
    ".": ("empty", None),
    "X": ("obstacle", None),
    "D": ("door", None),
    "G": ("goal", None),
    "*": ("tile", None),
    "T": ("trash", "grey"),
    "^": ("up", None),
    "v": ("down", None),
    "r": ("object", "red"),
    "g": ("object", "green"),
    "b": ("object", "blue"),
    "y": ("object", "yellow"),
    "p": ("object", "purple"),
}


_CELL_SYMBOL = {Cell.WALL: "#", Cell.EMPTY: ".", Cell.OBSTACLE: "X", Cell.DOOR: "D",
                Cell.TRASH: "T", Cell.UP: "^", Cell.DOWN: "v"}


@dataclass(frozen=True)
class Door:
    """A doorway; ``index`` numbers doors in reading order (floor, row, column).

    Parameters
    ----------
    index, floor, x, y : int

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> load_map("e3_clean_rooms").doors[0]
    Door(index=0, floor=0, x=7, y=5)
    """

    index: int
    floor: int
    x: int
    y: int


@dataclass(frozen=True)
class Tile:
    """A goal tile: a floor cell a REACH TILE task ends on (MiniGrid's Goal); ``index`` in reading order.

    Parameters
    ----------
    index, floor, x, y : int

    Examples
    --------
    >>> from polhom_logic.domain import parse_map
    >>> parse_map("floor 0:\\n#####\\n#..*#\\n#####\\n").tiles
    (Tile(index=0, floor=0, x=3, y=1),)
    """

    index: int
    floor: int
    x: int
    y: int


@dataclass(frozen=True)
class MapObject:
    """An object that can be picked up; ``index`` numbers objects in reading order.

    Parameters
    ----------
    index, floor, x, y : int
    colour : str

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> load_map("e3_clean_rooms").objects[0]
    MapObject(index=0, floor=0, x=3, y=3, colour='blue')
    """

    index: int
    floor: int
    x: int
    y: int
    colour: str


@dataclass(frozen=True)
class TrashCan:
    """A trash can: an impassable cell into which a held object is dropped.

    Parameters
    ----------
    floor, x, y : int
    colour : str

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> load_map("e3_clean_rooms").trash[0]
    TrashCan(floor=0, x=15, y=3, colour='grey')
    """

    floor: int
    x: int
    y: int
    colour: str


@dataclass(frozen=True, eq=False)
class GridMap:
    """A validated world map (make one with :func:`parse_map` or :func:`load_map`).

    Parameters
    ----------
    name, title, source : str
        Its name, its title line, and where it was read from.
    cells : ndarray of shape (n_floors, height, width)
        :class:`Cell` codes; ``cells[f, y, x]``.
    doors, objects, trash : tuple
        Doorways, objects and trash cans in reading order.
    tiles : tuple of Tile
        Goal tiles (``*``) in reading order.
    goal_door : int or None
        Index of the marked goal door (``G`` or ``goal:``), if any.
    text : str
        The map text it was parsed from (embedded in policy files).
    rooms : ndarray of shape (n_floors, height, width)
        Room id of each free non-door cell (a connected component when doors count
        as walls), ``-1`` elsewhere.
    door_rooms : tuple of frozenset
        The rooms each door touches.

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> m = load_map("e3_clean_rooms")
    >>> m.cells.shape, len(m.doors), len(m.door_rooms[0])
    ((1, 20, 20), 3, 2)
    """

    name: str
    title: str
    source: str
    cells: np.ndarray
    doors: tuple[Door, ...]
    objects: tuple[MapObject, ...]
    trash: tuple[TrashCan, ...]
    goal_door: int | None = None
    text: str = field(repr=False, default="")
    rooms: np.ndarray = field(repr=False, default=None)
    door_rooms: tuple[frozenset, ...] = field(repr=False, default=())
    tiles: tuple[Tile, ...] = ()

    @property
    def n_floors(self) -> int:
        return int(self.cells.shape[0])

    @property
    def height(self) -> int:
        return int(self.cells.shape[1])

    @property
    def width(self) -> int:
        return int(self.cells.shape[2])

    def cell(self, floor: int, x: int, y: int) -> Cell:
        """The cell kind at ``(x, y)`` on ``floor``; outside the map counts as wall."""
        if 0 <= floor < self.n_floors and 0 <= x < self.width and 0 <= y < self.height:
            return Cell(int(self.cells[floor, y, x]))
        return Cell.WALL

    def door_at(self, x: int, y: int, floor: int = 0) -> Door | None:
        """The door at ``(x, y)`` on ``floor``, or ``None``."""
        for d in self.doors:
            if (d.floor, d.x, d.y) == (floor, x, y):
                return d
        return None

    def rooms_at(self, x: int, y: int, floor: int = 0) -> tuple[int, ...]:
        """The rooms a cell belongs to: its own room, the rooms a doorway joins, or none (a wall).

        Parameters
        ----------
        x, y, floor : int

        Returns
        -------
        tuple of int
            Sorted room ids (:attr:`rooms`).

        Examples
        --------
        >>> from polhom_logic.domain import load_map
        >>> m = load_map("e1_two_rooms")
        >>> d = m.doors[0]
        >>> len(m.rooms_at(d.x, d.y)), m.rooms_at(0, 0)
        (2, ())
        """
        if not (0 <= floor < self.n_floors and 0 <= x < self.width and 0 <= y < self.height):
            return ()
        r = int(self.rooms[floor, y, x])
        if r >= 0:
            return (r,)
        d = self.door_at(x, y, floor)
        return tuple(sorted(self.door_rooms[d.index])) if d is not None else ()

    def room_hops(self, rooms) -> list[int]:
        """Doorways to cross from ``rooms`` to each room (``-1``: not reachable), by room id.

        Rooms are joined by the doorways between them and by stairways (the rooms of a
        ``^`` and of the ``v`` above it).

        Parameters
        ----------
        rooms : iterable of int
            Where it starts (hop 0).

        Returns
        -------
        list of int
            One entry per room id of :attr:`rooms`.

        Examples
        --------
        >>> from polhom_logic.domain import load_map
        >>> m = load_map("e1_novel_three_rooms")
        >>> m.room_hops([0])
        [0, 1, 2]
        """
        n = int(self.rooms.max()) + 1 if self.rooms.size else 0
        adj: list[set] = [set() for _ in range(n)]
        for joined in self.door_rooms:
            for a in joined:
                adj[a] |= set(joined) - {a}
        up = np.argwhere(self.cells == Cell.UP)
        for f, y, x in up.tolist():
            a, b = int(self.rooms[f, y, x]), int(self.rooms[f + 1, y, x]) if f + 1 < self.n_floors else -1
            if a >= 0 and b >= 0:
                adj[a].add(b)
                adj[b].add(a)
        hops = [-1] * n
        queue = deque()
        for r in rooms:
            if 0 <= r < n and hops[r] < 0:
                hops[r] = 0
                queue.append(r)
        while queue:
            r = queue.popleft()
            for q in adj[r]:
                if hops[q] < 0:
                    hops[q] = hops[r] + 1
                    queue.append(q)
        return hops

    def door_axis(self, index: int) -> tuple[int, int]:
        """The passage axis of door ``index``: ``(0, 1)`` when it is crossed vertically (a door in a
        horizontal wall), ``(1, 0)`` when crossed horizontally, ``(0, 0)`` when neither is clearer."""
        d = self.doors[index]

        def open_(x, y):
            return self.cell(d.floor, x, y) not in (Cell.WALL,)
        vertical = open_(d.x, d.y - 1) + open_(d.x, d.y + 1)
        horizontal = open_(d.x - 1, d.y) + open_(d.x + 1, d.y)
        if vertical > horizontal:
            return (0, 1)
        if horizontal > vertical:
            return (1, 0)
        return (0, 0)

    def render(self, *, numbered: bool = False) -> str:
        """The map as text; with ``numbered`` doors show their index (0-9, then A-Z) and objects theirs as a letter (a-z).

        Examples
        --------
        >>> from polhom_logic.domain import load_map
        >>> load_map("e6_two_floors").render(numbered=True).splitlines()[5]
        '#......0.......#'
        >>> load_map("e6_two_floors").render(numbered=True).splitlines()[11]
        '#......#..a....#'
        """
        digits = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ"
        letters = "abcdefghijklmnopqrstuvwxyz"
        out = []
        for f in range(self.n_floors):
            grid = [[_CELL_SYMBOL[Cell(int(c))] for c in row] for row in self.cells[f]]
            for t in self.tiles:
                if t.floor == f:
                    grid[t.y][t.x] = "*"
            for o in self.objects:
                if o.floor == f:
                    grid[o.y][o.x] = letters[o.index % 26] if numbered else _colour_symbol(o.colour)
            for d in self.doors:
                if d.floor == f:
                    grid[d.y][d.x] = digits[d.index % 36] if numbered else ("G" if d.index == self.goal_door else "D")
            if self.n_floors > 1:
                out.append(f"floor {f}:")
            out.extend("".join(r) for r in grid)
        return "\n".join(out)


def _colour_symbol(colour: str) -> str:
    for sym, (kind, col) in DEFAULT_LEGEND.items():
        if kind == "object" and col == colour:
            return sym
    return "o"
