"""Orientation grid worlds as MDPs with an explicit model (thesis Section 7.1).

:class:`GridWorld` joins a :class:`~polhom_logic.domain.grid.maps.GridMap` and a
:class:`~polhom_logic.domain.grid.tasks.Task`. It enumerates every state reachable from
the start states, holds the transition model as dense numpy arrays (for value
iteration and verification) and as Gymnasium's toy-text ``P[s][a] = [(prob,
next_state, reward, terminated)]``; its episodes (:meth:`episode`, Gymnasium's
``reset`` / ``step`` over integer state ids) hold their own state and generator.

Coordinates: ``x`` column, ``y`` row (growing downward); orientation ``o``: 0 faces
+x, 1 faces +y, 2 faces -x, 3 faces -y; TURN-RIGHT is ``o+1 mod 4``.

Examples
--------
The first steps of the thesis' Table 7.1 trajectory in E1 training world 1:

>>> from polhom_logic.domain import GridWorld, ReachDoor, Action
>>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
>>> s = w.state_id(6, 5, 0)
>>> for a in [Action.FORWARD, Action.FORWARD, Action.TURN_RIGHT, Action.FORWARD, Action.FORWARD]:
...     s = w.successor(s, a)
...     print(w.states[s][1:4])
(7, 5, 0)
(8, 5, 0)
(8, 5, 1)
(8, 6, 1)
(8, 7, 1)
>>> episode = w.episode(seed=0)
>>> s, info = episode.reset(options={"state": (8, 7, 1)})
>>> episode.step(w.actions.index(Action.FORWARD))[1:4]
(99.75, True, False)
"""

from __future__ import annotations

import os
from collections import deque
from functools import cached_property

import numpy as np

from ...exceptions import ParameterError, TaskError
from .maps import COLOURS, Cell, GridMap, load_map
from ..mdp import TabularModel
from .tasks import DISPOSED, GOAL_REWARD, HELD, LYING, STEP_REWARD, Action, ReachDoor, ReachTile, Task, action_name

__all__ = ["GridWorld", "ORIENTATIONS", "VIEW_CELLS", "N_NEAREST"]

#: unit vector (dx, dy) of each orientation
ORIENTATIONS = ((1, 0), (0, 1), (-1, 0), (0, -1))

#: egocentric cells of the local view, as (forward, rightward) offsets
VIEW_CELLS = {
    "front": (1, 0),
    "front_left": (1, -1),
    "front_right": (1, 1),
    "left": (0, -1),
    "right": (0, 1),
    "back": (-1, 0),
    "back_left": (-1, -1),
    "back_right": (-1, 1),
}

#: how many nearest doors and objects the raw state carries
N_NEAREST = 4

_BLOCKING = (Cell.WALL, Cell.OBSTACLE, Cell.TRASH)
_UP, _DOWN = int(Cell.UP), int(Cell.DOWN)


