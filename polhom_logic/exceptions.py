"""The exception hierarchy of polhom_logic.

Every error the library raises on purpose derives from :class:`PolhomError`, and
each subclass also derives from the matching built-in exception, so callers can
catch either ``PolhomError`` or, say, ``ValueError``.

Examples
--------
>>> from polhom_logic.exceptions import MapError, PolhomError
>>> issubclass(MapError, PolhomError) and issubclass(MapError, ValueError)
True
>>> from polhom_logic.exceptions import ParameterError
>>> issubclass(ParameterError, PolhomError) and issubclass(ParameterError, ValueError)
True
"""

from __future__ import annotations

from sklearn.exceptions import NotFittedError as _SklearnNotFittedError

__all__ = [
    "PolhomError",
    "ParameterError",
    "MapError",
    "TaskError",
    "GrammarError",
    "RuleError",
    "SkillFormatError",
    "PolicyFormatError",
    "NoHomomorphism",
    "NotFittedError",
]


class PolhomError(Exception):
    """Root of every error raised by polhom_logic."""


class ParameterError(PolhomError, ValueError):
    """A function was given a parameter value it does not accept; the message starts with the parameter's name."""


class MapError(PolhomError, ValueError):
    """A map file or map text is malformed; the message names file, line and column."""


class TaskError(PolhomError, ValueError):
    """A task does not fit its world (a goal that is not a door, an unknown object, ...)."""


class GrammarError(PolhomError, ValueError):
    """A grammar file is malformed; the message names file, line and column."""


class RuleError(PolhomError, ValueError):
    """A rule is malformed or refers to an unknown feature."""


class SkillFormatError(PolhomError, ValueError):
    """A skill (general policy) file is malformed; the message names the JSON path."""


class PolicyFormatError(PolhomError, ValueError):
    """A policy graph file is malformed; the message names the JSON path."""


class NoHomomorphism(PolhomError, LookupError):
    """No homomorphic abstraction exists for the given policies."""


class NotFittedError(PolhomError, _SklearnNotFittedError):
    """An estimator was used before ``fit`` was called (also scikit-learn's ``NotFittedError``)."""
