"""Figures of the pipeline on MDPs that are not grid worlds: Taxi navigation and FrozenLake lakes.

Runs ``examples/taxi_navigation.py`` (four landmark policies of Gymnasium's Taxi, a
lattice, its options on Taxi's map and on a 10x10 Taxi-style map, reuse there over 30
runs a side) and ``examples/frozenlake_skill.py`` deterministic and slippery (a skill from
four generated 8x8 lakes, run on ten unseen ones, reuse on three over 30 runs a side), with
the time each took. Writes ``benchmarks/results/own_mdp.json``.

    python benchmarks/bench_own_mdp.py [--runs 30]
"""

from __future__ import annotations

import argparse
from polhom_logic._io import atomic_write_text
import json
import runpy
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _example(name: str, argv: list[str]) -> dict:
    mod = runpy.run_path(str(ROOT / "examples" / name))
    tic = time.perf_counter()
    figures = mod["main"](argv)
    figures["seconds"] = round(time.perf_counter() - tic, 2)
    return figures


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=30)
    args = ap.parse_args(argv)
    runs = ["--runs", str(args.runs)]
    out = {"taxi": _example("taxi_navigation.py", runs),
           "frozenlake": _example("frozenlake_skill.py", runs),
           "frozenlake_slippery": _example("frozenlake_skill.py", runs + ["--slippery", "--steps", "100000"]),
           "python": sys.version.split()[0]}
    path = ROOT / "benchmarks" / "results" / "own_mdp.json"
    atomic_write_text(path, json.dumps(out, indent=1, default=str) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
