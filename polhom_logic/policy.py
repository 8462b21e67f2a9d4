"""Stage 2b — goal-based policies (Def. 1) as networkx graphs (thesis Section 3.1).

A policy graph is a :class:`networkx.MultiDiGraph`:

* nodes are the world's integer state ids; each carries the raw state attributes
  (``x``, ``y``, ``o``, ``floor``, the local view, nearest doors and objects), the
  role flags ``initiation``, ``termination``, ``goal``, and ``q`` (the action values
  the policy was built from, one per action of ``graph.graph["actions"]``);
* an edge ``s -> s'`` keyed by the action name carries ``action``, ``pi`` (the
  probability of choosing the action in ``s``), ``T`` (the probability that it leads
  to ``s'``) and ``reward``;
* ``graph.graph`` holds the world (name, map text, stochastic flag), the task,
  the action names, ``gamma`` and the goal binding ``goal`` (the position ``G``).

Greedy ties give a stochastic policy split evenly: every action whose value is
within ``tie_tol`` of the best one is kept (see ``docs/learning.md``).

Examples
--------
>>> from polhom_logic.domain import GridWorld
>>> from polhom_logic.learning import value_iteration
>>> w = GridWorld("e1_two_rooms")
>>> _, q = value_iteration(w)
>>> g = policy_graph(w, q)
>>> s = w.state_id(8, 7, 1)
>>> [(d["action"], d["pi"], d["T"]) for _, _, d in g.out_edges(s, data=True)]
[('FORWARD', 1.0, 1.0)]
>>> g.nodes[w.successor(s, 0)]["goal"]
True
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator

import networkx as nx
import numpy as np

from ._io import validate_schema, atomic_write_json, check_header, read_json
from .domain.maps import Cell, parse_map
from .domain.tasks import Task
from .domain.world import GridWorld
from .exceptions import ParameterError, PolicyFormatError

__all__ = [
    "BINDING_KINDS",
    "grid_bindings",
    "SCHEMA",
    "VERSION",
    "policy_to_json",
    "policy_from_json",
    "to_node_link",
    "from_node_link",
    "policy_graph",
    "policy_matrix",
    "goal_binding",
    "door_binding",
    "object_binding",
    "trash_binding",
    "tile_binding",
    "stair_binding",
    "save_policy",
    "load_policy",
    "world_of",
    "sample_trajectory",
    "sample_trajectories",
]

SCHEMA = "polhom_logic.policy"
VERSION = 1
#: Policies whose actions include options (SMDP policy graphs): edges carry a duration ``tau``.
SMDP_VERSION = 2


def door_binding(grid, index: int) -> dict:
    """The goal binding ``G`` of door ``index``: its position, passage axis ``ax, ay`` and the ``rooms`` it joins.

    Parameters
    ----------
    grid : GridMap
    index : int

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> b = door_binding(load_map("e3_clean_rooms"), 0)
    >>> b["kind"], b["index"], (b["x"], b["y"])
    ('door', 0, (7, 5))
    """
    d = grid.doors[index]
    ax, ay = grid.door_axis(d.index)
    return _binding(grid, "door", d.index, d, ax=ax, ay=ay)


def object_binding(grid, index: int) -> dict:
    """The goal binding ``G`` of object ``index`` (where it lies at the start).

    Parameters
    ----------
    grid : GridMap
    index : int

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> b = object_binding(load_map("e3_clean_rooms"), 1)
    >>> b["kind"], (b["x"], b["y"])
    ('object', (16, 15))
    """
    o = grid.objects[index]
    return _binding(grid, "object", o.index, o)


def trash_binding(grid, index: int = 0) -> dict:
    """The goal binding ``G`` of trash can ``index``.

    Parameters
    ----------
    grid : GridMap
    index : int

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> b = trash_binding(load_map("e3_clean_rooms"))
    >>> b["kind"], (b["x"], b["y"])
    ('trash', (15, 3))
    """
    return _binding(grid, "trash", index, grid.trash[index])


def tile_binding(grid, index: int = 0) -> dict:
    """The goal binding ``G`` of goal tile ``index`` (no passage axis: ``ax = ay = 0``).

    Parameters
    ----------
    grid : GridMap
    index : int

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.domain import parse_map
    >>> b = tile_binding(parse_map("floor 0:\\n#####\\n#..*#\\n#####\\n"))
    >>> b["kind"], (b["x"], b["y"]), b["rooms"]
    ('tile', (3, 1), [0])
    """
    t = grid.tiles[index]
    return _binding(grid, "tile", t.index, t, ax=0, ay=0)


def stair_binding(grid, index: int = 0) -> dict:
    """The goal binding ``G`` of stairway end ``index``: ``2i`` is the ``^`` of stairway ``i``, ``2i + 1`` the ``v`` above it.

    Stairways are numbered by floor, then row, then column of their ``^``. A stairway
    end joins the rooms of both its cells, as a door joins two rooms (``rooms``), and has
    no passage axis (``ax = ay = 0``).

    Parameters
    ----------
    grid : GridMap
    index : int

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.domain import parse_map
    >>> m = parse_map("floor 0:\\n#####\\n#..^#\\n#####\\nfloor 1:\\n#####\\n#..v#\\n#####\\n")
    >>> [(b["floor"], b["x"], b["rooms"]) for b in (stair_binding(m, 0), stair_binding(m, 1))]
    [(0, 3, [0, 1]), (1, 3, [0, 1])]
    """
    ups = sorted((int(f), int(y), int(x)) for f, y, x in np.argwhere(grid.cells == Cell.UP))
    if not 0 <= index < 2 * len(ups):
        raise ParameterError(f"index: expected a stairway end in 0..{2 * len(ups) - 1}, got {index!r}")
    f, y, x = ups[index // 2]
    rooms = sorted(set(grid.rooms_at(x, y, f)) | set(grid.rooms_at(x, y, f + 1)))
    where = {"x": x, "y": y, "floor": f + index % 2}
    return {"kind": "stair", "index": index, **where, "ax": 0, "ay": 0, "rooms": rooms, "room_hops": grid.room_hops(rooms)}


#: What a goal binding binds.
BINDING_KINDS = ("door", "object", "trash", "tile", "stair")


def grid_bindings(grid, kind: str = "door") -> list[dict]:
    """Every goal binding of a kind in a map: each door, object, trash can or goal tile, in index order.

    Parameters
    ----------
    grid : GridMap
    kind : {"door", "object", "trash", "tile", "stair"}

    Returns
    -------
    list of dict

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> [b["index"] for b in grid_bindings(load_map("e1_novel_three_rooms"))]
    [0, 1, 2]
    """
    if kind == "door":
        return [door_binding(grid, d.index) for d in grid.doors]
    if kind == "object":
        return [object_binding(grid, o.index) for o in grid.objects]
    if kind == "trash":
        return [trash_binding(grid, i) for i in range(len(grid.trash))]
    if kind == "tile":
        return [tile_binding(grid, t.index) for t in grid.tiles]
    if kind == "stair":
        return [stair_binding(grid, i) for i in range(2 * int((grid.cells == Cell.UP).sum()))]
    raise ParameterError(f"kind: expected 'door', 'object', 'trash', 'tile' or 'stair', got {kind!r}")


def _binding(grid, kind: str, index: int, thing, **extra) -> dict:
    """A goal binding: what it binds, where it is, the rooms there, doorways from them to each room, and any ``extra`` keys."""
    where = {"x": thing.x, "y": thing.y, "floor": thing.floor}
    rooms = list(grid.rooms_at(thing.x, thing.y, thing.floor))
    return {"kind": kind, "index": index, **where, **extra, "rooms": rooms, "room_hops": grid.room_hops(rooms)}


def goal_binding(world: GridWorld) -> dict:
    """The goal parameter ``G`` of the world's task: the position features are computed against.

    Reach-door tasks bind the goal door (with its passage axis ``ax, ay``, see
    :meth:`~polhom_logic.domain.GridMap.door_axis`), reach-tile tasks the tile, object tasks the object (pick) or
    the nearest trash can (drop, clean rooms).

    Parameters
    ----------
    world : GridWorld

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> goal_binding(GridWorld("e1_two_rooms", ReachDoor(goal=0)))["kind"]
    'door'
    """
    g, t = world.grid, world.task
    if t.kind == "reach_door":
        return door_binding(g, t.goal)
    if t.kind == "reach_tile":
        return tile_binding(g, t.tile)
    if t.kind == "pick_object":
        return object_binding(g, t.obj)
    return trash_binding(g, 0)


def policy_graph(world: GridWorld, q: np.ndarray, *, tie_tol: float = 1e-6, gamma: float = 0.99) -> nx.MultiDiGraph:
    """Build the goal-based policy graph of the greedy policy of ``q`` on ``world``.

    Parameters
    ----------
    world : GridWorld
    q : ndarray of shape (n_states, n_actions)
        Action values (learned, or ``Q*`` from value iteration).
    tie_tol : float, default 1e-6
        Actions within ``tie_tol`` of the best value share the choice evenly.
    gamma : float
        Recorded in the graph (the discount ``q`` was computed with).

    Returns
    -------
    networkx.MultiDiGraph
        Nodes are state ids with raw attributes, roles (``initiation``, ``termination``,
        ``goal``) and Q-values; an edge per action with ``pi > 0`` and outcome, with
        ``action``, ``pi``, ``T`` and ``reward``.

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.learning import value_iteration
    >>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
    >>> g = policy_graph(w, value_iteration(w).q)
    >>> g.number_of_nodes() == w.n_states, sorted(g.graph)[:3]
    (True, ['actions', 'gamma', 'goal'])

    References
    ----------
    Rajendran (2009), Chapter 4, Definition 1 (a goal-based policy).
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (world.n_states, world.n_actions):
        raise ParameterError(f"q: expected shape {(world.n_states, world.n_actions)}, got {q.shape}")
    if not tie_tol >= 0:
        raise ParameterError(f"tie_tol: expected a tolerance >= 0, got {tie_tol!r}")
    names = world.action_names
    g = graph_skeleton(world, q.tolist(), names, gamma=gamma, tie_tol=tie_tol)
    pi = policy_matrix_from_q(q, world.goal_mask, tie_tol)
    for s in np.flatnonzero(~world.goal_mask):
        for a in np.flatnonzero(pi[s] > 0):
            for k in range(3):
                p = world.prob[s, a, k]
                if p > 0:
                    g.add_edge(int(s), int(world.next_state[s, a, k]), key=names[a], action=names[a],
                               pi=float(pi[s, a]), T=float(p), reward=float(world.reward[s, a, k]))
    return g


