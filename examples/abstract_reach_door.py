"""Abstract a general REACH-DOOR policy from the five E1 training policies and check it.

Prints the abstract states along the thesis' Table 7.1 trajectories and the verifier's verdict.

    python examples/abstract_reach_door.py [--max-states N] [--stochastic]
"""

from __future__ import annotations

import argparse

from polhom_logic.abstraction import abstract_policies, verify_homomorphism
from polhom_logic.domain import GridWorld, ReachDoor
from polhom_logic.learning import value_iteration
from polhom_logic.policy import policy_graph

E1 = [("e1_two_rooms", 0), ("e1_four_rooms", 0), ("e1_four_rooms", 1), ("e1_four_rooms", 2), ("e1_four_rooms", 3)]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-states", type=int, default=None)
    ap.add_argument("--stochastic", action="store_true")
    args = ap.parse_args(argv)

    worlds = [GridWorld(name, ReachDoor(goal=goal), stochastic=args.stochastic) for name, goal in E1]
    graphs = [policy_graph(w, value_iteration(w)[1]) for w in worlds]
    res = abstract_policies(graphs, epsilon=0.2 if args.stochastic else 0.0, max_states=args.max_states,
                            report_subsets=False)
    gp = res.general
    print(f"{len(gp.states)} abstract states; stopped: {res.stopped}")
    for c in gp.coverage():
        print(f"  {c['policy']}: {100 * c['share']:.1f}% of its states covered")
    rep = verify_homomorphism(gp, graphs)
    print(f"verifier: {'no violation' if rep.ok else rep.counts()}")

    print("\nTable 7.1: world 1 (goal door (8, 8)) beside world 2 (goal door (12, 8))")
    h1, h2 = gp.mappings[0].h, gp.mappings[3].h
    for a, b in [((6, 5, 0), (14, 11, 2)), ((7, 5, 0), (13, 11, 2)), ((8, 5, 0), (12, 11, 2)),
                 ((8, 5, 1), (12, 11, 3)), ((8, 6, 1), (12, 10, 3)), ((8, 7, 1), (12, 9, 3))]:
        ba, bb = h1.get(worlds[0].state_id(*a)), h2.get(worlds[3].state_id(*b))
        rule = gp.ruleset.rules[ba] if ba else "-"
        print(f"  {a!s:<12} {b!s:<13} {ba or '-':>5} {bb or '-':>5}  {rule}")


if __name__ == "__main__":
    main()
