"""MiniGrid grids convert to this library's worlds (the minigrid extra)."""

from __future__ import annotations

import pytest

pytest.importorskip("minigrid", exc_type=ImportError)     # minigrid imports gymnasium

import gymnasium as gym  # noqa: E402
from minigrid.core.grid import Grid  # noqa: E402
from minigrid.core.world_object import Ball, Box, Door, Goal, Key, Lava, Wall  # noqa: E402

from polhom_logic.cli import main  # noqa: E402
from polhom_logic.domain import GridWorld, ReachDoor, ReachTile, Tile, load_map, parse_map  # noqa: E402
from polhom_logic.exceptions import ParameterError  # noqa: E402
from polhom_logic.envs.minigrid import grid_to_map_text, minigrid_world  # noqa: E402


def _handmade():
    g = Grid(9, 7)
    g.wall_rect(0, 0, 9, 7)
    g.vert_wall(4, 0)
    g.set(4, 2, Door("yellow", is_locked=True))
    g.set(4, 4, Door("blue", is_open=True))
    g.set(1, 1, Key("red"))
    g.set(2, 5, Ball("green"))
    g.set(6, 1, Box("grey"))
    g.set(7, 5, Goal())
    g.set(6, 3, Lava())
    return g


def test_every_cell_type_converts():
    m = parse_map(grid_to_map_text(_handmade(), agent=(1, 3), name="hand"), name="hand")
    assert [(d.x, d.y) for d in m.doors] == [(4, 2), (4, 4)]          # locked and open doors are doorways
    assert sorted((o.x, o.y, o.colour) for o in m.objects) == [(1, 1, "red"), (2, 5, "green"), (6, 1, "grey")]
    from polhom_logic.domain.grid.maps import Cell
    assert m.cells[0, 3, 6] == Cell.OBSTACLE                         # lava
    assert m.cells[0, 5, 7] == Cell.EMPTY and m.tiles == (Tile(0, 0, 7, 5),)   # the Goal tile: a goal tile
    w = GridWorld(m, ReachTile(tile=0))
    assert {w.states[s][1:3] for s in w.goal_mask.nonzero()[0]} == {(7, 5)}
    w = GridWorld(m, ReachDoor(goal=0))
    s = w.state_id(1, 3, 0)
    assert w.states[s][1:4] == (1, 3, 0)                             # MiniGrid's x, y, direction are the state's


def test_unreachable_floor_becomes_wall_and_unknown_objects_are_refused():
    g = Grid(7, 5)
    g.wall_rect(0, 0, 7, 5)
    g.vert_wall(3, 0)                 # the right room is sealed off
    text = grid_to_map_text(g, agent=(1, 1))
    assert text.splitlines()[-4:] == ["#..####", "#..####", "#..####", "#######"]
    with pytest.raises(ParameterError, match=r"agent: expected a cell of the 7x5 grid, got \(9, 9\)"):
        grid_to_map_text(g, agent=(9, 9))

    class Strange(Wall):
        def __init__(self):
            super().__init__()
            self.type = "portal"
    g.set(1, 2, Strange())
    with pytest.raises(ParameterError, match=r"grid: a 'portal' at \(1, 2\) has no counterpart here"):
        grid_to_map_text(g, agent=(1, 1))


@pytest.mark.parametrize("env_id", ["MiniGrid-MultiRoom-N2-S4-v0", "MiniGrid-MultiRoom-N4-S5-v0", "MiniGrid-FourRooms-v0",
                                    "MiniGrid-DoorKey-8x8-v0", "MiniGrid-LockedRoom-v0"])
def test_the_five_families_convert_with_their_doors(env_id):
    import warnings
    for seed in range(3):
        env = gym.make(env_id)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            env.reset(seed=seed)
        u = env.unwrapped
        m = minigrid_world(env)
        real = sum(1 for i in range(u.width) for j in range(u.height)
                   if (o := u.grid.get(i, j)) is not None and o.type == "door")
        assert len(m.doors) == (4 if "FourRooms" in env_id else real)
        x, y = (int(v) for v in u.agent_pos)
        GridWorld(m).state_id(x, y, int(u.agent_dir))                 # the agent's state exists here


