"""Skills over skills: policies that choose skills, abstracted and run as skills again (thesis Chapter 8).

The thesis names building skills at several levels as its future work. Here a second
level is made of the same pieces as the first:

1. **Roles.** A first-level option is bound to one door ("reach door 3"), and door 3 of
   one house means nothing in another. A policy over options is therefore written with
   *role* actions: ``reach_door~r`` is the option of the ``r``-th door of the agent's
   room(s), the doors ordered by how near they lead to the task's goal: the goal itself
   first, then by the doorways between the goal's rooms and the rooms on the door's far
   side (the map's rooms, not its distances), then by floor, then by the Manhattan length of the way through the door (agent to door
   plus door to goal) (:func:`option_roles`). So ``reach_door~0`` is the door towards the
   goal's room; the agent on a door does not count that door. Roles read the map's rooms
   and positions, never the world's step distances to the goal.
2. **SMDP policy graphs.** :func:`smdp_values` solves a deterministic world's task over
   primitive actions and options exactly (value iteration on the options' macro table);
   :func:`smdp_policy_graph` turns its greedy policy into a policy graph whose edges may
   be options: an option edge goes from where the option starts to where it ends, with
   ``T`` its probability, ``reward`` its discounted return and ``tau`` its primitive
   steps. Among equally good choices the graph keeps the options that run more than one
   step (the fewest decisions: the thesis' utility is decision reduction). The abstraction search and the verifier
   read it as any policy graph: the homomorphism conditions (Definitions 2–5) hold on
   ``T(s, o, s') = Σ_n T(s, o, s', n)``, the probability of ending in ``s'`` whatever the
   duration. Ravindran and Barto's SMDP homomorphism also asks the durations to agree;
   general policies over houses of different sizes cannot, and this library does not
   ask it (``docs/decisions.md``).
3. **Second-level options.** :func:`skill_options` runs a general policy over roles as
   an option. By default *call and return* (Sutton, Precup and Singh 1999): where it
   starts, and wherever a called option ends, its most general holding rule names a
   primitive action or a role, the role names a first-level option, and that option runs
   to its own end (:class:`~polhom_logic.reuse.ChainOption`; deterministic worlds, where
   :func:`~polhom_logic.reuse.macro_table` chains the called options' outcomes, so every
   learner of this package runs it). Or *polled* (Dietterich 2000): it decides at every
   primitive step, an ordinary :class:`~polhom_logic.reuse.Option` usable in any world;
   it ends wherever its rules stop holding, which inside a room is often.

Examples
--------
>>> from polhom_logic.domain import GridWorld, ReachTile
>>> from polhom_logic.domain.grid.generate import generate_map
>>> from polhom_logic.datasets import load_reach_door_skill
>>> from polhom_logic.reuse import general_options, bindings
>>> w = GridWorld(generate_map(seed=3, rooms=4, size=(17, 13), tiles=1), ReachTile(tile=0))
>>> doors = general_options(load_reach_door_skill(), w, name="reach_door")
>>> roles = option_roles(w, doors, bindings(w, "door"))
>>> g = smdp_policy_graph(w, doors, roles)
>>> g.graph["actions"]
['FORWARD', 'TURN-LEFT', 'TURN-RIGHT', 'reach_door~0', 'reach_door~1']
>>> sum(1 for *_, d in g.edges(data=True) if d["tau"] > 1) > 0      # some states choose a door skill
True
"""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
import numpy as np

from ..domain import GridWorld, ReachDoor
from ..exceptions import ParameterError
from ..domain.grid.bindings import goal_binding
from ..policy import graph_skeleton
from .options import ChainOption, Option, _action_index, _decisions, shortest_path_option
from .macro import MacroTable, macro_table

__all__ = ["Roles", "own_door_options", "option_roles", "smdp_values", "smdp_policy_graph", "skill_options"]


