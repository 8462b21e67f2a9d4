"""Evidence for E3 and E6: how the general policies' gain depends on the baseline's optimism.

Every condition of E3 and E6 (primitive actions only, the general policies, naive
transfer) learns with the same learner; this runs the experiments as ``polhom run E3 /
E6 --q-init Q`` would, for several initial action values ``Q``. ``Q = 0`` is the shipped
learner: every step costs 0.25, so an untried action looks better than a tried one until
the goal's value reaches it, and the planning sweeps turn that into a systematic
exploration. ``Q = -25`` (the return of never finishing) is a learner with no optimism;
the values between take optimism away by degrees. Per experiment, value and condition:
runs at 90% / 99% of the optimum, the mean and median steps to 90% over the runs that got
there, the mean counting a run that never got there as its whole budget (a lower bound),
the AUC and the final return; and per value the ratio general / primitive of those
censored means. Writes ``benchmarks/results/clean_optimism.json``. Not a test: nothing is
asserted.

    python benchmarks/bench_clean_optimism.py --runs 10 --jobs 2        # about 45 minutes
    python benchmarks/bench_clean_optimism.py --experiments E3 --q-init -25 --runs 30 --jobs 2
    python benchmarks/bench_clean_optimism.py --experiments E6 --q-init -25 --runs 30 --steps 20000000 --jobs 2

(``benchmarks/results/clean_optimism.json`` holds the rows of these three, merged.)
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from polhom_logic._io import atomic_write_json
from polhom_logic.experiments import run_clean
from polhom_logic.experiments.clean import CLEAN_STEPS

CONDITIONS = ("primitive", "general", "naive")


def measure(experiment: str, q_init: float, runs: int, jobs: int, steps: int | None) -> dict:
    budget = CLEAN_STEPS[experiment] if steps is None else steps
    with tempfile.TemporaryDirectory() as d:       # the run's own outputs are not kept
        r = run_clean(d, experiment=experiment, runs=runs, jobs=jobs, steps=budget, q_init=q_init, progress=False)
        summary = next(iter(r["worlds"].values()))
        rows = {}
        for c in CONDITIONS:
            s = summary[c]
            got, n = s["steps_to_90"]["reached"], s["steps_to_90"]["runs"]
            censored = ((s["steps_to_90"]["mean"] or 0.0) * got + budget * (n - got)) / n
            rows[c] = {"reached_90": got, "reached_99": s["steps_to_99"]["reached"],
                       "steps_to_90_mean": s["steps_to_90"]["mean"], "steps_to_90_median": s["steps_to_90"]["median"],
                       "steps_to_90_censored_mean": censored,
                       "auc": round(s["auc"], 3), "final_return": round(s["final_return"], 2),
                       "optimal_return": round(s["optimal_return"], 2)}
    prim = rows["primitive"]["steps_to_90_censored_mean"]
    ratios = {c: round(rows[c]["steps_to_90_censored_mean"] / prim, 3) for c in CONDITIONS[1:]}
    return {"experiment": experiment, "q_init": q_init, "runs": runs, "steps": budget, "conditions": rows,
            "censored_ratio": ratios, "seconds": r["seconds"]["total"]}


def main(experiments, values, runs: int, jobs: int, steps: int | None) -> list[dict]:
    out = []
    for e in experiments:
        for q in values:
            row = measure(e, q, runs, jobs, steps)
            out.append(row)
            for c, v in row["conditions"].items():
                print(f"{e} q_init {q:>6}: {c:<9} 90% {v['reached_90']:>2}/{runs} mean {v['steps_to_90_mean'] or 0:>12,.0f} "
                      f"censored {v['steps_to_90_censored_mean']:>12,.0f}  99% {v['reached_99']:>2}/{runs}  AUC {v['auc']:.3f}  "
                      f"final {v['final_return']:.2f} (optimal {v['optimal_return']:.2f})", flush=True)
            print(f"{e} q_init {q}: general / primitive {row['censored_ratio']['general']}, "
                  f"naive / primitive {row['censored_ratio']['naive']}  ({row['seconds']:.0f} s)", flush=True)
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--experiments", nargs="+", choices=["E3", "E6"], default=["E3", "E6"])
    ap.add_argument("--q-init", nargs="+", type=float, default=[-25.0, -24.9, -24.0, -20.0, -15.0, -10.0, -5.0, 0.0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--steps", type=int, help="primitive steps per run (default: the experiment's own budget)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "clean_optimism.json"))
    a = ap.parse_args()
    rows = main(a.experiments, a.q_init, a.runs, a.jobs, a.steps)
    atomic_write_json(a.out, {"rows": rows})
    print(f"wrote {a.out}")
