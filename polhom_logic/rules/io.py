"""Rule sets as versioned JSON (``schema: "polhom_logic.rules"``, ``version: 1``), read without evaluating anything.

Every feature is stored as a structured tree of allowlisted operators over named attributes,
and every rule as conditions ``{"feature", "op", "value"}``. :func:`ruleset_from_json` rebuilds
both by walking that tree — no string in the file is ever evaluated (sympy's
``sympify``/``parse_expr``, ``srepr`` round-trips and ``lambdify`` of a hostile symbol
name would all execute code). A bad document raises
:class:`~polhom_logic.exceptions.SkillFormatError` naming the JSON path of the fault.
"""

from __future__ import annotations

import json
import keyword
import math
import os

import sympy

from .._io import atomic_write_json, check_header, read_json, validate_schema
from ..exceptions import SkillFormatError
from ..features.latex import unsafe_latex
from ..features.operators import BUILTINS
from ..features.space import Expr, Feature, canonical_key
from .model import NUMBER_OPS, Conjunction, Literal, Rule
from .printers import _IDENT
from .ruleset import RuleSet

__all__ = ["ruleset_to_json", "ruleset_from_json", "save_ruleset", "load_ruleset"]

#: Feature expressions already rebuilt, by (expression JSON, attribute declarations): rebuilding one (its sympy value
#: and canonical key) is most of a rule set's reading time, and skills of one grammar share their features.
_TREES: dict = {}

SCHEMA = "polhom_logic.rules"


VERSION = 1


MAX_DEPTH = 32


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
