"""Stage 1 — the domain: any tabular MDP (:class:`TabularMDP`, the :class:`MDP` interface), and the thesis' orientation grid worlds built on it — map files, tasks, :class:`GridWorld` (thesis Section 7.1)."""

from .gridmap import COLOURS, Cell, Door, GridMap, MapObject, Tile, TrashCan
from .maps import list_worlds, load_map, parse_map
from .tasks import (DISPOSED, GOAL_REWARD, HELD, LYING, STEP_REWARD, Action, CleanRooms, DropObject, PickObject,
                    ReachDoor, ReachTile, Task, action_name, parse_action)
from .mdp import MDP, TabularMDP, check_mdp
from .world import N_NEAREST, ORIENTATIONS, VIEW_CELLS, GridWorld

__all__ = [
    "COLOURS", "Cell", "Door", "GridMap", "MapObject", "Tile", "TrashCan", "list_worlds", "load_map", "parse_map",
    "DISPOSED", "GOAL_REWARD", "HELD", "LYING", "STEP_REWARD", "Action", "CleanRooms", "DropObject",
    "PickObject", "ReachDoor", "ReachTile", "Task", "action_name", "parse_action",
    "N_NEAREST", "ORIENTATIONS", "VIEW_CELLS", "GridWorld", "MDP", "TabularMDP", "check_mdp",
]
