"""Why the thesis' learner learns no CLEAN ROOMS task in its budget: its rate, measured.

The thesis regime (``polhom run E3|E6 --learner thesis``) is sampled SMDP Q-learning at
Mitchell's rate ``1/(1 + visits)`` with Boltzmann exploration. This re-runs its
primitive-only and general conditions from a finished thesis-regime run folder (its skills,
action-set weights, learner and seeds) at that rate (``omega = 1``) and at the slower decay
``(1 + visits)^-0.55`` (``omega = 0.55``, the sampled learner's default), everything else the
same, and reports per run a lower bound on the learning episodes that finished (reached the
goal before the 1,000-step cap: the episodes begun beyond the budget's 1,000-step blocks), the
final temperature, the share of choices below the best value, and the
normalised greedy return at each quarter of the budget, and general against primitive-only at
each rate (steps to 50%, 90%, 99%: censored means, intervals, runs each side). Writes
``benchmarks/results/thesis_learner_<experiment>.json``; asserts nothing.

    polhom run E3 --learner thesis --runs 30 --jobs 2 --out runs/E3-thesis
    python benchmarks/bench_thesis_learner.py --run runs/E3-thesis --runs 4 --jobs 2
    python benchmarks/bench_thesis_learner.py --run runs/E3-thesis --runs 30 --omegas 0.55 --jobs 2 \
        --out benchmarks/results/thesis_learner_E3_omega055.json
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from bench_option_start import run_options, run_world         # the run folder's world and skills, as it offered them
from polhom_logic._io import atomic_write_json
from polhom_logic.learning import value_iteration
from polhom_logic.reuse import Curve, compare_levels, smdp_q_learning



def _one(args):
    run, condition, omega, seed = args
    r = json.loads((Path(run) / "results.json").read_text())
    _, world = run_world(r)
    options = run_options(r, world) if condition == "general" else []
    settings = dict(r["learner"])                   # the run's learner and its fine evaluation schedule
    steps = settings.pop("steps")
    settings["omega"] = omega
    res = smdp_q_learning(world, options, steps=steps, seed=seed, v_star=value_iteration(world)[0], **settings)
    quarters = [float(res.curve.normalised()[np.searchsorted(res.curve.steps, q * steps)]) for q in (0.25, 0.5, 0.75, 1.0)]
    return {"condition": condition, "omega": omega, "seed": seed, "steps": steps, "episodes": res.episodes,
            "finished_at_least": max(0, res.episodes - 1 - steps // 1000), "temperature": res.temperature,
            "nongreedy": round(res.nongreedy / res.decisions, 3), "normalised": np.round(quarters, 3).tolist(),
            "curve": {"steps": res.curve.steps.tolist(), "returns": res.curve.returns.tolist(),
                      "optimal": res.curve.optimal, "floor": res.curve.floor}}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", type=Path, required=True, help="a finished polhom run E3|E6 --learner thesis folder")
    ap.add_argument("--runs", type=int, default=4)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--omegas", type=float, nargs="+", default=[1.0, 0.55], help="the rates' exponents")
    ap.add_argument("--out", type=Path, help="default benchmarks/results/thesis_learner_<experiment>.json")
    args = ap.parse_args(argv)
    r = json.loads((args.run / "results.json").read_text())
    seeds = [r["seed"] * 100_000 + k for k in range(args.runs)]
    todo = [(str(args.run), c, w, s) for c in ("primitive", "general") for w in args.omegas for s in seeds]
    with ProcessPoolExecutor(args.jobs) as ex:
        rows = list(ex.map(_one, todo))
    comparisons = {}
    for w in args.omegas:              # general against primitive-only at each rate, the same seeds
        curves = {c: [Curve(np.array(x["curve"]["steps"]), np.array(x["curve"]["returns"]), x["curve"]["optimal"],
                            x["curve"]["floor"]) for x in rows if x["condition"] == c and x["omega"] == w]
                  for c in ("primitive", "general")}
        comparisons[str(w)] = compare_levels(curves["general"], curves["primitive"], seed=r["seed"])
    for x in rows:
        del x["curve"]
    out = {"experiment": r["experiment"], "runs": args.runs, "rows": rows, "general_vs_primitive": comparisons}
    path = args.out or Path(__file__).parent / "results" / f"thesis_learner_{r['experiment']}.json"
    atomic_write_json(path, out)
    for w, vs in comparisons.items():
        for level, v in vs.items():
            ratio = "—" if v["ratio"] is None else f"{v['ratio']:.2f}"
            print(f"{r['experiment']} omega {w} general / primitive {level}: {v['ratio_bound']} {ratio} "
                  f"({v['runs']} vs {v['base_runs']} runs; censored {v['censored']} vs {v['base_censored']}; "
                  f"P(sooner) {v['p_faster']:.2f})")
    for c in ("primitive", "general"):
        for w in args.omegas:
            got = [x for x in rows if x["condition"] == c and x["omega"] == w]
            print(f"{r['experiment']} {c:9s} omega {w}: finished episodes ≥ {[x['finished_at_least'] for x in got]}, "
                  f"final normalised return {[x['normalised'][-1] for x in got]}, "
                  f"non-greedy share {[x['nongreedy'] for x in got]}")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