def own_door_options(world: GridWorld) -> list[Option]:
    """A house's own REACH DOOR options ``reach_door[k]``, one per door: the fewest steps to it.

    Each is solved on the map's deterministic dynamics with door ``k`` as the only goal
    (:func:`~polhom_logic.reuse.options.shortest_path_option`), so a path may cross the
    house's other doors, its own goal door among them; it is available wherever ``world``
    is not at its goal, and so also in a stochastic ``world`` of the map. It arrives on
    door ``k``'s cell in the orientations its own world's goal has.

    Parameters
    ----------
    world : GridWorld
        A REACH DOOR world (the options' states are its states).

    Returns
    -------
    list of Option

    Raises
    ------
    ParameterError
        Where the world's task is not REACH DOOR.

    Examples
    --------
    >>> [o.name for o in own_door_options(GridWorld("e1_four_rooms", ReachDoor(goal=1)))]
    ['reach_door[0]', 'reach_door[1]', 'reach_door[2]', 'reach_door[3]']
    """
    if world.task.kind != "reach_door":
        raise ParameterError(f"world: expected a REACH DOOR world, got a {world.task.kind} world of {world.grid.name!r}")
    out = []
    for k in range(len(world.grid.doors)):
        wk = GridWorld(world.grid, ReachDoor(goal=k))      # its states, numbered (and at door k, oriented) by its goal
        own = shortest_path_option(wk, f"reach_door[{k}]", wk.goal_mask)
        at = {st: j for j, st in enumerate(wk.states)}
        j = np.array([at.get(st, -1) for st in world.states])
        known = j >= 0
        available = known & own.available[j] & ~world.goal_mask
        out.append(Option(own.name, available, np.where(available, own.action[j], -1), known & own.arrived[j],
                          1.0, 10 * world.n_states))
    return out


@dataclass
class Roles:
    """Which first-level option each role names, state by state.

    Parameters
    ----------
    names : list of str
        The role actions, ``SKILL~r`` (by skill, rank 0 first).
    table : ndarray of int, shape (n_states, len(names))
        ``table[s, r]``: the index of the option role ``r`` names at ``s`` (``-1``: none).
    skills : list of (str, str, int)
        Each role's skill name, the kind its options bind to, and its rank.

    Examples
    --------
    >>> import numpy as np
    >>> r = Roles(["reach_door~0"], np.array([[1], [-1]]), [("reach_door", "door", 0)])
    >>> r.option(0, "reach_door~0"), r.option(1, "reach_door~0")
    (1, -1)
    """

    names: list
    table: np.ndarray
    skills: list

    def option(self, s: int, role: str) -> int:
        """The option index ``role`` names at state ``s`` (``-1``: none)."""
        return int(self.table[s, self.names.index(role)])

    def describe(self) -> dict:
        """The graph attribute ``options`` of an SMDP policy graph: each role's skill, kind and rank."""
        return {n: {"skill": sk, "kind": kind, "rank": r} for n, (sk, kind, r) in zip(self.names, self.skills)}


def _skill_of(option) -> str:
    """``reach_door`` of ``reach_door[3]``: the skill an option runs."""
    return option.name.split("[", 1)[0]


def _beyond(binding: dict, G: dict, here: set, hops: list) -> int:
    """How far from the goal a binding leads: -1 for the goal itself, else the doorways from the
    goal's rooms to the binding's rooms on the far side (its own rooms when it has no far side)."""
    if (binding["x"], binding["y"], binding.get("floor", 0)) == (G["x"], G["y"], G.get("floor", 0)):
        return -1
    rooms = [r for r in binding["rooms"] if r not in here] or list(binding["rooms"])
    far = [hops[r] for r in rooms if 0 <= r < len(hops) and hops[r] >= 0]
    return min(far) if far else 1 << 30


