"""Action-set control (thesis Section 5.4): which stored general policies join a new task's actions.

Utility here is taken over the agent's whole history of tasks. Starting from the
primitive actions alone, the general policy with the largest incremental utility
``U(D ∪ {π}) − U(D)`` joins the set ``D`` while that gain is positive (forward
selection); a policy that adds nothing — a duplicate, or one that reproduces none of
the history — gets no place. Each chosen option gets an exploration weight from its
gain: ``1 + (boost − 1) · gain / max gain`` (the best option ``boost``, primitive
actions 1), which the SMDP learner uses as a prior on how often to try it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..exceptions import ParameterError
from .estimate import Utility, sample_tasks, utility

__all__ = ["ActionSet", "choose_action_set", "exploration_weights"]


@dataclass
class ActionSet:
    """The chosen options, in the order they joined, and why.

    Parameters
    ----------
    chosen : list of str
        The skills chosen, in the order they joined.
    gains : dict
        Name -> its incremental utility when it joined.
    rejected : dict
        Name -> the best incremental utility it could still add (≤ 0).
    weights : dict
        Name -> exploration weight (primitive actions have 1).
    utility : Utility
        The utility of the chosen set.
    history : list of str
        The tasks it was chosen for.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies, load_reach_door_skill
    >>> aset = choose_action_set({"reach_door": load_reach_door_skill()}, load_reach_door_policies(), trajectories=50)
    >>> aset.chosen, aset.weights
    (['reach_door'], {'reach_door': 2.0})
    """

    chosen: list
    gains: dict                    # name -> incremental utility when it joined
    rejected: dict                 # name -> best incremental utility it could still add (<= 0)
    weights: dict                  # name -> exploration weight (primitive actions: 1)
    utility: Utility
    history: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"chosen": self.chosen, "gains": self.gains, "rejected": self.rejected, "weights": self.weights,
                "utility": self.utility.to_dict(), "history": self.history}


def exploration_weights(gains: dict, boost: float = 2.0) -> dict:
    """``1 + (boost − 1) · gain / max gain`` for each option with a positive gain.

    Parameters
    ----------
    gains : dict
        Name -> incremental utility.
    boost : float
        The best option's weight (≥ 1).

    Returns
    -------
    dict
        Name -> exploration weight.

    Examples
    --------
    >>> exploration_weights({"a": 0.4, "b": 0.1}, boost=3.0)
    {'a': 3.0, 'b': 1.5}
    """
    if not boost >= 1.0:
        raise ParameterError(f"boost: expected a number >= 1, got {boost!r}")
    top = max(gains.values(), default=0.0)
    return {k: 1.0 + (boost - 1.0) * g / top for k, g in gains.items() if g > 0 and top > 0}


def _skills(skills) -> dict:
    if hasattr(skills, "names") and hasattr(skills, "load"):      # a SkillStore
        return {n: skills.load(n) for n in skills.names()}
    if isinstance(skills, dict):
        return dict(skills)
    raise ParameterError(f"skills: expected a SkillStore or a dict of name -> GeneralPolicy, got {type(skills).__name__}")


def choose_action_set(skills, history, *, trajectories: int = 1000, seed: int = 0, boost: float = 2.0,
                      max_options: int | None = None) -> ActionSet:
    """Choose the options for a new task from stored general policies and a history of tasks.

    Forward selection by incremental utility over the whole history: the skill that adds
    the most joins while it adds something; a duplicate or a skill that reproduces nothing
    never joins (thesis Chapter 5, action-set control).

    Parameters
    ----------
    skills : SkillStore or dict
        The candidates, by name.
    history : list
        Policies of the tasks met so far (graphs, files or base policies), or their
        sampled trajectories (a list of :class:`~polhom_logic.utility.TaskSample`).
    trajectories, seed : int
        Trajectories sampled per history task, and their seed.
    boost : float
        Exploration weight of the best option (see :func:`exploration_weights`).
    max_options : int, optional
        At most this many options.

    Returns
    -------
    ActionSet

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_policies, load_reach_door_skill
    >>> skill = load_reach_door_skill()
    >>> aset = choose_action_set({"a": skill, "b": skill}, load_reach_door_policies(), trajectories=50)
    >>> aset.chosen, sorted(aset.rejected)         # the duplicate adds nothing
    (['a'], ['b'])
    """
    cands = _skills(skills)
    if not cands:
        raise ParameterError("skills: the store holds no general policy to choose from")
    if not history:
        raise ParameterError("history: expected at least one task")
    tasks = history if all(hasattr(t, "states") and hasattr(t, "base") for t in history) else \
        sample_tasks(history, trajectories, seed=seed)
    chosen, gains = [], {}
    tables: dict = {}            # each skill's option table on each task, computed once for every trial set
    current = utility([], tasks, tables=tables)
    rejected = {}
    while len(chosen) < (max_options if max_options is not None else len(cands)):
        rest = [n for n in sorted(cands) if n not in chosen]
        if not rest:
            break
        trial = {n: utility([cands[c] for c in chosen] + [cands[n]], tasks, tables=tables) for n in rest}
        best = max(rest, key=lambda n: trial[n].value)       # ties: the first name
        gain = trial[best].value - current.value
        if gain <= 0:
            rejected = {n: trial[n].value - current.value for n in rest}
            break
        chosen.append(best)
        gains[best] = gain
        current = trial[best]
    return ActionSet(chosen, gains, rejected, exploration_weights(gains, boost), current, [t.name for t in tasks])
