"""What the abstraction search asks of a scorer, the default one, and the candidates it scores.

The search (:mod:`~polhom_logic.abstraction.search`) and the lattice
(:mod:`~polhom_logic.abstraction.lattice`) value candidate extensions and whole general
policies through a :class:`Scorer`. :class:`CoverageScore` counts mapped states; the
utility stage supplies :class:`polhom_logic.utility.UtilityGain`, the thesis' decision
reduction. The abstraction stage imports nothing from the utility stage: it is handed its
scorer.

References
----------
S. Rajendran, *Autonomous abstraction of policies based on policy homomorphism*,
PhD thesis, UT Arlington, 2009: Tables 6.1 and 6.2 (the search), Chapter 5 (utility as the score).
"""

from __future__ import annotations

from typing import NamedTuple, Protocol, runtime_checkable

from ..exceptions import ParameterError

__all__ = ["Scorer", "CoverageScore", "Candidate", "Choice", "check_scorer"]

_METHODS = ("check", "bound_part", "gain", "commit", "fork", "value")


@runtime_checkable
class Scorer(Protocol):
    """The scorer protocol of the abstraction search.

    ``groups`` and ``covered`` are ``{policy index: state ids}``; the search calls
    :meth:`check` once with the policies it abstracts, then per step :meth:`bound_part`
    (an upper bound on the score of any candidate drawn from one policy's group; the
    bound of a candidate is the sum over its policies, so the search caches the terms),
    :meth:`gain` (the score of mapping ``covered``) and :meth:`commit` (it was taken);
    :meth:`fork` is an independent copy for a search continued from this one, and
    :meth:`value` the score of a whole general policy over some of its policies, by which
    a lattice keeps a node only when it adds to its parent's.

    Examples
    --------
    A scorer that values a state by its id (any class with these methods is one):

    >>> class ById(CoverageScore):
    ...     def bound_part(self, i, states):
    ...         return float(sum(states))
    ...     def gain(self, covered):
    ...         return float(sum(sum(v) for v in covered.values()))
    >>> isinstance(ById(), Scorer), isinstance(object(), Scorer)
    (True, False)
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> from polhom_logic.abstraction import abstract_policies
    >>> len(abstract_policies(load_reach_door_policies(), scorer=ById(), max_states=2).general.states)
    3
    """

    def check(self, bases) -> None: ...

    def bound_part(self, i: int, states) -> float: ...

    def gain(self, covered: dict) -> float: ...

    def commit(self, covered: dict, action: str) -> None: ...

    def fork(self) -> "Scorer": ...

    def value(self, general, names) -> float: ...


def check_scorer(scorer) -> None:
    """Refuse an object that lacks a method of :class:`Scorer`, naming what it lacks.

    Parameters
    ----------
    scorer : object
        What was given as a scorer.

    Raises
    ------
    ParameterError
        Naming the methods it lacks.

    Examples
    --------
    >>> check_scorer(CoverageScore())
    >>> check_scorer(object())
    Traceback (most recent call last):
    ...
    polhom_logic.exceptions.ParameterError: scorer: expected a Scorer (check, bound_part, gain, commit, fork, value), got object, which lacks check, bound_part, gain, commit, fork, value
    """
    missing = [m for m in _METHODS if not callable(getattr(scorer, m, None))]
    if missing:
        raise ParameterError(f"scorer: expected a Scorer ({', '.join(_METHODS)}), got {type(scorer).__name__}, "
                             f"which lacks {', '.join(missing)}")


class CoverageScore:
    """The default scorer: the number of states a candidate newly maps.

    Examples
    --------
    >>> sc = CoverageScore()
    >>> sc.bound_part(0, [1, 2, 3]), sc.gain({0: [1, 2]})
    (3.0, 2.0)
    >>> isinstance(sc, Scorer)
    True
    """

    def check(self, bases) -> None:
        """Any policies will do."""

    def bound_part(self, i: int, states) -> float:
        """Policy ``i``'s term of a candidate's bound: every state of its group."""
        return float(len(states))

    def gain(self, covered: dict) -> float:
        """The states newly mapped."""
        return float(sum(len(v) for v in covered.values()))

    def commit(self, covered: dict, action: str) -> None:
        """Nothing to remember: the gain depends on ``covered`` alone."""

    def fork(self) -> "CoverageScore":
        """The same scorer (it keeps no state)."""
        return self

    def value(self, general, names) -> float:
        """The states of the policies ``names`` that ``general`` maps, all its levels included."""
        names = set(names)
        total = sum(len(m.h) for m in general.mappings if m.name in names)
        for node in general.levels:
            total += sum(len(h) for name, h in node.h.items() if name in names)
        return float(total)


class Candidate(NamedTuple):
    """One extension the search could take: its score, constraint solution, rule and the states it maps.

    Parameters
    ----------
    score : float
        Its scorer's gain.
    solution : dict
        ``{policy index: (action, block signature)}``: the frontier group taken from each policy.
    rule : Rule
        The conjunction induced for it.
    covered : dict
        ``{policy index: state ids}``: the states of those groups its rule holds on.

    Examples
    --------
    >>> c = Candidate(3.0, {0: ("FORWARD", (("goal", 1.0),))}, None, {0: [4, 5, 6]})
    >>> c.score, c.covered[0]
    (3.0, [4, 5, 6])
    """

    score: float
    solution: dict
    rule: object
    covered: dict


class Choice(NamedTuple):
    """A step's outcome: the best :class:`Candidate` (``None`` if none had a rule), how many were tried, and all that had one.

    Parameters
    ----------
    best : Candidate or None
        The highest-scoring candidate that had a rule.
    tried : int
        How many candidates had a rule induced.
    candidates : list of Candidate
        Every candidate that had a rule, best first; filled only when the step was asked
        to keep them all (``keep_all``), empty otherwise.

    Examples
    --------
    >>> Choice(None, 4, []).best is None
    True
    """

    best: Candidate | None
    tried: int
    candidates: list
