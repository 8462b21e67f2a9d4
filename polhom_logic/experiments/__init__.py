"""Stage 8 — the thesis' experiments (thesis Chapter 7), each one function and one ``polhom run`` command.

The names below are imported when first used (``lazy_loader``, PEP 562), so that a worker
process that is sent :mod:`~polhom_logic.experiments.tasks` imports that module alone.
"""

import lazy_loader as _lazy

_EXPORTS = {
    "clean": ["run_clean"],
    "config": ["load_config", "run_config"],
    "reuse": ["E1_NOVEL", "E1_TRAINING", "LEARNER", "reach_door_specs", "run_conditions", "run_reuse"],
    "showcase": ["GRAMMAR_WORLDS", "grammar_goal", "grammar_on_world", "grammar_world"],
    "task_types": ["E4_WORLDS", "run_task_types", "task_type_specs"],
}
__getattr__, __dir__, _ = _lazy.attach(__name__, submodules=["tasks"], submod_attrs=_EXPORTS)
__all__ = [name for names in _EXPORTS.values() for name in names]
