"""Benchmark: the compiled core — learning loops, skill decisions, the Gymnasium step, first-call cost.

Prints the figures and writes ``benchmarks/results/core.json``. Targets (issue 12) are
printed beside the figures, never asserted:

* Q-learning >= 10x the pure-Python loop it replaced (0.78M steps/s on this machine, the
  last figure of ``bench_learning.py`` before the kernels) and >= 0.5x a plain compiled
  loop (epsilon-greedy tabular Q-learning over the same arrays, nothing else) timed beside it;
* SMDP Q-learning with options >= 3M primitive steps/s;
* one skill decision at a single state <= 50 us;
* the Gymnasium adapter >= 200k steps/s through ``env.step``;
* with ``--experiments``: E1 (30 runs) end to end <= 20 s, E3 and E6 (30 runs each) <= 10 min.

    python benchmarks/bench_core.py [--experiments [--out runs]] [--jobs 2]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from numba import njit

from polhom_logic._io import atomic_write_text
from polhom_logic.abstraction import abstract_policies
from polhom_logic.domain import GridWorld, ReachDoor, load_map
from polhom_logic.experiments import reach_door_specs
from polhom_logic.learning import q_learning, value_iteration
from polhom_logic.domain import door_binding
from polhom_logic.policy import policy_graph
from polhom_logic.reuse import general_options, macro_table, smdp_q_learning

PYTHON_LOOP_BEFORE = 780_344      # steps/s of the pure-Python q_learning, bench_learning.py before the kernels


@njit(cache=True)
def plain_loop(nxt, cum, rew, dne, starts, steps, seed):
    """The calibration loop: epsilon-greedy tabular Q-learning over a world's arrays, nothing else."""
    np.random.seed(seed)
    S, A = nxt.shape[0], nxt.shape[1]
    Q = np.zeros((S, A))
    s = starts[0]
    for _ in range(steps):
        if np.random.random() < 0.1:
            a = np.random.randint(A)
        else:
            a = 0
            for b in range(1, A):
                if Q[s, b] > Q[s, a]:
                    a = b
        u = np.random.random()
        k = 0 if u < cum[s, a, 0] else (1 if u < cum[s, a, 1] else 2)
        s2 = nxt[s, a, k]
        m = Q[s2, 0]
        for b in range(1, A):
            m = max(m, Q[s2, b])
        target = rew[s, a, k] + (0.0 if dne[s, a, k] else 0.99 * m)
        Q[s, a] += 0.5 * (target - Q[s, a])
        s = starts[np.random.randint(starts.shape[0])] if dne[s, a, k] else s2
    return Q


def learning(steps: int) -> dict:
    w = GridWorld("e1_novel_four_rooms", ReachDoor(goal=0), stochastic=True)
    q_learning(w, steps=2000, seed=0)                    # compiled and loaded once
    plain_loop(w.next_state, w.cum_prob, w.reward, w.done, w.start_states, 1000, 0)
    kern, plain, ref = [], [], []
    for rep in range(3):
        r = q_learning(w, steps=steps, seed=rep)
        kern.append(r.steps / r.seconds)
        tic = time.perf_counter()
        plain_loop(w.next_state, w.cum_prob, w.reward, w.done, w.start_states, steps, rep)
        plain.append(steps / (time.perf_counter() - tic))
    r = q_learning(w, steps=20_000, seed=0, engine="reference")
    ref.append(r.steps / r.seconds)
    out = {"world": "e1_novel_four_rooms (stochastic)", "steps": steps, "kernel_steps_per_s": round(max(kern)),
           "plain_compiled_loop_steps_per_s": round(max(plain)), "reference_python_steps_per_s": round(max(ref)),
           "python_loop_before_steps_per_s": PYTHON_LOOP_BEFORE}
    out["vs_python_before"] = round(out["kernel_steps_per_s"] / PYTHON_LOOP_BEFORE, 2)
    out["vs_plain_compiled"] = round(out["kernel_steps_per_s"] / out["plain_compiled_loop_steps_per_s"], 2)
    out["met"] = out["vs_python_before"] >= 10 and out["vs_plain_compiled"] >= 0.5
    print(f"q_learning: {out['kernel_steps_per_s']:,} steps/s = {out['vs_python_before']}x the Python loop before "
          f"(target 10x), {out['vs_plain_compiled']}x a plain compiled loop at {out['plain_compiled_loop_steps_per_s']:,} "
          f"(target 0.5x); readable reference {out['reference_python_steps_per_s']:,} steps/s")
    return out


def e1_general():
    graphs = []
    for spec in reach_door_specs():
        w = spec.build()
        graphs.append(policy_graph(w, value_iteration(w)[1]))
    return abstract_policies(graphs).general


def smdp(gp, steps: int) -> dict:
    grid = load_map("e1_novel_three_rooms")
    out = {}
    for stochastic in (False, True):
        world = GridWorld(grid, ReachDoor(goal=grid.goal_door), stochastic=stochastic)
        v = value_iteration(world)[0]
        for cond, opts in (("primitive", []), ("general", general_options(gp, world))):
            table = None if stochastic else macro_table(world, opts, 0.99)
            smdp_q_learning(world, opts, steps=2000, seed=0, v_star=v, table=table, eval_every=2000)
            res = smdp_q_learning(world, opts, steps=steps, seed=0, v_star=v, table=table, eval_every=steps)
            key = f"{'stochastic' if stochastic else 'deterministic'}_{cond}"
            out[key] = {"steps_per_s": round(res.steps / res.seconds), "option_calls": res.option_calls}
            print(f"smdp {key:<24} {res.steps / res.seconds:>12,.0f} primitive steps/s ({res.option_calls:,} option calls; "
                  "target 3,000,000)")
    out["met"] = all(v["steps_per_s"] >= 3_000_000 for v in out.values())
    return out