def option_roles(world: GridWorld, options: list, goals: list, goal: dict | None = None,
                 families: dict | None = None) -> Roles:
    """Name each state's first-level options by role: the ``r``-th binding of the agent's room(s) nearest the goal.

    A state's bindings are those on its floor whose rooms include the state's (a
    stairway end joins the rooms of both its floors, so only the end on the agent's floor
    counts). Bindings are ranked: the goal itself first, then by the doorways between the goal's
    rooms and the binding's rooms on the far side from the agent (the goal's ``room_hops``),
    then the floor difference, then the Manhattan distance from the agent's
    cell to the binding plus the binding's to the goal, then the index.

    Options are grouped by skill (the name before ``[``: ``reach_door[3]`` runs
    ``reach_door``); each skill's roles are ``SKILL~0, SKILL~1, ...``.

    Parameters
    ----------
    world : GridWorld
    options : list of Option
        One per binding of ``goals``, in the same order.
    goals : list of dict
        The options' goal bindings (with ``kind, x, y, floor, rooms``: :func:`~polhom_logic.reuse.bindings`).
    goal : dict, optional
        The task's goal binding the bindings are ranked against (default: the world's task's).
    families : dict, optional
        Skills whose options share one family of roles, ``{skill: family}``: e.g. doors and
        stairways as one ``way`` (the passage towards the goal, whichever it is).

    Returns
    -------
    Roles

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.reuse import general_options, bindings
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> w = GridWorld("e1_novel_three_rooms", ReachDoor(goal=2))
    >>> doors = general_options(load_reach_door_skill(), w, name="reach_door")
    >>> r = option_roles(w, doors, bindings(w, "door"))
    >>> r.names, r.option(w.state_id(2, 2, 0), "reach_door~0")
    (['reach_door~0', 'reach_door~1', 'reach_door~2'], 1)

    References
    ----------
    Rajendran (2009), Chapter 8 (skills at several levels of abstraction, future work).
    """
    if len(options) != len(goals):
        raise ParameterError(f"goals: expected one binding per option ({len(options)}), got {len(goals)}")
    missing = [i for i, b in enumerate(goals) if not isinstance(b, dict) or not {"x", "y", "rooms"} <= set(b)]
    if missing:
        raise ParameterError(f"goals[{missing[0]}]: expected a binding with x, y and rooms (polhom_logic.reuse.bindings)")
    G = goal_binding(world) if goal is None else goal
    gf = G.get("floor", 0)
    hops = G.get("room_hops") or world.grid.room_hops(G.get("rooms") or world.grid.rooms_at(G["x"], G["y"], gf))
    at = world.attributes
    cells: dict = {}
    for s, cell in enumerate(zip(at["floor"].tolist(), at["x"].tolist(), at["y"].tolist())):
        cells.setdefault(cell, []).append(s)
    here = {cell: set(world.grid.rooms_at(cell[1], cell[2], cell[0])) for cell in cells}
    names, skills, columns = [], [], []
    families = families or {}
    family = [families.get(_skill_of(o), _skill_of(o)) for o in options]
    for sk in dict.fromkeys(family):          # role families in order of first appearance
        mine = [k for k in range(len(options)) if family[k] == sk]
        via = {k: abs(goals[k]["x"] - G["x"]) + abs(goals[k]["y"] - G["y"]) for k in mine}
        table = np.full((world.n_states, len(mine)), -1, dtype=np.int64)
        for cell, states in cells.items():
            f, x, y = cell
            ranked = sorted((k for k in mine if set(goals[k]["rooms"]) & here[cell] and goals[k].get("floor", 0) == f),
                            key=lambda k: (_beyond(goals[k], G, here[cell], hops), abs(goals[k].get("floor", 0) - gf),
                                           abs(goals[k]["x"] - x) + abs(goals[k]["y"] - y) + via[k], k))
            # not the binding the agent is on (a stairway end it stands on would only take it back)
            ranked = [k for k in ranked if (goals[k]["x"], goals[k]["y"], goals[k].get("floor", 0)) != (x, y, f)]
            for s in states:
                ks = [k for k in ranked if not options[k].arrived[s]]
                table[s, :len(ks)] = ks
        width = int((table >= 0).sum(axis=1).max()) if world.n_states else 0
        kind = "+".join(dict.fromkeys(goals[k].get("kind", "door") for k in mine))
        names += [f"{sk}~{r}" for r in range(width)]
        skills += [(sk, kind, r) for r in range(width)]
        columns.append(table[:, :width])
    table = np.concatenate(columns, axis=1) if columns else np.zeros((world.n_states, 0), dtype=np.int64)
    return Roles(names, table, skills)


def _check_roles(world: GridWorld, options: list, roles: Roles) -> None:
    if roles.table.shape[0] != world.n_states or (roles.table >= len(options)).any():
        raise ParameterError("roles: expected the roles of these options in this world (option_roles)")


def smdp_values(world: GridWorld, options: list, *, gamma: float = 0.99, table: MacroTable | None = None,
                tol: float = 1e-12) -> np.ndarray:
    """Optimal values of every primitive action and option in a deterministic world (SMDP value iteration).

    ``Q(s, a) = R(s, a) + γ^τ V(s')`` over the options' macro table, iterated until no
    value changes by more than ``tol``; ``nan`` where an option is not available.

    Parameters
    ----------
    world : GridWorld
        A deterministic world.
    options : list of Option
    gamma : float
    table : MacroTable, optional
        Its :func:`~polhom_logic.reuse.macro_table` (built when not given).
    tol : float

    Returns
    -------
    ndarray of shape (n_states, n_actions + len(options))

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.learning import value_iteration
    >>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
    >>> q = smdp_values(w, [])
    >>> bool(np.allclose(q, value_iteration(w).q))
    True

    References
    ----------
    Rajendran (2009), Section 3.2.3 (SMDP learning: the option value function).
    """
    if world.stochastic:
        raise ParameterError("world: expected a deterministic world (SMDP values of a stochastic one are learned, "
                             "not solved here)")
    t = macro_table(world, options, gamma) if table is None else table
    nxt, avail = np.maximum(t.next, 0), t.next >= 0
    live = ~t.done
    v = np.zeros(world.n_states)
    for _ in range(10 * world.n_states + 10):
        q = np.where(avail, t.reward + t.discount * np.where(live, v[nxt], 0.0), -np.inf)
        v_new = np.where(world.goal_mask, 0.0, q.max(axis=1))
        if np.max(np.abs(v_new - v)) <= tol:
            v = v_new
            break
        v = v_new
    q = np.where(avail, t.reward + t.discount * np.where(live, v[nxt], 0.0), np.nan)
    q[world.goal_mask] = 0.0
    return q


