"""Fewer but surer deciders: a lattice cut to its better-supported parts, in E1's novel worlds.

E1's options act optimally at about 89% of the states of the novel worlds where they are
available; nearly all of the rest is decided by single-policy nodes, and most of that by
abstract states that one training state supports (a rule fitted to one example). This
measures two cuts of the same skill against it:

* ``support>=2`` — every lattice node keeps only its abstract states that two or more
  training states map to (the top's are all kept);
* ``nodes of >=2 policies`` — only the nodes over two or more policies are kept;

each by the options' optimal share where available and their availability in the three
novel worlds (value iteration, ties optimal, every door: ``bench_safe_lattice.py``), and by
E1's goal-agnostic learning (30 runs each side, the experiment's learner and seeds):
steps to 90% against primitive-only, with the runs that reached 99%. Writes
``benchmarks/results/safe_lattice_cuts.json``.

    polhom run E1 --runs 1 --out out/e1
    python benchmarks/bench_lattice_cuts.py --skill out/e1/general/reach_door.json --jobs 2
"""

from __future__ import annotations

import argparse
import collections
import copy
import json
from pathlib import Path

from bench_safe_lattice import _total, optimal_share

from polhom_logic._io import atomic_write_text
from polhom_logic.abstraction import load_skill
from polhom_logic.domain import GridWorld, ReachDoor, load_map
from polhom_logic.experiments.reuse import E1_NOVEL, _learner_settings, reuse_conditions, run_conditions
from polhom_logic.reuse import summarise_conditions


def support(skill) -> collections.Counter:
    """Abstract state id -> how many training states map to it (over every policy and node)."""
    out = collections.Counter()
    for m in skill.mappings:
        out.update(m.h.values())
    for n in skill.levels:
        for h in n.h.values():
            out.update(h.values())
    return out


def cut_by_support(skill, k: int):
    """The skill whose lattice nodes keep only the abstract states ``k`` or more training states support."""
    held = support(skill)
    cut = copy.copy(skill)
    cut.levels = [copy.copy(n) for n in skill.levels]
    for n in cut.levels:
        n.states = [b for b in n.states if held[b.id] >= k]
        kept = {b.id for b in n.states}           # the mapped states go with their abstract states
        n.h = {p: {s: a for s, a in m.items() if a in kept} for p, m in n.h.items()}
        n.where = {p: {s: w for s, w in m.items() if s in n.h.get(p, {})} for p, m in n.where.items()}
    cut._compiled = None
    return cut


def cut_by_policies(skill, k: int):
    """The skill with only its lattice nodes over ``k`` or more policies."""
    cut = copy.copy(skill)
    cut.levels = [n for n in skill.levels if len(n.policies) >= k]
    cut._compiled = None
    return cut


def measure(skill, runs: int, jobs: int) -> dict:
    rows = [r for w in E1_NOVEL for r in optimal_share(skill, w, range(len(load_map(w).doors)))]
    t = _total(rows)
    out = {"decision_states": len(skill.decision_states), "available": t["available"], "live": t["live"],
           "optimal": t["optimal"], "optimal_share": t["optimal_share"], "availability": t["availability"], "worlds": {}}
    settings = _learner_settings(False, None)
    for w in E1_NOVEL:
        grid = load_map(w)
        world = GridWorld(grid, ReachDoor(goal=grid.goal_door))
        conds = reuse_conditions(world, skill, grid.goal_door, ("primitive", "general"), weight=2.0)
        r = run_conditions(world, conds, runs=runs, seed=0, jobs=jobs, settings=settings)
        s = summarise_conditions(r["curves"], "primitive")
        g, p = s["general"], s["primitive"]
        out["worlds"][w] = {"steps_to_90": [g["steps_to_90"]["censored_mean"], p["steps_to_90"]["censored_mean"]],
                            "ratio_to_90": g["vs_primitive"]["steps_to_90"],
                            "reached_90": [g["steps_to_90"]["reached"], p["steps_to_90"]["reached"]],
                            "reached_99": [g["steps_to_99"]["reached"], p["steps_to_99"]["reached"]],
                            "final_return": [g["final_return"], p["final_return"]], "runs": runs}
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skill", required=True, help="a skill file (E1's general/reach_door.json)")
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "safe_lattice_cuts.json"))
    args = ap.parse_args(argv)
    skill = load_skill(args.skill)
    out = {"skill": args.skill}
    for label, s in (("shipped", skill), ("support>=2", cut_by_support(skill, 2)),
                     ("nodes of >=2 policies", cut_by_policies(skill, 2))):
        m = out[label] = measure(s, args.runs, args.jobs)
        print(f"{label}: {m['decision_states']} deciding abstract states; optimal at {m['optimal']}/{m['available']} "
              f"available states ({m['optimal_share']:.1%}), available at {m['availability']:.1%} of {m['live']} live states")
        for w, r in m["worlds"].items():
            ratio = r["ratio_to_90"]
            print(f"  {w}: steps to 90% {r['steps_to_90'][0]:,.0f} against {r['steps_to_90'][1]:,.0f} "
                  f"(ratio {ratio['ratio']:.3f} [{ratio['ratio_ci'][0]:.3f}, {ratio['ratio_ci'][1]:.3f}], "
                  f"{ratio['runs']} vs {ratio['base_runs']} runs, reached {r['reached_90'][0]}/{r['runs']} and "
                  f"{r['reached_90'][1]}/{r['runs']}); 99% in {r['reached_99'][0]}/{r['runs']} "
                  f"against {r['reached_99'][1]}/{r['runs']}; final {r['final_return'][0]:.2f} against {r['final_return'][1]:.2f}")
    atomic_write_text(args.out, json.dumps(out, indent=1, default=float))
    return out



if __name__ == "__main__":
    main()
