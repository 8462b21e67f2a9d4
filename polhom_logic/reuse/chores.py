"""Skills over skills for CLEAN ROOMS: roles and features relative to the subgoal a cleaning agent heads for (thesis Chapter 8).

A CLEAN ROOMS task has no one place to reach: the agent carries each object to a trash
can in turn. A policy over first-level skills (REACH DOOR, a stairway's REACH TILE, PICK
OBJECT, DROP OBJECT) is therefore named against each state's **subgoal**: empty-handed,
the nearest target object still lying; holding one, the nearest trash can
(:func:`chore_subgoals`). "Nearest" reads the map, as roles do
(:func:`~polhom_logic.reuse.hierarchy.option_roles`): the doorways and stairways between
the agent's rooms and the subgoal's (:meth:`~polhom_logic.domain.GridMap.room_hops`),
then the floors between, then the Manhattan distance, then the index — never the world's
step distances.

* :func:`chore_roles`: ``pick_object~0`` is the subgoal object's PICK skill (in the
  agent's room), ``drop_object~0`` the subgoal trash can's DROP skill, ``reach_door~0``
  the door of the agent's room towards the subgoal, ``climb~0`` the stairway end of the
  agent's room towards it — each role ranked as :func:`option_roles` ranks them, with
  the state's subgoal as the goal.
* :func:`chore_attributes`: the raw attributes a second level reads (the ``chores``
  grammar): ``sub_hops`` (doorways and stairways to the subgoal's rooms), ``sub_dfloor``
  (its floor minus the agent's), ``sub_left`` (target objects not yet disposed) and
  ``stair`` (+1 on a stairway up, −1 on one down, 0 elsewhere).
* The first level: :func:`chore_bindings` (doors, stairway ends, target objects, trash
  cans, each with its skill), :func:`climb_options` (the stair-climbing skill: a REACH
  TILE skill to the stairway, then UP/DOWN), :func:`job_at_hand` (where a binding's job
  is the one at hand; :func:`offer_where_at_hand` keeps options there) and :func:`own_chore_options` (a house's own optimal options, for
  training a second level).
* :func:`chore_policy_graph` and :func:`chore_skill_option`: the SMDP policy graph of a
  CLEAN ROOMS world over such roles, and a general policy abstracted from such graphs as
  one option, run call-and-return over the first-level options.

Examples
--------
>>> from polhom_logic.domain import GridWorld, CleanRooms, parse_map
>>> w = GridWorld(parse_map("name: two\\nfloor 0:\\n#########\\n#.r.#..T#\\n#...D...#\\n#########\\n"), CleanRooms())
>>> goals = chore_candidates(w)
>>> [(b["kind"], b["x"]) for b in goals]
[('object', 2), ('trash', 7)]
>>> sub = chore_subgoals(w)
>>> s0, s1 = w.state_id(1, 1, 1), w.state_id(1, 1, 1, status=(1,))     # empty-handed, then holding the object
>>> int(sub[s0]), int(sub[s1])
(0, 1)
>>> int(chore_attributes(w)["sub_hops"][s1])                            # the trash can is one doorway away
1
"""

from __future__ import annotations

import numpy as np

from ..domain import DISPOSED, HELD, LYING, GridWorld
from ..domain.grid.maps import Cell
from ..exceptions import ParameterError
from ..domain.grid.observe import hops_from_rooms
from ..domain.grid.bindings import goal_binding, grid_bindings
from .hierarchy import Roles, option_roles, skill_options, smdp_policy_graph
from .options import Option, general_options, in_binding_rooms, shortest_path_option

__all__ = ["chore_candidates", "chore_subgoals", "chore_attributes", "chore_roles", "chore_policy_graph",
           "chore_skill_option", "chore_bindings", "own_chore_options", "climb_options", "job_at_hand", "offer_where_at_hand", "SKILL_KINDS", "PASSAGES"]

#: The first-level skills of a CLEAN ROOMS second level: option name and the kind of binding it takes.
SKILL_KINDS = (("reach_door", "door"), ("climb", "stair"), ("pick_object", "object"), ("drop_object", "trash"))
#: Doors and stairways are one family of roles, ``way``: the passage out of the agent's room towards its subgoal.
PASSAGES = {"reach_door": "way", "climb": "way"}


