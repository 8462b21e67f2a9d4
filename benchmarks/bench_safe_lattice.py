"""How often a skill's options take an optimal action where they are available, in training and novel worlds.

For every world and door, the skill's option for that door (``general_options``: the most
general lattice node whose rule holds decides) is compared with value iteration of the
world's REACH DOOR task: at each state where the option is available, is the action it
takes optimal (ties within 1e-9 counted as optimal)? Each count is also split by the
lattice node whose rule decided. Training worlds are the E1 worlds with
their training doors; novel worlds every door of E1's three novel worlds. Coverage on maps
2x and 4x the training size is reported too (generated worlds of 2 and 4 rooms, seeded):
the share of live states where the option is available, and its optimal share there.
Writes ``benchmarks/results/safe_lattice.json``.

    polhom run E1 --runs 1 --out out/e1
    python benchmarks/bench_safe_lattice.py --skill out/e1/general/reach_door.json [--label after]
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
from polhom_logic.domain.grid.generate import generate_map
from polhom_logic.experiments.reuse import E1_NOVEL, E1_TRAINING
from polhom_logic.learning import value_iteration
from polhom_logic.reuse import bindings, general_options
from polhom_logic.reuse.options import _decisions


def optimal_share(skill, world_name, doors, grid=None) -> list[dict]:
    """Per door: available states, those where the option's action is optimal, and the live states."""
    grid = load_map(world_name) if grid is None else grid
    rows = []
    owner = skill.decision_nodes
    for d in doors:
        world = GridWorld(grid, ReachDoor(goal=d))
        q = value_iteration(world).q
        best = q.max(axis=1, keepdims=True)
        optimal = q >= best - 1e-9
        G = next(g for g in bindings(world, "door") if g["index"] == d)
        opt = general_options(skill, world, goals=[G])[0]
        avail = np.flatnonzero(opt.available)
        right = optimal[avail, opt.action[avail]]
        live = int((~world.goal_mask).sum())
        first, _ = _decisions(skill, world.attributes, G)
        by_node: dict = {}
        for s, r in zip(avail, right):
            c = by_node.setdefault(owner[first[s]], [0, 0])
            c[0] += int(r)
            c[1] += 1
        rows.append({"world": world_name, "door": d, "available": int(len(avail)), "optimal": int(right.sum()),
                     "live": live, "by_node": by_node})
    return rows


def _total(rows) -> dict:
    nodes: dict = {}
    for r in rows:
        for n, (o, a) in r["by_node"].items():
            c = nodes.setdefault(n, [0, 0])
            c[0] += o
            c[1] += a
    a = sum(r["available"] for r in rows)
    o = sum(r["optimal"] for r in rows)
    live = sum(r["live"] for r in rows)
    return {"available": a, "optimal": o, "live": live, "optimal_share": o / a if a else None,
            "availability": a / live if live else None, "by_node": nodes}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skill", required=True, help="a skill file (E1's general/reach_door.json)")
    ap.add_argument("--label", default="", help="a name for this measurement in the JSON (e.g. before, after)")
    ap.add_argument("--larger", type=int, default=3, help="generated worlds per size for the 2x/4x coverage (0: none)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "safe_lattice.json"))
    args = ap.parse_args(argv)
    skill = load_skill(args.skill)
    tic = time.perf_counter()
    training = [r for w, doors in E1_TRAINING for r in optimal_share(skill, w, doors)]
    novel = [r for w in E1_NOVEL for r in optimal_share(skill, w, range(len(load_map(w).doors)))]
    larger = {}
    for scale, (size, rooms) in ({"2x": ((34, 34), 4), "4x": ((68, 68), 8)} if args.larger > 0 else {}).items():
        rows = []
        for seed in range(args.larger):
            grid = generate_map(seed=seed, rooms=rooms, size=size)
            rows += optimal_share(skill, f"generated_{scale}_{seed}", range(len(grid.doors)), grid=grid)
        larger[scale] = {"rows": rows, **_total(rows)}
    out = {"label": args.label, "skill": args.skill, "nodes": len(skill.levels) + 1,
           "abstract_states": len(skill.decision_states),
           "training": {"rows": training, **_total(training)}, "novel": {"rows": novel, **_total(novel)},
           "larger": larger, "seconds": round(time.perf_counter() - tic, 2)}
    for part in ("training", "novel"):
        t = out[part]
        print(f"{part}: optimal at {t['optimal']}/{t['available']} available states ({t['optimal_share']:.1%}); "
              f"available at {t['availability']:.1%} of live states")
        for r in t["rows"]:
            print(f"  {r['world']} door {r['door']}: {r['optimal']}/{r['available']}")
        print("  deciding node: " + ", ".join(f"{n} {o}/{a}" for n, (o, a) in t["by_node"].items()))
    for scale, t in larger.items():
        share = f"{t['optimal_share']:.1%}" if t["optimal_share"] is not None else "-"
        print(f"{scale} maps ({args.larger} generated): available at {t['availability']:.1%} of live states, "
              f"optimal at {share} of those")
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    old = json.loads(path.read_text()) if path.exists() else {}
    old[args.label or "latest"] = out
    atomic_write_text(path, json.dumps(old, indent=1))
    return out


if __name__ == "__main__":
    main()
