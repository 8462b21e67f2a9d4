"""Reading and writing rules: text, Markdown, LaTeX, Python, SQL, sympy and JSON.

A :class:`RuleSet` is a list of features (with their expression trees) and named rules
over them. Its JSON form (``schema: "polhom_logic.rules"``, ``version: 1``) carries every
feature as a structured tree of allowlisted operators over named attributes, and every
rule as conditions ``{"feature", "op", "value"}``. :func:`ruleset_from_json` rebuilds
both by walking that tree — no string in the file is ever evaluated (sympy's
``sympify``/``parse_expr``, ``srepr`` round-trips and ``lambdify`` of a hostile symbol
name would all execute code). A bad document raises
:class:`~polhom_logic.exceptions.SkillFormatError` naming the JSON path of the fault.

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

import json
import keyword
import math
import os
import re
from dataclasses import dataclass, field

import numpy as np
import sympy

from .._io import atomic_write_json, check_header, read_json, validate_schema
from ..exceptions import RuleError, SkillFormatError
from ..features.latex import latex_escape as _latex_escape
from ..features.latex import unsafe_latex
from ..features.operators import BUILTINS
from ..features.space import Expr, Feature, canonical_key, feature_matrix
from .model import NUMBER_OPS, Conjunction, Literal, Rule

__all__ = ["RuleSet", "to_text", "to_markdown", "to_latex", "to_python", "to_sql", "to_sympy",
           "ruleset_to_json", "ruleset_from_json", "save_ruleset", "load_ruleset", "FORMATS", "export_ruleset"]

SCHEMA = "polhom_logic.rules"
VERSION = 1
MAX_DEPTH = 32
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_LATEX_OPS = {"<=": r"\le", "<": "<", ">=": r"\ge", ">": ">", "==": "="}
_SQL_OPS = {"<=": "<=", "<": "<", ">=": ">=", ">": ">", "==": "="}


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


def _num(v) -> str:
    f = float(v)
    return str(int(f)) if f.is_integer() else repr(f)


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

    return sympy.Or(*[sympy.And(*[lit(l) for l in t.literals]) for t in rule.terms])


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


# ---------------------------------------------------------------------- JSON
def _tree_json(e: Expr) -> dict:
    if e.op is None:
        return {"attr": e.leaf} if isinstance(e.leaf, str) else {"int": int(e.leaf)}
    return {"op": e.op, "args": [_tree_json(a) for a in e.args]}


def _lit_json(l: Literal) -> dict:
    d = {"feature": l.feature, "op": l.op, "value": bool(l.value) if l.boolean else float(l.value)}
    if l.integer:
        d["integer"] = True
    return d


def ruleset_to_json(rs: RuleSet) -> dict:
    """The versioned JSON document of a rule set (what :func:`save_ruleset` writes).

    Parameters
    ----------
    rs : RuleSet

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> doc = ruleset_to_json(load_reach_door_skill().ruleset)
    >>> doc["schema"], doc["rules"][0]["id"]
    ('polhom_logic.rules', 'goal')
    """
    return {
        "schema": SCHEMA,
        "version": VERSION,
        "title": rs.title,
        "attributes": rs.attributes,
        "features": [{"name": f.name, "kind": f.kind, "named": f.named, "doc": f.doc, "text": f.text, "latex": f.latex,
                      "expr": _tree_json(f.tree)} for f in rs.features],
        "rules": [{"id": rid, "any": [[_lit_json(l) for l in t.literals] for t in r.terms]} for rid, r in rs.rules.items()],
    }


#: Feature expressions already rebuilt, by (expression JSON, attribute declarations): rebuilding one (its sympy value
#: and canonical key) is most of a rule set's reading time, and skills of one grammar share their features.
_TREES: dict = {}


class _Reader:
    def __init__(self, source: str, root: str = "$"):
        self.source, self.root = source, root

    def fail(self, path: str, msg: str) -> SkillFormatError:
        return SkillFormatError(f"{self.source}: {self.root + path[1:] if path.startswith('$') else path}: {msg}")

    def obj(self, v, path, keys: set, optional: set = frozenset()):
        if not isinstance(v, dict):
            raise self.fail(path, f"expected an object, got {type(v).__name__}")
        extra = set(v) - keys - optional
        if extra:
            raise self.fail(path, f"unknown key {sorted(extra)[0]!r} (expected: {', '.join(sorted(keys | optional))})")
        missing = keys - set(v)
        if missing:
            raise self.fail(path, f"missing key {sorted(missing)[0]!r}")
        return v

    def string(self, v, path, *, ident: bool = False, max_len: int = 200) -> str:
        if not isinstance(v, str):
            raise self.fail(path, f"expected a string, got {type(v).__name__}")
        if len(v) > max_len or any(ord(c) < 32 or 0xD800 <= ord(c) <= 0xDFFF for c in v):
            raise self.fail(path, f"expected a printable string of at most {max_len} characters "
                                  "(no control characters, no lone surrogates)")
        if ident and (not _IDENT.match(v) or keyword.iskeyword(v)):
            raise self.fail(path, f"expected an identifier (letters, digits, '_'), got {v!r}")
        return v


def ruleset_from_json(data, *, source: str = "<json>", root: str = "$") -> RuleSet:
    """Rebuild a :class:`RuleSet` from :func:`ruleset_to_json` output, validating every field.

    Feature expressions are rebuilt from the operator allowlist and validated names;
    nothing in the document is evaluated.

    Parameters
    ----------
    data : dict
    source : str
        Named in errors.
    root : str
        The JSON path errors start at (``"$.rules"`` for the rules inside a skill file).

    Returns
    -------
    RuleSet

    Raises
    ------
    SkillFormatError
        Naming ``source`` and the JSON path of the fault.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> rs = load_reach_door_skill().ruleset
    >>> ruleset_from_json(ruleset_to_json(rs)).rules == rs.rules
    True
    """
    rd = _Reader(source, root)
    check_header(data, schema=SCHEMA, version=VERSION, error=SkillFormatError, source=source, root=root)
    if root == "$":          # inside a skill file, the skill's schema has checked the rules already
        validate_schema(data, "rules", SkillFormatError, source)
    rd.obj(data, "$", {"schema", "version", "attributes", "features", "rules"}, {"title"})
    title = rd.string(data.get("title", ""), "$.title", max_len=2000)
    attrs_in = data["attributes"]
    if not isinstance(attrs_in, dict):
        raise rd.fail("$.attributes", "expected an object")
    attributes, symbols = {}, {}
    for name, a in attrs_in.items():
        p = f"$.attributes.{name}"
        rd.string(name, p, ident=True)
        rd.obj(a, p, {"kind", "raw"})
        if a["kind"] not in ("number", "boolean", "vector"):
            raise rd.fail(p + ".kind", f"expected number, boolean or vector, got {a['kind']!r}")
        raw = a["raw"]
        if not isinstance(raw, list) or len(raw) != (2 if a["kind"] == "vector" else 1):
            raise rd.fail(p + ".raw", f"expected {2 if a['kind'] == 'vector' else 1} raw attribute name(s)")
        for i, r in enumerate(raw):
            rd.string(r, f"{p}.raw[{i}]", ident=True)
            symbols.setdefault(r, sympy.Symbol(r, integer=True))
        attributes[name] = {"kind": a["kind"], "raw": list(raw)}

    def tree(t, path, depth) -> Expr:
        if depth > MAX_DEPTH:
            raise rd.fail(path, f"expression nested deeper than {MAX_DEPTH}")
        if not isinstance(t, dict):
            raise rd.fail(path, f"expected an object, got {type(t).__name__}")
        if set(t) == {"attr"}:
            name = rd.string(t["attr"], path + ".attr", ident=True)
            if name not in attributes:
                raise rd.fail(path + ".attr", f"unknown attribute {name!r} (declared: {', '.join(attributes) or 'none'})")
            a = attributes[name]
            syms = tuple(symbols[r] for r in a["raw"])
            value = syms if len(syms) == 2 else syms[0]
            return Expr(None, (), name, a["kind"], 0, 1, value, canonical_key(value))
        if set(t) == {"int"}:
            v = t["int"]
            if not isinstance(v, int) or isinstance(v, bool) or abs(v) > 10**9:
                raise rd.fail(path + ".int", f"expected an integer, got {v!r}")
            return Expr(None, (), v, "number", 0, 1, sympy.Integer(v), canonical_key(sympy.Integer(v)))
        if set(t) != {"op", "args"}:
            raise rd.fail(path, "expected {\"attr\": NAME}, {\"int\": N} or {\"op\": NAME, \"args\": [...]}")
        op = t["op"]
        if not isinstance(op, str) or op not in BUILTINS:
            raise rd.fail(path + ".op", f"unknown operator {op!r} (known: {', '.join(sorted(BUILTINS))})")
        b = BUILTINS[op]
        args_in = t["args"]
        if not isinstance(args_in, list) or len(args_in) != len(b.args):
            raise rd.fail(path + ".args", f"operator {op!r} takes {len(b.args)} argument(s)")
        args = tuple(tree(a, f"{path}.args[{i}]", depth + 1) for i, a in enumerate(args_in))
        kinds = tuple(_kind(a) for a in args)
        if kinds != b.args:
            raise rd.fail(path, f"operator {op!r} takes ({', '.join(b.args)}), got ({', '.join(kinds)})")
        value = b.build(*[a.value for a in args])
        return Expr(op, args, None, b.result, 1 + max(a.depth for a in args), 1 + sum(a.size for a in args), value, canonical_key(value))

    decls = json.dumps(attributes, sort_keys=True)
    feats_in = data["features"]
    if not isinstance(feats_in, list):
        raise rd.fail("$.features", "expected a list")
    features, names = [], set()
    for i, f in enumerate(feats_in):
        p = f"$.features[{i}]"
        rd.obj(f, p, {"name", "kind", "expr"}, {"named", "doc", "text", "latex"})
        name = rd.string(f["name"], p + ".name")
        if name in names:
            raise rd.fail(p + ".name", f"feature {name!r} appears twice")
        names.add(name)
        if f["kind"] not in ("number", "boolean"):
            raise rd.fail(p + ".kind", f"expected number or boolean, got {f['kind']!r}")
        key = (json.dumps(f["expr"], sort_keys=True), decls)
        e = _TREES.get(key)
        if e is None:          # a feature read before (same expression, same attributes) is valid and the same value
            e = tree(f["expr"], p + ".expr", 0)
            if len(_TREES) >= 4096:
                _TREES.clear()
            _TREES[key] = e
        if _kind(e) != f["kind"]:
            raise rd.fail(p + ".expr", f"the expression is a {_kind(e)}, the feature says {f['kind']}")
        named = f.get("named", False)
        if not isinstance(named, bool):
            raise rd.fail(p + ".named", "expected true or false")
        text = rd.string(f.get("text", name), p + ".text", max_len=2000)
        latex = rd.string(f.get("latex", name), p + ".latex", max_len=2000)
        why = unsafe_latex(latex)
        if why is not None:
            raise rd.fail(p + ".latex", f"unsafe LaTeX label: {why}")
        doc = rd.string(f.get("doc", ""), p + ".doc", max_len=2000)
        features.append(Feature(name, f["kind"], e.value, text, latex, e, named, doc))
    kinds = {f.name: f.kind for f in features}

    rules_in = data["rules"]
    if not isinstance(rules_in, list):
        raise rd.fail("$.rules", "expected a list")
    rules: dict[str, Rule] = {}
    for i, r in enumerate(rules_in):
        p = f"$.rules[{i}]"
        rd.obj(r, p, {"id", "any"})
        rid = rd.string(r["id"], p + ".id")
        if rid in rules:
            raise rd.fail(p + ".id", f"rule {rid!r} appears twice")
        if not isinstance(r["any"], list):
            raise rd.fail(p + ".any", "expected a list of conjunctions")
        terms = []
        for j, conj in enumerate(r["any"]):
            if not isinstance(conj, list):
                raise rd.fail(f"{p}.any[{j}]", "expected a list of conditions")
            lits = []
            for k, c in enumerate(conj):
                cp = f"{p}.any[{j}][{k}]"
                rd.obj(c, cp, {"feature", "op", "value"}, {"integer"})
                fname = rd.string(c["feature"], cp + ".feature")
                if fname not in kinds:
                    raise rd.fail(cp + ".feature", f"unknown feature {fname!r}")
                op, v = c["op"], c["value"]
                if op not in NUMBER_OPS + ("is",):
                    raise rd.fail(cp + ".op", f"unknown operator {op!r} (known: {', '.join(NUMBER_OPS)}, is)")
                if (op == "is") != (kinds[fname] == "boolean"):
                    raise rd.fail(cp + ".op", f"operator {op!r} does not fit the {kinds[fname]} feature {fname!r}")
                if op == "is" and not isinstance(v, bool):
                    raise rd.fail(cp + ".value", f"expected true or false, got {v!r}")
                if op != "is" and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)):
                    raise rd.fail(cp + ".value", f"expected a finite number, got {v!r}")
                integer = c.get("integer", False)
                if not isinstance(integer, bool):
                    raise rd.fail(cp + ".integer", "expected true or false")
                lits.append(Literal(fname, op, v, integer))
            terms.append(Conjunction(tuple(lits)))
        rules[rid] = Rule(tuple(terms))
    return RuleSet(features, rules, attributes, title)


def _kind(e: Expr) -> str:
    if isinstance(e.value, tuple):
        return "vector"
    if isinstance(e.value, (sympy.logic.boolalg.Boolean,)) and not isinstance(e.value, sympy.Symbol):
        return "boolean"
    if isinstance(e.value, sympy.Symbol):
        return e.sort if e.sort in ("number", "boolean") else "number"
    return "number"


def save_ruleset(rs: RuleSet, path: str | os.PathLike) -> None:
    """Write a rule set as JSON, atomically.

    Parameters
    ----------
    rs : RuleSet
    path : str or os.PathLike

    Examples
    --------
    >>> import os, tempfile
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> with tempfile.TemporaryDirectory() as d:
    ...     save_ruleset(load_reach_door_skill().ruleset, os.path.join(d, "rules.json"))
    ...     sorted(load_ruleset(os.path.join(d, "rules.json")).rules)[:2]
    ['S1', 'S10']
    """
    atomic_write_json(path, ruleset_to_json(rs))


def load_ruleset(path: str | os.PathLike) -> RuleSet:
    """Read a rule set written by :func:`save_ruleset`.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    RuleSet

    Raises
    ------
    SkillFormatError
        A bad file, naming the JSON path of the fault.

    Examples
    --------
    >>> import os, tempfile
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> with tempfile.TemporaryDirectory() as d:
    ...     save_ruleset(load_reach_door_skill().ruleset, os.path.join(d, "rules.json"))
    ...     len(load_ruleset(os.path.join(d, "rules.json")).rules) > 10
    True
    """
    return ruleset_from_json(read_json(path, SkillFormatError), source=str(path))


FORMATS = ("text", "ascii", "markdown", "latex", "python", "sql", "sympy", "json")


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
    import json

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
            fname = rid if _IDENT.match(rid) and not keyword.iskeyword(rid) else f"rule_{i}"
            out.append(to_python(r, fname))
        return "\n\n".join(out)
    if fmt == "sql":
        return to_sql(rs.rules) + "\n"
    if fmt == "sympy":
        return "".join(f"{rid}: {to_sympy(r, rs.features)}\n" for rid, r in rs.rules.items())
    if fmt == "json":
        return json.dumps(ruleset_to_json(rs), indent=1, sort_keys=True) + "\n"
    raise RuleError(f"format: expected one of {', '.join(FORMATS)}, got {fmt!r}")
