"""Small example policies and skills, loadable in one call (as ``sklearn.datasets`` does).

They are built on first use from the shipped worlds — value iteration, then the
abstraction search — and kept for the process, so examples and doctests need not
rebuild them; every call returns fresh copies, so a caller may change what it gets.

Examples
--------
>>> from polhom_logic.datasets import load_reach_door_policies, load_reach_door_skill
>>> graphs = load_reach_door_policies()
>>> [g.graph["policy_id"] for g in graphs]
['open_door0', 'open_door1']
>>> skill = load_reach_door_skill()
>>> skill.name, len(skill.states) > 10
('reach_door', True)
"""

from __future__ import annotations

import copy
from functools import lru_cache

from .abstraction import abstract_policies
from .domain import GridWorld, ReachDoor
from .learning import value_iteration
from .policy import policy_graph

__all__ = ["load_reach_door_policies", "load_reach_door_skill", "load_reach_door_lattice", "load_chores_skills"]


@lru_cache(maxsize=None)
def _policies(world: str) -> tuple:
    out = []
    for g in range(len(GridWorld(world).grid.doors)):
        w = GridWorld(world, ReachDoor(goal=g))
        graph = policy_graph(w, value_iteration(w).q)
        graph.graph["policy_id"] = f"{world.removeprefix('e4_types_')}_door{g}"
        out.append(graph)
    return tuple(out)


def load_reach_door_policies(world: str = "e4_types_open") -> list:
    """The optimal REACH DOOR policy graphs of every door of a shipped world (default: two doors, one room).

    Parameters
    ----------
    world : str
        A built-in world (``polhom worlds`` lists them).

    Returns
    -------
    list of networkx.MultiDiGraph

    Examples
    --------
    >>> [g.graph["task"]["goal"] for g in load_reach_door_policies()]
    [0, 1]
    """
    return [_fresh(g) for g in _policies(world)]


def _fresh(graph):
    """A copy of a policy graph that shares nothing a caller could change with ``graph``.

    ``copy.deepcopy`` gives the same but walks every scalar of every node and edge (a
    policy's dozens of raw attributes per state); here only the lists and dicts among the
    values are copied (a node's Q-values), the rest is immutable.
    """
    out = graph.copy()
    out.graph = copy.deepcopy(graph.graph)
    for _, data in out.nodes(data=True):
        for k, v in data.items():
            if isinstance(v, (list, dict, set)):
                data[k] = copy.deepcopy(v)
    for *_, data in out.edges(keys=True, data=True):
        for k, v in data.items():
            if isinstance(v, (list, dict, set)):
                data[k] = copy.deepcopy(v)
    return out


@lru_cache(maxsize=None)
def _skill(world: str, max_states: int):
    gp = abstract_policies(list(_policies(world)), max_states=max_states).general
    gp.name = "reach_door"
    return gp


def load_reach_door_skill(world: str = "e4_types_open", *, max_states: int = 30):
    """A general REACH DOOR policy abstracted from :func:`load_reach_door_policies` (at most ``max_states`` states).

    Parameters
    ----------
    world : str
        A built-in world.
    max_states : int
        Non-goal abstract states at most.

    Returns
    -------
    GeneralPolicy
        Named ``"reach_door"``.

    Examples
    --------
    >>> gp = load_reach_door_skill(max_states=10)
    >>> gp.name, len(gp.states)
    ('reach_door', 11)
    """
    return copy.deepcopy(_skill(world, max_states))


@lru_cache(maxsize=None)
def _lattice(world: str, max_states: int):
    from .utility import abstract_lattice         # utility comes after abstraction in the pipeline

    gp = abstract_lattice(list(_policies(world)), max_states=max_states).general
    gp.name = "reach_door"
    return gp


def load_reach_door_lattice(world: str = "e4_types_open", *, max_states: int = 15):
    """A REACH DOOR skill with a generalisation lattice (its top and each policy alone; ``max_states`` per node).

    Parameters
    ----------
    world : str
        A built-in world.
    max_states : int
        Abstract states the top has, and each node adds, at most.

    Examples
    --------
    >>> gp = load_reach_door_lattice()
    >>> [(n, d["policies"]) for n, d in gp.lattice().nodes(data=True)]
    [('top', ['open_door0', 'open_door1']), ('n1', ['open_door0']), ('n2', ['open_door1'])]

    Returns
    -------
    GeneralPolicy
        Named ``"reach_door"``, with :attr:`~polhom_logic.abstraction.GeneralPolicy.levels`.
    """
    return copy.deepcopy(_lattice(world, max_states))


@lru_cache(maxsize=None)
def _chores(max_states: int) -> dict:
    from .domain import DropObject, PickObject, ReachTile
    from .domain.grid.generate import generate_map

    def skill(tasks, grammar, name):
        graphs = []
        for m, task in tasks:
            w = GridWorld(m, task)
            g = policy_graph(w, value_iteration(w).q)
            g.graph.update(policy_id=f"{m.name}_{name}", converged=True, value_gap=0.0)
            graphs.append(g)
        gp = abstract_policies(graphs, grammar=grammar, seed=0, max_states=max_states).general
        gp.name = name
        return gp

    tiles = [generate_map(seed=s, rooms=2, size=(11, 9), tiles=1, name=f"tiles_{s}") for s in (0, 1)]
    rooms = [generate_map(seed=s, rooms=2, size=(11, 9), objects=1, trash=1, name=f"chores_{s}") for s in (0, 1)]
    return {"reach_door": _lattice("e4_types_open", 15),
            "climb": skill([(m, ReachTile(tile=0)) for m in tiles], "door", "climb"),
            "pick_object": skill([(m, PickObject(obj=0)) for m in rooms], "fetch", "pick_object"),
            "drop_object": skill([(m, DropObject(obj=0)) for m in rooms], "fetch", "drop_object")}


def load_chores_skills(*, max_states: int = 12) -> dict:
    """Four small first-level skills for a CLEAN ROOMS second level (``polhom_logic.experiments.chores``).

    REACH DOOR (:func:`load_reach_door_lattice`), REACH TILE (two generated worlds with a
    goal tile, run to stairways as the ``climb`` skill), PICK OBJECT and DROP OBJECT (two
    generated worlds with one object and a trash can each, the ``fetch`` grammar): quick to
    build and enough for examples; the experiment abstracts larger ones.

    Parameters
    ----------
    max_states : int
        Non-goal abstract states of each new skill at most.

    Returns
    -------
    dict
        ``reach_door``, ``climb``, ``pick_object``, ``drop_object`` -> GeneralPolicy.

    Examples
    --------
    >>> sk = load_chores_skills()
    >>> sorted(sk), sk["pick_object"].grammar
    (['climb', 'drop_object', 'pick_object', 'reach_door'], 'fetch')
    """
    return {k: copy.deepcopy(v) for k, v in _chores(max_states).items()}