def graph_skeleton(world: GridWorld, q_rows: list, actions: list, *, gamma: float, tie_tol: float,
                   attributes: dict | None = None, **meta) -> nx.MultiDiGraph:
    """A policy graph's nodes and graph attributes, without edges (shared by flat and SMDP policy graphs).

    Nodes are the world's state ids with their raw attributes (and any extra
    ``attributes``, arrays over the states), roles and the row of ``q_rows``; the graph
    carries the world, its map, the task, the goal binding, the action names and any ``meta``.
    """
    g = nx.MultiDiGraph()
    g.graph.update(world=world.grid.name, map_text=world.grid.text, map_source=world.grid.source,
                   stochastic=world.stochastic, task=world.task.to_dict(), actions=list(actions), gamma=gamma,
                   goal=goal_binding(world), tie_tol=tie_tol, **meta)
    start = np.zeros(world.n_states, dtype=bool)
    start[world.start_states] = True
    cols = {k: np.asarray(v).tolist() for k, v in {**world.attributes, **(attributes or {})}.items()}
    for s in range(world.n_states):
        node = {k: v[s] for k, v in cols.items()}
        terminal = bool(world.goal_mask[s])
        node.update(initiation=bool(start[s]) and not terminal, termination=terminal, goal=terminal, q=q_rows[s])
        g.add_node(s, **node)
    return g


