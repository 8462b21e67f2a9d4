"""MiniGrid grids convert to this library's worlds (the minigrid extra)."""

from __future__ import annotations

import pytest

pytest.importorskip("minigrid", exc_type=ImportError)     # minigrid imports gymnasium

import gymnasium as gym  # noqa: E402
from minigrid.core.grid import Grid  # noqa: E402
from minigrid.core.world_object import Ball, Box, Door, Goal, Key, Lava, Wall  # noqa: E402

from polhom_logic.cli import main  # noqa: E402
from polhom_logic.domain import GridWorld, ReachDoor, load_map, parse_map  # noqa: E402
from polhom_logic.exceptions import ParameterError  # noqa: E402
from polhom_logic.minigrid import grid_to_map_text, minigrid_world  # noqa: E402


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
    from polhom_logic.domain.maps import Cell
    assert m.cells[0, 3, 6] == Cell.OBSTACLE                         # lava
    assert m.cells[0, 5, 7] == Cell.EMPTY                            # the Goal tile: floor, recorded in a comment
    assert "; goal tile: 7, 5" in grid_to_map_text(_handmade(), agent=(1, 3))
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
    assert capsys.readouterr().out.startswith(f"{out}: 8x8, 1 doors, 1 objects")
    assert load_map(str(out)).name == "MiniGrid-DoorKey-8x8-v0_seed2"
    assert main(["import-minigrid", "MiniGrid-Nowhere-v0", "--out", str(out)]) == 2
    assert "is not a registered Gymnasium env" in capsys.readouterr().err


def test_skill_options_in_a_live_minigrid_env_toggle_closed_doors():
    import warnings

    import numpy as np

    from polhom_logic.datasets import load_reach_door_skill
    from polhom_logic.skill_wrapper import SkillOptions

    env = SkillOptions(gym.make("MiniGrid-MultiRoom-N2-S4-v0"), load_reach_door_skill(), n_options=2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        env.reset(seed=0)
    u = env.env.unwrapped
    door = env._world.grid.doors[0]
    live = u.grid.get(door.x, door.y)
    assert live.type == "door" and not live.is_open
    # a state next to the door, facing it, where the option is available: it opens the door and walks in
    for s in range(env._world.n_states):
        f, x, y, o, _ = env._world.states[s]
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
