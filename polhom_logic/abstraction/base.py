"""Base policies prepared for abstraction and verification: actions, transitions, features.

A :class:`BasePolicy` is a policy graph read into plain lists over its state ids: the
policy's actions per state (every equally good action, as the graph carries them), each
action's outcome distribution, the role flags and the observations of ``(s, G)``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from .._io import file_sha256
from ..exceptions import ParameterError, PolicyFormatError
from ..features.observe import graph_observations
from ..policy import load_policy

__all__ = ["BasePolicy", "prepare", "check_converged"]


@dataclass
class BasePolicy:
    """One situation-specific policy, ready for the search and the verifier.

    Parameters
    ----------
    name : str
        How the policy is referred to (its graph's ``policy_id``, its file name, or ``WORLD#i``).
    graph : networkx.MultiDiGraph
        The policy graph it was read from.
    actions : list of dict
        ``actions[s] = {action: {s': T}}`` for every action with ``pi(s, a) > 0``.
    terminal, goal : ndarray of bool
        Which states end an episode, and which are the task's goal.
    observations : dict of ndarray
        Raw attributes of every state under the policy's goal binding.
    file, sha256 : str, optional
        The policy file and its SHA-256, when it was read from one.
    info : dict
        World, task, goal binding, dynamics and map text; ``converged`` and ``value_gap``
        when its learner recorded them.
    initiation : ndarray of bool, optional
        The task's start states.
    describe : tuple of str
        The raw attributes that describe a state to a person: the graph's ``describe``
        attribute, the agent's pose ``x, y, o, floor`` on a grid world, else the first four.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> base = prepare(load_reach_door_policies())[0]
    >>> base.name, base.n_states, int(base.goal.sum()) > 0
    ('open_door0', 846, True)
    """

    name: str
    graph: nx.MultiDiGraph
    actions: list
    terminal: np.ndarray
    goal: np.ndarray
    observations: dict
    file: str | None = None
    sha256: str | None = None
    info: dict = field(default_factory=dict)
    initiation: np.ndarray | None = None     # the task's start states (where its episodes begin)
    describe: tuple = ()

    def where(self, s: int) -> tuple:
        """State ``s`` as the values of its :attr:`describe` attributes."""
        return tuple(self.observations[k][s].item() for k in self.describe)

    def where_text(self, s: int) -> str:
        """State ``s`` for a person: ``name value`` of each :attr:`describe` attribute."""
        return ", ".join(f"{k} {v}" for k, v in zip(self.describe, self.where(s)))

    @property
    def n_states(self) -> int:
        return len(self.actions)


#: How a grid world's state is described: the agent's pose.
GRID_POSE = ("x", "y", "o", "floor")


def _from_graph(graph: nx.MultiDiGraph, name: str, file: str | None = None, sha: str | None = None) -> BasePolicy:
    n = graph.number_of_nodes()
    if sorted(graph.nodes) != list(range(n)):
        raise ParameterError("policy graph nodes must be the state ids 0..n-1")
    actions = [dict() for _ in range(n)]
    for s, s2, d in graph.edges(data=True):
        if "action" not in d or "T" not in d:
            raise ParameterError(f"policy {name!r}: edge {s} -> {s2} lacks {'action' if 'action' not in d else 'T'} "
                                 f"(a policy graph's edges carry action, pi, T and reward; polhom_logic.policy.policy_graph "
                                 f"builds one from any MDP and its action values)")
        outs = actions[s].setdefault(d["action"], {})
        outs[s2] = outs.get(s2, 0.0) + d["T"]
    roles = [k for k in ("termination", "goal") if n and k not in graph.nodes[0]]
    if roles:
        raise ParameterError(f"policy {name!r}: node 0 lacks the role flag {roles[0]!r} (a policy graph's nodes carry "
                             f"initiation, termination, goal and q; polhom_logic.policy.policy_graph builds one)")
    terminal = np.array([bool(graph.nodes[s]["termination"]) for s in range(n)])
    goal = np.array([bool(graph.nodes[s]["goal"]) for s in range(n)])
    initiation = np.array([bool(graph.nodes[s].get("initiation", True)) for s in range(n)])
    info = {"world": graph.graph.get("world"), "task": graph.graph.get("task"), "goal": graph.graph.get("goal"),
            "stochastic": graph.graph.get("stochastic"), "map_text": graph.graph.get("map_text")}
    for k in ("converged", "value_gap"):           # recorded by the learner; absent: not known
        if k in graph.graph:
            info[k] = graph.graph[k]
    obs = graph_observations(graph)
    raw = [k for k in graph.nodes[0] if k not in {"initiation", "termination", "goal", "q"}] if n else []
    describe = graph.graph.get("describe") or [k for k in GRID_POSE if k in raw]
    if len(describe) < len(GRID_POSE) and not graph.graph.get("describe"):
        describe = raw[:4]
    return BasePolicy(name, graph, actions, terminal, goal, obs, file, sha, info, initiation, tuple(describe))


def prepare(policies) -> list[BasePolicy]:
    """Read policy graphs or policy files (paths) into :class:`BasePolicy` objects.

    A policy is named by its graph's ``policy_id`` attribute (what ``polhom learn``,
    ``polhom run`` and :func:`~polhom_logic.policy.policy_graph` record: world and task, e.g.
    ``e1_four_rooms_door0``), else by its file name, else ``WORLD#i`` (its position in the
    list); a graph whose name an earlier one in the list has takes ``#i`` after it. Nothing is cached between calls: a graph is
    read as it is now (the verifier must never see what the search saw of an older
    version); to read a graph once for several stages, pass them the prepared
    :class:`BasePolicy` objects this returns.

    Parameters
    ----------
    policies : iterable
        Policy graphs (``networkx.MultiDiGraph``), policy file paths, or :class:`BasePolicy`
        objects (passed through).

    Returns
    -------
    list of BasePolicy

    Raises
    ------
    PolicyFormatError
        A file that cannot be read or is not a valid policy file (naming it).

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> [b.name for b in prepare(load_reach_door_policies())]
    ['open_door0', 'open_door1']
    """
    out = []
    for i, p in enumerate(policies):
        if isinstance(p, BasePolicy):
            out.append(p)
        elif isinstance(p, nx.MultiDiGraph):
            g = p.graph
            name = g.get("policy_id") or f"{g.get('world', 'policy')}#{i}"
            if any(b.name == name for b in out):          # two graphs of one world and task: tell them apart
                name = f"{name}#{i}"
            out.append(_from_graph(p, name))
        else:
            path = os.fspath(p)
            try:
                sha = file_sha256(path)
            except OSError as exc:
                raise PolicyFormatError(f"{path}: cannot read policy file ({exc.strerror or exc})") from None
            graph = load_policy(path)
            out.append(_from_graph(graph, graph.graph.get("policy_id") or os.path.basename(path), path, sha))
    return out


def check_converged(bases: list[BasePolicy], allow: bool = False) -> list[str]:
    """Names of the policies their learner recorded as not converged; an error unless ``allow``.

    A policy graph records ``converged`` and ``value_gap`` when a learner made it
    (:func:`polhom_logic.experiments.common.learn_policies`, ``polhom learn``); a graph
    without them is taken as it is.

    Parameters
    ----------
    bases : list of BasePolicy
    allow : bool
        Return the names instead of raising.

    Returns
    -------
    list of str
        The policies that did not converge (empty when all did or none says).

    Raises
    ------
    ParameterError
        When one did not converge and ``allow`` is false, naming it and its value gap.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> g = load_reach_door_policies()
    >>> g[1].graph.update(converged=False, value_gap=0.5)
    >>> check_converged(prepare(g), allow=True)
    ['open_door1']
    """
    bad = [b for b in bases if b.info.get("converged") is False]
    if bad and not allow:
        b = bad[0]
        src = f" ({os.path.basename(b.file)})" if b.file and os.path.basename(b.file) != b.name else ""
        raise ParameterError(f"policies: {b.name!r}{src} did not converge (value gap {b.info.get('value_gap', float('nan')):.3g}); "
                             f"abstracting it would generalise a wrong policy — learn it longer, or pass "
                             f"allow_unconverged=True to use it anyway (flagged in the skill)"
                             + (f"; {len(bad) - 1} more did not converge" if len(bad) > 1 else ""))
    return [b.name for b in bad]
