"""The shipped grammars on their worlds: what ``polhom features`` and ``polhom grammar check`` show.

A shipped grammar is shown on a world of its kind: the door grammars on ``e1_four_rooms``,
the object grammar on ``e6_objects_four_rooms`` (PICK OBJECT of object 0), the CLEAN ROOMS
second level's grammar on ``e6_two_floors`` with the chore attributes
(:func:`~polhom_logic.reuse.chores.chore_attributes`). A goal given as a cell that is a door
binds the whole door (its passage axis and rooms), as a learned REACH DOOR policy does.
"""

from __future__ import annotations

from ..domain import Cell, CleanRooms, GridWorld, PickObject, ReachDoor, goal_binding, list_worlds, load_map
from ..exceptions import TaskError

__all__ = ["GRAMMAR_WORLDS", "grammar_world", "grammar_goal", "grammar_on_world"]

#: the world a shipped grammar's features are shown on when none is given (the door grammars': e1_four_rooms)
GRAMMAR_WORLDS = {"object": "e6_objects_four_rooms", "chores": "e6_two_floors"}


def _loaded(grammar):
    """A loaded :class:`~polhom_logic.features.Grammar` as it is, else the grammar of that name or file."""
    from ..features import Grammar, load_grammar
    return grammar if isinstance(grammar, Grammar) else load_grammar(grammar)


def grammar_world(grammar_name: str, world: str | None = None) -> str:
    """``world``, or the world a grammar's features are shown on by default.

    Parameters
    ----------
    grammar_name : str
        A grammar's name (``door``, ``object``, ``chores``, ...).
    world : str, optional
        A world the caller chose; returned as it is.

    Returns
    -------
    str
        A built-in world's name or the given world.

    Examples
    --------
    >>> grammar_world("door"), grammar_world("chores"), grammar_world("door", "e1_two_rooms")
    ('e1_four_rooms', 'e6_two_floors', 'e1_two_rooms')
    """
    return world or GRAMMAR_WORLDS.get(grammar_name, "e1_four_rooms")


def grammar_goal(grammar, x: int, y: int, floor: int = 0, *, world: str | None = None) -> dict:
    """A goal binding at a cell of a grammar's world: a door's whole binding where the cell is a door.

    Parameters
    ----------
    grammar : str or Grammar
        A shipped grammar's name, a ``.grammar`` file, or a loaded grammar.
    x, y, floor : int
        The goal's cell.
    world : str, optional
        The world (default: :func:`grammar_world`).

    Returns
    -------
    dict
        The binding: ``{'x', 'y', 'floor'}``, or a door's binding (its passage axis, rooms).

    Raises
    ------
    TaskError
        Where the cell is a wall of the world or outside it (naming worlds it is a door of).

    Examples
    --------
    >>> grammar_goal("door", 8, 8, world="e1_two_rooms")["rooms"]
    [0, 1]
    >>> grammar_goal("door", 2, 3)
    {'x': 2, 'y': 3, 'floor': 0}
    """
    name = _loaded(grammar).name
    grid = load_map(grammar_world(name, world))
    inside = 0 <= floor < grid.n_floors and 0 <= x < grid.width and 0 <= y < grid.height
    if not inside or grid.cells[floor, y, x] == Cell.WALL:
        doors = [w for w in list_worlds() if load_map(w).door_at(x, y, floor) is not None][:3]
        where = f" (it is a door of {', '.join(doors)})" if doors else ""
        default = "" if world else " (the grammar's default world)"
        raise TaskError(f"goal: ({x}, {y}) on floor {floor} is {'a wall' if inside else 'outside'} of world "
                        f"{grid.name!r}{default}; give a free cell or door of it, or pass world=WORLD{where}")
    door = grid.door_at(x, y, floor)
    if door is not None and name != "object":
        return goal_binding(GridWorld(grid, ReachDoor(goal=door.index)))
    return {"x": x, "y": y, "floor": floor}


def grammar_on_world(grammar, world: str | None = None, goal: dict | None = None):
    """A grammar's feature space fitted on the states of its world.

    Parameters
    ----------
    grammar : str or Grammar
    world : str, optional
        The world (default: :func:`grammar_world`).
    goal : dict, optional
        The goal binding the observations are taken against (default: the world's own goal).

    Returns
    -------
    grammar : Grammar
    world : GridWorld
    observations : dict of str to ndarray
    space : FeatureSpace
        Fitted on ``observations``.

    Examples
    --------
    >>> g, world, obs, space = grammar_on_world("door", "e1_two_rooms")
    >>> g.name, world.n_states, len(space.features_)
    ('door', 834, 29)
    """
    from ..features import FeatureSpace, observations
    g = _loaded(grammar)
    grid = load_map(grammar_world(g.name, world))
    if g.name == "chores":              # a second level's attributes: CLEAN ROOMS and its subgoals
        from ..reuse.chores import chore_attributes
        gw = GridWorld(grid, CleanRooms())
        attributes = {**gw.attributes, **chore_attributes(gw)}
    else:
        gw = GridWorld(grid, PickObject(obj=0) if g.name == "object" and grid.objects else None)
        attributes = gw.attributes
    obs = observations(attributes, goal or goal_binding(gw))
    return g, gw, obs, FeatureSpace(g).fit(obs)
