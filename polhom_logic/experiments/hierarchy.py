"""Skills over skills: a second-level REACH DOOR skill abstracted from policies over door skills.

The thesis' future work (Chapter 8) asks for skills at several levels. This experiment
builds a second level out of the first and measures what it is worth:

1. **First level.** A REACH DOOR lattice abstracted from the five E1 training policies
   and four policies of generated ``rooms`` worlds (the recipe of ``docs/minigrid.md``),
   or a skill the caller gives.
2. **Policies over skills.** In each generated training house (``generate_map``, many
   rooms) the task is to reach its farthest door (the most doorways from its rooms). The
   house's own REACH DOOR policies (one per door, value iteration) are its options; the
   SMDP policy graph (:func:`~polhom_logic.reuse.hierarchy.smdp_policy_graph`) names them
   by role (``reach_door~0``: the door of the agent's room towards the goal) and takes a
   role wherever one is good enough (``slack``).
3. **Second level.** The abstraction search, with the ``skills`` grammar (the door
   grammar plus ``RHG``, the doorways between the agent's room and the goal's), finds the
   general policy over roles — e.g. ``IGR ∧ ADFG ≥ 1 → reach_door~0``, ``RHG = 1 →
   reach_door~0``, … — and the verifier checks it on the SMDP policy graphs.
4. **Reuse.** In unseen, larger houses the task is again the farthest door. Three
   learners, the same settings: primitive actions only; plus the first-level skill's
   options (one per door, goal-agnostic); plus the second-level skill as one option for
   the task's door, run call-and-return over the first-level options. Steps to 90% of the
   optimal return, ``runs`` runs each.

``polhom hierarchy --out DIR`` runs it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..abstraction import GeneralPolicy, abstract_policies, load_skill, verify_homomorphism
from ..domain import GridWorld, ReachDoor
from ..domain.grid.generate import generate_family, generate_map
from ..exceptions import ParameterError
from ..learning import value_iteration
from ..policy import policy_graph, save_policy
from ..reuse import bindings, chain_return, compare_levels, general_options, run_option
from ..reuse.hierarchy import option_roles, own_door_options, skill_options, smdp_policy_graph
from ..utility import abstract_lattice
from .common import Timer, check_backend, check_jobs, check_runs, learn_policies, on_engine, progress_bar, write_general, write_results
from .checkpoint import RUNS_FOLDER
from .reuse import LEARNER, _plot, _summaries, reach_door_specs, run_conditions
from .tables import _ratio_cell, _steps_cell

__all__ = ["run_hierarchy", "far_door", "house", "HIERARCHY_LEARNER", "FIRST_WEIGHT", "SECOND_WEIGHT"]

#: Every condition's learner: :data:`~polhom_logic.experiments.LEARNER` (among actions of
#: equal value the one of highest exploration weight is taken: ``prefer_weighted``).
HIERARCHY_LEARNER = dict(LEARNER)
#: Exploration weights: a primitive action 1, a first-level skill 2 (as in E1), a skill over skills 3.
FIRST_WEIGHT, SECOND_WEIGHT = 2.0, 3.0
#: The generated ``rooms`` worlds whose REACH DOOR policies join E1's for the first-level skill.
FIRST_EXTRA = ((2, 0), (4, 0), (6, 1), (7, 0))


def house(seed: int, rooms: int, size: tuple) -> GridWorld:
    """The generated house ``seed`` (``rooms`` rooms of a ``size`` floor) with the task of reaching its farthest door.

    Parameters
    ----------
    seed, rooms : int
    size : (int, int)

    Returns
    -------
    GridWorld

    Examples
    --------
    >>> w = house(3, 4, (17, 13))
    >>> w.task.goal == far_door(w.grid), w.grid.name
    (True, 'house_3')
    """
    m = generate_map(seed=seed, rooms=rooms, size=size, name=f"house_{seed}")
    return GridWorld(m, ReachDoor(goal=far_door(m)))


def far_door(grid) -> int:
    """The door with the most doorways between its rooms and the farthest room (the lowest index on ties).

    Parameters
    ----------
    grid : GridMap

    Returns
    -------
    int

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> far_door(load_map("e1_novel_three_rooms"))          # every door is one doorway from the farthest room
    0
    """
    if not grid.doors:
        raise ParameterError(f"world {grid.name!r} has no door")
    return max(range(len(grid.doors)), key=lambda k: (max(grid.room_hops(grid.rooms_at(grid.doors[k].x, grid.doors[k].y,
                                                                                          grid.doors[k].floor))), -k))


def _first_skill(seed: int, out: Path, max_states) -> GeneralPolicy:
    """The first level: a REACH DOOR lattice of E1's five training policies and four generated worlds' (value iteration)."""
    graphs, _ = learn_policies(reach_door_specs(), seed=seed, source="optimal", out=out / "first")
    for s, d in FIRST_EXTRA:
        w = GridWorld(generate_family("rooms", s), ReachDoor(goal=d))
        g = policy_graph(w, value_iteration(w).q)
        g.graph.update(policy_id=f"rooms_{s}_door{d}", converged=True, value_gap=0.0)
        save_policy(g, out / "first" / "policies" / f"rooms_{s}_door{d}.json")
        graphs.append(g)
    return abstract_lattice(graphs, grammar="door", seed=seed, max_states=max_states).general


def _smdp_graph(w: GridWorld, slack: float):
    """A house's SMDP policy graph over its own REACH DOOR policies (one option per door, value iteration)."""
    opts = own_door_options(w)
    roles = option_roles(w, opts, bindings(w, "door"))
    g = smdp_policy_graph(w, opts, roles, slack=slack)
    g.graph.update(policy_id=w.grid.name, converged=True, value_gap=0.0)
    return g


