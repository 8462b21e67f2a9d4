"""Gymnasium adapter: a :class:`GridWorld` as a registered ``gymnasium.Env``.

Importing this module needs the ``gym`` extra (``pip install polhom_logic[gym]``)
and registers ``polhom_logic/GridWorld-v0``. The core library does not import it.

Examples
--------
>>> import gymnasium as gym
>>> import polhom_logic.gymnasium_env  # registers the environment
>>> env = gym.make("polhom_logic/GridWorld-v0", world="e1_two_rooms")
>>> obs, info = env.reset(seed=0)
>>> env.observation_space.contains(obs), int(env.action_space.n)
(True, 3)
"""

from __future__ import annotations

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("polhom_logic.gymnasium_env needs gymnasium: pip install 'polhom_logic[gym]'") from exc

from .domain.tasks import Task
from .domain.world import GridWorld

__all__ = ["GridWorldEnv", "ENV_ID"]

ENV_ID = "polhom_logic/GridWorld-v0"


class GridWorldEnv(gymnasium.Env):
    """An orientation grid world with a task, following the Gymnasium API exactly.

    Observations are integer state ids (``Discrete(n_states)``); ``info["state"]``
    is the ``(floor, x, y, o, status)`` tuple and ``env.unwrapped.world`` the
    :class:`GridWorld`, whose model ``P`` is exposed as ``env.unwrapped.P`` like
    Gymnasium's toy-text environments.

    Parameters
    ----------
    world : str or GridMap
        A built-in world, a map file, or a parsed map.
    task : Task, optional
        Default: reach door 0.
    stochastic : bool
        The 80/20 dynamics.
    max_episode_steps : int, optional
        Episodes are truncated after this many steps.
    render_mode : {"ansi"}, optional

    Examples
    --------
    >>> from polhom_logic.domain import ReachDoor
    >>> env = GridWorldEnv("e1_two_rooms", ReachDoor(goal=0))
    >>> obs, info = env.reset(seed=0)
    >>> obs2, reward, terminated, truncated, info = env.step(0)
    >>> env.observation_space.contains(obs2), reward
    (True, -0.25)
    """

    metadata = {"render_modes": ["ansi"]}

    def __init__(self, world="e1_two_rooms", task: Task | None = None, stochastic: bool = False,
                 max_episode_steps: int | None = None, render_mode: str | None = None):
        self.world = GridWorld(world, task, stochastic=stochastic, max_episode_steps=max_episode_steps)
        self.observation_space = spaces.Discrete(self.world.n_states)
        self.action_space = spaces.Discrete(self.world.n_actions)
        self.render_mode = render_mode
        self.P = self.world.P
        self._last = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None or self.world._rng is not self.np_random:
            self.world.seed_generator(self.np_random)      # every draw comes from the env's np_random
        obs, info = self.world.reset(options=options)
        self._last = obs
        return obs, info

    def step(self, action):
        obs, r, term, trunc, info = self.world.step(action)
        self._last = obs
        return obs, r, term, trunc, info

    def render(self):
        if self.render_mode == "ansi" and self._last is not None:
            return self.world.render_state(self._last)
        return None


if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="polhom_logic.gymnasium_env:GridWorldEnv")
