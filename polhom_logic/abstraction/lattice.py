"""The generalisation lattice: general policies over policy subsets, most general first, kept by a scorer.

The abstraction search over all policies stops where no extension covers every policy in
play, and names the maximal subsets of policies that could go on (thesis Section 6.1).
Each such subset continues from the shared prefix (:func:`continue_search`), and so on
for ``depth`` levels; then each policy alone continues from the deepest node holding it.
Every node is a general policy over its subset whose abstract states include its
parent's: a child covers every state its parent covers, and more.

The scorer decides what is kept: a node's *gain* is its scorer's
:meth:`~polhom_logic.abstraction.scoring.Scorer.value` of its general policy over its own
policies minus its parent's. A node whose gain is at most ``min_gain`` and that has no kept
child is dropped (a node with kept children stays: its abstract states are their prefix),
and so is one that adds no abstract state to its parent's (it would never decide; its
children hang from its parent).
With :class:`polhom_logic.utility.UtilityGain` (what
:func:`polhom_logic.utility.abstract_lattice` passes) this is the thesis' utility stopping
rule, Chapter 5, applied across levels.

The result is one :class:`~polhom_logic.abstraction.GeneralPolicy` — the top — whose
:attr:`~polhom_logic.abstraction.GeneralPolicy.levels` hold the kept nodes; it decides by
the most general node whose rule holds, and
:meth:`~polhom_logic.abstraction.GeneralPolicy.lattice` gives the networkx DiGraph.

References
----------
S. Rajendran, *Autonomous abstraction of policies based on policy homomorphism*,
PhD thesis, UT Arlington, 2009: Section 6.1 (maximal subsets), Chapter 5 (utility), Chapter 8
(abstraction at several levels).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

from .._parallel import check_backend, parallel_map
from ..exceptions import ParameterError
from ..rules import RuleSet
from .base import prepare
from .general import TOP, GeneralPolicy, LatticeNode
from .refine import secure_decisions, widen_rules
from .scoring import CoverageScore
from .search import abstract_policies, continue_search

__all__ = ["LatticeResult", "build_lattice"]

log = logging.getLogger(__name__)


@dataclass
class LatticeResult:
    """What :func:`build_lattice` (and :func:`polhom_logic.utility.abstract_lattice`) found.

    Parameters
    ----------
    general : GeneralPolicy
        The top general policy, with the kept nodes as its ``levels``.
    searches : dict
        Node id -> the :class:`~polhom_logic.abstraction.SearchResult` that made it (dropped nodes too).
    dropped : list of str
        Nodes not in the lattice, by the ids they were searched under (the kept ones keep theirs).
    gains : dict
        Node id -> its scorer's value beyond its parent's (utility, for
        :func:`polhom_logic.utility.abstract_lattice`).
    seconds : float
    why_dropped : dict
        Node id -> ``"utility"`` (its gain did not exceed ``min_gain``: with the thesis'
        scorer, it did not pay in utility), ``"empty"`` (it adds no abstract state to its
        parent's, so it never decides; its kept children hang from its parent) or
        ``"unsafe"`` (its rules decide wrongly on another policy's states in a way no
        conjunction can exclude; see :func:`~polhom_logic.abstraction.refine.secure_decisions`).

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> res = build_lattice(load_reach_door_policies(), max_states=5)
    >>> sorted(res.searches), res.dropped
    (['n1', 'n2', 'top'], [])
    """

    general: GeneralPolicy
    searches: dict = field(default_factory=dict)
    dropped: list = field(default_factory=list)
    gains: dict = field(default_factory=dict)
    seconds: float = 0.0
    why_dropped: dict = field(default_factory=dict)


def build_lattice(policies, *, scorer=None, grammar="door", epsilon: float = 0.0, seed: int = 0, depth: int = 1,
                  singletons: bool = True, min_gain: float = 0.0, max_states: int | None = None,
                  allow_unconverged: bool = False, jobs: int = 1, backend: str = "loky", scheduler: str | None = None,
                  **search) -> LatticeResult:
    """Build a lattice of general policies from several situation-specific ones, kept by ``scorer``.

    Parameters
    ----------
    policies : list
        Policy graphs, policy files, or prepared base policies.
    scorer : Scorer, optional
        Scores the searches and values the nodes (default
        :class:`~polhom_logic.abstraction.scoring.CoverageScore`: a node is kept when it maps
        more states of its policies than its parent). Its state is advanced by the top's search.
    grammar, epsilon, seed
        As for :func:`~polhom_logic.abstraction.abstract_policies`.
    max_states : int, optional
        Caps the top's abstract states, and the states each node adds to its parent's.
    depth : int
        Levels of maximal subsets below the top (0: none).
    singletons : bool
        Whether each policy alone continues, from the deepest node that holds it.
    min_gain : float
        A node must raise its scorer's value above its parent's by more than this to be kept.
    allow_unconverged : bool
        Use policies their learner recorded as not converged (refused otherwise).
    jobs : int
        Processes for the searches of one level (the maximal subsets; the single policies).
        Each continues from its parent alone, so the lattice does not depend on ``jobs``.
    backend, scheduler
        Where those searches run: joblib's process pool (``"loky"``), a Dask cluster or
        Ray (:func:`polhom_logic._parallel.parallel_map`); the lattice does not depend on it.
    **search
        Passed to the searches (``max_evaluations``, ``max_solutions``).

    Returns
    -------
    LatticeResult

    Examples
    --------
    With the default scorer a node's gain is the states it maps beyond its parent:

    >>> from polhom_logic import datasets
    >>> lat = build_lattice(datasets.load_reach_door_policies(), max_states=15).general.lattice()
    >>> sorted(lat.nodes(data="level")), sorted(lat.edges())
    ([('n1', 1), ('n2', 1), ('top', 0)], [('top', 'n1'), ('top', 'n2')])

    References
    ----------
    Rajendran (2009), Section 6.1 (maximal subsets) and Chapter 8 (abstraction at several levels).
    """
    tic = time.perf_counter()
    if isinstance(depth, bool) or not isinstance(depth, int) or depth < 0:
        raise ParameterError(f"depth: expected a whole number >= 0, got {depth!r}")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ParameterError(f"jobs: expected a positive whole number of processes, got {jobs!r}")
    check_backend(backend)
    spread = jobs > 1 or backend != "loky"
    bases = prepare(policies)
    if not bases:
        raise ParameterError("policies: expected at least one policy")
    names = [b.name for b in bases]
    if len(set(names)) != len(names):
        raise ParameterError(f"policies: expected distinct policy names, got {names}")
    scorer = CoverageScore() if scorer is None else scorer       # abstract_policies checks it before any work
    top = abstract_policies(bases, grammar=grammar, epsilon=epsilon, seed=seed, scorer=scorer,
                            max_states=max_states, allow_unconverged=allow_unconverged, **search)
    searches = {TOP: top}
    parent_of, level_of, subset_of = {}, {TOP: 0}, {TOP: tuple(top.in_play)}
    seen = {subset_of[TOP]}
    counter = iter(range(1, 1 << 30))

    def plan(parent: str, subset, more: bool, batch: bool = False):
        """A node to search (its id, parent, subset, options), or ``None`` for a subset searched already."""
        sub = tuple(sorted(subset))
        if sub in seen:
            return None
        seen.add(sub)
        nid = f"n{next(counter)}"
        parent_of[nid], level_of[nid], subset_of[nid] = parent, level_of[parent] + 1, sub
        cap = None if max_states is None else len(searches[parent].general.states) - 1 + max_states
        return nid, parent, sub, dict(max_states=cap, report_subsets=more, batch=batch, foreign=True, **search)

    def run(planned) -> list[str]:
        """Search the planned nodes (in ``jobs`` processes: each continues from its parent alone, so the
        results do not depend on ``jobs``)."""
        planned = [p for p in planned if p is not None]
        for nid, parent, sub, _ in planned:
            log.info("lattice node %s (level %d): searching over %s", nid, level_of[nid],
                     ", ".join(searches[TOP]._state.bases[i].name for i in sub))
        tasks = [(searches[parent], list(sub), opts) for _, parent, sub, opts in planned]
        if spread and len(tasks) > 1:
            n = min(jobs, len(tasks))          # one chunk per worker: a parent shared by its tasks travels once
            chunks = list(parallel_map(_continue_all, [(tasks[k::n], True) for k in range(n)], jobs=n,
                                       backend=backend, scheduler=scheduler))
            found = [None] * len(tasks)
            for k, chunk in enumerate(chunks):
                found[k::n] = [_relink(res, tasks[k + n * j][0]) for j, res in enumerate(chunk)]
        else:
            found = _continue_all(tasks)
        for (nid, *_), res in zip(planned, found):
            searches[nid] = res
        return [nid for nid, *_ in planned]

    layer = [TOP]
    for lv in range(depth):
        layer = run([plan(par, [names.index(n) for n in sub], lv + 1 < depth)
                     for par in layer for sub in searches[par].maximal_subsets])
    if singletons and len(bases) > 1:
        planned = []
        for i in range(len(bases)):
            holders = [n for n in searches if i in subset_of[n]]
            par = max(holders, key=lambda n: (level_of[n], -list(searches).index(n)))
            planned.append(plan(par, [i], False, batch=True))
        run(planned)
    if spread and backend == "loky":
        # the worker processes would idle on for minutes holding this process's pipes: a caller that is itself a
        # worker (of concurrent.futures, say) could not end until they do
        from joblib.externals.loky import get_reusable_executor
        get_reusable_executor().shutdown(wait=True)

    # each node's value beyond its parent's, over its own policies
    generals = {n: r.general for n, r in searches.items()}
    gains = {}
    for n in searches:
        if n == TOP:
            continue
        mine = [names[i] for i in subset_of[n]]
        gains[n] = scorer.value(generals[n], mine) - scorer.value(generals[parent_of[n]], mine)
    kept = set(searches)
    for n in reversed(list(searches)):
        if n != TOP and gains[n] <= min_gain and not any(parent_of.get(c) == n for c in kept):
            kept.discard(n)
    why = {n: "utility" for n in searches if n not in kept}
    for n in searches:          # parents first: a kept node that adds no abstract state decides nothing,
        if n != TOP and n in kept and len(searches[n].general.states) == len(searches[parent_of[n]].general.states):
            for c in kept:      # so its children hang from its parent (their own states are the same)
                if parent_of.get(c) == n:
                    parent_of[c] = parent_of[n]
            kept.discard(n)
            why[n] = "empty"
    general = _assemble(top, searches, parent_of, subset_of, names, [n for n in searches if n in kept], gains)
    general, secured = secure_decisions(general, bases, top.space)
    general, _ = widen_rules(general, bases, top.space)
    why.update({n: "unsafe" for n in secured["dropped"]})
    return LatticeResult(general, searches, [n for n in searches if n in why], gains, time.perf_counter() - tic, why)


def _continue_all(tasks: list, light: bool = False) -> list:
    """Lattice nodes' searches, each ``(parent, subset, options)`` (module level, so that worker processes run it).

    With ``light`` (in a worker) each result leaves out what its search state and scorer share with
    the parent's — the policies, the fitter, the sampled tasks: most of its size — and the caller
    puts the parent's own back (:func:`_relink`), as a search in the caller's process would share them.
    """
    out = []
    for parent, subset, opts in tasks:
        res = continue_search(parent, subset, **opts)
        if light:
            res._shared = {}
            for name, mine, theirs in _sharing(res, parent):
                same = [k for k, v in vars(mine).items() if k in vars(theirs) and vars(theirs)[k] is v]
                res._shared[name] = same
                for k in same:
                    setattr(mine, k, None)
        out.append(res)
    return out


def _sharing(res, parent) -> tuple:
    """The objects of a node's search that may share attributes with its parent's: its state and its scorer."""
    return (("state", res._state, parent._state), ("scorer", res._state.scorer, parent._state.scorer))


def _relink(res, parent):
    """Put back into a worker's result what it left out (see :func:`_continue_all`)."""
    shared = res.__dict__.pop("_shared", None)
    if shared is not None:
        for name, mine, theirs in _sharing(res, parent):
            for k in shared[name]:
                setattr(mine, k, getattr(theirs, k))
    return res


def _assemble(top, searches, parent_of, subset_of, names, kept, gains) -> GeneralPolicy:
    """The top's general policy with the kept nodes as levels (their added states renamed ``ID_S...``)."""
    gp = top.general
    rename = {TOP: {b.id: b.id for b in gp.states}}
    rules = {b.id: gp.ruleset.rules[b.id] for b in gp.states}
    levels, nid_of = [], {TOP: TOP}
    for n in kept:
        if n == TOP:
            continue
        nid = n                                 # the id it was searched under: one namespace everywhere
        par = parent_of[n]
        g = searches[n].general
        n_par = len(searches[par].general.states)
        added = g.states[n_par:]
        ren = dict(rename[par])
        ren.update({b.id: f"{nid}_{b.id}" for b in added})
        rename[n] = ren
        states = [type(b)(ren[b.id], b.action, {ren[t]: p for t, p in b.transitions.items()}, b.is_goal) for b in added]
        ids = {b.id for b in added}
        for b in added:
            rules[ren[b.id]] = g.ruleset.rules[b.id]
        h = {m.name: {s: ren[a] for s, a in m.h.items() if a in ids} for m in g.mappings}
        where = {m.name: {s: m.where[s] for s in h[m.name]} for m in g.mappings}
        levels.append(LatticeNode(nid, nid_of[par], [names[i] for i in subset_of[n]], states, h, where,
                                  float(gains[n]), dict(g.search)))
        nid_of[n] = nid
    space = top.space
    ruleset = RuleSet.from_space(space, rules, title=gp.ruleset.title)
    return GeneralPolicy(list(gp.states), ruleset, gp.mappings, gp.epsilon, gp.grammar, dict(gp.search), gp.name, levels)
