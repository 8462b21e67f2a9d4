"""Reach a door in a world the skill has never seen: store REACH DOOR, load it, learn faster with it.

1. Five REACH DOOR policies in the two E1 training worlds (value iteration, for speed).
2. Abstract the general policy REACH DOOR and keep it in a skills store.
3. In a new world, load it back, let action-set control weigh it, and learn the new task
   by SMDP Q-learning with and without it (one option per door of the new world).

    python examples/reuse_stored_skill.py [--runs 5] [--steps 150000]
"""

from __future__ import annotations

import argparse
import tempfile

import numpy as np

from polhom_logic.abstraction import abstract_policies
from polhom_logic.domain import GridWorld, ReachDoor, load_map
from polhom_logic.learning import value_iteration
from polhom_logic.memory import SkillStore
from polhom_logic.policy import policy_graph
from polhom_logic.reuse import curve_summary, general_options, smdp_q_learning
from polhom_logic.utility import choose_action_set


def main(runs: int, steps: int, max_states: int | None) -> None:
    graphs = [policy_graph(w, value_iteration(w)[1]) for w in
              [GridWorld("e1_two_rooms", ReachDoor(goal=0))] + [GridWorld("e1_four_rooms", ReachDoor(goal=g)) for g in range(4)]]
    store = SkillStore(tempfile.mkdtemp() + "/skills", create=True)
    store.add("reach_door", abstract_policies(graphs, max_states=max_states).general)
    skill = store.load("reach_door")
    aset = choose_action_set(store, graphs, trajectories=300)
    print(f"stored skill: {len(skill.states)} abstract states; action set: {aset.chosen}, weights {aset.weights}")

    grid = load_map("e1_novel_three_rooms")
    world = GridWorld(grid, ReachDoor(goal=grid.goal_door))
    v_star = value_iteration(world)[0]
    options = general_options(skill, world, name="reach_door", weight=aset.weights.get("reach_door", 1.0))
    print(f"{world.grid.name}: {len(options)} options, available in "
          + ", ".join(f"{int(o.available.sum())}" for o in options) + f" of {world.n_states} states")
    for label, opts in (("primitive actions", []), ("with REACH DOOR", options)):
        curves = [smdp_q_learning(world, opts, steps=steps, seed=r, v_star=v_star, eval_every=max(1000, steps // 30)).curve
                  for r in range(runs)]
        s = curve_summary(curves)
        s90 = s.steps_to_90
        reached = "never" if s90.mean is None else f"{s90.mean:,.0f}"
        print(f"{label:>18}: steps to 90% of optimal {reached} ({s90.reached}/{runs} runs), "
              f"final return {s.final_return:.1f} of {s.optimal_return:.1f}, AUC {s.auc:.3f}")
    print("mean final returns:", np.round([c.returns[-1] for c in curves], 1).tolist()[:5])


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--steps", type=int, default=150_000)
    ap.add_argument("--max-states", type=int, default=None, help="cap the skill's abstract states (quick runs)")
    a = ap.parse_args()
    main(a.runs, a.steps, a.max_states)
