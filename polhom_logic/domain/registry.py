"""How a domain plugs into the generic stages: hooks it registers, which they call instead of importing it.

A policy *file* says nothing of which class built it; the stages after the domain ask the
registered :class:`DomainHooks` — the first whose ``claims`` accepts the file's graph
attributes — to rebuild its MDP (:func:`rebuild_mdp`), list its goal bindings
(:func:`domain_bindings`) and derive observations from a goal (:func:`domain_observations`).
:mod:`polhom_logic.domain.tabular` registers any tabular MDP, :mod:`polhom_logic.domain.grid.hooks`
the grid worlds; a user's own domain registers the same way.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..exceptions import ParameterError

__all__ = ["DomainHooks", "register_domain", "domain_of", "rebuild_mdp", "domain_bindings", "domain_observations",
           "domain_grammar"]


@dataclass(frozen=True)
class DomainHooks:
    """What a domain adds to the generic pipeline, registered with :func:`register_domain`.

    The stages after the domain read a policy graph's MDP, its goal bindings and its
    observations through these hooks, never by importing a domain's modules.

    Parameters
    ----------
    name : str
    claims : callable
        ``claims(graph_attributes) -> bool``: whether a policy graph's attributes (``graph.graph``) are this domain's.
    rebuild : callable
        ``rebuild(graph) -> MDP``: the MDP the policy graph embeds.
    bindings : callable, optional
        ``bindings(graph, kind) -> list of dict``: every goal binding of a kind in the graph's world.
    observe : callable, optional
        ``observe(attributes, goal) -> dict or None``: the observations of many states when the
        domain's derived observations apply to this goal (``None``: they do not).
    observe_one : callable, optional
        The same for one state's scalar attributes.
    upgrade : callable, optional
        ``upgrade(graph, attributes, goal) -> (attributes, goal)``: what a file of an older version lacks.
    grammar : callable, optional
        ``grammar(graph_attributes) -> str or None``: the shipped feature grammar for a
        policy of this domain's task (``None``: none is the default).

    Examples
    --------
    >>> [d.name for d in _DOMAINS]
    ['tabular', 'grid']
    """

    name: str
    claims: Callable
    rebuild: Callable
    bindings: Callable | None = None
    observe: Callable | None = None
    observe_one: Callable | None = None
    upgrade: Callable | None = None
    grammar: Callable | None = None


_DOMAINS: list = []


def register_domain(hooks: DomainHooks) -> None:
    """Add a domain's hooks (a later registration of the same name replaces it).

    Parameters
    ----------
    hooks : DomainHooks

    Examples
    --------
    >>> register_domain(DomainHooks("tabular", _DOMAINS[0].claims, _DOMAINS[0].rebuild))
    >>> [d.name for d in _DOMAINS]
    ['tabular', 'grid']
    """
    for i, d in enumerate(_DOMAINS):
        if d.name == hooks.name:
            _DOMAINS[i] = hooks
            return
    _DOMAINS.append(hooks)


def domain_of(meta: dict) -> DomainHooks | None:
    """The registered domain whose policy graphs have these graph attributes (``None``: none claims them).

    Parameters
    ----------
    meta : dict
        A policy graph's ``graph.graph``.

    Returns
    -------
    DomainHooks or None

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> domain_of(load_reach_door_policies()[0].graph).name
    'grid'
    """
    return next((d for d in _DOMAINS if d.claims(meta)), None)


def rebuild_mdp(graph):
    """The MDP a policy graph embeds, rebuilt by the domain that claims it.

    Parameters
    ----------
    graph : networkx.MultiDiGraph

    Returns
    -------
    MDP

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> rebuild_mdp(load_reach_door_policies()[0]).n_states
    846
    """
    d = domain_of(graph.graph)
    if d is None:
        raise ParameterError("graph: expected a policy graph that embeds its world (a map in 'map_text' or a model "
                             "in 'mdp'), got neither")
    return d.rebuild(graph)


def domain_bindings(graph, kind: str) -> list:
    """Every goal binding of ``kind`` in a policy graph's world, as its domain lists them (``[]``: none).

    Parameters
    ----------
    graph : networkx.MultiDiGraph
    kind : str

    Returns
    -------
    list of dict

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> [b["index"] for b in domain_bindings(load_reach_door_policies()[0], "door")]
    [0, 1]
    """
    d = domain_of(graph.graph)
    return [] if d is None or d.bindings is None else d.bindings(graph, kind)


def domain_observations(attributes: dict, goal, *, one: bool = False):
    """A registered domain's derived observations of ``(s, G)``, or ``None`` when no domain's apply.

    Parameters
    ----------
    attributes : dict
        Raw attributes of many states (arrays), or of one state (scalars) with ``one=True``.
    goal : dict
    one : bool

    Returns
    -------
    dict or None

    Examples
    --------
    >>> domain_observations({"row": [0]}, {"row": 1}) is None
    True
    """
    for d in _DOMAINS:
        fn = d.observe_one if one else d.observe
        if fn is not None:
            out = fn(attributes, goal)
            if out is not None:
                return out
    return None


def domain_grammar(meta: dict) -> str | None:
    """The shipped grammar for a policy with these graph attributes, as its domain says (``None``: no default).

    Parameters
    ----------
    meta : dict
        A policy graph's ``graph.graph``.

    Returns
    -------
    str or None

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> domain_grammar(load_reach_door_policies()[0].graph), domain_grammar({"mdp": {}})
    ('door', None)
    """
    d = domain_of(meta)
    return None if d is None or d.grammar is None else d.grammar(meta)
