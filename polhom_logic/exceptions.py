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

``NotFittedError`` is also scikit-learn's, so either name catches it; it is defined the
first time it is asked for, so that importing the library does not import scikit-learn:

>>> import sklearn.exceptions
>>> from polhom_logic.exceptions import NotFittedError
>>> from polhom_logic.rules import RuleInducer
>>> try:
...     RuleInducer().predict([[0.0]])
... except sklearn.exceptions.NotFittedError as exc:
...     isinstance(exc, NotFittedError) and isinstance(exc, PolhomError)
True
"""

from __future__ import annotations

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
    """Root of every error raised by polhom_logic.

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> try:
    ...     load_map("nowhere")
    ... except PolhomError as exc:
    ...     type(exc).__name__
    'MapError'
    """


class ParameterError(PolhomError, ValueError):
    """A function was given a parameter value it does not accept; the message starts with the parameter's name.

    Examples
    --------
    >>> from polhom_logic.learning import q_learning
    >>> from polhom_logic.domain import GridWorld
    >>> try:
    ...     q_learning(GridWorld("e1_two_rooms"), gamma=2)
    ... except ValueError as exc:           # a ParameterError is a ValueError too
    ...     str(exc).split(":")[0]
    'gamma'
    """


class MapError(PolhomError, ValueError):
    """A map file or map text is malformed; the message names file, line and column.

    Examples
    --------
    >>> from polhom_logic.domain import parse_map
    >>> try:
    ...     parse_map("floor 0:\\n#D#\\n###\\n", source="bad.map")
    ... except MapError as exc:
    ...     str(exc).startswith("bad.map:")
    True
    """


class TaskError(PolhomError, ValueError):
    """A task does not fit its world (a goal that is not a door, an unknown object, ...).

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> try:
    ...     GridWorld("e1_two_rooms", ReachDoor(goal=7))
    ... except TaskError as exc:
    ...     isinstance(exc, ValueError)
    True
    """


class GrammarError(PolhomError, ValueError):
    """A grammar file is malformed; the message names file, line and column.

    Examples
    --------
    >>> from polhom_logic.features import parse_grammar
    >>> try:
    ...     parse_grammar("grammar g\\nnonsense", source="g.grammar")
    ... except GrammarError as exc:
    ...     str(exc).startswith("g.grammar:")
    True
    """


class RuleError(PolhomError, ValueError):
    """A rule is malformed or refers to an unknown feature.

    Examples
    --------
    >>> from polhom_logic.rules import Literal
    >>> try:
    ...     Literal("DTF", "~", 1.0)
    ... except RuleError:
    ...     "refused"
    'refused'
    """


class SkillFormatError(PolhomError, ValueError):
    """A skill (general policy) file is malformed; the message names the JSON path.

    Examples
    --------
    >>> from polhom_logic.abstraction import skill_from_json
    >>> try:
    ...     skill_from_json({"schema": "polhom_logic.skill", "version": 9}, source="s.json")
    ... except SkillFormatError as exc:
    ...     str(exc).split(": ")[:2]
    ['s.json', '$.version']
    """


class PolicyFormatError(PolhomError, ValueError):
    """A policy graph file is malformed; the message names the JSON path.

    Examples
    --------
    >>> from polhom_logic.policy import policy_from_json
    >>> try:
    ...     policy_from_json({"schema": "polhom_logic.policy"}, source="p.json")
    ... except PolicyFormatError as exc:
    ...     str(exc).startswith("p.json: $")
    True
    """


class NoHomomorphism(PolhomError, LookupError):
    """No homomorphic abstraction exists for the given policies.

    Examples
    --------
    >>> issubclass(NoHomomorphism, LookupError)
    True
    """


def _not_fitted_error() -> type:
    """Define :class:`NotFittedError` on first use: it derives from scikit-learn's, whose import
    (about 1 s) the stages that fit nothing — learning, options, reuse — should not pay for."""
    from sklearn.exceptions import NotFittedError as _SklearnNotFittedError

    class NotFittedError(PolhomError, _SklearnNotFittedError):
        """An estimator was used before ``fit`` was called (also scikit-learn's ``NotFittedError``).

        Examples
        --------
        >>> from polhom_logic.rules import RuleInducer
        >>> try:
        ...     RuleInducer().predict([[0.0]])
        ... except NotFittedError:
        ...     "not fitted"
        'not fitted'
        """

    NotFittedError.__module__, NotFittedError.__qualname__ = __name__, "NotFittedError"   # pickled by name
    return NotFittedError


def __getattr__(name: str):
    # PEP 562: ``NotFittedError`` is made the first time it is asked for, then kept
    if name == "NotFittedError":
        globals()[name] = cls = _not_fitted_error()
        return cls
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | {"NotFittedError"})
