"""A MiniGrid layout as a tabular MDP, read off the env's own ``step``, and a skill's options on it.

:func:`minigrid_mdp` explores a reset MiniGrid env breadth first from its start: a state
is the agent's cell and direction, which doors are open and which locked, what the agent
carries and which pickable objects still lie where they were. Every transition is the
env's own: the state is written into the env, its ``step(a)`` is called (the unwrapped env's:
a wrapper's time limit would count the model's steps), and the state it leaves is read back. So MiniGrid's dynamics (doors that open by toggle, locked doors that
need the key of their colour, pickup) are the model's, and nothing of them is written
again here. The one change is the reward: MiniGrid pays ``1 − 0.9 t / T`` on reaching its
goal, which depends on the step count ``t`` that no state holds; the model pays 1, and a
discount below 1 makes a shorter path worth more, as MiniGrid's own reward does.

:func:`minigrid_options` gives a stored skill's options (one per door of the layout, as
:class:`~polhom_logic.envs.skill_wrapper.SkillOptions` offers them) as arrays over the
model's states, so the compiled SMDP learner (:func:`polhom_logic.reuse.smdp_q_learning`)
learns MiniGrid's task with them: an option acts as the skill decides on the converted
layout, and opens a closed door in front of it by TOGGLE before walking through.

Each function's examples run on MiniGrid-MultiRoom-N2-S4 (seed 0): 64 states, the Goal 7 steps from
the start; ``docs/minigrid.md`` learns its task with the skill's options.
"""

from __future__ import annotations

import hashlib
from collections import deque

import numpy as np

from ..domain import TabularMDP
from ..exceptions import ParameterError
from ..reuse.options import Option
from .skill_wrapper import _MINIGRID, SkillOptions, _no_render

__all__ = ["minigrid_mdp", "minigrid_options", "layout_starts", "MINIGRID_CODES"]

#: MiniGrid's action codes by name (``minigrid.core.actions.Actions``).
MINIGRID_CODES = {"left": 0, "right": 1, "forward": 2, "pickup": 3, "drop": 4, "toggle": 5, "done": 6}

_DIRS = ((1, 0), (0, 1), (-1, 0), (0, -1))       # MiniGrid's directions 0..3: +x, +y, -x, -y


