"""Benchmark: Q-learning speed, and the time to learn the five E1 training policies.

Prints the figures and writes ``benchmarks/results/learning.json``. Not a test: targets
(issue 2) are reported beside the measurements, never asserted.

    python benchmarks/bench_learning.py [--quick]

Measures
--------
* primitive steps per second of :func:`polhom_logic.learning.q_learning` on a 20x20
  stochastic world: one run, and 30 runs spread over the machine's cores with joblib;
* a minimal reference loop (tabular epsilon-greedy Q-learning over a flat
  transition list, nothing else) timed in the same process, to calibrate the machine;
* the wall time to learn the five E1 training policies (two_rooms door 0, four_rooms
  doors 0-3) until each greedy policy is optimal (value gap <= 1e-6), serially and
  with one process per core.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
import time
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed

from polhom_logic._io import atomic_write_text
from polhom_logic.domain import GridWorld, ReachDoor
from polhom_logic.learning import q_learning

TARGET_STEPS_30 = 2_000_000
TARGET_E1_SECONDS = 5.0
E1_TASKS = [("e1_two_rooms", 0), ("e1_four_rooms", 0), ("e1_four_rooms", 1), ("e1_four_rooms", 2), ("e1_four_rooms", 3)]


def reference_loop(world: GridWorld, steps: int, seed: int = 0) -> float:
    """Minimal tabular Q-learning (epsilon-greedy, first outcome only); returns steps/s."""
    S, A = world.n_states, world.n_actions
    nxt = world.next_state[:, :, 0].ravel().tolist()
    rew = world.reward[:, :, 0].ravel().tolist()
    dne = world.done[:, :, 0].ravel().tolist()
    Q = [0.0] * (S * A)
    rnd = random.Random(seed)
    r = rnd.random
    s = 0
    tic = time.perf_counter()
    for _ in range(steps):
        b = s * A
        if r() < 0.1:
            i = b + int(r() * A)
        else:
            i = b
            for a in range(1, A):
                if Q[b + a] > Q[i]:
                    i = b + a
        s2 = nxt[i]
        b2 = s2 * A
        Q[i] += 0.1 * (rew[i] + 0.99 * max(Q[b2:b2 + A]) * (not dne[i]) - Q[i])
        s = rnd.randrange(S) if dne[i] else s2
    return steps / (time.perf_counter() - tic)


def _run(world: GridWorld, steps: int, seed: int) -> tuple[int, float]:
    res = q_learning(world, steps=steps, seed=seed)
    return res.steps, res.seconds


def _learn_one(name: str, goal: int, seed: int) -> dict:
    tic = time.perf_counter()
    w = GridWorld(name, ReachDoor(goal=goal))
    res = q_learning(w, steps=5_000_000, seed=seed, stop_when_optimal=True, check_every=10_000)
    return {"world": name, "goal": goal, "steps": res.steps, "loop_seconds": res.seconds,
            "seconds": time.perf_counter() - tic, "value_gap": res.value_gap, "optimal": res.optimal}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller budgets (a smoke run)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "learning.json"))
    args = ap.parse_args(argv)
    steps1 = 300_000 if args.quick else 3_000_000
    steps30 = 100_000 if args.quick else 1_000_000
    jobs = os.cpu_count() or 1

    world = GridWorld("e1_novel_four_rooms", stochastic=True)
    ref = reference_loop(world, steps1)
    n, sec = _run(world, steps1, 0)
    one = n / sec
    tic = time.perf_counter()
    out = Parallel(n_jobs=jobs)(delayed(_run)(world, steps30, seed) for seed in range(30))
    wall30 = time.perf_counter() - tic
    total = sum(o[0] for o in out)
    thirty = total / wall30

    tic = time.perf_counter()
    serial = [_learn_one(w, g, 0) for w, g in E1_TASKS]
    e1_serial = time.perf_counter() - tic
    tic = time.perf_counter()
    par = Parallel(n_jobs=jobs)(delayed(_learn_one)(w, g, 0) for w, g in E1_TASKS)
    e1_parallel = time.perf_counter() - tic

    result = {
        "machine": {"cpus": jobs, "python": platform.python_version(), "numpy": np.__version__},
        "world": f"e1_novel_four_rooms (20x20, stochastic, {world.n_states} states)",
        "reference_loop_steps_per_s": round(ref),
        "one_run_steps_per_s": round(one),
        "thirty_runs": {"runs": 30, "steps_each": steps30, "jobs": jobs, "wall_seconds": round(wall30, 3),
                        "steps_per_s": round(thirty), "target_steps_per_s": TARGET_STEPS_30,
                        "met": thirty >= TARGET_STEPS_30},
        "e1_training_policies": {"serial_seconds": round(e1_serial, 3), "parallel_seconds": round(e1_parallel, 3),
                                 "jobs": jobs, "target_seconds": TARGET_E1_SECONDS,
                                 "met": min(e1_serial, e1_parallel) <= TARGET_E1_SECONDS and all(p["optimal"] for p in par),
                                 "policies": par, "serial_policies": serial},
        "quick": args.quick,
    }
    print(f"reference loop (epsilon-greedy, minimal):  {ref:12,.0f} steps/s")
    print(f"q_learning, one run:                       {one:12,.0f} steps/s")
    print(f"q_learning, 30 runs on {jobs} cores:          {thirty:12,.0f} steps/s  (target {TARGET_STEPS_30:,})")
    print(f"five E1 policies optimal: serial {e1_serial:.2f} s, {jobs} jobs {e1_parallel:.2f} s  (target {TARGET_E1_SECONDS} s)")
    for p in par:
        print(f"  {p['world']} door {p['goal']}: {p['steps']:,} steps, {p['seconds']:.2f} s, gap {p['value_gap']:.2g}")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(Path(args.out), json.dumps(result, indent=1) + "\n")
    return result


if __name__ == "__main__":
    main()
