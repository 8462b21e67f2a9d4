"""``polhom run``, ``reuse``, ``lifelong``, ``hierarchy`` and ``chores``: the experiments.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..exceptions import ParameterError, TaskError

def _cmd_lifelong(args) -> int:
    from ..experiments.lifelong import load_curriculum, run_lifelong, shipped_curriculum

    c = shipped_curriculum(args.curriculum) if not args.curriculum.endswith(".toml") else load_curriculum(args.curriculum)
    r = run_lifelong(c, args.store, args.out, world_shift=args.world_shift, progress=not args.json)
    if args.json:
        print(json.dumps({k: v for k, v in r.items() if k != "tasks"}, indent=1))
        return 0
    print(f"{r['tasks_done']} tasks: cumulative steps to 90% {r['cumulative_steps_to_90']:,} with memory, "
          f"{r['cumulative_steps_to_90_no_memory']:,} without (ratio {r['ratio']:.3f}); store {r['store']}; "
          f"{args.out}/results.json and results.md")
    return 0


def _cmd_hierarchy(args) -> int:
    from ..experiments.hierarchy import run_hierarchy

    r = run_hierarchy(args.out, runs=args.runs, seed=args.seed, jobs=args.jobs, steps=args.steps, slack=args.slack,
                      first_skill=args.first_skill, progress=not args.no_progress)
    if args.json:
        print(json.dumps({k: r[k] for k in ("second_level", "worlds", "seconds")}, indent=1, default=str))
        return 0
    sys.stdout.write((Path(args.out) / "results.md").read_text())
    return 0


def _cmd_chores(args) -> int:
    from ..experiments.chores import FIRST_SKILLS, run_chores

    first = None
    if args.first_skills:
        first = {n: str(Path(args.first_skills) / f"{n}.json") for n, _, _ in FIRST_SKILLS}
        missing = [f for f in first.values() if not Path(f).is_file()]
        if missing:
            raise ParameterError(f"--first-skills: expected {', '.join(Path(f).name for f in first.values())} "
                                 f"in {args.first_skills}, missing {Path(missing[0]).name}")
    r = run_chores(args.out, runs=args.runs, seed=args.seed, jobs=args.jobs, steps=args.steps, slack=args.slack,
                   first_skills=first, progress=not args.no_progress)
    if args.json:
        print(json.dumps({k: r[k] for k in ("second_level", "worlds", "seconds")}, indent=1, default=str))
        return 0
    sys.stdout.write((Path(args.out) / "results.md").read_text())
    return 0


def _cmd_reuse(args) -> int:
    from ..experiments.reuse import reuse_skill

    from ..domain.mdp import parse_binding
    conds = tuple(args.conditions.split(",")) if args.conditions else ("primitive", "general", "general_bound")
    goals = [parse_binding(t, "--goals") for t in args.goals.split(";")] if args.goals else None
    skill = args.skill
    if args.store is not None:
        from ..memory import SkillStore
        skill = SkillStore(args.store).load(args.skill)         # an unknown name is refused naming the store's skills
    r = reuse_skill(skill, args.map, args.out, goal=args.goal, stochastic=args.stochastic, runs=args.runs,
                    seed=args.seed, jobs=args.jobs, steps=args.steps, conditions=conds, progress=not args.no_progress,
                    q_init=args.q_init, goals=goals, option_q_init=args.option_q_init, start=args.start)
    if args.json:
        print(json.dumps(r["worlds"], indent=1, default=str))
        return 0
    sys.stdout.write((Path(args.out) / "results.md").read_text())
    return 0


def _cmd_run(args) -> int:
    from .._parallel import check_jobs, start_pool

    check = check_jobs(args.jobs)
    if args.backend == "loky":        # the pool's processes start while this one imports the experiment
        start_pool(check, "polhom_logic.experiments.tasks")
    where = dict(jobs=check, backend=args.backend, scheduler=args.scheduler, progress=not args.no_progress)
    given = {k: getattr(args, k) for k in ("runs", "seed", "steps", "source", "q_init", "option_q_init", "learner",
                                           "option_start") if getattr(args, k) is not None}
    settings: dict = {}
    if args.config is not None:
        from ..experiments.config import load_config
        name, settings = load_config(args.config)
        if args.experiment is not None and args.experiment != name:
            raise TaskError(f"--config: {args.config} describes {name}, not {args.experiment}")
        args.experiment = name
    elif args.experiment is None:
        raise TaskError("run: expected an experiment (E1-E6) or --config FILE")
    settings.update(given)                      # flags given on the command line win over the file
    if args.experiment in ("E4", "E5"):
        for k in ("q_init", "option_q_init"):
            if k in given:
                flag = "--" + k.replace("_", "-")
                raise TaskError(f"{flag}: {args.experiment} learns no new task (it is for E1-E3 and E6)")
        settings.pop("runs", None), settings.pop("steps", None)
    if "learner" in given and args.experiment not in ("E3", "E6"):
        raise TaskError(f"--learner: {args.experiment} has one learner (the two regimes are E3's and E6's)")
    if "option_start" in given and args.experiment not in ("E3", "E6"):
        raise TaskError(f"--option-start: {args.experiment}'s skill is not chosen this way (the choice is E3's and E6's; "
                        f"E1 and E2 reuse the whole lattice)")
    if args.experiment in ("E1", "E2", "E3", "E6"):
        from ..experiments.warm import warm_reuse_kernels
        warm_reuse_kernels()          # compiles the SMDP kernels into numba's cache while this process abstracts
        if args.experiment in ("E1", "E2"):
            from ..experiments.reuse import run_reuse
            r = run_reuse(args.out, stochastic=args.experiment == "E2", **settings, **where)
        else:
            from ..experiments.clean import run_clean
            r = run_clean(args.out, experiment=args.experiment, **settings, **where)
        if args.json:
            print(json.dumps({k: r[k] for k in ("experiment", "runs", "worlds", "seconds")}, indent=1))
            return 0
        print(f"{r['experiment']}: {args.out}/results.json, results.md and curves_*.png in {r['seconds']['total']:.1f} s")
        print((Path(args.out) / "results.md").read_text().split("\n\n", 3)[-1].rstrip())
        return 0
    if args.experiment in ("E4", "E5"):
        from ..experiments.task_types import run_task_types
        r = run_task_types(args.out, stochastic=args.experiment == "E5", **settings, **where)
        if args.json:
            print(json.dumps({k: r[k] for k in ("experiment", "utility_single", "utility_split", "chosen", "task_types",
                                                "task_types_match", "split_beats_single", "seconds")}, indent=1))
            return 0
        print(f"{r['experiment']}: {args.out}/results.json in {r['seconds']['total']:.1f} s")
        for c in r["candidates"]:
            print(f"  U({{{', '.join(c['set'])}}}) = {c['utility']:.4f} ± {c['stderr']:.4f}")
        for name, t in zip(r["chosen"], r["task_types"]):
            print(f"  task type {name}: {', '.join(t)}")
        print(f"  task types are Task 1 / Task 2: {r['task_types_match']}; split beats GP1: {r['split_beats_single']}")
        return 0


def _cmd_report(args) -> int:
    from ..report import write_report
    path = write_report(args.folder, args.out)
    print(f"report: {path}")
    return 0


def _cmd_plot(args) -> int:
    from .._text import steps_text
    from ..reuse import curve_summary, load_curves

    sets = [(Path(f).stem, load_curves(f)) for f in args.curves]
    optima = {f: round(next(iter(c.values()))[0].optimal, 9) for f, c in sets}
    if len(set(optima.values())) > 1:
        raise TaskError("curves: the files are of different tasks (optimal returns "
                        + ", ".join(f"{f} {v:g}" for f, v in optima.items()) + "); plot each on its own")
    merged = {}
    for stem, curves in sets:
        for cond, runs in curves.items():
            merged[f"{stem}: {cond}" if len(sets) > 1 else cond] = runs
    rows = []
    for label, runs in merged.items():
        s = curve_summary(runs)
        rows.append({"curves": label, "runs": len(runs), "steps_to_90": s.steps_to_90.censored_mean,
                     "reached_90": s.steps_to_90.reached, "steps_to_99": s.steps_to_99.censored_mean,
                     "reached_99": s.steps_to_99.reached, "auc": s.auc, "final_return": s.final_return,
                     "optimal": s.optimal_return})
    if args.out:
        from ..plots import save_curves_plot
        save_curves_plot(merged, args.out, title=args.title or ", ".join(stem for stem, _ in sets))
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    width = max(len(r["curves"]) for r in rows)
    print(f"{'curves':<{width}}  {'steps to 90%':>12}  reached  {'steps to 99%':>12}  reached   AUC")
    def cell(r, level):        # a run that never got there counts at the budget: the mean is then a lower bound
        text = steps_text(r[f"steps_to_{level}"])
        return f"≥ {text}" if r[f"reached_{level}"] < r["runs"] else text
    for r in rows:
        print(f"{r['curves']:<{width}}  {cell(r, 90):>12}  {r['reached_90']:>3}/{r['runs']:<3}  "
              f"{cell(r, 99):>12}  {r['reached_99']:>3}/{r['runs']:<3}  {r['auc']:.3f}")
    print(f"(steps: mean over every run, a run that never reached the level counted at its last evaluation, so "
          f"\"≥\" marks a lower bound; optimal return {rows[0]['optimal']:.4g})"
          + (f"; wrote {args.out}" if args.out else ""))
    return 0