def policy_matrix_from_q(q: np.ndarray, goal_mask: np.ndarray, tie_tol: float) -> np.ndarray:
    best = q >= q.max(axis=1, keepdims=True) - tie_tol
    best[goal_mask] = False
    counts = best.sum(axis=1, keepdims=True)
    return np.divide(best, counts, out=np.zeros(q.shape), where=counts > 0)


def policy_matrix(graph: nx.MultiDiGraph) -> np.ndarray:
    """``pi[s, a]`` from a policy graph (rows of terminal states are zero).

    Parameters
    ----------
    graph : networkx.MultiDiGraph

    Returns
    -------
    ndarray of shape (n_states, n_actions)

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> g = load_reach_door_policies()[0]
    >>> pi = policy_matrix(g)
    >>> pi.shape, bool(abs(pi.sum(axis=1).max() - 1) < 1e-12)
    ((846, 3), True)
    """
    names = graph.graph["actions"]
    col = {n: i for i, n in enumerate(names)}
    pi = np.zeros((graph.number_of_nodes(), len(names)))
    for s, _, d in graph.edges(data=True):
        pi[s, col[d["action"]]] = d["pi"]
    return pi


def world_of(graph: nx.MultiDiGraph) -> GridWorld:
    """Rebuild the :class:`~polhom_logic.domain.GridWorld` a policy graph was learned in (from the embedded map).

    Parameters
    ----------
    graph : networkx.MultiDiGraph

    Returns
    -------
    GridWorld

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> g = load_reach_door_policies()[0]
    >>> w = world_of(g)
    >>> w.grid.name, w.n_states
    ('e4_types_open', 846)
    """
    gr = parse_map(graph.graph["map_text"], source=graph.graph.get("map_source", "<policy>"), name=graph.graph["world"])
    return GridWorld(gr, Task.from_dict(graph.graph["task"]), stochastic=graph.graph["stochastic"])