def _policy_return(g, v_star: np.ndarray, starts) -> float:
    """The mean return of the graph's policy (first listed action at each state) from ``starts``, over the optimum's."""
    n = len(v_star)
    nxt, rew, disc = np.full(n, -1, dtype=np.int64), np.zeros(n), np.zeros(n)
    gamma = g.graph["gamma"]
    for s, s2, d in g.edges(data=True):
        if nxt[s] < 0:                      # the first listed edge of each state
            nxt[s], rew[s], disc[s] = s2, d["reward"], gamma ** d.get("tau", 1)
    return float(chain_return(nxt, rew, disc, list(starts)).mean() / np.mean(v_star[list(starts)]))


def _reach(w: GridWorld, opt) -> dict:
    """Where the second-level option is available, and from how many of those states it reaches the task's goal."""
    starts = np.flatnonzero(opt.available)
    ends = [run_option(w, opt, int(s), 0.99)[0] for s in starts]
    return {"available": float(opt.available.mean()), "starts": int(len(starts)),
            "reaches_goal": float(np.mean(w.goal_mask[ends])) if ends else None}


def begin_houses(out, runs, jobs, backend, train_seeds, test_seeds, slack, title: str, progress: bool):
    """The checks and set-up a skills-over-skills experiment starts with: its arguments checked, ``out`` made, a
    timer, and a progress bar over its three conditions' runs in each unseen house (showing "first level")."""
    jobs, runs, backend = check_jobs(jobs), check_runs(runs), check_backend(backend)
    if not train_seeds or not test_seeds:
        raise ParameterError("train_seeds, test_seeds: expected at least one house each")
    if not slack >= 0:
        raise ParameterError(f"slack: expected a value >= 0, got {slack!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    bar = progress_bar(3 * runs * len(test_seeds), title, progress)
    bar.set_postfix_str("first level")
    return jobs, runs, backend, out, Timer(), bar


def _level_settings(steps: int) -> dict:
    """Every condition's learner in the houses of skills over skills: evaluated at step 0, then every 1/600 of ``steps``."""
    return dict(HIERARCHY_LEARNER, steps=steps, eval_every=max(250, steps // 600), eval_at="every")


def _versus_first(summary: dict, curves: dict, keys) -> None:
    """The second level against the first in ``summary["second"]``: ``vs_first`` and, per level in ``keys``, its ratio and bound."""
    vs = summary["second"]["vs_first"] = compare_levels(curves["second"], curves["first"], levels=(0.5, 0.9))
    for key in keys:
        summary["second"][f"{key}_vs_first"] = vs[key]["ratio"]
        summary["second"][f"{key}_vs_first_bound"] = vs[key]["ratio_bound"]


@on_engine
def run_hierarchy(out, *, runs: int = 30, seed: int = 0, jobs: int = 1, steps: int = 150_000,
                  train_seeds=tuple(range(6)), rooms: int = 10, size=(29, 23), test_seeds=(100, 101, 102),
                  test_rooms: int = 8, test_size=(25, 21), slack: float = 10.0, first_skill=None,
                  max_states: int | None = None, progress: bool = True, backend: str = "loky",
                  scheduler: str | None = None) -> dict:
    """Abstract a second-level skill over first-level REACH DOOR skills and measure its reuse in unseen houses.

    Parameters
    ----------
    out : path
        The output folder.
    runs, seed, jobs : int
    steps : int
        Primitive steps per learning run.
    train_seeds : sequence of int
        The training houses (``generate_map`` seeds, ``rooms`` rooms of a ``size`` floor).
    rooms : int
    size : (int, int)
    test_seeds : sequence of int
        The unseen houses (``test_rooms`` rooms of a ``test_size`` floor).
    test_rooms : int
    test_size : (int, int)
    slack : float
        How much value a role may give up to be taken in the SMDP policies (reward units;
        one step costs 0.25).
    first_skill : GeneralPolicy, path or None
        The first-level REACH DOOR skill (default: abstracted here, ``FIRST_EXTRA``).
    max_states : int, optional
        Caps the first level's lattice nodes (quick runs).
    progress : bool
    backend, scheduler
        Where the runs go.

    Returns
    -------
    dict
        The content of ``results.json``.

    Examples
    --------
    >>> import tempfile
    >>> from polhom_logic.datasets import load_reach_door_lattice
    >>> with tempfile.TemporaryDirectory() as d:
    ...     r = run_hierarchy(d, runs=1, steps=3000, train_seeds=(0, 1), rooms=4, size=(17, 13), test_seeds=(5,),
    ...                       test_rooms=4, test_size=(17, 13), first_skill=load_reach_door_lattice(), progress=False)
    >>> sorted(c for c in r["worlds"]["house_5"] if not c.startswith("_")), r["second_level"]["verified"]
    (['first', 'primitive', 'second'], True)

    References
    ----------
    Rajendran (2009), Chapter 8 (future work: skills at several levels); Chapter 4,
    Definitions 2–5 (the conditions, here on option transitions).
    """
    jobs, runs, backend, out, timer, bar = begin_houses(out, runs, jobs, backend, train_seeds, test_seeds, slack,
                                                        "skills over skills", progress)
    if first_skill is None:
        first = _first_skill(seed, out, max_states)
    else:
        first = first_skill if isinstance(first_skill, GeneralPolicy) else load_skill(first_skill)
    first_files = write_general(first, out / "first", "reach_door", regions=False)
    timer.mark("first_level")
    bar.set_postfix_str("policies over skills")
    graphs, policies = [], []
    for s in train_seeds:
        w = house(s, rooms, size)
        g = _smdp_graph(w, slack)
        path = out / "policies" / f"{w.grid.name}.json"
        save_policy(g, path)
        graphs.append(g)
        v = value_iteration(w)[0]
        chosen = sum(1 for _, _, d in g.edges(data=True) if d.get("tau", 1) > 1 or "~" in d["action"])
        policies.append({"house": w.grid.name, "states": w.n_states, "doors": len(w.grid.doors), "goal": int(w.task.goal),
                         "roles": [a for a in g.graph["actions"] if "~" in a], "option_edges": chosen,
                         "return_over_optimal": round(_policy_return(g, v, w.start_states), 5), "file": str(path)})
    timer.mark("smdp_policies")
    bar.set_postfix_str("second level")
    res = abstract_policies(graphs, grammar="skills", seed=seed)
    second = res.general
    rep = verify_homomorphism(second, graphs)
    second_files = write_general(second, out / "general", "reach_door_far", regions=False)
    timer.mark("second_level")
    worlds, curves = {}, {}
    for s in test_seeds:
        w = house(s, test_rooms, test_size)
        doors = general_options(first, w, name="reach_door", weight=FIRST_WEIGHT)
        roles = option_roles(w, doors, bindings(w, "door"))
        far = skill_options(second, w, doors, roles, name="reach_door_far", weight=SECOND_WEIGHT)
        conds = {"primitive": [], "first": doors, "second": doors + [far]}
        bar.set_postfix_str(w.grid.name)
        r = run_conditions(w, conds, runs=runs, seed=seed, jobs=jobs, bar=bar, backend=backend, scheduler=scheduler,
                           checkpoint=out / RUNS_FOLDER, settings=_level_settings(steps))
        summary = _summaries(r)
        _versus_first(summary, r["curves"], ("steps_to_90",))
        polled = skill_options(second, w, doors, roles, name="reach_door_far", execution="polled")
        summary["_house"] = {"states": w.n_states, "doors": len(w.grid.doors), "goal": int(w.task.goal),
                             "map": w.grid.text, **_reach(w, far),
                             "polled_reaches_goal": _reach(w, polled)["reaches_goal"]}
        worlds[w.grid.name] = summary
        curves[w.grid.name] = _plot("save_curves_plot", out / f"curves_{w.grid.name}.png",
                                    f"skills over skills: {w.grid.name}", r["curves"])
    bar.close()
    timer.mark("reuse")
    results = {
        "experiment": "hierarchy", "seed": seed, "runs": runs, "steps": steps, "slack": slack,
        "learner": HIERARCHY_LEARNER, "weights": {"primitive": 1.0, "first": FIRST_WEIGHT, "second": SECOND_WEIGHT},
        "training": {"seeds": list(train_seeds), "rooms": rooms, "size": list(size)},
        "test": {"seeds": list(test_seeds), "rooms": test_rooms, "size": list(test_size)},
        "first_level": {"abstract_states": len(first.states), "levels": len(first.levels), "files": first_files},
        "policies": policies,
        "second_level": {"abstract_states": len(second.states), "verified": rep.ok, "violations": rep.counts(),
                         "stopped": second.search["stopped"], "coverage": second.coverage(), "files": second_files,
                         "rules": [{"id": b.id, "action": b.action, "rule": str(second.ruleset.rules[b.id])}
                                   for b in second.states if not b.is_goal]},
        "worlds": worlds, "curve_plots": curves, "seconds": {**timer.parts, "total": timer.total},
    }
    write_results(out, results, _markdown(results))
    return results


def _markdown(r: dict) -> str:
    s2 = r["second_level"]
    lines = ["# Skills over skills: a second-level REACH DOOR skill", "",
             f"seed {r['seed']}, {r['runs']} runs per condition, {r['steps']:,} primitive steps per run, slack {r['slack']}, "
             f"weights {r['weights']}; {r['seconds']['total']:.1f} s.", "",
             f"Second level: {s2['abstract_states']} abstract states from {len(r['policies'])} SMDP policies "
             f"(verifier: {'no violation' if s2['verified'] else s2['violations']}):", ""]
    lines += [f"- {x['id']}: {x['rule']} → {x['action']}" for x in s2["rules"]]
    lines += ["", "| house | condition | steps to 90% (censored mean [95% interval], reached) | vs primitive | "
              "vs first level | final return | optimal |", "|---|---|---|---|---|---|---|"]
    for h, conds in r["worlds"].items():
        for c, s in conds.items():
            if c.startswith("_"):
                continue
            lines.append(f"| {h} | {c} | {_steps_cell(s['steps_to_90'])} | "
                         f"{_ratio_cell((s.get('vs_primitive') or {}).get('steps_to_90'))} | "
                         f"{_ratio_cell((s.get('vs_first') or {}).get('steps_to_90'), 'first')} | "
                         f"{s['final_return']:.2f} | {s['optimal_return']:.2f} |")
    lines += ["", "| house | states | second level available | reaches the goal from there (call and return / polled) |",
              "|---|---|---|---|"]
    for h, conds in r["worlds"].items():
        x = conds["_house"]
        reach = " / ".join("—" if v is None else f"{100 * v:.1f}%" for v in (x["reaches_goal"], x["polled_reaches_goal"]))
        lines.append(f"| {h} | {x['states']} | {100 * x['available']:.1f}% | {reach} |")
    lines += ["", "| training house | states | doors | option edges | return of its policy over the optimum |", "|---|---|---|---|---|"]
    lines += [f"| {p['house']} | {p['states']} | {p['doors']} | {p['option_edges']} | {p['return_over_optimal']:.4f} |"
              for p in r["policies"]]
    return "\n".join(lines) + "\n"
