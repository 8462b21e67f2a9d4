"""Options that cost no exploration: E3/E6's skills with their values started at the floor, against the run's own.

With every value from 0 (the shipped learner) an untried option looks as good as an untried
primitive, so the optimistic learner runs every option from every state it reaches before
it trusts the primitives there. Started at the floor, the return of never finishing
(``step_reward / (1 − γ)`` = −25), an option is tried only when an exploration draw picks
it, and kept where its outcomes prove it (``smdp_q_learning(option_q_init=...)``). The
primitives keep their values from 0, so primitive-only is the same learner: this script
re-runs only the conditions with options, from a finished ``polhom run E3|E6`` folder
(its skills, action-set weights, learner settings and seeds), and compares them with that
run's own primitive-only and general curves. Writes
``benchmarks/results/option_start_<experiment>_<regime>.json``; asserts nothing.

    polhom run E6 --runs 30 --jobs 2 --out runs/E6
    python benchmarks/bench_option_start.py --run runs/E6 --jobs 2
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from polhom_logic._io import atomic_write_json
from polhom_logic.abstraction import load_skill
from polhom_logic.domain import CleanRooms, GridWorld, load_map
from polhom_logic.experiments.reuse import run_conditions
from polhom_logic.experiments.clean import offered_options
from polhom_logic.reuse import compare_levels, load_curves, option_lengths, random_options
from polhom_logic.reuse.curves import curve_summary

KINDS = {"reach_door": "door", "pick_object": "object", "drop_object": "trash"}
WORLDS = {"E3": ("e3_clean_rooms", dict(colours=("blue", "red"))), "E6": ("e6_two_floors", {})}


def _row(curves, base, seed):
    s = curve_summary(curves, seed=seed).to_dict()
    vs = compare_levels(curves, base, seed=seed)
    return {"summary": {k: s[k] for k in ("steps_to_50", "steps_to_90", "steps_to_99", "auc", "final_return")},
            "vs_primitive": vs}


def run_world(r: dict):
    """The world of a ``polhom run E3|E6`` results dict, and its name."""
    name, task = WORLDS[r["experiment"]]
    return name, GridWorld(load_map(name), CleanRooms(**task), stochastic=True)


def run_options(r: dict, world) -> list:
    """The run's skills as it offered them: the skills action-set control chose, with its weights."""
    options = []
    for n in r["action_set"]["chosen"]:
        skill = load_skill(r["general_policies"][n]["files"]["skill"])
        options += offered_options(skill, world, name=n, kind=KINDS[n], weight=r["action_set"]["weights"][n])
    return options


def measure(run: Path, runs: int | None, jobs: int) -> dict:
    r = json.loads((run / "results.json").read_text())
    name, world = run_world(r)
    options = run_options(r, world)
    runs = r["runs"] if runs is None else runs
    settings = {k: v for k, v in r["learner"].items()}
    floor = world.step_reward / (1 - 0.99)
    conditions = {"general_floor": options, "random_floor": random_options(options, world, seed=r["seed"])}
    tic = time.perf_counter()
    got = run_conditions(world, conditions, runs=runs, seed=r["seed"], jobs=jobs,
                         settings=dict(settings, option_q_init=floor))
    seconds = time.perf_counter() - tic
    stored = load_curves(run / f"curves_{name}.npz")
    base = stored["primitive"][:runs]
    out = {"experiment": r["experiment"], "regime": r.get("regime", "strong"), "runs": runs, "seed": r["seed"],
           "option_q_init": floor, "learner": settings, "seconds": round(seconds, 1),
           "option_lengths": dict(zip((o.name for o in options), option_lengths(world, options).round(2).tolist())),
           "conditions": {}}
    for c in ("general", "random"):
        if c in stored:
            out["conditions"][c] = _row(stored[c][:runs], base, r["seed"])
    for c, curves in got["curves"].items():
        out["conditions"][c] = _row(curves, base, r["seed"])
    return out


def _cell(v: dict) -> str:
    if v.get("ratio") is None:
        return f"— ({v['runs']} vs {v['base_runs']} runs; censored {v['censored']} vs {v['base_censored']})"
    bound = {"≥": "≥ ", "≤": "≤ ", "?": "? "}.get(v["ratio_bound"], "")
    lo, hi = v["ratio_ci"] or (None, None)
    ci = "" if lo is None else f" [{lo:.2f}, {hi:.2f}]"
    return (f"{bound}{v['ratio']:.2f}{ci} ({v['runs']} vs {v['base_runs']} runs; censored {v['censored']} vs "
            f"{v['base_censored']}; P(sooner) {v['p_faster']:.2f})")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", type=Path, required=True, help="a finished polhom run E3|E6 folder")
    ap.add_argument("--runs", type=int, help="runs per condition (default: the run's)")
    ap.add_argument("--jobs", type=int, default=1)
    args = ap.parse_args(argv)
    out = measure(args.run, args.runs, args.jobs)
    path = Path(__file__).parent / "results" / f"option_start_{out['experiment']}_{out['regime']}.json"
    atomic_write_json(path, out)
    print(f"{out['experiment']} ({out['regime']} learner), {out['runs']} runs per condition, the options from "
          f"{out['option_q_init']:g}: {out['seconds']} s")
    for c, row in out["conditions"].items():
        print(f"  {c:14s} to 50% {_cell(row['vs_primitive']['steps_to_50'])}")
        print(f"  {'':14s} to 90% {_cell(row['vs_primitive']['steps_to_90'])}")
        print(f"  {'':14s} 99% reached {row['summary']['steps_to_99']['reached']}/{row['summary']['steps_to_99']['runs']}, "
              f"AUC {row['summary']['auc']:.3f}, final {row['summary']['final_return']:.2f}")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