# ---------------------------------------------------------------------- JSON
def policy_to_json(graph: nx.MultiDiGraph) -> dict:
    """The versioned, columnar JSON document of a policy graph (what :func:`save_policy` writes).

    The raw attributes of all nodes as one list per attribute, and the edges as rows
    ``[s, s', action, pi, T, reward]``. An SMDP policy graph (one whose graph attribute
    ``options`` describes temporally extended actions, :mod:`polhom_logic.reuse.hierarchy`)
    is written as version 2: rows ``[s, s', action, pi, T, reward, tau]`` with ``tau`` the
    primitive steps of the transition (1 for a primitive action) and ``reward`` its
    discounted return, and ``null`` Q-values where an option is not available.

    Parameters
    ----------
    graph : networkx.MultiDiGraph

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> g = load_reach_door_policies()[0]
    >>> doc = policy_to_json(g)
    >>> doc["schema"], doc["n_states"], doc["graph"]["policy_id"]
    ('polhom_logic.policy', 846, 'open_door0')
    """
    n = graph.number_of_nodes()
    if sorted(graph.nodes) != list(range(n)):
        raise ParameterError("graph: node ids must be the state ids 0..n-1")
    skip = {"initiation", "termination", "goal", "q"}
    first = graph.nodes[0]
    attr_names = [k for k in first if k not in skip]
    names = graph.graph["actions"]
    smdp = graph.graph.get("options") is not None
    optional = ("policy_id", "converged", "value_gap") + (("options",) if smdp else ())
    return {
        "schema": SCHEMA,
        "version": SMDP_VERSION if smdp else VERSION,
        "graph": {**{k: graph.graph[k] for k in ("world", "map_text", "map_source", "stochastic", "task", "actions", "gamma", "goal", "tie_tol")},
                  # optional: who the policy is, and whether its learner converged (the abstraction refuses one that did not)
                  **{k: graph.graph[k] for k in optional if graph.graph.get(k) is not None}},
        "n_states": n,
        "attributes": {k: [graph.nodes[s][k] for s in range(n)] for k in attr_names},
        "roles": {r: [s for s in range(n) if graph.nodes[s][r]] for r in ("initiation", "termination", "goal")},
        "q": [graph.nodes[s]["q"] for s in range(n)],
        "edges": [[s, s2, names.index(d["action"]), d["pi"], d["T"], d["reward"]] + ([d.get("tau", 1)] if smdp else [])
                  for s, s2, d in sorted(graph.edges(data=True), key=lambda e: (e[0], names.index(e[2]["action"]), e[1]))],
    }


