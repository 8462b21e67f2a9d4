"""Stage 1 — the domain: map files, tasks and orientation grid worlds (thesis Section 7.1)."""

from .gridmap import COLOURS, Cell, Door, GridMap, MapObject, Tile, TrashCan
from .maps import list_worlds, load_map, parse_map
from .tasks import (DISPOSED, GOAL_REWARD, HELD, LYING, STEP_REWARD, Action, CleanRooms, DropObject, PickObject,
                    ReachDoor, ReachTile, Task, action_name, parse_action)
from .world import N_NEAREST, ORIENTATIONS, VIEW_CELLS, GridWorld

__all__ = [
    "COLOURS", "Cell", "Door", "GridMap", "MapObject", "Tile", "TrashCan", "list_worlds", "load_map", "parse_map",
    "DISPOSED", "GOAL_REWARD", "HELD", "LYING", "STEP_REWARD", "Action", "CleanRooms", "DropObject",
    "PickObject", "ReachDoor", "ReachTile", "Task", "action_name", "parse_action",
    "N_NEAREST", "ORIENTATIONS", "VIEW_CELLS", "GridWorld",
]
