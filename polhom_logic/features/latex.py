"""LaTeX for feature labels and rule exports: escaping plain text, and refusing unsafe labels.

Feature labels are LaTeX math written by grammar templates; labels read from files
(skills, rule sets, grammars) must not carry commands that a LaTeX engine would run
(``\\write18``, ``\\input``, ``\\catcode``, ...): :func:`unsafe_latex` checks a label
against an allowlist of math commands.
"""

from __future__ import annotations

import re

__all__ = ["latex_escape", "unsafe_latex", "SAFE_LATEX"]


# Unicode the printers use, as LaTeX that compiles in text mode (inside \text{...})
_TEXT_CHARS = {"−": "-", "∧": r"\ensuremath{\land}", "∨": r"\ensuremath{\lor}", "¬": r"\ensuremath{\neg}",
               "·": r"\ensuremath{\cdot}", "×": r"\ensuremath{\times}", "‖": r"\ensuremath{\Vert}",
               "|": r"\ensuremath{\vert}", "≤": r"\ensuremath{\le}", "≥": r"\ensuremath{\ge}", "≠": r"\ensuremath{\ne}",
               "<": r"\ensuremath{<}", ">": r"\ensuremath{>}", "₁": r"\ensuremath{_1}", "₂": r"\ensuremath{_2}",
               "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}


def latex_escape(text: str) -> str:
    r"""Plain text as LaTeX text-mode source: specials escaped, the printers' Unicode as math, anything else '?'.

    Parameters
    ----------
    text : str

    Returns
    -------
    str

    Examples
    --------
    >>> print(latex_escape("a_b & 50% ≤"))
    a\_b \& 50\% \ensuremath{\le}
    """
    out = []
    for c in text:
        if c == "\\":
            out.append(r"\textbackslash{}")
        elif c in "_&%$#{}":
            out.append("\\" + c)
        elif c in _TEXT_CHARS:
            out.append(_TEXT_CHARS[c])
        elif " " <= c <= "~":
            out.append(c)
        else:
            out.append("?")
    return "".join(out)


#: The LaTeX commands a feature's label may use (math mode): anything else in a label read from a
#: file — \write18, \input, \def, \catcode, ... — is refused, and so are ^^ escapes, '#', '%' and
#: unbalanced braces, which could reach outside the label.
SAFE_LATEX = frozenset("""
mathit mathrm mathbf mathsf mathtt mathcal operatorname text textit textrm ensuremath vec hat bar tilde overline
underline lVert rVert lvert rvert Vert vert left right big Big bigl bigr Bigl Bigr min max sum prod cdot times div pm mp
land lor neg lnot wedge vee le leq ge geq ne neq equiv approx sim in notin subset subseteq cap cup lfloor rfloor lceil
rceil langle rangle mid quad qquad frac dfrac tfrac sqrt bmod pmod infty to rightarrow leftarrow Rightarrow ldots cdots
dots prime emptyset textbackslash textasciitilde textasciicircum
alpha beta gamma delta epsilon varepsilon zeta eta theta vartheta iota kappa lambda mu nu xi pi rho sigma tau upsilon
phi varphi chi psi omega Gamma Delta Theta Lambda Xi Pi Sigma Upsilon Phi Psi Omega
""".split())
_CONTROL = re.compile(r"\\([A-Za-z]+|.?)")


def unsafe_latex(label: str) -> str | None:
    r"""Why ``label`` is not safe to paste into a LaTeX document, or ``None`` when it is.

    Parameters
    ----------
    label : str
        A feature's LaTeX label (from a grammar file).

    Returns
    -------
    str or None

    Examples
    --------
    >>> unsafe_latex(r"\lVert \vec{x} \rVert_1") is None
    True
    >>> print(unsafe_latex(r"\write18{rm -rf ~}"))
    \write is not an allowed LaTeX command
    """
    if "^^" in label:
        return "'^^' character escapes are not allowed"
    for c in "#%":
        if c in label.replace("\\" + c, ""):
            return f"an unescaped {c!r} is not allowed"
    depth = 0
    for m in re.finditer(r"\\.|[{}]", label, re.S):
        t = m.group()
        if t == "{":
            depth += 1
        elif t == "}":
            depth -= 1
            if depth < 0:
                return "unbalanced braces"
    if depth:
        return "unbalanced braces"
    for m in _CONTROL.finditer(label):
        word = m.group(1)
        if word.isalpha() and word not in SAFE_LATEX:
            return f"\\{word} is not an allowed LaTeX command"
        if not word.isalpha() and word not in tuple(",;:! {}_&%$#|\\"):
            return f"the control symbol {m.group()!r} is not allowed"
    return None
