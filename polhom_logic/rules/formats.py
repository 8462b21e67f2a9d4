"""The formats a rule set is exported to (:func:`~polhom_logic.rules.export_ruleset`).

Apart from the exporters, so that the command line lists them without importing sympy.

Examples
--------
>>> "latex" in FORMATS
True
"""

__all__ = ["FORMATS"]

#: What ``export_ruleset`` and ``polhom rules export --format`` accept.
FORMATS = ("text", "ascii", "markdown", "latex", "python", "sql", "sympy", "json")
