"""Gymnasium adapter: a :class:`GridWorld` as a registered ``gymnasium.Env``.

Importing this module needs the ``gym`` extra (``pip install polhom_logic[gym]``)
and registers ``polhom_logic/GridWorld-v0`` with a time limit of 1,000 steps
(``gym.make`` wraps it in ``TimeLimit``). The core library does not import it.

Observations
    ``observation="dict"`` (the default): a ``Dict`` space with the state id
    (``"state"``) and the agent's ``"x"``, ``"y"``, ``"o"`` and ``"floor"``;
    ``observation="id"``: the bare state id (``Discrete(n_states)``), for tabular
    learners. ``info["state"]`` is the ``(floor, x, y, o, status)`` tuple either way.
Actions
    ``action_codes="polhom"`` (the default): the task's actions in the order of
    ``env.unwrapped.world.action_names`` — 0 = FORWARD, 1 = TURN-LEFT, 2 = TURN-RIGHT,
    then the task's others (PICK, DROP, PICK-DROP, UP/DOWN). ``action_codes="minigrid"``:
    MiniGrid's codes — 0 = left, 1 = right, 2 = forward, 3 = pickup, 4 = drop,
    5 = toggle, 6 = done; a code the task has no action for leaves the state unchanged
    and costs a step. Orientation is MiniGrid's too: 0 = +x, 1 = +y, 2 = −x, 3 = −y.
Rendering
    ``render_mode="ansi"`` (the map as text, the agent an arrow) or ``"rgb_array"``
    (an ``(H, W, 3)`` uint8 image, :data:`TILE` pixels a cell, drawn with numpy — no
    plotting library needed); ``metadata["render_fps"]`` is 4.
Seeding
    Every draw (start states, stochastic outcomes) comes from the env's ``np_random``,
    seeded by ``reset(seed=...)``.

Examples
--------
>>> import gymnasium as gym
>>> import polhom_logic.envs.gymnasium_env  # registers the environment
>>> env = gym.make("polhom_logic/GridWorld-v0", world="e1_two_rooms")
>>> obs, info = env.reset(seed=0)
>>> env.observation_space.contains(obs), sorted(obs), int(env.action_space.n)
(True, ['floor', 'o', 'state', 'x', 'y'], 3)
>>> env.spec.max_episode_steps
1000
"""

from __future__ import annotations

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("polhom_logic.envs.gymnasium_env needs gymnasium: pip install 'polhom_logic[gym]'") from exc

import numpy as np

from ..domain.grid.maps import Cell
from ..domain.grid.tasks import LYING, Action, Task
from ..domain.grid.world import GridWorld
from ..exceptions import ParameterError

__all__ = ["GridWorldEnv", "ENV_ID", "MINIGRID_ACTIONS"]

ENV_ID = "polhom_logic/GridWorld-v0"

#: MiniGrid's action codes and the primitive actions they stand for here (``None``: no such action).
MINIGRID_ACTIONS = {0: (Action.TURN_LEFT,), 1: (Action.TURN_RIGHT,), 2: (Action.FORWARD,),
                    3: (Action.PICK, Action.PICK_DROP), 4: (Action.DROP, Action.PICK_DROP), 5: (), 6: ()}

#: Pixels per cell of ``render_mode="rgb_array"``.
TILE = 12
_CELL_RGB = {Cell.WALL: (64, 64, 64), Cell.EMPTY: (255, 255, 255), Cell.OBSTACLE: (140, 109, 70), Cell.DOOR: (200, 160, 96)}
_COLOURS = {"blue": (47, 111, 208), "red": (208, 58, 47), "green": (58, 154, 58), "yellow": (224, 192, 32),
            "purple": (138, 63, 176), "grey": (128, 128, 128), "orange": (224, 138, 32), "black": (32, 32, 32),
            "white": (240, 240, 240)}


def _rgb_of(colour: str) -> tuple:
    return _COLOURS.get(colour, (32, 32, 32))


