"""General policies: abstract states with rules, abstract actions and block transitions.

A :class:`GeneralPolicy` holds

* abstract states (the goal among them), each with a rule over features of ``(s, G)``
  (:class:`~polhom_logic.rules.RuleSet`), an abstract action (a primitive action name;
  ``None`` for the goal) and the abstract block transitions ``T'(b, b')``;
* per base policy ``i`` the state mapping ``h_i`` (state id -> abstract state, on the
  covered part) and the action mapping ``g_i`` (action -> abstract action; the identity
  on the actions used in this library's grid worlds).

Applied to a raw state and a goal binding, it says which abstract state holds (the
first, in the order the states were created — nearest the goal first — whose rule
holds) and which primitive action to take. Saved as versioned JSON
(``schema: "polhom_logic.skill"``) by :mod:`~polhom_logic.abstraction.skillfile`, written
atomically; loading evaluates no code.

A general policy may carry a **generalisation lattice** (:attr:`GeneralPolicy.levels`):
less general policies over subsets of its base policies, each continuing the search from
its parent's abstract states (a :class:`LatticeNode` holds only what it adds). It then
decides by the most general node whose rule holds: its own states first, then each
node's added states, parents before children (:attr:`GeneralPolicy.decision_states`).
:meth:`GeneralPolicy.node` rebuilds any node as a general policy of its own, for the
verifier; :meth:`GeneralPolicy.lattice` gives the lattice as a networkx DiGraph.

References
----------
S. Rajendran, *Autonomous abstraction of policies based on policy homomorphism*,
PhD thesis, UT Arlington, 2009: Chapter 4 (Definitions 3 and 4), Section 6.1 (maximal
subsets of policies and the general policies over them).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from ..exceptions import ParameterError
from ..features.observe import observe_one
from ..features.space import feature_matrix
from ..rules import RuleSet
from ..rules.compiled import CompiledRules

__all__ = ["AbstractState", "PolicyMapping", "LatticeNode", "GeneralPolicy", "CompiledPolicy", "TOP"]

GOAL_ID = "goal"
TOP = "top"


@dataclass
class AbstractState:
    """One abstract state: its id (the key of its rule in the rule set), action and transitions.

    Parameters
    ----------
    id : str
        ``"goal"``, ``"S1"``, ``"S2"``, ... (lattice nodes' own: ``"n1_S160"``, ...).
    action : str or None
        The abstract action, a primitive action name; ``None`` for the goal.
    transitions : dict
        Abstract state id -> probability of moving into it under the action (``T'``).
    is_goal : bool

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> b = load_reach_door_skill().states[1]
    >>> b.id, b.action, b.transitions
    ('S1', 'FORWARD', {'goal': 1.0})
    """

    id: str
    action: str | None
    transitions: dict = field(default_factory=dict)   # abstract state id -> probability
    is_goal: bool = False


@dataclass
class PolicyMapping:
    """``h_i`` and ``g_i`` of one base policy, and where the policy came from.

    Parameters
    ----------
    name : str
        The base policy's name (what the verifier pairs policies by).
    h : dict
        State id -> abstract state id, on the covered part.
    g : dict
        Action -> abstract action (the identity on this library's grid-world actions).
    file, sha256 : str, optional
        The policy file and its SHA-256, when it was read from one.
    info : dict
        World, task, goal, dynamics, map text, state counts, ``tied_states``.
    where : dict
        State id -> ``(x, y, o, floor)``, for reading the mapping.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> m = load_reach_door_skill().mappings[0]
    >>> m.name, m.g["FORWARD"], "goal" in m.h.values()
    ('open_door0', 'FORWARD', True)
    """

    name: str
    h: dict                      # state id -> abstract state id
    g: dict                      # action -> abstract action
    file: str | None = None
    sha256: str | None = None
    info: dict = field(default_factory=dict)
    where: dict = field(default_factory=dict)   # state id -> (x, y, o, floor), for reading the mapping

    def inverse_g(self) -> dict:
        """Abstract action -> the policy's actions ``g`` maps to it."""
        inv: dict = {}
        for a, alpha in self.g.items():
            inv.setdefault(alpha, []).append(a)
        return inv


@dataclass
class LatticeNode:
    """A less general policy of a lattice: what it adds to its parent's abstract states.

    Parameters
    ----------
    id : str
        ``"n1"``, ``"n2"``, ...; its added abstract states are named ``ID_S...``.
    parent : str
        The node it continues (``"top"``: the general policy itself).
    policies : list of str
        Names of the base policies it covers (a subset of its parent's).
    states : list of AbstractState
        The abstract states it adds; their rules are in the general policy's rule set.
    h : dict
        Policy name -> ``{state id: abstract state id}`` for the states it adds.
    where : dict
        Policy name -> ``{state id: (x, y, o, floor)}`` of those states.
    gain : float or None
        Its utility beyond its parent on its policies' tasks (``None``: not measured).
    search : dict
        How its search stopped.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_lattice
    >>> n = load_reach_door_lattice().levels[0]
    >>> n.id, n.parent, n.policies, n.states[0].id.startswith("n1_S")
    ('n1', 'top', ['open_door0'], True)
    """

    id: str
    parent: str
    policies: list
    states: list
    h: dict = field(default_factory=dict)
    where: dict = field(default_factory=dict)
    gain: float | None = None
    search: dict = field(default_factory=dict)


@dataclass
class GeneralPolicy:
    """A general policy (see the module docstring).

    Parameters
    ----------
    states : list of AbstractState
        Its abstract states, the goal first, in the order they were found.
    ruleset : RuleSet
        The rule of every abstract state (of the lattice's nodes too) over its features.
    mappings : list of PolicyMapping
        ``h_i`` and ``g_i`` of each base policy.
    epsilon : float
        0 for a partial homomorphism, > 0 for an approximate one.
    grammar : str
        The feature grammar's name.
    search : dict
        How the search went and stopped.
    name : str
        What the skill is called (``"reach_door"``); ``""`` until it is named.
    levels : list of LatticeNode
        The generalisation lattice below it, parents before children (empty: none).

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> gp = load_reach_door_skill()
    >>> gp.goal.id, [m.name for m in gp.mappings], gp.epsilon
    ('goal', ['open_door0', 'open_door1'], 0.0)

    References
    ----------
    Rajendran (2009), Chapter 4 (Definitions 3 and 4) and Section 6.1.
    """

    states: list
    ruleset: RuleSet
    mappings: list
    epsilon: float = 0.0
    grammar: str = "door"
    search: dict = field(default_factory=dict)
    name: str = ""                    # what the skill is called ("reach_door"); "" until it is named
    levels: list = field(default_factory=list)
    _compiled: tuple | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def decision_states(self) -> list:
        """The abstract states in the order they decide: its own, then each lattice node's added ones.

        Without a lattice, :attr:`states`.
        """
        return list(self.states) + [b for n in self.levels for b in n.states]

    @property
    def decision_nodes(self) -> list:
        """The lattice node of each of :attr:`decision_states`, in the same order (``"top"`` for its own states)."""
        return [TOP] * len(self.states) + [n.id for n in self.levels for _ in n.states]

    def _level(self, node_id: str) -> LatticeNode:
        for n in self.levels:
            if n.id == node_id:
                return n
        raise ParameterError(f"node: expected {TOP!r} or a node of the lattice "
                             f"({', '.join(n.id for n in self.levels) or 'it has none'}), got {node_id!r}")

    def chain(self, node_id: str) -> list:
        """The lattice nodes from the top's first child down to ``node_id`` (``[]`` for the top)."""
        out = []
        while node_id != TOP:
            n = self._level(node_id)
            out.append(n)
            node_id = n.parent
        return out[::-1]

    def node(self, node_id: str) -> "GeneralPolicy":
        """The lattice node ``node_id`` as a general policy of its own (over its policies only).

        Its abstract states are its ancestors' and its own; its mappings join them. ``"top"``
        is this policy without its lattice.
        """
        chain = self.chain(node_id)
        states = list(self.states) + [b for n in chain for b in n.states]
        rules = {b.id: self.ruleset.rules[b.id] for b in states}
        ruleset = RuleSet(list(self.ruleset.features), rules, dict(self.ruleset.attributes), self.ruleset.title)
        names = chain[-1].policies if chain else [m.name for m in self.mappings]
        by_name = {m.name: m for m in self.mappings}
        mappings = []
        for nm in names:
            m = by_name[nm]
            h, where = dict(m.h), dict(m.where)
            for n in chain:
                h.update(n.h.get(nm, {}))
                where.update(n.where.get(nm, {}))
            mappings.append(PolicyMapping(m.name, h, dict(m.g), m.file, m.sha256, dict(m.info), where))
        search = chain[-1].search if chain else self.search
        return GeneralPolicy(states, ruleset, mappings, self.epsilon, self.grammar, dict(search),
                             self.name if not chain else f"{self.name or 'general'}[{node_id}]")

    def lattice(self) -> nx.DiGraph:
        """The generalisation lattice: nodes ``"top"``, ``"n1"``, ...; an edge ``parent -> child`` reads "generalises".

        Node attributes: ``policies`` (names), ``level`` (0 at the top), ``abstract_states``
        (its own and its ancestors'), ``added`` (its own), ``gain`` (utility beyond its parent).
        """
        g = nx.DiGraph(name=self.name)
        g.add_node(TOP, policies=[m.name for m in self.mappings], level=0, abstract_states=len(self.states),
                   added=len(self.states), gain=None)
        for n in self.levels:
            par = g.nodes[n.parent]
            g.add_node(n.id, policies=list(n.policies), level=par["level"] + 1,
                       abstract_states=par["abstract_states"] + len(n.states), added=len(n.states), gain=n.gain)
            g.add_edge(n.parent, n.id)
        return g

    def state(self, sid: str) -> AbstractState:
        for b in self.states:
            if b.id == sid:
                return b
        raise KeyError(sid)

    @property
    def goal(self) -> AbstractState:
        return next(b for b in self.states if b.is_goal)

    def holds(self, observations: dict) -> dict[str, np.ndarray]:
        """Each abstract state's rule on every observed state."""
        return self.ruleset.evaluate(observations)

    def compile(self) -> "CompiledPolicy":
        """The rules compiled once, for fast decisions (a :class:`CompiledPolicy`).

        The compiled form is kept with the policy and made again whenever the abstract
        states (ids, actions), the rules or the features have changed since: it is
        never stale.
        """
        key = (tuple((b.id, b.action, b.is_goal) for b in self.decision_states), self.ruleset,
               tuple(self.ruleset.rules.items()), tuple(self.ruleset.features))
        cached = self._compiled
        if cached is None or cached[0] != key:
            cached = self._compiled = (key, CompiledPolicy(self))
        return cached[1]

    def state_index(self, observations: dict, *, include_goal: bool = True) -> np.ndarray:
        """Index into :attr:`decision_states` of the abstract state holding at each observed state (-1: none).

        When several rules hold — possible on states the search never saw — the state
        created first (nearest the goal; the most general lattice node) wins.
        """
        return self.compile().state_index(observations, include_goal=include_goal)

    def abstract_states(self, observations: dict, *, include_goal: bool = True) -> list:
        """The abstract state id holding at each observed state (``None`` where no rule holds); see :meth:`state_index`."""
        ids = [b.id for b in self.decision_states]
        return [None if k < 0 else ids[k] for k in self.state_index(observations, include_goal=include_goal)]

    def actions(self, observations: dict) -> list:
        """The primitive action the general policy takes at each observed state (``None``: not available)."""
        acts = [b.action for b in self.decision_states]
        return [None if k < 0 else acts[k] for k in self.state_index(observations, include_goal=False)]

    def which(self, raw_state: dict, goal: dict) -> tuple[str | None, str | None]:
        """``(abstract state, action)`` for one raw state (a dict of raw attributes) and a goal binding.

        :meth:`CompiledPolicy.decide` of :meth:`compile` skips the check that the
        compiled form is current.
        """
        return self.compile().decide(raw_state, goal)

    def coverage(self) -> list[dict]:
        """Per base policy: states mapped (goal states apart), non-terminal states, and the share covered.

        ``share`` is the non-goal mapped states over the non-terminal states: the part of
        the policy where the general policy decides.
        """
        goal = self.goal.id
        out = []
        for m in self.mappings:
            n_live = m.info.get("live_states")
            mapped = sum(1 for b in m.h.values() if b != goal)
            out.append({"policy": m.name, "mapped": mapped, "goal_states": len(m.h) - mapped, "live_states": n_live,
                        "share": (mapped / n_live) if n_live else None})
        return out


def _first_and_goal(rules: CompiledRules, X: np.ndarray, goal: int) -> tuple[np.ndarray, np.ndarray]:
    """Per feature row: the first rule other than ``goal``'s that holds (index, -1: none), and whether ``goal``'s holds.

    What an option of a general policy executes at a state (``rules`` its decision states'
    rules in decision order, ``goal`` the goal state's index among them).
    """
    no_goal = np.ones(len(rules.names), dtype=bool)
    no_goal[goal] = False
    return rules.first_matrix(X, no_goal), rules.first_matrix(X, ~no_goal) == goal


class CompiledPolicy:
    """A general policy's rules compiled once (:class:`~polhom_logic.rules.compiled.CompiledRules`).

    It decides by :attr:`GeneralPolicy.decision_states` (with a lattice: the most
    general node whose rule holds).

    Derived from a :class:`GeneralPolicy` when made and never updated: make a new one
    after editing the policy. Decides for one raw state in microseconds
    (:meth:`decide`) or for many observed states in one vectorised pass
    (:meth:`state_index`).

    Parameters
    ----------
    general : GeneralPolicy
        The policy to compile (``general.compile()`` keeps one current).

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.learning import value_iteration
    >>> from polhom_logic.domain import door_binding
    >>> from polhom_logic.policy import policy_graph
    >>> from polhom_logic.abstraction import abstract_policies
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> graphs = load_reach_door_policies()      # the two doors of e4_types_open, optimal
    >>> gp = abstract_policies(graphs, max_states=20).general
    >>> fast = gp.compile()
    >>> w = GridWorld("e4_types_open")
    >>> s = w.start_states[0]
    >>> raw = {k: v[s] for k, v in w.attributes.items()}
    >>> fast.decide(raw, door_binding(w.grid, 0)) == gp.which(raw, door_binding(w.grid, 0))
    True
    """

    def __init__(self, general: GeneralPolicy):
        states = general.decision_states
        self.ids = [b.id for b in states]
        self.actions = [b.action for b in states]
        self.goal = next(k for k, b in enumerate(states) if b.is_goal)
        rules = {b.id: general.ruleset.rules[b.id] for b in states}
        self.rules = CompiledRules(rules, [f.name for f in general.ruleset.features], list(general.ruleset.features))
        self._features = list(general.ruleset.features)
        self._no_goal = np.ones(len(self.ids), dtype=bool)
        self._no_goal[self.goal] = False
        self._all = np.ones(len(self.ids), dtype=bool)

    def holds(self, observations: dict) -> np.ndarray:
        """Boolean ``(n_states, n_abstract_states)``: each abstract state's rule on each observed state."""
        return self.rules.holds_matrix(feature_matrix(self._features, observations))

    def state_index(self, observations: dict, *, include_goal: bool = True, held: np.ndarray | None = None) -> np.ndarray:
        """Index of the first abstract state whose rule holds at each observed state (-1: none); ``held``: :meth:`holds`."""
        if held is None:            # the first rule only: no rule after it is evaluated
            return self.rules.first_matrix(feature_matrix(self._features, observations),
                                           self._all if include_goal else self._no_goal)
        H = held
        if not include_goal:
            H = H & self._no_goal
        first = np.argmax(H, axis=1)
        return np.where(H[np.arange(len(first)), first], first, -1)

    def decisions(self, observations: dict) -> tuple[np.ndarray, np.ndarray]:
        """Per observed state: the deciding non-goal abstract state (index, -1: none) and whether the goal's rule holds."""
        return _first_and_goal(self.rules, feature_matrix(self._features, observations), self.goal)

    def decide(self, raw_state: dict, goal: dict) -> tuple[str | None, str | None]:
        """``(abstract state, action)`` at one raw state (a dict of raw attributes) for a goal binding."""
        k = self.rules.first_vector(self.rules.features_one(observe_one(raw_state, goal)), self._all)
        return (self.ids[k], self.actions[k]) if k >= 0 else (None, None)