def _check(world: GridWorld) -> None:
    if world.task.kind != "clean_rooms":
        raise ParameterError(f"world: expected a CLEAN ROOMS task, got {world.task.kind!r} in {world.grid.name!r}")


def chore_candidates(world: GridWorld) -> list[dict]:
    """The subgoals a CLEAN ROOMS world can have: its target objects (where they lie at the start), then its trash cans.

    Parameters
    ----------
    world : GridWorld
        A world with a CLEAN ROOMS task.

    Returns
    -------
    list of dict
        Goal bindings (:func:`~polhom_logic.policy.object_binding`, :func:`~polhom_logic.policy.trash_binding`).

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, CleanRooms
    >>> [b["kind"] for b in chore_candidates(GridWorld("e3_clean_rooms", CleanRooms()))]
    ['object', 'object', 'trash']
    """
    _check(world)
    targets = set(world.task.targets(world.grid))
    return [b for b in grid_bindings(world.grid, "object") if b["index"] in targets] + grid_bindings(world.grid, "trash")


def _status(world: GridWorld) -> np.ndarray:
    return np.array([st for *_, st in world.states], dtype=np.int64).reshape(world.n_states, -1)


def _hops_to(world: GridWorld, binding: dict) -> np.ndarray:
    """Doorways and stairways between each state's rooms and the binding's (0 on the binding itself, ``FAR``: none)."""
    at = world.attributes
    on = (at["x"] == binding["x"]) & (at["y"] == binding["y"]) & (at["floor"] == binding.get("floor", 0))
    return hops_from_rooms(binding["room_hops"], at["room_a"], at["room_b"], on)


def chore_subgoals(world: GridWorld) -> np.ndarray:
    """Each state's subgoal: the nearest lying target object when empty-handed, the nearest trash can when holding one.

    Nearest by the doorways and stairways between the rooms, then the floors, then the
    Manhattan distance, then the index (the order of :func:`chore_candidates`).

    Parameters
    ----------
    world : GridWorld
        A world with a CLEAN ROOMS task.

    Returns
    -------
    ndarray of int, shape (n_states,)
        Index into :func:`chore_candidates` (``-1`` at goal states).

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, CleanRooms
    >>> w = GridWorld("e3_clean_rooms", CleanRooms())
    >>> sub = chore_subgoals(w)
    >>> sorted(set(sub.tolist()))
    [-1, 0, 1, 2]
    """
    goals = chore_candidates(world)
    at, status = world.attributes, _status(world)
    holding = (status == HELD).any(axis=1)
    keys = np.full((len(goals), world.n_states), np.iinfo(np.int64).max)
    for c, b in enumerate(goals):
        hops = _hops_to(world, b)
        dz = np.abs(at["floor"] - b.get("floor", 0))
        dist = np.abs(at["x"] - b["x"]) + np.abs(at["y"] - b["y"])
        key = (hops * 1000 + np.minimum(dz, 999)) * 100_000 + dist
        ok = holding if b["kind"] == "trash" else ~holding & (status[:, b["index"]] == LYING)
        keys[c] = np.where(ok, key, keys[c])
    sub = keys.argmin(axis=0) if goals else np.zeros(world.n_states, dtype=np.int64)
    none = ~(keys < np.iinfo(np.int64).max).any(axis=0) if goals else np.ones(world.n_states, dtype=bool)
    return np.where(none | world.goal_mask, -1, sub).astype(np.int64)


