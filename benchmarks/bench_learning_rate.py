"""Evidence for the default visit-count exponent ``omega`` of stochastic Q-learning.

The thesis' rate is ``alpha_n = 1 / (1 + visits(s, a))`` in stochastic worlds. That is
``omega = 1`` of the family ``1 / (1 + visits) ** omega``. This sweep learns three
stochastic E1 policies with omega in {0.55, 0.6, 0.7, 1.0} and two seeds each, stops when
the greedy policy's value gap is <= 0.5 (the stochastic tolerance) or after 6M steps, and
writes ``benchmarks/results/learning_rate.json``. Takes about 15 minutes on one core.

    python benchmarks/bench_learning_rate.py
"""

from __future__ import annotations

import json
from pathlib import Path

from polhom_logic._io import atomic_write_text
from polhom_logic.domain import GridWorld, ReachDoor
from polhom_logic.learning import greedy_policy, policy_evaluation, q_learning, value_iteration


def main() -> list[dict]:
    rows = []
    for name, goal in [("e1_two_rooms", 0), ("e1_four_rooms", 1), ("e1_four_rooms", 2)]:
        w = GridWorld(name, ReachDoor(goal=goal), stochastic=True)
        V, _ = value_iteration(w)
        for omega in (0.55, 0.6, 0.7, 1.0):
            for seed in (0, 1):
                r = q_learning(w, steps=6_000_000, seed=seed, stop_when_optimal=True, check_every=100_000,
                               omega=omega, v_star=V)
                gaps = (V - policy_evaluation(w, greedy_policy(r.q)))[w.start_states]
                rows.append({"world": name, "goal": goal, "omega": omega, "seed": seed, "steps": r.steps,
                             "gap": r.value_gap, "mean_gap": float(gaps.mean())})
                print(rows[-1], flush=True)
    out = Path(__file__).parent / "results" / "learning_rate.json"
    atomic_write_text(out, json.dumps(rows, indent=1) + "\n")
    return rows


if __name__ == "__main__":
    main()
