"""Stored skills as options in a Gymnasium env: one wrapper step runs an option to its end.

:class:`SkillOptions` wraps this library's ``GridWorldEnv`` or a MiniGrid env (the
``minigrid`` extra) and appends one action per goal binding of a skill (``reach_door[k]``
for each door ``k``) to the env's own. Taking an option runs it, SMDP-style, until it
arrives (its goal rule holds), no rule holds, it repeats a state, the episode ends or
``bound`` steps have passed; the step returns the summed reward and reports
``info["option"]``, ``info["primitive_steps"]`` and ``info["discounted_reward"]``.
Decisions come from the skill's compiled rules (:meth:`GeneralPolicy.compile`) over
feature vectors computed for every state of the layout at once when it is bound.

In a MiniGrid env the options speak MiniGrid's codes (forward 2, left 0, right 1) and
open a closed door in front of them with TOGGLE (5) before walking through; the grid is
converted once per ``reset`` (:func:`polhom_logic.envs.minigrid.minigrid_world`).

Examples
--------
>>> import gymnasium as gym
>>> import polhom_logic.envs.gymnasium_env
>>> from polhom_logic.datasets import load_reach_door_skill
>>> from polhom_logic.domain import ReachDoor
>>> env = SkillOptions(gym.make("polhom_logic/GridWorld-v0", world="e4_types_open", task=ReachDoor(goal=0)),
...                    load_reach_door_skill())
>>> env.option_names, int(env.action_space.n)
(['reach_door[0]', 'reach_door[1]'], 5)
>>> obs, info = env.reset(seed=0, options={"state": (4, 6, 1)})
>>> obs, reward, terminated, truncated, info = env.step(3)       # reach_door[0]
>>> info["option"], terminated, info["primitive_steps"] >= 1
('reach_door[0]', True, True)
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("polhom_logic.envs.skill_wrapper needs gymnasium: pip install 'polhom_logic[gym]'") from exc

from ..domain import GridWorld, ReachDoor, ReachTile
from ..exceptions import ParameterError
from ..features.observe import observations
from ..features.space import feature_matrix
from ..reuse.options import _check_start, bindings
from ..reuse.smdp import smdp_update
from ..reuse.curves import Curve, never_finishing_return

__all__ = ["SkillOptions", "learn_with_options", "EnvLearning"]

_MINIGRID = {"FORWARD": 2, "TURN-LEFT": 0, "TURN-RIGHT": 1}
_TOGGLE = 5


class SkillOptions(gymnasium.Wrapper):
    """Offer a skill's options (one per goal binding) as extra actions of a Gymnasium env.

    Parameters
    ----------
    env : gymnasium.Env
        ``polhom_logic/GridWorld-v0`` (with ``action_codes="polhom"``) or a MiniGrid env.
    skill : GeneralPolicy
        With or without a lattice.
    kind : {"door", "object", "trash"}
        What the skill's goal binds to.
    name : str, optional
        The options' name (default: the skill's, or ``"skill"``).
    bound : int
        An option's step cap.
    gamma : float
        The discount of ``info["discounted_reward"]``.
    n_options : int, optional
        How many option actions to offer (default: the bindings of the first layout).
        An option beyond the current layout's bindings is unavailable: taking it costs
        nothing and changes nothing (``info["available"] = False``).
    start : {"any", "top"}
        Where an option may start: wherever the skill decides (default), or — for a
        lattice — only where its top node decides; once started it goes on wherever any
        node decides (as :func:`~polhom_logic.reuse.general_options` ``start="top"``).

    Examples
    --------
    >>> import gymnasium as gym
    >>> import minigrid
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> env = SkillOptions(gym.make("MiniGrid-MultiRoom-N2-S4-v0"), load_reach_door_skill(), n_options=1)
    >>> obs, info = env.reset(seed=0)
    >>> int(env.action_space.n), env.option_names
    (8, ['reach_door[0]'])
    """

    def __init__(self, env, skill, *, kind: str = "door", name: str | None = None, bound: int = 100,
                 gamma: float = 0.99, n_options: int | None = None, start: str = "any"):
        super().__init__(env)
        _check_start(start)
        u = env.unwrapped
        self._minigrid = hasattr(u, "grid") and hasattr(u, "agent_pos")
        if not self._minigrid and not hasattr(u, "world"):
            raise ParameterError("env: expected polhom_logic/GridWorld-v0 or a MiniGrid env")
        if not self._minigrid and getattr(u, "action_codes", "polhom") != "polhom":
            raise ParameterError("env: a GridWorldEnv with action_codes='polhom' (options speak its own codes)")
        if not 0 < gamma <= 1:
            raise ParameterError(f"gamma: expected a discount in (0, 1], got {gamma!r}")
        if isinstance(bound, bool) or not isinstance(bound, int) or bound < 1:
            raise ParameterError(f"bound: expected a positive number of steps, got {bound!r}")
        self.skill, self.kind, self.bound, self.gamma = skill, kind, bound, gamma
        self.name = name or skill.name or "skill"
        self._fast = skill.compile()
        self._acts = [b.action for b in skill.decision_states]
        # the abstract states an option may start from: the top node's own (decision_states lists them first)
        self._n_start = len(skill.states) if start == "top" and skill.levels else len(self._acts)
        self._world, self._goals, self._layout, self._doors = None, [], None, []
        self._worlds, self._cell_state, self._start_cells = [], [], []
        if not self._minigrid:
            self._bind(u.world)
        self._n_prim = int(env.action_space.n)
        self._n_opt = n_options
        if self._n_opt is None:
            if self._minigrid:
                if getattr(u, "grid", None) is None or getattr(u, "agent_pos", None) is None:
                    raise ParameterError("n_options: a MiniGrid env's layout is known only after reset(); "
                                         "give n_options, or wrap the env after resetting it")
                self._bind_minigrid()
            self._n_opt = len(self._goals)
        elif isinstance(self._n_opt, bool) or not isinstance(self._n_opt, int) or self._n_opt < 1:
            raise ParameterError(f"n_options: expected a positive number of options, got {n_options!r}")
        self.action_space = spaces.Discrete(self._n_prim + self._n_opt)

    @property
    def step_reward(self) -> float:
        """The reward of a step that does not end the episode: the world's step cost, 0 in MiniGrid."""
        return 0.0 if self._minigrid else float(self.env.unwrapped.world.step_reward)

    # ------------------------------------------------------------------ layout
    def _bind(self, world: GridWorld, *, per_binding: bool = False) -> None:
        """Take a layout: its goal bindings, and every state's feature vector under each (one vectorised pass).

        With ``per_binding`` (a MiniGrid layout) option ``k`` acts in the layout with its own
        binding as the goal: in ``world`` (whose task's goal is door 0) the agent cannot turn
        inside door 0's cell, but option ``k`` walks and turns there like on any floor.
        """
        self._world = world
        self._goals = bindings(world, self.kind)
        self._worlds = [_binding_world(world, self.kind, g) if per_binding else world for g in self._goals]
        feats = self._fast._features
        self._X = [np.ascontiguousarray(feature_matrix(feats, observations(w.attributes, g)))
                   for w, g in zip(self._worlds, self._goals)]
        # each state's deciding abstract state under each binding (-1: no rule holds), from the compiled rules
        self._decides = [self._fast.state_index(None, held=self._fast.rules.holds_matrix(X)) for X in self._X]
        self._cell_state = [_cells(w) for w in self._worlds]
        self._start_cells = list(_cells(world))

    def _bind_minigrid(self) -> None:
        from .minigrid import env_map_text, map_from_text
        name, text = env_map_text(self.env)
        if text != self._layout:         # a new layout (resetting to the same one keeps its features)
            self._bind(GridWorld(map_from_text(name, text)), per_binding=True)
            self._layout = text

    @property
    def option_names(self) -> list[str]:
        """The option actions, in order (action ``n_primitive + k`` is option ``k``)."""
        return [f"{self.name}[{g.get('index', k)}]" for k, g in enumerate(self._goals)][: self._n_opt]

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        if self._minigrid:
            self._bind_minigrid()
            self._doors = [o for o in self.env.unwrapped.grid.grid if o is not None and o.type == "door"]
        return obs, info

    def _state(self, k: int) -> int | None:
        """The current state's id in :meth:`option_world` ``(k)`` (``None``: not one of its states)."""
        u = self.env.unwrapped
        if self._minigrid:
            return self._cell_state[k].get((int(u.agent_pos[0]), int(u.agent_pos[1]), int(u.agent_dir)))
        return int(u.current_state)

    def option_world(self, k: int) -> GridWorld:
        """The world option ``k`` acts in: the current layout with its binding as the goal.

        For ``polhom_logic/GridWorld-v0``, the env's own world (its states are the env's).

        Parameters
        ----------
        k : int
            The option's index.

        Returns
        -------
        GridWorld
        """
        return self._worlds[k]

    def option_goal(self, k: int) -> dict:
        """The goal binding of option ``k`` in the current layout (:func:`polhom_logic.policy.grid_bindings`).

        Parameters
        ----------
        k : int
            The option's index.

        Returns
        -------
        dict
        """
        return self._goals[k]

    def available_states(self, k: int):
        """The states of :meth:`option_world` ``(k)`` where option ``k`` is available (may start: a rule other than the
        goal's holds, of the top node's with ``start="top"``)."""
        idx = self._decides[k]
        return np.flatnonzero((idx >= 0) & (idx != self._fast.goal) & (idx < self._n_start))

    def state_key(self):
        """A hashable key of the current state, for tabular learning through the wrapper.

        MiniGrid: ``(x, y, direction, which doors are open, what is carried)`` (a door's
        state changes what FORWARD does); ``polhom_logic/GridWorld-v0``: the state id.
        """
        u = self.env.unwrapped
        if not self._minigrid:
            return int(u.current_state)
        doors = tuple(bool(o.is_open) for o in self._doors)
        carrying = None if u.carrying is None else (u.carrying.type, u.carrying.color)
        return (int(u.agent_pos[0]), int(u.agent_pos[1]), int(u.agent_dir), doors, carrying)

    def _place(self, rng) -> None:
        """Put the agent in a state drawn uniformly from the layout's (exploring starts)."""
        u = self.env.unwrapped
        if not self._minigrid:
            u.reset(options={"state": int(rng.integers(self._world.n_states))})
            return
        free = [c for c in self._start_cells if u.grid.get(c[0], c[1]) is None]
        x, y, o = free[int(rng.integers(len(free)))]
        u.agent_pos, u.agent_dir = np.array([x, y]), o

    def available_options(self) -> list[int]:
        """The option actions (``n_primitive + k``) available in the current state."""
        return [self._n_prim + k for k in range(min(self._n_opt, len(self._goals))) if self.decide(k) is not None]

    def _current_obs(self):
        u = self.env.unwrapped
        return u.gen_obs() if self._minigrid else u.observe(u.current_state)

    def decide(self, k: int, *, started: bool = False) -> str | None:
        """The primitive action option ``k`` takes in the current state (``None``: it is not available here).

        ``started``: the option is running already, so any node's rule may decide (with
        ``start="top"`` only the top node's may start it).
        """
        s = self._state(k)
        if s is None:
            return None
        b = int(self._decides[k][s])
        if b < 0 or b == self._fast.goal or (not started and b >= self._n_start):
            return None
        return self._acts[b]

    def step(self, action):
        if not isinstance(action, (int, np.integer)) or not 0 <= action < self.action_space.n:
            raise ParameterError(f"action: expected an int 0..{self.action_space.n - 1}, got {action!r}")
        if action < self._n_prim:
            return self.env.step(action)
        k = int(action) - self._n_prim
        name = f"{self.name}[{k}]"
        if k >= len(self._goals):
            return self._current_obs(), 0.0, False, False, {"option": name, "available": False, "primitive_steps": 0,
                                            "discounted_reward": 0.0}
        total, disc, steps = 0.0, 0.0, 0
        g = 1.0
        seen = set()
        obs, terminated, truncated, info = None, False, False, {}
        names = self._world.action_names
        while steps < self.bound:
            s = self._state(k)
            if s is None or s in seen:
                break
            seen.add(s)
            a = self.decide(k, started=steps > 0)
            if a is None:
                break
            if self._minigrid:
                if a == "FORWARD":
                    front = self.env.unwrapped.grid.get(*self.env.unwrapped.front_pos)
                    if front is not None and front.type == "door" and not front.is_open:
                        obs, r, terminated, truncated, info = self.env.step(_TOGGLE)
                        total, disc, steps, g = total + r, disc + g * r, steps + 1, g * self.gamma
                        if terminated or truncated:
                            break
                code = _MINIGRID.get(a)
            else:
                code = names.index(a) if a in names else None
            if code is None:
                break
            obs, r, terminated, truncated, info = self.env.step(code)
            total, disc, steps, g = total + r, disc + g * r, steps + 1, g * self.gamma
            if terminated or truncated:
                break
        if obs is None:          # not available here: nothing happened
            obs = self._current_obs()
        info = dict(info, option=name, available=steps > 0, primitive_steps=steps, discounted_reward=disc)
        return obs, total, terminated, truncated, info