def minigrid_mdp(env, *, actions=("left", "right", "forward", "toggle"), name: str | None = None,
                 max_states: int = 1_000_000) -> TabularMDP:
    """The tabular MDP of a reset MiniGrid env: every state reachable from its start, and the env's own transitions.

    Parameters
    ----------
    env : gymnasium.Env
        A MiniGrid env after ``reset`` (its layout is the one modelled). It is left in
        its start state.
    actions : sequence of str or int
        The actions of the model, by name (``"left"``, ``"right"``, ``"forward"``,
        ``"pickup"``, ``"toggle"``) or MiniGrid code. ``"drop"`` is refused (a dropped
        object lies anywhere, which the state does not hold), and so is ``"toggle"`` in a
        layout with boxes (toggling one replaces it with its contents).
    name : str, optional
        Default: the env's id.
    max_states : int
        Refuse layouts with more reachable states than this.

    Returns
    -------
    TabularMDP
        Attributes ``x``, ``y``, ``dir`` (MiniGrid's direction), ``doors_open`` and
        ``doors_locked`` (bit ``k`` for the ``k``-th door in reading order), ``carrying``
        (index of the carried object among the layout's pickable ones, ``-1``: none) and
        ``objects_present`` (bit ``k``: object ``k`` still lies where it did). Reward 1 on
        the step that ends the episode with MiniGrid's reward above 0, else 0; an episode's
        end (MiniGrid's ``terminated``) leads to an absorbing state. The only start state
        is the env's.

    Examples
    --------
    >>> import gymnasium as gym
    >>> import minigrid
    >>> env = gym.make("MiniGrid-DoorKey-5x5-v0")
    >>> _ = env.reset(seed=1)
    >>> minigrid_mdp(env, actions=["drop"])
    Traceback (most recent call last):
    ...
    polhom_logic.exceptions.ParameterError: actions: 'drop' cannot be modelled (a dropped object may lie anywhere); expected some of left, right, forward, pickup, toggle, done
    >>> mdp = minigrid_mdp(env, actions=["left", "right", "forward", "pickup", "toggle"])
    >>> int(mdp.terminal_mask.sum()) > 0, float(mdp.reward.max())
    (True, 1.0)
    """
    u = env.unwrapped
    if not (hasattr(u, "grid") and hasattr(u, "agent_pos")):
        raise ParameterError(f"env: expected a MiniGrid env, got {type(u).__name__}")
    if getattr(u, "grid", None) is None or getattr(u, "agent_pos", None) is None:
        raise ParameterError("env: a MiniGrid env's layout is known only after reset(); reset it first")
    codes = _action_codes(actions)
    cells = _objects(u)
    doors = [o for _, _, o in _objects(u, "door")]
    picks = [(i, j, o) for i, j, o in cells if o.can_pickup()]
    if MINIGRID_CODES["toggle"] in codes and any(o.type == "box" for _, _, o in cells):
        raise ParameterError("actions: 'toggle' cannot be modelled in a layout with boxes (toggling one replaces it "
                             "with its contents)")
    if u.carrying is not None and all(u.carrying is not o for _, _, o in picks):
        picks.append((-1, -1, u.carrying))          # carried from the start: never on the grid

    def read() -> tuple:
        opened = sum(1 << k for k, d in enumerate(doors) if d.is_open)
        locked = sum(1 << k for k, d in enumerate(doors) if d.is_locked)
        present = sum(1 << k for k, (i, j, o) in enumerate(picks) if i >= 0 and u.grid.get(i, j) is o)
        carrying = next((k for k, (_, _, o) in enumerate(picks) if u.carrying is o), -1)
        return int(u.agent_pos[0]), int(u.agent_pos[1]), int(u.agent_dir), opened, locked, carrying, present

    def write(state: tuple) -> None:
        x, y, d, opened, locked, carrying, present = state
        u.agent_pos, u.agent_dir = (x, y), d
        for k, door in enumerate(doors):
            door.is_open, door.is_locked = bool(opened >> k & 1), bool(locked >> k & 1)
        for k, (i, j, o) in enumerate(picks):
            if i >= 0:
                u.grid.set(i, j, o if present >> k & 1 else None)
        u.carrying = picks[carrying][2] if carrying >= 0 else None
        u.step_count = 0                # MiniGrid's time limit is the learner's episode cap, not the model's

    start = read()
    index, states = {start: 0}, [start]
    rows: list = []
    queue = deque([0])
    with _no_render(u):
        try:
            while queue:
                s = queue.popleft()
                row = []
                for a in codes:
                    write(states[s])
                    _, r, ended, _, _ = u.step(a)       # the env itself: a wrapper's counters would run on
                    s2 = read()
                    k = index.get(s2)
                    if k is None:
                        if len(states) >= max_states:
                            raise ParameterError(f"max_states: the layout has more than {max_states:,} reachable states")
                        k = index[s2] = len(states)
                        states.append(s2)
                        if not ended:
                            queue.append(k)
                    row.append((k, 1.0 if ended and r > 0 else 0.0, bool(ended)))
                rows.append((s, row))
        finally:
            write(start)
    S, A = len(states), len(codes)
    nxt = np.repeat(np.arange(S)[:, None], A, axis=1)          # ends: absorbing, every action
    rew = np.zeros((S, A))
    done = np.ones((S, A), dtype=bool)
    for s, row in rows:
        for a, (k, r, d) in enumerate(row):
            nxt[s, a], rew[s, a], done[s, a] = k, r, d
    table = np.array(states, dtype=np.int64)
    attributes = {key: table[:, c] for c, key in enumerate(("x", "y", "dir", "doors_open", "doors_locked", "carrying",
                                                              "objects_present"))}
    names = [next(n for n, c in MINIGRID_CODES.items() if c == a) for a in codes]
    env_id = getattr(getattr(env, "spec", None), "id", None) or type(u).__name__
    return TabularMDP.from_arrays(nxt[:, :, None], reward=rew[:, :, None], done=done[:, :, None], attributes=attributes,
                                  action_names=names, start_states=[0], name=name or env_id,
                                  step_reward=0.0, goal_reward=1.0, source={"minigrid": env_id, "layout": _layout(u)},
                                  describe_attributes=["x", "y", "dir", "doors_open"])


