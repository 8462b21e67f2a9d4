"""A networkx graph read as a tabular MDP's arrays (:meth:`TabularMDP.from_networkx
<polhom_logic.domain.tabular.TabularMDP.from_networkx>` builds the MDP from them).

Nodes are states (numbered in the graph's node order) whose attribute dicts are the raw
attributes; an edge ``u -> v`` is an outcome of an action in ``u``.
"""

from __future__ import annotations

import numpy as np

from ..exceptions import ParameterError

__all__ = ["networkx_model"]


def networkx_model(G, *, action_names=None, start_states=None) -> dict:
    """Read the MDP a networkx graph describes into arrays.

    An edge carries ``action`` (a name), ``prob`` (default 1), ``reward`` (default 0) and
    ``done`` (default: whether its head has no out-edges). A node without out-edges is
    terminal; every other node must have every action.

    Parameters
    ----------
    G : networkx.DiGraph or networkx.MultiDiGraph
    action_names : sequence of str, optional
        The actions' order (default: as first met on ``G``'s edges).
    start_states : list of nodes, optional

    Returns
    -------
    dict
        ``arrays`` (next states, probabilities, rewards, ends, each S x A x K),
        ``attributes`` (name -> list over the nodes), ``action_names`` and ``start_states``
        (state numbers, or ``None``).

    Raises
    ------
    ParameterError
        Naming ``G``, ``action_names`` or ``start_states``, and the node or edge at fault.

    Examples
    --------
    >>> import networkx as nx
    >>> G = nx.DiGraph([("a", "b", {"action": "go"})])
    >>> m = networkx_model(G)
    >>> m["arrays"][0][:, :, 0].tolist(), m["action_names"]
    ([[1], [1]], ['go'])
    """
    nodes = list(G.nodes)
    if not nodes:
        raise ParameterError("G: expected a graph with at least one node, got an empty graph")
    index = {v: i for i, v in enumerate(nodes)}
    acts: list = []
    out: dict = {}
    for u, v, d in G.edges(data=True):
        if "action" not in d:
            raise ParameterError(f"G: expected every edge to carry 'action', got edge {u!r} -> {v!r} with {sorted(d)}")
        a = str(d["action"])
        if a not in acts:
            acts.append(a)
        out.setdefault((index[u], a), []).append((index[v], float(d.get("prob", 1.0)), float(d.get("reward", 0.0)),
                                                  d.get("done")))
    order = action_names
    if order is not None:
        if sorted(map(str, order)) != sorted(acts):
            raise ParameterError(f"action_names: expected the actions on G's edges ({', '.join(sorted(acts))}), "
                                 f"got {list(order)!r:.120}")
        acts = [str(a) for a in order]
    S, A = len(nodes), max(len(acts), 1)
    K = max((len(o) for o in out.values()), default=1)
    nxt = np.repeat(np.arange(S)[:, None, None], A, axis=1).repeat(K, axis=2)
    prob, rew = np.zeros(nxt.shape), np.zeros(nxt.shape)
    done = np.zeros(nxt.shape, dtype=bool)
    has_out = {s for s, _ in out}
    for i, v in enumerate(nodes):
        for j, a in enumerate(acts):
            outs = out.get((i, a))
            if outs is None:
                if i in has_out:
                    raise ParameterError(f"G: node {v!r} has no edge for action {a!r}; every node with out-edges "
                                         f"needs every action ({', '.join(acts)})")
                prob[i, j, 0], done[i, j, 0] = 1.0, True         # a node without out-edges: terminal
                continue
            for k, (s2, p, r, dn) in enumerate(outs):
                nxt[i, j, k], prob[i, j, k], rew[i, j, k] = s2, p, r
                done[i, j, k] = (s2 not in has_out) if dn is None else bool(dn)
    names = list(dict.fromkeys(k for _, d in G.nodes(data=True) for k in d))      # as first met
    attrs = {}
    for k in names:
        missing = [v for v in nodes if k not in G.nodes[v]]
        if missing:
            raise ParameterError(f"G: expected every node to carry attribute {k!r}, got node {missing[0]!r} without it")
        attrs[k] = [G.nodes[v][k] for v in nodes]
    if start_states is not None:
        unknown = [v for v in start_states if v not in index]
        if unknown:
            raise ParameterError(f"start_states: expected nodes of G, got {unknown[0]!r}")
        start_states = [index[v] for v in start_states]
    return {"arrays": (nxt, prob, rew, done), "attributes": attrs, "action_names": acts or ["a0"],
            "start_states": start_states}
