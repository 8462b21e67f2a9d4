"""Policy graphs as versioned JSON files and node-link documents: written atomically, read without evaluating anything.

References
----------
S. Rajendran, *Autonomous abstraction of policies based on policy homomorphism*,
PhD thesis, UT Arlington, 2009: Section 3.1 (goal-based policies).
"""

from __future__ import annotations

import math
import os

import networkx as nx
from .._io import atomic_write_json, check_header, read_json, validate_schema
from ..exceptions import ParameterError, PolicyFormatError

__all__ = ["SCHEMA", "VERSION", "policy_to_json", "policy_from_json", "to_node_link", "from_node_link", "save_policy", "load_policy"]

SCHEMA = "polhom_logic.policy"


VERSION = 1


#: Policies whose actions include options (SMDP policy graphs): edges carry a duration ``tau``.
SMDP_VERSION = 2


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
    optional = ("policy_id", "converged", "value_gap", "mdp", "describe") + (("options",) if smdp else ())
    return {
        "schema": SCHEMA,
        "version": SMDP_VERSION if smdp else VERSION,
        "graph": {**{k: graph.graph[k] for k in ("world", "map_text", "map_source", "stochastic", "task", "actions", "gamma", "goal",
                                                 "tie_tol") if k in graph.graph or k not in _DOMAIN_KEYS},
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
    >>> from polhom_logic.policy import policy_graph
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


#: Raw state attributes a grid world's policy file gives for each state (the agent's pose).
GRID_ATTRIBUTES = ("x", "y", "o", "floor")


def _is_number(v) -> bool:
    return (isinstance(v, int) and not isinstance(v, bool)) or (isinstance(v, float) and math.isfinite(v))


def _fail(path, where: str, msg: str) -> PolicyFormatError:
    return PolicyFormatError(f"{path}: {where}: {msg}")


#: The graph attributes a policy file may carry (``save_policy`` writes these).
GRAPH_KEYS = frozenset({"world", "map_text", "map_source", "stochastic", "task", "actions", "gamma", "goal", "tie_tol",
                        "policy_id", "converged", "value_gap", "options", "mdp", "describe"})

#: How a policy embeds its world: a grid world's map (``map_text``, ``map_source``) or a tabular MDP's model (``mdp``).
_DOMAIN_KEYS = frozenset({"map_text", "map_source", "mdp"})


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
    if "map_text" not in meta and "mdp" not in meta:
        raise _fail(path, "$.graph", "expected the policy's world: a map in 'map_text' or a model in 'mdp'")
    for key, typ in (("world", str), ("map_text", str), ("stochastic", bool), ("task", dict), ("actions", list), ("goal", dict),
                     ("mdp", dict), ("describe", list)):
        if key in ("map_text", "mdp", "describe") and key not in meta:
            continue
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
        if not isinstance(col, list) or len(col) != n or not all(_is_number(v) for v in col):
            raise _fail(path, f"$.attributes.{k}", f"expected a list of {n} numbers (ints or finite floats)")
    if "map_text" in meta:          # a grid world's states: the agent's pose describes them
        missing = [k for k in GRID_ATTRIBUTES if k not in attrs]
        if missing:
            raise _fail(path, "$.attributes", f"missing the raw attribute {missing[0]!r} (a grid world's states need "
                                               f"{', '.join(GRID_ATTRIBUTES)})")
    unknown = [k for k in meta.get("describe", []) if k not in attrs]
    if unknown:
        raise _fail(path, "$.graph.describe", f"names {unknown[0]!r}, which is not an attribute of $.attributes")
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
    if "mdp" in meta:              # the embedded model must rebuild: check it here, where the file can be named
        from ..domain.tabular import TabularMDP
        try:
            TabularMDP.from_record(meta["mdp"], attrs, actions=meta["actions"], goal=meta.get("goal") or None,
                                   name=meta["world"], describe=meta.get("describe"))
        except ParameterError as exc:
            raise _fail(path, "$.graph.mdp", str(exc)) from None
    if "value_gap" in meta:              # a rounding below 0, as earlier versions could write it, is the gap 0
        meta["value_gap"] = max(0.0, float(meta["value_gap"]))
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