def layout_starts(mdp: TabularMDP) -> np.ndarray:
    """The states with the layout as its reset leaves it (doors, objects, what is carried), in any cell and direction.

    These are the exploring starts of the live-env learner
    (:func:`~polhom_logic.envs.skill_wrapper.learn_with_options` with ``exploring_starts``):
    pass them as :func:`~polhom_logic.reuse.smdp_q_learning`'s ``episode_starts``.

    Parameters
    ----------
    mdp : TabularMDP
        From :func:`minigrid_mdp`.

    Returns
    -------
    ndarray of int

    Examples
    --------
    >>> import gymnasium as gym
    >>> import minigrid
    >>> env = gym.make("MiniGrid-MultiRoom-N2-S4-v0")
    >>> _ = env.reset(seed=0)
    >>> mdp = minigrid_mdp(env)
    >>> mdp.n_states, mdp.action_names, len(mdp.start_states)
    (64, ['left', 'right', 'forward', 'toggle'], 1)
    >>> from polhom_logic.learning import value_iteration
    >>> round(float(value_iteration(mdp, gamma=0.99).v[mdp.start_states[0]]), 4)    # 0.99 ** 6: the Goal is 7 steps away
    0.9415
    >>> starts = layout_starts(mdp)
    >>> len(starts), bool((mdp.attributes["doors_open"][starts] == 0).all())
    (28, True)
    """
    _check_model(mdp)
    at, s0 = mdp.attributes, int(mdp.start_states[0])
    same = np.ones(mdp.n_states, dtype=bool)
    for key in ("doors_open", "doors_locked", "carrying", "objects_present"):
        same &= np.asarray(at[key]) == at[key][s0]
    return np.flatnonzero(same & ~mdp.terminal_mask).astype(np.int64)


def _check_model(mdp) -> None:
    if not isinstance(mdp, TabularMDP) or mdp.source.get("minigrid") is None:
        raise ParameterError(f"mdp: expected the tabular MDP of a MiniGrid env (from minigrid_mdp), got {mdp!r:.80}")


def _layout(u) -> str:
    """A digest of the grid's fixed layout: every cell's object type (not the state of its doors or where the agent is)."""
    cells = ",".join("" if (o := u.grid.get(i, j)) is None else o.type for j in range(u.height) for i in range(u.width))
    return hashlib.sha256(f"{u.width}x{u.height}:{cells}".encode()).hexdigest()[:16]


def _objects(u, kind: str | None = None) -> list:
    """The grid's objects ``(i, j, object)`` in reading order (rows top to bottom), of one type if ``kind`` is given."""
    return [(i, j, o) for j in range(u.height) for i in range(u.width)
            if (o := u.grid.get(i, j)) is not None and (kind is None or o.type == kind)]


def _action_codes(actions) -> list[int]:
    allowed = [n for n in MINIGRID_CODES if n != "drop"]
    out = []
    for a in actions:
        code = MINIGRID_CODES.get(a) if isinstance(a, str) else a
        if isinstance(code, bool) or not isinstance(code, (int, np.integer)) or code not in MINIGRID_CODES.values():
            raise ParameterError(f"actions: expected MiniGrid action names or codes ({', '.join(allowed)}), got {a!r}")
        if code == MINIGRID_CODES["drop"]:
            raise ParameterError(f"actions: 'drop' cannot be modelled (a dropped object may lie anywhere); expected some "
                                 f"of {', '.join(allowed)}")
        out.append(int(code))
    if not out or len(set(out)) != len(out):
        raise ParameterError(f"actions: expected distinct MiniGrid actions, got {list(actions)!r}")
    return out


