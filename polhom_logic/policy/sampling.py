"""Trajectories sampled from a policy graph, seeded: the utility stage's samples of a policy's decisions.

References
----------
S. Rajendran, *Autonomous abstraction of policies based on policy homomorphism*,
PhD thesis, UT Arlington, 2009: Chapter 5 (utility estimated from sampled trajectories).
"""

from __future__ import annotations

from collections.abc import Iterator

import networkx as nx
import numpy as np

from ..exceptions import ParameterError

__all__ = ["sample_trajectories", "sample_trajectory"]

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
    >>> from polhom_logic.policy import policy_graph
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
