"""What classifiers of the door grammar's features, fitted on E1's training policies, reach in E1's novel worlds.

The E1 lattice's options take an optimal action at 88.6% of the states of the three novel
worlds where they are available (``bench_safe_lattice.py``; the target is 98%). This
benchmark asks how much of that is the lattice and how much the features: it fits
general-purpose classifiers (scikit-learn) on every live state of E1's training worlds and
doors — the door grammar's features of ``(s, G)`` in, an optimal action out (value
iteration; among tied actions the one optimal most often over the training states) — and
counts where their choice is optimal on every live state of every door of the novel worlds.

It also sorts the novel states by what the training says of their feature row: never seen;
seen, but the training states with that row have no common optimal action (no skill the
verifier accepts decides it); seen, and every action optimal at all of them is wrong here
(any such skill errs or must not be available there); seen, and one of them is right.
Writes ``benchmarks/results/e1_distill.json``.

    python benchmarks/bench_e1_distill.py
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from sklearn.ensemble import ExtraTreesClassifier, RandomForestClassifier
from sklearn.neighbors import KNeighborsClassifier
from sklearn.tree import DecisionTreeClassifier

from polhom_logic._io import atomic_write_text
from polhom_logic.domain import GridWorld, ReachDoor, load_map
from polhom_logic.experiments.reuse import E1_NOVEL, E1_TRAINING
from polhom_logic.features import FeatureSpace, observations
from polhom_logic.learning import value_iteration
from polhom_logic.reuse import bindings


def door_tasks(worlds) -> list[tuple[dict, np.ndarray]]:
    """Per (world, door): the observations of (s, G) and the optimal actions (ties within 1e-9), live states only."""
    out = []
    for name, doors in worlds:
        for d in doors:
            world = GridWorld(load_map(name), ReachDoor(goal=d))
            q = value_iteration(world).q
            live = ~world.goal_mask
            G = next(g for g in bindings(world, "door") if g["index"] == d)
            obs = observations(world.attributes, G)
            out.append(({k: np.asarray(v)[live] for k, v in obs.items()}, (q >= q.max(axis=1, keepdims=True) - 1e-9)[live]))
    return out


def what_training_says(X_train, opt_train, X_novel, opt_novel) -> dict:
    """Novel states by what the training's states with the same feature row allow (see the module docstring)."""
    common: dict = {}
    for row, opt in zip(X_train, opt_train):
        key = row.tobytes()
        common[key] = common.get(key, np.ones(len(opt), dtype=bool)) & opt
    out = {"unseen": 0, "conflicting": 0, "forced_wrong": 0, "consistent_right": 0}
    for row, opt in zip(X_novel, opt_novel):
        c = common.get(row.tobytes())
        out["unseen" if c is None else "conflicting" if not c.any() else
            "forced_wrong" if not (c & opt).any() else "consistent_right"] += 1
    out["training_rows"] = len(common)
    out["training_rows_conflicting"] = int(sum(not c.any() for c in common.values()))
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "e1_distill.json"))
    args = ap.parse_args(argv)
    tic = time.perf_counter()
    train = door_tasks(E1_TRAINING)
    novel = door_tasks([(w, range(len(load_map(w).doors))) for w in E1_NOVEL])
    space = FeatureSpace("door").fit({k: np.concatenate([o[k] for o, _ in train]) for k in train[0][0]})
    X_train = np.vstack([space.transform(o) for o, _ in train])
    opt_train = np.vstack([opt for _, opt in train])
    X_novel = np.vstack([space.transform(o) for o, _ in novel])
    opt_novel = np.vstack([opt for _, opt in novel])
    prefer = np.argsort(-opt_train.sum(axis=0), kind="stable")
    y = np.array([next(a for a in prefer if row[a]) for row in opt_train])
    learners = {"tree": DecisionTreeClassifier(random_state=args.seed),
                "tree, depth 8": DecisionTreeClassifier(max_depth=8, random_state=args.seed),
                "random forest": RandomForestClassifier(300, random_state=args.seed),
                "extra trees": ExtraTreesClassifier(300, random_state=args.seed),
                "1 nearest neighbour": KNeighborsClassifier(1)}
    out = {"features": [f.name for f in space.features_], "training_states": len(X_train), "novel_states": len(X_novel),
           "learners": {}}
    for name, clf in learners.items():
        clf.fit(X_train, y)
        on_train = opt_train[np.arange(len(y)), clf.predict(X_train)].mean()
        on_novel = opt_novel[np.arange(len(X_novel)), clf.predict(X_novel)].mean()
        out["learners"][name] = {"optimal_training": round(float(on_train), 4), "optimal_novel": round(float(on_novel), 4)}
        print(f"{name:20s} optimal at {on_train:.1%} of the training states, {on_novel:.1%} of the novel worlds' states")
    out["novel_rows"] = what_training_says(X_train, opt_train, X_novel, opt_novel)
    n = out["novel_states"]
    print(f"{len(out['features'])} features; of {n} novel states: " + ", ".join(
        f"{k.replace('_', ' ')} {v} ({v / n:.1%})" for k, v in out["novel_rows"].items() if not k.startswith("training")))
    out["seconds"] = round(time.perf_counter() - tic, 2)
    out["python"] = sys.version.split()[0]
    atomic_write_text(Path(args.out), json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}")
    return out


if __name__ == "__main__":
    main()
