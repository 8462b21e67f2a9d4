"""The experiments' results as tables: censored steps, intervals, ratios with their bounds, and summaries across worlds.

What ``results.md`` prints for E1–E3, E6 and ``polhom reuse`` (:func:`table_lines`, the
cells hierarchy, chores and the lifelong agent share) and the aggregates across worlds
(:func:`aggregate`); the statistics themselves are :mod:`polhom_logic.reuse.evaluation`'s.

References
----------
S. Rajendran, "Autonomous abstraction of policies based on policy homomorphism", PhD
thesis, UT Arlington, 2009, Chapter 7 (the experiments' tables).
"""

from __future__ import annotations

import numpy as np

from ..reuse import interquartile_mean

__all__ = ["table_lines", "aggregate", "bound_prefix"]


def aggregate(worlds: dict, aucs: dict, seed: int = 0) -> dict:
    """Across worlds, per condition: the interquartile mean of every run's AUC with its interval, and against
    primitive-only the mean over worlds of the probability of improvement to 90% (Agarwal et al. 2021).

    Parameters
    ----------
    worlds : dict
        World -> condition -> summary (:func:`~polhom_logic.reuse.summarise_conditions`).
    aucs : dict of str to list of float
        Per condition, every run's normalised AUC (:meth:`~polhom_logic.reuse.Curve.auc`) in every world.
    seed : int

    Returns
    -------
    dict
        Condition -> ``auc_iqm``, ``auc_iqm_ci``, ``runs`` and (but primitive) ``p_faster_to_90``.

    Examples
    --------
    >>> a = aggregate({"w": {"primitive": {}, "general": {"vs_primitive": {"steps_to_90": {"p_faster": 1.0}}}}},
    ...               {"primitive": [0.5, 0.6, 0.7, 0.8], "general": [0.9, 0.95, 0.97, 0.99]})
    >>> round(a["general"]["auc_iqm"], 3), a["general"]["p_faster_to_90"], "p_faster_to_90" in a["primitive"]
    (0.96, 1.0, False)
    """
    out = {}
    for c, xs in aucs.items():
        iqm = interquartile_mean(np.array(xs), seed=seed)
        out[c] = {"auc_iqm": iqm["iqm"], "auc_iqm_ci": iqm["ci"], "runs": iqm["n"]}
        p = [w[c]["vs_primitive"]["steps_to_90"]["p_faster"] for w in worlds.values()
             if c in w and "vs_primitive" in w[c]]
        if p:
            out[c]["p_faster_to_90"] = float(np.mean(p))
    return out


def _fmt(v, scale=1.0, digits=0):
    return "—" if v is None else f"{v / scale:,.{digits}f}"


