"""Task-type identification (thesis Section 5.3): GP1, its split GP2, GP3, …, and the set utility keeps.

1. The search abstracts one general policy GP1 from all the policies, scored by
   :class:`~polhom_logic.utility.UtilityGain`.
2. Where it stops because no extension covers every policy, the policies split. Two
   policies *conflict* on a situation they cannot tell apart — the same feature vector,
   on states the general policy does not cover yet — where their actions have nothing in
   common: no general policy can hold both there. Cutting the complete-linkage tree of
   the conflict rates into ``k = 2 … max_types`` blocks (each of at least ``min_block``
   policies) gives the candidate splits; each gives one child general policy per block,
   carried on from GP1's abstract states by
   :func:`~polhom_logic.abstraction.continue_search`. Children split again, to
   ``max_depth``.
3. Every way of cutting that tree — GP1 alone, its children for one partition, their
   children, … — is a candidate set of general policies; each is scored by
   :func:`~polhom_logic.utility.utility` on fresh trajectories of all the policies, and
   the set with the highest utility is kept. Its blocks are the task types.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

import numpy as np

from ..abstraction import abstract_policies, continue_search, prepare
from ..abstraction.search import SearchResult
from ..exceptions import ParameterError
from .estimate import Utility, sample_tasks, utility
from .scoring import UtilityGain

__all__ = ["TaskTypeNode", "TaskTypes", "identify_task_types", "conflicts", "candidate_splits"]


@dataclass(eq=False)      # nodes are compared by identity (the tree is walked by membership)
class TaskTypeNode:
    """One general policy of the split tree and the partitions it split into.

    Parameters
    ----------
    name : str
        ``"GP1"``, ``"GP2"``, ...
    result : SearchResult
        The search that made it.
    policies : list of int
        Indices of its base policies.
    splits : list
        The candidate partitions tried below it, each a list of child nodes.
    conflicts : ndarray, optional
        Its policies' pairwise conflict rates (:func:`conflicts`).

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> tt = identify_task_types(load_reach_door_policies(), max_depth=0, eval_trajectories=50, max_states=5)
    >>> tt.root.name, tt.root.policies, tt.root.general.goal.id
    ('GP1', [0, 1], 'goal')
    """

    name: str
    result: SearchResult
    policies: list                       # indices of the base policies it covers
    splits: list = field(default_factory=list)   # list of lists of child nodes
    conflicts: object = None                      # pairwise conflict rates where it stopped

    @property
    def general(self):
        return self.result.general


@dataclass
class TaskTypes:
    """What :func:`identify_task_types` found.

    Parameters
    ----------
    root : TaskTypeNode
        GP1, the general policy of every policy, and the split tree below it.
    chosen : list of TaskTypeNode
        The set of general policies with the highest utility: one per task type.
    utility : Utility
        Its utility.
    candidates : list
        Every candidate set scored, with its utility.
    names : list of str
        The base policies' names.
    seconds : float

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> tt = identify_task_types(load_reach_door_policies(), max_depth=0, eval_trajectories=50, max_states=5)
    >>> [n.name for n in tt.chosen], tt.task_types
    (['GP1'], [['open_door0', 'open_door1']])
    """

    root: TaskTypeNode
    chosen: list                 # the nodes of the kept set
    utility: Utility             # of the kept set
    candidates: list             # [(names of the set's nodes, Utility)], best first
    names: list                  # base-policy names, by index
    seconds: float = 0.0

    @property
    def task_types(self) -> list:
        """The base-policy names of each kept general policy."""
        return [[self.names[i] for i in n.policies] for n in self.chosen]

    def nodes(self) -> list:
        out, todo = [], [self.root]
        while todo:
            n = todo.pop(0)
            out.append(n)
            for split in n.splits:
                todo.extend(c for c in split if c not in out and c not in todo)
        return out


def conflicts(result: SearchResult) -> np.ndarray:
    """Pairwise conflict rates of the policies of a search, on the states it leaves uncovered.

    ``rates[i, j]`` is the share of the feature vectors that uncovered states of ``i``
    and of ``j`` share at which every action of ``i`` differs from every action of ``j``
    (0 where they share none).

    Parameters
    ----------
    result : SearchResult

    Returns
    -------
    ndarray of float, shape (n_policies, n_policies)

    Examples
    --------
    >>> from polhom_logic.abstraction import abstract_policies
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> r = conflicts(abstract_policies(load_reach_door_policies(), max_states=5))
    >>> r.shape, float(r[0, 0])
    ((2, 2), 0.0)
    """
    parts = result.uncovered()
    n = len(parts)
    seen = []
    for b, live, X in parts:
        d: dict = {}
        for s, row in zip(live, X):
            d.setdefault(row.tobytes(), set()).update(b.actions[int(s)])
        seen.append(d)
    rates = np.zeros((n, n))
    for i, j in itertools.combinations(range(n), 2):
        shared = seen[i].keys() & seen[j].keys()
        if shared:
            clash = sum(1 for key in shared if not seen[i][key] & seen[j][key])
            rates[i, j] = rates[j, i] = clash / len(shared)
    return rates


def candidate_splits(policies: list, rates: np.ndarray, max_types: int = 3, min_block: int = 2) -> list:
    """The splits of ``policies`` into ``k = 2 … max_types`` blocks: cuts of the complete-linkage
    tree of their conflict rates, keeping those whose blocks hold at least ``min_block``.

    Complete linkage joins two groups at their largest pairwise conflict, so every block
    of a cut is closer, pair by pair, than the level at which it would join another.

    Parameters
    ----------
    policies : list
        The policies (any labels), in the order of ``rates``.
    rates : ndarray, shape (n, n)
        Pairwise conflict rates (:func:`conflicts`).
    max_types : int
        The most blocks a split may have.
    min_block : int
        The fewest policies a block may hold.

    Returns
    -------
    list
        Each split a sorted list of blocks (lists of policies).

    Examples
    --------
    >>> import numpy as np
    >>> r = np.array([[0, .01, .5, .6], [.01, 0, .55, .5], [.5, .55, 0, .02], [.6, .5, .02, 0]])
    >>> candidate_splits([0, 1, 2, 3], r)
    [[[0, 1], [2, 3]]]
    >>> candidate_splits([0, 1, 2, 3], r, min_block=1)
    [[[0, 1], [2, 3]], [[0, 1], [2], [3]]]
    """
    from scipy.cluster.hierarchy import fcluster, linkage
    from scipy.spatial.distance import squareform

    pol = list(policies)
    if len(pol) < 2:
        return []
    sub = rates[np.ix_(pol, pol)]
    tree = linkage(squareform(sub, checks=False), method="complete")
    out = []
    for k in range(2, min(max_types, len(pol)) + 1):
        labels = fcluster(tree, k, criterion="maxclust")
        blocks: dict = {}
        for p_, lab in zip(pol, labels):
            blocks.setdefault(lab, []).append(p_)
        part = sorted(blocks.values())
        if len(part) == k and min(len(b) for b in part) >= min_block and part not in out:
            out.append(part)
    return out


def identify_task_types(policies, *, grammar="door", epsilon: float = 0.0, seed: int = 0,
                        trajectories: int | None = None, eval_trajectories: int = 1000, max_depth: int = 2,
                        max_types: int = 3, min_block: int = 2, max_sets: int = 64, progress=None,
                        allow_unconverged: bool = False, **search) -> TaskTypes:
    """Abstract, split and score: the task types of a set of policies.

    Parameters
    ----------
    policies : list
        Policy graphs, files or prepared base policies.
    grammar : str, Path or Grammar
        The feature grammar.
    epsilon : float
        0 for a partial homomorphism, > 0 for an approximate one.
    seed : int
    trajectories : int, optional
        Trajectories per policy for the search's utility gain (default: one from every
        state).
    eval_trajectories : int
        Trajectories per policy to score the candidate sets (a separate sample).
    max_depth : int
        How many times a general policy may split.
    max_types : int
        The largest number of blocks a split may have.
    min_block : int
        The fewest policies a block may hold. A general policy of one policy is that policy
        itself, not a generalisation, so blocks hold at least two by default.
    max_sets : int
        At most this many candidate sets are scored.
    progress : callable, optional
        Called with a short message as each search finishes.
    allow_unconverged : bool
        Use policies their learner recorded as not converged (flagged in each general
        policy's ``search["unconverged"]``) instead of refusing them.
    **search
        Passed to :func:`~polhom_logic.abstraction.abstract_policies` (``max_evaluations`` …).

    Returns
    -------
    TaskTypes

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> tt = identify_task_types(load_reach_door_policies(), max_depth=0, eval_trajectories=50, max_states=5)
    >>> tt.task_types
    [['open_door0', 'open_door1']]

    References
    ----------
    Rajendran (2009), Section 7.3 (task types) and Chapter 5 (utility).
    """
    tic = time.perf_counter()
    bases = prepare(policies)
    if len(bases) < 1:
        raise ParameterError("policies: expected at least one policy")
    if max_depth < 0:
        raise ParameterError(f"max_depth: expected a number >= 0, got {max_depth!r}")
    tasks = sample_tasks(bases, trajectories, seed=seed)
    res = abstract_policies(bases, grammar=grammar, epsilon=epsilon, seed=seed, scorer=UtilityGain(tasks),
                            allow_unconverged=allow_unconverged, **search)
    root = TaskTypeNode("GP1", res, list(res.in_play))
    if progress:
        progress(f"GP1: {len(res.general.states)} abstract states ({res.stopped})")
    counter = itertools.count(2)
    memo: dict = {}

    def expand(node: TaskTypeNode, depth: int) -> None:
        if depth >= max_depth or len(node.policies) < 2 or not node.result.stopped.startswith("no extension covers"):
            return
        rates = conflicts(node.result)
        node.conflicts = rates
        for part in candidate_splits(node.policies, rates, max_types, min_block):
            children = []
            for block in part:
                key = (id(node), tuple(block))
                if key not in memo:
                    r = continue_search(node.result, block, **{k: v for k, v in search.items() if k != "seed"})
                    memo[key] = TaskTypeNode(f"GP{next(counter)}", r, block)
                    if progress:
                        progress(f"{memo[key].name} ({', '.join(bases[i].name for i in block)}): "
                                 f"{len(r.general.states)} abstract states")
                    expand(memo[key], depth + 1)
                children.append(memo[key])
            node.splits.append(children)

    expand(root, 0)

    def sets(node: TaskTypeNode) -> list:
        out = [[node]]
        for children in node.splits:
            for combo in itertools.product(*[sets(c) for c in children]):
                out.append([n for part in combo for n in part])
                if len(out) >= max_sets:
                    return out
        return out

    evaluation = sample_tasks(bases, eval_trajectories, seed=seed + 1)
    scored = [(cand, utility([n.general for n in cand], evaluation)) for cand in sets(root)]
    scored.sort(key=lambda cu: -cu[1].value)
    best, u = scored[0]
    return TaskTypes(root, best, u, [([n.name for n in c], v) for c, v in scored], [b.name for b in bases],
                     time.perf_counter() - tic)
