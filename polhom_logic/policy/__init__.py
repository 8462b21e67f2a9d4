"""Stage 2b — goal-based policies (Def. 1) as networkx graphs (thesis Section 3.1).

This package builds policy graphs from action values (here); :mod:`~polhom_logic.policy.io` reads and writes
them, :mod:`~polhom_logic.policy.sampling` samples trajectories from them. The goal bindings the grid domain
supplies live in :mod:`polhom_logic.domain.grid.bindings`; every name is importable from here.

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

import logging

import networkx as nx
import numpy as np

from ..domain.mdp import MDP, check_mdp, terminal_states
from ..domain.registry import rebuild_mdp
from ..exceptions import ParameterError
from .io import SCHEMA, VERSION, from_node_link, load_policy, policy_from_json, policy_to_json, save_policy, to_node_link
from .sampling import sample_trajectories, sample_trajectory

__all__ = [
    "SCHEMA",
    "VERSION",
    "policy_to_json",
    "policy_from_json",
    "to_node_link",
    "from_node_link",
    "policy_graph",
    "policy_matrix",
    "save_policy",
    "load_policy",
    "world_of",
    "learn_policy",
    "state_where",
    "sample_trajectory",
    "sample_trajectories",
]

log = logging.getLogger(__name__)


def policy_graph(world: MDP, q: np.ndarray, *, tie_tol: float = 1e-6, gamma: float = 0.99) -> nx.MultiDiGraph:
    """Build the goal-based policy graph of the greedy policy of ``q`` on ``world``.

    Parameters
    ----------
    world : MDP
        Any tabular MDP (:class:`~polhom_logic.domain.TabularMDP`, :class:`~polhom_logic.domain.GridWorld`).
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
    check_mdp(world)
    q = np.asarray(q, dtype=float)
    if q.shape != (world.n_states, world.n_actions):
        raise ParameterError(f"q: expected shape {(world.n_states, world.n_actions)}, got {q.shape}")
    if not tie_tol >= 0:
        raise ParameterError(f"tie_tol: expected a tolerance >= 0, got {tie_tol!r}")
    names = world.action_names
    g = graph_skeleton(world, q.tolist(), names, gamma=gamma, tie_tol=tie_tol)
    ends = terminal_states(world)
    pi = policy_matrix_from_q(q, ends, tie_tol)
    for s in np.flatnonzero(~ends):
        for a in np.flatnonzero(pi[s] > 0):
            for k in range(world.prob.shape[2]):
                p = world.prob[s, a, k]
                if p > 0:
                    g.add_edge(int(s), int(world.next_state[s, a, k]), key=names[a], action=names[a],
                               pi=float(pi[s, a]), T=float(p), reward=float(world.reward[s, a, k]))
    return g


def domain_record(world: MDP) -> dict:
    """The graph attributes a policy graph records of its MDP (``world.policy_record()``, or its name, dynamics and goal)."""
    record = getattr(world, "policy_record", None)
    if record is not None:
        return record()
    return {"world": str(getattr(world, "name", type(world).__name__)), "stochastic": bool(world.stochastic),
            "task": {"kind": "reach", "goal": dict(getattr(world, "goal", {}) or {})}}


def learn_policy(world: MDP, *, seed: int = 0, steps: int = 10_000_000, gamma: float = 0.99, source: str = "learned",
                 policy_id: str | None = None) -> tuple[nx.MultiDiGraph, dict]:
    """Learn one situation-specific policy of ``world`` and return its policy graph, recording how it was learned.

    ``source="learned"`` runs Q-learning until the greedy policy is optimal (within
    :func:`~polhom_logic.learning.default_tolerance`) or ``steps`` run out; ``"optimal"`` is value
    iteration. The graph records ``policy_id``, ``converged`` and ``value_gap`` (the
    abstraction refuses a policy that did not converge unless told otherwise).

    Parameters
    ----------
    world : MDP
    seed : int
    steps : int
        Q-learning's budget of primitive steps.
    gamma : float
    source : {"learned", "optimal"}
    policy_id : str, optional

    Returns
    -------
    graph : networkx.MultiDiGraph
    info : dict
        ``source``, ``steps``, ``value_gap``, ``optimal``, ``tolerance`` and ``seconds`` (learning time).

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld
    >>> g, info = learn_policy(GridWorld("e1_two_rooms"), steps=400_000, policy_id="two_rooms")
    >>> g.graph["policy_id"], g.graph["converged"], info["optimal"]
    ('two_rooms', True, True)
    """
    from ..learning import default_tolerance, q_learning, value_iteration
    if source not in ("learned", "optimal"):
        raise ParameterError(f"source: expected 'learned' or 'optimal', got {source!r}")
    log.info("learning %s on %s by %s (%d states, %d actions)", policy_id or "a policy", getattr(world, "name", world),
             "value iteration" if source == "optimal" else f"Q-learning, seed {seed}, at most {steps:,} steps",
             world.n_states, world.n_actions)
    if source == "optimal":
        q = value_iteration(world, gamma=gamma)[1]
        info = {"source": "value iteration", "steps": 0, "value_gap": 0.0, "optimal": True,
                "tolerance": default_tolerance(world), "seconds": 0.0}
    else:
        res = q_learning(world, steps=steps, seed=seed, gamma=gamma, stop_when_optimal=True)
        q = res.q
        info = {"source": "q-learning", "steps": int(res.steps), "value_gap": float(res.value_gap),
                "optimal": bool(res.optimal), "tolerance": res.tol, "seconds": res.seconds}
    graph = policy_graph(world, q, gamma=gamma)
    if policy_id is not None:
        graph.graph["policy_id"] = str(policy_id)
    graph.graph["converged"] = bool(info["optimal"])
    graph.graph["value_gap"] = float(info["value_gap"])
    return graph, info