def _markdown(r: dict) -> str:
    g = r["general_policy"]
    what = ("CLEAN ROOMS with general policies as options" if "general_policies" in r else
            f"a skill reused on the task {r['goal']} of {r['map']}" if isinstance(r.get("goal"), dict) else
            "REACH DOOR reused in novel worlds")
    learner = {k: r["learner"][k] for k in ("epsilon", "q_init", "option_q_init", "alpha", "omega", "backup", "plan_every",
                                            "prefer_weighted",
                                            "exploration", "temperature", "decay", "nongreedy_target", "eval_every", "eval_at")
               if k in r["learner"]}
    lines = [f"# {r['experiment']}: {what} ({'stochastic' if r['stochastic'] else 'deterministic'})", "",
             f"seed {r['seed']}, {r['runs']} runs per condition, {r['learner']['steps']:,} primitive steps per run, "
             f"learner {(r['regime'] + ' ') if r.get('regime') else ''}{learner}; {r['seconds']['total']:.1f} s.", ""]
    if r.get("option_start") == "top":
        lines += ["Each skill is its safe lattice; its options start where the lattice's top node decides and go on by "
                  "every node (option_start 'top').", ""]
    elif r.get("start") == "top":          # polhom reuse --start top
        lines += ["The options start only where the skill's top node decides and go on by every node (start 'top').", ""]
    if r.get("option_lengths"):
        lines += ["Mean primitive steps per option call (from up to 200 available starts each): " + "; ".join(
            f"{c} " + ", ".join(f"{n} {v:.1f}" for n, v in opts.items()) for c, opts in r["option_lengths"].items()) + ".", ""]
    for name, gp in r.get("general_policies", {}).items():
        shape = f" ({gp['stopped']})" if str(gp.get("stopped", "")).startswith("lattice") else ""
        lines += [f"General policy {name}{shape}: {gp['abstract_states']} abstract states, covering "
                  + ", ".join(f"{100 * c['share']:.0f}%" for c in gp["coverage"])
                  + f" of its training policies; verifier: {'no violation' if gp['verified'] else gp['violations']}.", ""]
    if "coverage" in g and "general_policies" not in r:
        lines += [f"General policy: {g['abstract_states']} abstract states, covering "
                  + ", ".join(f"{100 * c['share']:.0f}%" for c in g["coverage"])
                  + f" of the training policies; verifier: {'no violation' if g['verified'] else g['violations']}."
                  + (f" Policies that did not converge (used, flagged): {', '.join(g['unconverged'])}." if g.get("unconverged") else ""), ""]
    if len(g.get("lattice", [])) > 1:
        lines += ["Lattice (most general first): " + "; ".join(
            f"{n['node']} ({n['level']}) {len(n['policies'])} polic{'y' if len(n['policies']) == 1 else 'ies'}, "
            f"{n['abstract_states']} abstract states" + ("" if n["gain"] is None else f", gain {n['gain']:.3f}")
            for n in g["lattice"]) + ".", ""]
    lines += table_lines(r["worlds"], "novel world")
    if r.get("aggregate"):
        lines += ["", "Across the worlds: " + "; ".join(
            f"{c} AUC interquartile mean {a['auc_iqm']:.3f}{_interval(a['auc_iqm_ci'], 3)} over {a['runs']} runs"
            + (f", probability of reaching 90% sooner than primitive-only {a['p_faster_to_90']:.2f}"
               if "p_faster_to_90" in a else "") for c, a in r["aggregate"].items()) + "."]
    return "\n".join(lines) + "\n"


def _interval(ci, digits: int = 0) -> str:
    """`` [low, high]``; nothing where there is no spread to show."""
    if ci is None or ci[0] == ci[1]:
        return ""
    return f" [{ci[0]:,.{digits}f}, {ci[1]:,.{digits}f}]"


def bound_prefix(bound: str | None) -> str:
    """What a printed ratio starts with for its bound (:func:`~polhom_logic.reuse.ratio_bound`).

    Parameters
    ----------
    bound : {"=", "≥", "≤", "?"} or None

    Returns
    -------
    str
        ``"≥ "``, ``"≤ "``, ``"? "``, or nothing (``"="`` or None).

    Examples
    --------
    >>> bound_prefix("≤") + "0.16", bound_prefix("=") + "0.10"
    ('≤ 0.16', '0.10')
    """
    return {"≥": "≥ ", "≤": "≤ ", "?": "? "}.get(bound, "")


def _ratio_cell(vs: dict | None, base: str = "primitive") -> str:
    """A ratio of censored means with its bound, interval and the runs each side contributes."""
    if vs is None or vs["ratio"] is None:
        return "—"
    if vs["censored"] == vs["runs"] and vs["base_censored"] == vs["base_runs"]:
        return f"— (no run reached it: {vs['runs']} vs {vs['base_runs']})"
    mark = bound_prefix(vs["ratio_bound"])
    censored = [f"{k} of {who}" for who, k in (("this", vs["censored"]), (base, vs["base_censored"])) if k]
    digits = 3 if vs["ratio"] < 0.1 else 2          # a ratio of 0.011 is not printed as 0.01
    return (f"{mark}{vs['ratio']:.{digits}f}{_interval(vs['ratio_ci'], digits)} ({vs['runs']} vs {vs['base_runs']} runs"
            + (f"; {', '.join(censored)} censored" if censored else "") + ")")


