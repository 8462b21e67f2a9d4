"""Compiled step-by-step loops: Q-learning, SMDP Q-learning with options, greedy rollouts.

The learning stages hand these kernels a world's arrays (``next_state``, cumulative
outcome probabilities, ``reward``, ``done``), the learner's tables and a buffer of random
numbers drawn from the caller's seeded :class:`numpy.random.Generator`; the kernels draw
nothing themselves, so the same seed gives the same result whatever runs the loop. Each
kernel has a readable pure-Python twin beside the code that calls it
(:func:`polhom_logic.learning.q_block_reference`, :func:`polhom_logic.reuse.reference.smdp_reference`),
and the tests pin every kernel to its twin exactly (same buffers in, same Q out). The rule
kernels are pinned to the rules' own evaluation (``tests/test_compiled_rules.py``), and the
tree builder to scikit-learn's ``DecisionTreeClassifier`` (``tests/test_tree_kernel.py``).

The kernels are grouped by the stage that runs them — :mod:`~polhom_logic.kernels.learning` (Q-learning),
:mod:`~polhom_logic.kernels.options` (option outcomes, rollouts), :mod:`~polhom_logic.kernels.smdp` (SMDP Q-learning, model backups,
the planning sweep), :mod:`~polhom_logic.kernels.rules` (the first rule that holds), :mod:`~polhom_logic.kernels.tree` (the decision tree rule induction grows), :mod:`~polhom_logic.kernels.utility` — with
their shared helpers in ``_common``; every name is importable from this package.

Compiled with numba (``cache=True``: a process loads the machine code a previous one
wrote instead of compiling again; see ``docs/decisions.md`` for the first-call cost).

State vectors
-------------
Kernels that stop and resume (at an evaluation point, or when the random buffer runs
low) keep their position in a small int64 array ``st``:

* Q-learning: ``[s, episode_length, episodes]``;
* SMDP: ``[s, episode_steps, episodes, option_calls, option_steps, t, buffer_index,
  in_episode, model_overflow]`` (see :data:`SMDP_STATE`).

References
----------
S. Rajendran, "Autonomous abstraction of policies based on policy homomorphism",
PhD thesis, University of Texas at Arlington, 2009, Section 2.3 (Q-learning) and
Section 7.1 (options and SMDP Q-learning).
"""

from __future__ import annotations

from ._common import SLIP_VISITS
from .learning import q_block
from .options import option_outcome, rollout_return, macro_outcomes, greedy_chain_returns
from .tree import grow_tree, dense_ranks
from .smdp import SMDP_STATE, MODEL_ENDS, smdp_buffer_need, model_backup, outcome_slot, option_model, option_backup, model_sweep, consistent_update, smdp_run, cumulative_weights
from .rules import (first_rule, first_rules, first_rules_sorted, rows_where, rows_where_sorted, rows_where_distinct,
                    any_in_box, prune_literals, implied_literals)
from .utility import utility_delta, utility_terms

__all__ = ["q_block", "smdp_run", "option_outcome", "rollout_return", "macro_outcomes", "greedy_chain_returns", "first_rule", "utility_delta", "utility_terms",
           "SMDP_STATE", "SLIP_VISITS", "MODEL_ENDS", "model_backup", "option_model", "option_backup", "model_sweep", "outcome_slot", "cumulative_weights",
           "smdp_buffer_need", "grow_tree", "dense_ranks", "rows_where", "rows_where_sorted", "rows_where_distinct", "any_in_box", "first_rules", "first_rules_sorted", "prune_literals", "implied_literals", "consistent_update"]
