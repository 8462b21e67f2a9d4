r"""A starting grammar for a new domain, written from the raw attributes its policies carry.

A user who brings their own MDP has attributes with their own names and no grammar that
reads them. :func:`starter_grammar` writes one as text, to be read and edited: every
numeric attribute the goal binds gives the difference still to travel (``goal − state``),
its sign, and with two or three such attributes the Manhattan distance over them; every
numeric attribute is also a feature as it is, and attributes holding only 0 and 1 are
conditions. ``polhom grammar init`` writes it to a file.

Examples
--------
>>> import numpy as np
>>> from polhom_logic.domain import TabularMDP
>>> from polhom_logic.learning import value_iteration
>>> from polhom_logic.policy import policy_graph
>>> nxt = np.array([[max(s - 1, 0), min(s + 1, 9)] for s in range(10)])
>>> line = TabularMDP.from_arrays(nxt, reward=-1.0, attributes={"pos": np.arange(10), "edge": np.isin(np.arange(10), [0, 9])},
...                               action_names=["LEFT", "RIGHT"], name="line").with_goal({"pos": 7})
>>> text = starter_grammar([policy_graph(line, value_iteration(line).q)], name="line")
>>> print("\n".join(l for l in text.splitlines() if l.startswith(("attribute", "rule", "name"))))
attribute POS   : num  = pos       "the state's pos (0 to 9)"
attribute G_POS : num  = goal_pos  "the goal's pos"
attribute EDGE  : bool = edge      "the state's edge holds (0 or 1)"
rule Delta : num  = sub(G_POS, POS)
rule Raw   : num  = POS
rule Num   : num  = Delta | Raw
rule Sign  : bool = gt(Delta, 0) | lt(Delta, 0) | eq(Delta, 0)
rule Flag  : bool = EDGE
rule Bool  : bool = Sign | Flag
name D_POS = sub(G_POS, POS)  "pos still to go (the goal's minus the state's)"
>>> from polhom_logic.features import FeatureSpace, graph_observations, parse_grammar
>>> g = policy_graph(line, value_iteration(line).q)
>>> FeatureSpace(parse_grammar(text)).fit(graph_observations(g)).names_
['D_POS', 'EDGE', 'POS', 'D_POS = 0', 'D_POS > 0', 'D_POS < 0']

References
----------
Rajendran (2009), Sections 6.3.1 and 7.1 (features of ``(s, G)`` built from base
attributes by arithmetic, relational and logical operators).
"""

from __future__ import annotations

import re
import textwrap

import numpy as np

from ..exceptions import ParameterError
from .grammar import parse_grammar
from .observe import graph_observations

__all__ = ["starter_grammar"]

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")

#: Operators the starting grammar declares, with their text and LaTeX templates.
_OPERATORS = (
    ("sub(num, num) -> num", "", '"($0 − $1)"', '"($0 - $1)"'),
    ("abs(num) -> num", "", '"|$0|"', r'"\left|$0\right|"'),
    ("add(num, num) -> num", "commutative", '"($0 + $1)"', '"($0 + $1)"'),
    ("gt(num, num) -> bool", "", '"$0 > $1"', '"$0 > $1"'),
    ("lt(num, num) -> bool", "", '"$0 < $1"', '"$0 < $1"'),
    ("eq(num, num) -> bool", "commutative", '"$0 = $1"', '"$0 = $1"'),
)


def _symbol(raw: str, taken: set) -> str:
    base = re.sub(r"[^A-Za-z0-9]+", "_", raw).strip("_").upper() or "A"
    if not base[0].isalpha():
        base = "A_" + base
    sym, k = base, 2
    while sym in taken:
        sym, k = f"{base}_{k}", k + 1
    taken.add(sym)
    return sym


