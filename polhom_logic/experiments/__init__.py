"""Stage 8 — the thesis' experiments (SPEC §8), each one function and one ``polhom run`` command."""

from .task_types import E4_WORLDS, run_task_types, task_type_specs

__all__ = ["E4_WORLDS", "run_task_types", "task_type_specs"]