def minigrid_options(skill, env, mdp: TabularMDP, *, bound: int = 100, n_options: int | None = None,
                     start: str = "any") -> list[Option]:
    """A skill's options (one per door of the layout) as arrays over :func:`minigrid_mdp`'s states.

    Option ``k`` is :class:`~polhom_logic.envs.skill_wrapper.SkillOptions`' option ``k``:
    available where a rule of the skill other than the goal's holds at the state's cell
    and direction with door ``k`` as the goal, it takes the decided action, TOGGLE instead
    of FORWARD where a closed door is in front (where the model has no TOGGLE it is not
    available there), and ends where its goal rule holds, where no rule holds, on
    repeating a state, at an episode's end or after ``bound`` steps.

    Parameters
    ----------
    skill : GeneralPolicy
        A REACH DOOR skill.
    env : gymnasium.Env
        The MiniGrid env ``mdp`` was read from, in the same layout (checked).
    mdp : TabularMDP
        From :func:`minigrid_mdp`.
    bound : int
    n_options : int, optional
        As for :class:`~polhom_logic.envs.skill_wrapper.SkillOptions`.
    start : {"any", "top"}
        As for :class:`~polhom_logic.envs.skill_wrapper.SkillOptions`: with ``"top"`` a
        lattice's option starts only where its top node decides and, once started, goes on
        wherever any node does (``Option.continues``).

    Returns
    -------
    list of Option

    Examples
    --------
    >>> import gymnasium as gym
    >>> import minigrid
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> env = gym.make("MiniGrid-MultiRoom-N2-S4-v0")
    >>> _ = env.reset(seed=0)
    >>> opts = minigrid_options(load_reach_door_skill(), env, minigrid_mdp(env))
    >>> [o.name for o in opts], int(opts[0].available.sum()) > 0
    (['reach_door[0]'], True)
    """
    _check_model(mdp)
    if _layout(env.unwrapped) != mdp.source.get("layout"):
        raise ParameterError("env: its layout is not the one mdp was read from (reset it with the seed the model's "
                             "env was reset with)")
    wrapped = SkillOptions(env, skill, bound=bound, n_options=n_options, start=start)
    if wrapped._layout is None:              # given n_options, the wrapper binds the layout only on reset
        wrapped._bind_minigrid()
    u = env.unwrapped
    at = mdp.attributes
    # each distinct (cell, direction) once: the model's states repeat them for every door configuration
    places, where = np.unique(np.stack([np.asarray(at[k]) for k in ("x", "y", "dir")], axis=1), axis=0,
                              return_inverse=True)
    where = where.ravel()
    doors = {(i, j): k for k, (i, j, _) in enumerate(_objects(u, "door"))}
    column = {MINIGRID_CODES[n]: a for a, n in enumerate(mdp.action_names)}
    toggle = column.get(MINIGRID_CODES["toggle"], -1)
    steps = np.array(_DIRS)[places[:, 2]]
    door_ahead = np.array([doors.get((int(i), int(j)), -1) for i, j in places[:, :2] + steps])[where]
    opened = np.asarray(at["doors_open"])
    closed_ahead = (door_ahead >= 0) & ~((opened >> np.maximum(door_ahead, 0)) & 1).astype(bool)
    ended = mdp.terminal_mask
    out = []
    for k, name in enumerate(wrapped.option_names):
        cell = wrapped._cell_state[k]
        gs = np.array([cell.get((int(a), int(b), int(c)), -1) for a, b, c in places])[where]
        deciding = np.where(gs >= 0, wrapped._decides[k][np.maximum(gs, 0)], -1)
        arrived = (deciding == wrapped._fast.goal) & ~ended
        action = np.full(mdp.n_states, -1, dtype=np.int64)
        for b in np.unique(deciding[(deciding >= 0) & ~arrived & ~ended]):
            code = _MINIGRID.get(wrapped._acts[b])          # the wrapper's own skill-action codes
            here = (deciding == b) & ~ended
            if code is not None and code in column:
                action[here] = column[code]
            if code == MINIGRID_CODES["forward"]:
                action[here & closed_ahead] = toggle
        may_run = action >= 0
        if wrapped._n_start < len(wrapped._acts):          # start="top" on a lattice: the top node's states start it
            out.append(Option(name, may_run & (deciding < wrapped._n_start), action, arrived, bound=bound,
                              continues=may_run))
        else:
            out.append(Option(name, may_run, action, arrived, bound=bound))
    return out
