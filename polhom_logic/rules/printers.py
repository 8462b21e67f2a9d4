"""Rules printed: text (logic symbols or words), LaTeX, SQL, Python source, sympy and Markdown tables.

Examples
--------
>>> from polhom_logic.rules import Literal, Rule
>>> r = Rule.conjunction([Literal("DTF", "==", 2, True), Literal("ADFG", "==", 5, True), Literal("ALHG", "is", False)])
>>> to_text(r), to_text(r, ascii=True)
('DTF = 2 ∧ ADFG = 5 ∧ ¬ALHG', 'DTF = 2 and ADFG = 5 and not ALHG')
>>> to_latex(r)
'\\\\mathit{DTF} = 2 \\\\land \\\\mathit{ADFG} = 5 \\\\land \\\\neg \\\\mathit{ALHG}'
>>> to_sql(r)
'CASE WHEN ("DTF" = 2 AND "ADFG" = 5 AND "ALHG" = 0) THEN 1 ELSE 0 END'
"""

from __future__ import annotations

import keyword
import re

import sympy

from ..exceptions import RuleError
from ..features.latex import latex_escape as _latex_escape
from ..features.space import Feature
from .model import Conjunction, Literal, Rule, _num, boolean_of
from .ruleset import RuleSet

__all__ = ["to_text", "to_markdown", "to_latex", "to_python", "to_sql", "to_sympy"]

_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


_LATEX_OPS = {"<=": r"\le", "<": "<", ">=": r"\ge", ">": ">", "==": "="}


_SQL_OPS = {"<=": "<=", "<": "<", ">=": ">=", ">": ">", "==": "="}


# ---------------------------------------------------------------------- printers
def to_text(rule: Rule, *, ascii: bool = False) -> str:
    """``DTF = 2 ∧ ADFG = 5 ∧ ¬ALHG`` (or ``DTF = 2 and ADFG = 5 and not ALHG``).

    Parameters
    ----------
    rule : Rule
    ascii : bool
        Words instead of logic symbols.

    Returns
    -------
    str

    Examples
    --------
    >>> from polhom_logic.rules import Literal, Rule
    >>> r = Rule.conjunction([Literal("DTF", "<=", 2.0, True), Literal("AFHG", "is", True)])
    >>> to_text(r), to_text(r, ascii=True)
    ('DTF ≤ 2 ∧ AFHG', 'DTF <= 2 and AFHG')
    """
    return rule.text(ascii=ascii)


def _latex_name(name: str, features: dict | None) -> str:
    if features and name in features and not features[name].named:
        return features[name].latex
    return r"\mathit{%s}" % _latex_escape(name) if _IDENT.match(name) else r"\text{%s}" % _latex_escape(name)


def to_latex(rule: Rule, features: dict | None = None) -> str:
    r"""LaTeX math (without ``$``); unnamed features print as their expressions.

    Parameters
    ----------
    rule : Rule
    features : dict, optional
        Feature name -> Feature, to print unnamed features as their expressions.

    Returns
    -------
    str
        Compiles with a plain LaTeX engine (``tests/test_latex.py``).

    Examples
    --------
    >>> from polhom_logic.rules import Literal, Rule
    >>> r = Rule.conjunction([Literal("DTF", "<=", 2.0, True), Literal("AFHG", "is", True)])
    >>> to_latex(r)
    '\\mathit{DTF} \\le 2 \\land \\mathit{AFHG}'
    """
    def lit(l: Literal) -> str:
        n = _latex_name(l.feature, features)
        if l.boolean:
            return n if l.value else r"\neg " + n
        return f"{n} {_LATEX_OPS[l.op]} {_num(l.value)}"

    def conj(c: Conjunction) -> str:
        return r" \land ".join(lit(l) for l in c.literals) if c.literals else r"\top"

    if not rule.terms:
        return r"\bot"
    if rule.is_conjunction:
        return conj(rule.terms[0])
    return r" \lor ".join(f"({conj(t)})" for t in rule.terms)


def _sql_cond(rule: Rule) -> str:
    def lit(l: Literal) -> str:
        col = '"' + l.feature.replace('"', '""') + '"'
        if l.boolean:
            return f"{col} = {1 if l.value else 0}"
        return f"{col} {_SQL_OPS[l.op]} {_num(l.value)}"

    if not rule.terms:
        return "1 = 0"
    parts = ["(" + (" AND ".join(lit(l) for l in t.literals) or "1 = 1") + ")" for t in rule.terms]
    return " OR ".join(parts)


