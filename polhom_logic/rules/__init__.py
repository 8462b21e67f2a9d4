"""Stage 4 — rules: conjunctions found by tree induction, simplified, inspected and exported (thesis Section 6.3)."""

from .export import FORMATS, export_ruleset
from .io import load_ruleset, ruleset_from_json, ruleset_to_json, save_ruleset
from .printers import to_latex, to_markdown, to_python, to_sql, to_sympy, to_text
from .ruleset import RuleSet
from .actions import ActionRules, action_rules
from .induce import RuleInducer
from .model import NUMBER_OPS, Conjunction, Literal, Rule
from .simplify import merge_intervals, simplify_conjunction, simplify_rule

__all__ = ["FORMATS", "RuleSet", "export_ruleset", "load_ruleset", "ruleset_from_json", "ruleset_to_json", "save_ruleset",
           "to_latex", "to_markdown", "to_python", "to_sql", "to_sympy", "to_text", "RuleInducer", "ActionRules", "action_rules", "NUMBER_OPS",
           "Conjunction", "Literal", "Rule", "merge_intervals", "simplify_conjunction", "simplify_rule"]
