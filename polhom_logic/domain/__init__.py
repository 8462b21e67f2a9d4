"""Stage 1 — the domain: any tabular MDP (:class:`TabularMDP`, :mod:`.tabular`; the :class:`MDP` interface, :mod:`.mdp`; the domain hooks, :mod:`.registry`), and the
thesis' orientation grid worlds built on it (:mod:`.grid`: map files, tasks, :class:`GridWorld`, goal bindings,
generated houses; thesis Section 7.1)."""

from .mdp import MDP, Episode, check_mdp      # first: the tabular domain registers its hooks before the grid's
from .tabular import TabularMDP
from .grid.gridmap import COLOURS, Cell, Door, GridMap, MapObject, Tile, TrashCan
from .grid.maps import list_worlds, load_map, parse_map
from .grid.tasks import (DISPOSED, GOAL_REWARD, HELD, LYING, STEP_REWARD, Action, CleanRooms, DropObject, PickObject,
                    ReachDoor, ReachTile, Task, action_name, grid_tasks, parse_action)
from .grid.bindings import (BINDING_KINDS, door_binding, goal_binding, grid_bindings, object_binding, stair_binding,
                            tile_binding, trash_binding)
from .grid.world import N_NEAREST, ORIENTATIONS, VIEW_CELLS, GridWorld

__all__ = [
    "COLOURS", "Cell", "Door", "GridMap", "MapObject", "Tile", "TrashCan", "list_worlds", "load_map", "parse_map",
    "DISPOSED", "GOAL_REWARD", "HELD", "LYING", "STEP_REWARD", "Action", "CleanRooms", "DropObject",
    "PickObject", "ReachDoor", "ReachTile", "Task", "action_name", "grid_tasks", "parse_action",
    "N_NEAREST", "ORIENTATIONS", "VIEW_CELLS", "GridWorld", "MDP", "Episode", "TabularMDP", "check_mdp",
    "BINDING_KINDS", "door_binding", "goal_binding", "grid_bindings", "object_binding", "stair_binding", "tile_binding",
    "trash_binding",
]
