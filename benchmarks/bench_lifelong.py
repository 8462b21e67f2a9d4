"""Run a shipped curriculum over several draws of its generated worlds and summarise them.

Each draw is ``polhom lifelong NAME --world-shift K`` (K = 0, 100, 200, ...: every generated
world's seed shifted by K) in its own process, ``--jobs`` at a time. Prints one line per
draw and the ratio of cumulative primitive steps to 90% of the optimal return, lifelong
agent over no memory (target <= 1/3 for the default curriculum), and, where the curriculum
builds a second-level skill, its cleaning tasks' steps with it over those with the first
level only; writes
``benchmarks/results/lifelong_NAME.json``.

    python benchmarks/bench_lifelong.py [--curriculum default] [--draws 10] [--jobs 2] [--action-set all]

``--action-set all`` runs the curriculum with every stored skill offered instead of those
action-set control chooses (its ``action_set`` key); the JSON is then
``lifelong_NAME_all.json``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from polhom_logic._io import atomic_write_text
from polhom_logic.experiments.lifelong import shipped_curriculum


def _draw(name: str, shift: int, root: Path) -> dict:
    out, store = root / f"out_{shift}", root / f"store_{shift}"
    tic = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "polhom_logic.cli", "lifelong", name, "--world-shift", str(shift),
                          "--store", str(store), "--out", str(out)], capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"draw {shift} failed:\n{run.stderr[-3000:]}")
    r = json.loads((out / "results.json").read_text())
    kinds = {}
    for t in r["tasks"]:
        k = kinds.setdefault(t["kind"], [0, 0])
        k[0] += t["steps_to_90"] if t["steps_to_90"] is not None else t["budget"]
        k[1] += t["steps_to_90_no_memory"] if t["steps_to_90_no_memory"] is not None else t["budget"]
    return {"world_shift": shift, "ratio": r["ratio"], "cumulative_steps_to_90": r["cumulative_steps_to_90"],
            "cumulative_steps_to_90_no_memory": r["cumulative_steps_to_90_no_memory"],
            "never_reached": r["never_reached"], "store_max": max(r["store_sizes"]), "store_end": r["store"],
            "ratio_by_kind": {k: a / b for k, (a, b) in kinds.items() if b},
            "action_sets": [t["action_set"] for t in r["tasks"]],
            # per task (a task that never reached 90% counts its budget), for figures over part of the curriculum
            "steps_to_90": [t["steps_to_90"] if t["steps_to_90"] is not None else t["budget"] for t in r["tasks"]],
            "steps_to_90_no_memory": [t["steps_to_90_no_memory"] if t["steps_to_90_no_memory"] is not None
                                      else t["budget"] for t in r["tasks"]],
            "second_level": r.get("second_level"),      # tasks offered a second-level skill: with it / first level only
            "second_level_tasks": [{"index": t["index"], "floors": t.get("floors"), "steps_to_90": t["steps_to_90"],
                                    "steps_to_90_first_level": t["steps_to_90_first_level"], "budget": t["budget"],
                                    "calls": t.get("second_level_calls")}
                                   for t in r["tasks"] if t.get("second_level")],
            "seconds": round(time.perf_counter() - tic, 2)}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--curriculum", default="default")
    ap.add_argument("--draws", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--action-set", choices=("utility", "all"), default=None)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    label = args.curriculum + (f"_{args.action_set}" if args.action_set else "")
    with tempfile.TemporaryDirectory() as tmp, ThreadPoolExecutor(args.jobs) as pool:
        name = args.curriculum
        if args.action_set:        # the shipped curriculum with its action_set key set
            text = shipped_curriculum(args.curriculum).text
            head, sep, tasks = text.partition("[[task]]")
            name = str(Path(tmp) / f"{label}.toml")
            Path(name).write_text("\n".join(l for l in head.splitlines() if not l.startswith("action_set"))
                                  + f'\naction_set = "{args.action_set}"\n\n' + sep + tasks)
        draws = list(pool.map(lambda k: _draw(name, 100 * k, Path(tmp)), range(args.draws)))
    for d in draws:
        print(f"world shift {d['world_shift']}: ratio {d['ratio']:.3f} ({d['cumulative_steps_to_90']:,} / "
              f"{d['cumulative_steps_to_90_no_memory']:,}); by kind "
              + ", ".join(f"{k} {v:.2f}" for k, v in d["ratio_by_kind"].items())
              + f"; store at most {d['store_max']}; {d['seconds']:.0f} s"
              + (f"; second level on tasks {d['second_level']['tasks']}: {d['second_level']['ratio']:.3f} of the first "
                 "level's steps" if (d["second_level"] or {}).get("ratio") is not None else ""))
    ratios = [d["ratio"] for d in draws]
    seconds = [d["second_level"]["ratio"] for d in draws if (d["second_level"] or {}).get("ratio") is not None]
    out = {"command": f"polhom lifelong {args.curriculum}{' (action_set = ' + args.action_set + ')' if args.action_set else ''} --world-shift K --store S --out O ({args.jobs} draws at a time)",
           "draws": draws, "mean_ratio": sum(ratios) / len(ratios), "min_ratio": min(ratios), "max_ratio": max(ratios)}
    if seconds:
        out["second_level"] = {"draws": len(seconds), "mean_ratio": sum(seconds) / len(seconds), "min_ratio": min(seconds),
                               "max_ratio": max(seconds)}
    print(f"{label}: ratio {out['min_ratio']:.3f}-{out['max_ratio']:.3f}, mean {out['mean_ratio']:.3f} over {len(draws)} draws"
          + (f"; second level over first level {min(seconds):.3f}-{max(seconds):.3f}, mean "
             f"{out['second_level']['mean_ratio']:.3f} over {len(seconds)} draws" if seconds else ""))
    path = Path(args.out or Path(__file__).parent / "results" / f"lifelong_{label}.json")
    atomic_write_text(path, json.dumps(out, indent=1) + "\n")
    return out


if __name__ == "__main__":
    main()
