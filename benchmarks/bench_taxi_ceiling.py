"""How far any memoryless navigate skill can reach on the Taxi example's 10x10 maps, given the 5x5 evidence.

``examples/taxi_navigation.py`` abstracts a navigate skill from four landmark policies of
Taxi's 5x5 map and runs it on a 10x10 map with other walls. This benchmark asks what the
*class* of such skills allows, apart from how the abstraction picks one:

* a skill that decides by an observation ``φ(s, G)`` takes, at every observation the 5x5
  training pins, one of the actions optimal at *every* training (landmark, state) pair
  with that observation (else a training decision is wrong and the verifier rejects it);
* the other observations are free. A hill climb (seeded restarts, one entry at a time)
  picks their actions, and the pinned entries' among their optimal ones, to maximise the
  share of the 10x10's (landmark, state) pairs from which the skill arrives. Tuned on the
  10x10 map itself, it is an *estimate from below* of the class's best, not a bound.

Two observations: the signs of the rows and columns to travel with the four
``blocked_<move>`` walls (what ``grammar/taxi.grammar``'s sign and wall features see), and
the same with two more bits, whether the wall in the goal's column direction ends north or
south of the taxi along its column. For comparison: the shipped lattice (the example's
figure), the lattice with the two bits added to the grammar, a scikit-learn tree fitted on
the training's pinned observations, and a hand-written "horizontal first, round walls
towards the goal row" policy. Maps: the example's 10x10 and
Taxi's own map drawn at twice its size. Writes ``benchmarks/results/taxi_ceiling.json``.

    python benchmarks/bench_taxi_ceiling.py [--restarts 30] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import runpy
import sys
from pathlib import Path

import numpy as np

from polhom_logic._io import atomic_write_text
from polhom_logic.features.grammar import load_grammar, parse_grammar
from polhom_logic.learning import value_iteration
from polhom_logic.utility import abstract_lattice

ROOT = Path(__file__).resolve().parents[1]
EX = runpy.run_path(str(ROOT / "examples" / "taxi_navigation.py"))

TAXI_SCALED = EX["TAXI_DOUBLED"]    # Taxi's 5x5 map at twice its size (the example's)

#: The two bits of the wider observation, as grammar attributes.
OPENINGS = """
attribute EON : bool = east_opens_north  "along the column northwards, a cell with no wall east"
attribute EOS : bool = east_opens_south  "along the column southwards, a cell with no wall east"
attribute WON : bool = west_opens_north  "along the column northwards, a cell with no wall west"
attribute WOS : bool = west_opens_south  "along the column southwards, a cell with no wall west"
"""


def openings(mdp) -> dict:
    """``<wall>_opens_<along>``: 1 where following ``along`` from the state reaches a cell ``wall`` does not block."""
    at, nxt = mdp.attributes, mdp.next_state[:, :, 0]
    move = {m: i for i, m in enumerate(mdp.action_names)}
    out = {}
    for wall in ("east", "west"):
        blocked = at[f"blocked_{wall}"].astype(bool)
        for along in ("north", "south"):
            col = np.zeros(mdp.n_states, dtype=np.int64)
            for s in range(mdp.n_states):
                cur, seen = s, set()
                while cur not in seen and blocked[cur]:
                    seen.add(cur)
                    cur = int(nxt[cur, move[along.upper()]])
                col[s] = not blocked[cur]
            out[f"{wall}_opens_{along}"] = col
    return out


def observe(mdp, goals, wide: bool) -> tuple[np.ndarray, list]:
    """Per (goal, state), the observation as a tuple; the first the signs and walls, ``wide`` adds the two bits."""
    at = mdp.attributes
    extra = openings(mdp) if wide else None
    obs = []
    for g in goals:
        dr, dc = g["taxi_row"] - at["taxi_row"], g["taxi_col"] - at["taxi_col"]
        cols = [np.sign(dr), np.sign(dc)] + [at[f"blocked_{m}"] for m in ("north", "south", "east", "west")]
        if wide:
            east = dc > 0
            cols += [np.where(dc == 0, 0, np.where(east, extra["east_opens_north"], extra["west_opens_north"])),
                     np.where(dc == 0, 0, np.where(east, extra["east_opens_south"], extra["west_opens_south"]))]
        obs.append([tuple(int(v) for v in row) for row in np.stack(cols, axis=1)])
    return obs


def goal_states(mdp, goals) -> list[int]:
    """The state each goal binding holds at (the MDP's own goal mask, not the map's row-major layout)."""
    return [int(np.flatnonzero(mdp.with_goal(g).goal_mask)[0]) for g in goals]


def pins(mdp, goals, obs) -> dict:
    """Observation → the actions optimal at every training pair with it (empty: the pairs conflict)."""
    out = {}
    for g, o, gs in zip(goals, obs, goal_states(mdp, goals)):
        q = value_iteration(mdp.with_goal(g)).q
        best = np.isclose(q, q.max(axis=1, keepdims=True), atol=1e-9)
        for s, key in enumerate(o):
            if s != gs:
                out[key] = out.get(key, np.ones(mdp.n_actions, dtype=bool)) & best[s]
    return out


def arrivals(mdp, goals, decide) -> tuple[int, int]:
    """Pairs from which following ``decide(goal index, state) -> action`` reaches the goal, and all pairs."""
    nxt = mdp.next_state[:, :, 0]
    S = mdp.n_states
    reached = 0
    for k, gs in enumerate(goal_states(mdp, goals)):
        step = nxt[np.arange(S), [decide(k, s) for s in range(S)]]
        cur = np.arange(S)
        for _ in range(S):
            cur = np.where(cur == gs, gs, step[cur])
        reached += int((cur == gs).sum()) - 1
    return reached, len(goals) * (S - 1)


def climb(mdp, goals, obs, pinned: dict, restarts: int, seed: int) -> dict:
    """The best arrival share a seeded hill climb finds over skills that respect ``pinned``."""
    keys = sorted({key for o in obs for key in o})
    index = {key: i for i, key in enumerate(keys)}
    ids = [np.array([index[key] for key in o]) for o in obs]
    choices = [list(np.flatnonzero(pinned[key])) if key in pinned and pinned[key].any() else list(range(mdp.n_actions))
               for key in keys]

    def share(table):
        return arrivals(mdp, goals, lambda k, s: table[ids[k][s]])[0]

    rng = np.random.default_rng(seed)
    best = -1
    for _ in range(restarts):
        table = np.array([rng.choice(c) for c in choices])
        value, better = share(table), True
        while better:
            better = False
            for i in rng.permutation(len(keys)):
                for a in choices[i]:
                    if a != table[i]:
                        old, table[i] = table[i], a
                        trial = share(table)
                        if trial > value:
                            value, better = trial, True
                        else:
                            table[i] = old
        best = max(best, value)
    total = len(goals) * (mdp.n_states - 1)
    return {"reached": int(best), "pairs": total, "share": round(best / total, 4), "observations": len(keys),
            "free": int(sum(len(c) == mdp.n_actions for c in choices))}


def horizontal_first(mdp, goals) -> tuple[int, int]:
    """Towards the goal column while no wall is in the way, else towards the goal row (south on it)."""
    at = mdp.attributes
    move = {m: i for i, m in enumerate(mdp.action_names)}

    def decide(k, s):
        dr, dc = goals[k]["taxi_row"] - at["taxi_row"][s], goals[k]["taxi_col"] - at["taxi_col"][s]
        if dc > 0 and not at["blocked_east"][s]:
            return move["EAST"]
        if dc < 0 and not at["blocked_west"][s]:
            return move["WEST"]
        if dr:
            return move["SOUTH" if dr > 0 else "NORTH"]
        return move["NORTH" if at["blocked_south"][s] else "SOUTH"]
    return arrivals(mdp, goals, decide)


def tree_skill(pinned: dict, mdp, goals, wide: bool) -> tuple[int, int]:
    """A scikit-learn tree fitted on the training's pinned observations (each labelled with its first pinned
    action, EAST/WEST before SOUTH/NORTH), run on ``mdp``: what a plain classifier of the observation carries over."""
    from sklearn.tree import DecisionTreeClassifier
    prefer = [mdp.action_names.index(m) for m in ("EAST", "WEST", "SOUTH", "NORTH")]
    keys = sorted(k for k, v in pinned.items() if v.any())
    labels = [next(a for a in prefer if pinned[k][a]) for k in keys]
    tree = DecisionTreeClassifier(random_state=0).fit(np.array(keys), labels)
    table = [tree.predict(np.array(o)) for o in observe(mdp, goals, wide)]
    return arrivals(mdp, goals, lambda k, s: int(table[k][s]))


def lattice_reach(grammar, wide: bool, maps: dict) -> dict:
    """The lattice of the example's four landmark policies, run on each map as the example runs it."""
    widen = (lambda m: m.with_attributes(openings(m))) if wide else (lambda m: m)
    small = widen(EX["taxi_from_gymnasium"]())
    goals5 = EX["landmarks"](EX["TAXI_5X5"])
    graphs = EX["navigation_policies"](small, goals5, steps=50_000)
    general = abstract_lattice(graphs, grammar=grammar).general
    out = {}
    for name, (mdp, goals) in maps.items():
        total, available, reached = EX["skill_reach"](general, widen(mdp), goals)
        out[name] = {"pairs": total, "available": available, "reached": reached,
                     "share_of_available": round(reached / available, 4) if available else 0.0}
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--restarts", type=int, default=30, help="hill-climb restarts per map and observation")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    small = EX["taxi_map"](EX["TAXI_5X5"], "taxi_5x5")
    goals5 = EX["landmarks"](EX["TAXI_5X5"])
    maps = {"example_10x10": (EX["taxi_map"](EX["TAXI_10X10"], "taxi_10x10"), EX["landmarks"](EX["TAXI_10X10"])),
            "taxi_scaled_10x10": (EX["taxi_map"](TAXI_SCALED, "taxi_scaled"), EX["landmarks"](TAXI_SCALED))}
    out = {"restarts": args.restarts, "seed": args.seed, "ceiling": {}, "tree": {}, "horizontal_first": {}}
    for wide in (False, True):
        label = "signs_walls_openings" if wide else "signs_walls"
        pinned = pins(small, goals5, observe(small, goals5, wide))
        out["ceiling"][label] = {"training_observations": len(pinned),
                                 "training_conflicts": int(sum(not v.any() for v in pinned.values()))}
        for name, (mdp, goals) in maps.items():
            res = climb(mdp, goals, observe(mdp, goals, wide), pinned, args.restarts, args.seed)
            out["ceiling"][label][name] = res
            print(f"{label:21s} {name:18s} best found {res['reached']}/{res['pairs']} ({res['share']:.1%}); "
                  f"{res['free']} of {res['observations']} observations free")
        out["tree"][label] = {}
        for name, (mdp, goals) in [("taxi_5x5", (small, goals5))] + list(maps.items()):
            reached, total = tree_skill(pinned, mdp, goals, wide)
            out["tree"][label][name] = {"reached": reached, "pairs": total}
            print(f"tree, {label:15s} {name:18s} {reached}/{total} ({reached / total:.1%})")
    for name, (mdp, goals) in [("taxi_5x5", (small, goals5))] + list(maps.items()):
        reached, total = horizontal_first(mdp, goals)
        out["horizontal_first"][name] = {"reached": reached, "pairs": total}
        print(f"horizontal first       {name:18s} {reached}/{total} ({reached / total:.1%})")
    base = load_grammar("taxi")
    text = (ROOT / "grammar" / "taxi.grammar").read_text()
    text = text.replace('"a wall (or the map\'s edge) blocks WEST"', '"a wall (or the map\'s edge) blocks WEST"' + OPENINGS)
    text = text.replace("rule Wall  : bool = WN | WS | WE | WW", "rule Wall  : bool = WN | WS | WE | WW | EON | EOS | WON | WOS")
    wide_grammar = parse_grammar(text, source="taxi.grammar with openings")
    assert len(wide_grammar.attributes) == len(base.attributes) + 4, "the openings must enter the grammar"
    out["lattice"] = {"taxi": lattice_reach(base, False, maps), "taxi_with_openings": lattice_reach(wide_grammar, True, maps)}
    for g, per in out["lattice"].items():
        for name, r in per.items():
            print(f"lattice, {g:18s} {name:18s} available {r['available']}/{r['pairs']}, arrives {r['reached']}"
                  f" ({r['share_of_available']:.1%} of available)")
    out["python"] = sys.version.split()[0]
    path = ROOT / "benchmarks" / "results" / "taxi_ceiling.json"
    atomic_write_text(path, json.dumps(out, indent=1) + "\n")
    print(f"wrote {path}")
    return out


if __name__ == "__main__":
    main()
