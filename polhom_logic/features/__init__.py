"""Stage 3 — attribute enhancement: the feature grammar (thesis Sections 6.3.1 and 7.1).

A grammar (``grammar/*.grammar``) declares sorts, base attributes, operators and typed
production rules; :class:`FeatureSpace` enumerates its expressions as sympy objects,
removes duplicates and evaluates all features of all states at once.
"""

import lazy_loader as _lazy

# imported when first used (PEP 562): options read observations without the grammar's sympy
# or the estimator's scikit-learn
_EXPORTS = {
    "grammar": ["Grammar", "list_grammars", "load_grammar", "parse_grammar"],
    "observe": ["graph_observations", "observations"],
    "operators": ["BUILTINS"],
    "space": ["Expr", "Feature", "FeatureSpace", "enumerate_expressions", "evaluate_reference", "feature_matrix"],
    "starter": ["starter_grammar"],
}
__getattr__, __dir__, _ = _lazy.attach(__name__, submod_attrs=_EXPORTS)
__all__ = [name for names in _EXPORTS.values() for name in names]
