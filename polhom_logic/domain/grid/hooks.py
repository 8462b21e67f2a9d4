"""The grid domain's hooks: how the generic stages rebuild a grid world from a policy file, list its goal
bindings and observe ``(s, G)`` in it (registered with :func:`polhom_logic.domain.registry.register_domain`).

Examples
--------
>>> from polhom_logic.domain.registry import domain_of
>>> domain_of({"map_text": "..."}).name
'grid'
"""

from __future__ import annotations

from ..registry import DomainHooks, register_domain
from .bindings import BINDING_KINDS, grid_bindings
from .maps import parse_map
from .observe import graph_map, grid_observations, grid_observe_one, upgrade_observations
from .tasks import Task
from .world import GridWorld

__all__ = ["rebuild_grid_world", "grid_graph_bindings"]


def rebuild_grid_world(graph) -> GridWorld:
    """The :class:`GridWorld` a policy graph was learned in, from its embedded map, task and dynamics.

    Parameters
    ----------
    graph : networkx.MultiDiGraph

    Returns
    -------
    GridWorld

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> rebuild_grid_world(load_reach_door_policies()[0]).grid.name
    'e4_types_open'
    """
    gr = parse_map(graph.graph["map_text"], source=graph.graph.get("map_source", "<policy>"), name=graph.graph["world"])
    return GridWorld(gr, Task.from_dict(graph.graph["task"]), stochastic=graph.graph["stochastic"])


def grid_graph_bindings(graph, kind: str) -> list:
    """Every binding of ``kind`` (door, object, trash, tile, stair) in the map a policy graph embeds.

    Parameters
    ----------
    graph : networkx.MultiDiGraph
    kind : str

    Returns
    -------
    list of dict

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> len(grid_graph_bindings(load_reach_door_policies()[0], "door"))
    2
    """
    grid = graph_map(graph)
    return grid_bindings(grid, kind) if grid is not None and kind in BINDING_KINDS else []


#: the shipped grammar of each grid task (what ``polhom rules induce`` and ``polhom abstract`` take by default):
#: PICK and DROP take ``fetch``, as every experiment's PICK and DROP skills do (docs/decisions.md)
TASK_GRAMMARS = {"reach_door": "door", "reach_tile": "door", "pick_object": "fetch", "drop_object": "fetch",
                 "clean_rooms": "object"}


def _grid_grammar(meta: dict) -> str | None:
    """The shipped grammar for a grid policy's task (:data:`TASK_GRAMMARS`)."""
    return TASK_GRAMMARS.get((meta.get("task") or {}).get("kind"))


register_domain(DomainHooks("grid", claims=lambda meta: "map_text" in meta, rebuild=rebuild_grid_world,
                            bindings=grid_graph_bindings, observe=grid_observations, observe_one=grid_observe_one,
                            upgrade=upgrade_observations, grammar=_grid_grammar))