def smdp_policy_graph(world: GridWorld, options: list, roles: Roles, *, gamma: float = 0.99, tie_tol: float = 1e-6,
                      prefer_options: bool = True, slack: float = 0.0, table: MacroTable | None = None,
                      attributes: dict | None = None) -> nx.MultiDiGraph:
    """The SMDP policy graph of the optimal policy over primitive actions and role-named options.

    Parameters
    ----------
    world : GridWorld
        A deterministic world.
    options : list of Option
        The first-level options ``roles`` indexes.
    roles : Roles
        :func:`option_roles` of the options.
    gamma, tie_tol : float
        Discount; actions within ``tie_tol`` of the best value are equally good.
    prefer_options : bool
        Where an option is as good as the best choice (within ``slack``), take an option (the
        fewest decisions): of the good ones, those of the lowest rank (the door towards the
        goal before the others), the best of them; elsewhere the best primitive actions.
    slack : float
        How much value (``V*(s) − Q*(s, o)``, in reward units) a preferred option may give
        up; 0 keeps the policy optimal.
    table : MacroTable, optional
    attributes : dict of ndarray, optional
        Extra raw attributes of the states, written on the nodes beside the world's (the
        chores subgoal's, :func:`~polhom_logic.reuse.chores.chore_attributes`).

    Returns
    -------
    networkx.MultiDiGraph
        A policy graph (:func:`~polhom_logic.policy.policy_graph`'s form) whose ``actions``
        are the world's primitive actions and the role names, with graph attribute
        ``options`` (:meth:`Roles.describe`); every edge has ``tau`` (primitive steps).

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.reuse import general_options, bindings
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> w = GridWorld("e1_novel_three_rooms", ReachDoor(goal=2))
    >>> doors = general_options(load_reach_door_skill(), w)
    >>> g = smdp_policy_graph(w, doors, option_roles(w, doors, bindings(w, "door")))
    >>> g.graph["options"]["reach_door~0"]
    {'skill': 'reach_door', 'kind': 'door', 'rank': 0}

    References
    ----------
    Rajendran (2009), Chapter 4, Definition 1 (a goal-based policy); Section 3.2 (SMDPs and options).
    """
    _check_roles(world, options, roles)
    t = macro_table(world, options, gamma) if table is None else table
    q = smdp_values(world, options, gamma=gamma, table=t)
    A, S, R = world.n_actions, world.n_states, len(roles.names)
    col = np.where(roles.table >= 0, A + roles.table, -1)                  # (S, R): macro column of each role
    rows = np.arange(S)[:, None]
    q_role = np.where(col >= 0, q[rows, np.maximum(col, 0)], np.nan)
    q_all = np.concatenate([q[:, :A], q_role], axis=1)
    best = np.nanmax(np.where(np.isnan(q_all), -np.inf, q_all), axis=1)
    tie = ~np.isnan(q_all) & (q_all >= best[:, None] - tie_tol)
    tie[world.goal_mask] = False
    if prefer_options:
        q_opt = np.where(np.isnan(q_role), -np.inf, q_role)
        good = q_opt >= best[:, None] - slack - tie_tol
        good[world.goal_mask] = False
        some = good.any(axis=1)
        # the first role (lowest rank) among the good options: the door towards the goal before the others
        rank = np.array([r for _, _, r in roles.skills], dtype=np.int64)
        first = np.where(good, rank[None, :], np.iinfo(np.int64).max).min(axis=1, keepdims=True) if R else np.zeros((S, 1))
        pick = good & (rank[None, :] == first)
        top = np.where(pick, q_opt, -np.inf).max(axis=1, keepdims=True) if R else np.zeros((S, 1))
        tie[some] = False
        tie[:, A:] |= pick & (q_opt >= top - tie_tol) & some[:, None]
    names = list(world.action_names) + roles.names
    q_rows = [[None if np.isnan(v) else float(v) for v in row] for row in q_all]
    g = graph_skeleton(world, q_rows, names, gamma=gamma, tie_tol=tie_tol, attributes=attributes, options=roles.describe())
    for s in np.flatnonzero(~world.goal_mask):
        acts = np.flatnonzero(tie[s])
        pi = 1.0 / len(acts)
        for a in acts:
            if a < A:
                for k in range(3):
                    p = world.prob[s, a, k]
                    if p > 0:
                        g.add_edge(int(s), int(world.next_state[s, a, k]), key=names[a], action=names[a], pi=pi, T=float(p),
                                   reward=float(world.reward[s, a, k]), tau=1)
            else:
                c = col[s, a - A]
                g.add_edge(int(s), int(t.next[s, c]), key=names[a], action=names[a], pi=pi, T=1.0,
                           reward=float(t.reward[s, c]), tau=int(t.steps[s, c]))
    return g


