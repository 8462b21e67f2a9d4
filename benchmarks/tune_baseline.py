"""How the learner's settings were chosen: a grid for the primitive-only baseline of E1.

A project decision (docs/decisions.md): the baseline gets its own best settings; every condition then uses them.
For each novel world of E1 (deterministic), SMDP Q-learning with primitive actions only
is run with epsilon in {0.02, 0.05, 0.1, 0.2} and initial Q in {0, 100} (``alpha`` 1,
the deterministic default), ``--runs`` seeds each, 150,000 steps. Prints mean steps to
90% of the optimal return and the AUC, and writes ``benchmarks/results/tune_baseline.json``.

    python benchmarks/tune_baseline.py [--runs 6] [--jobs 2]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from joblib import Parallel, delayed

from polhom_logic._io import atomic_write_text
from polhom_logic.domain import GridWorld, ReachDoor, load_map
from polhom_logic.experiments import E1_NOVEL
from polhom_logic.learning import value_iteration
from polhom_logic.reuse import curve_summary, smdp_q_learning


def one(world_name: str, eps: float, q0: float, runs: int, steps: int) -> dict:
    grid = load_map(world_name)
    w = GridWorld(grid, ReachDoor(goal=grid.goal_door))
    v = value_iteration(w)[0]
    curves = [smdp_q_learning(w, [], steps=steps, seed=r, v_star=v, epsilon=eps, q_init=q0, eval_every=5000).curve
              for r in range(runs)]
    s = curve_summary(curves)
    return {"world": world_name, "epsilon": eps, "q_init": q0, "steps_to_90": s.steps_to_90.mean,
            "reached": s.steps_to_90.reached, "auc": s.auc}


def main(runs: int, jobs: int, steps: int = 150_000) -> list:
    grid = [(w, e, q) for w in E1_NOVEL for e in (0.02, 0.05, 0.1, 0.2) for q in (0.0, 100.0)]
    rows = Parallel(n_jobs=jobs)(delayed(one)(w, e, q, runs, steps) for w, e, q in grid)
    for r in rows:
        s90 = "never" if r["steps_to_90"] is None else f"{r['steps_to_90']:>9,.0f}"
        print(f"{r['world']:<22} epsilon {r['epsilon']:<5} Q0 {r['q_init']:>5}: steps to 90% {s90} "
              f"({r['reached']}/{runs})  AUC {r['auc']:.3f}")
    out = Path(__file__).parent / "results" / "tune_baseline.json"
    atomic_write_text(out, json.dumps({"runs": runs, "steps": steps, "rows": rows}, indent=1) + "\n")
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=6)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    main(a.runs, a.jobs)