def state_where(graph: nx.MultiDiGraph, binding: dict, param: str = "--start") -> int:
    """The one state of a policy graph whose raw attributes take the values of ``binding``.

    Parameters
    ----------
    graph : networkx.MultiDiGraph
    binding : dict
        Attribute name to value (a grid world's ``{"x": 6, "y": 5, "o": 0}``, Taxi's
        ``{"taxi_row": 0, "taxi_col": 1, "passenger": 0, "destination": 1}``).
    param : str
        Named in errors.

    Returns
    -------
    int

    Raises
    ------
    ParameterError
        When no state, or more than one, has those values, or an attribute is unknown.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> g = load_reach_door_policies()[0]
    >>> s = state_where(g, {"x": 2, "y": 2, "o": 0})
    >>> (g.nodes[s]["x"], g.nodes[s]["y"], g.nodes[s]["o"])
    (2, 2, 0)
    >>> state_where(g, {"x": 2})
    Traceback (most recent call last):
    ...
    polhom_logic.exceptions.ParameterError: --start: 56 states have x 2; give more attributes to tell them apart (y, o, floor, ...)
    """
    if not binding:
        raise ParameterError(f"{param}: expected attribute values of one state, got none")
    roles = {"initiation", "termination", "goal", "q"}
    names = [k for k in graph.nodes[0] if k not in roles]
    unknown = [k for k in binding if k not in names]
    if unknown:
        raise ParameterError(f"{param}: the policy's states have no attribute {unknown[0]!r} (they have: "
                             f"{', '.join(names[:12])}{', ...' if len(names) > 12 else ''})")
    hits = [s for s in sorted(graph.nodes) if all(graph.nodes[s][k] == v for k, v in binding.items())]
    what = ", ".join(f"{k} {v}" for k, v in binding.items())
    if not hits:
        raise ParameterError(f"{param}: no state of the policy has {what}")
    if len(hits) > 1:
        order = list(graph.graph.get("describe") or []) + names         # the attributes that describe a state first
        more = [k for k in dict.fromkeys(order) if k not in binding][:3]
        raise ParameterError(f"{param}: {len(hits)} states have {what}; give more attributes to tell them apart "
                             f"({', '.join(more)}, ...)")
    return hits[0]


def graph_skeleton(world: MDP, q_rows: list, actions: list, *, gamma: float, tie_tol: float,
                   attributes: dict | None = None, **meta) -> nx.MultiDiGraph:
    """A policy graph's nodes and graph attributes, without edges (shared by flat and SMDP policy graphs).

    Nodes are the world's state ids with their raw attributes (and any extra
    ``attributes``, arrays over the states), roles and the row of ``q_rows``; the graph
    carries the world, its map, the task, the goal binding, the action names and any ``meta``.
    """
    g = nx.MultiDiGraph()
    g.graph.update(domain_record(world))
    g.graph.update(actions=list(actions), gamma=gamma, goal=dict(getattr(world, "goal", {}) or {}), tie_tol=tie_tol, **meta)
    start = np.zeros(world.n_states, dtype=bool)
    start[world.start_states] = True
    ends = terminal_states(world)
    cols = {k: np.asarray(v).tolist() for k, v in {**world.attributes, **(attributes or {})}.items()}
    for s in range(world.n_states):
        node = {k: v[s] for k, v in cols.items()}
        terminal = bool(ends[s])
        node.update(initiation=bool(start[s]) and not terminal, termination=terminal, goal=bool(world.goal_mask[s]),
                    q=q_rows[s])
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


def world_of(graph: nx.MultiDiGraph) -> MDP:
    """Rebuild the MDP a policy graph was learned in: a :class:`~polhom_logic.domain.GridWorld` from the
    embedded map, a :class:`~polhom_logic.domain.TabularMDP` from the embedded model.

    Parameters
    ----------
    graph : networkx.MultiDiGraph

    Returns
    -------
    GridWorld or polhom_logic.domain.tabular.TabularMDP

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> g = load_reach_door_policies()[0]
    >>> w = world_of(g)
    >>> w.grid.name, w.n_states
    ('e4_types_open', 846)
    """
    return rebuild_mdp(graph)


#: The grid's goal bindings, once importable from here; now from :mod:`polhom_logic.domain`.
_MOVED = {"BINDING_KINDS", "grid_bindings", "goal_binding", "door_binding", "object_binding", "trash_binding",
          "tile_binding", "stair_binding"}


def __getattr__(name: str):
    if name in _MOVED:
        import importlib
        import warnings
        warnings.warn(f"polhom_logic.policy.{name} moved to polhom_logic.domain.{name} (the grid domain's goal "
                      f"bindings); import it from there", DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module("polhom_logic.domain"), name)
    raise AttributeError(f"module 'polhom_logic.policy' has no attribute {name!r}")