def _columns(graphs) -> tuple[dict, list, list]:
    """Every raw attribute all graphs offer, their values over all states; the goal-bound names; what was skipped and why."""
    obs = [graph_observations(g) for g in graphs]
    names = [k for k in obs[0] if all(k in o for o in obs[1:])]
    goal_keys = {k for g in graphs for k, v in (g.graph.get("goal") or {}).items()
                 if isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)}
    cols, skipped = {}, []
    for k in names:
        parts = [np.asarray(o[k]) for o in obs]
        if any(p.ndim != 1 or p.dtype.kind not in "biuf" for p in parts):
            skipped.append((k, None))
            continue
        if not _IDENT.match(k):
            raise ParameterError(f"policies: attribute {k!r} is not a name a grammar can read (letters, digits and "
                                 f"'_', not starting with a digit); rename it in the MDP's attributes")
        cols[k] = np.concatenate(parts).astype(np.float64)
    bound = [k for k in cols if k in goal_keys and f"goal_{k}" in cols]      # in the states' own order
    return cols, bound, skipped


def starter_grammar(graphs, *, name: str = "starter", title: str | None = None) -> str:
    """A grammar over the raw attributes of ``graphs``' states and goals, as the text of a ``.grammar`` file.

    Parameters
    ----------
    graphs : list of networkx.MultiDiGraph
        Policy graphs of one domain (:func:`~polhom_logic.policy.policy_graph`, or loaded
        with :func:`~polhom_logic.policy.load_policy`); their goal bindings say which
        attributes a goal binds.
    name : str, default "starter"
        The grammar's name (an identifier).
    title : str, optional
        Its one-line description.

    Returns
    -------
    str
        Grammar text that :func:`~polhom_logic.features.parse_grammar` accepts: for each
        numeric attribute ``a`` the goal binds, ``sub(goal_a, a)`` (named ``D_A``) and its
        sign; with two or three of them the sum of their absolute values (``DIST``); every
        numeric attribute as it is (absolute places: keep them where the domain's hazards
        stay put, drop them for rules that should move with the goal); every attribute of
        only 0 and 1 values as a condition. Attributes the same on every state are left out (they tell no state
        apart), and so are those that are not one number per state, each with a comment.

    Raises
    ------
    ParameterError
        No graphs, an invalid ``name``, an attribute whose name a grammar cannot read, or
        no attribute that varies.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> text = starter_grammar(load_reach_door_policies()[:1], name="grid")
    >>> [l.split()[1] for l in text.splitlines() if l.startswith(("name", "rule"))]
    ['Delta', 'Dist', 'Raw', 'Num', 'Sign', 'Flag', 'Bool', 'D_X', 'D_Y', 'DIST']

    References
    ----------
    Rajendran (2009), Sections 6.3.1 and 7.1.
    """
    graphs = list(graphs)
    if not graphs:
        raise ParameterError("graphs: expected at least one policy graph, got none")
    if not isinstance(name, str) or not _IDENT.match(name):
        raise ParameterError(f"name: expected an identifier (letters, digits, '_'), got {name!r}")
    cols, bound, skipped = _columns(graphs)
    taken: set = set()
    attrs, deltas, raws, flags = [], [], [], []
    done = set()
    for k in bound:
        v, gv = cols[k], cols[f"goal_{k}"]
        done.update((k, f"goal_{k}"))
        if v.min() == v.max() == gv.min() == gv.max():
            skipped.append((f"{k} and goal_{k}", f"{v.min():g}"))
            continue
        sym = _symbol(k, taken)
        gsym = _symbol("G_" + sym, taken)
        attrs += [(sym, "num", k, f"the state's {k} ({v.min():g} to {v.max():g})"), (gsym, "num", f"goal_{k}", f"the goal's {k}")]
        deltas.append((sym, gsym, k))
        if v.min() < v.max():
            raws.append(sym)
    for k, v in cols.items():
        if k in done:
            continue
        if v.min() == v.max():
            skipped.append((k, f"{v.min():g}"))
            continue
        sym = _symbol(k, taken)
        if np.isin(v, (0.0, 1.0)).all():
            attrs.append((sym, "bool", k, f"the state's {k} holds (0 or 1)"))
            flags.append(sym)
        else:
            attrs.append((sym, "num", k, f"the state's {k} ({v.min():g} to {v.max():g})"))
            raws.append(sym)
    if not deltas and not raws and not flags:
        raise ParameterError(f"graphs: no attribute varies over their states "
                             f"({', '.join(k for k, _ in skipped) or 'none given'}): a grammar would have no feature")
    return _text(graphs, name, title, attrs, deltas, raws, flags, skipped)


