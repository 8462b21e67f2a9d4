"""CLEAN ROOMS with REACH DOOR as an option and PICK-DROP as a primitive action (E3, small).

Abstract REACH DOOR from the E1 training policies, bind it to each door of the
clean-rooms world, and learn to put the blue and red objects into the trash can by SMDP
Q-learning — printing the greedy policy's return as it learns. CLEAN ROOMS is a long
task with one reward at its end; ``docs/results.md`` shows what budgets it needs.

    python examples/clean_rooms.py [--steps 2000000]
"""

from __future__ import annotations

import argparse

from polhom_logic.abstraction import abstract_policies
from polhom_logic.domain import CleanRooms, GridWorld, ReachDoor
from polhom_logic.learning import value_iteration
from polhom_logic.policy import policy_graph
from polhom_logic.reuse import general_options, smdp_q_learning


def main(steps: int, max_states: int | None, stochastic: bool) -> None:
    graphs = [policy_graph(w, value_iteration(w)[1]) for w in
              [GridWorld("e1_two_rooms", ReachDoor(goal=0))] + [GridWorld("e1_four_rooms", ReachDoor(goal=g)) for g in range(4)]]
    reach_door = abstract_policies(graphs, max_states=max_states).general
    world = GridWorld("e3_clean_rooms", CleanRooms(colours=("blue", "red")), stochastic=stochastic)
    options = general_options(reach_door, world, name="reach_door")
    print(f"{world.grid.name}: {world.n_states} states, actions {world.action_names} + {[o.name for o in options]}")
    res = smdp_q_learning(world, options, steps=steps, seed=0, eval_every=max(1000, steps // 10), eval_starts=20)
    for x, y in zip(res.curve.steps, res.curve.returns):
        print(f"  after {int(x):>9,} primitive steps: greedy return {y:7.2f}  (optimal {res.curve.optimal:.2f})")
    print(f"{res.option_calls:,} option calls took {res.option_steps:,} of {res.steps:,} primitive steps")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2_000_000)
    ap.add_argument("--max-states", type=int, default=None)
    ap.add_argument("--deterministic", action="store_true")
    a = ap.parse_args()
    main(a.steps, a.max_states, not a.deterministic)
