"""The first rule that holds at one feature vector, over compiled interval arrays.

See :mod:`polhom_logic.kernels` for the conventions every kernel follows.
"""

from __future__ import annotations

from numba import njit

__all__ = ["first_rule"]


@njit(cache=True)
def first_rule(x, term_ptr, col, lo, hi, term_rule, allowed):
    """The first rule (in order) one of whose conjunctions holds on the feature vector ``x``; -1: none.

    Conjunction ``t`` is the literals ``term_ptr[t]:term_ptr[t + 1]``, each
    ``lo ≤ x[col] ≤ hi``; conjunctions are ordered by their rule ``term_rule[t]``;
    rules with ``allowed[r]`` false are skipped.

    Parameters
    ----------
    x : ndarray of float
        One state's feature vector.
    term_ptr, col : ndarray of int
    lo, hi : ndarray of float
    term_rule : ndarray of int
    allowed : ndarray of bool

    Returns
    -------
    int

    Examples
    --------
    >>> import numpy as np
    >>> from polhom_logic.rules import Literal, Rule
    >>> from polhom_logic.rules.compiled import CompiledRules
    >>> c = CompiledRules({"near": Rule.conjunction([Literal("DTF", "<=", 2.0, True)])}, ["DTF"])
    >>> int(first_rule(np.array([1.0]), c.term_ptr, c.col, c.lo, c.hi, c.term_rule, np.ones(1, dtype=bool)))
    0
    """
    for t in range(term_ptr.shape[0] - 1):
        r = term_rule[t]
        if not allowed[r]:
            continue
        ok = True
        for j in range(term_ptr[t], term_ptr[t + 1]):
            v = x[col[j]]
            if not (v >= lo[j] and v <= hi[j]):
                ok = False
                break
        if ok:
            return r
    return -1
