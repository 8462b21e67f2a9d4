"""Stage 2 — learning situation-specific policies (thesis Section 3.1).

* :func:`value_iteration` and :func:`policy_evaluation` work on a world's explicit
  model with numpy, over all states at once.
* :func:`q_learning` is tabular Q-learning with Boltzmann exploration. Its hot loop
  is the compiled kernel :func:`polhom_logic.kernels.q_block` over the world's arrays;
  :func:`q_block_reference` is its readable twin (see ``benchmarks/bench_core.py``).

Exploration, as the thesis has it: Boltzmann soft-max over Q with temperature
``rho_t = rho_0 * exp(-lambda * t)``, held at the floor where about 10% of choices
are non-greedy. The soft-max is sampled exactly by inverting its cumulative
distribution at one uniform draw per step (drawn in numpy batches of 1,000). Q starts optimistic (at the goal
reward, an upper bound on any return): Q initialised to 0, as in the thesis, gets
stuck under Boltzmann exploration, because untried actions fall to negligible
probability; see ``docs/learning.md`` for the evidence and the chosen defaults.

Examples
--------
>>> from polhom_logic.domain import GridWorld, ReachDoor
>>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
>>> res = q_learning(w, steps=400_000, seed=0, stop_when_optimal=True)
>>> res.optimal, res.value_gap < 1e-6
(True, True)
"""

from .planning import (ENGINES, ValueIterationResult, check_engine, default_tolerance, greedy_policy, greedy_return,
                       policy_evaluation, sampled_return, value_gap, value_iteration)
from .qlearning import QLearningResult, q_block_reference, q_learning

__all__ = [
    "value_iteration",
    "ValueIterationResult",
    "policy_evaluation",
    "greedy_policy",
    "value_gap",
    "q_learning",
    "QLearningResult",
    "default_tolerance",
    "greedy_return",
    "sampled_return",
    "q_block_reference",
    "ENGINES",
    "check_engine",
]
