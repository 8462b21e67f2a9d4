"""The grammar language's terms and tokens: the tokenizer, the term parser and the parsed terms
(:class:`Ref`, :class:`Lit`, :class:`App`); :mod:`.grammar` parses statements with them.

Examples
--------
>>> p = _Parser(_tokenize("norm1(vsub(G, A))", 1, None), None, (1, 18))
>>> p.term()
App(op='norm1', args=(App(op='vsub', args=(Ref(name='G', line=1, col=12), Ref(name='A', line=1, col=15)), line=1, col=7),), line=1, col=1)
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["Ref", "Lit", "App"]

#: Deepest nesting of operator applications in a rule, and the most digits of an integer.
MAX_NESTING = 64
MAX_INT_DIGITS = 9

_TOKEN = re.compile(r"""
    (?P<ws>[ \t]+)
  | (?P<comment>\#.*)
  | (?P<string>"(?:[^"\\\n]|\\.)*")
  | (?P<arrow>->)
  | (?P<int>-?[0-9]+)
  | (?P<ident>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<punct>[(),:=|])
""", re.VERBOSE)


@dataclass(frozen=True)
class _Tok:
    kind: str
    text: str
    line: int
    col: int


@dataclass(frozen=True)
class Ref:
    """A reference to an attribute, rule or name (a node of a parsed grammar term).

    Parameters
    ----------
    name : str
    line, col : int
        Where it is in the grammar text.

    Examples
    --------
    >>> Ref("A", 3, 10).name
    'A'
    """

    name: str
    line: int
    col: int


@dataclass(frozen=True)
class Lit:
    """An integer literal (a constant of a number sort).

    Parameters
    ----------
    value : int
    line, col : int

    Examples
    --------
    >>> Lit(1, 4, 2).value
    1
    """

    value: int
    line: int
    col: int


@dataclass(frozen=True)
class App:
    """An operator applied to terms.

    Parameters
    ----------
    op : str
        The operator's name.
    args : tuple
        Its argument terms (:class:`Ref`, :class:`Lit`, :class:`App`).
    line, col : int

    Examples
    --------
    >>> App("norm1", (Ref("A", 1, 7),), 1, 1).op
    'norm1'
    """

    op: str
    args: tuple
    line: int
    col: int


def _tokenize(line: str, lineno: int, err) -> list[_Tok]:
    toks = []
    pos = 0
    while pos < len(line):
        m = _TOKEN.match(line, pos)
        if not m:
            raise err(lineno, pos + 1, f"unexpected character {line[pos]!r}")
        kind = m.lastgroup
        if kind not in ("ws", "comment"):
            toks.append(_Tok(kind, m.group(), lineno, pos + 1))
        pos = m.end()
    return toks


class _Parser:
    def __init__(self, toks: list[_Tok], err, end: tuple[int, int]):
        self.toks, self.i, self.err, self.end = toks, 0, err, end

    def peek(self) -> _Tok | None:
        return self.toks[self.i] if self.i < len(self.toks) else None

    def where(self):
        t = self.peek()
        return (t.line, t.col) if t else self.end

    def fail(self, expected: str):
        t = self.peek()
        got = "end of statement" if t is None else repr(t.text)
        line, col = self.where()
        raise self.err(line, col, f"expected {expected}, got {got}")

    def take(self, kind: str, text: str | None = None, expected: str | None = None) -> _Tok:
        t = self.peek()
        if t is None or t.kind != kind or (text is not None and t.text != text):
            self.fail(expected or (repr(text) if text else kind))
        self.i += 1
        return t

    def accept(self, kind: str, text: str | None = None) -> _Tok | None:
        t = self.peek()
        if t is not None and t.kind == kind and (text is None or t.text == text):
            self.i += 1
            return t
        return None

    def done(self):
        if self.peek() is not None:
            self.fail("end of statement")

    def ident(self, what: str) -> _Tok:
        return self.take("ident", expected=what)

    def string(self) -> str:
        t = self.take("string", expected="a quoted string")
        # only \" and \\ are escapes; every other backslash stays (LaTeX printers need them)
        return re.sub(r'\\(["\\])', r"\1", t.text[1:-1])

    def term(self, depth: int = 0):
        t = self.peek()
        if t is None:
            self.fail("a term (attribute, rule, name, integer or operator application)")
        if depth > MAX_NESTING:
            raise self.err(t.line, t.col, f"terms nested more than {MAX_NESTING} deep")
        if t.kind == "int":
            if len(t.text) > MAX_INT_DIGITS:
                raise self.err(t.line, t.col, f"an integer of {len(t.text)} digits (at most {MAX_INT_DIGITS})")
            self.i += 1
            return Lit(int(t.text), t.line, t.col)
        name = self.ident("a term (attribute, rule, name, integer or operator application)")
        if self.accept("punct", "("):
            args = [self.term(depth + 1)]
            while self.accept("punct", ","):
                args.append(self.term(depth + 1))
            self.take("punct", ")", "',' or ')'")
            return App(name.text, tuple(args), name.line, name.col)
        return Ref(name.text, name.line, name.col)


def _template_ok(tmpl: str, arity: int) -> bool:
    for m in re.finditer(r"\$(\$|\d+)?", tmpl):
        g = m.group(1)
        if g is None or (g != "$" and int(g) >= arity):
            return False
    return True