def to_sql(rule: Rule | dict[str, Rule]) -> str:
    """An SQL ``CASE WHEN`` expression over feature columns (booleans as 0/1).

    One rule gives 1 or 0; a dict of rules gives the id of the first rule that holds, or NULL.

    Parameters
    ----------
    rule : Rule or dict of str to Rule

    Returns
    -------
    str

    Examples
    --------
    >>> from polhom_logic.rules import Literal, Rule
    >>> r = Rule.conjunction([Literal("DTF", "<=", 2.0, True), Literal("AFHG", "is", True)])
    >>> to_sql(r)
    'CASE WHEN ("DTF" <= 2 AND "AFHG" = 1) THEN 1 ELSE 0 END'
    """
    if isinstance(rule, Rule):
        return f"CASE WHEN {_sql_cond(rule)} THEN 1 ELSE 0 END"
    whens = " ".join(f"WHEN {_sql_cond(r)} THEN '{rid.replace(chr(39), chr(39) * 2)}'" for rid, r in rule.items())
    return f"CASE {whens} ELSE NULL END"


def to_python(rule: Rule, name: str = "rule") -> str:
    """Source of a Python function ``name(f)`` where ``f`` maps feature names to values.

    Parameters
    ----------
    rule : Rule
    name : str
        The function's name (a Python identifier).

    Returns
    -------
    str

    Examples
    --------
    >>> from polhom_logic.rules import Literal, Rule
    >>> r = Rule.conjunction([Literal("DTF", "<=", 2.0, True), Literal("AFHG", "is", True)])
    >>> ns = {}
    >>> exec(to_python(r, "near"), ns)
    >>> ns["near"]({"DTF": 1, "AFHG": True}), ns["near"]({"DTF": 3, "AFHG": True})
    (True, False)
    """
    if not _IDENT.match(name) or keyword.iskeyword(name):
        raise RuleError(f"name: expected a Python identifier for the function, got {name!r}")

    def lit(l: Literal) -> str:
        ref = f"f[{l.feature!r}]"
        if l.boolean:
            return f"({ref} > 0.5)" if l.value else f"({ref} <= 0.5)"
        return f"({ref} {l.op} {_num(l.value)})"

    def conj(c: Conjunction) -> str:
        return " and ".join(lit(l) for l in c.literals) if c.literals else "True"

    body = " or ".join(f"({conj(t)})" for t in rule.terms) if rule.terms else "False"
    text = rule.text()
    plain = '"' not in text and "\\" not in text and text.isprintable()
    # a name with quotes, backslashes or line breaks goes into a repr literal, where it cannot end the docstring
    doc = f'"""{text}"""' if plain else repr(text)
    return f"def {name}(f):\n    {doc}\n    return bool({body})\n"


def to_sympy(rule: Rule, features: list[Feature] | None = None):
    """The rule as a sympy boolean: over feature symbols, or — given ``features`` — over the raw attributes.

    Parameters
    ----------
    rule : Rule
    features : list of Feature, optional

    Returns
    -------
    sympy.logic.boolalg.Boolean

    Examples
    --------
    >>> from polhom_logic.rules import Literal, Rule
    >>> r = Rule.conjunction([Literal("DTF", "<=", 2.0, True), Literal("AFHG", "is", True)])
    >>> str(to_sympy(r))
    'AFHG & (DTF <= 2)'
    """
    subs = {f.name: f.expr for f in features} if features else {}

    def sym(name, boolean):
        if name in subs:
            return subs[name]
        return sympy.Symbol(name)

    def lit(l: Literal):
        s = sym(l.feature, l.boolean)
        if l.boolean:
            return s if l.value else sympy.Not(s)
        v = sympy.Integer(int(l.value)) if float(l.value).is_integer() else sympy.Float(l.value)
        return {"<=": sympy.Le, "<": sympy.Lt, ">=": sympy.Ge, ">": sympy.Gt, "==": sympy.Eq}[l.op](s, v)

    return boolean_of(rule.terms, lit)


def to_markdown(ruleset: RuleSet) -> str:
    """A Markdown table: rule id, rule, and the features it uses.

    Parameters
    ----------
    ruleset : RuleSet

    Returns
    -------
    str

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> to_markdown(load_reach_door_skill().ruleset).splitlines()[0]
    '| id | rule | features |'
    """
    lines = ["| id | rule | features |", "|---|---|---|"]
    for rid, r in ruleset.rules.items():
        text = r.text().replace("|", "\\|")
        lines.append(f"| {rid} | {text} | {', '.join(r.features).replace('|', chr(92) + '|')} |")
    return "\n".join(lines) + "\n"
