"""E3 with the safe lattice as its REACH DOOR skill, in place of the single general policy (issue 36).

E3 reuses one general policy per skill (``docs/decisions.md``, "E3 and E6 reuse one general
policy per skill, not a lattice"). This re-measures that choice with the lattice as it is
built now (every node fitted against the other policies' states, secured and widened,
``utility.abstract_lattice``): ``polhom run E3`` exactly as shipped, except that the skill
is the lattice (``experiments.clean._abstract`` swapped for the lattice's search; the
policies, learner, conditions and seeds are the experiment's own). Then the options'
coverage and arrival (``bench_clean_options.measure``) of that skill and of the shipped one built
from the same policies (written to ``OUT_RUN/shipped``).
Writes ``benchmarks/results/clean_lattice.json``. Not a test.

    python benchmarks/bench_clean_lattice.py --runs 10 --jobs 2 --out-run runs/E3_lattice
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from types import SimpleNamespace

from polhom_logic._io import atomic_write_text
from polhom_logic.abstraction import save_skill, verify_homomorphism
from polhom_logic.experiments import clean
from polhom_logic.policy import load_policy
from polhom_logic.utility import abstract_lattice

sys.path.insert(0, str(Path(__file__).parent))
from bench_clean_options import measure  # noqa: E402


def _lattice(graphs, grammar, eps, seed, trajectories, max_states):
    """The experiment's skill as the lattice (``clean._abstract``'s signature and results)."""
    res = abstract_lattice(graphs, grammar=grammar, epsilon=eps, seed=seed, trajectories=trajectories,
                           max_states=max_states, allow_unconverged=True)
    rep = verify_homomorphism(res.general, graphs, epsilon=eps, allow_unconverged=True)
    return SimpleNamespace(general=res.general, stopped=f"lattice of {len(res.general.levels) + 1} nodes"), rep


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--rollouts", type=int, default=5, help="runs of each option from each available start")
    ap.add_argument("--out-run", default="runs/E3_lattice", help="where the E3 run with the lattice is written")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "clean_lattice.json"))
    a = ap.parse_args(argv)
    shipped = clean._abstract
    clean._abstract = _lattice
    try:
        r = clean.run_clean(a.out_run, experiment="E3", runs=a.runs, jobs=a.jobs, progress=False)
    finally:
        clean._abstract = shipped
    result = {"runs": a.runs, "summary": r["worlds"], "seconds": r["seconds"],
              "lattice": measure(Path(a.out_run), "E3", a.rollouts, 0)}
    # the shipped skill (one general policy) from the same policies, measured the same way
    graphs = [load_policy(f) for f in sorted(Path(a.out_run, "policies").glob("*.json"))]
    single, _ = shipped(graphs, "door", 0.2, 0, None, None)
    folder = Path(a.out_run) / "shipped"
    (folder / "general").mkdir(parents=True, exist_ok=True)
    save_skill(single.general, folder / "general" / "reach_door.json")
    result["shipped"] = measure(folder, "E3", a.rollouts, 0)
    for name in ("lattice", "shipped"):
        if name in result:
            c, d = result[name]["coverage"], result[name]["skills"]["reach_door"]
            print(f"{name}: available at {100 * c['available_share']:.1f}% of the live states, optimal at "
                  f"{100 * c['optimal_where_available']:.1f}% of those, {100 * c['optimal_path_covered']:.1f}% of the "
                  f"optimal path; arrives from {100 * d['shares']['arrived']:.1f}% of {d['available_starts']} starts "
                  f"({100 * d['deterministic_arrived']:.1f}% without slips)")
    atomic_write_text(Path(a.out), json.dumps(result, indent=1) + "\n")
    return result


if __name__ == "__main__":
    main()
