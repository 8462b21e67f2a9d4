"""Evidence for the CLEAN ROOMS learner: sampled backups with a visit-count rate against model backups.

E3's task (``e3_clean_rooms``, stochastic, 8,240 states) learned with primitive actions
only, the same seeds for every learner: the sampled backup with the rate ``(1 + n)^-ω``
for ω in {0.3, 0.55} and the model backup (``backup="model"``: the expected backup under
the outcome frequencies seen so far), without and with a planning sweep over the learned
model every 10,000 / 2,500 / 1,000 steps (``plan_every``). Per learner: steps until the greedy return first
reaches 90% / 99% of the optimum (over the runs that got there), the mean normalised AUC,
the final return, and seconds per run (the curves evaluated every 100,000 steps). Writes ``benchmarks/results/clean_backup.json``.
Not a test: nothing is asserted.

    python benchmarks/bench_clean_backup.py --runs 10 --jobs 2      # about five minutes
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from joblib import Parallel, delayed

from polhom_logic._io import atomic_write_text
from polhom_logic.domain import CleanRooms, GridWorld, load_map
from polhom_logic.experiments.reuse import LEARNER
from polhom_logic.learning import value_iteration
from polhom_logic.reuse import curve_summary, smdp_q_learning

LEARNERS = {
    "sample, omega 0.3": dict(LEARNER, alpha=None, omega=0.3),
    "sample, omega 0.55": dict(LEARNER, alpha=None, omega=0.55),
    "model": dict(LEARNER, backup="model"),
    "model, sweep every 10000": dict(LEARNER, backup="model", plan_every=10_000),
    "model, sweep every 2500": dict(LEARNER, backup="model", plan_every=2500),
    "model, sweep every 1000": dict(LEARNER, backup="model", plan_every=1000),
}


EVAL_EVERY = 100_000      # the greedy policy's return is measured this often, the same for every learner


def _run(world: GridWorld, v_star, name: str, seed: int, steps: int):
    tic = time.perf_counter()
    r = smdp_q_learning(world, [], seed=seed, steps=steps, eval_every=EVAL_EVERY, eval_starts=100,
                        v_star=v_star, **LEARNERS[name])
    return name, r.curve, time.perf_counter() - tic


def main(runs: int, jobs: int, steps: int) -> dict:
    world = GridWorld(load_map("e3_clean_rooms"), CleanRooms(colours=("blue", "red")), stochastic=True)
    v_star = value_iteration(world)[0]       # once: every run is measured against the same optimum
    out = Parallel(n_jobs=jobs)(delayed(_run)(world, v_star, n, s, steps) for n in LEARNERS for s in range(runs))
    result = {"world": "e3_clean_rooms", "runs": runs, "steps": steps, "learners": {}}
    for name in LEARNERS:
        curves = [c for n, c, _ in out if n == name]
        secs = [t for n, _, t in out if n == name]
        sm = curve_summary(curves)
        row = {"steps_to_90": vars(sm.steps_to_90), "steps_to_99": vars(sm.steps_to_99), "auc": round(sm.auc, 3),
               "final_return": round(sm.final_return, 2), "optimal_return": round(sm.optimal_return, 2),
               "seconds_per_run": round(sum(secs) / len(secs), 1)}
        result["learners"][name] = row
        to90 = "never" if sm.steps_to_90.mean is None else f"{sm.steps_to_90.mean:,.0f}"
        print(f"{name:<26} 90%: {to90:>12} ({sm.steps_to_90.reached}/{runs})  99%: {sm.steps_to_99.reached}/{runs}  "
              f"AUC {sm.auc:.3f}  final {sm.final_return:.2f} / {sm.optimal_return:.2f}  {row['seconds_per_run']} s/run")
    path = Path(__file__).parent / "results" / "clean_backup.json"
    atomic_write_text(path, json.dumps(result, indent=1) + "\n")
    return result


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--steps", type=int, default=20_000_000)
    a = ap.parse_args()
    main(a.runs, a.jobs, a.steps)
