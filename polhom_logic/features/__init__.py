"""Stage 3 — attribute enhancement: the feature grammar (thesis Sections 6.3.1 and 7.1).

A grammar (``grammar/*.grammar``) declares sorts, base attributes, operators and typed
production rules; :class:`FeatureSpace` enumerates its expressions as sympy objects,
removes duplicates and evaluates all features of all states at once.
"""

from .grammar import Grammar, list_grammars, load_grammar, parse_grammar
from .observe import graph_observations, observations
from .operators import BUILTINS
from .space import Expr, Feature, FeatureSpace, enumerate_expressions, evaluate_reference, feature_matrix

__all__ = ["Grammar", "list_grammars", "load_grammar", "parse_grammar", "graph_observations", "observations",
           "BUILTINS", "Expr", "Feature", "FeatureSpace", "enumerate_expressions", "evaluate_reference", "feature_matrix"]
