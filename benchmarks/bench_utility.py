"""Benchmark: the utility of six policies' general policies from 1,000 trajectories each, and E4 end to end.

Prints the figures and writes ``benchmarks/results/utility.json``. Targets (issue 6):
utility of six policies with 1,000 sampled trajectories each <= 1 s; E4 end to end
<= 60 s. Not a test: targets are reported beside the figures, never asserted.

    python benchmarks/bench_utility.py            # utility only
    python benchmarks/bench_utility.py --e4       # and E4 end to end (about a minute)
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from polhom_logic._io import atomic_write_text
from polhom_logic.abstraction import abstract_policies
from polhom_logic.experiments import run_task_types, task_type_specs
from polhom_logic.learning import value_iteration
from polhom_logic.policy import policy_graph
from polhom_logic.utility import sample_tasks, utility


def main(e4: bool = False, jobs: int = 2) -> dict:
    graphs = []
    for spec in task_type_specs():
        w = spec.build()
        graphs.append(policy_graph(w, value_iteration(w)[1]))
    gp1 = abstract_policies(graphs, max_states=150)
    gp2 = abstract_policies(graphs[0::2], max_states=150)
    sample_s, single_s, pair_s = [], [], []
    for rep in range(5):
        tic = time.perf_counter()
        tasks = sample_tasks(graphs, 1000, seed=rep)
        sample_s.append(time.perf_counter() - tic)
        tic = time.perf_counter()
        u1 = utility([gp1.general], tasks)
        single_s.append(time.perf_counter() - tic)
        tic = time.perf_counter()
        u2 = utility([gp1.general, gp2.general], tasks)
        pair_s.append(time.perf_counter() - tic)
    med = lambda xs: float(np.median(xs))    # noqa: E731
    total = med(sample_s) + med(single_s)
    result = {
        "policies": len(graphs), "trajectories_per_policy": 1000,
        "positions": int(sum(len(t.states) for t in tasks)),
        "sample_s_median": round(med(sample_s), 4), "utility_one_gp_s_median": round(med(single_s), 4),
        "utility_two_gps_s_median": round(med(pair_s), 4), "sample_plus_utility_s": round(total, 4),
        "utility_one_gp": u1.value, "utility_two_gps": u2.value,
        "targets": {"utility_s": 1.0, "e4_s": 60.0},
        "met": {"utility": total <= 1.0},
    }
    print(f"six policies x 1,000 trajectories ({result['positions']:,} decision states): sample {med(sample_s):.3f} s, "
          f"U({{GP1}}) {med(single_s):.3f} s, U({{GP1, GP2}}) {med(pair_s):.3f} s; sample + utility "
          f"{total:.3f} s (target 1 s)")
    if e4:
        with tempfile.TemporaryDirectory() as out:
            tic = time.perf_counter()
            r = run_task_types(out, seed=0, jobs=jobs, progress=False)
            e4_s = time.perf_counter() - tic
        result.update({"e4_s": round(e4_s, 2), "e4_parts_s": r["seconds"], "e4_jobs": jobs,
                       "e4_task_types_match": r["task_types_match"], "e4_split_beats_single": r["split_beats_single"]})
        result["met"]["e4"] = e4_s <= 60.0
        print(f"E4 end to end (--jobs {jobs}): {e4_s:.1f} s (target 60 s): {r['seconds']}")
    out = Path(__file__).parent / "results" / "utility.json"
    atomic_write_text(out, json.dumps(result, indent=1) + "\n")
    return result


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--e4", action="store_true")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    main(a.e4, a.jobs)
