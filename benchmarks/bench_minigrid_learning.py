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

from polhom_logic._io import atomic_write_text  # noqa: E402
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
    """Per condition: runs reaching 90% and the censored statistics of their steps (a run that never reaches 90%
    counts at the budget, so a mean with censored runs is a lower bound); skill against primitive over every run:
    the ratio of censored means with its bound ("≤" when only primitive runs are censored), interval, medians,
    Mann–Whitney p and the probability of improvement (:func:`polhom_logic.reuse.compare_times`)."""
    from polhom_logic.reuse import bootstrap_interval, compare_times, kaplan_meier_median
    summary, times = {}, {}
    for cond in ("primitive", "skill"):
        hit = [r[cond]["steps_to_90"] for r in runs]
        t = np.array([budget if h is None else h for h in hit], dtype=float)
        ok = np.array([h is not None for h in hit])
        times[cond] = (t, ok)
        summary[cond] = {"reached_90": int(ok.sum()), "runs": len(runs), "censored": int((~ok).sum()),
                         "censored_mean_steps_to_90": float(t.mean()), "ci": bootstrap_interval(t),
                         "km_median_steps_to_90": kaplan_meier_median(t, ok),
                         "final_over_optimal": float(np.mean([r[cond]["final_return"] / r[cond]["optimal"] for r in runs]))}
    return summary, compare_times(*times["skill"], *times["primitive"])


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skill")
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--steps", type=int, default=300_000)
    ap.add_argument("--eval-every", type=int, default=1000)
    ap.add_argument("--epsilon", type=float, default=0.1)
    ap.add_argument("--alpha", type=float, default=0.5)
    ap.add_argument("--gamma", type=float, default=0.9)
    ap.add_argument("--q-init", type=float, default=0.0)
    ap.add_argument("--no-exploring-starts", action="store_true", help="every episode from the env's own start")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--from-json", help="recompute the statistics of a results file's stored runs (learns nothing)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "minigrid_learning.json"))
    a = ap.parse_args(argv)
    if not a.skill and not a.from_json:
        ap.error("--skill: expected a REACH DOOR skill file (or --from-json FILE to recompute stored runs)")
    settings = {"epsilon": a.epsilon, "alpha": a.alpha, "gamma": a.gamma, "q_init": a.q_init,
                "exploring_starts": not a.no_exploring_starts}
    tic = time.perf_counter()
    if a.from_json:              # the statistics again from stored runs: nothing is learned
        stored = json.loads(Path(a.from_json).read_text())
        runs, a.steps, a.runs = stored["per_run"], stored["steps"], stored["runs"]
        settings, a.eval_every, a.skill = stored["settings"], stored["eval_every"], stored["skill"]
    else:
        with ProcessPoolExecutor(a.jobs) as pool:
            runs = list(pool.map(one_run, [(a.skill, r, a.steps, a.eval_every, settings) for r in range(a.runs)]))
    summary, vs = summarise(runs, a.steps)
    out = {"env": ENV, "skill": a.skill, "runs": a.runs, "steps": a.steps, "eval_every": a.eval_every,
           "settings": settings, "summary": summary, "skill_vs_primitive_steps_to_90": vs,
           "seconds": time.perf_counter() - tic if not a.from_json else stored["seconds"], "per_run": runs}
    for cond, s in summary.items():
        mark = "≥ " if s["censored"] else ""
        print(f"{cond:10s} reached 90% in {s['reached_90']}/{a.runs} runs; steps to 90% (a run that never reached "
              f"it counted at {a.steps:,}): mean {mark}{s['censored_mean_steps_to_90']:,.0f}, Kaplan–Meier median "
              f"{f'> {a.steps:,}' if s['km_median_steps_to_90'] is None else format(s['km_median_steps_to_90'], ',.0f')}; "
              f"final return / optimal {s['final_over_optimal']:.3f}")
    mark = {"=": "", "≥": "≥ ", "≤": "≤ ", "?": "? "}[vs["ratio_bound"]]
    print(f"skill / primitive, censored mean steps to 90%: {mark}{vs['ratio']:.3f} (95% interval "
          f"{vs['ratio_ci'][0]:.3f}–{vs['ratio_ci'][1]:.3f}; {vs['runs']} vs {vs['base_runs']} runs, "
          f"{vs['censored']} and {vs['base_censored']} censored); Mann–Whitney p {vs['mannwhitney_p']:.2g}, "
          f"P(skill faster) {vs['p_faster']:.2f}  ({out['seconds']:.0f} s)")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(Path(a.out), json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