def save_policy(graph: nx.MultiDiGraph, path: str | os.PathLike) -> None:
    """Write a policy graph as versioned JSON (:func:`policy_to_json`), atomically.

    Parameters
    ----------
    graph : networkx.MultiDiGraph
    path : str or os.PathLike

    Examples
    --------
    >>> import os, tempfile
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> g = load_reach_door_policies()[0]
    >>> with tempfile.TemporaryDirectory() as d:
    ...     save_policy(g, os.path.join(d, "p.json"))
    ...     load_policy(os.path.join(d, "p.json")).number_of_nodes()
    846
    """
    atomic_write_json(path, policy_to_json(graph))


def to_node_link(graph: nx.MultiDiGraph) -> dict:
    """The policy graph as networkx node-link JSON (``nx.node_link_data``), for tools that read that format.

    Nodes carry their raw attributes, roles and Q-values; edges their ``action``,
    ``pi``, ``T`` and ``reward``; the graph its world, task and map.

    Parameters
    ----------
    graph : networkx.MultiDiGraph

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> from polhom_logic.learning import value_iteration
    >>> w = GridWorld("e1_two_rooms")
    >>> g = policy_graph(w, value_iteration(w)[1])
    >>> data = to_node_link(g)
    >>> back = from_node_link(data)
    >>> sorted(back.edges(keys=True)) == sorted(g.edges(keys=True)), back.graph["world"]
    (True, 'e1_two_rooms')
    """
    policy_to_json(graph)                  # the same checks as a policy file
    return nx.node_link_data(graph, edges="edges")


def from_node_link(data, *, source: str = "<node-link>") -> nx.MultiDiGraph:
    """Read node-link JSON (:func:`to_node_link`) back into a policy graph, with every check of :func:`load_policy`.

    The document is turned into the columnar form and read by the same strict reader,
    so a node-link file is trusted no more than a policy file; no value in it is
    evaluated.

    Parameters
    ----------
    data : dict
    source : str
        Named in errors.

    Returns
    -------
    networkx.MultiDiGraph

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> g = load_reach_door_policies()[0]
    >>> from_node_link(to_node_link(g)).graph["policy_id"]
    'open_door0'
    """
    if not isinstance(data, dict) or not isinstance(data.get("nodes"), list) or not isinstance(data.get("edges"), list):
        raise PolicyFormatError(f"{source}: $: expected node-link JSON with 'nodes' and 'edges' lists")
    if not data.get("directed", True) is True or not data.get("multigraph", True) is True:
        raise PolicyFormatError(f"{source}: $: expected a directed multigraph")
    meta = data.get("graph")
    nodes = data["nodes"]
    if not isinstance(meta, dict) or not isinstance(meta.get("actions"), list):
        raise PolicyFormatError(f"{source}: $.graph: expected an object with the policy's actions")
    if not all(isinstance(v, dict) and isinstance(v.get("id"), int) and not isinstance(v.get("id"), bool) for v in nodes):
        raise PolicyFormatError(f"{source}: $.nodes: expected objects with integer ids")
    order = sorted(range(len(nodes)), key=lambda i: nodes[i]["id"])
    if [nodes[i]["id"] for i in order] != list(range(len(nodes))):
        raise PolicyFormatError(f"{source}: $.nodes: expected the state ids 0..n-1")
    nodes = [nodes[i] for i in order]
    roles = ("initiation", "termination", "goal")
    attr_names = [k for k in (nodes[0] if nodes else {}) if k not in set(roles) | {"id", "q"}]
    names = meta["actions"]
    edges = []
    for i, e in enumerate(data["edges"]):
        if not isinstance(e, dict) or e.get("action") not in names:
            raise PolicyFormatError(f"{source}: $.edges[{i}]: expected an edge with an action of $.graph.actions")
        edges.append([e.get("source"), e.get("target"), names.index(e["action"]), e.get("pi"), e.get("T"), e.get("reward")]
                     + ([e.get("tau")] if "options" in meta else []))
    doc = {"schema": SCHEMA, "version": SMDP_VERSION if "options" in meta else VERSION, "graph": meta, "n_states": len(nodes),
           "attributes": {k: [v.get(k) for v in nodes] for k in attr_names},
           "roles": {r: [v["id"] for v in nodes if v.get(r) is True] for r in roles},
           "q": [v.get("q") for v in nodes], "edges": edges}
    return policy_from_json(doc, source=source)


