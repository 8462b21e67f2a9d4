"""Reading and writing rules: text, Markdown, LaTeX, Python, SQL, sympy and JSON.

The printers are in :mod:`~polhom_logic.rules.printers`, the rule set in
:mod:`~polhom_logic.rules.ruleset`, and its JSON form — rebuilt by walking a tree of
allowlisted operators, never by evaluating a string — in :mod:`~polhom_logic.rules.io`;
this module exports a whole rule set in any of :data:`FORMATS`.

Examples
--------
>>> from polhom_logic.datasets import load_reach_door_skill
>>> print(export_ruleset(load_reach_door_skill().ruleset, "ascii").splitlines()[1])
S1: ADFG <= 1 and AFHG and IGR
"""

from __future__ import annotations

import json
import keyword
import re

from ..exceptions import RuleError
from ..features.latex import latex_escape as _latex_escape
from .formats import FORMATS
from .io import ruleset_to_json
from .printers import _IDENT, to_latex, to_markdown, to_python, to_sql, to_sympy, to_text
from .ruleset import RuleSet

__all__ = ["FORMATS", "export_ruleset"]


def export_ruleset(rs: RuleSet, fmt: str) -> str:
    """The whole rule set in one of :data:`FORMATS`.

    Parameters
    ----------
    rs : RuleSet
    fmt : str
        ``text``, ``markdown``, ``latex``, ``python``, ``sql``, ``sympy`` or ``json``.

    Returns
    -------
    str

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> export_ruleset(load_reach_door_skill().ruleset, "text").splitlines()[1]
    'S1: ADFG ≤ 1 ∧ AFHG ∧ IGR'
    """
    feats = {f.name: f for f in rs.features}
    if fmt == "text":
        return "".join(f"{rid}: {to_text(r)}\n" for rid, r in rs.rules.items())
    if fmt == "ascii":
        return "".join(f"{rid}: {to_text(r, ascii=True)}\n" for rid, r in rs.rules.items())
    if fmt == "markdown":
        return to_markdown(rs)
    if fmt == "latex":
        rows = " \\\\\n".join(f"  \\text{{{_latex_escape(rid)}}} &: {to_latex(r, feats)}" for rid, r in rs.rules.items())
        return "\\begin{aligned}\n" + rows + "\n\\end{aligned}\n"
    if fmt == "python":
        out = []
        for i, (rid, r) in enumerate(rs.rules.items()):
            fname = re.sub(r"\W", "_", rid)                     # TURN-LEFT: def TURN_LEFT(f)
            fname = fname if _IDENT.match(fname) and not keyword.iskeyword(fname) else f"rule_{i}"
            out.append(to_python(r, fname))
        return "\n\n".join(out)
    if fmt == "sql":
        return to_sql(rs.rules) + "\n"
    if fmt == "sympy":
        return "".join(f"{rid}: {to_sympy(r, rs.features)}\n" for rid, r in rs.rules.items())
    if fmt == "json":
        return json.dumps(ruleset_to_json(rs), indent=1, sort_keys=True) + "\n"
    raise RuleError(f"format: expected one of {', '.join(FORMATS)}, got {fmt!r}")