@dataclass
class EnvLearning:
    """What :func:`learn_with_options` learned.

    Parameters
    ----------
    q : dict
        State key (:meth:`SkillOptions.state_key`) -> action values, one per action of ``actions``.
    actions : list of int
        The wrapper actions learned over: the primitives chosen, then the options.
    curve : Curve
        The greedy return after each evaluation, against primitive steps.
    steps, episodes, option_calls, option_steps : int
        Primitive steps taken, episodes begun, options run and their primitive steps.

    Examples
    --------
    >>> r = EnvLearning({}, [0, 1], Curve(np.array([10.0]), np.array([0.5]), 1.0, 0.0), 10, 1, 0, 0)
    >>> r.curve.steps_to(0.5)
    10.0
    """

    q: dict
    actions: list
    curve: Curve
    steps: int
    episodes: int
    option_calls: int
    option_steps: int


def learn_with_options(env, *, steps: int, seed: int, optimal: float, actions=None, layout_seed: int | None = None,
                       epsilon: float = 0.1, alpha: float = 1.0, q_init: float = 0.0, gamma: float = 0.99,
                       eval_every: int = 1000, max_eval_steps: int = 1000, use_options: bool = True,
                       exploring_starts: bool = False) -> EnvLearning:
    """Tabular SMDP Q-learning through a :class:`SkillOptions` wrapper (primitives and, optionally, its options).

    An option's update is the SMDP one (:func:`polhom_logic.reuse.smdp_update`, the
    compiled learner's), ``Q(s, o) += α (R + γ^k max Q(s') − Q(s, o))`` with ``R`` the
    discounted reward and ``k`` the primitive steps the wrapper reports (thesis Section
    6.4, Eq. 6.3); a primitive is the ``k = 1`` case. Unlike
    :func:`~polhom_logic.reuse.smdp_q_learning` it reads no model: it steps the wrapped
    environment (a MiniGrid env itself), keeps its values in a dict by
    :meth:`SkillOptions.state_key`, and evaluates by running the greedy policy. Actions are drawn
    ε-greedily among those available (an option where its rules decide), ties broken by
    the seeded generator. After the first episode that ends past each ``eval_every``
    primitive steps, the greedy policy (ties to the lowest action) runs one episode from
    the same start, not counted and not learned from. In a MiniGrid env the observations
    are not rendered meanwhile (the learner reads :meth:`SkillOptions.state_key`; the
    partial view cost 0.8 ms of a 0.9 ms step).

    Parameters
    ----------
    env : SkillOptions
    steps : int
        Budget of primitive steps (options count their primitive steps).
    seed : int
        Seeds the exploration.
    optimal : float
        The optimal return of the task (for the curve's levels).
    actions : list of int, optional
        The primitive actions to learn over (default: all of the env's).
    layout_seed : int, optional
        Every episode resets with this seed (a fixed MiniGrid layout and start).
    epsilon, alpha, q_init, gamma : float
        Exploration rate, step size, initial values (named as :func:`~polhom_logic.reuse.smdp_q_learning` names them), discount.
    eval_every : int
    max_eval_steps : int
        A greedy evaluation stops after this many wrapper steps.
    use_options : bool
        ``False``: primitives only, the baseline.
    exploring_starts : bool
        Each learning episode starts from a state drawn uniformly from the layout's
        (a free cell and direction; in MiniGrid the doors as the reset leaves them);
        evaluations always start where the env does.

    Returns
    -------
    EnvLearning

    Examples
    --------
    >>> import gymnasium as gym
    >>> import polhom_logic.envs.gymnasium_env
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> from polhom_logic.domain import ReachDoor
    >>> env = SkillOptions(gym.make("polhom_logic/GridWorld-v0", world="e4_types_open", task=ReachDoor(goal=1),
    ...                             max_episode_steps=200), load_reach_door_skill())
    >>> r = learn_with_options(env, steps=3000, seed=0, optimal=1.0, eval_every=1000, layout_seed=0)
    >>> r.steps >= 3000, r.option_calls > 0, len(r.curve.steps) >= 2
    (True, True, True)
    """
    if not isinstance(env, SkillOptions):
        raise ParameterError(f"env: expected a SkillOptions wrapper, got {type(env).__name__}")
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise ParameterError(f"steps: expected a positive number of primitive steps, got {steps!r}")
    if not 0 <= epsilon <= 1:
        raise ParameterError(f"epsilon: expected a probability in [0, 1], got {epsilon!r}")
    if not 0 < alpha <= 1:
        raise ParameterError(f"alpha: expected a step size in (0, 1], got {alpha!r}")
    prims = list(range(env._n_prim)) if actions is None else [int(a) for a in actions]
    if not prims or any(not 0 <= a < env._n_prim for a in prims):
        raise ParameterError(f"actions: expected primitive actions 0..{env._n_prim - 1}, got {actions!r}")
    opts = list(range(env._n_prim, env._n_prim + env._n_opt)) if use_options else []
    acts = prims + opts
    col = {a: i for i, a in enumerate(acts)}
    rng = np.random.default_rng(seed)
    q: dict = {}

    def values(key):
        v = q.get(key)
        if v is None:
            v = q[key] = np.full(len(acts), float(q_init))
        return v

    def allowed():
        return prims + env.available_options() if opts else prims

    def greedy_episode() -> float:
        """The greedy policy's return over one episode from the layout's start: the env has no model to evaluate it on."""
        env.reset(seed=layout_seed)
        total = 0.0
        for _ in range(max_eval_steps):
            v, av = values(env.state_key()), allowed()
            a = max(av, key=lambda b: (v[col[b]], -col[b]))
            _, r, terminated, truncated, _ = env.step(a)
            total += r
            if terminated or truncated:
                break
        return total

    taken = episodes = calls = opt_steps = 0
    next_eval = 0
    xs, ys = [], []
    with _no_render(env.env.unwrapped, env._minigrid):       # the learner reads state_key, not the partial view
        while taken < steps:
            if taken >= next_eval:
                xs.append(float(taken))
                ys.append(greedy_episode())
                next_eval += eval_every
            env.reset(seed=layout_seed)
            if exploring_starts:
                env._place(rng)
            episodes += 1
            key, av = env.state_key(), allowed()
            done = False
            while not done and taken < steps:
                v = values(key)
                if rng.random() < epsilon:
                    a = av[int(rng.integers(len(av)))]
                else:
                    best = max(v[col[b]] for b in av)
                    ties = [b for b in av if v[col[b]] == best]
                    a = ties[int(rng.integers(len(ties)))] if len(ties) > 1 else ties[0]
                _, r, terminated, truncated, info = env.step(a)
                k, disc = 1, float(r)
                if a >= env._n_prim:
                    k, disc = max(int(info["primitive_steps"]), 1), float(info["discounted_reward"])
                    calls, opt_steps = calls + 1, opt_steps + k
                taken += k
                key2, av2 = env.state_key(), allowed()       # the next state's actions serve its turn too
                best_next = 0.0
                if not terminated:
                    v2 = values(key2)
                    best_next = max(v2[col[b]] for b in av2)
                v[col[a]] = smdp_update(v[col[a]], disc, k, best_next, alpha, gamma, terminated)
                key, av, done = key2, av2, terminated or truncated
        xs.append(float(taken))
        ys.append(greedy_episode())
    floor = never_finishing_return(env.step_reward, gamma)
    return EnvLearning(q, acts, Curve(np.array(xs), np.array(ys), float(optimal), floor), taken, episodes, calls, opt_steps)


