"""A rule set: the features rules use, with their expressions, and the named rules over them.

References
----------
S. Rajendran, *Autonomous abstraction of policies based on policy homomorphism*,
PhD thesis, UT Arlington, 2009: Section 6.3 (the rules of abstract states).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..exceptions import RuleError
from ..features.space import Expr, Feature, feature_matrix
from .model import Rule

__all__ = ["RuleSet"]

@dataclass
class RuleSet:
    """Features and the named rules over them (e.g. one rule per abstract state).

    Parameters
    ----------
    features : list of Feature
        The features the rules use, with their expressions.
    rules : dict of str to Rule
    attributes : dict
        Raw attribute name -> ``{"kind": ..., "raw": [...]}``.
    title : str

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> rs = load_reach_door_skill().ruleset
    >>> str(rs.rules["S1"]), rs.feature("DTF").kind
    ('ADFG ≤ 1 ∧ AFHG ∧ IGR', 'number')
    """

    features: list[Feature]
    rules: dict[str, Rule]
    attributes: dict = field(default_factory=dict)   # name -> {"kind": ..., "raw": [...]}
    title: str = ""

    def feature(self, name: str) -> Feature:
        for f in self.features:
            if f.name == name:
                return f
        raise RuleError(f"unknown feature {name!r}")

    def transform(self, observations: dict) -> np.ndarray:
        """The feature matrix of observed states (columns in ``features`` order)."""
        return feature_matrix(self.features, observations)

    def evaluate(self, observations: dict) -> dict[str, np.ndarray]:
        """Each rule's value on every observed state."""
        X = self.transform(observations)
        cols = [f.name for f in self.features]
        return {rid: r.evaluate(X, cols) for rid, r in self.rules.items()}

    @classmethod
    def from_space(cls, space, rules: dict[str, Rule], *, title: str = "") -> "RuleSet":
        """Keep only the features the rules use, in the space's order."""
        used = {f for r in rules.values() for f in r.features}
        feats = [f for f in space.features_ if f.name in used]
        missing = used - {f.name for f in feats}
        if missing:
            raise RuleError(f"rules use features the space lacks: {', '.join(sorted(missing))}")
        g = space.grammar_
        attrs = {}
        for f in feats:
            for leaf in _leaves(f.tree):
                a = g.attributes[leaf]
                attrs[leaf] = {"kind": g.sorts[a.sort].kind, "raw": list(a.raw)}
        return cls(feats, dict(rules), attrs, title)


def _leaves(e: Expr):
    if e.op is None:
        if isinstance(e.leaf, str):
            yield e.leaf
        return
    for a in e.args:
        yield from _leaves(a)