def _fail(path, where: str, msg: str) -> PolicyFormatError:
    return PolicyFormatError(f"{path}: {where}: {msg}")


#: Raw state attributes every policy file must give for each state.
REQUIRED_ATTRIBUTES = ("x", "y", "o", "floor")

#: The graph attributes a policy file may carry (``save_policy`` writes these).
GRAPH_KEYS = frozenset({"world", "map_text", "map_source", "stochastic", "task", "actions", "gamma", "goal", "tie_tol",
                        "policy_id", "converged", "value_gap", "options"})


def load_policy(path: str | os.PathLike) -> nx.MultiDiGraph:
    """Read a policy graph written by :func:`save_policy`, validating every field.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    networkx.MultiDiGraph

    Raises
    ------
    PolicyFormatError
        Naming the file and the JSON path of the fault.

    Examples
    --------
    >>> import os, tempfile
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> g = load_reach_door_policies()[0]
    >>> with tempfile.TemporaryDirectory() as d:
    ...     save_policy(g, os.path.join(d, "p.json"))
    ...     load_policy(os.path.join(d, "p.json")).graph["world"]
    'e4_types_open'
    """
    return policy_from_json(read_json(path, PolicyFormatError), source=path)


def policy_from_json(data, *, source="<json>") -> nx.MultiDiGraph:
    """Rebuild a policy graph from :func:`policy_to_json` output, validating every field (nothing is evaluated).

    Parameters
    ----------
    data : dict
    source : str
        Named in errors.

    Returns
    -------
    networkx.MultiDiGraph

    Raises
    ------
    PolicyFormatError
        Naming ``source`` and the JSON path of the fault.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> g = load_reach_door_policies()[0]
    >>> back = policy_from_json(policy_to_json(g))
    >>> back.number_of_edges() == g.number_of_edges()
    True
    """
    path = source
    data = check_header(data, schema=SCHEMA, version=(VERSION, SMDP_VERSION), error=PolicyFormatError, source=path)
    smdp = data["version"] == SMDP_VERSION
    validate_schema(data, "policy", PolicyFormatError, path)
    meta = data.get("graph")
    if not isinstance(meta, dict):
        raise _fail(path, "$.graph", "expected an object")
    for key, typ in (("world", str), ("map_text", str), ("stochastic", bool), ("task", dict), ("actions", list), ("goal", dict)):
        if not isinstance(meta.get(key), typ):
            raise _fail(path, f"$.graph.{key}", f"expected {typ.__name__}, got {type(meta.get(key)).__name__}")
    extra = sorted(set(meta) - GRAPH_KEYS)
    if extra:
        raise _fail(path, f"$.graph.{extra[0]}", f"unknown key (expected: {', '.join(sorted(GRAPH_KEYS))})")
    if not meta["actions"] or not all(isinstance(a, str) for a in meta["actions"]) or len(set(meta["actions"])) != len(meta["actions"]):
        raise _fail(path, "$.graph.actions", "expected a list of distinct action names")
    if smdp != ("options" in meta):
        raise _fail(path, "$.graph.options", "expected with version 2 (an SMDP policy) and only then")
    for a, d in meta.get("options", {}).items():
        if a not in meta["actions"]:
            raise _fail(path, f"$.graph.options.{a}", "names no action of $.graph.actions")
    n = data.get("n_states")
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise _fail(path, "$.n_states", f"expected a positive int, got {n!r}")
    attrs = data.get("attributes")
    if not isinstance(attrs, dict):
        raise _fail(path, "$.attributes", "expected an object")
    for k, col in attrs.items():
        if not isinstance(col, list) or len(col) != n or not all(isinstance(v, int) and not isinstance(v, bool) for v in col):
            raise _fail(path, f"$.attributes.{k}", f"expected a list of {n} ints")
    missing = [k for k in REQUIRED_ATTRIBUTES if k not in attrs]
    if missing:
        raise _fail(path, "$.attributes", f"missing the raw attribute {missing[0]!r} (a policy's states need "
                                           f"{', '.join(REQUIRED_ATTRIBUTES)})")
    roles = data.get("roles")
    if not isinstance(roles, dict) or set(roles) != {"initiation", "termination", "goal"}:
        raise _fail(path, "$.roles", "expected an object with initiation, termination and goal")
    for r, ids in roles.items():
        if not isinstance(ids, list) or not all(isinstance(s, int) and 0 <= s < n for s in ids):
            raise _fail(path, f"$.roles.{r}", f"expected a list of state ids 0..{n - 1}")
    q = data.get("q")
    n_a = len(meta["actions"])
    if not isinstance(q, list) or len(q) != n:
        raise _fail(path, "$.q", f"expected {n} rows")
    for s, row in enumerate(q):
        # an SMDP policy's option is unavailable in some states: its value there is null
        if not isinstance(row, list) or len(row) != n_a or not all((v is None and smdp) or (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)) for v in row):
            raise _fail(path, f"$.q[{s}]", f"expected {n_a} finite numbers" + (" or nulls" if smdp else ""))
    g = nx.MultiDiGraph()
    g.graph.update(meta)                 # never as keyword arguments: a key could name a constructor parameter
    role_sets = {r: set(ids) for r, ids in roles.items()}
    for s in range(n):
        node = {k: col[s] for k, col in attrs.items()}
        node.update({r: s in role_sets[r] for r in role_sets}, q=[None if v is None else float(v) for v in q[s]])
        g.add_node(s, **node)
    edges = data.get("edges")
    if not isinstance(edges, list):
        raise _fail(path, "$.edges", "expected a list")
    names = meta["actions"]
    width, shape = (7, "[s, s', action, pi, T, reward, tau]") if smdp else (6, "[s, s', action, pi, T, reward]")
    for i, e in enumerate(edges):
        ok = (isinstance(e, list) and len(e) == width and all(isinstance(v, int) and not isinstance(v, bool) for v in e[:3])
              and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in e[3:6])
              and (not smdp or (isinstance(e[6], int) and not isinstance(e[6], bool))))
        if not ok:
            raise _fail(path, f"$.edges[{i}]", f"expected {shape}, got {e!r:.200}")
        s, s2, a, pi, t, r = e[:6]
        if not (0 <= s < n and 0 <= s2 < n and 0 <= a < n_a):
            raise _fail(path, f"$.edges[{i}]", f"state or action out of range in {e!r}")
        if not (0 < pi <= 1 and 0 < t <= 1):
            raise _fail(path, f"$.edges[{i}]", f"pi and T must lie in (0, 1], got pi={pi}, T={t}")
        if smdp and not 1 <= e[6] <= 10**6:
            raise _fail(path, f"$.edges[{i}]", f"tau (primitive steps) must lie in 1..1000000, got {e[6]}")
        extra = {"tau": e[6]} if smdp else {}
        g.add_edge(s, s2, key=names[a], action=names[a], pi=float(pi), T=float(t), reward=float(r), **extra)
    # the policy sums to one in every non-terminal state, and every action's outcomes too
    for s in range(n):
        if g.nodes[s]["termination"]:
            continue
        out: dict = {}
        for _, _, d in g.out_edges(s, data=True):
            pi_a, t_sum = out.get(d["action"], (d["pi"], 0.0))
            out[d["action"]] = (pi_a, t_sum + d["T"])
        if not out:
            raise _fail(path, "$.edges", f"non-terminal state {s} has no action")
        if abs(sum(p for p, _ in out.values()) - 1.0) > 1e-6 or any(abs(t - 1.0) > 1e-6 for _, t in out.values()):
            raise _fail(path, "$.edges", f"state {s}: action probabilities or outcome probabilities do not sum to 1")
    return g


