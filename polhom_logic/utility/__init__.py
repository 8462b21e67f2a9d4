"""Stage 6 — utility: decision-reduction utility of policies and policy sets (thesis Chapter 5).

It scores the abstraction search, identifies task types, and chooses the action set.
"""

from .estimate import TaskSample, Utility, incremental_utility, option_table, sample_tasks, utility
from .scoring import UtilityGain

__all__ = ["UtilityGain", "TaskSample", "Utility", "incremental_utility", "option_table", "sample_tasks", "utility"]
from .task_types import TaskTypeNode, TaskTypes, candidate_splits, conflicts, identify_task_types

__all__ += ["TaskTypeNode", "TaskTypes", "candidate_splits", "conflicts", "identify_task_types"]
from .action_set import ActionSet, choose_action_set, exploration_weights

__all__ += ["ActionSet", "choose_action_set", "exploration_weights"]
from .lattice import LatticeResult, abstract_lattice

__all__ += ["LatticeResult", "abstract_lattice"]
