"""polhom_logic — policy homomorphism with rules you can read.

Turn situation-specific policies ("reach door A", "reach door B") into reusable
general skills by policy homomorphism, keeping every abstraction readable as logic.
The pipeline: domain → learning → policy graphs → features → rules → abstraction
→ utility → reuse; see ``docs/architecture.md``.
"""

from .exceptions import (GrammarError, MapError, NoHomomorphism, ParameterError, PolhomError, PolicyFormatError,
                         RuleError, SkillFormatError, TaskError)

__version__ = "0.1.0"

import logging as _logging

# the library logs through "polhom_logic.*" loggers and leaves the handlers to the application
_logging.getLogger(__name__).addHandler(_logging.NullHandler())

__all__ = [
    "__version__", "PolhomError", "MapError", "TaskError", "GrammarError", "RuleError", "SkillFormatError",
    "PolicyFormatError", "NoHomomorphism", "NotFittedError", "ParameterError",
]


def __getattr__(name: str):
    # ``NotFittedError`` derives from scikit-learn's: it is made when first asked for
    # (``polhom_logic.exceptions``), so that ``import polhom_logic`` does not import scikit-learn
    if name == "NotFittedError":
        from .exceptions import NotFittedError
        return NotFittedError
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
