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
converted once per ``reset`` (:func:`polhom_logic.minigrid.minigrid_world`).

Examples
--------
>>> import gymnasium as gym
>>> import polhom_logic.gymnasium_env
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

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("polhom_logic.skill_wrapper needs gymnasium: pip install 'polhom_logic[gym]'") from exc

from .domain import GridWorld
from .exceptions import ParameterError, TaskError
from .features.observe import observations
from .features.space import feature_matrix
from .reuse.options import bindings

__all__ = ["SkillOptions"]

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
                 gamma: float = 0.99, n_options: int | None = None):
        super().__init__(env)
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
        self._world, self._goals = None, []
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

    # ------------------------------------------------------------------ layout
    def _bind(self, world: GridWorld) -> None:
        """Take a layout: its goal bindings, and every state's feature vector under each (one vectorised pass)."""
        self._world = world
        self._goals = bindings(world, self.kind)
        feats = self._fast._features
        self._X = [np.ascontiguousarray(feature_matrix(feats, observations(world.attributes, g))) for g in self._goals]

    def _bind_minigrid(self) -> None:
        from .minigrid import minigrid_world
        self._bind(GridWorld(minigrid_world(self.env)))

    @property
    def option_names(self) -> list[str]:
        """The option actions, in order (action ``n_primitive + k`` is option ``k``)."""
        return [f"{self.name}[{g.get('index', k)}]" for k, g in enumerate(self._goals)][: self._n_opt]

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        if self._minigrid:
            self._bind_minigrid()
        return obs, info

    def _state(self) -> int | None:
        u = self.env.unwrapped
        if self._minigrid:
            x, y = (int(v) for v in u.agent_pos)
            try:
                return self._world.state_id(x, y, int(u.agent_dir))
            except TaskError:     # turned inside door 0's cell, which the converted world's task makes its goal
                return None
        return int(u._last)

    def available_states(self, k: int):
        """The states of the current layout where option ``k`` is available (a rule other than the goal's holds)."""
        idx = self._fast.state_index(None, held=self._fast.rules.holds_matrix(self._X[k]))
        return np.flatnonzero((idx >= 0) & (idx != self._fast.goal))

    def _current_obs(self):
        u = self.env.unwrapped
        return u.gen_obs() if self._minigrid else u._obs(u._last)

    def decide(self, k: int) -> str | None:
        """The primitive action option ``k`` takes in the current state (``None``: it is not available here)."""
        s = self._state()
        if s is None:
            return None
        b = self._fast.rules.first_vector(self._X[k][s], self._fast._all)
        if b < 0 or b == self._fast.goal:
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
            s = self._state()
            if s is None or s in seen:
                break
            seen.add(s)
            a = self.decide(k)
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
