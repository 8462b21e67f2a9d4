"""A REACH DOOR skill inside live MiniGrid envs: how often its options reach their door, and one decision's cost.

For each family and seed the env is reset, its grid converted (``polhom_logic.envs.minigrid``)
and wrapped in :class:`~polhom_logic.envs.skill_wrapper.SkillOptions`; then, for each door and
each state where that door's option is available (its rule holds), the env is reset with
the same seed, its doors unlocked and opened (REACH DOOR fetches no key; the issue's
DoorKey figure had the door open too) and its Goal tile lifted (stepping on it ends a
MiniGrid episode), the agent placed there, and the option run to its end in the live env;
the same start is also run in the converted world (``run_option``). Starts from which the
door cannot be reached at all (a key lying in the only way) are counted apart. Reported:
the share of runs that end on the door cell (converted world and live env), their steps
against the shortest path (BFS over the converted world), why the converted runs that
miss end where they do, the time of one decision (``SkillOptions.decide``), the share of
(door, state) pairs from which the door can be reached where its option is available
(``available_share``: arriving often from few states is not the same skill as from many), and
the runs that start on another door's cell (``doorway_runs``, ``doorway_reach_model``).
``--lift-objects`` lifts keys, balls and boxes off every layout (what the misses owe to an object
in the way). ``--start top`` starts a lattice's options only where its top node decides and
runs them by every node (``SkillOptions(start="top")``). Writes ``benchmarks/results/minigrid.json``.

    polhom run E1 --runs 1 --out out/e1
    python benchmarks/bench_minigrid.py --skill out/e1/general/reach_door.json [--seeds 20]
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from collections import deque
from pathlib import Path

import numpy as np

warnings.filterwarnings("ignore", category=DeprecationWarning)

import gymnasium as gym  # noqa: E402
import minigrid  # noqa: E402,F401

from polhom_logic._io import atomic_write_text  # noqa: E402
from polhom_logic.abstraction import load_skill  # noqa: E402
from polhom_logic.domain import GridWorld  # noqa: E402
from polhom_logic.exceptions import MapError  # noqa: E402
from polhom_logic.reuse import general_options, run_option  # noqa: E402
from polhom_logic.envs.skill_wrapper import SkillOptions  # noqa: E402

FAMILIES = ("MiniGrid-MultiRoom-N2-S4-v0", "MiniGrid-MultiRoom-N4-S5-v0", "MiniGrid-FourRooms-v0",
            "MiniGrid-DoorKey-8x8-v0", "MiniGrid-LockedRoom-v0")


def shortest(world: GridWorld) -> np.ndarray:
    """Steps from every state to the task's goal (BFS backwards over the deterministic model)."""
    nxt = world.next_state[:, :, 0]
    pred = [[] for _ in range(world.n_states)]
    for s in range(world.n_states):
        for s2 in set(nxt[s].tolist()):
            if s2 != s:
                pred[s2].append(s)
    dist = np.full(world.n_states, -1)
    q = deque(np.flatnonzero(world.goal_mask).tolist())
    dist[list(q)] = 0
    while q:
        s = q.popleft()
        for p in pred[s]:
            if dist[p] < 0:
                dist[p] = dist[s] + 1
                q.append(p)
    return dist


def open_doors(env) -> None:
    """Unlock and open every door of the live grid (REACH DOOR has no key to fetch), and lift the Goal tile
    (MiniGrid ends an episode on it; REACH DOOR walks past it as over any floor)."""
    g = env.unwrapped.grid
    for i, obj in enumerate(g.grid):
        if obj is not None and obj.type == "door":
            obj.is_locked, obj.is_open = False, True
        elif obj is not None and obj.type == "goal":
            g.grid[i] = None


class LiftObjects(gym.Wrapper):
    """Keys, balls and boxes lifted off the grid after each reset (``--lift-objects``): what the misses owe to an
    object lying in the way (in KeyCorridor a ball or key fills a one-cell room)."""

    def reset(self, **kwargs):
        out = self.env.reset(**kwargs)
        g = self.env.unwrapped.grid
        for i, obj in enumerate(g.grid):
            if obj is not None and obj.type in ("key", "ball", "box"):
                g.grid[i] = None
        return out


