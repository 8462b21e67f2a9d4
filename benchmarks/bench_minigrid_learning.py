"""SMDP learning of MiniGrid's own task through the skill wrapper: with the REACH DOOR skill vs primitives only.

Each run is one MultiRoom-N4-S5 layout (seed r): the agent learns to reach its Goal tile by
tabular SMDP Q-learning (:func:`polhom_logic.envs.skill_wrapper.learn_with_options`) over
MiniGrid's left, right, forward and toggle, with or without the skill's options
(``reach_door[k]`` for the layout's doors), the same learner settings for both. The
learning episodes start anywhere in the layout (exploring starts: from the env's own start
neither learner's greedy policy reaches the Goal in 300,000 steps), the greedy policy is evaluated from the
env's start after every ``--eval-every`` primitive steps; reported are the
primitive steps until its return first reaches 90% of the optimal return (a breadth-first
search over positions, directions and open doors gives the shortest episode), and their
ratio. Writes ``benchmarks/results/minigrid_learning.json``.

    polhom run E1 --runs 1 --out out/e1     # or any REACH DOOR skill file
    python benchmarks/bench_minigrid_learning.py --skill SKILL.json [--runs 30] [--steps 200000]
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from collections import deque
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

warnings.filterwarnings("ignore", category=DeprecationWarning)

import gymnasium as gym  # noqa: E402
import minigrid  # noqa: E402,F401

from polhom_logic.abstraction import load_skill  # noqa: E402
from polhom_logic.envs.skill_wrapper import SkillOptions, learn_with_options  # noqa: E402

ENV = "MiniGrid-MultiRoom-N4-S5-v0"
ACTIONS = [0, 1, 2, 5]          # left, right, forward, toggle
DIRS = ((1, 0), (0, 1), (-1, 0), (0, -1))


def shortest_episode(env) -> int:
    """Fewest MiniGrid steps from the start to the Goal tile (doors open by toggle; objects and lava block)."""
    u = env.unwrapped
    doors = [(i, j) for j in range(u.height) for i in range(u.width)
             if (o := u.grid.get(i, j)) is not None and o.type == "door"]
    index = {d: k for k, d in enumerate(doors)}
    start_bits = sum(1 << k for k, (i, j) in enumerate(doors) if u.grid.get(i, j).is_open)
    start = (int(u.agent_pos[0]), int(u.agent_pos[1]), int(u.agent_dir), start_bits)
    seen = {start: 0}
    queue = deque([start])
    while queue:
        x, y, d, bits = queue.popleft()
        n = seen[(x, y, d, bits)]
        fx, fy = x + DIRS[d][0], y + DIRS[d][1]
        front = u.grid.get(fx, fy)
        nexts = [(x, y, (d - 1) % 4, bits), (x, y, (d + 1) % 4, bits)]
        if front is None or front.type == "goal" or (front.type == "door" and bits >> index[(fx, fy)] & 1):
            if front is not None and front.type == "goal":
                return n + 1
            nexts.append((fx, fy, d, bits))
        elif front.type == "door" and not front.is_locked:
            nexts.append((x, y, d, bits | 1 << index[(fx, fy)]))
        for s in nexts:
            if s not in seen:
                seen[s] = n + 1
                queue.append(s)
    raise RuntimeError("the Goal tile cannot be reached")


def one_run(args) -> dict:
    skill_path, run, steps, eval_every, settings = args
    skill = load_skill(skill_path)
    out = {"run": run}
    for cond in ("primitive", "skill"):
        base = gym.make(ENV)
        base.reset(seed=run)
        env = SkillOptions(base, skill)           # one option per door of this layout
        env.reset(seed=run)
        d = shortest_episode(env)
        optimal = 1 - 0.9 * d / env.unwrapped.max_steps
        tic = time.perf_counter()
        r = learn_with_options(env, steps=steps, seed=1000 + run, optimal=optimal, actions=ACTIONS, layout_seed=run,
                               eval_every=eval_every, use_options=cond == "skill", **settings)
        out[cond] = {"steps_to_90": r.curve.steps_to(0.9), "final_return": float(r.curve.returns[-1]),
                     "optimal": optimal, "shortest": d, "episodes": r.episodes, "option_calls": r.option_calls,
                     "option_steps": r.option_steps, "seconds": time.perf_counter() - tic}
    return out


def summarise(runs: list, budget: int):
    """Per condition: runs reaching 90%, their median and mean steps; the skill / primitive ratio of mean steps
    over runs where both reach it, and its bound when runs that never reach count as the whole budget (which
    understates the primitive learner's steps, so the true ratio is at most that)."""
    summary = {}
    for cond in ("primitive", "skill"):
        hit = [r[cond]["steps_to_90"] for r in runs if r[cond]["steps_to_90"] is not None]
        summary[cond] = {"reached_90": len(hit), "median_steps_to_90": float(np.median(hit)) if hit else None,
                         "mean_steps_to_90": float(np.mean(hit)) if hit else None,
                         "final_over_optimal": float(np.mean([r[cond]["final_return"] / r[cond]["optimal"] for r in runs]))}
    both = [(r["skill"]["steps_to_90"], r["primitive"]["steps_to_90"]) for r in runs
            if r["skill"]["steps_to_90"] is not None and r["primitive"]["steps_to_90"] is not None]
    ratio = float(np.mean([s for s, _ in both]) / np.mean([p for _, p in both])) if both else None
    skill_hits = [r["skill"]["steps_to_90"] for r in runs if r["skill"]["steps_to_90"] is not None]
    censored = [budget if r["primitive"]["steps_to_90"] is None else r["primitive"]["steps_to_90"] for r in runs
                if r["skill"]["steps_to_90"] is not None]
    bound = None
    if all(r["skill"]["steps_to_90"] is not None or r["primitive"]["steps_to_90"] is None for r in runs) and censored:
        bound = float(np.mean(skill_hits) / np.mean(censored))
    return summary, ratio, bound


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skill", required=True)
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--steps", type=int, default=300_000)
    ap.add_argument("--eval-every", type=int, default=1000)
    ap.add_argument("--epsilon", type=float, default=0.1)
    ap.add_argument("--alpha", type=float, default=0.5)
    ap.add_argument("--gamma", type=float, default=0.9)
    ap.add_argument("--q-init", type=float, default=0.0)
    ap.add_argument("--no-exploring-starts", action="store_true", help="every episode from the env's own start")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "minigrid_learning.json"))
    a = ap.parse_args(argv)
    settings = {"epsilon": a.epsilon, "alpha": a.alpha, "gamma": a.gamma, "q_init": a.q_init,
                "exploring_starts": not a.no_exploring_starts}
    tic = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) as pool:
        runs = list(pool.map(one_run, [(a.skill, r, a.steps, a.eval_every, settings) for r in range(a.runs)]))
    summary, ratio, bound = summarise(runs, a.steps)
    out = {"env": ENV, "skill": a.skill, "runs": a.runs, "steps": a.steps, "eval_every": a.eval_every,
           "settings": settings, "summary": summary, "ratio_mean_steps_to_90": ratio,
           "ratio_bound_censored": bound,
           "seconds": time.perf_counter() - tic, "per_run": runs}
    for cond, s in summary.items():
        print(f"{cond:10s} reached 90% in {s['reached_90']}/{a.runs} runs; steps to 90%: median {s['median_steps_to_90']}, "
              f"mean {s['mean_steps_to_90']}; final return / optimal {s['final_over_optimal']:.3f}")
    print(f"skill / primitive, mean steps to 90% over runs where both reach it: {ratio}; counting a run that never "
          f"reaches 90% as the whole budget (so the primitive figure is a lower bound): at most {bound}  "
          f"({out['seconds']:.0f} s)")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
