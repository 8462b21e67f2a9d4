"""A general policy's abstract states as tables (the thesis' Table 7.1): text, Markdown, LaTeX or JSON rows.

``polhom inspect`` prints these; they are the library's, so a script gets the same table.

Examples
--------
>>> from polhom_logic.datasets import load_reach_door_skill
>>> print(abstract_state_table(load_reach_door_skill(), "text").splitlines()[1])
   S1  FORWARD     ADFG ≤ 1 ∧ AFHG ∧ IGR    [open_door0: 2 (4,7,1) (4,9,3); open_door1: 2 (8,7,1) (8,9,3)]
"""

from __future__ import annotations

import json

from ..exceptions import ParameterError
from ..features.latex import latex_escape
from ..rules import to_latex

__all__ = ["abstract_state_rows", "abstract_state_table", "trajectory_rows", "trajectory_table", "TABLE_FORMATS"]

TABLE_FORMATS = ("text", "markdown", "latex", "json")


def abstract_state_rows(general) -> list[dict]:
    """One row per abstract state: id, rule (text and LaTeX), action, goal, transitions, mapped states per policy.

    Parameters
    ----------
    general : GeneralPolicy

    Returns
    -------
    list of dict
        Keys ``id``, ``rule``, ``latex``, ``action``, ``goal``, ``transitions``, ``mapped``
        (policy name -> the ``[x, y, o]`` of its states mapped there).

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> row = abstract_state_rows(load_reach_door_skill())[1]
    >>> row["id"], row["action"], sorted(row["states"])
    ('S1', 'FORWARD', ['open_door0', 'open_door1'])
    """
    rows = []
    for b in general.states:
        mapped = {m.name: [list(m.where.get(s, (s,))[:3]) for s, bb in sorted(m.h.items()) if bb == b.id]
                  for m in general.mappings}
        rule = general.ruleset.rules[b.id]
        rows.append({"id": b.id, "rule": str(rule), "latex": to_latex(rule), "action": b.action, "goal": b.is_goal,
                     "transitions": b.transitions, "states": mapped})
    return rows


def abstract_state_table(general, fmt: str = "text") -> str:
    """The abstract states as a table in ``fmt`` (the thesis' Table 7.1).

    Parameters
    ----------
    general : GeneralPolicy
    fmt : {"text", "markdown", "latex", "json"}
        One of :data:`TABLE_FORMATS`.

    Returns
    -------
    str

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> abstract_state_table(load_reach_door_skill(), "markdown").splitlines()[0]
    '| id | rule | action | open_door0 | open_door1 |'

    References
    ----------
    S. Rajendran, "Autonomous abstraction of policies based on policy homomorphism",
    PhD thesis, UT Arlington, 2009, Table 7.1.
    """
    if fmt not in TABLE_FORMATS:
        raise ParameterError(f"fmt: expected one of {', '.join(TABLE_FORMATS)}, got {fmt!r}")
    rows = abstract_state_rows(general)
    if fmt == "json":
        return json.dumps(rows, indent=1)
    if fmt == "markdown":
        names = [m.name for m in general.mappings]
        out = ["| id | rule | action | " + " | ".join(names) + " |", "|---|---|---|" + "---|" * len(names)]
        for r in rows:
            cells = [" ".join(f"({a},{b},{c})" for a, b, c in r["states"][n][:3]) + (" …" if len(r["states"][n]) > 3 else "")
                     for n in names]
            out.append(f"| {r['id']} | {r['rule'].replace('|', chr(92) + '|')} | {r['action'] or 'goal'} | " + " | ".join(cells) + " |")
        return "\n".join(out)
    if fmt == "latex":
        out = ["\\begin{tabular}{lll}", "\\hline", "id & rule & action \\\\", "\\hline"]
        out += [f"{latex_escape(r['id'])} & ${r['latex']}$ & {latex_escape(r['action'] or 'goal')} \\\\" for r in rows]
        return "\n".join(out + ["\\hline", "\\end{tabular}"])
    out = []
    for r in rows:
        counts = "; ".join(f"{n}: {len(v)} " + " ".join(f"({','.join(map(str, st))})" for st in v[:2])
                           + (" …" if len(v) > 2 else "") for n, v in r["states"].items() if v)
        out.append(f"{r['id']:>5}  {r['action'] or 'goal':<10}  {r['rule']}    [{counts}]")
    return "\n".join(out)


def trajectory_rows(general, graph, start: int, *, seed: int = 0) -> list[dict]:
    """A trajectory of a base policy, each state with the policy's action and its abstract state and rule.

    Parameters
    ----------
    general : GeneralPolicy
    graph : networkx.MultiDiGraph
        A policy graph (its states are read through its observations).
    start : int
        The first state.
    seed : int
        Seeds the trajectory's draws (:func:`~polhom_logic.policy.sample_trajectory`).

    Returns
    -------
    list of dict
        Keys ``state`` (the node), ``where`` (a grid world's ``(x, y, o)``, else ``name value, ...``),
        ``action`` (``None`` at the last state), ``abstract`` (``None`` where no rule holds) and ``rule``.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies, load_reach_door_skill
    >>> from polhom_logic.policy import state_where
    >>> g = load_reach_door_policies()[0]
    >>> rows = trajectory_rows(load_reach_door_skill(), g, state_where(g, {"x": 2, "y": 5, "o": 0, "floor": 0}))
    >>> [(r["where"], r["action"], r["abstract"]) for r in rows[-2:]]
    [('(4, 7, 1)', 'FORWARD', 'S1'), ('(4, 8, 1)', None, 'goal')]
    """
    from ..features import graph_observations
    from ..policy import sample_trajectory
    from .base import GRID_POSE, prepare
    base = prepare([graph])[0]
    grid = tuple(base.describe[:3]) == GRID_POSE[:3]
    traj = sample_trajectory(graph, seed=seed, start=start)
    path = [start] + [s2 for _, _, s2 in traj]
    taken = [a for _, a, _ in traj] + [None]          # the policy's action at each state (none at the last)
    labels = general.abstract_states(graph_observations(graph))
    return [{"state": s, "where": f"({', '.join(str(v) for v in base.where(s)[:3])})" if grid else base.where_text(s),
             "action": a, "abstract": labels[s], "rule": None if labels[s] is None else str(general.ruleset.rules[labels[s]])}
            for s, a in zip(path, taken)]


def trajectory_table(general, graph, start: int, *, seed: int = 0) -> str:
    """:func:`trajectory_rows` as a text table: state, action, abstract state, rule (what ``polhom inspect --trajectory`` prints).

    Parameters
    ----------
    general : GeneralPolicy
    graph : networkx.MultiDiGraph
    start : int
    seed : int

    Returns
    -------
    str

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies, load_reach_door_skill
    >>> g = load_reach_door_policies()[0]
    >>> print(trajectory_table(load_reach_door_skill(), g, 0).splitlines()[0])
    state      action   abstract  rule
    """
    rows = trajectory_rows(general, graph, start, seed=seed)
    width = max(len(r["where"]) for r in rows)
    act = max(len(str(r["action"] or "")) for r in rows + [{"action": "action"}])
    lines = [f"{'state':<{width}}  {'action':<{act}}  {'abstract':>8}  rule"]
    for r in rows:
        lines.append(f"{r['where']:<{width}}  {r['action'] or '-':<{act}}  {r['abstract'] or '-':>8}  {r['rule'] or ''}")
    return "\n".join(lines)
