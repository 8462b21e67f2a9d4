"""Stage 8 — the thesis' experiments (thesis Chapter 7), each one function and one ``polhom run`` command."""

from .clean import run_clean
from .config import load_config, run_config
from .reuse import E1_NOVEL, E1_TRAINING, LEARNER, reach_door_specs, run_conditions, run_reuse
from .showcase import GRAMMAR_WORLDS, grammar_goal, grammar_on_world, grammar_world
from .task_types import E4_WORLDS, run_task_types, task_type_specs

__all__ = ["run_clean", "load_config", "run_config", "E1_NOVEL", "E1_TRAINING", "LEARNER", "reach_door_specs", "run_conditions", "run_reuse",
           "GRAMMAR_WORLDS", "grammar_goal", "grammar_on_world", "grammar_world",
           "E4_WORLDS", "run_task_types", "task_type_specs"]
