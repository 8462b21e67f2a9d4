"""General policies (and, for comparison, untransformed source policies) as options (thesis Sections 3.2 and 6.1).

An :class:`Option` is a table over the states of one world: where it may start, which
primitive action it takes there, and where it has arrived. A general policy gives one
option per goal binding — "reach door 3" is the same option in every state:

* **available** where ``φ(s, G)`` satisfies one of its non-goal abstract states' rules;
* **acts** by that abstract state's action (a primitive action name; PICK and DROP act
  as PICK-DROP in a world that has only the combined action; any other action the world
  does not have makes the state unavailable);
* **ends** on arriving at ``G`` (its goal rule holds), where no rule holds, when it
  makes no progress, at the end of the episode, or after ``bound`` steps (see
  :func:`run_option`). No progress: in a deterministic world a state repeats (or a move
  leaves the state unchanged); in a stochastic one a state is visited a fourth time in
  the call — a slip and the corrective turn revisit a state, and ending there would end
  most options of a long path (a path of n FORWARD moves runs without a slip with
  probability 0.8ⁿ).

The naive-transfer baseline turns a situation-specific source policy into an option
keyed on the raw state ``(floor, x, y, o, status)`` (only ``(floor, x, y, o)`` when the
source task tracks other objects): available where the source world has that state,
acting as the source policy did there, ending at the source's goal.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from ..domain.mdp import MDP, draw_outcome, terminal_states
from ..exceptions import ParameterError
from ..features.observe import observations
from ..kernels import SLIP_VISITS
from ..policy import world_of

__all__ = ["Option", "ChainOption", "general_options", "source_options", "random_options", "option_lengths",
           "shortest_path_option", "run_option", "bindings", "in_binding_rooms"]


@dataclass
class Option:
    """One option over the states of one world.

    Parameters
    ----------
    name : str
        E.g. ``"reach_door[2]"``: the general policy's name and the goal binding.
    available : ndarray of bool, shape (n_states,)
        Where it may start (and go on).
    action : ndarray of int, shape (n_states,)
        Primitive action index where available, -1 elsewhere.
    arrived : ndarray of bool, shape (n_states,)
        The option's own goal (it ends on reaching one).
    weight : float
        Exploration weight (primitive actions have 1).
    bound : int
        It ends after this many primitive steps.
    continues : ndarray of bool, shape (n_states,), optional
        Where it goes on once started (it ends on leaving them); default where it is
        available. Wider for an option that may start only where another does but run
        anywhere (:func:`random_options`).

    Examples
    --------
    >>> import numpy as np
    >>> o = Option("stay", np.array([True, False]), np.array([0, -1]), np.array([False, True]))
    >>> o.weight, o.bound, o.may_run.tolist()
    (1.0, 100, [True, False])
    """

    name: str
    available: np.ndarray
    action: np.ndarray
    arrived: np.ndarray
    weight: float = 1.0
    bound: int = 100
    continues: np.ndarray | None = None

    @property
    def may_run(self) -> np.ndarray:
        """Where the option may be while it runs: ``continues``, else where it is available."""
        return self.available if self.continues is None else self.continues


@dataclass
class ChainOption(Option):
    """A policy over options run as one option, call and return (a second-level skill).

    At each of its decision points it calls the option ``choose`` names there (or takes
    the primitive action), lets that option run to its own end, and decides again where it
    ended; it ends on arriving, where it chooses nothing, at the episode's end, after
    ``bound`` primitive steps, or when a decision point repeats. ``action`` is the first
    primitive action from each state (what the called option does there). Deterministic
    worlds only: its outcome is then a chain of the called options' outcomes
    (:func:`~polhom_logic.reuse.macro_table`).

    Parameters
    ----------
    name, available, action, arrived, weight, bound, continues
        As for :class:`Option`.
    first : list of Option
        The options it calls.
    choose : ndarray of int, shape (n_states,)
        Per state: the index in ``first`` it calls, ``-2 - a`` for primitive action ``a``,
        ``-1`` where it chooses nothing.

    Examples
    --------
    >>> import numpy as np
    >>> step = Option("step", np.array([True, True, False]), np.array([0, 0, -1]), np.array([False, False, True]))
    >>> c = ChainOption("twice", np.array([True, False, False]), np.array([0, -1, -1]), np.array([False, False, True]),
    ...                 first=[step], choose=np.array([0, -1, -1]))
    >>> c.first[0].name, int(c.choose[0])
    ('step', 0)
    """

    first: list = None
    choose: np.ndarray = None

    def __post_init__(self):
        if self.first is None or self.choose is None:
            raise ParameterError(f"option {self.name!r}: a ChainOption needs the options it calls (first) and choose")


ALIASES = {"PICK": "PICK-DROP", "DROP": "PICK-DROP"}


def _action_index(name, names: list) -> int:
    if name in names:
        return names.index(name)
    if ALIASES.get(name) in names:
        return names.index(ALIASES[name])
    return -1


def bindings(world: MDP, kind: str = "door") -> list[dict]:
    """Every goal binding of a kind the world offers (a grid world: each door, object, trash can, tile, stairway).

    Parameters
    ----------
    world : MDP
        One whose domain lists goal bindings (``world.goal_bindings(kind)``, as
        :class:`~polhom_logic.domain.GridWorld` does).
    kind : str
        In a grid world: ``"door"``, ``"object"``, ``"trash"``, ``"tile"`` or ``"stair"``.

    Returns
    -------
    list of dict
        The bindings (``polhom_logic.domain.door_binding`` and friends), in index order.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> [b["index"] for b in bindings(GridWorld("e1_novel_three_rooms"))]
    [0, 1, 2]
    """
    offer = getattr(world, "goal_bindings", None)
    if offer is None:
        raise ParameterError(f"goals: expected the goal bindings to make options for (a list of dicts such as "
                             f"{{'row': 0, 'col': 4}}); only a grid world has doors to default to, got {type(world).__name__}")
    return offer(kind)


#: Where an option may start (``start=`` of :func:`general_options` and the skill wrappers).
OPTION_STARTS = ("any", "top")


def _check_start(start, name: str = "start") -> str:
    """``start`` if it is one of :data:`OPTION_STARTS`; otherwise a ``ParameterError`` naming ``name``."""
    if start not in OPTION_STARTS:
        raise ParameterError(f"{name}: expected 'any' or 'top', got {start!r}")
    return start


def general_options(general, world: MDP, *, name: str | None = None, kind: str = "door", goals=None,
                    weight: float = 1.0, bound: int = 100, local: bool = False, start: str = "any") -> list[Option]:
    """One option per goal binding of ``kind`` (or per binding in ``goals``) from a general policy.

    Options are named ``NAME[binding]``, ``NAME`` the policy's own name (or ``"general"``)
    unless ``name`` is given. With a lattice, the most general node whose rule holds decides
    (:attr:`~polhom_logic.abstraction.GeneralPolicy.decision_states`).

    Parameters
    ----------
    general : GeneralPolicy
    world : MDP
        The world the options act in (any map, any MDP whose states carry the raw
        attributes the rules read: they read features of ``(s, G)``).
    name : str, optional
    kind : {"door", "object", "trash", "tile", "stair"}
        What the goal binds to.
    goals : list of dict, optional
        The bindings to make options for (default: every one of ``kind`` in a grid world;
        needed for any other MDP). An option is named by its binding's ``index``, else
        by its position in ``goals``.
    weight : float
        Their exploration weight.
    bound : int
        Their step cap.
    local : bool
        Each option is available only on its binding's floor, in the rooms the binding
        lies in or joins (a room-local skill: a door, stairway end, object or trash can
        is reached from its own rooms; a skill over skills takes the agent there).
    start : {"any", "top"}
        Where an option may start: wherever it is available (``"any"``), or only where the
        lattice's top node decides (``"top"``: the rules every base policy shares). Either
        way, once started it goes on wherever it is available (:attr:`Option.continues`),
        so a lower node can take it on where a slip left the top node's rules.

    Returns
    -------
    list of Option

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> from polhom_logic.abstraction import abstract_policies
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> graphs = load_reach_door_policies()      # the two doors of e4_types_open, optimal
    >>> gp = abstract_policies(graphs, max_states=20).general
    >>> novel = GridWorld("e1_novel_two_rooms")
    >>> opts = general_options(gp, novel, name="reach_door")
    >>> [o.name for o in opts], bool(opts[0].available.any())
    (['reach_door[0]', 'reach_door[1]'], True)
    """
    _check_start(start)
    name = name if name is not None else (general.name or "general")
    names = world.action_names
    goals = bindings(world, kind) if goals is None else list(goals)
    act_of = np.array([_action_index(b.action, names) for b in general.decision_states])
    out = []
    for G in goals:
        first, arrived = _decisions(general, world.attributes, G)
        action = np.where(first >= 0, act_of[np.maximum(first, 0)], -1)
        available = (action >= 0) & ~arrived & ~world.goal_mask
        if local:
            available &= in_binding_rooms(world, G)
        action = np.where(available, action, -1)
        label = f"{name}[{G.get('index', len(out))}]"
        if start == "top" and general.levels:       # the top's own states decide first (decision_states)
            starts = available & (first < len(general.states))
            out.append(Option(label, starts, action, arrived, weight, bound, continues=available))
        else:
            out.append(Option(label, available, action, arrived, weight, bound))
    return out


def in_binding_rooms(world: MDP, binding: dict) -> np.ndarray:
    """The states on a binding's floor in the rooms it lies in or joins (where a room-local option of it is available).

    Parameters
    ----------
    world : MDP
    binding : dict
        A goal binding with ``rooms`` (and ``floor``).

    Returns
    -------
    ndarray of bool, shape (n_states,)

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> w = GridWorld("e1_two_rooms")
    >>> door = bindings(w, "door")[0]
    >>> bool(in_binding_rooms(w, door).all())              # the door joins both rooms
    True
    """
    at = world.attributes
    rooms = list(binding.get("rooms") or ())
    return (np.isin(at["room_a"], rooms) | np.isin(at["room_b"], rooms)) & (at["floor"] == binding.get("floor", 0))


def _decisions(general, attributes: dict, G: dict):
    """Per state: the deciding non-goal abstract state (index into ``decision_states``, -1: none) and whether the goal rule holds."""
    return general.compile().decisions(observations(attributes, G))


def source_options(graphs, world: MDP, *, names=None, weight: float = 1.0, bound: int = 100) -> list[Option]:
    """Untransformed source policies as options in ``world`` (the naive-transfer baseline).

    Each is keyed on the raw state ``(floor, x, y, o, status)`` (only ``(floor, x, y, o)``
    when the source task tracks other objects): available where the source world has that
    state, acting as the source policy did there, ending at the source's goal.

    Parameters
    ----------
    graphs : list of networkx.MultiDiGraph
        The source policies.
    world : MDP
    names : list of str, optional
        Option names (default ``source[POLICY_ID]``).
    weight : float
    bound : int

    Returns
    -------
    list of Option

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> w = GridWorld("e4_types_open", ReachDoor(goal=0))
    >>> [o.name for o in source_options(load_reach_door_policies(), w)]
    ['source[open_door0]', 'source[open_door1]']
    """
    out = []
    acts = world.action_names
    built: dict = {}       # the same training world serves several policies: build it once
    for k, graph in enumerate(graphs):
        g = graph.graph
        key = (g.get("map_text"), g.get("world"), json.dumps(g.get("task"), sort_keys=True), g.get("stochastic"))
        src = built.get(key)
        if src is None:
            src = built[key] = world_of(graph)
        best = {}
        for s, _, d in graph.edges(data=True):
            a = _action_index(d["action"], acts)
            if a >= 0 and (s not in best or d["pi"] > best[s][1] + 1e-12):
                best[s] = (a, d["pi"])
        # the raw state, or only (floor, x, y, o) when the source task's object status differs
        same = len(src.states[0][4]) == len(world.states[0][4])
        key = (lambda st: st) if same else (lambda st: st[:4])
        index = {key(st): j for j, st in enumerate(src.states) if not src.goal_mask[j] or same}
        goal = {key(src.states[s]) for s in graph.nodes if graph.nodes[s]["goal"]}
        action = np.full(world.n_states, -1)
        arrived = np.zeros(world.n_states, dtype=bool)
        for i, st in enumerate(world.states):
            j = index.get(key(st))
            if key(st) in goal:
                arrived[i] = True
            elif j is not None and j in best:
                action[i] = best[j][0]
        available = (action >= 0) & ~world.goal_mask
        label = names[k] if names is not None else f"source[{graph.graph.get('policy_id') or k}]"
        out.append(Option(label, available, np.where(available, action, -1), arrived, weight, bound))
    return out


def option_lengths(world: MDP, options, *, starts: int = 200, gamma: float = 0.99, seed: int = 0) -> np.ndarray:
    """Each option's mean primitive steps per call, from up to ``starts`` of its available states.

    The starts are drawn without replacement (all of them when there are fewer), each
    run once with :func:`run_option`; a stochastic world's outcomes are drawn from the
    same seeded generator.

    Parameters
    ----------
    world : MDP
    options : sequence of Option
    starts : int
    gamma : float
    seed : int

    Returns
    -------
    ndarray of float, shape (len(options),)
        0 for an option available nowhere.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
    >>> option_lengths(w, general_options(load_reach_door_skill(), w)).round(2).tolist()
    [4.78]
    """
    rng = np.random.default_rng([seed, 23])
    out = np.zeros(len(options))
    for k, o in enumerate(options):
        where = np.flatnonzero(o.available)
        if len(where):
            picked = rng.choice(where, size=min(starts, len(where)), replace=False)
            out[k] = np.mean([run_option(world, o, int(s), gamma, rng)[2] for s in picked])
    return out


def random_options(options, world: MDP, *, seed: int = 0, starts: int = 200) -> list[Option]:
    """The control of temporally extended exploration without skill knowledge: one random option per option.

    ``random[NAME]`` starts where ``NAME`` is available, with its exploration weight, and
    repeats one primitive action, anywhere the episode goes on, until it makes no progress
    (:func:`run_option`) or has run as many steps as ``NAME`` takes on average
    (:func:`option_lengths`, rounded up): the action repeat of temporally-extended
    ε-greedy exploration (Dabney, Ostrovski and Barreto 2021). The actions are a seeded
    random permutation of the primitive actions, repeated over the options, so no action
    is favoured. It has no goal of its own.

    Parameters
    ----------
    options : sequence of Option
        The skills' options it controls for.
    world : MDP
    seed : int
        Seeds the actions and the length estimate.
    starts : int
        Starts per option for :func:`option_lengths`.

    Returns
    -------
    list of Option

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
    >>> [(o.name, o.bound, int(o.available.sum())) for o in random_options(general_options(load_reach_door_skill(), w), w)]
    [('random[reach_door[0]]', 5, 63)]

    References
    ----------
    W. Dabney, G. Ostrovski and A. Barreto, "Temporally-extended ε-greedy exploration",
    ICLR 2021.
    """
    options = list(options)
    lengths = option_lengths(world, options, starts=starts, seed=seed)
    rng = np.random.default_rng([seed, 29])
    actions = np.concatenate([rng.permutation(world.n_actions) for _ in range(len(options) // world.n_actions + 1)])
    anywhere = ~terminal_states(world)
    return [Option(f"random[{o.name}]", o.available.copy(), np.where(anywhere, actions[k], -1),
                   np.zeros(world.n_states, dtype=bool), o.weight, max(1, int(np.ceil(lengths[k]))),
                   continues=anywhere | o.available)
            for k, o in enumerate(options)]


def shortest_path_option(world: MDP, name: str, done, available=None, *, weight: float = 1.0,
                         bound: int | None = None) -> Option:
    """The option that reaches ``done`` by the fewest steps of a deterministic world.

    The distances are exact integers (a breadth-first relaxation on the world's
    dynamics); the option takes, at each state, the lowest-numbered action whose next state
    is one step nearer. It is available where ``available`` holds, ``done`` does not, the
    world's own goal does not, and ``done`` can be reached at all.

    Parameters
    ----------
    world : MDP
        A deterministic world.
    name : str
    done : ndarray of bool, shape (n_states,)
        Where the option has arrived.
    available : ndarray of bool, shape (n_states,), optional
        Where it may start (default everywhere).
    weight : float
    bound : int, optional
        Its step bound (default ``10 * n_states``).

    Returns
    -------
    Option

    Raises
    ------
    ParameterError
        For a stochastic world, or masks of the wrong shape.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> w = GridWorld("e1_two_rooms")
    >>> opt = shortest_path_option(w, "door", w.goal_mask)
    >>> int(opt.available.sum()), int(opt.arrived.sum()), w.action_names[opt.action[w.state_id(1, 1, 0)]]
    (832, 2, 'FORWARD')
    """
    if world.stochastic:
        raise ParameterError(f"world: expected a deterministic world (option {name!r} is solved on its dynamics)")
    n = world.n_states
    done = np.asarray(done, dtype=bool)
    available = np.ones(n, dtype=bool) if available is None else np.asarray(available, dtype=bool)
    if done.shape != (n,) or available.shape != (n,):
        raise ParameterError(f"done, available: expected boolean arrays of shape ({n},), got {done.shape} and "
                             f"{available.shape}")
    nxt = world.next_state[:, :, 0]
    dist = np.where(done, 0.0, np.inf)
    while True:
        new = np.where(done, 0.0, np.minimum(dist, 1.0 + dist[nxt].min(axis=1)))
        if np.array_equal(new, dist):
            break
        dist = new
    ok = available & ~done & np.isfinite(dist) & ~world.goal_mask
    action = np.where(ok, dist[nxt].argmin(axis=1), -1)
    return Option(name, ok, action, done, weight, 10 * n if bound is None else bound)


def run_option(world: MDP, opt: Option, s: int, gamma: float, rng=None, path: list | None = None):
    """Execute ``opt`` from ``s`` until it terminates.

    Deterministic worlds need no ``rng``; stochastic ones draw each outcome from it.
    The option ends on arriving, where it is not available, at the episode's end, after
    ``opt.bound`` steps, or when it visits one state more than once (deterministic worlds)
    or more than :data:`~polhom_logic.kernels.SLIP_VISITS` times (stochastic ones).

    Parameters
    ----------
    world : MDP
    opt : Option
    s : int
        The start state (the option must be available there).
    gamma : float
        The discount of the reward it collects.
    rng : numpy.random.Generator, optional
        Stochastic worlds: the outcomes' draws.
    path : list, optional
        Every primitive step ``(s, a, r, s', done)`` is appended to it.

    Returns
    -------
    s_end : int
    reward : float
        The discounted reward collected.
    steps : int
    done : bool
        Whether the episode ended.

    Examples
    --------
    >>> import numpy as np
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> w = GridWorld("e4_types_open", ReachDoor(goal=0))
    >>> door0 = general_options(load_reach_door_skill(), w)[0]
    >>> s = int(np.flatnonzero(door0.available)[0])
    >>> end, reward, steps, done = run_option(w, door0, s, 0.99)
    >>> done, bool(w.goal_mask[end])
    (True, True)
    """
    if not opt.available[s]:
        raise ParameterError(f"option {opt.name!r} is not available in state {s}")
    if isinstance(opt, ChainOption):
        return _run_chain(world, opt, s, gamma, rng, path)
    nxt, cum, rew, done = world.next_state, world.cum_prob, world.reward, world.done
    limit = SLIP_VISITS if world.stochastic else 1
    visits = {s: 1}
    total, disc, tau = 0.0, 1.0, 0
    cur = s
    while True:
        a = int(opt.action[cur])
        k = draw_outcome(cum[cur, a], rng.random()) if world.stochastic else 0
        s2 = int(nxt[cur, a, k])
        if path is not None:
            path.append((cur, a, float(rew[cur, a, k]), s2, bool(done[cur, a, k])))
        total += disc * float(rew[cur, a, k])
        disc *= gamma
        tau += 1
        if done[cur, a, k]:
            return s2, total, tau, True
        if opt.arrived[s2] or not opt.may_run[s2] or tau >= opt.bound:
            return s2, total, tau, False
        visits[s2] = visits.get(s2, 0) + 1
        if visits[s2] > limit:
            return s2, total, tau, False
        cur = s2


def _run_chain(world: MDP, opt: "ChainOption", s: int, gamma: float, rng, path):
    """:func:`run_option` of a :class:`ChainOption`: call and return, decision point by decision point."""
    if world.stochastic:
        raise ParameterError(f"option {opt.name!r}: a call-and-return skill runs in deterministic worlds "
                             "(build it with execution='polled' for a stochastic one)")
    total, disc, tau, cur, seen = 0.0, 1.0, 0, s, {s}
    while True:
        c = int(opt.choose[cur])
        if c <= -2:
            a = -2 - c
            s2, r, n, done = int(world.next_state[cur, a, 0]), float(world.reward[cur, a, 0]), 1, bool(world.done[cur, a, 0])
            if path is not None:
                path.append((cur, a, r, s2, done))
        else:
            s2, r, n, done = run_option(world, opt.first[c], cur, gamma, rng, path)
        total += disc * r
        disc *= gamma ** n
        tau += n
        if done:
            return s2, total, tau, True
        if opt.arrived[s2] or not opt.may_run[s2] or tau >= opt.bound or s2 in seen:
            return s2, total, tau, False
        seen.add(s2)
        cur = s2