class GridWorld(TabularModel):
    """A grid world with a task: an MDP over enumerated integer states.

    Parameters
    ----------
    grid : GridMap or str
        A map, a built-in world name or a map file path.
    task : Task, optional
        Defaults to reaching the map's marked goal door (or door 0).
    stochastic : bool, default False
        The thesis' stochastic dynamics (Section 7.2): FORWARD moves with 0.8 and turns left/right with 0.1 each;
        TURN-LEFT turns left 0.8, moves forward 0.1, turns right 0.1 (TURN-RIGHT
        mirrored). PICK, DROP, PICK-DROP and UP/DOWN always succeed.
    max_episode_steps : int, optional
        ``step`` reports ``truncated`` after this many steps.

    Attributes
    ----------
    states : list of tuple
        ``(floor, x, y, o, status)`` per state id; ``status`` holds one code per
        object (``LYING``, ``HELD``, ``DISPOSED``).
    actions : tuple of Action
        The task's primitive actions; ``step`` takes an index into this tuple.
    next_state, prob, reward, done : ndarray of shape (n_states, n_actions, 3)
        The model: outcome ``k`` of action ``a`` in ``s`` (unused outcomes have prob 0).
    start_states : ndarray of int
        Start states (uniform over free non-door cells and orientations).
    goal_mask : ndarray of bool
        Goal states (terminal and absorbing).

    Examples
    --------
    >>> from polhom_logic.domain import ReachDoor
    >>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0), stochastic=True)
    >>> w.n_states, w.action_names, w.prob[0, 0].tolist()
    (834, ['FORWARD', 'TURN-LEFT', 'TURN-RIGHT'], [0.8, 0.1, 0.1])
    """

    step_reward = STEP_REWARD
    goal_reward = GOAL_REWARD
    describe_attributes = ("x", "y", "o", "floor")

    def __init__(self, grid: GridMap | str, task: Task | None = None, *, stochastic: bool = False,
                 max_episode_steps: int | None = None):
        if not isinstance(grid, (GridMap, str, os.PathLike)):
            hint = ("; a Gymnasium environment becomes an MDP with polhom_logic.domain.TabularMDP.from_gymnasium(env)"
                    if hasattr(grid, "action_space") else "")
            raise ParameterError(f"grid: expected a GridMap, a built-in world name or a map file path, got "
                                 f"{type(grid).__name__}{hint}")
        self.grid = grid if isinstance(grid, GridMap) else load_map(grid)
        if task is None:       # the marked goal door, else door 0; a world without doors: its goal tile
            task = (ReachTile(tile=0) if self.grid.tiles and not self.grid.doors else
                    ReachDoor(goal=self.grid.goal_door if self.grid.goal_door is not None else 0))
        if not isinstance(task, Task):
            raise TaskError(f"task: expected a Task (ReachDoor, ReachTile, PickObject, DropObject, CleanRooms), got {type(task).__name__}")
        task.validate(self.grid)
        self.task = task
        self.stochastic = bool(stochastic)
        if max_episode_steps is not None and (not isinstance(max_episode_steps, int) or max_episode_steps < 1):
            raise TaskError(f"max_episode_steps: expected a positive int or None, got {max_episode_steps!r}")
        self.max_episode_steps = max_episode_steps
        self.actions = task.action_set(self.grid.n_floors)
        self._object_at = {(o.floor, o.x, o.y): o.index for o in self.grid.objects}
        self._trash_at = {(t.floor, t.x, t.y) for t in self.grid.trash}
        self._is_goal = task.goal_test(self.grid)
        self._penalty_cells = self._task2_cells()
        cells = self.grid.cells
        self._cells = cells.tolist()
        self._wall = np.pad(np.isin(cells, [int(c) for c in _BLOCKING]), ((0, 0), (1, 1), (1, 1)), constant_values=True).tolist()
        self._build()

    # ------------------------------------------------------------------ model
    def _task2_cells(self) -> dict:
        if not isinstance(self.task, ReachDoor):
            return {}
        doors = self.task.penalised_doors(self.grid)
        r = self.task.radius
        cells = {}
        for d in doors:
            for dx in range(-r, r + 1):
                for dy in range(-(r - abs(dx)), r - abs(dx) + 1):
                    cells[(d.floor, d.x + dx, d.y + dy)] = self.task.penalty
        return cells

    def _blocked(self, f: int, x: int, y: int, status: tuple) -> bool:
        # the blocking cells as nested lists with a one-cell wall margin: outside the map is wall
        if self._wall[f][y + 1][x + 1]:
            return True
        k = self._object_at.get((f, x, y))
        return k is not None and status[k] == LYING

    def _effects(self, state: tuple) -> dict:
        """Deterministic effect of each primitive kind: forward, left, right, and the task's others."""
        f, x, y, o, st = state
        dx, dy = ORIENTATIONS[o]
        fx, fy = x + dx, y + dy
        fwd = state if self._blocked(f, fx, fy, st) else (f, fx, fy, o, st)
        left = (f, x, y, (o - 1) % 4, st)
        right = (f, x, y, (o + 1) % 4, st)
        held = next((i for i, v in enumerate(st) if v == HELD), None)
        pick = drop = state
        k = self._object_at.get((f, fx, fy))
        if held is None and k is not None and st[k] == LYING:
            pick = (f, x, y, o, st[:k] + (HELD,) + st[k + 1:])
        if held is not None and (f, fx, fy) in self._trash_at:
            drop = (f, x, y, o, st[:held] + (DISPOSED,) + st[held + 1:])
        cell = self._cells[f][y][x]
        updown = (f + 1, x, y, o, st) if cell == _UP else (f - 1, x, y, o, st) if cell == _DOWN else state
        return {"fwd": fwd, "left": left, "right": right, "pick": pick, "drop": drop,
                "pick_drop": drop if drop != state else pick, "updown": updown}

    def _outcomes(self, state: tuple, action: Action, effects: dict | None = None) -> list[tuple[float, tuple]]:
        e = self._effects(state) if effects is None else effects
        if action is Action.FORWARD:
            out = [(0.8, e["fwd"]), (0.1, e["left"]), (0.1, e["right"])] if self.stochastic else [(1.0, e["fwd"])]
        elif action is Action.TURN_LEFT:
            out = [(0.8, e["left"]), (0.1, e["fwd"]), (0.1, e["right"])] if self.stochastic else [(1.0, e["left"])]
        elif action is Action.TURN_RIGHT:
            out = [(0.8, e["right"]), (0.1, e["fwd"]), (0.1, e["left"])] if self.stochastic else [(1.0, e["right"])]
        else:
            key = {Action.PICK: "pick", Action.DROP: "drop", Action.PICK_DROP: "pick_drop", Action.UP_DOWN: "updown"}[action]
            out = [(1.0, e[key])]
        merged: dict = {}
        for p, s2 in out:
            merged[s2] = merged.get(s2, 0.0) + p
        return [(p, s2) for s2, p in merged.items()]

    def _start_tuples(self) -> list[tuple]:
        g = self.grid
        status = self.task.start_status(g)
        starts = []
        for f in range(g.n_floors):
            for y in range(g.height):
                for x in range(g.width):
                    if g.cell(f, x, y) in (Cell.EMPTY, Cell.UP, Cell.DOWN) and (f, x, y) not in self._object_at:
                        for o in range(4):
                            s = (f, x, y, o, status)
                            if not self._is_goal(f, x, y, status):
                                starts.append(s)
        return starts

    def _build(self) -> None:
        starts = self._start_tuples()
        if not starts:
            raise TaskError(f"world {self.grid.name!r}: the task has no start state that is not already a goal")
        index: dict = {}
        states: list = []
        for s in starts:
            index[s] = len(states)
            states.append(s)
        n_a = len(self.actions)
        rows: list = []  # per state: list over actions of [(p, s2 tuple)]
        queue = deque(range(len(states)))
        goal = []
        while queue:
            i = queue.popleft()
            s = states[i]
            is_goal = self._is_goal(s[0], s[1], s[2], s[4])
            goal.append(is_goal)
            if is_goal:
                rows.append(None)
                continue
            acts = []
            effects = self._effects(s)
            for a in self.actions:
                outs = self._outcomes(s, a, effects)
                for _, s2 in outs:
                    if s2 not in index:
                        index[s2] = len(states)
                        states.append(s2)
                        queue.append(index[s2])
                acts.append(outs)
            rows.append(acts)
        # BFS appends in id order, so rows[i] belongs to state i; unused outcomes stay in place with prob 0
        n = len(states)
        nxt = np.broadcast_to(np.arange(n, dtype=np.int64)[:, None, None], (n, n_a, 3)).copy()
        prob = np.zeros((n, n_a, 3))
        rew = np.zeros((n, n_a, 3))
        done = np.zeros((n, n_a, 3), dtype=bool)
        goal_mask = np.array(goal, dtype=bool)
        prob[goal_mask, :, 0] = 1.0          # a goal is absorbing (its unused outcomes point at state 0)
        nxt[goal_mask, :, 1:] = 0
        done[goal_mask, :, 0] = True
        I, A, K, J, P = [], [], [], [], []
        for i, acts in enumerate(rows):
            if acts is None:
                continue
            for a, outs in enumerate(acts):
                for k, (p, s2) in enumerate(outs):
                    I.append(i); A.append(a); K.append(k); J.append(index[s2]); P.append(p)
        J = np.asarray(J, dtype=np.int64)
        nxt[I, A, K] = J
        prob[I, A, K] = P
        # what arriving in a state earns: the step, the goal's reward, the Task 2 penalty of its cell
        penalty = np.array([self._penalty_cells.get((s[0], s[1], s[2]), 0.0) for s in states]) if self._penalty_cells else 0.0
        arrive = (STEP_REWARD + np.where(goal_mask, GOAL_REWARD, 0.0)) + penalty
        rew[I, A, K] = arrive[J]
        done[I, A, K] = goal_mask[J]
        self.states = states
        self._index = index
        self.next_state, self.prob, self.reward, self.done = nxt, prob, rew, done
        self.goal_mask = goal_mask
        self.start_states = np.arange(len(starts), dtype=np.int64)

    # ------------------------------------------------------------------ queries
    @property
    def action_names(self) -> list[str]:
        return [action_name(a) for a in self.actions]

    def state_id(self, x: int, y: int, o: int, floor: int = 0, status: tuple | None = None) -> int:
        """The id of the state with the agent at ``(x, y, o)`` on ``floor``.

        ``status`` defaults to the task's start status of the objects.
        """
        st = self.task.start_status(self.grid) if status is None else tuple(status)
        key = (floor, x, y, o, st)
        if key not in self._index:
            raise TaskError(f"state (x={x}, y={y}, o={o}, floor={floor}, status={st}) is not a reachable state of world {self.grid.name!r}")
        return self._index[key]

    def successor(self, s: int, action: Action) -> int:
        """The most likely successor of ``s`` under primitive ``action`` (the only one when deterministic)."""
        return super().successor(s, self.actions.index(Action(action)))

    @cached_property
    def attributes(self) -> dict[str, np.ndarray]:
        """Raw attributes of every state, as arrays of length ``n_states``.

        Agent: ``x, y, o, floor``, its facing unit vector ``fx, fy``, ``holding``;
        local view: ``blocked_front``, ``blocked_front_left``, ... (:data:`VIEW_CELLS`);
        the :data:`N_NEAREST` nearest doors (Manhattan distance on the agent's floor
        first, ties by ``(y, x)``): ``door{i}_x, _y, _floor, _index, _present``
        (absent ones padded with -1 and flagged 0); the nearest objects that are not
        disposed: ``obj{i}_x, _y, _floor, _colour, _held, _index, _present``; the nearest
        trash can: ``trash_x, _y, _floor, _present``; the rooms of the agent's cell
        (:meth:`~polhom_logic.domain.GridMap.rooms_at`): ``room_a, room_b``, the lowest and highest
        room id (equal inside a room, the two rooms a doorway joins, ``-1`` when none).

        The agent's own attributes and its view are computed for every state at once; the
        doors, trash and rooms once per cell, the objects once per cell and object status.
        """
        g = self.grid
        n = self.n_states
        fl, x, y, o = (np.fromiter((s[k] for s in self.states), np.int64, n) for k in range(4))
        status = np.array([s[4] for s in self.states], dtype=np.int64).reshape(n, len(g.objects))
        dx, dy = np.asarray(ORIENTATIONS, dtype=np.int64)[o].T
        rx, ry = -dy, dx  # facing turned clockwise (y grows downward)
        cols: dict[str, np.ndarray] = {"x": x, "y": y, "o": o, "floor": fl, "fx": dx, "fy": dy,
                                       "holding": (status == HELD).any(axis=1).astype(np.int64)}
        # per cell (floor, x, y): its rooms, nearest doors and nearest trash can
        cell, where = np.unique((fl * g.height + y) * g.width + x, return_inverse=True)
        cf, cy, cx = cell // (g.height * g.width), cell // g.width % g.height, cell % g.width
        rooms = np.empty((len(cell), 2), dtype=np.int64)
        doors = np.full((len(cell), N_NEAREST, 5), -1, dtype=np.int64)
        doors[:, :, 4] = 0
        trash = np.empty((len(cell), 4), dtype=np.int64)
        for c, (f_, x_, y_) in enumerate(zip(cf.tolist(), cx.tolist(), cy.tolist())):
            at = g.rooms_at(x_, y_, f_) or (-1,)
            rooms[c] = (at[0], at[-1])
            near = sorted(g.doors, key=lambda d: (d.floor != f_, abs(d.x - x_) + abs(d.y - y_), d.floor, d.y, d.x))
            for i, d in enumerate(near[:N_NEAREST]):
                doors[c, i] = (d.x, d.y, d.floor, d.index, 1)
            near_t = sorted(g.trash, key=lambda t: (t.floor != f_, abs(t.x - x_) + abs(t.y - y_), t.floor, t.y, t.x))
            trash[c] = (near_t[0].x, near_t[0].y, near_t[0].floor, 1) if near_t else (-1, -1, -1, 0)
        cols["room_a"], cols["room_b"] = rooms[where, 0], rooms[where, 1]
        wall = np.pad(np.isin(g.cells, [int(c) for c in _BLOCKING]), ((0, 0), (1, 1), (1, 1)), constant_values=True)
        for v, (a, b) in VIEW_CELLS.items():
            vx, vy = x + a * dx + b * rx, y + a * dy + b * ry
            lying = np.zeros(n, dtype=bool)
            for ob in g.objects:          # a lying object blocks its cell (the last object listed on a cell decides)
                on = (fl == ob.floor) & (vx == ob.x) & (vy == ob.y)
                lying = np.where(on, status[:, ob.index] == LYING, lying)
            cols[f"blocked_{v}"] = (wall[fl, vy + 1, vx + 1] | lying).astype(np.int64)
        for i in range(N_NEAREST):
            for j, k in enumerate(("x", "y", "floor", "index", "present")):
                cols[f"door{i}_{k}"] = doors[where, i, j]
        objs = np.tile(np.array([-1, -1, -1, -1, 0, -1, 0], dtype=np.int64), (n, N_NEAREST, 1))
        if g.objects:
            seen: dict = {}
            for s, (f_, x_, y_, _, st) in enumerate(self.states):
                key = (f_, x_, y_, st)
                vals = seen.get(key)
                if vals is None:
                    vals = seen[key] = self._nearest_objects(f_, x_, y_, st)
                if vals:
                    objs[s, :len(vals)] = vals
        for i in range(N_NEAREST):
            for j, k in enumerate(("x", "y", "floor", "colour", "held", "index", "present")):
                cols[f"obj{i}_{k}"] = objs[:, i, j]
        for j, k in enumerate(("x", "y", "floor", "present")):
            cols[f"trash_{k}"] = trash[where, j]
        return {k: np.ascontiguousarray(v, dtype=np.int64) for k, v in cols.items()}

    def _nearest_objects(self, f: int, x: int, y: int, st: tuple) -> list[tuple]:
        """The attribute values of the :data:`N_NEAREST` nearest objects not disposed, seen from ``(f, x, y)``."""
        objs = []
        for ob in self.grid.objects:
            if st[ob.index] == DISPOSED:
                continue
            pos = (f, x, y) if st[ob.index] == HELD else (ob.floor, ob.x, ob.y)
            objs.append((pos[0] != f, abs(pos[1] - x) + abs(pos[2] - y), pos[0], pos[2], pos[1], ob, st[ob.index] == HELD))
        objs.sort(key=lambda t: t[:5] + (t[5].index,))
        return [(ox, oy, of, COLOURS.index(ob.colour), int(held), ob.index, 1) for _, _, of, oy, ox, ob, held in objs[:N_NEAREST]]

    # ------------------------------------------------------------------ episodes (TabularModel.episode)
    def _start_from(self, start) -> int:
        if isinstance(start, (int, np.integer)):
            if not 0 <= start < self.n_states:
                raise TaskError(f"options['state']: expected a state id 0..{self.n_states - 1}, got {start}")
            return int(start)
        x, y, o, *rest = start
        return self.state_id(x, y, o, rest[0] if rest else 0)

    def _info(self, s: int) -> dict:
        return {"state": self.states[s]}

    def describe(self, s: int) -> str:
        """State ``s`` for a person: ``x .., y .., o .., floor ..``."""
        f, x, y, o, _ = self.states[s]
        return f"x {x}, y {y}, o {o}, floor {f}"

    @property
    def name(self) -> str:
        return self.grid.name

    def goal_bindings(self, kind: str = "door") -> list[dict]:
        """Every goal binding of ``kind`` on this world's map (:func:`~polhom_logic.domain.grid.bindings.grid_bindings`)."""
        from .bindings import grid_bindings
        return grid_bindings(self.grid, kind)

    def policy_record(self) -> dict:
        """What a policy graph records of this world: its name, map text and source, dynamics and task."""
        return {"world": self.grid.name, "map_text": self.grid.text, "map_source": self.grid.source,
                "stochastic": self.stochastic, "task": self.task.to_dict(), "policy_id": self.policy_id}

    @property
    def policy_id(self) -> str:
        """The name a policy of this world and task goes by (``polhom learn`` names its file so)."""
        return f"{self.grid.name}_{self.task.label}{'_stochastic' if self.stochastic else ''}"

    @property
    def goal(self) -> dict:
        """The goal binding ``G`` of the task (:func:`polhom_logic.domain.grid.bindings.goal_binding`)."""
        from .bindings import goal_binding
        return goal_binding(self)

    def render_state(self, s: int) -> str:
        """The map as text with the agent drawn as an arrow (``> v < ^``)."""
        f, x, y, o, st = self.states[s]
        rows = self.grid.render().splitlines()
        if self.grid.n_floors > 1:
            rows = rows[f * (self.grid.height + 1) + 1:(f + 1) * (self.grid.height + 1)]
        row = list(rows[y])
        row[x] = ">v<^"[o]
        rows[y] = "".join(row)
        return "\n".join(rows)

    def __repr__(self) -> str:
        kind = "stochastic" if self.stochastic else "deterministic"
        return f"GridWorld({self.grid.name!r}, {self.task!r}, {kind}, {self.n_states} states)"
