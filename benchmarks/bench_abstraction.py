"""Benchmark: abstracting the five E1 policies, and how the search time grows with the worlds.

Prints the figures and writes ``benchmarks/results/abstraction.json``. Targets (issues 5
and 12): abstracting the five E1 policies (all states, the door grammar) <= 2 s; time
against world size for 17x17, 34x34 and 68x68 versions of the training worlds with a
fitted growth exponent (time ~ states^k) <= 1.3, 68x68 <= 60 s, and each size's peak
memory (its own process). Not a test: targets are reported beside the figures.

    python benchmarks/bench_abstraction.py [--sizes 17 34 68] [--budget SECONDS]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import resource
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from polhom_logic._io import atomic_write_text
from polhom_logic.abstraction import abstract_policies, verify_homomorphism
from polhom_logic.domain import GridWorld, ReachDoor, parse_map
from polhom_logic.learning import value_iteration
from polhom_logic.policy import policy_graph

E1 = [("e1_two_rooms", 0), ("e1_four_rooms", 0), ("e1_four_rooms", 1), ("e1_four_rooms", 2), ("e1_four_rooms", 3)]


def _grid(n):
    g = [["." for _ in range(n)] for _ in range(n)]
    for i in range(n):
        g[0][i] = g[n - 1][i] = g[i][0] = g[i][n - 1] = "#"
    return g


def scaled_worlds(n: int):
    """Versions of the two E1 training worlds at n x n (n = 17 gives the same layout without obstacles)."""
    mid = n // 2
    two = _grid(n)
    for x in range(n):
        two[mid][x] = "#"
    two[mid][mid] = "D"
    four = _grid(n)
    for i in range(n):
        four[mid][i] = four[i][mid] = "#"
    f = (n - 1) / 16  # the 17x17 door offsets, scaled
    for (x, y) in [(mid, round(5 * f)), (round(3 * f), mid), (round(12 * f), mid), (mid, round(14 * f))]:
        four[y][x] = "D"
    return [parse_map("floor 0:\n" + "\n".join("".join(r) for r in g) + "\n", source=f"{name}{n}.map")
            for name, g in (("two", two), ("four", four))]


def graphs_for(n: int | None):
    out = []
    if n is None:
        specs = [(GridWorld(name).grid, goal) for name, goal in E1]
    else:
        two, four = scaled_worlds(n)
        specs = [(two, 0)] + [(four, k) for k in range(4)]
    for grid, goal in specs:
        w = GridWorld(grid, ReachDoor(goal=goal))
        out.append(policy_graph(w, value_iteration(w)[1]))
    return out


def _one_size(n: int) -> dict:
    tic = time.perf_counter()
    gs = graphs_for(n)
    build = time.perf_counter() - tic
    states = sum(g.number_of_nodes() for g in gs)
    tic = time.perf_counter()
    r = abstract_policies(gs, report_subsets=False)
    sec = time.perf_counter() - tic
    return {"size": n, "states": states, "seconds": round(sec, 3), "abstract_states": len(r.general.states),
            "mapped": sum(len(m.h) for m in r.general.mappings), "build_seconds": round(build, 3),
            "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[17, 34, 68])
    ap.add_argument("--budget", type=float, default=1200.0, help="skip larger sizes once one run took longer than this")
    args = ap.parse_args(argv)

    graphs = graphs_for(None)
    times = []
    for _ in range(3):
        tic = time.perf_counter()
        res = abstract_policies(graphs, report_subsets=False)
        times.append(time.perf_counter() - tic)
    rep = verify_homomorphism(res.general, graphs)
    e1 = {"seconds_best": round(min(times), 3), "seconds_all": [round(t, 3) for t in times],
          "abstract_states": len(res.general.states), "coverage": res.general.coverage(), "verified": rep.ok,
          "rule_precision": rep.rule_precision, "rule_evaluations": res.general.search["rule_evaluations"],
          "target_seconds": 2.0, "met": min(times) <= 2.0}
    print(f"five E1 policies: best {min(times):.2f} s of 3 (target 2 s), {len(res.general.states)} abstract states, "
          f"verified {rep.ok}")
    growth = []
    for n in args.sizes:
        # each size in a fresh process, so its peak memory is its own
        with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn")) as pool:
            g = pool.submit(_one_size, n).result()
        growth.append(g)
        print(f"  {n}x{n}: {g['states']} states, {g['seconds']:.2f} s, {g['abstract_states']} abstract states, "
              f"peak memory {g['peak_rss_mb']:.0f} MB (policies built: {g['build_seconds']:.1f} s)", flush=True)
        if g["seconds"] > args.budget:
            break
    exponent = None
    if len(growth) >= 2:
        x = np.log([g["states"] for g in growth])
        y = np.log([g["seconds"] for g in growth])
        exponent = float(np.polyfit(x, y, 1)[0])
        print(f"fitted growth exponent (seconds ~ states^k): k = {exponent:.2f}  (target <= 1.3)")
    largest = next((g for g in growth if g["size"] == 68), None)
    result = {"e1": e1, "growth": growth, "growth_exponent": exponent, "target_exponent": 1.3,
              "exponent_met": exponent is not None and exponent <= 1.3,
              "target_68_seconds": 60.0, "met_68": largest is not None and largest["seconds"] <= 60.0}
    out = Path(__file__).parent / "results" / "abstraction.json"
    atomic_write_text(out, json.dumps(result, indent=1) + "\n")
    return result


if __name__ == "__main__":
    main()