def chore_attributes(world: GridWorld, subgoals: np.ndarray | None = None) -> dict:
    """The raw attributes a second level over CLEAN ROOMS reads (the ``chores`` grammar's).

    Parameters
    ----------
    world : GridWorld
        A world with a CLEAN ROOMS task.
    subgoals : ndarray, optional
        :func:`chore_subgoals` (computed when not given).

    Returns
    -------
    dict of ndarray
        ``sub_hops`` (doorways and stairways between the agent's rooms and the subgoal's;
        0 at goal states), ``sub_dfloor`` (the subgoal's floor minus the agent's),
        ``sub_left`` (target objects not yet disposed), ``stair`` (+1 on ``^``, −1 on
        ``v``, 0 elsewhere).

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, CleanRooms
    >>> w = GridWorld("e3_clean_rooms", CleanRooms())
    >>> a = chore_attributes(w)
    >>> int(a["sub_left"].max()), int(a["sub_left"][w.goal_mask].max())
    (2, 0)
    """
    goals = chore_candidates(world)
    sub = chore_subgoals(world) if subgoals is None else np.asarray(subgoals)
    at, status = world.attributes, _status(world)
    hops = np.zeros(world.n_states, dtype=np.int64)
    dfloor = np.zeros(world.n_states, dtype=np.int64)
    for c, b in enumerate(goals):
        here = sub == c
        hops = np.where(here, _hops_to(world, b), hops)
        dfloor = np.where(here, b.get("floor", 0) - at["floor"], dfloor)
    targets = list(world.task.targets(world.grid))
    left = (status[:, targets] != DISPOSED).sum(axis=1) if targets else np.zeros(world.n_states, dtype=np.int64)
    cells = world.grid.cells[at["floor"], at["y"], at["x"]]
    stair = np.where(cells == Cell.UP, 1, np.where(cells == Cell.DOWN, -1, 0))
    return {"sub_hops": hops, "sub_dfloor": dfloor, "sub_left": left.astype(np.int64), "stair": stair.astype(np.int64)}


def chore_roles(world: GridWorld, options: list[Option], goals: list[dict], subgoals: np.ndarray | None = None) -> Roles:
    """Name each state's first-level options by role, ranked against the state's subgoal.

    At each state the roles are those of :func:`~polhom_logic.reuse.hierarchy.option_roles`
    with the state's subgoal (:func:`chore_subgoals`) as the goal, doors and stairways one
    family ``way`` (:data:`PASSAGES`); each family has as many roles as any state has.

    Parameters
    ----------
    world : GridWorld
        A world with a CLEAN ROOMS task.
    options : list of Option
    goals : list of dict
        The options' goal bindings, in the same order.
    subgoals : ndarray, optional

    Returns
    -------
    Roles
        No role at goal states.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, CleanRooms, parse_map
    >>> from polhom_logic.reuse import Option
    >>> w = GridWorld(parse_map("name: two\\nfloor 0:\\n#########\\n#.r.#..T#\\n#...D...#\\n#########\\n"), CleanRooms())
    >>> b = chore_candidates(w)
    >>> n = w.n_states
    >>> opts = [Option(f"{k}[0]", np.ones(n, bool), np.zeros(n, int), np.zeros(n, bool)) for k in ("pick_object", "drop_object")]
    >>> r = chore_roles(w, opts, b)
    >>> left, right = w.state_id(1, 1, 1), w.state_id(6, 1, 1, status=(1,))   # by the object; by the trash, holding it
    >>> r.names, [r.option(left, n) for n in r.names], [r.option(right, n) for n in r.names]
    (['pick_object~0', 'drop_object~0'], [0, -1], [-1, 1])
    """
    cands = chore_candidates(world)
    sub = chore_subgoals(world) if subgoals is None else np.asarray(subgoals)
    per = [option_roles(world, options, goals, goal=c, families=PASSAGES) for c in cands]
    width: dict = {}
    for p in per:
        for sk, kind, r in p.skills:
            width[sk] = (kind, max(width.get(sk, (kind, 0))[1], r + 1))
    skills = [(sk, kind, r) for sk, (kind, w) in width.items() for r in range(w)]
    names = [f"{sk}~{r}" for sk, _, r in skills]
    table = np.full((world.n_states, len(names)), -1, dtype=np.int64)
    for c, p in enumerate(per):
        rows = sub == c
        for j, n in enumerate(p.names):
            table[rows, names.index(n)] = p.table[rows, j]
    return Roles(names, table, skills)


