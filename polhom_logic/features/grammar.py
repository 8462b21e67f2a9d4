"""The grammar language: tokenizer, parser and checker (no ``eval``, no ``sympify``).

A grammar file declares sorts, the base attributes a domain supplies, operators
(chosen from the allowlist :data:`~polhom_logic.features.operators.BUILTINS`),
typed production rules whose expansions are the features, limits, and names for
notable expressions. The language is described in ``docs/grammar.md``.

Every fault is a :class:`~polhom_logic.exceptions.GrammarError` naming
``file:line:column`` and what was expected.

Examples
--------
>>> g = parse_grammar('''
... grammar tiny
... sort num : number
... sort vec : vector
... attribute A : vec = x, y
... attribute G : vec = goal_x, goal_y
... operator vsub(vec, vec) -> vec text "$0 - $1"
... operator norm1(vec) -> num text "|$0|"
... rule Dist : num = norm1(vsub(G, A))
... features Dist
... ''', source="tiny.grammar")
>>> g.name, sorted(g.attributes), g.features
('tiny', ['A', 'G'], ['Dist'])
>>> parse_grammar("grammar t\\nsort num : number\\noperator dott(num) -> num\\n", source="t.grammar")
Traceback (most recent call last):
...
polhom_logic.exceptions.GrammarError: t.grammar:3:10: unknown operator 'dott' (known: abs, add, and, cross, dot, eq, ge, gt, le, lt, max, min, mul, ne, neg, norm1, not, or, sub, vadd, vneg, vsub)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from .._io import read_user_file
from ..exceptions import GrammarError
from .latex import unsafe_latex
from .syntax import MAX_INT_DIGITS, App, Lit, Ref, _Tok, _Parser, _template_ok, _tokenize
from .operators import BUILTINS, KINDS

__all__ = ["Grammar", "Ref", "Lit", "App", "parse_grammar", "load_grammar", "list_grammars", "LIMITS"]

#: limit name -> (default, maximum)
#: (enumerating one candidate builds a sympy expression, about 1 ms: the largest candidate limit
#: is about a minute; the enumeration also stops after examining 100 combinations per candidate)
LIMITS = {"depth": (4, 12), "size": (9, 64), "features": (200, 10_000), "candidates": (50_000, 50_000)}

@dataclass
class Sort:
    name: str
    kind: str
    line: int


@dataclass
class Attribute:
    name: str
    sort: str
    raw: tuple[str, ...]
    doc: str
    line: int
    col: int


@dataclass
class Operator:
    name: str
    args: tuple[str, ...]
    result: str
    commutative: bool
    text: str
    latex: str
    line: int


@dataclass
class Production:
    """A grammar rule: the alternatives a non-terminal of one sort derives (not an abstraction rule, :class:`polhom_logic.rules.Rule`)."""

    name: str
    sort: str
    alternatives: list
    line: int


@dataclass
class Named:
    name: str
    term: object
    doc: str
    sort: str
    line: int


@dataclass
class Grammar:
    """A parsed and checked grammar. Build it with :func:`parse_grammar` or :func:`load_grammar`.

    Parameters
    ----------
    name, title : str
        From its ``grammar`` and ``title`` lines.
    source : str
        Where it was read from (named in errors).
    text : str
        Its text.
    sorts : dict
        Sort name -> kind (number, boolean, vector).
    attributes : dict
        Attribute name -> its sort and raw state attributes.
    operators : dict
        The operators it allows, from the built-in allowlist.
    rules : dict
        Rule name -> its :class:`Production` (the alternatives it derives).
    features : list
        The rules whose expansions are features.
    limits : dict
        Depth, size and count limits.
    names : dict
        Named features: name -> expression.
    guards : list of str
        Named boolean features the abstraction conjoins to every rule whose states
        all satisfy them (``guard NAME``; see :mod:`polhom_logic.abstraction.search`).

    Examples
    --------
    >>> g = load_grammar("door")
    >>> g.name, sorted(g.sorts), "A" in g.attributes
    ('door', ['bool', 'num', 'vec'], True)
    """

    name: str
    title: str
    source: str
    text: str
    sorts: dict = field(default_factory=dict)
    attributes: dict = field(default_factory=dict)
    operators: dict = field(default_factory=dict)
    rules: dict = field(default_factory=dict)
    features: list = field(default_factory=list)
    limits: dict = field(default_factory=lambda: {k: v[0] for k, v in LIMITS.items()})
    names: dict = field(default_factory=dict)
    guards: list = field(default_factory=list)

    def number_sort(self) -> str | None:
        return next((s.name for s in self.sorts.values() if s.kind == "number"), None)

    def raw_attributes(self) -> list[str]:
        """The raw attribute names the domain must supply, in declaration order."""
        out = []
        for a in self.attributes.values():
            out.extend(r for r in a.raw if r not in out)
        return out


def parse_grammar(text: str, *, source: str = "<grammar>") -> Grammar:
    """Parse and check grammar text.

    Parameters
    ----------
    text : str
        The grammar (``docs/grammar.md`` describes the language).
    source : str
        Named in errors.

    Returns
    -------
    Grammar

    Raises
    ------
    GrammarError
        With ``source:line:column`` for syntax errors, unknown operators,
        attributes or rules, sort mismatches, names defined twice and bad limits.

    Examples
    --------
    >>> g = parse_grammar(load_grammar("door").text, source="copy.grammar")
    >>> g.name, g.source
    ('door', 'copy.grammar')
    """

    def err(line: int, col: int, msg: str) -> GrammarError:
        return GrammarError(f"{source}:{line}:{col}: {msg}")

    # join continuation lines (starting with '|') onto the statement before them
    statements: list[list[_Tok]] = []
    if text.startswith("\ufeff"):        # a byte-order mark: not part of the grammar
        text = text[1:]
    for lineno, raw in enumerate(text.split("\n"), start=1):
        toks = _tokenize(raw.removesuffix("\r"), lineno, err)
        if not toks:
            continue
        if toks[0].text == "|" and toks[0].kind == "punct":
            if not statements or statements[-1][0].text != "rule":
                raise err(lineno, toks[0].col, "a continuation line '|' must follow a rule")
            statements[-1].extend(toks)
        else:
            statements.append(toks)

    g = Grammar(name="", title="", source=source, text=text)
    seen_limits: set = set()
    feature_toks: list = []          # the rule names after 'features', checked once every rule is known
    guard_toks: list = []            # the names after 'guard', checked once every name is known
    defined: dict[str, tuple[str, int]] = {}

    def define(tok: _Tok, what: str):
        if tok.text in defined:
            kind, line = defined[tok.text]
            raise err(tok.line, tok.col, f"{tok.text!r} is defined twice (first as {kind} at line {line})")
        defined[tok.text] = (what, tok.line)

    for toks in statements:
        last = toks[-1]
        p = _Parser(toks, err, (last.line, last.col + len(last.text)))
        kw = p.ident("a statement keyword (grammar, sort, attribute, operator, rule, features, limit, name, guard)")
        k = kw.text
        if k == "grammar":
            if g.name:
                raise err(kw.line, kw.col, "a second 'grammar' line; expected one")
            g.name = p.ident("the grammar's name").text
            if p.peek() is not None:
                g.title = p.string()
            p.done()
        elif k == "sort":
            name = p.ident("a sort name")
            p.take("punct", ":", "':'")
            kind = p.ident(f"a kind ({', '.join(KINDS)})")
            if kind.text not in KINDS:
                raise err(kind.line, kind.col, f"unknown kind {kind.text!r} (known: {', '.join(KINDS)})")
            p.done()
            define(name, "a sort")
            g.sorts[name.text] = Sort(name.text, kind.text, name.line)
        elif k == "attribute":
            name = p.ident("an attribute name")
            p.take("punct", ":", "':'")
            sort = p.ident("a sort")
            _need_sort(g, sort, err)
            p.take("punct", "=", "'='")
            raw = [p.ident("a raw attribute name")]
            while p.accept("punct", ","):
                raw.append(p.ident("a raw attribute name"))
            doc = p.string() if p.peek() is not None else ""
            p.done()
            want = 2 if g.sorts[sort.text].kind == "vector" else 1
            if len(raw) != want:
                raise err(raw[0].line, raw[0].col, f"attribute {name.text!r} of sort {sort.text!r} takes {want} raw attribute(s), got {len(raw)}")
            define(name, "an attribute")
            g.attributes[name.text] = Attribute(name.text, sort.text, tuple(r.text for r in raw), doc, name.line, name.col)
        elif k == "operator":
            name = p.ident("an operator name")
            if name.text not in BUILTINS:
                raise err(name.line, name.col, f"unknown operator {name.text!r} (known: {', '.join(sorted(BUILTINS))})")
            b = BUILTINS[name.text]
            p.take("punct", "(", "'('")
            args = [p.ident("a sort")]
            while p.accept("punct", ","):
                args.append(p.ident("a sort"))
            p.take("punct", ")", "',' or ')'")
            p.take("arrow", expected="'->'")
            res = p.ident("a result sort")
            for s in args + [res]:
                _need_sort(g, s, err)
            kinds = tuple(g.sorts[s.text].kind for s in args)
            if kinds != b.args or g.sorts[res.text].kind != b.result:
                raise err(name.line, name.col, f"operator {name.text!r} takes ({', '.join(b.args)}) -> {b.result}; "
                          f"declared ({', '.join(kinds)}) -> {g.sorts[res.text].kind}")
            commutative = False
            text_t = latex_t = None
            while p.peek() is not None:
                opt = p.ident("'commutative', 'text' or 'latex'")
                if opt.text == "commutative":
                    if not b.commutative:
                        raise err(opt.line, opt.col, f"operator {name.text!r} is not commutative")
                    commutative = True
                elif opt.text in ("text", "latex"):
                    tmpl = p.string()
                    if not _template_ok(tmpl, len(args)):
                        raise err(opt.line, opt.col, f"{opt.text} template {tmpl!r}: use $0..${len(args) - 1} for the arguments and $$ for '$'")
                    if opt.text == "text":
                        text_t = tmpl
                    else:
                        why = unsafe_latex(tmpl.replace("$$", "").replace("$", ""))
                        if why is not None:
                            raise err(opt.line, opt.col, f"latex template {tmpl!r}: {why}")
                        latex_t = tmpl
                else:
                    raise err(opt.line, opt.col, f"unknown operator option {opt.text!r} (known: commutative, text, latex)")
            define(name, "an operator")
            default = f"{name.text}(" + ", ".join(f"${i}" for i in range(len(args))) + ")"
            g.operators[name.text] = Operator(name.text, tuple(a.text for a in args), res.text, commutative,
                                              text_t or default, latex_t or (r"\operatorname{%s}" % name.text) + default[len(name.text):], name.line)
        elif k == "rule":
            name = p.ident("a rule name")
            p.take("punct", ":", "':'")
            sort = p.ident("a sort")
            _need_sort(g, sort, err)
            p.take("punct", "=", "'='")
            alts = [p.term()]
            while p.accept("punct", "|"):
                alts.append(p.term())
            p.done()
            if name.text in g.rules:
                raise err(name.line, name.col, f"rule {name.text!r} is defined twice (first at line {g.rules[name.text].line})")
            define(name, "a rule")
            g.rules[name.text] = Production(name.text, sort.text, alts, name.line)
        elif k == "features":
            refs = [p.ident("a rule name")]
            while p.accept("punct", ","):
                refs.append(p.ident("a rule name"))
            p.done()
            g.features.extend(r.text for r in refs)
            feature_toks += refs
        elif k == "limit":
            which = p.ident(f"a limit ({', '.join(LIMITS)})")
            if which.text not in LIMITS:
                raise err(which.line, which.col, f"unknown limit {which.text!r} (known: {', '.join(LIMITS)})")
            val = p.take("int", expected="a positive integer")
            p.done()
            if len(val.text) > MAX_INT_DIGITS:
                raise err(val.line, val.col, f"limit {which.text} {val.text[:20]}...: at most {LIMITS[which.text][1]}")
            n, hi = int(val.text), LIMITS[which.text][1]
            if which.text in seen_limits:
                raise err(which.line, which.col, f"limit {which.text!r} is given twice")
            if not 1 <= n <= hi:
                raise err(val.line, val.col, f"limit {which.text} {n} is outside 1..{hi}")
            seen_limits.add(which.text)
            g.limits[which.text] = n
        elif k == "name":
            name = p.ident("a name")
            p.take("punct", "=", "'='")
            term = p.term()
            doc = p.string() if p.peek() is not None else ""
            p.done()
            define(name, "a name")
            g.names[name.text] = Named(name.text, term, doc, "", name.line)
            g.names[name.text].sort = _sort_of(g, term, None, err, allow_rules=False)
        elif k == "guard":
            refs = [p.ident("a name")]
            while p.accept("punct", ","):
                refs.append(p.ident("a name"))
            p.done()
            guard_toks += refs
        else:
            raise err(kw.line, kw.col, f"unknown statement {k!r} (known: grammar, sort, attribute, operator, rule, features, limit, name, guard)")

    if not g.name:
        raise GrammarError(f"{source}:1:1: expected a 'grammar NAME' line")
    for r in g.rules.values():
        for alt in r.alternatives:
            got = _sort_of(g, alt, r.sort, err, allow_rules=True)
            if got != r.sort:
                line, col = _pos(alt)
                raise err(line, col, f"sort mismatch: rule {r.name!r} is of sort {r.sort!r}, this alternative is {got!r}")
    for tok in feature_toks:
        if tok.text not in g.rules:
            raise err(tok.line, tok.col, f"features: {tok.text!r} is not a rule (rules: {', '.join(g.rules) or 'none'})")
        if g.sorts[g.rules[tok.text].sort].kind == "vector":
            raise err(tok.line, tok.col, f"features: rule {tok.text!r} is of a vector sort; features are numbers or booleans")
    for tok in guard_toks:
        if tok.text not in g.names:
            raise err(tok.line, tok.col, f"guard: {tok.text!r} is not a name (names: {', '.join(g.names) or 'none'})")
        if g.sorts[g.names[tok.text].sort].kind != "boolean":
            raise err(tok.line, tok.col, f"guard: name {tok.text!r} is not boolean; a guard is a condition")
        if tok.text in g.guards:
            raise err(tok.line, tok.col, f"guard: {tok.text!r} is given twice")
        g.guards.append(tok.text)
    return g


def _pos(term) -> tuple[int, int]:
    return term.line, term.col


def _need_sort(g: Grammar, tok: _Tok, err):
    if tok.text not in g.sorts:
        raise err(tok.line, tok.col, f"unknown sort {tok.text!r} (declared: {', '.join(g.sorts) or 'none'})")


def _sort_of(g: Grammar, term, expected: str | None, err, *, allow_rules: bool) -> str:
    if isinstance(term, Lit):
        if expected is not None and g.sorts[expected].kind == "number":
            return expected
        if expected is None and g.number_sort():
            return g.number_sort()
        raise err(term.line, term.col, f"the integer {term.value} stands where a {expected!r} is expected")
    if isinstance(term, Ref):
        if term.name in g.attributes:
            return g.attributes[term.name].sort
        if term.name in g.names:
            return g.names[term.name].sort
        if term.name in g.rules and allow_rules:
            return g.rules[term.name].sort
        known = list(g.attributes) + list(g.names) + (list(g.rules) if allow_rules else [])
        what = "attribute, rule or name" if allow_rules else "attribute or name"
        raise err(term.line, term.col, f"unknown {what} {term.name!r} (known: {', '.join(known) or 'none'})")
    if term.op not in g.operators:
        if term.op in BUILTINS:
            raise err(term.line, term.col, f"operator {term.op!r} is not declared in this grammar (declare it with 'operator {term.op}(...) -> ...')")
        raise err(term.line, term.col, f"unknown operator {term.op!r} (declared: {', '.join(g.operators) or 'none'})")
    op = g.operators[term.op]
    if len(term.args) != len(op.args):
        raise err(term.line, term.col, f"operator {term.op!r} takes {len(op.args)} argument(s), got {len(term.args)}")
    got = tuple(_sort_of(g, a, want, err, allow_rules=allow_rules) for a, want in zip(term.args, op.args))
    if got != op.args:
        raise err(term.line, term.col, f"sort mismatch: {term.op} expects ({', '.join(op.args)}), got ({', '.join(got)})")
    return op.result


# ---------------------------------------------------------------------- files
def _shipped() -> dict:
    """The shipped grammar files by name: the installed ``polhom_logic.grammars``, or ``grammar/`` of a checkout."""
    try:
        folder = resources.files("polhom_logic.grammars")
        found = {p.name[:-8]: p for p in folder.iterdir() if p.name.endswith(".grammar")}
        if found:
            return found
    except ModuleNotFoundError:
        pass
    checkout = Path(__file__).resolve().parents[2] / "grammar"
    return {p.stem: p for p in checkout.glob("*.grammar")}


def list_grammars() -> list[str]:
    """Names of the shipped grammars.

    Returns
    -------
    list of str

    Examples
    --------
    ['chores', 'door', 'fetch', 'frozenlake', 'object', 'skills', 'taxi']
    ['chores', 'door', 'fetch', 'object', 'frozenlake', 'skills', 'taxi']
    """
    return sorted(_shipped())


def load_grammar(name_or_path: str | Path = "door") -> Grammar:
    """Load a shipped grammar by name (``door``, ``object``) or a grammar file by path.

    Parameters
    ----------
    name_or_path : str or Path

    Returns
    -------
    Grammar

    Raises
    ------
    GrammarError
        An unknown name, an unreadable file, or a grammar with errors.

    Examples
    --------
    >>> load_grammar("object").name
    'object'
    """
    user = read_user_file(name_or_path, ".grammar", GrammarError, "grammar file")
    if user is not None:
        return parse_grammar(user[0], source=user[1])
    shipped = _shipped()
    if str(name_or_path) not in shipped:
        raise GrammarError(f"unknown grammar {str(name_or_path)!r}: expected one of {', '.join(sorted(shipped))} or a path to a .grammar file")
    return parse_grammar(shipped[str(name_or_path)].read_text(encoding="utf-8"), source=f"grammar/{name_or_path}.grammar")