def skill_options(general, world: GridWorld, options: list, roles: Roles, *, goal: dict | None = None,
                  name: str | None = None, weight: float = 1.0, bound: int = 1000, execution: str = "call",
                  attributes: dict | None = None) -> Option:
    """A general policy over roles (a second-level skill) as one option.

    With ``execution="call"`` (call and return, :class:`~polhom_logic.reuse.ChainOption`;
    deterministic worlds) it decides where it starts and wherever a called option ends;
    with ``"polled"`` it decides at every primitive step (an ordinary
    :class:`~polhom_logic.reuse.Option`, any world).

    Parameters
    ----------
    general : GeneralPolicy
        Abstracted from SMDP policy graphs: its actions are primitive names and role names.
    world : GridWorld
    options : list of Option
        The first-level options ``roles`` names, in ``world``.
    roles : Roles
        :func:`option_roles` of ``options`` in ``world``.
    goal : dict, optional
        The goal binding the skill is run for (default: the world's task's).
    name : str, optional
        The option's name (default ``NAME[goal index]``, ``NAME`` the policy's name).
    weight : float
        Exploration weight.
    bound : int
        Step cap of one call.
    execution : {"call", "polled"}
        Call and return (decide where each called option ends) or polled (decide at every step).
    attributes : dict of ndarray, optional
        Extra raw attributes of the states the skill's rules read (as given to
        :func:`smdp_policy_graph` when its policies were built).

    Returns
    -------
    Option or ChainOption
        Available where a non-goal rule holds and the primitive action or the named
        first-level option can act there; its ``action`` is that action (or the option's).

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.reuse import general_options, bindings
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> w = GridWorld("e1_novel_three_rooms", ReachDoor(goal=2))
    >>> doors = general_options(load_reach_door_skill(), w)
    >>> roles = option_roles(w, doors, bindings(w, "door"))
    >>> o = skill_options(load_reach_door_skill(), w, doors, roles, execution="polled")   # primitive actions: the option itself
    >>> bool((o.action == doors[2].action).all() and (o.available == doors[2].available).all())
    True

    References
    ----------
    Rajendran (2009), Chapter 8; Dietterich (2000), polled execution of a hierarchy of options.
    """
    _check_roles(world, options, roles)
    if execution not in ("call", "polled"):
        raise ParameterError(f"execution: expected 'call' or 'polled', got {execution!r}")
    G = goal_binding(world) if goal is None else goal
    names = world.action_names
    decide = general.decision_states
    prim = np.array([_action_index(b.action, names) for b in decide], dtype=np.int64)
    role = np.array([roles.names.index(b.action) if b.action in roles.names else -1 for b in decide], dtype=np.int64)
    first, arrived = _decisions(general, {**world.attributes, **(attributes or {})}, G)
    S = world.n_states
    d = np.maximum(first, 0)
    action = np.where(first >= 0, prim[d], -1)
    r = np.where(first >= 0, role[d], -1)
    use = (action < 0) & (r >= 0)
    if roles.table.shape[1]:
        k = np.where(use, roles.table[np.arange(S), np.maximum(r, 0)], -1)
    else:
        k = np.full(S, -1)
    acts = np.stack([o.action for o in options]) if options else np.full((1, S), -1)
    ok = np.stack([o.available for o in options]) if options else np.zeros((1, S), dtype=bool)
    from_option = np.where(k >= 0, np.where(ok[np.maximum(k, 0), np.arange(S)], acts[np.maximum(k, 0), np.arange(S)], -1), -1)
    prim_action = action
    action = np.where(use, from_option, action)
    available = (action >= 0) & ~arrived & ~world.goal_mask
    label = name if name is not None else f"{general.name or 'general'}[{G.get('index', 0)}]"
    action = np.where(available, action, -1)
    if execution == "polled":
        return Option(label, available, action, arrived, weight, bound)
    choose = np.where(~available, -1, np.where(use, k, -2 - np.maximum(prim_action, 0)))
    return ChainOption(label, available, action, arrived, weight, bound, first=list(options), choose=choose)