def chore_policy_graph(world: GridWorld, options: list[Option], goals: list[dict], *, slack: float = 0.0,
                       gamma: float = 0.99, table=None):
    """The SMDP policy graph of a CLEAN ROOMS world over its first-level options, named by subgoal roles.

    :func:`~polhom_logic.reuse.hierarchy.smdp_policy_graph` with :func:`chore_roles`, its
    nodes carrying :func:`chore_attributes` beside the world's own.

    Parameters
    ----------
    world : GridWorld
        A deterministic world with a CLEAN ROOMS task.
    options : list of Option
    goals : list of dict
        The options' goal bindings.
    slack, gamma : float
        As :func:`~polhom_logic.reuse.hierarchy.smdp_policy_graph`'s.
    table : MacroTable, optional

    Returns
    -------
    networkx.MultiDiGraph

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, CleanRooms, parse_map
    >>> w = GridWorld(parse_map("name: two_floors\\nfloor 0:\\n#######\\n#.^.#.#\\n#...D.#\\n#######\\n"
    ...                         "floor 1:\\n#######\\n#.v.r.#\\n#....T#\\n#######\\n"), CleanRooms())
    >>> opts, goals = own_chore_options(w)
    >>> g = chore_policy_graph(w, opts, goals, slack=10)
    >>> sorted({d["action"] for *_, d in g.edges(data=True)})
    ['TURN-LEFT', 'TURN-RIGHT', 'UP/DOWN', 'drop_object~0', 'pick_object~0', 'way~0']

    References
    ----------
    Rajendran (2009), Chapter 8 (skills at several levels); Section 3.2 (SMDPs and options).
    """
    sub = chore_subgoals(world)
    roles = chore_roles(world, options, goals, sub)
    return smdp_policy_graph(world, options, roles, slack=slack, gamma=gamma, table=table,
                             attributes=chore_attributes(world, sub))


def chore_skill_option(general, world: GridWorld, options: list[Option], goals: list[dict], *, name: str = "clean_rooms",
                       weight: float = 1.0, bound: int = 5000, execution: str = "call") -> Option:
    """A second-level CLEAN ROOMS skill (abstracted from :func:`chore_policy_graph` graphs) as one option in ``world``.

    Parameters
    ----------
    general : GeneralPolicy
    world : GridWorld
        A world with a CLEAN ROOMS task.
    options : list of Option
        The first-level options the skill's roles name.
    goals : list of dict
        Their goal bindings.
    name : str
    weight : float
    bound : int
        Step cap of one call.
    execution : {"call", "polled"}

    Returns
    -------
    Option or ChainOption

    Examples
    --------
    >>> from polhom_logic.abstraction import abstract_policies
    >>> from polhom_logic.domain import GridWorld, CleanRooms, parse_map
    >>> w = GridWorld(parse_map("name: two_floors\\nfloor 0:\\n#######\\n#.^.#.#\\n#...D.#\\n#######\\n"
    ...                         "floor 1:\\n#######\\n#.v.r.#\\n#....T#\\n#######\\n"), CleanRooms())
    >>> opts, goals = own_chore_options(w)
    >>> g = chore_policy_graph(w, opts, goals, slack=10)
    >>> g.graph.update(policy_id="two_floors", converged=True, value_gap=0.0)
    >>> gp = abstract_policies([g], grammar="chores", seed=0).general
    >>> [(b.action, str(gp.ruleset.rules[b.id])) for b in gp.decision_states][1:3]
    [('drop_object~0', 'ISR ∧ HOLD'), ('pick_object~0', 'ISR ∧ ¬HOLD ∧ LEFT ≥ 1')]
    >>> o = chore_skill_option(gp, w, opts, goals)
    >>> o.name, round(float(o.available.mean()), 3)
    ('clean_rooms', 0.986)

    References
    ----------
    Rajendran (2009), Chapter 8; Sutton, Precup and Singh (1999), call-and-return options.
    """
    sub = chore_subgoals(world)
    return skill_options(general, world, options, chore_roles(world, options, goals, sub), goal=goal_binding(world),
                         name=name, weight=weight, bound=bound, execution=execution,
                         attributes=chore_attributes(world, sub))