@contextmanager
def _no_render(u, minigrid: bool = True):
    """Inside, the unwrapped MiniGrid env ``u`` returns one fixed observation instead of rendering its partial view
    (0.8 ms of a 0.9 ms step), for learners that read states, not observations."""
    shadow = minigrid and "gen_obs" not in vars(u)
    if shadow:            # a fresh copy of one observation each step (the env checker wants no shared objects)
        still = u.gen_obs()
        u.gen_obs = lambda: {k: v.copy() if isinstance(v, np.ndarray) else v for k, v in still.items()}
    try:
        yield
    finally:
        if shadow:
            del u.gen_obs


def _cells(world: GridWorld) -> dict:
    """``(x, y, o)`` -> state id of a one-floor world's states in their start status."""
    start = world.task.start_status(world.grid)
    return {(x, y, o): s for s, (f, x, y, o, st) in enumerate(world.states) if f == 0 and st == start}


def _binding_world(world: GridWorld, kind: str, goal: dict) -> GridWorld:
    """``world``'s layout with ``goal`` (a door or tile binding) as its task's goal; ``world`` itself otherwise."""
    if kind == "door":
        task = ReachDoor(goal=int(goal["index"]))
    elif kind == "tile":
        task = ReachTile(tile=int(goal["index"]))
    else:
        return world
    return world if task == world.task else GridWorld(world.grid, task)
