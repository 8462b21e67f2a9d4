"""SMDP learning of MiniGrid's own task through the skill wrapper: with the REACH DOOR skill vs primitives only.

Each run is one layout of ``--env`` (default MultiRoom-N4-S5; seed ``--first-seed`` + r): the
agent learns to reach its Goal tile by tabular SMDP Q-learning over MiniGrid's left, right,
forward and toggle (``--actions``), with or without the skill's options (``reach_door[k]``
for the layout's doors), the same learner settings for both. The learning episodes start
anywhere in the layout (exploring starts: from the env's own start neither learner's greedy
policy reaches the Goal in 300,000 steps). Two learners:

* ``--learner env`` (default) steps the live env through the wrapper
  (:func:`polhom_logic.envs.skill_wrapper.learn_with_options`, a Python loop over MiniGrid's
  own ``step``); the greedy policy runs one episode from the env's start after every
  ``--eval-every`` primitive steps, its return in MiniGrid's units (``1 − 0.9 t / T``), and the
  levels are shares of the shortest episode's return (a breadth-first search over positions,
  directions and open doors).
* ``--learner model`` reads the layout's transitions off the env
  (:func:`polhom_logic.envs.minigrid_mdp.minigrid_mdp`: MiniGrid's own steps, reward 1 at the
  Goal) and learns with the compiled learner (:func:`polhom_logic.reuse.smdp_q_learning`,
  the skill's options as arrays from :func:`~polhom_logic.envs.minigrid_mdp.minigrid_options`);
  exploring starts are every cell and direction with the doors and objects as the reset leaves
  them (:func:`~polhom_logic.envs.minigrid_mdp.layout_starts`, as the live learner places the agent);
  the greedy policy is evaluated exactly, at step 0 and every ``--eval-every`` steps, as the
  library's normalised discounted return (1: a shortest episode; at γ = 0.99, 90% is at most
  10 steps longer, 99% one step).

Reported per condition: the runs reaching 90% and 99% of optimal, censored mean steps (a run
that never reaches a level counts at the budget) with 95% bootstrap intervals, Kaplan–Meier
medians, the final return and the runs whose final greedy policy reaches the Goal; and skill
over primitive with the runs each side and the censored ones. Writes
``benchmarks/results/minigrid_learning.json`` (or ``--out``).

    polhom run E1 --runs 1 --out out/e1     # or any REACH DOOR skill file
    python benchmarks/bench_minigrid_learning.py --skill SKILL.json [--runs 30] [--steps 300000]
    python benchmarks/bench_minigrid_learning.py --skill SKILL.json --learner model --env MiniGrid-MultiRoom-N6-v0 \
        --steps 1000000 --out benchmarks/results/minigrid_learning_N6.json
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


CONDITIONS = ("primitive", "skill")


def _make(env_id: str, seed: int):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)      # MultiRoom-v0 is kept: the runs before v1 used it
        base = gym.make(env_id)
        base.reset(seed=seed)
    return base


def one_run(args) -> dict:
    """Both conditions on one layout, through the live env (``--learner env``)."""
    skill_path, env_id, layout, steps, eval_every, settings, actions = args
    skill = load_skill(skill_path)
    out = {"run": layout}
    for cond in CONDITIONS:
        env = SkillOptions(_make(env_id, layout), skill)           # one option per door of this layout
        env.reset(seed=layout)
        d = shortest_episode(env)
        optimal = 1 - 0.9 * d / env.unwrapped.max_steps
        tic = time.perf_counter()
        r = learn_with_options(env, steps=steps, seed=1000 + layout, optimal=optimal, actions=actions,
                               layout_seed=layout, eval_every=eval_every, use_options=cond == "skill", **settings)
        out[cond] = {"steps_to_90": r.curve.steps_to(0.9), "steps_to_99": r.curve.steps_to(0.99),
                     "final_return": float(r.curve.returns[-1]), "optimal": optimal, "shortest": d,
                     "reaches_goal": bool(r.curve.returns[-1] > 0), "episodes": r.episodes,
                     "option_calls": r.option_calls, "option_steps": r.option_steps, "seconds": time.perf_counter() - tic}
    return out


def one_run_model(args) -> dict:
    """Both conditions on one layout, on its tabular model with the compiled learner (``--learner model``)."""
    from polhom_logic.envs.minigrid_mdp import layout_starts, minigrid_mdp, minigrid_options
    from polhom_logic.learning import value_iteration
    from polhom_logic.reuse import smdp_q_learning
    skill_path, env_id, layout, steps, eval_every, settings, actions = args
    tic = time.perf_counter()
    env = _make(env_id, layout)
    mdp = minigrid_mdp(env, actions=actions)
    options = minigrid_options(load_skill(skill_path), env, mdp, start=settings.get("start", "any"))
    gamma = settings["gamma"]
    v_star = value_iteration(mdp, gamma=gamma).v
    v0 = float(v_star[mdp.start_states[0]])
    out = {"run": layout, "states": mdp.n_states, "options": len(options), "model_seconds": time.perf_counter() - tic,
           "shortest": None if v0 <= 0 else int(round(1 + np.log(v0) / np.log(gamma)))}
    for cond in CONDITIONS:
        tic = time.perf_counter()
        r = smdp_q_learning(mdp, options if cond == "skill" else [], steps=steps, gamma=gamma,
                            epsilon=settings["epsilon"], alpha=settings["alpha"], q_init=settings["q_init"],
                            option_q_init=settings.get("option_q_init"),
                            intra_option=settings.get("intra_option", True),
                            seed=1000 + layout, eval_every=eval_every, eval_at="every", v_star=v_star,
                            episode_starts=layout_starts(mdp) if settings["exploring_starts"] else "task",
                            max_episode_steps=env.unwrapped.max_steps)
        c = r.curve
        out[cond] = {"steps_to_90": c.steps_to(0.9), "steps_to_99": c.steps_to(0.99),
                     "final_return": float(c.returns[-1]), "optimal": float(c.optimal),
                     "reaches_goal": bool(c.returns[-1] > 0), "auc": float(c.auc()), "episodes": r.episodes,
                     "option_calls": r.option_calls, "option_steps": r.option_steps,
                     "seconds": time.perf_counter() - tic}
    return out


def summarise(runs: list, budget: int, level: str = "90"):
    """Per condition: runs reaching the level and the censored statistics of their steps (a run that never reaches
    it counts at the budget, so a mean with censored runs is a lower bound); skill against primitive over every
    run: the ratio of censored means with its bound ("≤" when only primitive runs are censored), interval, medians,
    Mann–Whitney p and the probability of improvement (:func:`polhom_logic.reuse.compare_times`)."""
    from polhom_logic.reuse import bootstrap_interval, compare_times, kaplan_meier_median
    summary, times = {}, {}
    key = f"steps_to_{level}"
    if not any(key in r[cond] for r in runs for cond in CONDITIONS):
        return None, None                        # a file written before the level was recorded
    for cond in CONDITIONS:
        hit = [r[cond].get(key) for r in runs]
        t = np.array([budget if h is None else h for h in hit], dtype=float)
        ok = np.array([h is not None for h in hit])
        times[cond] = (t, ok)
        summary[cond] = {f"reached_{level}": int(ok.sum()), "runs": len(runs), "censored": int((~ok).sum()),
                         f"censored_mean_steps_to_{level}": float(t.mean()), "ci": bootstrap_interval(t),
                         f"km_median_steps_to_{level}": kaplan_meier_median(t, ok),
                         "final_over_optimal": float(np.mean([r[cond]["final_return"] / r[cond]["optimal"] for r in runs])),
                         "final_reaches_goal": int(sum(r[cond].get("reaches_goal", r[cond]["final_return"] > 0)
                                                       for r in runs))}
    return summary, compare_times(*times["skill"], *times["primitive"])


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skill")
    ap.add_argument("--env", default=ENV, help=f"a MiniGrid env id with a Goal tile (default {ENV})")
    ap.add_argument("--first-seed", type=int, default=0, help="run r learns the layout of seed FIRST_SEED + r")
    ap.add_argument("--learner", choices=("env", "model"), default="env",
                    help="env: the live env through the wrapper; model: its tabular model, the compiled learner")
    ap.add_argument("--actions", default="left,right,forward,toggle",
                    help="MiniGrid actions learned over, by name (add pickup where a key opens a locked door)")
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--steps", type=int, default=300_000)
    ap.add_argument("--eval-every", type=int, default=1000)
    ap.add_argument("--epsilon", type=float, default=0.1)
    ap.add_argument("--alpha", type=float, help="step size (default: 0.5 live, 1 on the model, which is deterministic)")
    ap.add_argument("--gamma", type=float, help="discount (default: 0.9 live, 0.99 on the model; docs/decisions.md)")
    ap.add_argument("--q-init", type=float, default=0.0)
    ap.add_argument("--option-q-init", type=float, help="the options' initial value (--learner model; default --q-init)")
    ap.add_argument("--intra-option", choices=("path", "all"), default="path",
                    help="--learner model: intra-option learning along the run option's path, or also every option "
                         "consistent with each primitive step")
    ap.add_argument("--no-exploring-starts", action="store_true", help="every episode from the env's own start")
    ap.add_argument("--start", choices=("any", "top"), default="any",
                    help="--learner model: a lattice's options start wherever it decides, or only where its top node "
                         "does (then go on by every node)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--from-json", help="recompute the statistics of a results file's stored runs (learns nothing)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "minigrid_learning.json"))
    a = ap.parse_args(argv)
    if not a.skill and not a.from_json:
        ap.error("--skill: expected a REACH DOOR skill file (or --from-json FILE to recompute stored runs)")
    from polhom_logic.envs.minigrid_mdp import MINIGRID_CODES
    names = [n.strip() for n in a.actions.split(",") if n.strip()]
    bad = [n for n in names if n not in MINIGRID_CODES]
    if bad or not names:
        ap.error(f"--actions: expected MiniGrid action names ({', '.join(MINIGRID_CODES)}), got {a.actions!r}")
    live = a.learner == "env"
    settings = {"epsilon": a.epsilon, "alpha": a.alpha if a.alpha is not None else (0.5 if live else 1.0),
                "gamma": a.gamma if a.gamma is not None else (0.9 if live else 0.99), "q_init": a.q_init,
                "exploring_starts": not a.no_exploring_starts}
    if a.option_q_init is not None:
        if live:
            ap.error("--option-q-init: only with --learner model")
        settings["option_q_init"] = a.option_q_init
    if a.start == "top":
        if live:
            ap.error("--start top: only with --learner model")
        settings["start"] = "top"
    if a.intra_option == "all":
        if live:
            ap.error("--intra-option all: only with --learner model")
        settings["intra_option"] = "all"
    tic = time.perf_counter()
    if a.from_json:              # the statistics again from stored runs: nothing is learned
        stored = json.loads(Path(a.from_json).read_text())
        runs, a.steps, a.runs = stored["per_run"], stored["steps"], stored["runs"]
        settings, a.eval_every, a.skill = stored["settings"], stored["eval_every"], stored["skill"]
        a.env, a.learner, a.first_seed = stored.get("env", ENV), stored.get("learner", "env"), stored.get("first_seed", 0)
        names = stored.get("actions", names)
    else:
        codes = [MINIGRID_CODES[n] for n in names] if live else names
        work = [(a.skill, a.env, a.first_seed + r, a.steps, a.eval_every, settings, codes) for r in range(a.runs)]
        with ProcessPoolExecutor(a.jobs) as pool:
            runs = list(pool.map(one_run if live else one_run_model, work))
    summary, vs = summarise(runs, a.steps)
    summary99, vs99 = summarise(runs, a.steps, "99")
    out = {"env": a.env, "learner": a.learner, "first_seed": a.first_seed, "actions": names, "skill": a.skill,
           "runs": a.runs, "steps": a.steps, "eval_every": a.eval_every, "settings": settings, "summary": summary,
           "skill_vs_primitive_steps_to_90": vs, "summary_99": summary99, "skill_vs_primitive_steps_to_99": vs99,
           "seconds": time.perf_counter() - tic if not a.from_json else stored["seconds"], "per_run": runs}
    print(f"{a.env}, {a.runs} layouts from seed {a.first_seed}, learner {a.learner}, {a.steps:,} steps each")
    for level, summ, v in (("90", summary, vs), ("99", summary99, vs99)):
        if summ is None:
            print(f"steps to {level}%: not recorded in {a.from_json}")
            continue
        for cond, s in summ.items():
            mark = "≥ " if s["censored"] else ""
            median = s[f"km_median_steps_to_{level}"]
            print(f"{cond:10s} reached {level}% in {s[f'reached_{level}']}/{a.runs} runs; steps to {level}% (a run that "
                  f"never reached it counted at {a.steps:,}): mean {mark}{s[f'censored_mean_steps_to_{level}']:,.0f} "
                  f"[{s['ci'][0]:,.0f}, {s['ci'][1]:,.0f}], Kaplan–Meier median "
                  f"{f'> {a.steps:,}' if median is None else format(median, ',.0f')}"
                  + (f"; final return / optimal {s['final_over_optimal']:.3f}, final greedy policy reaches the Goal "
                     f"in {s['final_reaches_goal']}/{a.runs}" if level == "90" else ""))
        mark = {"=": "", "≥": "≥ ", "≤": "≤ ", "?": "? "}[v["ratio_bound"]]
        print(f"skill / primitive, censored mean steps to {level}%: {mark}{v['ratio']:.3f} (95% interval "
              f"{v['ratio_ci'][0]:.3f}–{v['ratio_ci'][1]:.3f}; {v['runs']} vs {v['base_runs']} runs, "
              f"{v['censored']} and {v['base_censored']} censored); Mann–Whitney p {v['mannwhitney_p']:.2g}, "
              f"P(skill faster) {v['p_faster']:.2f}")
    print(f"({out['seconds']:.0f} s)")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(Path(a.out), json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
