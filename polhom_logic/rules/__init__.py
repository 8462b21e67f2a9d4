"""Stage 4 — rules: conjunctions found by tree induction, simplified, inspected and exported (thesis Section 6.3)."""

import lazy_loader as _lazy

# imported when first used (PEP 562), so that the command line's parser lists FORMATS without sympy
__getattr__, __dir__, __all__ = _lazy.attach(__name__, submod_attrs={
    "formats": ["FORMATS"],
    "export": ["export_ruleset"],
    "io": ["load_ruleset", "ruleset_from_json", "ruleset_to_json", "save_ruleset"],
    "printers": ["to_latex", "to_markdown", "to_python", "to_sql", "to_sympy", "to_text"],
    "ruleset": ["RuleSet"],
    "actions": ["ActionRules", "action_rules"],
    "induce": ["RuleInducer"],
    "model": ["NUMBER_OPS", "Conjunction", "Literal", "Rule"],
    "simplify": ["merge_intervals", "simplify_conjunction", "simplify_rule"],
})
