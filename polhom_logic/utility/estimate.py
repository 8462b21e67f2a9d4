"""The utility of a policy and of a policy set (thesis Chapter 5), estimated from trajectories.

The decision model (``docs/utility.md``):

* A *task* is a base policy ``T``; its trajectories ``h`` are sampled from it. Without
  options, every primitive step of ``h`` is a decision: ``Dec(h) = len(h)``.
* An option ``π`` (a general policy bound to the task's goal) is *available* at ``s``
  when one of its non-goal rules holds there, and *reproduces* the step at ``s`` when
  its action is one of the task policy's own (equally good) actions at ``s``. A stretch
  of consecutive reproduced steps costs one decision (options may be interrupted, so any
  stretch counts). ``Dec_D(h)`` is the fewest decisions that produce ``h`` with the
  options ``D`` and the primitives; ``-ΔDec = Dec(h) - Dec_D(h)``.
* Decision complexity: at each decision point of that decomposition where ``m`` options
  are available, ``DC = Σ_{k≥2} (-1)^k C(m, k) = m - 1`` redundant choices (the thesis'
  inclusion–exclusion with availabilities 0 or 1).
* Penalty: for each option available somewhere on ``h`` (``p(π|h) = 1``), the share of
  ``h`` it does not reproduce, ``1 - reproduced/len(h)``, divided by ``E[Dec|T]``.

With task weights ``p(T)`` (uniform unless given) and ``E[Dec] = Σ_T p(T) E[Dec|T]``::

    U(D) = Σ_T p(T) E_h[ (-ΔDec(h) - DC(h)) / E[Dec]  -  Σ_{π∈D} p(π|h) (1 - c_π(h)) / E[Dec|T] ]

Each trajectory contributes one term, so the estimate's standard error is that of a
weighted mean (the expected lengths are taken as known; first order).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..abstraction.base import BasePolicy, prepare
from ..domain.registry import domain_bindings
from ..features.observe import graph_observations
from ..exceptions import ParameterError

__all__ = ["TaskSample", "sample_tasks", "Utility", "utility", "incremental_utility", "option_table"]


@dataclass
class TaskSample:
    """Trajectories sampled from one base policy, as flat arrays.

    Parameters
    ----------
    base : BasePolicy
    states : ndarray of int
        The decision states of every trajectory, one after another.
    starts, ends : ndarray of int
        Where each trajectory begins and ends (exclusive) in ``states``.
    weight : float
        ``p(T)``, normalised over the tasks of one utility.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> t = sample_tasks(load_reach_door_policies(), 10, seed=0)[0]
    >>> t.name, t.n, int(t.lengths.min()) >= 1
    ('open_door0', 10, True)
    """

    base: BasePolicy
    states: np.ndarray
    starts: np.ndarray
    ends: np.ndarray
    weight: float = 1.0
    traj: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        self.traj = np.repeat(np.arange(len(self.starts)), self.ends - self.starts)

    @property
    def name(self) -> str:
        return self.base.name

    @property
    def lengths(self) -> np.ndarray:
        return self.ends - self.starts

    @property
    def n(self) -> int:
        return len(self.starts)


def _jump_table(base: BasePolicy):
    """Per state: cumulative probabilities and successors of the joint (action, outcome) draw."""
    n = base.n_states
    rows: list[list[tuple[float, int]]] = [[] for _ in range(n)]
    for s, s2, d in base.graph.edges(data=True):
        p = float(d["pi"]) * float(d["T"])
        if p > 0:
            rows[s].append((p, s2))
    width = max((len(r) for r in rows), default=1) or 1
    cum = np.full((n, width), 2.0)
    nxt = np.zeros((n, width), dtype=np.int64)
    for s, r in enumerate(rows):
        if not r:
            continue
        p = np.array([x[0] for x in r])
        cum[s, :len(r)] = np.cumsum(p / p.sum())
        cum[s, len(r) - 1] = 1.0 + 1e-12
        nxt[s, :len(r)] = [x[1] for x in r]
    return cum, nxt


def sample_tasks(policies, n: int | None = None, *, seed: int = 0, max_steps: int = 1000, weights=None) -> list[TaskSample]:
    """Sample ``n`` trajectories from each base policy (seeded).

    Starts are stratified: each policy's start states (its task's initiation states that
    are not terminal) in a seeded random order, cycled, so ``n`` at least their number
    starts once from each. Trajectories end at a terminal state or after ``max_steps``. All
    trajectories of a policy are stepped together with numpy.

    Parameters
    ----------
    policies : list
        Policy graphs, files or prepared base policies.
    n : int, optional
        Trajectories per policy (default: one from each start state).
    seed : int
    max_steps : int
        A trajectory's longest run.
    weights : sequence of float, optional
        ``p(T)`` of each policy's task (default: equal); normalised.

    Returns
    -------
    list of TaskSample
        One per policy, in order.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> [t.n for t in sample_tasks(load_reach_door_policies(), 50, seed=1)]
    [50, 50]
    """
    bases = prepare(policies)
    if not bases:
        raise ParameterError("policies: expected at least one policy")
    if n is not None and (not isinstance(n, (int, np.integer)) or n < 1):
        raise ParameterError(f"n: expected a positive number of trajectories per policy, got {n!r}")
    if weights is None:
        weights = [1.0] * len(bases)
    weights = np.asarray(weights, dtype=float)
    if weights.shape != (len(bases),) or (weights < 0).any() or weights.sum() <= 0:
        raise ParameterError(f"weights: expected {len(bases)} non-negative task weights with a positive sum, got {weights.tolist()}")
    weights = weights / weights.sum()
    rng = np.random.default_rng(seed)
    out = []
    for b, w in zip(bases, weights):
        starts = ~b.terminal if b.initiation is None else (b.initiation & ~b.terminal)
        live = np.flatnonzero(starts)
        if not len(live):
            raise ParameterError(f"policy {b.name!r}: no non-terminal state to start a trajectory from")
        k = len(live) if n is None else int(n)
        order = rng.permutation(live)
        cur = order[np.arange(k) % len(order)]
        cum, nxt = _jump_table(b)
        visits = [cur.copy()]
        alive = np.ones(k, dtype=bool)
        length = np.zeros(k, dtype=np.int64)
        for _ in range(max_steps):
            length[alive] += 1
            r = rng.random(k)
            col = (cum[cur] < r[:, None]).sum(axis=1)
            cur = np.where(alive, nxt[cur, np.minimum(col, cum.shape[1] - 1)], cur)
            alive &= ~b.terminal[cur]
            if not alive.any():
                break
            visits.append(cur.copy())
        V = np.stack(visits, axis=1)          # trajectory x step
        mask = np.arange(V.shape[1])[None, :] < length[:, None]
        states = V[mask]
        ends = np.cumsum(length)
        out.append(TaskSample(b, states.astype(np.int64), ends - length, ends, float(w)))
    return out


def option_table(skill, task: TaskSample) -> tuple[np.ndarray, np.ndarray]:
    """``(available, reproduces)`` of a general policy over the states of a task's policy.

    Parameters
    ----------
    skill : GeneralPolicy or tuple of ndarray
        A general policy (bound to the task's goal; never available on a task whose goal
        is of another kind than its base policies' — a door, an object, a trash can), or an
        ``(available, reproduces)`` pair of boolean arrays given directly.
    task : TaskSample

    Returns
    -------
    available, reproduces : ndarray of bool
        Per state of the task's policy: the skill decides there; its action is one of the
        policy's.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies, load_reach_door_skill
    >>> task = sample_tasks(load_reach_door_policies(), 5, seed=0)[0]
    >>> avail, ok = option_table(load_reach_door_skill(), task)
    >>> bool((ok <= avail).all()), bool(avail.any())
    (True, True)
    """
    if isinstance(skill, tuple):
        avail, ok = (np.asarray(x, dtype=bool) for x in skill)
        if avail.shape != (task.base.n_states,) or ok.shape != avail.shape:
            raise ParameterError(f"skill: expected two boolean arrays over the {task.base.n_states} states of {task.name!r}")
        return avail, ok & avail
    kinds = {(m.info.get("goal") or {}).get("kind") for m in skill.mappings} - {None}
    task_kind = (task.base.info.get("goal") or {}).get("kind")
    if kinds and task_kind is not None and task_kind not in kinds:
        if (task.base.info.get("task") or {}).get("kind") in COMPOUND and len(kinds) == 1:
            return _compound_table(skill, task, next(iter(kinds)))
        # a general policy binds goals of its own kind (doors, objects, trash cans) only
        none = np.zeros(task.base.n_states, dtype=bool)
        return none, none.copy()
    return _table(skill, task, task.base.observations)


#: Task kinds made of other tasks (thesis Chapter 7: CLEAN ROOMS is reaching doors, picking
#: and dropping). A skill whose goals are of another kind than the task's is judged there
#: under every binding of its kind in the task's world, as its options are offered: one per
#: door, object or trash can.
COMPOUND = ("clean_rooms",)


def _table(skill, task: TaskSample, observations: dict) -> tuple[np.ndarray, np.ndarray]:
    acts = skill.actions(observations)
    avail = np.array([a is not None for a in acts]) & ~task.base.terminal
    ok = np.array([a is not None and a in task.base.actions[s] for s, a in enumerate(acts)]) & avail
    return avail, ok


def _compound_table(skill, task: TaskSample, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """``option_table`` over every binding of ``kind`` in the task's world: available where one of the
    skill's options is, reproducing where one of those reproduces the policy (a choice among them counts once)."""
    avail = np.zeros(task.base.n_states, dtype=bool)
    ok = avail.copy()
    for binding in domain_bindings(task.base.graph, kind):
        a, o = _table(skill, task, graph_observations(task.base.graph, binding))
        avail |= a
        ok |= o
    return avail, ok


@dataclass
class Utility:
    """A utility estimate and its parts (each averaged over tasks with ``p(T)``).

    Parameters
    ----------
    value : float
        ``U``: decisions saved minus decision complexity, minus the penalty.
    stderr : float
        Its standard error over the sampled trajectories.
    saved, complexity, penalty : float
        The parts of ``value``.
    per_task : dict
        Task name -> its utility, expected decisions, saved decisions, complexity, penalty.
    trajectories : int
        Trajectories behind the estimate.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> u = utility([], sample_tasks(load_reach_door_policies(), 20, seed=0))
    >>> float(u), u.to_dict()["trajectories"]
    (0.0, 40)
    """

    value: float
    stderr: float
    saved: float         # E[-ΔDec] / E[Dec]
    complexity: float    # E[DC] / E[Dec]
    penalty: float
    per_task: dict
    trajectories: int

    def __float__(self) -> float:
        return self.value

    def to_dict(self) -> dict:
        return {"value": self.value, "stderr": self.stderr, "saved": self.saved, "complexity": self.complexity,
                "penalty": self.penalty, "per_task": self.per_task, "trajectories": self.trajectories}


def _runs(match: np.ndarray, task: TaskSample) -> np.ndarray:
    """For each position, the number of consecutive reproduced steps from it (within its trajectory)."""
    idx = np.arange(len(match))
    cand = np.where(match, len(match), idx)
    nxt = np.minimum.accumulate(cand[::-1])[::-1]
    return np.minimum(nxt, task.ends[task.traj]) - idx


def _terms(task: TaskSample, avail: list, match: list):
    """Per trajectory: decisions saved, decision complexity, penalty numerator."""
    L = task.lengths
    if not avail:
        z = np.zeros(task.n)
        return z, z, z
    if len(avail) == 1:
        # one option: every maximal run of reproduced steps becomes one decision
        m = match[0]
        prev = np.r_[False, m[:-1]]
        prev[task.starts] = False
        first = m & ~prev
        saved = np.bincount(task.traj, m, task.n) - np.bincount(task.traj, first, task.n)
        dc = np.zeros(task.n)
    else:
        run = np.max([_runs(m, task) for m in match], axis=0)
        count = np.sum(avail, axis=0)
        jump = np.arange(len(run)) + np.maximum(run, 1)
        pos = task.starts.copy()
        dec = np.zeros(task.n)
        dc = np.zeros(task.n)
        alive = pos < task.ends
        while alive.any():
            p = pos[alive]
            dec[alive] += 1
            dc[alive] += np.maximum(count[p] - 1, 0)
            pos[alive] = jump[p]
            alive = pos < task.ends
        saved = L - dec
    pen = np.zeros(task.n)
    for a, m in zip(avail, match):
        seen = np.bincount(task.traj, a, task.n) > 0
        pen += seen * (1.0 - np.bincount(task.traj, m, task.n) / L)
    return saved, dc, pen


def utility(skills, tasks: list[TaskSample], *, tables: dict | None = None) -> Utility:
    """``U(π_1, …, π_n)`` of the general policies ``skills`` over the sampled ``tasks``.

    ``U(π)`` is the one-element case; an empty set has utility 0.

    Parameters
    ----------
    skills : list
        General policies (with or without a lattice), or ``(available, reproduces)`` array
        pairs (see :func:`option_table`).
    tasks : list of TaskSample
    tables : dict, optional
        Kept by a caller that values several sets of the same skills over the same tasks
        (action-set control): each skill's :func:`option_table` on each task is computed
        once and read from it afterwards.

    Returns
    -------
    Utility

    Examples
    --------
    >>> from polhom_logic.abstraction import abstract_policies
    >>> from polhom_logic.datasets import load_reach_door_policies
    >>> graphs = load_reach_door_policies()      # the two doors of e4_types_open, optimal
    >>> gp = abstract_policies(graphs, max_states=20).general
    >>> tasks = sample_tasks(graphs, 200, seed=0)
    >>> u = utility([gp], tasks)
    >>> u.value > 0, utility([], tasks).value
    (True, 0.0)
    >>> utility([gp, gp], tasks).value < u.value      # a duplicate only adds choices
    True

    References
    ----------
    Rajendran (2009), Chapter 5 (the utility of a policy and of a set of policies).
    """
    if not tasks:
        raise ParameterError("tasks: expected at least one sampled task")
    e_dec = sum(t.weight * t.lengths.mean() for t in tasks)
    value = var = saved_t = dc_t = pen_t = 0.0
    per_task = {}
    for t in tasks:
        both = [_option_table(sk, t, tables) for sk in skills]
        avail = [a[t.states] for a, _ in both]
        match = [ok[t.states] for _, ok in both]
        saved, dc, pen = _terms(t, avail, match)
        e_t = t.lengths.mean()
        z = (saved - dc) / e_dec - pen / e_t
        value += t.weight * z.mean()
        var += t.weight ** 2 * (z.var(ddof=1) / t.n if t.n > 1 else 0.0)
        saved_t += t.weight * saved.mean() / e_dec
        dc_t += t.weight * dc.mean() / e_dec
        pen_t += t.weight * pen.mean() / e_t
        per_task[t.name] = {"utility": float(z.mean()), "decisions": float(e_t), "saved": float(saved.mean()),
                            "complexity": float(dc.mean()), "penalty": float(pen.mean() / e_t)}
    return Utility(float(value), float(np.sqrt(var)), float(saved_t), float(dc_t), float(pen_t), per_task,
                   int(sum(t.n for t in tasks)))


def _option_table(skill, task: TaskSample, tables: dict | None):
    if tables is None:
        return option_table(skill, task)
    key = (id(skill), id(task))       # the caller holds both while it keeps the dict
    if key not in tables:
        tables[key] = option_table(skill, task)
    return tables[key]


def incremental_utility(skill, current: list, tasks: list[TaskSample], *, tables: dict | None = None) -> float:
    """``U(D ∪ {π}) − U(D)`` for ``π = skill`` and ``D = current``.

    Parameters
    ----------
    skill : GeneralPolicy
    current : list
        The skills already chosen.
    tasks : list of TaskSample
    tables : dict, optional
        As :func:`utility`'s: option tables kept across calls over the same tasks.

    Returns
    -------
    float

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies, load_reach_door_skill
    >>> tasks = sample_tasks(load_reach_door_policies(), 100, seed=0)
    >>> incremental_utility(load_reach_door_skill(), [], tasks) > 0
    True
    """
    tables = {} if tables is None else tables
    return utility(list(current) + [skill], tasks, tables=tables).value - utility(list(current), tasks, tables=tables).value
