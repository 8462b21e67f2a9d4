"""Primitive actions and the tasks of the orientation grid worlds (thesis Section 7.1).

A task says which states are goals, which actions the agent has, where episodes
start and whether the Task 2 penalty applies. Tasks are small frozen dataclasses;
:class:`~polhom_logic.domain.grid.world.GridWorld` turns a map and a task into an MDP.

Object status codes: ``LYING`` (on its map cell, which it blocks), ``HELD`` (by the
agent; at most one at a time) and ``DISPOSED`` (dropped into a trash can).

Examples
--------
>>> ReachDoor(goal=0).default_actions(n_floors=1)
(<Action.FORWARD: 0>, <Action.TURN_LEFT: 1>, <Action.TURN_RIGHT: 2>)
>>> action_name(Action.PICK_DROP)
'PICK-DROP'
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from enum import IntEnum

from ...exceptions import TaskError
from .maps import COLOURS, GridMap

__all__ = [
    "Action",
    "action_name",
    "parse_action",
    "LYING",
    "HELD",
    "DISPOSED",
    "STEP_REWARD",
    "GOAL_REWARD",
    "Task",
    "ReachDoor",
    "ReachTile",
    "PickObject",
    "DropObject",
    "CleanRooms",
    "grid_tasks",
]

STEP_REWARD = -0.25
GOAL_REWARD = 100.0

LYING, HELD, DISPOSED = 0, 1, 2


class Action(IntEnum):
    """Primitive actions; a task enables a subset (:meth:`Task.default_actions`).

    Parameters
    ----------
    value : int

    Examples
    --------
    >>> Action.FORWARD, action_name(Action.PICK_DROP)
    (<Action.FORWARD: 0>, 'PICK-DROP')
    """

    FORWARD = 0
    TURN_LEFT = 1
    TURN_RIGHT = 2
    PICK = 3
    DROP = 4
    PICK_DROP = 5
    UP_DOWN = 6


def action_name(action: Action | int) -> str:
    """The thesis' spelling of an action: ``TURN-LEFT``, ``PICK-DROP``, ``UP/DOWN``.

    Parameters
    ----------
    action : Action or int

    Returns
    -------
    str

    Examples
    --------
    >>> action_name(Action.TURN_LEFT)
    'TURN-LEFT'
    """
    a = Action(action)
    return "UP/DOWN" if a is Action.UP_DOWN else a.name.replace("_", "-")


def parse_action(text: str) -> Action:
    """Inverse of :func:`action_name` (also accepts the enum names).

    Parameters
    ----------
    text : str

    Returns
    -------
    Action

    Raises
    ------
    TaskError
        An unknown action name.

    Examples
    --------
    >>> parse_action("TURN-RIGHT"), parse_action("PICK_DROP")
    (<Action.TURN_RIGHT: 2>, <Action.PICK_DROP: 5>)
    """
    key = text.strip().upper().replace("-", "_").replace("/", "_")
    try:
        return Action[key]
    except KeyError:
        known = ", ".join(action_name(a) for a in Action)
        raise TaskError(f"unknown action {text!r} (known: {known})") from None


def _movement(n_floors: int) -> tuple[Action, ...]:
    base = (Action.FORWARD, Action.TURN_LEFT, Action.TURN_RIGHT)
    return base + ((Action.UP_DOWN,) if n_floors > 1 else ())


@dataclass(frozen=True, kw_only=True)
class Task:
    """Base class of the tasks. ``actions`` overrides the task's default action set.

    Parameters
    ----------
    actions : tuple of Action, optional

    Examples
    --------
    >>> Task.from_dict({"kind": "reach_door", "goal": 1})
    ReachDoor(actions=None, goal=1, avoid_other_doors=False, penalty=-5.0, radius=4)
    """

    actions: tuple[Action, ...] | None = None

    kind = "task"

    @property
    def label(self) -> str:
        """The task in a policy's name, e.g. ``door2`` (with its world's name: ``e1_four_rooms_door2``)."""
        return self.kind

    def default_actions(self, n_floors: int) -> tuple[Action, ...]:
        return _movement(n_floors)

    def action_set(self, n_floors: int) -> tuple[Action, ...]:
        if self.actions is None:
            return self.default_actions(n_floors)
        acts = tuple(Action(a) for a in self.actions)
        if not acts or len(set(acts)) != len(acts):
            raise TaskError(f"actions: expected distinct primitive actions, got {[action_name(a) for a in acts]}")
        return acts

    def validate(self, grid: GridMap) -> None:
        """Raise :class:`TaskError` when the task does not fit ``grid``."""

    def start_status(self, grid: GridMap) -> tuple[int, ...]:
        """Object statuses at the start of an episode."""
        return tuple(LYING for _ in grid.objects)

    def goal_test(self, grid: GridMap):
        """A function ``(floor, x, y, status) -> bool`` telling goal states."""
        raise NotImplementedError

    def to_dict(self) -> dict:
        d = {"kind": self.kind}
        for f in fields(self):
            k, v = f.name, getattr(self, f.name)
            if k == "actions":
                if v is not None:
                    d[k] = [action_name(a) for a in v]
            else:
                d[k] = list(v) if isinstance(v, tuple) else v
        return d

    @staticmethod
    def from_dict(data: dict) -> "Task":
        """Rebuild a task from :meth:`to_dict` output (no code is evaluated)."""
        if not isinstance(data, dict) or data.get("kind") not in _TASKS:
            raise TaskError(f"task: expected an object with 'kind' in {sorted(_TASKS)}, got {data!r}")
        cls = _TASKS[data["kind"]]
        kwargs = {k: v for k, v in data.items() if k != "kind"}
        if "actions" in kwargs:
            kwargs["actions"] = tuple(parse_action(a) for a in kwargs["actions"])
        if "colours" in kwargs and kwargs["colours"] is not None:
            kwargs["colours"] = tuple(kwargs["colours"])
        try:
            return cls(**kwargs)
        except TypeError as exc:
            raise TaskError(f"task {data['kind']!r}: {exc}") from None


@dataclass(frozen=True, kw_only=True)
class ReachDoor(Task):
    """Reach door ``goal`` (its index in the map). ``avoid_other_doors`` is Task 2.

    Task 2 adds ``penalty`` after any action that leaves the agent within Manhattan
    distance ``radius`` of a door, other than the goal, of the goal door's rooms.

    Parameters
    ----------
    actions : tuple of Action, optional
    goal : int
    avoid_other_doors : bool
    penalty : float
    radius : int

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
    >>> w.action_names, int(w.goal_mask.sum())
    (['FORWARD', 'TURN-LEFT', 'TURN-RIGHT'], 2)
    """

    goal: int = 0
    avoid_other_doors: bool = False
    penalty: float = -5.0
    radius: int = 4

    kind = "reach_door"

    @property
    def label(self) -> str:
        return f"door{self.goal}{'_task2' if self.avoid_other_doors else ''}"

    def validate(self, grid: GridMap) -> None:
        if not isinstance(self.goal, int) or not 0 <= self.goal < len(grid.doors):
            raise TaskError(f"goal: expected a door index 0..{len(grid.doors) - 1} of world {grid.name!r}, got {self.goal!r}")
        if grid.door_rooms and not grid.door_rooms[self.goal]:
            d = grid.doors[self.goal]
            raise TaskError(f"goal: door {self.goal} of world {grid.name!r} at ({d.x}, {d.y}) touches no room, "
                            "so no state can reach it")

    def penalised_doors(self, grid: GridMap) -> tuple:
        """Doors whose neighbourhood Task 2 penalises (empty for Task 1)."""
        if not self.avoid_other_doors:
            return ()
        rooms = grid.door_rooms[self.goal]
        return tuple(d for d in grid.doors if d.index != self.goal and grid.door_rooms[d.index] & rooms)

    def goal_test(self, grid):
        d = grid.doors[self.goal]
        where = (d.floor, d.x, d.y)
        return lambda floor, x, y, status: (floor, x, y) == where


@dataclass(frozen=True, kw_only=True)
class ReachTile(Task):
    """Reach goal tile ``tile`` (its index among the map's ``*`` cells; MiniGrid's Goal), facing any way.

    Parameters
    ----------
    actions : tuple of Action, optional
    tile : int

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, parse_map
    >>> m = parse_map("floor 0:\\n######\\n#...*#\\n######\\n", name="strip")
    >>> w = GridWorld(m, ReachTile(tile=0))
    >>> w.n_states, int(w.goal_mask.sum())
    (13, 1)
    """

    tile: int = 0

    kind = "reach_tile"

    @property
    def label(self) -> str:
        return f"tile{self.tile}"

    def validate(self, grid: GridMap) -> None:
        if not isinstance(self.tile, int) or isinstance(self.tile, bool) or not 0 <= self.tile < len(grid.tiles):
            if not grid.tiles:
                raise TaskError(f"tile: world {grid.name!r} has no goal tile ('*' in its map)")
            raise TaskError(f"tile: expected a goal tile index 0..{len(grid.tiles) - 1} of world {grid.name!r}, got {self.tile!r}")

    def goal_test(self, grid):
        t = grid.tiles[self.tile]
        where = (t.floor, t.x, t.y)
        return lambda floor, x, y, status: (floor, x, y) == where


@dataclass(frozen=True, kw_only=True)
class PickObject(Task):
    """Pick up object ``obj`` (PICK while facing it).

    Parameters
    ----------
    actions : tuple of Action, optional
    obj : int

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> GridWorld("e3_clean_rooms", PickObject(obj=0)).action_names
    ['FORWARD', 'TURN-LEFT', 'TURN-RIGHT', 'PICK']
    """

    obj: int = 0

    kind = "pick_object"

    @property
    def label(self) -> str:
        return f"pick{self.obj}"

    def default_actions(self, n_floors):
        return _movement(n_floors) + (Action.PICK,)

    def validate(self, grid):
        if not isinstance(self.obj, int) or not 0 <= self.obj < len(grid.objects):
            raise TaskError(f"obj: expected an object index 0..{len(grid.objects) - 1} of world {grid.name!r}, got {self.obj!r}")

    def goal_test(self, grid):
        k = self.obj
        return lambda floor, x, y, status: status[k] == HELD


@dataclass(frozen=True, kw_only=True)
class DropObject(Task):
    """Holding object ``obj`` from the start, drop it into a trash can (DROP while facing it).

    Parameters
    ----------
    actions : tuple of Action, optional
    obj : int

    Examples
    --------
    >>> DropObject(obj=1).to_dict()
    {'kind': 'drop_object', 'obj': 1}
    """

    obj: int = 0

    kind = "drop_object"

    @property
    def label(self) -> str:
        return f"drop{self.obj}"

    def default_actions(self, n_floors):
        return _movement(n_floors) + (Action.DROP,)

    def validate(self, grid):
        PickObject.validate(self, grid)  # same index check
        if not grid.trash:
            raise TaskError(f"world {grid.name!r} has no trash can to drop object {self.obj} into")

    def start_status(self, grid):
        return tuple(HELD if o.index == self.obj else LYING for o in grid.objects)

    def goal_test(self, grid):
        k = self.obj
        return lambda floor, x, y, status: status[k] == DISPOSED


@dataclass(frozen=True, kw_only=True)
class CleanRooms(Task):
    """Drop every object (or every object of ``colours``) into a trash can.

    Parameters
    ----------
    actions : tuple of Action, optional
    colours : tuple of str, optional

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> w = GridWorld("e3_clean_rooms", CleanRooms(colours=("blue", "red")))
    >>> w.n_states, w.action_names[-1]
    (8240, 'PICK-DROP')
    """

    colours: tuple[str, ...] | None = None

    kind = "clean_rooms"

    @property
    def label(self) -> str:
        return "clean"

    def default_actions(self, n_floors):
        return _movement(n_floors) + (Action.PICK_DROP,)

    def targets(self, grid: GridMap) -> tuple[int, ...]:
        return tuple(o.index for o in grid.objects if self.colours is None or o.colour in self.colours)

    def validate(self, grid):
        if self.colours is not None:
            bad = [c for c in self.colours if c not in COLOURS]
            if bad:
                raise TaskError(f"colours: unknown colour {bad[0]!r} (known: {', '.join(COLOURS)})")
        if not self.targets(grid):
            raise TaskError(f"world {grid.name!r} has no object to clean (colours={self.colours})")
        if not grid.trash:
            raise TaskError(f"world {grid.name!r} has no trash can")

    def goal_test(self, grid):
        targets = self.targets(grid)
        return lambda floor, x, y, status: all(status[i] == DISPOSED for i in targets)


_TASKS = {c.kind: c for c in (ReachDoor, ReachTile, PickObject, DropObject, CleanRooms)}


def _door_index(grid: GridMap, goal) -> int:
    """A door given as its index or as its cell ``(x, y)`` / ``(x, y, floor)``."""
    if isinstance(goal, (tuple, list)) and len(goal) in (2, 3) and all(isinstance(v, int) for v in goal):
        x, y, floor = (*goal, 0) if len(goal) == 2 else goal
        d = grid.door_at(x, y, floor)
        if d is None:
            raise TaskError(f"goal: ({x}, {y}) on floor {floor} is not a door of world {grid.name!r} (doors: "
                            + ", ".join(f"{e.index}=({e.x},{e.y})" for e in grid.doors) + ")")
        return d.index
    if isinstance(goal, int) and not isinstance(goal, bool):
        if not 0 <= goal < len(grid.doors):
            raise TaskError(f"goal: world {grid.name!r} has doors 0..{len(grid.doors) - 1}, got {goal}")
        return goal
    raise TaskError(f"goal: expected a door index or its cell (x, y) or (x, y, floor), got {goal!r:.60}")


def grid_tasks(grid: GridMap, task: str = "reach_door", *, goal=None, all_doors: bool = False,
               avoid_other_doors: bool = False, tile: int | None = None, obj: int | None = None,
               all_objects: bool = False, colours=None) -> list[Task]:
    """The tasks of a map that a user means by a task kind and (optionally) a goal.

    Without a goal, REACH DOOR takes the map's marked goal door, or its only door; other
    tasks take goal tile 0 or object 0.

    Parameters
    ----------
    grid : GridMap
    task : {'reach_door', 'reach_tile', 'pick_object', 'drop_object', 'clean_rooms'}
    goal : int or tuple of int, optional
        REACH DOOR's door: its index, or its cell ``(x, y)`` or ``(x, y, floor)``.
    all_doors : bool
        One REACH DOOR task per door of the map.
    avoid_other_doors : bool
        Task 2 (:class:`ReachDoor`).
    tile, obj : int, optional
        The goal tile of REACH TILE; the object of PICK / DROP OBJECT.
    all_objects : bool
        One PICK / DROP OBJECT task per object.
    colours : sequence of str, optional
        The colours CLEAN ROOMS cleans (default all).

    Returns
    -------
    list of Task

    Raises
    ------
    TaskError
        Naming the parameter, where the map lacks what the task needs or the goal is ambiguous.

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> grid_tasks(load_map("e1_two_rooms"))
    [ReachDoor(actions=None, goal=0, avoid_other_doors=False, penalty=-5.0, radius=4)]
    >>> [t.goal for t in grid_tasks(load_map("e1_four_rooms"), all_doors=True)]
    [0, 1, 2, 3]
    >>> grid_tasks(load_map("e1_four_rooms"))
    Traceback (most recent call last):
    polhom_logic.exceptions.TaskError: goal: world 'e1_four_rooms' marks no goal door and has 4 doors; pass goal=DOOR or all_doors=True
    """
    if task == "reach_door":
        if all_doors:
            if not grid.doors:
                raise TaskError(f"all_doors: world {grid.name!r} has no doors")
            goals = [d.index for d in grid.doors]
        elif goal is not None:
            goals = [_door_index(grid, goal)]
        elif grid.goal_door is not None:
            goals = [grid.goal_door]
        elif len(grid.doors) == 1:
            goals = [0]
        else:
            raise TaskError(f"goal: world {grid.name!r} marks no goal door and has {len(grid.doors)} doors; "
                            "pass goal=DOOR or all_doors=True")
        return [ReachDoor(goal=k, avoid_other_doors=avoid_other_doors) for k in goals]
    if task == "reach_tile":
        if not grid.tiles:
            raise TaskError(f"task: world {grid.name!r} has no goal tile ('*' in its map), which task='reach_tile' needs")
        return [ReachTile(tile=0 if tile is None else tile)]
    if task in ("pick_object", "drop_object"):
        if not grid.objects:
            raise TaskError(f"task: world {grid.name!r} has no objects, which task='{task}' needs")
        objs = range(len(grid.objects)) if all_objects else [0 if obj is None else obj]
        return [_TASKS[task](obj=k) for k in objs]
    if task == "clean_rooms":
        return [CleanRooms(colours=None if colours is None else tuple(colours))]
    raise TaskError(f"task: expected one of {', '.join(sorted(_TASKS))}, got {task!r:.40}")