def _steps_cell(level: dict) -> str:
    """Censored mean steps with its interval ("≥" when censored runs make it a lower bound) and the reached count."""
    if level.get("censored_mean") is None:
        return f"{_fmt(level['mean'])} ({level['reached']}/{level['runs']})"
    mark = "≥ " if level["censored"] else ""
    return f"{mark}{level['censored_mean']:,.0f}{_interval(level['ci'])} ({level['reached']}/{level['runs']})"


def table_lines(worlds: dict, world_label: str) -> list[str]:
    """The markdown table of every world's conditions: time to threshold, transfer ratios, AUC, returns.

    Steps are censored means (a run that never reached the level counts at the budget, so
    "≥" marks a lower bound) with 95% bootstrap intervals and how many runs reached the
    level; ratios are over the primitive-only baseline's, with the runs each side
    contributes, censoring, and a Mann–Whitney p-value.

    Parameters
    ----------
    worlds : dict
        World -> condition -> summary (:func:`~polhom_logic.reuse.summarise_conditions`).
    world_label : str
        The first column's heading.

    Returns
    -------
    list of str

    Examples
    --------
    >>> from polhom_logic.reuse import Curve, summarise_conditions
    >>> c = Curve(np.array([0.0, 500.0]), np.array([-25.0, 95.0]), 100.0, -25.0)
    >>> s = summarise_conditions({"primitive": [c, c]})
    >>> s["primitive"]["final_return"] = 95.0
    >>> table_lines({"w": s}, "world")[2]
    '| w | primitive | 0.000 | 500 (2/2) | 500 (2/2) | — | — | 500 | ≥ 500 (0/2) | — | 0.960 | 95.00 | 100.00 |'
    """
    lines = [f"| {world_label} | condition | jumpstart | steps to 50% | steps to 90% | ratio to 90% | p | "
             "median to 90% | steps to 99% | ratio to 99% | AUC | final return | optimal |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for w, conds in worlds.items():
        for c, s in conds.items():
            if c.startswith("_"):
                continue
            vs = s.get("vs_primitive") or {}
            v90, s90 = vs.get("steps_to_90"), s["steps_to_90"]
            jump = "—" if s.get("jumpstart") is None else f"{s['jumpstart']:.3f}"
            p = "—" if v90 is None else f"{v90['mannwhitney_p']:.2g}"
            median = s90.get("km_median")
            med = ("—" if s90.get("budget") is None else f"> {s90['budget']:,.0f}") if median is None else f"{median:,.0f}"
            s50 = _steps_cell(s["steps_to_50"]) if "steps_to_50" in s else "—"
            lines.append(f"| {w} | {c} | {jump} | {s50} | {_steps_cell(s90)} | {_ratio_cell(v90)} | {p} | {med} | "
                         f"{_steps_cell(s['steps_to_99'])} | {_ratio_cell(vs.get('steps_to_99'))} | "
                         f"{s['auc']:.3f}{_interval(s.get('auc_ci'), 3)} | {s['final_return']:.2f} | "
                         f"{s['optimal_return']:.2f} |")
    lines += ["", "Steps to a level are censored means over every run (a run that never reached the level counts at "
              "the budget, so \"≥\" marks a lower bound), with 95% bootstrap intervals and how many runs reached it; "
              "the median is Kaplan–Meier's. Ratios are the condition's censored mean over the primitive-only "
              "baseline's (\"≤\": the baseline has censored runs, so the true ratio is at most this; \"≥\": the "
              "condition has; \"?\": both), with their interval and the runs each side contributes; p is a "
              "two-sided Mann–Whitney test of the steps to 90%. Jumpstart and AUC are normalised returns (0 never "
              "finishing, 1 optimal): the policy before learning, and the area under the curve over the budget."]
    return lines