def chore_bindings(world: GridWorld) -> list[tuple[str, dict]]:
    """Every first-level binding of a CLEAN ROOMS world, with the skill that takes it (:data:`SKILL_KINDS`).

    Doors, stairway ends, the task's target objects and the trash cans, in that order.

    Parameters
    ----------
    world : GridWorld

    Returns
    -------
    list of (str, dict)

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, CleanRooms
    >>> [(n, b["index"]) for n, b in chore_bindings(GridWorld("e3_clean_rooms", CleanRooms()))][-3:]
    [('pick_object', 0), ('pick_object', 1), ('drop_object', 0)]
    """
    targets = set(world.task.targets(world.grid))
    return [(name, b) for name, kind in SKILL_KINDS for b in grid_bindings(world.grid, kind)
            if kind != "object" or b["index"] in targets]


def _arrival(world: GridWorld, kind: str, b: dict, status: np.ndarray) -> np.ndarray:
    """Where an option bound to ``b`` has done its job: on the cell (door, stairway end), holding the object, or
    empty-handed facing the trash can (a drop happens only there)."""
    at = world.attributes
    if kind == "object":
        return status[:, b["index"]] == HELD
    if kind == "trash":
        front = (at["x"] + at["fx"] == b["x"]) & (at["y"] + at["fy"] == b["y"]) & (at["floor"] == b.get("floor", 0))
        return ~(status == HELD).any(axis=1) & front
    if kind == "stair":
        return (at["x"] == b["x"]) & (at["y"] == b["y"]) & (at["floor"] == _far_end(b))
    return (at["x"] == b["x"]) & (at["y"] == b["y"]) & (at["floor"] == b.get("floor", 0))


def job_at_hand(world: GridWorld, binding: dict) -> np.ndarray:
    """Where the job of a binding's option is at hand: a PICK option's where its object lies and the agent holds
    nothing, a DROP option's where the agent holds an object; a door's or a stairway's everywhere.

    Parameters
    ----------
    world : GridWorld
    binding : dict

    Returns
    -------
    ndarray of bool, shape (n_states,)

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, CleanRooms
    >>> w = GridWorld("e3_clean_rooms", CleanRooms())
    >>> obj, trash = [b for _, b in chore_bindings(w)][-2:]
    >>> s = w.start_states[0]                              # nothing held at the start
    >>> bool(job_at_hand(w, obj)[s]), bool(job_at_hand(w, trash)[s])
    (True, False)
    """
    kind = binding.get("kind")
    if kind not in ("object", "trash"):
        return np.ones(world.n_states, dtype=bool)
    status = _status(world)
    holding = (status == HELD).any(axis=1)
    return ~holding & (status[:, binding["index"]] == LYING) if kind == "object" else holding


def offer_where_at_hand(options: list, world: GridWorld, goals: list) -> list:
    """Keep each option available (and going on, :attr:`~polhom_logic.reuse.Option.continues`) only where its
    binding's job is at hand (:func:`job_at_hand`); changed in place.

    Parameters
    ----------
    options : list of Option
    world : GridWorld
    goals : list of dict
        Each option's binding.

    Returns
    -------
    list of Option
        ``options``.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, CleanRooms
    >>> from polhom_logic.datasets import load_chores_skills
    >>> w = GridWorld("e3_clean_rooms", CleanRooms())
    >>> trash = [b for _, b in chore_bindings(w)][-1:]
    >>> drop = general_options(load_chores_skills()["drop_object"], w, goals=trash)
    >>> s = w.start_states[0]                              # nothing held at the start
    >>> bool(offer_where_at_hand(drop, w, trash)[0].available[s]), int(drop[0].action[s])
    (False, -1)
    """
    for o, b in zip(options, goals):
        here = job_at_hand(world, b)
        o.available &= here
        if o.continues is not None:
            o.continues = o.continues & here
        o.action[~o.may_run] = -1
    return options


def _far_end(b: dict) -> int:
    """The floor a stairway end leads to: up from its ``^`` (even index), down from its ``v``."""
    return b["floor"] + 1 if b["index"] % 2 == 0 else b["floor"] - 1


