"""Stage 4 — rules: conjunctions found by tree induction, simplified, inspected and exported (thesis Section 6.3)."""

import lazy_loader as _lazy

# imported when first used (PEP 562), so that the command line's parser lists FORMATS without sympy
_EXPORTS = {
    "formats": ["FORMATS"],
    "ruleset": ["RuleSet"],
    "export": ["export_ruleset"],
    "io": ["load_ruleset", "ruleset_from_json", "ruleset_to_json", "save_ruleset"],
    "printers": ["to_latex", "to_markdown", "to_python", "to_sql", "to_sympy", "to_text"],
    "induce": ["RuleInducer"],
    "actions": ["ActionRules", "action_rules"],
    "model": ["NUMBER_OPS", "Conjunction", "Literal", "Rule"],
    "simplify": ["merge_intervals", "simplify_conjunction", "simplify_rule"],
}
__getattr__, __dir__, _ = _lazy.attach(__name__, submod_attrs=_EXPORTS)
__all__ = [name for names in _EXPORTS.values() for name in names]
