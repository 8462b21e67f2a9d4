"""Counts in words for the reports: ``1 policy``, ``2 policies``; a level never reached as such, not ``None``.
"""

from __future__ import annotations

_IRREGULAR = {"policy": "policies", "abstract state": "abstract states", "trash can": "trash cans"}


def counted(n: int, word: str, plural: str | None = None) -> str:
    """``n`` and ``word``, singular for 1 and plural otherwise (``word + 's'`` unless given).

    Examples
    --------
    >>> counted(1, "policy"), counted(2, "policy"), counted(0, "door"), counted(1234, "step")
    ('1 policy', '2 policies', '0 doors', '1,234 steps')
    """
    many = plural or _IRREGULAR.get(word) or (word[:-1] + "ies" if word.endswith("y") and word[-2:-1] not in "aeiou"
                                              else word + "s")
    return f"{n:,} {word if n == 1 else many}"


def steps_text(steps) -> str:
    """Steps to a level as a report prints them: ``12,000``, or ``not reached`` for ``None``.

    Examples
    --------
    >>> steps_text(12000), steps_text(None)
    ('12,000', 'not reached')
    """
    return "not reached" if steps is None else f"{int(steps):,}"