def family(env_id: str, skill, seeds: int, max_starts: int, first_seed: int = 0, lift_objects: bool = False,
           start: str = "any") -> dict:
    runs = arrived = model_arrived = infeasible = live_errors = unconverted = 0
    doorway_runs = doorway_arrived = 0         # starts on a doorway (another door's cell)
    available = states = 0                     # (door, state) pairs where the option is available, of all
    ratios, model_ratios, decide_us = [], [], []
    ends = {"left its region": 0, "blocked or repeated": 0, "step cap": 0}
    for seed in range(first_seed, first_seed + seeds):
        base = gym.make(env_id)
        env = SkillOptions(LiftObjects(base) if lift_objects else base, skill, n_options=8, start=start)
        try:
            env.reset(seed=seed)
        except MapError:            # a layout this library's maps cannot hold (a door on the border, say)
            unconverted += 1
            continue
        u = env.env.unwrapped
        for k in range(len(env.option_names)):
            model = world = env.option_world(k)        # the layout with option k's door as the goal
            door = world.grid.doors[env.option_goal(k)["index"]]
            dist = shortest(model)
            opt = general_options(skill, model, start=start)[k]
            starts = [s for s in env.available_states(k) if world.states[s][1:3] != (door.x, door.y)]
            doorways = {(d.x, d.y) for d in world.grid.doors}
            available += sum(int(dist[s] > 0) for s in starts)      # the option world is the model: one state space
            states += int((dist > 0).sum())
            for s in starts[:max_starts]:
                f, x, y, o, _ = world.states[s]
                m = model.state_id(x, y, o)
                if dist[m] < 0:          # the door cannot be reached from here (an object blocks the way)
                    infeasible += 1
                    continue
                end, _, steps, _ = run_option(model, opt, m, 0.99)
                on_doorway = (x, y) in doorways
                doorway_runs += on_doorway
                if model.goal_mask[end]:
                    model_arrived += 1
                    doorway_arrived += on_doorway
                    model_ratios.append(steps / dist[m])
                elif not opt.available[end]:
                    ends["left its region"] += 1
                elif steps >= opt.bound:
                    ends["step cap"] += 1
                else:
                    ends["blocked or repeated"] += 1
                env.reset(seed=seed)
                open_doors(env)
                u.agent_pos, u.agent_dir = np.array([x, y]), o
                tic = time.perf_counter()
                env.decide(k)
                decide_us.append(1e6 * (time.perf_counter() - tic))
                runs += 1
                try:
                    _, _, _, _, info = env.step(u.action_space.n + k)
                except AssertionError:      # MiniGrid steps off its grid from a door in the outer wall (GoToDoor)
                    live_errors += 1
                    continue
                if tuple(int(v) for v in u.agent_pos) == (door.x, door.y):
                    arrived += 1
                    ratios.append(info["primitive_steps"] / dist[m])
    return {"runs": runs, "unreachable_starts": infeasible, "live_env_errors": live_errors, "unconverted_seeds": unconverted,
            "reach_model": model_arrived / runs if runs else None,
            "available_share": available / states if states else None,
            "doorway_runs": doorway_runs, "doorway_reach_model": doorway_arrived / doorway_runs if doorway_runs else None,
            "reach": arrived / runs if runs else None,
            "model_misses": ends,
            "steps_over_shortest_model": float(np.mean(model_ratios)) if model_ratios else None,
            "steps_over_shortest": float(np.mean(ratios)) if ratios else None,
            "decision_us_median": float(np.median(decide_us)) if decide_us else None}


def door_families() -> list[str]:
    """Every registered MiniGrid family (its newest version) whose seed-0 layout converts and has a door."""
    from polhom_logic.envs.minigrid import minigrid_world
    newest: dict = {}
    for k in sorted(gym.registry, key=lambda k: int(k.rpartition("-v")[2]) if k.rpartition("-v")[2].isdigit() else 0):
        if k.startswith("MiniGrid-") and "WFC" not in k:
            newest[k.rpartition("-v")[0]] = k          # ascending versions: the last one kept is the newest
    out = []
    for env_id in newest.values():
        try:
            env = gym.make(env_id)
            env.reset(seed=0)
            if minigrid_world(env).doors:
                out.append(env_id)
        except Exception:          # a family whose layouts this library's maps cannot hold (noted by family())
            continue
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skill", required=True)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--max-starts", type=int, default=60, help="starts per door and layout, at most")
    ap.add_argument("--first-seed", type=int, default=0, help="seeds first-seed .. first-seed + seeds - 1")
    ap.add_argument("--families", nargs="*", default=list(FAMILIES),
                    help="MiniGrid ids, or 'all': every registered family whose layouts have doors and convert")
    ap.add_argument("--lift-objects", action="store_true", help="lift keys, balls and boxes off every layout")
    ap.add_argument("--start", choices=["any", "top"], default="any",
                    help="a lattice's options start wherever it decides, or only where its top node does (then go on by every node)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "minigrid.json"))
    args = ap.parse_args(argv)
    skill = load_skill(args.skill)
    families = door_families() if args.families == ["all"] else args.families
    out = {"skill": args.skill, "seeds": args.seeds, "first_seed": args.first_seed, "lift_objects": args.lift_objects,
           "start": args.start, "families": {}}
    for env_id in families:
        r = out["families"][env_id] = family(env_id, skill, args.seeds, args.max_starts, args.first_seed, args.lift_objects,
                                                 args.start)
        print(f"{env_id:32s} runs {r['runs']:5d} (+{r['unreachable_starts']} unreachable, {r['live_env_errors']} live errors, "
              f"{r['unconverted_seeds']} seeds unconverted)  available {100 * (r['available_share'] or 0):5.1f}%  reach: converted "
              f"{100 * (r['reach_model'] or 0):5.1f}%, live {100 * (r['reach'] or 0):5.1f}%  steps / shortest "
              f"{r['steps_over_shortest_model'] or float('nan'):.3f}, {r['steps_over_shortest'] or float('nan'):.3f}  "
              f"decision {r['decision_us_median']:.1f} µs  misses {r['model_misses']}  from a doorway "
              f"{100 * (r['doorway_reach_model'] or 0):5.1f}% of {r['doorway_runs']}")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(Path(args.out), json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
