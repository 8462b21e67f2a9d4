"""Learn one REACH-DOOR policy by Q-learning and read it as rules.

For each action, the rule of the states where the learned policy takes only that action.

    python examples/reach_door_rules.py [--world e1_two_rooms] [--steps 1000000] [--seed 0]
"""

from __future__ import annotations

import argparse

from polhom_logic.domain import GridWorld, ReachDoor
from polhom_logic.learning import q_learning
from polhom_logic.policy import policy_graph
from polhom_logic.rules import action_rules


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="e1_two_rooms")
    ap.add_argument("--door", type=int, default=0)
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    world = GridWorld(args.world, ReachDoor(goal=args.door))
    res = q_learning(world, steps=args.steps, seed=args.seed, stop_when_optimal=True)
    print(f"{world}: {res.steps:,} steps, value gap {res.value_gap:.2g} ({'optimal' if res.optimal else 'not optimal'})")

    # the same rules `polhom rules induce` writes: one conjunction per action where one covers its states exactly
    for r in action_rules(policy_graph(world, res.q), seed=args.seed).report:
        exact = "exactly its states" if r["consistent"] else "not all of them: `polhom rules induce --dnf` keeps the union"
        print(f"{r['action']:<10} ({r['positives']:3d} states): {r['rule']}   [{exact}]")


if __name__ == "__main__":
    main()
