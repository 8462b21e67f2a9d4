"""Time reading a skill file: the schema check, the rule set, the whole ``load_skill``.

Abstracts the lattice of the five E1 REACH DOOR policies (as ``bench_lattice.py`` does) and
writes it as a skill file, or reads the skill files given. For each file it reports the
first ``load_skill`` in a fresh process (what ``polhom inspect`` or a first call pays) and,
in this process, the best of ``--repeats`` of: the JSON Schema check alone, the rule set
alone, and the whole load (a skill read again, as the lifelong agent reads its store
before every task). Writes ``benchmarks/results/load.json``.

    python benchmarks/bench_load.py [--repeats 5] [SKILL.json ...]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from polhom_logic._io import atomic_write_text
from polhom_logic._io import validate_schema
from polhom_logic.abstraction import load_skill, save_skill
from polhom_logic.exceptions import SkillFormatError
from polhom_logic.rules.io import ruleset_from_json

_FIRST = ("import sys, time; t = time.perf_counter(); from polhom_logic.abstraction import load_skill; "
          "i = time.perf_counter(); load_skill(sys.argv[1]); print(time.perf_counter() - i)")


def _best(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        tic = time.perf_counter()
        fn()
        times.append(time.perf_counter() - tic)
    return min(times)


def _e1_lattice(folder: Path) -> Path:
    from polhom_logic.abstraction import prepare
    from polhom_logic.experiments.common import learn_policies
    from polhom_logic.experiments.reuse import reach_door_specs
    from polhom_logic.utility import abstract_lattice

    graphs, _ = learn_policies(reach_door_specs(False), seed=0, jobs=1)
    path = folder / "e1_lattice.json"
    save_skill(abstract_lattice(prepare(graphs), seed=0).general, path)
    return path


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("skills", nargs="*", help="skill files (default: the E1 lattice, abstracted here)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "load.json"))
    args = ap.parse_args(argv)
    tmp = tempfile.TemporaryDirectory()
    files = [Path(p) for p in args.skills] or [_e1_lattice(Path(tmp.name))]
    rows = []
    for path in files:
        doc = json.loads(path.read_text(encoding="utf-8"))
        first = float(subprocess.run([sys.executable, "-c", _FIRST, str(path.resolve())], check=True,
                                     capture_output=True, text=True, cwd=tmp.name).stdout.strip())   # not this folder's
        load_skill(path)              # warm this process (imports, compiled validators)
        row = {"file": path.name, "kilobytes": round(path.stat().st_size / 1024, 1), "first_load_fresh_process": first,
               "schema_check": _best(lambda: validate_schema(doc, "skill", SkillFormatError, path), args.repeats),
               "rule_set": _best(lambda: ruleset_from_json(doc["rules"], source=str(path), root="$.rules"), args.repeats),
               "load_again": _best(lambda: load_skill(path), args.repeats)}
        rows.append(row)
        print(f"{row['file']} ({row['kilobytes']:,} KB): first load in a fresh process {first:.3f} s; in this process, "
              f"best of {args.repeats}: schema check {row['schema_check']:.4f} s, rule set {row['rule_set']:.4f} s, "
              f"whole load {row['load_again']:.4f} s")
    out = {"repeats": args.repeats, "files": rows}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(Path(args.out), json.dumps(out, indent=1))
    tmp.cleanup()
    return out


if __name__ == "__main__":
    main()
