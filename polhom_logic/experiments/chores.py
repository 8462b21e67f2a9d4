"""Skills over skills for CLEAN ROOMS: a second-level cleaning skill over door, stairway, PICK and DROP skills.

The thesis' future work (Chapter 8) asks for skills at several levels. The REACH DOOR
hierarchy (:mod:`polhom_logic.experiments.hierarchy`) stays on one floor and one kind of
skill; this experiment builds a cleaning skill over four kinds of first-level skill and
reuses it in unseen houses of more floors than it was trained in:

1. **First level** (abstracted here, seeded; or given). REACH DOOR: the hierarchy
   experiment's lattice (E1's five policies and four generated worlds'). REACH TILE: the
   lattice of eight policies in generated worlds with goal tiles, run to a stairway's
   cell and followed by UP/DOWN (:func:`~polhom_logic.reuse.chores.climb_options`: the
   stair-climbing skill). PICK OBJECT and DROP OBJECT: lattices of ten policies each in
   generated ``chores`` worlds (the ``fetch`` grammar: the door grammar plus what the agent
   holds). Every option is room-local (available on its binding's floor, in its rooms)
   and offered only where its job is at hand.
2. **Policies over skills.** In each training house (two floors of four rooms) the CLEAN ROOMS task's SMDP
   policy graph over the house's own optimal first-level options
   (:func:`~polhom_logic.reuse.chores.own_chore_options`), named by subgoal roles
   (:func:`~polhom_logic.reuse.chores.chore_policy_graph`: ``way~0`` the door or stairway
   towards the subgoal, ``pick_object~0``, ``drop_object~0``).
3. **Second level.** The lattice (:func:`~polhom_logic.utility.abstract_lattice`) with the
   ``chores`` grammar, checked by the verifier on the SMDP policy graphs.
4. **Reuse** in unseen houses of three floors (three rooms a floor). Three learners, the same settings: primitive
   actions only; plus every first-level option (goal-agnostic, weight 2); plus the
   cleaning skill as one option (call and return over the first-level options, weight 3).
   Steps to 90% of the optimal return, ``runs`` runs each.

``polhom chores --out DIR`` runs it.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from ..abstraction import GeneralPolicy, load_skill, verify_homomorphism
from ..domain import CleanRooms, DropObject, GridWorld, PickObject, ReachTile
from ..domain.grid.generate import generate_family, generate_map
from ..exceptions import ParameterError
from ..learning import value_iteration
from ..policy import policy_graph, save_policy
from ..reuse import general_options, run_option

from ..reuse.chores import (chore_bindings, chore_policy_graph, chore_skill_option, climb_options, offer_where_at_hand,
                            own_chore_options)
from ..utility import abstract_lattice
from .common import on_engine, write_general, write_results
from .hierarchy import (FIRST_WEIGHT, HIERARCHY_LEARNER, SECOND_WEIGHT, _first_skill, _policy_return, begin_houses,
                        _level_settings, _versus_first)
from .checkpoint import RUNS_FOLDER
from .reuse import _world_outputs, run_conditions
from .tables import _ratio_cell, _steps_cell

__all__ = ["run_chores", "chores_house", "first_level_skills", "first_level_options", "FIRST_SKILLS"]

#: The first-level skills: name, the kind of binding, the grammar they are abstracted with.
FIRST_SKILLS = (("reach_door", "door", "door"), ("climb", "stair", "door"), ("pick_object", "object", "fetch"),
                ("drop_object", "trash", "fetch"))
#: Generated worlds of the REACH TILE policies (``generate_map`` seeds; two tiles each) and of PICK and DROP (``chores`` seeds).
TILE_SEEDS, OBJECT_SEEDS = (0, 1, 2, 3), tuple(range(10))


def chores_house(seed: int, floors: int, *, rooms: int = 3, size: tuple = (13, 11), objects: int = 2) -> GridWorld:
    """A generated house with the CLEAN ROOMS task: ``rooms`` rooms on each of ``floors`` floors, ``objects`` objects, one trash can.

    Parameters
    ----------
    seed, floors : int
    rooms : int
    size : (int, int)
    objects : int

    Returns
    -------
    GridWorld

    Examples
    --------
    >>> w = chores_house(100, 3)
    >>> w.grid.name, w.grid.n_floors, len(w.grid.objects), w.n_states
    ('house_100', 3, 2, 7147)
    """
    m = generate_map(seed=seed, rooms=rooms, size=size, floors=floors, objects=objects, trash=1, name=f"house_{seed}")
    return GridWorld(m, CleanRooms())


def _vi_graph(w: GridWorld, pid: str, out: Path):
    g = policy_graph(w, value_iteration(w).q)
    g.graph.update(policy_id=pid, converged=True, value_gap=0.0)
    save_policy(g, out / f"{pid}.json")
    return g


def first_level_skills(seed: int, out, *, max_states: int | None = None, door_skill=None, tile_seeds=TILE_SEEDS,
                       object_seeds=OBJECT_SEEDS) -> dict:
    """The four first-level skills of :data:`FIRST_SKILLS`, each a lattice of optimal policies (value iteration).

    Parameters
    ----------
    seed : int
    out : path
        Where the policies go (``first/policies/``).
    max_states : int, optional
        Caps each lattice's nodes (quick runs).
    door_skill : GeneralPolicy, optional
        The REACH DOOR skill (default: the lattice of :mod:`~polhom_logic.experiments.hierarchy`).
    tile_seeds, object_seeds : sequence of int
        The generated worlds of the REACH TILE policies (two tiles each) and of the PICK
        and DROP policies (``chores`` family).

    Returns
    -------
    dict
        Skill name -> GeneralPolicy.

    Examples
    --------
    >>> import tempfile
    >>> from polhom_logic.datasets import load_reach_door_lattice
    >>> with tempfile.TemporaryDirectory() as d:
    ...     sk = first_level_skills(0, d, max_states=4, door_skill=load_reach_door_lattice(), tile_seeds=(0,),
    ...                             object_seeds=(0, 1))
    >>> sorted(sk), sk["drop_object"].grammar
    (['climb', 'drop_object', 'pick_object', 'reach_door'], 'fetch')
    """
    out = Path(out)
    pol = out / "first" / "policies"
    tiles = [_vi_graph(GridWorld(generate_map(seed=s, rooms=3, size=(15, 13), tiles=2, name=f"tiles_{s}"), ReachTile(tile=k)),
                       f"tiles_{s}_tile{k}", pol) for s in tile_seeds for k in range(2)]
    worlds = [generate_family("chores", s) for s in object_seeds]
    picks = [_vi_graph(GridWorld(m, PickObject(obj=0)), f"{m.name}_pick", pol) for m in worlds]
    drops = [_vi_graph(GridWorld(m, DropObject(obj=0)), f"{m.name}_drop", pol) for m in worlds]

    def lattice(graphs, grammar):
        return abstract_lattice(graphs, grammar=grammar, seed=seed, max_states=max_states).general

    door = _first_skill(seed, out, max_states) if door_skill is None else door_skill
    return {"reach_door": door, "climb": lattice(tiles, "door"),
            "pick_object": lattice(picks, "fetch"), "drop_object": lattice(drops, "fetch")}


def first_level_options(skills: dict, world: GridWorld, *, weight: float = FIRST_WEIGHT) -> tuple[list, list]:
    """Every first-level option of ``skills`` in ``world``, in :func:`~polhom_logic.reuse.chores.chore_bindings` order.

    Each is room-local (``general_options(..., local=True)``) and offered only where its
    job is at hand (:func:`~polhom_logic.reuse.chores.job_at_hand`).

    Parameters
    ----------
    skills : dict
        Skill name -> GeneralPolicy, the names of :data:`FIRST_SKILLS` (``climb`` only
        where the world has stairways).
    world : GridWorld
        A world with a CLEAN ROOMS task.
    weight : float

    Returns
    -------
    options : list of Option
    goals : list of dict
        Their bindings.

    Examples
    --------
    >>> from polhom_logic.datasets import load_chores_skills
    >>> w = chores_house(3, 2, rooms=2, size=(11, 9), objects=1)
    >>> opts, goals = first_level_options(load_chores_skills(), w)
    >>> [o.name for o in opts][-4:], [b["kind"] for b in goals][-4:]
    (['climb[0]', 'climb[1]', 'pick_object[0]', 'drop_object[0]'], ['stair', 'stair', 'object', 'trash'])
    """
    binds = chore_bindings(world)
    needed = [n for n, _, _ in FIRST_SKILLS if any(m == n for m, _ in binds)]
    missing = [n for n in needed if n not in skills]
    if missing:
        raise ParameterError(f"first_skills: {world.grid.name} needs the skills {needed}, missing {missing}")
    opts = []
    for name, kind, _ in FIRST_SKILLS:
        if name not in needed:
            continue
        if kind == "stair":
            opts += climb_options(skills[name], world, name=name, weight=weight)
        else:
            goals = [b for n, b in binds if n == name]
            opts += offer_where_at_hand(general_options(skills[name], world, name=name, goals=goals, weight=weight, local=True),
                                        world, goals)
    return opts, [b for _, b in binds]


def call_ends(w: GridWorld, opt, limit: int = 400) -> dict:
    """Where the cleaning skill is available, and how its calls from (up to ``limit`` evenly spaced) such states end.

    A call ends with the house clean, where no rule holds (or its role names no option
    there: ``no_rule``), or where a decision comes round again because the first-level
    skill it called came back short (counted by that skill: ``short``).
    """
    starts = np.flatnonzero(opt.available)
    sample = starts[:: max(1, len(starts) // limit)]
    clean, no_rule, short = 0, 0, {}
    for s in sample:
        e = run_option(w, opt, int(s), 0.99)[0]
        if w.goal_mask[e]:
            clean += 1
        elif opt.choose[e] == -1:
            no_rule += 1
        else:
            name = opt.first[opt.choose[e]].name.split("[")[0] if opt.choose[e] >= 0 else "primitive"
            short[name] = short.get(name, 0) + 1
    n = max(1, len(sample))
    return {"available": float(opt.available.mean()), "available_at_starts": float(opt.available[w.start_states].mean()),
            "tried": int(len(sample)), "cleans": clean / n if len(sample) else None, "no_rule": no_rule / n,
            "short": {k: v / n for k, v in sorted(short.items())}}


@on_engine
def run_chores(out, *, runs: int = 30, seed: int = 0, jobs: int = 1, steps: int = 4_000_000,
               train_seeds=tuple(range(10)), train_floors: int = 2, train_rooms: int = 4, train_size=(15, 13),
               test_seeds=(100, 101, 102), test_floors: int = 3, rooms: int = 3, size=(13, 11), objects: int = 2,
               slack: float = 10.0, first_skills=None,
               max_states: int | None = None, progress: bool = True, backend: str = "loky",
               scheduler: str | None = None) -> dict:
    """Abstract a second-level CLEAN ROOMS skill over first-level skills and measure its reuse in unseen houses of more floors.

    Parameters
    ----------
    out : path
        The output folder.
    runs, seed, jobs : int
    steps : int
        Primitive steps per learning run.
    train_seeds : sequence of int
        The training houses (:func:`chores_house` seeds: ``train_floors`` floors of
        ``train_rooms`` rooms on ``train_size``).
    train_floors, train_rooms : int
    train_size : (int, int)
    test_seeds : sequence of int
        The unseen houses (``test_floors`` floors of ``rooms`` rooms on ``size``).
    test_floors : int
    rooms : int
        Rooms per floor of the unseen houses.
    size : (int, int)
        Each of their floors' width and height.
    objects : int
        Objects per house (all to be cleaned).
    slack : float
        How much value a role may give up to be taken in the SMDP policies (reward units).
    first_skills : dict, optional
        Skill name -> GeneralPolicy or skill file path, the names of :data:`FIRST_SKILLS`
        (default: abstracted here, :func:`first_level_skills`).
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
    >>> from polhom_logic.datasets import load_chores_skills
    >>> with tempfile.TemporaryDirectory() as d:
    ...     r = run_chores(d, runs=1, steps=2000, train_seeds=(0, 1), train_rooms=2, train_size=(11, 9), test_seeds=(5,),
    ...                    test_floors=2, rooms=2, size=(11, 9), objects=1, first_skills=load_chores_skills(),
    ...                    progress=False)
    >>> sorted(c for c in r["worlds"]["house_5"] if not c.startswith("_")), r["second_level"]["verified"]
    (['first', 'primitive', 'second'], True)

    References
    ----------
    Rajendran (2009), Chapter 8 (future work: skills at several levels); Section 7.3 (CLEAN
    ROOMS); Chapter 4, Definitions 2–5 (the conditions, here on option transitions).
    """
    jobs, runs, backend, out, timer, bar = begin_houses(out, runs, jobs, backend, train_seeds, test_seeds, slack,
                                                        "CLEAN ROOMS over skills", progress)
    if first_skills is None:
        first = first_level_skills(seed, out, max_states=max_states)
    else:
        first = {n: (g if isinstance(g, GeneralPolicy) else load_skill(g)) for n, g in dict(first_skills).items()}
    first_files = {n: write_general(g, out / "first", n, regions=False)["skill"] for n, g in first.items()}
    timer.mark("first_level")
    bar.set_postfix_str("policies over skills")
    graphs, policies = [], []
    for s in train_seeds:
        w = chores_house(s, train_floors, rooms=train_rooms, size=train_size, objects=objects)
        opts, goals = own_chore_options(w)
        g = chore_policy_graph(w, opts, goals, slack=slack)
        g.graph.update(policy_id=w.grid.name, converged=True, value_gap=0.0)
        path = out / "policies" / f"{w.grid.name}.json"
        save_policy(g, path)
        graphs.append(g)
        v = value_iteration(w)[0]
        used = dict(Counter(d["action"] for *_, d in g.edges(data=True)))
        policies.append({"house": w.grid.name, "states": w.n_states, "floors": w.grid.n_floors, "actions": used,
                         "return_over_optimal": round(_policy_return(g, v, w.start_states), 5), "file": str(path)})
    timer.mark("smdp_policies")
    bar.set_postfix_str("second level")
    second = abstract_lattice(graphs, grammar="chores", seed=seed).general
    rep = verify_homomorphism(second, graphs)
    second_files = write_general(second, out / "general", "clean_rooms", regions=False)
    timer.mark("second_level")
    worlds = {}
    curves = {}
    for s in test_seeds:
        w = chores_house(s, test_floors, rooms=rooms, size=size, objects=objects)
        opts, goals = first_level_options(first, w)
        clean = chore_skill_option(second, w, opts, goals, name="clean_rooms", weight=SECOND_WEIGHT)
        conds = {"primitive": [], "first": opts, "second": opts + [clean]}
        bar.set_postfix_str(w.grid.name)
        r = run_conditions(w, conds, runs=runs, seed=seed, jobs=jobs, bar=bar, backend=backend, scheduler=scheduler,
                           checkpoint=out / RUNS_FOLDER, settings=_level_settings(steps))
        summary, curves[w.grid.name] = _world_outputs(out, w.grid.name, r, conds, f"CLEAN ROOMS over skills: {w.grid.name}")
        _versus_first(summary, r["curves"], ("steps_to_90", "steps_to_50"))
        summary["_house"] = {"states": w.n_states, "floors": w.grid.n_floors, "map": w.grid.text, **call_ends(w, clean)}
        worlds[w.grid.name] = summary
    bar.close()
    timer.mark("reuse")
    results = {
        "experiment": "chores", "seed": seed, "runs": runs, "steps": steps, "slack": slack,
        "learner": HIERARCHY_LEARNER, "weights": {"primitive": 1.0, "first": FIRST_WEIGHT, "second": SECOND_WEIGHT},
        "training": {"seeds": list(train_seeds), "floors": train_floors, "rooms": train_rooms, "size": list(train_size),
                     "objects": objects},
        "test": {"seeds": list(test_seeds), "floors": test_floors, "rooms": rooms, "size": list(size), "objects": objects},
        "first_level": {n: {"abstract_states": len(g.states), "levels": len(g.levels), "file": first_files[n]}
                        for n, g in first.items()},
        "policies": policies,
        "second_level": {"abstract_states": len(second.decision_states), "levels": len(second.levels), "verified": rep.ok,
                         "violations": rep.counts(), "coverage": second.coverage(), "files": second_files,
                         "rules": [{"id": b.id, "action": b.action, "rule": str(second.ruleset.rules[b.id])}
                                   for b in second.decision_states]},
        "worlds": worlds, "curve_plots": curves, "seconds": {**timer.parts, "total": timer.total},
    }
    write_results(out, results, _markdown(results))
    return results


def _markdown(r: dict) -> str:
    s2 = r["second_level"]
    lines = ["# Skills over skills: a second-level CLEAN ROOMS skill", "",
             f"seed {r['seed']}, {r['runs']} runs per condition, {r['steps']:,} primitive steps per run, slack {r['slack']}, "
             f"weights {r['weights']}; {r['seconds']['total']:.1f} s.", "",
             f"Trained in {len(r['policies'])} houses of {r['training']['floors']} floors ({r['training']['rooms']} rooms a "
             f"floor), reused in houses of {r['test']['floors']} floors ({r['test']['rooms']} rooms a floor); "
             f"{r['test']['objects']} objects in each.", "",
             f"Second level: {s2['abstract_states']} abstract states in {s2['levels']} lattice nodes "
             f"(verifier: {'no violation' if s2['verified'] else s2['violations']}):", ""]
    lines += [f"- {x['id']}: {x['rule']} → {x['action']}" for x in s2["rules"]]
    lines += ["", "| house | condition | steps to 90% (censored mean [95% interval], reached) | vs primitive | "
              "vs first level | steps to 50% | vs first level | AUC | final return | optimal |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for h, conds in r["worlds"].items():
        for c, s in conds.items():
            if c.startswith("_"):
                continue
            vp, vf = s.get("vs_primitive") or {}, s.get("vs_first") or {}
            lines.append(f"| {h} | {c} | {_steps_cell(s['steps_to_90'])} | {_ratio_cell(vp.get('steps_to_90'))} | "
                         f"{_ratio_cell(vf.get('steps_to_90'), 'first')} | {_steps_cell(s['steps_to_50'])} | "
                         f"{_ratio_cell(vf.get('steps_to_50'), 'first')} | "
                         f"{s['auc']:.3f} | {s['final_return']:.2f} | {s['optimal_return']:.2f} |")
    lines += ["", "| house | states | cleaning skill available (at start states) | its calls: clean the house | "
              "end where no rule holds | end where a called skill came back short |", "|---|---|---|---|---|---|"]
    for h, conds in r["worlds"].items():
        x = conds["_house"]
        cleans = "—" if x["cleans"] is None else f"{100 * x['cleans']:.1f}% of {x['tried']}"
        short = ", ".join(f"{k} {100 * v:.1f}%" for k, v in x["short"].items()) or "—"
        lines.append(f"| {h} | {x['states']} | {100 * x['available']:.1f}% ({100 * x['available_at_starts']:.1f}%) | {cleans} | "
                     f"{100 * x['no_rule']:.1f}% | {short} |")
    lines += ["", "| training house | states | floors | return of its policy over the optimum |", "|---|---|---|---|"]
    lines += [f"| {p['house']} | {p['states']} | {p['floors']} | {p['return_over_optimal']:.4f} |" for p in r["policies"]]
    return "\n".join(lines) + "\n"