def climb_options(general, world: GridWorld, *, name: str = "climb", weight: float = 1.0, bound: int = 100) -> list[Option]:
    """A stair-climbing skill: a REACH TILE skill run to each stairway end, then UP/DOWN; it ends on the other floor.

    Parameters
    ----------
    general : GeneralPolicy
        A REACH TILE skill (its rules read the position of the tile: here the stairway's cell).
    world : GridWorld
        A world whose action set has UP/DOWN.
    name : str
    weight : float
    bound : int

    Returns
    -------
    list of Option
        ``NAME[i]`` for stairway end ``i`` (:func:`~polhom_logic.policy.stair_binding`),
        local to the end's floor and rooms (``general_options(..., local=True)``).

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, CleanRooms
    >>> from polhom_logic.domain.grid.generate import generate_map
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> w = GridWorld(generate_map(seed=1, rooms=2, size=(11, 9), floors=2, objects=1, trash=1), CleanRooms())
    >>> up, down = climb_options(load_reach_door_skill(), w)
    >>> b = grid_bindings(w.grid, "stair")[0]
    >>> s = w.state_id(b["x"], b["y"], 0, floor=0)        # on the stairway up
    >>> w.action_names[up.action[s]], bool(up.available[s]), bool(down.arrived[s])
    ('UP/DOWN', True, True)
    """
    if "UP/DOWN" not in world.action_names:
        raise ParameterError(f"world: expected UP/DOWN among the actions of {world.grid.name!r}, got {world.action_names}")
    updown = world.action_names.index("UP/DOWN")
    at = world.attributes
    goals = grid_bindings(world.grid, "stair")
    out = []
    for o, b in zip(general_options(general, world, name=name, goals=goals, weight=weight, bound=bound, local=True), goals):
        on = (at["x"] == b["x"]) & (at["y"] == b["y"]) & (at["floor"] == b["floor"])
        arrived = _arrival(world, "stair", b, None)
        available = (o.available | on) & ~arrived & ~world.goal_mask
        action = np.where(on, updown, np.where(available, o.action, -1))
        out.append(Option(o.name, available, np.where(available, action, -1), arrived, weight, bound))
    return out


def own_chore_options(world: GridWorld, *, weight: float = 1.0) -> tuple[list[Option], list[dict]]:
    """The world's own optimal first-level options, one per binding of :func:`chore_bindings` (for training a second level).

    Each does its job (on a door's cell, on the far floor of a stairway, holding its
    object, empty-handed facing its trash can) by the fewest steps
    (:func:`~polhom_logic.reuse.options.shortest_path_option` on the world's deterministic
    dynamics, the job's states terminal). It is available where it
    can do the job from, on its binding's floor in the binding's rooms (as
    ``general_options(..., local=True)``), and where the job is the one at hand: a PICK
    option where its object lies and the agent holds nothing, a DROP option where the
    agent holds one. Training policies over such options keep what a state's features say
    and what its option does in step: a second level learns the roles, not the first
    level's mistakes.

    Parameters
    ----------
    world : GridWorld
        A deterministic world with a CLEAN ROOMS task.
    weight : float

    Returns
    -------
    options : list of Option
        Named ``SKILL[index]``.
    goals : list of dict
        Their bindings.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, CleanRooms, parse_map
    >>> w = GridWorld(parse_map("name: two\\nfloor 0:\\n#########\\n#.r.#..T#\\n#...D...#\\n#########\\n"), CleanRooms())
    >>> opts, goals = own_chore_options(w)
    >>> [o.name for o in opts]
    ['reach_door[0]', 'pick_object[0]', 'drop_object[0]']
    >>> s = w.state_id(1, 1, 1)            # empty-handed, two cells west of the object, facing south
    >>> bool(opts[1].available[s]), w.action_names[opts[1].action[s]]
    (True, 'TURN-LEFT')
    """
    _check(world)
    if world.stochastic:
        raise ParameterError("world: expected a deterministic world (own options are solved on its dynamics)")
    status = _status(world)
    options, goals = [], []
    for name, b in chore_bindings(world):
        done = _arrival(world, b["kind"], b, status)
        options.append(shortest_path_option(world, f"{name}[{b['index']}]", done,
                                            in_binding_rooms(world, b) & job_at_hand(world, b), weight=weight))
        goals.append(b)
    return options, goals
