"""Benchmark: compiling the default door grammar, and the feature matrix of the E1 states.

Prints the figures and writes ``benchmarks/results/features.json``. Targets (issue 3):
feature matrix for all states of the five E1 training policies x ~100 features <= 50 ms
after compilation; compiling (enumerating, deduplicating, lambdifying) the default
grammar <= 1 s. Not a test: targets are reported beside the figures, never asserted.

    python benchmarks/bench_features.py
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from polhom_logic._io import atomic_write_text
from polhom_logic.domain import GridWorld, ReachDoor
from polhom_logic.features import FeatureSpace, observations
from polhom_logic.features import space as space_mod
from polhom_logic.domain import goal_binding

E1 = [("e1_two_rooms", 0), ("e1_four_rooms", 0), ("e1_four_rooms", 1), ("e1_four_rooms", 2), ("e1_four_rooms", 3)]


def e1_observations() -> dict:
    parts = []
    for name, goal in E1:
        w = GridWorld(name, ReachDoor(goal=goal))
        parts.append(observations(w.attributes, goal_binding(w)))
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def main() -> dict:
    obs = e1_observations()
    n = len(obs["x"])
    fits = []
    for _ in range(3):
        space_mod._clear_caches()        # the grammar's enumeration and the compiled features are kept per process
        tic = time.perf_counter()
        space = FeatureSpace("door").fit(obs)
        fits.append(time.perf_counter() - tic)
    tic = time.perf_counter()
    FeatureSpace("door").fit(obs)        # the same grammar again: enumeration and compiled function reused
    refit = time.perf_counter() - tic
    space.transform(obs)  # warm
    reps = 50
    tic = time.perf_counter()
    for _ in range(reps):
        X = space.transform(obs)
    per = (time.perf_counter() - tic) / reps
    big = {k: np.tile(v, 10) for k, v in obs.items()}
    tic = time.perf_counter()
    space.transform(big)
    per_big = time.perf_counter() - tic
    result = {
        "states": n, "features": X.shape[1], "candidates": space.n_candidates_, "dropped": space.dropped_,
        "compile_seconds_best": round(min(fits), 4), "compile_seconds_all": [round(f, 4) for f in fits],
        "refit_same_grammar_seconds": round(refit, 4),
        "matrix_ms": round(per * 1000, 3), "matrix_ms_10x_states": round(per_big * 1000, 3),
        "targets": {"compile_seconds": 1.0, "matrix_ms": 50.0},
        "met": {"compile": min(fits) <= 1.0, "matrix": per * 1000 <= 50.0},
    }
    print(f"door grammar on the {n} states of the five E1 policies: {X.shape[1]} features "
          f"({space.n_candidates_} distinct expressions, dropped {space.dropped_})")
    print(f"compile (enumerate + deduplicate + lambdify): best {min(fits):.3f} s of {len(fits)}  (target 1 s); "
          f"a second fit of the same grammar {refit:.3f} s")
    print(f"feature matrix {n} x {X.shape[1]}: {per * 1000:.2f} ms  (target 50 ms); {10 * n} states: {per_big * 1000:.1f} ms")
    out = Path(__file__).parent / "results" / "features.json"
    atomic_write_text(out, json.dumps(result, indent=1) + "\n")
    return result


if __name__ == "__main__":
    main()