def test_import_minigrid_command(tmp_path, capsys):
    out = tmp_path / "doorkey.map"
    assert main(["import-minigrid", "MiniGrid-DoorKey-8x8-v0", "--seed", "2", "--out", str(out)]) == 0
    assert capsys.readouterr().out.startswith(f"{out}: 8x8, 1 door, 1 object")
    assert load_map(str(out)).name == "MiniGrid-DoorKey-8x8-v0_seed2"
    assert main(["import-minigrid", "MiniGrid-Nowhere-v0", "--out", str(out)]) == 2
    assert "is not a registered Gymnasium env" in capsys.readouterr().err


def test_skill_options_in_a_live_minigrid_env_toggle_closed_doors():
    import warnings

    import numpy as np

    from polhom_logic.datasets import load_reach_door_skill
    from polhom_logic.envs.skill_wrapper import SkillOptions

    env = SkillOptions(gym.make("MiniGrid-MultiRoom-N2-S4-v0"), load_reach_door_skill(), n_options=2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        env.reset(seed=0)
    u = env.env.unwrapped
    world = env.option_world(0)
    door = world.grid.doors[0]
    live = u.grid.get(door.x, door.y)
    assert live.type == "door" and not live.is_open
    # a state next to the door, facing it, where the option is available: it opens the door and walks in
    for s in range(world.n_states):
        f, x, y, o, _ = world.states[s]
        dx, dy = ((1, 0), (0, 1), (-1, 0), (0, -1))[o]
        if (x + dx, y + dy) == (door.x, door.y):
            u.agent_pos, u.agent_dir = np.array([x, y]), o
            if env.decide(0) == "FORWARD":
                break
    obs, reward, terminated, truncated, info = env.step(7)          # reach_door[0]
    assert live.is_open and tuple(int(v) for v in u.agent_pos) == (door.x, door.y)
    assert info["option"] == "reach_door[0]" and info["primitive_steps"] == 2          # toggle, forward
    obs, reward, terminated, truncated, info = env.step(8)          # no second door in this layout
    assert info["available"] is False and info["primitive_steps"] == 0 and reward == 0.0


def _multiroom(seed=0):
    import warnings

    from polhom_logic.datasets import load_reach_door_skill
    from polhom_logic.envs.skill_wrapper import SkillOptions
    base = gym.make("MiniGrid-MultiRoom-N2-S4-v0")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        base.reset(seed=seed)
    env = SkillOptions(base, load_reach_door_skill())
    env.reset(seed=seed)
    return env


def test_a_wrapper_step_equals_the_hand_stepped_episode():
    """Run each available option from every state of a layout; replay its decisions by hand on a second env."""
    import numpy as np
    env, hand = _multiroom(), _multiroom()
    u, h = env.env.unwrapped, hand.env.unwrapped
    codes = {"FORWARD": 2, "TURN-LEFT": 0, "TURN-RIGHT": 1}
    checked = 0
    for s in env.available_states(0):
        f, x, y, o, _ = env.option_world(0).states[s]
        for e in (env, hand):
            e.reset(seed=0)
            e.env.unwrapped.agent_pos, e.env.unwrapped.agent_dir = np.array([x, y]), o
        _, reward, terminated, _, info = env.step(u.action_space.n)
        total, disc, steps, seen = 0.0, 0.0, 0, set()
        while steps < 100:
            st = (int(h.agent_pos[0]), int(h.agent_pos[1]), int(h.agent_dir))
            a = hand.decide(0)                                      # None: no rule holds, or not a state of its world
            if st in seen or a is None:
                break
            seen.add(st)
            moves = [codes[a]]
            front = h.grid.get(*h.front_pos)
            if a == "FORWARD" and front is not None and front.type == "door" and not front.is_open:
                moves = [5, 2]                                      # toggle, then forward
            for m in moves:
                _, r, term, trunc, _ = hand.env.step(m)
                total, disc, steps = total + r, disc + 0.99 ** steps * r, steps + 1
                if term or trunc:
                    break
            if term or trunc:
                break
        assert (info["primitive_steps"], tuple(u.agent_pos), u.agent_dir) == (steps, tuple(h.agent_pos), h.agent_dir)
        assert reward == pytest.approx(total) and info["discounted_reward"] == pytest.approx(disc)
        checked += 1
    assert checked > 10


def test_learning_minigrid_s_own_task_through_the_wrapper():
    from polhom_logic.envs.skill_wrapper import learn_with_options
    env = _multiroom()
    u = env.env.unwrapped
    key = env.state_key()
    assert key[:3] == (int(u.agent_pos[0]), int(u.agent_pos[1]), int(u.agent_dir)) and key[3] == (False,)
    r = learn_with_options(env, steps=10_000, seed=0, optimal=1 - 0.9 * 7 / u.max_steps, actions=[0, 1, 2, 5],
                           layout_seed=0, eval_every=500, exploring_starts=True, alpha=0.5, gamma=0.9)
    assert r.curve.returns[-1] == pytest.approx(1 - 0.9 * 7 / u.max_steps)      # the 7-step episode to the Goal
    assert r.option_calls > 0 and "gen_obs" not in vars(u)                     # the env renders again afterwards


@pytest.mark.parametrize("env_id, seed", [("MiniGrid-MultiRoom-N2-S4-v0", 0), ("MiniGrid-DoorKey-8x8-v0", 2)])
def test_live_states_read_as_the_converted_world_s(env_id, seed):
    """Every state of the converted world, read off the live grid instead: position, facing, the local view
    (walls, objects and lava block; doors and the Goal tile do not) and the nearest doors."""
    import warnings

    from polhom_logic.domain import VIEW_CELLS
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        env.reset(seed=seed)
    u = env.unwrapped
    w = GridWorld(minigrid_world(env))
    attrs = w.attributes
    doors = [(i, j) for j in range(u.height) for i in range(u.width)
             if (o := u.grid.get(i, j)) is not None and o.type == "door"]

    def blocked(x, y):
        if not (0 <= x < u.width and 0 <= y < u.height):
            return 1
        o = u.grid.get(x, y)
        return int(o is not None and o.type in ("wall", "lava", "key", "ball", "box"))

    for s, (f, x, y, o, st) in enumerate(w.states):
        dx, dy = ((1, 0), (0, 1), (-1, 0), (0, -1))[o]
        assert (attrs["fx"][s], attrs["fy"][s]) == (dx, dy)
        for v, (a, b) in VIEW_CELLS.items():
            assert attrs[f"blocked_{v}"][s] == blocked(x + a * dx - b * dy, y + a * dy + b * dx), (s, v)
        near = sorted(doors, key=lambda d: (abs(d[0] - x) + abs(d[1] - y), d[1], d[0]))
        assert (attrs["door0_x"][s], attrs["door0_y"][s]) == near[0]


def test_an_option_decides_in_the_live_env_wherever_its_world_does():
    """Option k acts in the layout with its own door as the goal: it turns inside door 0's cell too.

    The wrapper once kept one converted world whose task's goal was door 0, where the agent
    cannot turn inside door 0's cell; another door's option starting or turning there stopped
    after one step in the live env while it walked on in the converted world.
    """
    import warnings

    import numpy as np

    from polhom_logic.datasets import load_reach_door_skill
    from polhom_logic.envs.skill_wrapper import SkillOptions
    env = SkillOptions(gym.make("MiniGrid-MultiRoom-N4-S5-v0"), load_reach_door_skill(), n_options=4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        env.reset(seed=0)
    u = env.env.unwrapped
    d0 = env.option_world(0).grid.doors[0]
    inside = 0
    for k in range(len(env.option_names)):
        w = env.option_world(k)
        assert w.task.goal == env.option_goal(k)["index"]
        for s in env.available_states(k):
            f, x, y, o, _ = w.states[s]
            u.agent_pos, u.agent_dir = np.array([x, y]), o
            assert env.decide(k) is not None, (k, (x, y, o))
            inside += k > 0 and (x, y) == (d0.x, d0.y) and o in (1, 3)     # turned across door 0's axis
    assert inside >= 1