# ---------------------------------------------------------------------- sampling
def _tables(graph: nx.MultiDiGraph):
    """Per node: list of (action, pi, [(T, s')]) for fast sampling."""
    table = {}
    for s in graph.nodes:
        acts: dict = {}
        for _, s2, d in graph.out_edges(s, data=True):
            acts.setdefault(d["action"], (d["pi"], []))[1].append((d["T"], s2))
        table[s] = [(a, p, outs) for a, (p, outs) in sorted(acts.items())]
    return table


def sample_trajectories(graph: nx.MultiDiGraph, n: int, *, seed: int | None = 0, max_steps: int = 1000,
                        starts: list[int] | None = None) -> Iterator[list[tuple[int, str, int]]]:
    """Sample ``n`` trajectories from the policy graph: lists of ``(s, action, s')``.

    Each starts at a uniformly drawn initiation state (or one of ``starts``) and
    ends at a terminal state or after ``max_steps`` steps.

    Parameters
    ----------
    graph : networkx.MultiDiGraph
    n : int
    seed : int or None
    max_steps : int
    starts : list of int, optional

    Yields
    ------
    list of tuple

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> from polhom_logic.learning import value_iteration
    >>> w = GridWorld("e1_two_rooms")
    >>> g = policy_graph(w, value_iteration(w)[1])
    >>> traj = next(sample_trajectories(g, 1, seed=0, starts=[w.state_id(6, 5, 0)]))
    >>> [g.nodes[s2]["goal"] for _, _, s2 in traj][-1], len(traj)
    (True, 6)
    """
    rng = np.random.default_rng(seed)
    table = _tables(graph)
    pool = starts if starts is not None else [s for s in graph.nodes if graph.nodes[s]["initiation"]]
    if not pool:
        raise ParameterError("sample_trajectories: the policy has no initiation state")
    for _ in range(n):
        s = pool[int(rng.integers(len(pool)))]
        traj = []
        for _ in range(max_steps):
            choices = table[s]
            if not choices:
                break
            r = rng.random()
            acc = 0.0
            for a, p, outs in choices:
                acc += p
                if r < acc:
                    break
            r = rng.random()
            acc = 0.0
            for t, s2 in outs:
                acc += t
                if r < acc:
                    break
            traj.append((s, a, s2))
            s = s2
            if graph.nodes[s]["termination"]:
                break
        yield traj


def sample_trajectory(graph: nx.MultiDiGraph, *, seed: int | None = 0, start: int | None = None,
                      max_steps: int = 1000) -> list[tuple[int, str, int]]:
    """One trajectory; see :func:`sample_trajectories`.

    Parameters
    ----------
    graph : networkx.MultiDiGraph
    seed : int or None
    start : int, optional
        The start state (default: a uniformly drawn initiation state).
    max_steps : int

    Returns
    -------
    list of tuple
        ``(s, action, s')`` per step.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> g = load_reach_door_policies()[0]
    >>> traj = sample_trajectory(g, seed=0)
    >>> g.nodes[traj[-1][2]]["goal"]
    True
    """
    return next(sample_trajectories(graph, 1, seed=seed, max_steps=max_steps, starts=None if start is None else [start]))
