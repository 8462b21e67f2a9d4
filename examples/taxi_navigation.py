"""A navigate skill for Gymnasium's Taxi: abstracted, verified, exported, and reused on a larger map.

Four "drive to landmark k" policies of Taxi's 5x5 map (the taxi's position; the
passenger ignored) are learned with Q-learning, abstracted into a general policy
(a lattice, most general first) over the features of ``grammar/taxi.grammar``, checked by
the verifier, and exported as rules. The skill then runs as an option on Taxi's own map
on a 10x10 map in Taxi's format with other walls that this script draws, and on Taxi's map
drawn at twice its size; SMDP Q-learning with it is compared with primitive actions alone on
the 10x10 map.

    python examples/taxi_navigation.py [--runs 30] [--steps 20000] [--json]

With ``--json`` the last line is a JSON object of the figures.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from polhom_logic.abstraction import verify_homomorphism
from polhom_logic.domain import TabularMDP
from polhom_logic.domain.mdp import blocked_attributes
from polhom_logic.learning import q_learning, value_iteration
from polhom_logic.policy import policy_graph
from polhom_logic.reuse import curve_summary, general_options, run_option, smdp_q_learning
from polhom_logic.rules import export_ruleset
from polhom_logic.utility import abstract_lattice

#: Gymnasium's Taxi map (``TaxiEnv.desc``): ``|`` is a wall between two cells, ``:`` none.
TAXI_5X5 = [
    "+---------+",
    "|R: | : :G|",
    "| : | : : |",
    "| : : : : |",
    "| | : | : |",
    "|Y| : |B: |",
    "+---------+",
]

#: A larger map in the same format, with walls the 5x5 map does not have.
TAXI_10X10 = [
    "+-------------------+",
    "|R: : | : : : | : :G|",
    "| : : | : : : | : : |",
    "| : : : : | : : : : |",
    "| : : : : | : : : : |",
    "| | : : : | : | : : |",
    "| | : | : : : | : : |",
    "| : : | : : : : : : |",
    "| : : | : | : : | : |",
    "| : : : : | : : | : |",
    "|Y: : : : | : : |B: |",
    "+-------------------+",
]

#: Taxi's own map at twice its size: every wall twice as long, the landmarks in the same corners.
TAXI_DOUBLED = [
    "+-------------------+",
    "|R: : : | : : : : :G|",
    "| : : : | : : : : : |",
    "| : : : | : : : : : |",
    "| : : : | : : : : : |",
    "| : : : : : : : : : |",
    "| : : : : : : : : : |",
    "| : | : : : | : : : |",
    "| : | : : : | : : : |",
    "| : | : : : | : : : |",
    "|Y: | : : : |B: : : |",
    "+-------------------+",
]

MOVES = ["SOUTH", "NORTH", "EAST", "WEST"]        # Taxi's action order
STEP = {"SOUTH": (1, 0), "NORTH": (-1, 0), "EAST": (0, 1), "WEST": (0, -1)}
GRAMMAR = "taxi"          # grammar/taxi.grammar, shipped with the package


def taxi_map(desc: list[str], name: str) -> TabularMDP:
    """The taxi's navigation MDP on a map in Taxi's format, from arrays: states are cells, row-major."""
    rows, cols = len(desc) - 2, (len(desc[0]) - 1) // 2
    nxt = np.zeros((rows * cols, len(MOVES)), dtype=np.int64)
    for r in range(rows):
        for c in range(cols):
            for a, move in enumerate(MOVES):
                dr, dc = STEP[move]
                r2, c2 = min(max(r + dr, 0), rows - 1), min(max(c + dc, 0), cols - 1)
                if dc and desc[1 + r][2 * c + 1 + dc] == "|":          # a wall between the two cells
                    r2, c2 = r, c
                nxt[r * cols + c, a] = r2 * cols + c2
    cells = np.arange(rows * cols)
    return with_walls(TabularMDP.from_arrays(nxt, reward=-1.0, attributes={"taxi_row": cells // cols, "taxi_col": cells % cols},
                                             action_names=MOVES, name=name, describe_attributes=["taxi_row", "taxi_col"]))


def taxi_from_gymnasium() -> TabularMDP:
    """Taxi's own 5x5 map through Gymnasium: the four moves, one passenger/destination pair (moves never change it)."""
    import gymnasium as gym
    taxi = TabularMDP.from_gymnasium(gym.make("Taxi-v4"), actions=[0, 1, 2, 3])
    at = taxi.attributes
    nav = taxi.restrict((at["passenger"] == 0) & (at["destination"] == 1), attributes=["taxi_row", "taxi_col"],
                        name="taxi_5x5")
    return with_walls(nav)


def with_walls(mdp: TabularMDP) -> TabularMDP:
    """Add ``blocked_<move>``: 1 where the move leaves the taxi where it is (a wall or the map's edge)."""
    return mdp.with_attributes(blocked_attributes(mdp))