def _text(graphs, name, title, attrs, deltas, raws, flags, skipped) -> str:
    ids = [str(g.graph.get("policy_id") or g.graph.get("world") or "?") for g in graphs]
    shown = ", ".join(ids[:4]) + (f" and {len(ids) - 4} more" if len(ids) > 4 else "")
    worlds = sorted({str(g.graph.get("world") or "?") for g in graphs})
    title = title or f"Features of (s, G) over the attributes of {', '.join(worlds[:2])}{' ...' if len(worlds) > 2 else ''}"
    out = [f"# Written by `polhom grammar init` from {len(ids)} polic{'y' if len(ids) == 1 else 'ies'} ({shown}).",
           "# A starting point: keep the features that should carry to new goals and worlds, drop the",
           "# ones that name places of the training worlds, and add the relations your domain has.",
           "", f'grammar {name} "{title.replace(chr(34), chr(39))}"', "", "sort num : number", "sort bool : boolean", ""]
    w = max(len(a[0]) for a in attrs)
    wr = max(len(a[2]) for a in attrs)
    out += [f'attribute {s:<{w}} : {sort:<4} = {raw:<{wr}}  "{doc}"' for s, sort, raw, doc in attrs]
    const = [f"{k} ({v})" for k, v in skipped if v is not None]
    other = [k for k, v in skipped if v is None]
    if const:
        out += textwrap.wrap("left out, the same on every state: " + ", ".join(const), 92,
                             initial_indent="# ", subsequent_indent="#   ", break_on_hyphens=False)
    if other:
        out += textwrap.wrap("left out, not one number per state: " + ", ".join(other), 92,
                             initial_indent="# ", subsequent_indent="#   ", break_on_hyphens=False)
    out.append("")
    out += [f"operator {sig:<21} {extra:<11} text {text:<11} latex {latex}" for sig, extra, text, latex in _OPERATORS]
    out.append("")
    diffs = [f"sub({g}, {s})" for s, g, _ in deltas]
    rules, num, boolean = [], [], []

    def rule(name, sort, terms, into):       # a rule over the terms there are, joined into its group
        if terms:
            rules.append((name, sort, " | ".join(terms)))
            into.append(name)

    dist = None
    if 2 <= len(deltas) <= 3:
        dist = f"abs({diffs[0]})"
        for d in diffs[1:]:
            dist = f"add({dist}, abs({d}))"
    rule("Delta", "num", diffs, num)
    rule("Dist", "num", [dist] if dist else [], num)
    rule("Raw", "num", raws, num)
    rule("Num", "num", list(num), [])
    rule("Sign", "bool", ["gt(Delta, 0)", "lt(Delta, 0)", "eq(Delta, 0)"] if deltas else [], boolean)
    rule("Flag", "bool", flags, boolean)
    rule("Bool", "bool", list(boolean), [])
    wn = max(len(r[0]) for r in rules)
    out += [f"rule {n:<{wn}} : {sort:<4} = {term}" for n, sort, term in rules] + [""]
    out.append("features " + ", ".join(x for x in ("Num", "Bool") if any(r[0] == x for r in rules)))
    size = 9 if len(deltas) <= 2 else 14
    out += ["", "limit depth 5", f"limit size {size}", "limit features 100"]
    names = [(f"D_{s}", d, f"{k} still to go (the goal's minus the state's)") for (s, _, k), d in zip(deltas, diffs)]
    if dist:
        names.append(("DIST", dist, "the Manhattan distance from the goal over " + ", ".join(k for *_, k in deltas)))
    if names:
        out.append("")
        wn = max(len(n[0]) for n in names)
        out += [f'name {n:<{wn}} = {term}  "{doc}"' for n, term, doc in names]
    text = "\n".join(out) + "\n"
    parse_grammar(text, source=f"{name}.grammar")       # what it writes, it can read
    return text