class GridWorldEnv(gymnasium.Env):
    """An orientation grid world with a task, following the Gymnasium API exactly.

    See the module docstring for the observation, action codes, rendering and seeding.
    ``env.unwrapped.world`` is the :class:`GridWorld`; its model ``P`` is exposed as
    ``env.unwrapped.P`` like Gymnasium's toy-text environments.

    Parameters
    ----------
    world : str or GridMap
        A built-in world, a map file, or a parsed map.
    task : Task, optional
        Default: reach door 0.
    stochastic : bool
        The 80/20 dynamics.
    max_episode_steps : int, optional
        The world truncates episodes after this many steps (``gym.make`` adds its own
        1,000-step ``TimeLimit``).
    render_mode : {"ansi", "rgb_array"}, optional
    observation : {"dict", "id"}
        A ``Dict`` of the state id and ``x, y, o, floor``, or the bare state id.
    action_codes : {"polhom", "minigrid"}
        This library's action order, or MiniGrid's codes.

    Examples
    --------
    >>> from polhom_logic.domain import ReachDoor
    >>> env = GridWorldEnv("e1_two_rooms", ReachDoor(goal=0), action_codes="minigrid")
    >>> obs, info = env.reset(seed=0, options={"state": (6, 5, 0)})
    >>> obs2, reward, terminated, truncated, info = env.step(2)          # MiniGrid's "forward"
    >>> (obs2["x"], obs2["y"], obs2["o"]), reward
    ((7, 5, 0), -0.25)
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}

    def __init__(self, world="e1_two_rooms", task: Task | None = None, stochastic: bool = False,
                 max_episode_steps: int | None = None, render_mode: str | None = None, observation: str = "dict",
                 action_codes: str = "polhom"):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ParameterError(f"render_mode: expected one of {', '.join(self.metadata['render_modes'])} or None, "
                                 f"got {render_mode!r}")
        if observation not in ("dict", "id"):
            raise ParameterError(f"observation: expected 'dict' or 'id', got {observation!r}")
        if action_codes not in ("polhom", "minigrid"):
            raise ParameterError(f"action_codes: expected 'polhom' or 'minigrid', got {action_codes!r}")
        self.world = GridWorld(world, task, stochastic=stochastic, max_episode_steps=max_episode_steps)
        g = self.world.grid
        self.observation_mode, self.action_codes = observation, action_codes
        if observation == "dict":
            self.observation_space = spaces.Dict({"state": spaces.Discrete(self.world.n_states),
                                                  "x": spaces.Discrete(g.width), "y": spaces.Discrete(g.height),
                                                  "o": spaces.Discrete(4), "floor": spaces.Discrete(g.n_floors)})
        else:
            self.observation_space = spaces.Discrete(self.world.n_states)
        acts = list(self.world.actions)
        if action_codes == "minigrid":
            self._code = [next((acts.index(a) for a in MINIGRID_ACTIONS[c] if a in acts), -1) for c in range(7)]
            self.action_space = spaces.Discrete(7)
        else:
            self._code = list(range(len(acts)))
            self.action_space = spaces.Discrete(len(acts))
        self.render_mode = render_mode
        self.P = self.world.P
        self._episode = self.world.episode()          # seeded from np_random at reset
        self._last = None

    @property
    def current_state(self) -> int | None:
        """The state id of the current episode (``None`` before ``reset``)."""
        return self._last

    def observe(self, s: int):
        """The observation of state ``s`` in this env's ``observation`` mode."""
        if self.observation_mode == "id":
            return s
        f, x, y, o, _ = self.world.states[s]
        return {"state": s, "x": x, "y": y, "o": o, "floor": f}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode (``options={"state": id or (x, y, o[, floor])}`` picks the start); ``(obs, info)``."""
        super().reset(seed=seed)
        if seed is not None or self._episode.generator is not self.np_random:
            self._episode.seed_generator(self.np_random)      # every draw comes from the env's np_random
        s, info = self._episode.reset(options=options)
        self._last = s
        return self.observe(s), info

    def step(self, action):
        """Take action ``action`` (in this env's ``action_codes``); ``(obs, reward, terminated, truncated, info)``."""
        if self.action_codes == "polhom":
            s, r, term, trunc, info = self._episode.step(action)          # it checks the action
            self._last = s
            return self.observe(s), r, term, trunc, info
        if not isinstance(action, (int, np.integer)) or not 0 <= action < 7:
            raise ParameterError(f"action: expected an int 0..6 (MiniGrid's codes), got {action!r}")
        a = self._code[action]
        if a < 0:              # a MiniGrid code the task has no action for: the state stays, a step passes
            s, r, term, trunc, info = self._episode.idle()
            return self.observe(s), r, term, trunc, {**info, "no_op": True}
        s, r, term, trunc, info = self._episode.step(a)
        self._last = s
        return self.observe(s), r, term, trunc, info

    def render(self):
        """The current state as text (``"ansi"``) or an RGB image (``"rgb_array"``); ``None`` without a render mode."""
        if self._last is None or self.render_mode is None:
            return None
        if self.render_mode == "ansi":
            return self.world.render_state(self._last)
        return self._rgb(self._last)

    def _rgb(self, s: int) -> np.ndarray:
        """The state drawn with numpy: ``TILE`` pixels a cell; walls dark, doors tan, objects as discs, the agent a triangle."""
        g = self.world.grid
        f, x, y, o, status = self.world.states[s]
        cells = g.cells[f]
        t = TILE
        palette = np.zeros((max(int(c) for c in Cell) + 1, 3), dtype=np.uint8)
        for c, rgb in _CELL_RGB.items():
            palette[int(c)] = rgb
        img = np.repeat(np.repeat(palette[cells], t, axis=0), t, axis=1)
        img[::t, :] = img[:, ::t] = 208                     # grid lines
        yy, xx = np.mgrid[0:t, 0:t] + 0.5
        disc = (xx - t / 2) ** 2 + (yy - t / 2) ** 2 <= (0.38 * t) ** 2
        for tc in g.trash:
            if tc.floor == f:
                img[tc.y * t + 1:(tc.y + 1) * t - 1, tc.x * t + 1:(tc.x + 1) * t - 1] = _rgb_of(tc.colour)
        for k, ob in enumerate(g.objects):
            if ob.floor == f and (k >= len(status) or status[k] == LYING):
                img[ob.y * t:(ob.y + 1) * t, ob.x * t:(ob.x + 1) * t][disc] = _rgb_of(ob.colour)
        # the agent: a triangle pointing along its orientation (0 = +x, 1 = +y, 2 = -x, 3 = -y)
        u, v = (xx - t / 2) / (t / 2), (yy - t / 2) / (t / 2)            # -1..1 across the cell
        along, across = ((u, v), (v, -u), (-u, -v), (-v, u))[o]
        agent = (along > -0.6) & (np.abs(across) <= 0.6 * (0.8 - along) / 1.4)
        img[y * t:(y + 1) * t, x * t:(x + 1) * t][agent] = (232, 80, 47)
        return img

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="polhom_logic.envs.gymnasium_env:GridWorldEnv", max_episode_steps=1000)
