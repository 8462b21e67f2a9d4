"""E3 (or E6) with the safe lattice as each skill, in place of the single general policy (issue 36).

E3 reuses one general policy per skill (``docs/decisions.md``, "E3 and E6 reuse one general
policy per skill, not a lattice"). This re-measures that choice with the lattice as it is
built now (every node fitted against the other policies' states, secured and widened,
``utility.abstract_lattice``): ``polhom run E3`` exactly as shipped, except that the skill
is the lattice (``experiments.clean._abstract`` swapped for the lattice's search; the
policies, learner, conditions and seeds are the experiment's own). Then the options'
coverage and arrival (``bench_clean_options.measure``) of that skill and of the shipped one built
from the same policies (written to ``OUT_RUN/shipped``).
Writes ``benchmarks/results/clean_lattice.json``. Not a test.

With ``--hybrid`` each option *starts* only where the lattice's top node decides (the rules
all its policies share; ``general_options(start="top")``) but, once started, acts and goes
on by the whole lattice (``Option.continues``: where a slip leaves the top node's rules, a
lower node may still hold): the experiment's own ``run_clean(option_start="top")``
(``polhom run E3 --option-start top``), measured beside the shipped skill. It writes
``clean_lattice_hybrid.json`` (E6: ``clean_lattice_e6[_hybrid].json``; ``_floor`` with
``--option-q-init``).

    python benchmarks/bench_clean_lattice.py --runs 10 --jobs 2 --out-run runs/E3_lattice
    python benchmarks/bench_clean_lattice.py --hybrid --runs 10 --jobs 2 --out-run runs/E3_hybrid
    python benchmarks/bench_clean_lattice.py --experiment E6 --hybrid --runs 10 --jobs 2
    python benchmarks/bench_clean_lattice.py --experiment E6 --hybrid --option-q-init -25 --runs 30 --jobs 2
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from polhom_logic._io import atomic_write_text
from polhom_logic.abstraction import load_skill, save_skill
from polhom_logic.experiments import clean

sys.path.insert(0, str(Path(__file__).parent))
import bench_clean_options  # noqa: E402
from bench_clean_options import measure  # noqa: E402


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--rollouts", type=int, default=5, help="runs of each option from each available start")
    ap.add_argument("--experiment", choices=["E3", "E6"], default="E3")
    ap.add_argument("--out-run", default=None, help="where the run with the lattice is written (default runs/E3_lattice)")
    ap.add_argument("--hybrid", action="store_true",
                    help="start where the lattice's top node decides, go on by the whole lattice (run_clean(option_start='top'))")
    ap.add_argument("--option-q-init", type=float, default=None,
                    help="the options' initial value (as `polhom run --option-q-init`; -25, the floor: tried only by exploration draws)")
    ap.add_argument("--out", default=None, help="default benchmarks/results/clean_lattice[_e6][_hybrid][_floor].json")
    a = ap.parse_args(argv)
    tag = ("" if a.experiment == "E3" else "_e6") + ("_hybrid" if a.hybrid else "") + ("" if a.option_q_init is None else "_floor")
    a.out = a.out or str(Path(__file__).parent / "results" / f"clean_lattice{tag}.json")
    a.out_run = a.out_run or f"runs/{a.experiment}_lattice{tag.replace('_e6', '')}"
    shipped, lattice_of = clean._abstract, clean._abstract_lattice
    singles = {}

    def lattice(graphs, grammar, eps, seed, trajectories, max_states):
        """The lattice, and the shipped skill (one general policy) from the same policies, kept to compare."""
        single = shipped(graphs, grammar, eps, seed, trajectories, max_states)[0].general
        singles[frozenset(m.name for m in single.mappings)] = single
        return lattice_of(graphs, grammar, eps, seed, trajectories, max_states)

    # --hybrid: the experiment's own option_start="top" (its lattice step wrapped to keep the single policy too);
    # otherwise the lattice takes the single general policy's place, its options starting wherever it decides
    if a.hybrid:
        clean._abstract_lattice = lattice
    else:
        clean._abstract = lattice
    try:
        r = clean.run_clean(a.out_run, experiment=a.experiment, runs=a.runs, jobs=a.jobs, progress=False,
                            option_q_init=a.option_q_init, option_start="top" if a.hybrid else "any")
    finally:
        clean._abstract, clean._abstract_lattice = shipped, lattice_of
    mine = measure(Path(a.out_run), a.experiment, a.rollouts, 0)       # the options the run offered (its option_start)
    result = {"experiment": a.experiment, "runs": a.runs, "hybrid": a.hybrid, "option_q_init": a.option_q_init, "summary": r["worlds"],
              "seconds": r["seconds"], "lattice": mine}
    # the shipped skills (one general policy each) from the same policies, measured the same way
    folder = Path(a.out_run) / "shipped"
    (folder / "general").mkdir(parents=True, exist_ok=True)
    for f in sorted(Path(a.out_run, "general").glob("*.json")):
        if f.stem in bench_clean_options.KINDS:
            key = frozenset(m.name for m in load_skill(f).mappings)
            save_skill(singles[key], folder / "general" / f.name)
    result["shipped"] = measure(folder, a.experiment, a.rollouts, 0)
    for name in ("lattice", "shipped"):
        c = result[name]["coverage"]
        for skill, d in result[name]["skills"].items():
            print(f"{name} {skill}: available at {100 * c['available_share']:.1f}% of the live states, optimal at "
                  f"{100 * c['optimal_where_available']:.1f}% of those, {100 * c['optimal_path_covered']:.1f}% of the "
                  f"optimal path; arrives from {100 * d['shares']['arrived']:.1f}% of {d['available_starts']} starts "
                  f"({100 * d['deterministic_arrived']:.1f}% without slips)")
    atomic_write_text(Path(a.out), json.dumps(result, indent=1) + "\n")
    return result


if __name__ == "__main__":
    main()
