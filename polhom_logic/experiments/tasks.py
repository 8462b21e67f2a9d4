"""What the experiments' worker processes run: learning a base policy, learning runs with options.

A process of the pool imports the module of the function it is sent, so these live apart
from the experiment drivers, whose imports (the abstraction, rules, features, scikit-learn,
sympy) a worker never needs: this module imports only the domain, learning, policy-graph
and reuse stages, and a worker starts in a fraction of a second, not two
(``docs/decisions.md``, "Where a warm E1 run's time goes").
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from ..domain import GridWorld, load_map
from ..policy import learn_policy
from ..reuse.smdp import smdp_q_learning

__all__ = ["PolicySpec", "learn_task", "learning_runs", "in_turn"]


@dataclass(frozen=True)
class PolicySpec:
    """One base policy to learn: a world (built-in name or map file), a task, the dynamics.

    Parameters
    ----------
    id : str
        The policy's id (its file name in ``out/policies``).
    world : str
        A built-in world or a ``.map`` file.
    task : Task
    stochastic : bool

    Examples
    --------
    >>> from polhom_logic.domain import ReachDoor
    >>> spec = PolicySpec("two_rooms_door0", "e1_two_rooms", ReachDoor(goal=0), False)
    >>> spec.build().n_states
    834
    """

    id: str
    world: str
    task: object
    stochastic: bool = False

    def build(self) -> GridWorld:
        return GridWorld(load_map(self.world), self.task, stochastic=self.stochastic)


def learn_task(spec: PolicySpec, seed: int, source: str, steps: int):
    """Learn one base policy: its graph and what the experiment records of it.

    Parameters
    ----------
    spec : PolicySpec
    seed, steps : int
    source : {"learned", "optimal"}
        As for :func:`~polhom_logic.policy.learn_policy`.

    Returns
    -------
    graph : networkx.DiGraph
    info : dict
        ``source, steps, value_gap, optimal, id, world, task, stochastic, states, seconds``.

    Examples
    --------
    >>> from polhom_logic.domain import ReachDoor
    >>> graph, info = learn_task(PolicySpec("d0", "e1_two_rooms", ReachDoor(goal=0)), 0, "optimal", 0)
    >>> info["id"], info["states"], info["optimal"]
    ('d0', 834, True)
    """
    tic = time.perf_counter()
    world = spec.build()
    graph, learned = learn_policy(world, seed=seed, steps=steps, source=source, policy_id=spec.id)
    info = {k: learned[k] for k in ("source", "steps", "value_gap", "optimal")}
    info.update({"id": spec.id, "world": world.grid.name, "task": spec.task.to_dict(), "stochastic": spec.stochastic,
                 "states": world.n_states, "seconds": round(time.perf_counter() - tic, 3)})
    return graph, info


def learning_runs(world, options, table, v_star, run_seeds, settings) -> list:
    """One learner per seed of ``run_seeds`` on ``world`` with ``options``: ``(curve, option_calls, steps)`` each.

    Parameters
    ----------
    world : MDP
    options : list of Option
    table : MacroTable or None
        The options' outcomes, computed once for the runs (deterministic worlds).
    v_star : ndarray
        The optimal values the curves are normalised by.
    run_seeds : list of int
    settings : dict
        Keyword arguments of :func:`~polhom_logic.reuse.smdp_q_learning`.

    Returns
    -------
    list of tuple

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.learning import value_iteration
    >>> w = GridWorld("e1_novel_two_rooms", ReachDoor(goal=0))
    >>> (curve, calls, steps), = learning_runs(w, [], None, value_iteration(w)[0], [7], dict(steps=1000, eval_every=500))
    >>> curve.steps.tolist(), steps
    ([500.0, 1000.0], 1000)
    """
    out = []
    for run_seed in run_seeds:
        res = smdp_q_learning(world, options, seed=run_seed, v_star=v_star, table=table, **settings)
        out.append((res.curve, res.option_calls, res.steps))
    return out


def in_turn(fn, calls: list) -> list:
    """``fn(*args)`` for each ``args`` of ``calls``, one after another: work sent as one task keeps to one process.

    E1 sends its early runs this way, so that they learn on one core while the abstraction
    has the other (on two cores, three busy processes slowed the abstraction by a third).

    Parameters
    ----------
    fn : callable
    calls : list of tuple

    Returns
    -------
    list
        Each call's result, in order.

    Examples
    --------
    >>> in_turn(pow, [(2, 3), (3, 2)])
    [8, 9]
    """
    return [fn(*args) for args in calls]
