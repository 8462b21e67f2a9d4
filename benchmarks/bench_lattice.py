"""Time the generalisation lattice of the five E1 REACH DOOR policies (target: 10 s).

Learns the five E1 training policies (Q-learning, seed 0, as ``polhom run E1`` does), then
abstracts the lattice (the top, its maximal subsets, each policy alone) and prints the
time of each node's search, the utility pass and the total. The first repeat is the
process's first call (it loads the compiled kernels from numba's cache and warms sympy's
caches, as a user's one call does); the best of the repeats is the steady figure. Writes
``benchmarks/results/lattice.json``.

    python benchmarks/bench_lattice.py [--repeats 3] [--stochastic]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from polhom_logic._io import atomic_write_text
from polhom_logic.abstraction import prepare
from polhom_logic.features import space
from polhom_logic.experiments.common import learn_policies
from polhom_logic.experiments.reuse import reach_door_specs
from polhom_logic.utility import abstract_lattice


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--stochastic", action="store_true", help="E2's policies (epsilon = 0.2)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "lattice.json"))
    args = ap.parse_args(argv)
    graphs, _ = learn_policies(reach_door_specs(args.stochastic), seed=0, jobs=1)
    bases = prepare(graphs)
    eps = 0.2 if args.stochastic else 0.0
    runs = []
    for _ in range(args.repeats):
        space._clear_caches()      # every repeat enumerates and compiles the grammar anew, as a first call does
        tic = time.perf_counter()
        res = abstract_lattice(bases, epsilon=eps, seed=0)
        total = time.perf_counter() - tic
        searches = {n: round(r.seconds, 3) for n, r in res.searches.items()}
        runs.append({"total": round(total, 3), "searches": searches,
                     "utilities_and_assembly": round(total - sum(searches.values()), 3),
                     "nodes": len(res.general.levels) + 1, "abstract_states": len(res.general.decision_states)})
        print(f"lattice of {runs[-1]['nodes']} nodes, {runs[-1]['abstract_states']} abstract states: {total:.2f} s "
              f"(top {searches['top']:.2f} s; " + ", ".join(f"{n} {s:.2f}" for n, s in searches.items() if n != "top")
              + f"; utilities {runs[-1]['utilities_and_assembly']:.2f} s)")
    best = min(r["total"] for r in runs)
    first = runs[0]["total"]
    out = {"experiment": "E2" if args.stochastic else "E1", "target_seconds": 10.0, "best_seconds": best,
           "first_call_seconds": first, "met": best <= 10.0, "met_first_call": first <= 10.0, "runs": runs}
    print(f"best of {args.repeats}: {best:.2f} s, first call {first:.2f} s "
          f"(target 10 s: {'met' if out['met'] else 'not met'}; first call {'met' if out['met_first_call'] else 'not met'})")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(Path(args.out), json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