def decision(gp) -> dict:
    w = GridWorld("e1_novel_four_rooms", ReachDoor(goal=0))
    G = door_binding(w.grid, 0)
    fast = gp.compile()
    raws = [{k: int(v[s]) for k, v in w.attributes.items()} for s in range(0, w.n_states, 11)]
    fast.decide(raws[0], G)
    tic = time.perf_counter()
    for raw in raws:
        fast.decide(raw, G)
    us = (time.perf_counter() - tic) / len(raws) * 1e6
    tic = time.perf_counter()
    for raw in raws[:50]:
        gp.which(raw, G)
    which_us = (time.perf_counter() - tic) / 50 * 1e6
    print(f"one skill decision: {us:.1f} us with CompiledPolicy.decide ({len(gp.states)} abstract states; target 50 us), "
          f"{which_us:.1f} us through GeneralPolicy.which (checks the compiled form is current)")
    return {"decide_us": round(us, 2), "which_us": round(which_us, 2), "abstract_states": len(gp.states), "met": us <= 50}


def gym_step(n: int) -> dict:
    import gymnasium as gym

    import polhom_logic.envs.gymnasium_env  # noqa: F401

    out = {}
    for observation in ("id", "dict"):
        for stochastic in (False, True):
            env = gym.make("polhom_logic/GridWorld-v0", world="e1_novel_four_rooms", stochastic=stochastic,
                           observation=observation)
            acts = np.random.default_rng(0).integers(3, size=n).tolist()
            for label, target in (("gym.make", env), ("unwrapped", env.unwrapped)):
                target.reset(seed=0)
                tic = time.perf_counter()
                for a in acts:
                    _, _, term, trunc, _ = target.step(a)
                    if term or trunc:
                        target.reset()
                rate = n / (time.perf_counter() - tic)
                out[f"{observation}_{'stochastic' if stochastic else 'deterministic'}_{label}"] = round(rate)
    out["met"] = min(v for k, v in out.items() if k.startswith("id_") and k.endswith("gym.make")) >= 200_000
    print("gymnasium env.step: " + ", ".join(f"{k} {v:,}/s" for k, v in out.items() if k != "met") + " (target 200,000)")
    return out


def first_call() -> dict:
    """The kernels' compile cost in a fresh process with an empty cache, then the load cost from the cache."""
    code = ("import time; t=time.perf_counter(); from polhom_logic.domain import GridWorld; "
            "from polhom_logic.learning import q_learning; from polhom_logic.reuse import smdp_q_learning; "
            "w=GridWorld('e1_two_rooms'); q_learning(w, steps=1000); smdp_q_learning(w, [], steps=1000); "
            "print(time.perf_counter()-t)")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        runs = [float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                     check=True).stdout) for _ in range(2)]
    print(f"first call (import, one Q-learning and one SMDP run): {runs[0]:.1f} s compiling, {runs[1]:.1f} s from the cache")
    return {"compile_s": round(runs[0], 2), "cached_s": round(runs[1], 2)}


def experiments(jobs: int, keep: str | None) -> dict:
    from polhom_logic.experiments import run_clean, run_reuse

    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        d = keep or tmp
        for name, fn in (("E1", lambda: run_reuse(Path(d) / "E1", runs=30, jobs=jobs, progress=False)),
                         ("E3", lambda: run_clean(Path(d) / "E3", experiment="E3", runs=30, jobs=jobs, progress=False)),
                         ("E6", lambda: run_clean(Path(d) / "E6", experiment="E6", runs=30, jobs=jobs, progress=False))):
            tic = time.perf_counter()
            r = fn()
            sec = time.perf_counter() - tic
            out[name] = {"seconds": round(sec, 1), "parts": r["seconds"], "target_s": 20 if name == "E1" else 600}
            out[name]["met"] = sec <= out[name]["target_s"]
            print(f"{name}, 30 runs, --jobs {jobs}: {sec:.1f} s (target {out[name]['target_s']} s) {r['seconds']}", flush=True)
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--experiments", action="store_true", help="also E1, E3 and E6 with 30 runs each")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--steps", type=int, default=3_000_000)
    ap.add_argument("--out", help="keep the experiments' output folders here (OUT/E1, OUT/E3, OUT/E6)")
    a = ap.parse_args(argv)
    result = {"learning": learning(a.steps)}
    gp = e1_general()
    result["smdp"] = smdp(gp, a.steps)
    result["decision"] = decision(gp)
    result["gymnasium"] = gym_step(200_000)
    result["first_call"] = first_call()
    path = Path(__file__).parent / "results" / "core.json"
    if a.experiments:
        result["experiments"] = experiments(a.jobs, a.out)
    elif path.exists() and "experiments" in json.loads(path.read_text()):
        # keep the end-to-end figures of the last --experiments run (they take minutes)
        result["experiments"] = json.loads(path.read_text())["experiments"]
    atomic_write_text(path, json.dumps(result, indent=1) + "\n")
    return result


if __name__ == "__main__":
    main()
