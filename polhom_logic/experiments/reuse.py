"""E1 and E2 (thesis Chapter 7): learn REACH DOOR policies, abstract REACH DOOR, reuse it in three novel worlds.

The general policy is a generalisation lattice (:func:`polhom_logic.utility.abstract_lattice`):
the general policy of all training policies, then of their maximal subsets, then of each
policy alone, kept by utility; its options act by the most general node whose rule holds.

Each novel world's task (reach its marked goal door) is learned by SMDP Q-learning under
four conditions, with the same learner settings and the same run seeds:

* ``primitive`` — primitive actions only (the thesis' baseline);
* ``general`` — *goal-agnostic*: primitives plus the general policy as one option per
  door of the world, with the exploration weight action-set control gives it; the
  learner finds which helps;
* ``general_bound`` — *task-bound*: the task names its goal ("REACH DOOR X", as in the
  thesis), and only the option for that binding is offered (same weight);
* ``naive`` — primitives plus the untransformed training policies as options (each keyed
  on raw states, ``polhom_logic.reuse.source_options``, in the order of their ids): what
  transfer without abstraction does.

Runs are spread over a pool of processes, the conditions that need no skill starting before
the abstraction (they learn while it works); run ``r`` of every condition uses seed
``seed * 100_000 + r``, so the figures depend neither on ``--jobs`` nor on when a run starts.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._text import counted
from ..domain import GridWorld, ReachDoor, load_map
from ..exceptions import ParameterError
from ..reuse import general_options, save_curves, source_options, summarise_conditions
from .checkpoint import RUNS_FOLDER
from .common import (PolicySpec, Timer, check_backend, check_jobs, check_q_init, check_runs, learned_policies,
                     on_engine, progress_bar, start_learning, write_general, write_results)
from .runs import _ConditionRuns, _finished, _in_one_process, run_conditions
from .tables import _markdown, aggregate
from .warm import reuse_kernels_cached

if TYPE_CHECKING:
    from ..abstraction import GeneralPolicy

__all__ = ["E1_TRAINING", "E1_NOVEL", "CONDITIONS", "LEARNER", "reach_door_specs", "run_reuse", "run_conditions",
           "reuse_skill", "reuse_conditions"]

E1_TRAINING = (("e1_two_rooms", (0,)), ("e1_four_rooms", (0, 1, 2, 3)))
E1_NOVEL = ("e1_novel_two_rooms", "e1_novel_three_rooms", "e1_novel_four_rooms")
#: The learning conditions of E1 and E2, in the order they are reported (E3 and E6 have no task-bound one).
CONDITIONS = ("primitive", "general", "general_bound", "naive")
#: The conditions that need no skill: their runs start before the abstraction and run while it works.
SKILL_FREE = ("primitive", "naive")

# the learner's settings for every condition: chosen for the primitive-only baseline by
# benchmarks/tune_baseline.py (docs/reuse.md has the grid and the figures); among actions of
# equal value the heavier is taken (prefer_weighted: an untried skill before an untried
# primitive), which changes nothing for primitive actions alone (docs/decisions.md)
LEARNER = {"epsilon": 0.1, "q_init": 0.0, "alpha": None, "prefer_weighted": True}


def reach_door_specs(stochastic: bool = False, training=E1_TRAINING) -> list[PolicySpec]:
    """The REACH DOOR policies of E1 (or E2): one per door of each training world.

    Parameters
    ----------
    stochastic : bool
    training : sequence of (world, doors)
        Default :data:`E1_TRAINING`.

    Returns
    -------
    list of PolicySpec

    Examples
    --------
    >>> [s.id for s in reach_door_specs()]
    ['two_rooms_door0', 'four_rooms_door0', 'four_rooms_door1', 'four_rooms_door2', 'four_rooms_door3']
    """
    return [PolicySpec(f"{w.removeprefix('e1_')}_door{g}", w, ReachDoor(goal=g), stochastic)
            for w, goals in training for g in goals]


def _plot(save: str, path, title: str, data) -> str | None:
    """``polhom_logic.plots.<save>(data, path, title=title)``, and the path; None without matplotlib (the optional
    'plot' extra)."""
    try:
        from .. import plots
        getattr(plots, save)(data, path, title=title)
    except ImportError:
        return None
    return str(path)


def _summaries(res, seed: int = 0) -> dict:
    """Per condition its curve summary and, against ``primitive``, the transfer figures
    (:func:`~polhom_logic.reuse.summarise_conditions`), and its mean option calls per run."""
    out = summarise_conditions(res["curves"], "primitive" if "primitive" in res["curves"] else None, seed=seed)
    for c, s in out.items():
        s["option_calls_mean"] = float(np.mean(res["option_calls"][c]))
    return out


@on_engine
def run_reuse(out, *, stochastic: bool = False, runs: int = 30, seed: int = 0, jobs: int = 1, steps: int | None = None,
              source: str = "learned", progress: bool = True, novel=E1_NOVEL, training=E1_TRAINING,
              epsilon: float | None = None, trajectories: int | None = None, max_states: int | None = None,
              backend: str = "loky", scheduler: str | None = None, grammar="door",
              conditions=CONDITIONS, q_init: float = 0.0, option_q_init: float | None = None) -> dict:
    """Run E1 (``stochastic=False``) or E2 into ``out``; returns the content of ``results.json``.

    Parameters
    ----------
    out : path
        The output folder (policies, general policy, curves, results).
    stochastic : bool
        E2's 80/20 dynamics.
    runs, seed, jobs : int
    steps : int, optional
        Primitive steps per run (default 150,000; E2 400,000).
    source : {"learned", "optimal"}
        Base policies by Q-learning or value iteration.
    progress : bool
    novel : sequence of str
        The novel worlds (built-in names or ``.map`` files).
    training : sequence of (world, doors)
    epsilon : float, optional
        The approximation bound (default 0; E2 0.2).
    trajectories : int, optional
        Trajectories per policy for the utility.
    max_states : int, optional
        Caps the lattice's nodes (quick runs).
    backend, scheduler
        Where the runs go (:func:`~polhom_logic.experiments.common.parallel_map`); the
        results do not depend on them.
    grammar : str, Path or Grammar
        The abstraction's feature grammar.
    conditions : sequence of str
        A subset of :data:`CONDITIONS` (ratios need ``"primitive"``).
    q_init : float
        Every condition's initial action value (default 0, :data:`LEARNER`'s; see
        :func:`~polhom_logic.experiments.common.check_q_init`).
    option_q_init : float, optional
        The options' initial value instead (``smdp_q_learning(option_q_init=...)``;
        default ``q_init``). At the floor, ``-25``, options cost no exploration.

    Returns
    -------
    dict

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     r = run_reuse(d, runs=1, steps=2000, source="optimal", max_states=5, trajectories=20, progress=False,
    ...                   novel=("e1_novel_two_rooms",), conditions=("primitive", "general"))
    >>> sorted(c for c in r["worlds"]["e1_novel_two_rooms"] if not c.startswith("_")), r["general_policy"]["verified"]
    (['general', 'primitive'], True)
    """
    name = "E2" if stochastic else "E1"
    jobs, runs, backend = check_jobs(jobs), check_runs(runs), check_backend(backend)
    conditions = tuple(conditions)
    if not conditions or any(c not in CONDITIONS for c in conditions) or len(set(conditions)) != len(conditions):
        raise ParameterError(f"conditions: expected distinct names of {', '.join(CONDITIONS)}, got {list(conditions)}")
    eps = (0.2 if stochastic else 0.0) if epsilon is None else float(epsilon)
    settings = _learner_settings(stochastic, steps, q_init, option_q_init)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    timer = Timer()
    specs = reach_door_specs(stochastic, training)
    bar = progress_bar(len(novel) * len(conditions) * runs, name, progress)
    bar.set_postfix_str(f"learning {counted(len(specs), 'policy')}")
    learning = start_learning(specs, seed=seed, jobs=jobs, source=source, backend=backend, scheduler=scheduler)
    # the abstraction's modules (scikit-learn, sympy: 2 s) are imported while the workers learn
    from ..abstraction import verify_homomorphism
    from ..utility import abstract_lattice, choose_action_set
    graphs, infos = learned_policies(learning, out=out)
    timer.mark("learn")
    # the conditions that need no skill start on the pool now and run while this process abstracts (one
    # core abstracts, the other learns them); a run's result does not depend on when it starts
    tasks = {}
    for wname in novel:
        grid = load_map(wname)
        tasks[wname] = GridWorld(grid, ReachDoor(goal=grid.goal_door), stochastic=stochastic), grid.goal_door
    start = dict(runs=runs, seed=seed, jobs=jobs, settings=settings, bar=bar, backend=backend, scheduler=scheduler,
                 checkpoint=out / RUNS_FOLDER)
    # with an empty numba cache they start after the abstraction instead: each worker would compile the learner's
    # kernels while the warm-up process does (experiments.warm; E1 with an empty cache took 50 s, not 28)
    early = [c for c in conditions if c in SKILL_FREE] if reuse_kernels_cached() else []
    late = [c for c in conditions if c not in early]
    started = {w: [_ConditionRuns(world, reuse_conditions(world, None, goal, early, sources=graphs), **start, submit=False)]
               if early else [] for w, (world, goal) in tasks.items()}
    _in_one_process([run for runs_of_world in started.values() for run in runs_of_world], jobs, backend, scheduler)
    timer.mark("start_runs")
    try:
        bar.set_postfix_str("abstracting REACH DOOR")
        lat = abstract_lattice(graphs, grammar=grammar, epsilon=eps, seed=seed, trajectories=trajectories,
                               max_states=max_states, allow_unconverged=True)
        gp = lat.general
        aset = choose_action_set({"reach_door": gp}, graphs, trajectories=1000, seed=seed)
        weight = aset.weights.get("reach_door")
        for w, (world, goal) in tasks.items():
            skill = gp if weight is not None else None
            started[w].append(_ConditionRuns(world, reuse_conditions(world, skill, goal, late, weight=weight, sources=graphs),
                                             **start))
        # verified and written while the skill's runs learn
        rep = verify_homomorphism(gp, graphs, epsilon=eps, allow_unconverged=True)
        files = write_general(gp, out / "general", "reach_door", policy_files={i["id"]: i["path"] for i in infos})
        timer.mark("abstract")
        worlds, curve_files, aucs = {}, {}, {}
        for wname in tasks:
            label = _label(wname)
            bar.set_postfix_str(label)
            conds, r = _finished(started[wname], conditions)
            title = f"{name}: {label} ({'stochastic' if stochastic else 'deterministic'})"
            worlds[label], curve_files[label] = _world_outputs(out, label, r, conds, title)
            for c, cs in r["curves"].items():
                aucs.setdefault(c, []).extend(k.auc() for k in cs)
    except BaseException:              # failed or interrupted: the runs that have not started do not start
        for runs_of_world in started.values():
            for run in runs_of_world:
                run.pending.cancel()
        raise
    bar.close()
    timer.mark("reuse")
    results = {
        "experiment": name, "seed": seed, "runs": runs, "stochastic": stochastic, "epsilon": eps, "source": source,
        "learner": settings, "policies": infos,
        "general_policy": {"abstract_states": len(gp.states), "coverage": gp.coverage(), "stopped": gp.search["stopped"],
                           "verified": rep.ok, "violations": rep.counts(), "rule_precision": rep.rule_precision,
                           "files": files, "action_set": aset.to_dict(), "lattice": lattice_summary(gp),
                           "lattice_dropped": lat.dropped, "lattice_seconds": round(lat.seconds, 3),
                           "unconverged": gp.search.get("unconverged", [])},
        "worlds": worlds, "curve_plots": curve_files, "aggregate": aggregate(worlds, aucs, seed=seed),
        "profile_plot": _plot("save_performance_profiles", out / "profile_auc.png",
                              f"{name}: performance profiles over the novel worlds", aucs),
        "seconds": {**timer.parts, "total": timer.total},
    }
    write_results(out, results, _markdown(results))
    return results


def _learner_settings(stochastic: bool, steps: int | None, q_init: float = 0.0, option_q_init: float | None = None) -> dict:
    """The learner of every condition: :data:`LEARNER` (its ``q_init`` replaced, and the options' own when given), the
    budget (default 150,000 steps; stochastic 400,000), evaluated on the fine schedule
    (:func:`~polhom_logic.reuse.evaluation_schedule`)."""
    steps = (400_000 if stochastic else 150_000) if steps is None else steps
    return dict(LEARNER, q_init=check_q_init(q_init), steps=steps, eval_at="fine", **_option_start(option_q_init))


def _option_start(option_q_init: float | None) -> dict:
    """``{"option_q_init": value}`` checked, or nothing for None (so a default run's settings and checkpoints are
    unchanged).

    Parameters
    ----------
    option_q_init : float or None

    Returns
    -------
    dict

    Examples
    --------
    >>> _option_start(None), _option_start(-25)
    ({}, {'option_q_init': -25.0})
    """
    return {} if option_q_init is None else {"option_q_init": check_q_init(option_q_init, "option_q_init")}


def _label(world) -> str:
    """A novel world's name for files and tables: its own name, or a map file's stem."""
    text = str(world)
    return Path(text).stem if ("/" in text or "\\" in text or text.endswith(".map")) else text


def lattice_summary(gp: GeneralPolicy) -> list[dict]:
    """One row per lattice node: id, parent, level, policies, abstract states (own and added), utility gain."""
    g = gp.lattice()
    return [{"node": n, "parent": next(iter(g.predecessors(n)), None), "level": d["level"], "policies": d["policies"],
             "abstract_states": d["abstract_states"], "added": d["added"], "gain": d["gain"]} for n, d in g.nodes(data=True)]


def reuse_conditions(world: GridWorld, skill, goal: int, conditions=CONDITIONS, *, weight: float = 2.0,
                     sources=None, name: str = "reach_door", start: str = "any") -> dict:
    """The options of each learning condition in ``world`` (name -> list of options).

    ``skill`` gives ``general`` (one option per door) and ``general_bound`` (the option of
    door ``goal`` only), both with exploration weight ``weight``; ``sources`` (policy
    graphs) give ``naive``, ordered by their ids. A condition whose ingredients are
    missing is left out.

    Parameters
    ----------
    world : GridWorld
    skill : GeneralPolicy or None
    goal : int
        The task's door (for ``general_bound``).
    conditions : sequence of str
        Of :data:`CONDITIONS`.
    weight : float
        The skill's options' exploration weight.
    sources : list of networkx.MultiDiGraph, optional
        The training policies (for ``naive``).
    name : str
        The options' name.
    start : {"any", "top"}
        Where the skill's options may start (:func:`~polhom_logic.reuse.general_options`).

    Returns
    -------
    dict

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> w = GridWorld("e1_novel_three_rooms", ReachDoor(goal=1))
    >>> conds = reuse_conditions(w, load_reach_door_skill(), 1, ("primitive", "general", "general_bound"))
    >>> {c: [o.name for o in opts] for c, opts in conds.items()}
    {'primitive': [], 'general': ['reach_door[0]', 'reach_door[1]', 'reach_door[2]'], 'general_bound': ['reach_door[1]']}
    """
    conds = {}
    for c in conditions:
        if c == "primitive":
            conds[c] = []
        elif c in ("general", "general_bound") and skill is not None:
            opts = general_options(skill, world, name=name, weight=weight, start=start)
            conds[c] = opts if c == "general" else [o for o in opts if o.name == f"{name}[{goal}]"]
        elif c == "naive" and sources is not None:
            ordered = sorted(sources, key=lambda g: str(g.graph.get("policy_id") or ""))
            conds[c] = source_options(ordered, world)
    return conds


def _world_outputs(out: Path, label: str, r: dict, conds: dict, title: str):
    summary = _summaries(r)
    summary["_options"] = {c: [{"name": o.name, "available_states": int(o.available.sum())} for o in opts]
                           for c, opts in conds.items() if opts}
    plot = _plot("save_curves_plot", out / f"curves_{label}.png", title, r["curves"])
    save_curves(out / f"curves_{label}.npz", r["curves"])
    return summary, plot


@on_engine
def reuse_skill(skill, world_map, out, *, goal: int | None = None, stochastic: bool = False, runs: int = 30,
                seed: int = 0, jobs: int = 1, steps: int | None = None, weight: float = 2.0,
                conditions=("primitive", "general", "general_bound"), progress: bool = True,
                backend: str = "loky", scheduler: str | None = None, q_init: float = 0.0, goals=None,
                option_q_init: float | None = None, start: str = "any") -> dict:
    """How much faster a stored skill learns a task of the user's own: a door of a map, or the task of a policy
    file of any MDP; writes ``out``.

    Parameters
    ----------
    skill : GeneralPolicy or path
        A skill (a general policy, with or without a lattice) or its file.
    world_map : str or path
        A built-in map name or a ``.map`` file; or a policy file (``.json``) of any MDP,
        whose embedded model and goal binding are the task.
    out : path
        Where ``results.json``, ``results.md``, ``results.csv`` and the curves go.
    goal : int, optional
        The door to reach (default: the map's marked goal door, else door 0).
    stochastic : bool
        The 80/20 dynamics.
    runs, seed, jobs, steps, backend, scheduler, q_init, option_q_init
        As for :func:`run_reuse`.
    weight : float
        The options' exploration weight (primitives have 1). Action-set control gives a
        lone skill that pays the boost weight, 2.
    conditions : sequence of str
        Of ``primitive``, ``general`` (an option per door, or per binding of ``goals``),
        ``general_bound`` (the goal's option only).
    goals : list of dict, optional
        With a policy file: the goal bindings of ``general``'s options (default: the task's own).
    start : {"any", "top"}
        Where the options may start: wherever the skill decides, or (a lattice's) only where its
        top node does, going on by every node (:func:`~polhom_logic.reuse.general_options`).
    progress : bool
        A progress bar on stderr.

    Returns
    -------
    dict
        The content of ``results.json``.

    Examples
    --------
    >>> import tempfile
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> with tempfile.TemporaryDirectory() as d:
    ...     r = reuse_skill(load_reach_door_skill(), "e1_novel_two_rooms", d, runs=2, steps=4000, progress=False)
    >>> sorted(r["worlds"]["e1_novel_two_rooms"])[:3]
    ['_options', 'general', 'general_bound']
    """
    jobs, runs, backend = check_jobs(jobs), check_runs(runs), check_backend(backend)
    bad = [c for c in conditions if c not in ("primitive", "general", "general_bound")]
    if bad or not conditions:
        raise ParameterError(f"conditions: expected some of primitive, general, general_bound, got {list(conditions)}")
    from ..abstraction import GeneralPolicy, load_skill
    gp = skill if isinstance(skill, GeneralPolicy) else load_skill(skill)
    if str(world_map).endswith(".json"):
        return _reuse_on_policy(gp, world_map, out, goal=goal, goals=goals, stochastic=stochastic, runs=runs, seed=seed,
                                jobs=jobs, steps=steps, weight=weight, conditions=conditions, progress=progress,
                                backend=backend, scheduler=scheduler, q_init=q_init, option_q_init=option_q_init,
                                start=start)
    if goals is not None:
        raise ParameterError(f"goals: only with a policy file (any MDP); a map's options are one per door ({world_map})")
    grid = load_map(world_map)
    if not grid.doors:
        raise ParameterError(f"{world_map}: the map has no door to reach")
    if goal is None:
        goal = grid.goal_door if grid.goal_door is not None else 0
    if isinstance(goal, bool) or not isinstance(goal, (int, np.integer)) or not 0 <= goal < len(grid.doors):
        raise ParameterError(f"goal: expected a door of {world_map} (0..{len(grid.doors) - 1}), got {goal!r}")
    world = GridWorld(grid, ReachDoor(goal=int(goal)), stochastic=stochastic)
    settings = _learner_settings(stochastic, steps, q_init, option_q_init)
    timer = Timer()
    # the options first: general_options refuses a bad start before anything is written
    conds = reuse_conditions(world, gp, int(goal), conditions, weight=weight, name=gp.name or "skill", start=start)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    label = _label(world_map)
    bar = progress_bar(len(conds) * runs, f"reuse {label}", progress)
    r = run_conditions(world, conds, runs=runs, seed=seed, jobs=jobs, settings=settings, bar=bar,
                       backend=backend, scheduler=scheduler, checkpoint=out / RUNS_FOLDER)
    bar.close()
    summary, plot = _world_outputs(out, label, r, conds, f"{gp.name or 'skill'} in {label}, door {goal} "
                                   f"({'stochastic' if stochastic else 'deterministic'})")
    timer.mark("reuse")
    results = {"experiment": "reuse", "seed": seed, "runs": runs, "stochastic": stochastic, "goal": int(goal),
               "map": str(world_map), "skill": gp.name, "learner": settings, "weight": weight, "start": start,
               "general_policy": {"abstract_states": len(gp.decision_states), "lattice": lattice_summary(gp)},
               "worlds": {label: summary}, "curve_plots": {label: plot}, "seconds": {**timer.parts, "total": timer.total}}
    write_results(out, results, _markdown(results))
    return results


def _reuse_on_policy(gp, policy_file, out, *, goal, goals, stochastic, runs, seed, jobs, steps, weight, conditions,
                     progress, backend, scheduler, q_init, option_q_init=None, start="any") -> dict:
    """:func:`reuse_skill` on the MDP and goal a policy file embeds (any MDP)."""
    from ..policy import load_policy, world_of
    if goal is not None or stochastic:
        raise ParameterError(f"{policy_file}: a policy file brings its own goal and dynamics; drop "
                             f"{'goal' if goal is not None else 'stochastic'}")
    world = world_of(load_policy(policy_file))
    task_goal = dict(getattr(world, "goal", {}) or {})
    if not task_goal:
        raise ParameterError(f"{policy_file}: the policy's task has no goal binding to reach")
    offered = [task_goal] + [g for g in (goals or []) if g != task_goal]
    name = gp.name or "skill"
    opts = general_options(gp, world, goals=offered, name=name, weight=weight, start=start)
    conds = {c: ([] if c == "primitive" else opts if c == "general" else opts[:1]) for c in conditions}
    settings = _learner_settings(world.stochastic, steps, q_init, option_q_init)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    timer = Timer()
    label = Path(str(policy_file)).stem
    bar = progress_bar(len(conds) * runs, f"reuse {label}", progress)
    r = run_conditions(world, conds, runs=runs, seed=seed, jobs=jobs, settings=settings, bar=bar,
                       backend=backend, scheduler=scheduler, checkpoint=out / RUNS_FOLDER)
    bar.close()
    summary, plot = _world_outputs(out, label, r, conds, f"{name} in {label}, goal {task_goal}")
    timer.mark("reuse")
    results = {"experiment": "reuse", "seed": seed, "runs": runs, "stochastic": world.stochastic, "goal": task_goal,
               "map": str(policy_file), "skill": gp.name, "learner": settings, "weight": weight, "start": start,
               "general_policy": {"abstract_states": len(gp.decision_states), "lattice": lattice_summary(gp)},
               "worlds": {label: summary}, "curve_plots": {label: plot}, "seconds": {**timer.parts, "total": timer.total}}
    write_results(out, results, _markdown(results))
    return results
