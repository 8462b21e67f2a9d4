"""Benchmark: the SMDP learner's speed, and E1 end to end.

Prints the figures and writes ``benchmarks/results/reuse.json``. Target (issue 7): E1 with
30 runs per condition, end to end, <= 60 s on this 2-core machine. Not a test: targets
are reported beside the figures, never asserted.

    python benchmarks/bench_reuse.py            # learner speed only
    python benchmarks/bench_reuse.py --e1       # and E1, 30 runs, --jobs 2 (about two minutes)
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from polhom_logic._io import atomic_write_text
from polhom_logic.abstraction import abstract_policies
from polhom_logic.domain import GridWorld, ReachDoor, load_map
from polhom_logic.experiments import reach_door_specs, run_reuse
from polhom_logic.learning import value_iteration
from polhom_logic.policy import policy_graph
from polhom_logic.reuse import general_options, macro_table, smdp_q_learning


def main(e1: bool, jobs: int) -> dict:
    graphs = []
    for spec in reach_door_specs():
        w = spec.build()
        graphs.append(policy_graph(w, value_iteration(w)[1]))
    gp = abstract_policies(graphs).general
    grid = load_map("e1_novel_three_rooms")
    result = {}
    for stochastic in (False, True):
        world = GridWorld(grid, ReachDoor(goal=grid.goal_door), stochastic=stochastic)
        v = value_iteration(world)[0]
        for cond, opts in (("primitive", []), ("general", general_options(gp, world))):
            table = None if stochastic else macro_table(world, opts, 0.99)
            steps = 150_000
            tic = time.perf_counter()
            res = smdp_q_learning(world, opts, steps=steps, seed=0, v_star=v, table=table, eval_every=steps)
            sec = time.perf_counter() - tic
            key = f"{'stochastic' if stochastic else 'deterministic'}_{cond}"
            result[key] = {"steps": res.steps, "seconds": round(sec, 3), "steps_per_s": round(res.steps / sec),
                           "decisions_per_s": round((res.steps - res.option_steps + res.option_calls) / sec)}
            print(f"{key:<24} {res.steps / sec:>10,.0f} primitive steps/s  ({res.option_calls:,} option calls)")
    if e1:
        with tempfile.TemporaryDirectory() as out:
            tic = time.perf_counter()
            r = run_reuse(out, runs=30, jobs=jobs, progress=False)
            total = time.perf_counter() - tic
        result["e1_30_runs_s"] = round(total, 1)
        result["e1_parts_s"] = r["seconds"]
        result["targets"] = {"e1_s": 60.0}
        result["met"] = {"e1": total <= 60.0}
        print(f"E1, 30 runs, --jobs {jobs}: {total:.1f} s (target 60 s): {r['seconds']}")
    out = Path(__file__).parent / "results" / "reuse.json"
    atomic_write_text(out, json.dumps(result, indent=1) + "\n")
    return result


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--e1", action="store_true")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    main(a.e1, a.jobs)