def landmarks(desc: list[str]) -> list[dict]:
    """The goal binding of each lettered cell, in reading order."""
    return [{"taxi_row": r - 1, "taxi_col": (c - 1) // 2} for r, line in enumerate(desc)
            for c, ch in enumerate(line) if ch.isalpha()]


def navigation_policies(mdp: TabularMDP, goals: list[dict], steps: int) -> list:
    graphs = []
    for k, goal in enumerate(goals):
        task = mdp.with_goal(goal, name=f"{mdp.name}_landmark{k}")
        res = q_learning(task, steps=steps, seed=k, stop_when_optimal=True)
        g = policy_graph(task, res.q)
        g.graph.update(policy_id=f"landmark{k}", converged=bool(res.optimal), value_gap=float(res.value_gap))
        graphs.append(g)
    return graphs


def skill_reach(general, mdp: TabularMDP, goals: list[dict]) -> tuple[int, int, int]:
    """Over every (landmark, non-goal state): how many there are, where the skill is available, and where it arrives."""
    total = available = reached = 0
    for goal in goals:
        task = mdp.with_goal(goal)
        opt = general_options(general, task, goals=[goal], name="navigate")[0]
        for s in np.flatnonzero(~task.goal_mask):
            total += 1
            if opt.available[s]:
                available += 1
                end = run_option(task, opt, int(s), 0.99)[0]
                reached += bool(task.goal_mask[end])
    return total, available, reached


def reuse(general, mdp: TabularMDP, goals: list[dict], runs: int, steps: int) -> dict:
    """SMDP Q-learning towards the last landmark with the skill's options (one per landmark) and without."""
    task = mdp.with_goal(goals[-1])
    v_star = value_iteration(task).v
    options = general_options(general, task, goals=goals, name="navigate")
    out = {}
    for label, opts in (("primitive", []), ("navigate", options)):
        curves = [smdp_q_learning(task, opts, steps=steps, seed=run, eval_every=max(steps // 40, 50), v_star=v_star).curve
                  for run in range(runs)]
        out[label] = curve_summary(curves).steps_to_90
    p, o = out["primitive"], out["navigate"]
    ratio = o.mean / p.mean if o.mean is not None and p.mean else None
    return {"ratio": ratio, "primitive": vars(p), "navigate": vars(o)}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=30, help="learning runs per side (default 30)")
    ap.add_argument("--steps", type=int, default=20_000, help="primitive steps per learning run")
    ap.add_argument("--json", action="store_true", help="end with one line of JSON")
    args = ap.parse_args(argv)

    small = taxi_from_gymnasium()
    built = taxi_map(TAXI_5X5, "taxi_5x5")
    assert (small.next_state == built.next_state).all(), "the drawn 5x5 map must be Gymnasium's"
    goals5 = landmarks(TAXI_5X5)
    graphs = navigation_policies(small, goals5, steps=50_000)
    lat = abstract_lattice(graphs, grammar=GRAMMAR)
    gp = lat.general
    report = verify_homomorphism(gp, graphs)
    print(f"lattice: {len(gp.states)} abstract states in {len(gp.levels) or 1} nodes, "
          f"{lat.seconds:.2f} s; verifier: {'no violation' if report.ok else report.counts()}")
    print("first rules:\n  " + "\n  ".join(export_ruleset(gp.ruleset, "text").splitlines()[:6]))

    t5, a5, r5 = skill_reach(gp, small, goals5)
    big = taxi_map(TAXI_10X10, "taxi_10x10")
    goals10 = landmarks(TAXI_10X10)
    t10, a10, r10 = skill_reach(gp, big, goals10)
    t2, a2, r2 = skill_reach(gp, taxi_map(TAXI_DOUBLED, "taxi_doubled"), landmarks(TAXI_DOUBLED))
    figures = {"reached_5x5": r5 / a5 if a5 else 0.0, "available_5x5": a5 / t5,
               "available_10x10": a10 / t10, "reached_10x10": r10 / a10 if a10 else 0.0,
               "available_doubled": a2 / t2, "reached_doubled": r2 / a2 if a2 else 0.0,
               "counts": {"5x5": [t5, a5, r5], "10x10": [t10, a10, r10], "doubled": [t2, a2, r2]}}
    print(f"5x5: available in {a5}/{t5} (landmark, state) pairs, reaches the landmark from {r5}/{a5}")
    print(f"10x10: available in {a10}/{t10}, reaches the landmark from {r10}/{a10}")
    print(f"Taxi's map at twice its size: available in {a2}/{t2}, reaches the landmark from {r2}/{a2}")
    res = reuse(gp, big, goals10, args.runs, args.steps)
    figures["ratio_10x10"] = res["ratio"]
    figures["reuse"] = res
    p, o = res["primitive"], res["navigate"]
    print(f"10x10 reuse, steps to 90% of optimal: navigate {o['mean']} ({o['reached']}/{o['runs']} runs reached it), "
          f"primitive {p['mean']} ({p['reached']}/{p['runs']}); ratio {res['ratio']}")
    if args.json:
        print(json.dumps(figures))
    return figures


if __name__ == "__main__":
    main()
