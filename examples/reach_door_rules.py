"""Learn one REACH-DOOR policy by Q-learning and read it as rules.

For each action, the rule of the states where the learned policy takes only that action.

    python examples/reach_door_rules.py [--world e1_two_rooms] [--steps 1000000] [--seed 0]
"""

from __future__ import annotations

import argparse

from polhom_logic.domain import GridWorld, ReachDoor
from polhom_logic.features import FeatureSpace, graph_observations
from polhom_logic.learning import q_learning
from polhom_logic.policy import policy_graph, policy_matrix
from polhom_logic.rules import RuleInducer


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

    graph = policy_graph(world, res.q)
    obs = graph_observations(graph)
    space = FeatureSpace("door").fit(obs)
    X = space.transform(obs)
    pi = policy_matrix(graph)
    live = ~world.goal_mask
    for j, action in enumerate(graph.graph["actions"]):
        y = pi[live, j] == 1.0
        ind = RuleInducer(random_state=args.seed).fit(X[live], y, features=space.features_)
        best = ind.rules_[0] if ind.rules_ else ind.rule_
        share = best.evaluate(X[live], space.names_)[y].mean()
        print(f"{action:<10} ({y.sum():3d} states): {best}   [covers {100 * share:.0f}% of them]")


if __name__ == "__main__":
    main()
