"""How often a skill's options reach their goal, from every state where they are available.

For each novel world and each door, the skill's option for that door is run
``--repeats`` times from every state where it is available (stochastic worlds: 80/20
outcomes, seeded) and the share of runs that end at the door is printed — once with the
termination rule of the library (a state may be visited ``SLIP_VISITS`` times in a
stochastic world) and once with the old rule (the option ends on the first repeated
state), side by side. Writes ``benchmarks/results/options.json``.

    polhom run E2 --runs 1 --out out/e2
    python benchmarks/bench_options.py --skill out/e2/general/reach_door.json
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from polhom_logic._io import atomic_write_text
from polhom_logic.abstraction import load_skill
from polhom_logic.domain import GridWorld, ReachDoor, load_map
from polhom_logic.experiments.reuse import E1_NOVEL
from polhom_logic.kernels import SLIP_VISITS
from polhom_logic.reuse import general_options, options as options_module, run_option


def reach_rate(world, opt, repeats: int, seed: int) -> tuple[float, float]:
    """(share of runs that arrive, mean steps of those that do)."""
    rng = np.random.default_rng(seed)
    arrived, steps = 0, []
    starts = np.flatnonzero(opt.available)
    for s in starts:
        for _ in range(repeats):
            s2, _, tau, _ = run_option(world, opt, int(s), 0.99, rng)
            if opt.arrived[s2]:
                arrived += 1
                steps.append(tau)
    n = len(starts) * repeats
    return (arrived / n if n else float("nan")), (float(np.mean(steps)) if steps else float("nan"))


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skill", required=True, help="a skill file (e.g. E2's general/reach_door.json)")
    ap.add_argument("--worlds", nargs="*", default=list(E1_NOVEL))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--deterministic", action="store_true", help="run the options in deterministic worlds")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "options.json"))
    args = ap.parse_args(argv)
    skill = load_skill(args.skill)
    rows = []
    tic = time.perf_counter()
    for wname in args.worlds:
        grid = load_map(wname)
        goal = grid.goal_door if grid.goal_door is not None else 0        # a generated map names no goal door
        world = GridWorld(grid, ReachDoor(goal=goal), stochastic=not args.deterministic)
        for opt in general_options(skill, world, name="skill"):
            row = {"world": wname, "option": opt.name, "available": int(opt.available.sum())}
            for label, limit in (("now", SLIP_VISITS), ("first_repeat", 1)):
                options_module.SLIP_VISITS = limit
                try:
                    row[f"reach_{label}"], row[f"steps_{label}"] = reach_rate(world, opt, args.repeats, args.seed)
                finally:
                    options_module.SLIP_VISITS = SLIP_VISITS
            rows.append(row)
            print(f"{wname:24s} {opt.name:10s} available {row['available']:5d}  reach {100 * row['reach_now']:5.1f}% "
                  f"(ending on the first repeat: {100 * row['reach_first_repeat']:5.1f}%)  mean steps {row['steps_now']:.1f}")
    out = {"skill": args.skill, "stochastic": not args.deterministic, "repeats": args.repeats, "slip_visits": SLIP_VISITS,
           "rows": rows, "seconds": round(time.perf_counter() - tic, 2),
           "mean_reach_now": float(np.mean([r["reach_now"] for r in rows])),
           "mean_reach_first_repeat": float(np.mean([r["reach_first_repeat"] for r in rows]))}
    print(f"mean reach {100 * out['mean_reach_now']:.1f}% (ending on the first repeat: {100 * out['mean_reach_first_repeat']:.1f}%)")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(Path(args.out), json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
