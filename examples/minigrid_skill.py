"""A REACH DOOR skill inside a MiniGrid env: convert the layout, offer the skill as options, watch one run.

1. Abstract REACH DOOR from this library's shipped policies (two doors of one room).
2. Make a MiniGrid MultiRoom env, convert its layout (``polhom_logic.envs.minigrid``) and wrap
   the env so that each door's option is one more action (``SkillOptions``).
3. From every state where the option of the first door is available, run it inside the
   live env (it opens the closed door with TOGGLE) and count how often it gets there.

    python examples/minigrid_skill.py [--env MiniGrid-MultiRoom-N2-S4-v0] [--seed 0] [--max-states 40]
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

warnings.filterwarnings("ignore", category=DeprecationWarning)     # MiniGrid's v0 ids are "out of date"

import gymnasium as gym  # noqa: E402
import minigrid  # noqa: E402,F401  (registers the MiniGrid envs)

from polhom_logic.abstraction import abstract_policies  # noqa: E402
from polhom_logic.datasets import load_reach_door_policies  # noqa: E402
from polhom_logic.envs.skill_wrapper import SkillOptions  # noqa: E402


def main(env_id: str, seed: int, max_states: int) -> None:
    skill = abstract_policies(load_reach_door_policies(), max_states=max_states).general
    skill.name = "reach_door"
    env = SkillOptions(gym.make(env_id), skill, n_options=1)
    env.reset(seed=seed)
    world, u = env.option_world(0), env.env.unwrapped
    door = world.grid.doors[0]
    print(f"{env_id} (seed {seed}): {world.grid.width}x{world.grid.height}, {len(world.grid.doors)} doors, "
          f"actions {int(env.action_space.n)} = MiniGrid's 7 + {env.option_names}")
    starts = [world.states[s][1:4] for s in env.available_states(0)]
    arrived, steps = 0, []
    for x, y, o in starts:
        env.reset(seed=seed)
        u.agent_pos, u.agent_dir = np.array([x, y]), o
        _, _, _, _, info = env.step(7)
        if tuple(int(v) for v in u.agent_pos) == (door.x, door.y):
            arrived += 1
            steps.append(info["primitive_steps"])
    print(f"the option of door 0 is available in {len(starts)} of {world.n_states} states; from those it reached "
          f"the door {arrived} times ({100 * arrived / max(1, len(starts)):.0f}%), in {np.mean(steps):.1f} steps on average")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="MiniGrid-MultiRoom-N2-S4-v0")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-states", type=int, default=40)
    a = ap.parse_args()
    main(a.env, a.seed, a.max_states)
