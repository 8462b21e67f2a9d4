"""A policy read as rules: for each action, the rule of the states where the policy takes only that action.

This is what ``polhom rules induce`` writes and ``examples/reach_door_rules.py`` prints.

Examples
--------
>>> from polhom_logic.domain import GridWorld, ReachDoor
>>> from polhom_logic.learning import value_iteration
>>> from polhom_logic.policy import policy_graph
>>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
>>> res = action_rules(policy_graph(w, value_iteration(w)[1]))
>>> [(r["action"], r["positives"]) for r in res.report]
[('FORWARD', 208), ('TURN-LEFT', 122), ('TURN-RIGHT', 132)]
>>> sorted(res.ruleset.rules) == ["FORWARD", "TURN-LEFT", "TURN-RIGHT"]
True

References
----------
S. Rajendran, "Autonomous abstraction of policies based on policy homomorphism",
PhD thesis, UT Arlington, 2009, Section 4.2 (rules of abstract states by decision-tree induction).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..features import FeatureSpace, graph_observations
from ..policy import policy_matrix
from .ruleset import RuleSet
from .induce import RuleInducer
from .model import Conjunction, Rule
from .simplify import name_literals, named_conditions

__all__ = ["ActionRules", "action_rules"]


@dataclass
class ActionRules:
    """The rules of a policy's actions.

    Parameters
    ----------
    ruleset : RuleSet
        One rule per action the policy takes alone somewhere (ids: the action names), over
        the features the rules use, its thresholds written as the grammar's named features
        where they state one (:func:`~polhom_logic.rules.simplify.name_literals`).
    report : list of dict
        Per rule: ``id``, ``action``, ``rule`` (text), ``positives`` (states), ``consistent``
        (one conjunction holds on exactly those states) and ``leaf_rules`` (the tree's).
    features : int
        How many features the grammar gave.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> ar = action_rules(load_reach_door_policies()[0])
    >>> sorted(ar.ruleset.rules), ar.features
    (['FORWARD', 'TURN-LEFT', 'TURN-RIGHT'], 31)
    """

    ruleset: RuleSet
    report: list = field(default_factory=list)
    features: int = 0


def action_rules(graph, *, grammar="door", seed: int = 0, dnf: bool = False) -> ActionRules:
    """For each action, the rule of the live states where the policy graph takes only that action.

    Parameters
    ----------
    graph : networkx.MultiDiGraph
        A policy graph (:func:`polhom_logic.policy.policy_graph` or a loaded policy file).
    grammar : str, Path or Grammar
        The feature grammar, fitted on the graph's states.
    seed : int
        Seeds the decision trees.
    dnf : bool
        Where one conjunction cannot cover an action's states exactly, keep the union of
        the tree's rules instead of the best single conjunction.

    Returns
    -------
    ActionRules

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> ar = action_rules(load_reach_door_policies()[1])
    >>> [r["action"] for r in ar.report]
    ['FORWARD', 'TURN-LEFT', 'TURN-RIGHT']
    """
    obs = graph_observations(graph)
    space = FeatureSpace(grammar).fit(obs)
    X = space.transform(obs)
    pi = policy_matrix(graph)
    live = np.array([not graph.nodes[s]["termination"] for s in sorted(graph.nodes)])
    rules, report, conditions = {}, [], named_conditions(space.features_)
    for j, name in enumerate(graph.graph["actions"]):
        y = pi[live, j] == 1.0
        if not y.any():
            continue
        ind = RuleInducer(random_state=seed).fit(X[live], y, features=space.features_)
        rid = name
        rule = Rule(tuple(t for r in ind.rules_ for t in r.terms)) if dnf and not ind.consistent_ else ind.rule_
        rules[rid] = Rule(tuple(Conjunction(tuple(name_literals(t.literals, space.features_, conditions)))
                                for t in rule.terms))
        report.append({"id": rid, "action": name, "rule": str(rules[rid]), "positives": int(y.sum()),
                       "consistent": bool(ind.consistent_), "leaf_rules": len(ind.rules_)})
    rs = RuleSet.from_space(space, rules, title=f"where the {graph.graph['world']} policy takes each action alone")
    return ActionRules(rs, report, len(space.features_))
