"""Where E3's REACH DOOR options land when a slip takes them out of their rules, and why no rule holds there.

For each skill of ``polhom run E3`` output folders (``RUN/general/reach_door.json`` and the
training policies in ``RUN/policies``), every option of ``e3_clean_rooms`` is run
``--rollouts`` times from every start where it is available (80/20 slips, seeded, as
``bench_clean_options.py`` does). Each run that ends because a slip took it to a state
where none of its rules holds is classified by that state's feature row (the skill's
grammar, under the option's goal binding):

* ``seen_unmapped`` — some training policy has a state with the same row, but the search
  mapped none of them to an abstract state (the common subgraph stops short of it);
* ``seen_mapped`` — a training state with that row is mapped, yet no rule holds here
  (a rule that does not carry);
* ``unseen`` — no training state has that row.

For the commonest rows it lists the training policies holding the row and the actions
they take there: where those disagree (a 180° turn left or right), no abstract state can
hold for every policy. Writes ``benchmarks/results/slip_exits.json``.

    polhom run E3 --runs 1 --steps 100000 --out runs/E3
    polhom run E3 --runs 1 --steps 100000 --source optimal --out runs/E3_optimal
    python benchmarks/bench_slip_exits.py runs/E3 runs/E3_optimal [--rollouts 20]
"""

from __future__ import annotations

import argparse
import collections
import json
import time
from pathlib import Path

import numpy as np

from bench_clean_options import classify
from polhom_logic._io import atomic_write_text
from polhom_logic.abstraction import load_skill
from polhom_logic.abstraction.base import prepare
from polhom_logic.domain import CleanRooms, GridWorld, load_map
from polhom_logic.experiments.clean import offered_options
from polhom_logic.features import FeatureSpace, observations
from polhom_logic.policy import load_policy
from polhom_logic.reuse import bindings

SHOWN = ("ADFG", "DTF", "DTR")      # the door grammar's distance and the door's place ahead and to the right


def training_rows(skill, bases, space) -> dict:
    """Feature row (bytes) -> [(policy, mapped?, actions)] over every live training state."""
    rows: dict = {}
    for b in bases:
        h = next(m.h for m in skill.mappings if m.name == b.name)
        X = space.transform(b.observations)
        for s in np.flatnonzero(~b.terminal):
            rows.setdefault(X[s].tobytes(), []).append((b.name, int(s) in h, tuple(sorted(b.actions[s]))))
    return rows


def measure(run: Path, rollouts: int, seed: int, top: int = 8) -> dict:
    skill = load_skill(run / "general" / "reach_door.json")
    bases = prepare([load_policy(p) for p in sorted((run / "policies").glob("*.json"))])
    space = FeatureSpace(skill.grammar).fit({k: np.concatenate([b.observations[k] for b in bases])
                                              for k in bases[0].observations})
    rows = training_rows(skill, bases, space)
    world = GridWorld(load_map("e3_clean_rooms"), CleanRooms(colours=("blue", "red")), stochastic=True)
    rng = np.random.default_rng(seed)
    ends = collections.Counter()
    kinds = collections.Counter()
    runs = arrived = 0
    for opt, goal in zip(offered_options(skill, world, name="reach_door", kind="door"), bindings(world, "door")):
        X = space.transform(observations(world.attributes, goal))
        for s in np.flatnonzero(opt.available & ~opt.arrived):
            for _ in range(rollouts):
                path: list = []
                how, slipped = classify(world, opt, int(s), rng, path)
                runs += 1
                arrived += how.startswith("arrived")
                if how != "left_rules" or not slipped:
                    continue
                key = X[path[-1][3]].tobytes()
                held = rows.get(key)
                kind = "unseen" if held is None else "seen_mapped" if any(m for _, m, _ in held) else "seen_unmapped"
                kinds[kind] += 1
                ends[key] += 1
    col = {n: j for j, n in enumerate(space.names_)}
    common = []
    for key, n in ends.most_common(top):
        x = np.frombuffer(key, dtype=np.float64)
        held = rows.get(key, [])
        common.append({"runs": n, "features": {f: float(x[col[f]]) for f in SHOWN if f in col},
                       "training_states": dict(collections.Counter(p for p, _, _ in held)),
                       "actions": {" / ".join(a): c for a, c in collections.Counter(a for _, _, a in held).items()}})
    exits = sum(kinds.values())
    return {"run": str(run), "source": json.loads((run / "results.json").read_text()).get("source"),
            "abstract_states": len(skill.states), "runs": runs, "arrived": arrived / max(1, runs),
            "left_rules_after_slip": exits / max(1, runs),
            "exits": {k: kinds[k] / max(1, exits) for k in ("seen_unmapped", "seen_mapped", "unseen")},
            "commonest_exit_rows": common}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="output folders of polhom run E3")
    ap.add_argument("--rollouts", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "slip_exits.json"))
    a = ap.parse_args(argv)
    result = {"rollouts": a.rollouts, "seed": a.seed, "skills": []}
    for run in a.runs:
        tic = time.perf_counter()
        r = measure(Path(run), a.rollouts, a.seed)
        r["seconds"] = round(time.perf_counter() - tic, 1)
        result["skills"].append(r)
        e = r["exits"]
        print(f"{run} ({r['source']} policies, {r['abstract_states']} abstract states): {r['runs']} runs, arrived "
              f"{100 * r['arrived']:.1f}%, left the rules after a slip {100 * r['left_rules_after_slip']:.1f}%; of those "
              f"exits {100 * e['seen_unmapped']:.1f}% on a row training states have but none is mapped, "
              f"{100 * e['seen_mapped']:.1f}% on a mapped row, {100 * e['unseen']:.1f}% on a row no training state has")
        for c in r["commonest_exit_rows"][:4]:
            print(f"  {c['runs']} runs end at {c['features']}: training states {c['training_states'] or 'none'}, "
                  f"actions {c['actions'] or '-'}")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(Path(a.out), json.dumps(result, indent=1))
    return result


if __name__ == "__main__":
    main()
