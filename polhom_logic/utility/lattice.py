"""The thesis' generalisation lattice: :func:`~polhom_logic.abstraction.lattice.build_lattice` kept by utility.

The abstraction stage builds the lattice (maximal subsets, each policy alone, rules
secured and widened: :mod:`polhom_logic.abstraction.lattice`); this stage supplies its
scorer. The policies' trajectories are sampled once, and :class:`UtilityGain` over them
scores every search and values every node: a node's *gain* is the utility of its general
policy over its own policies' sampled tasks minus its parent's on the same tasks (the
thesis' utility stopping rule, Chapter 5, applied across levels).

References
----------
Rajendran (2009), Chapter 5 (utility as the stopping rule); the lattice's own references are
:mod:`polhom_logic.abstraction.lattice`'s.
"""

from __future__ import annotations

from ..abstraction import prepare
from ..abstraction.lattice import LatticeResult, build_lattice
from .estimate import sample_tasks
from .scoring import UtilityGain

__all__ = ["LatticeResult", "abstract_lattice"]


def abstract_lattice(policies, *, grammar="door", epsilon: float = 0.0, seed: int = 0, trajectories: int | None = None,
                     depth: int = 1, singletons: bool = True, min_gain: float = 0.0, max_states: int | None = None,
                     allow_unconverged: bool = False, **search) -> LatticeResult:
    """Abstract a lattice of general policies from several situation-specific ones, kept by utility.

    Parameters
    ----------
    policies : list
        Policy graphs, policy files, or prepared base policies.
    grammar, epsilon, seed
        As for :func:`~polhom_logic.abstraction.abstract_policies` (``seed`` also seeds the
        trajectory sample).
    trajectories : int, optional
        Trajectories sampled per policy for the utility that scores the search and the nodes
        (default: one from every start state).
    depth, singletons, max_states, allow_unconverged, **search
        As for :func:`~polhom_logic.abstraction.lattice.build_lattice`.
    min_gain : float
        A node must raise utility above its parent's by more than this to be kept.

    Returns
    -------
    LatticeResult

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> res = abstract_lattice(load_reach_door_policies(), max_states=15)
    >>> gp = res.general
    >>> sorted(gp.lattice().nodes(data="level"))
    [('n1', 1), ('n2', 1), ('top', 0)]
    >>> all(set(gp.node("top").mappings[i].h.items()) <= set(gp.node(f"n{i + 1}").mappings[0].h.items()) for i in range(2))
    True

    References
    ----------
    Rajendran (2009), Section 6.1 and Chapter 5.
    """
    bases = prepare(policies)
    scorer = UtilityGain(sample_tasks(bases, trajectories, seed=seed)) if bases else None
    return build_lattice(bases, scorer=scorer, grammar=grammar, epsilon=epsilon, seed=seed, depth=depth,
                         singletons=singletons, min_gain=min_gain, max_states=max_states,
                         allow_unconverged=allow_unconverged, **search)
