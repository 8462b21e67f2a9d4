"""The grid-world dynamics and model (thesis Section 7.1), with hand-checked golden values."""

import re

import numpy as np
import pytest

from polhom_logic.domain import (DISPOSED, HELD, LYING, Action, CleanRooms, DropObject, GridWorld, PickObject,
                                 ReachDoor, ReachTile, Task, parse_map)
from polhom_logic.exceptions import ParameterError, TaskError
from polhom_logic.learning import value_iteration
from polhom_logic.policy import policy_graph

F, L, R = Action.FORWARD, Action.TURN_LEFT, Action.TURN_RIGHT

# Thesis Table 7.1: one trajectory in each training world, ending at the goal door
TABLE_7_1 = {
    "world1": [(6, 5, 0), (7, 5, 0), (8, 5, 0), (8, 5, 1), (8, 6, 1), (8, 7, 1)],
    "world2": [(14, 11, 2), (13, 11, 2), (12, 11, 2), (12, 11, 3), (12, 10, 3), (12, 9, 3)],
}


def _view(world, s):
    a = world.raw_state(s)
    return tuple(a[k] for k in a if k.startswith("blocked_"))


@pytest.mark.parametrize("key, world_fixture, goal", [("world1", "two_rooms", (8, 8)), ("world2", "four_rooms_door2", (12, 8))])
def test_table_7_1_trajectories_follow_the_orientation_encoding_and_are_optimal(request, key, world_fixture, goal):
    w = request.getfixturevalue(world_fixture)
    _, q = value_iteration(w)
    g = policy_graph(w, q)
    traj = TABLE_7_1[key]
    actions = [F, F, R, F, F, F]
    s = w.state_id(*traj[0])
    for i, a in enumerate(actions):
        assert w.states[s][1:4] == traj[i]
        chosen = {d["action"] for _, _, d in g.out_edges(s, data=True)}
        assert a.name.replace("_", "-") in chosen  # the thesis' step is one of the optimal actions
        s = w.successor(s, a)
    assert w.states[s][1:3] == goal and w.goal_mask[s]


def test_table_7_1_pairs_share_the_local_view(two_rooms, four_rooms_door2):
    for a, b in zip(TABLE_7_1["world1"], TABLE_7_1["world2"]):
        assert _view(two_rooms, two_rooms.state_id(*a)) == _view(four_rooms_door2, four_rooms_door2.state_id(*b))


def test_local_view_by_hand(two_rooms):
    a = two_rooms.raw_state(two_rooms.state_id(1, 1, 2))  # top-left corner, facing -x
    assert (a["blocked_front"], a["blocked_front_left"], a["blocked_front_right"], a["blocked_left"], a["blocked_right"],
            a["blocked_back"], a["blocked_back_left"], a["blocked_back_right"]) == (1, 1, 1, 0, 1, 0, 0, 1)
    assert (a["fx"], a["fy"]) == (-1, 0)


def test_nearest_doors_ties_broken_by_row_then_column():
    w = GridWorld("e1_four_rooms", ReachDoor(goal=0))
    a = w.raw_state(w.state_id(5, 6, 0))  # distance 4 to both (8,5) and (3,8)
    assert [(a[f"door{i}_x"], a[f"door{i}_y"]) for i in range(4)] == [(8, 5), (3, 8), (12, 8), (8, 14)]
    b = GridWorld("e1_two_rooms").raw_state(0)
    assert (b["door0_present"], b["door1_present"], b["door1_x"]) == (1, 0, -1)


def test_turns_and_blocked_moves(two_rooms):
    s = two_rooms.state_id(1, 1, 2)
    assert two_rooms.successor(s, F) == s                      # wall ahead: stays, step still costs
    a = two_rooms.actions.index(F)
    assert two_rooms.reward[s, a, 0] == -0.25
    assert two_rooms.states[two_rooms.successor(s, R)][1:4] == (1, 1, 3)
    assert two_rooms.states[two_rooms.successor(s, L)][1:4] == (1, 1, 1)
    obst = two_rooms.state_id(12, 3, 0)                        # obstacle at (13, 3)
    assert two_rooms.successor(obst, F) == obst


def _outcome_map(w, s, action):
    a = w.actions.index(action)
    return {w.states[int(n)][1:4]: round(float(p), 10) for n, p in zip(w.next_state[s, a], w.prob[s, a]) if p > 0}


def test_stochastic_model_has_the_spec_numbers():
    w = GridWorld("e1_two_rooms", stochastic=True)
    s = w.state_id(5, 5, 0)
    assert _outcome_map(w, s, F) == {(6, 5, 0): 0.8, (5, 5, 3): 0.1, (5, 5, 1): 0.1}
    assert _outcome_map(w, s, L) == {(5, 5, 3): 0.8, (6, 5, 0): 0.1, (5, 5, 1): 0.1}
    assert _outcome_map(w, s, R) == {(5, 5, 1): 0.8, (6, 5, 0): 0.1, (5, 5, 3): 0.1}
    corner = w.state_id(1, 1, 2)
    assert _outcome_map(w, corner, F) == {(1, 1, 2): 0.8, (1, 1, 1): 0.1, (1, 1, 3): 0.1}
    np.testing.assert_allclose(w.prob.sum(axis=2), 1.0)


def test_stochastic_sampled_frequencies_match_the_model():
    w = GridWorld("e1_two_rooms", stochastic=True)
    s0 = w.state_id(5, 5, 0)
    counts = {}
    ep = w.episode(seed=123)
    n = 20_000
    for _ in range(n):
        ep.reset(options={"state": s0})
        s2, *_ = ep.step(w.actions.index(F))
        counts[w.states[s2][1:4]] = counts.get(w.states[s2][1:4], 0) + 1
    freq = {k: v / n for k, v in counts.items()}
    assert freq.keys() == {(6, 5, 0), (5, 5, 3), (5, 5, 1)}
    assert abs(freq[(6, 5, 0)] - 0.8) < 0.012 and abs(freq[(5, 5, 3)] - 0.1) < 0.008 and abs(freq[(5, 5, 1)] - 0.1) < 0.008


def test_goal_reward_and_termination(two_rooms):
    ep = two_rooms.episode(seed=0)
    s, _ = ep.reset(options={"state": (8, 7, 1)})
    s2, r, term, trunc, info = ep.step(two_rooms.actions.index(F))
    assert (r, term, trunc) == (99.75, True, False) and info["state"][1:3] == (8, 8)
    assert two_rooms.goal_mask[s2] and two_rooms.P[s2][0] == [(1.0, s2, 0.0, True)]


def test_task2_penalty_near_the_goal_rooms_other_doors():
    t2 = GridWorld("e4_types_open", ReachDoor(goal=0, avoid_other_doors=True))
    t1 = GridWorld("e4_types_open", ReachDoor(goal=0))
    assert [(d.x, d.y) for d in t2.task.penalised_doors(t2.grid)] == [(8, 8)]
    a = t2.actions.index(F)
    near = t2.state_id(7, 4, 1)      # forward to (7, 5): distance 4 from door (8, 8)
    far = t2.state_id(3, 7, 0)       # forward to (4, 7): distance 5
    assert t2.reward[near, a, 0] == -5.25 and t1.reward[near, a, 0] == -0.25
    assert t2.reward[far, a, 0] == -0.25


def test_stairways_join_floors():
    w = GridWorld("e6_two_floors", CleanRooms())
    assert Action.UP_DOWN in w.actions
    s = w.state_id(2, 13, 1, floor=0)
    up = w.successor(s, Action.UP_DOWN)
    assert w.states[up][:4] == (1, 2, 13, 1)
    assert w.successor(up, Action.UP_DOWN) == s
    plain = w.state_id(3, 13, 1, floor=0)
    assert w.successor(plain, Action.UP_DOWN) == plain


def test_pick_and_drop():
    pick = GridWorld("e6_objects_two_rooms", PickObject(obj=0))       # object 0 at (8, 3)
    s = pick.state_id(7, 3, 0)
    assert pick.successor(s, F) == s                                    # a lying object blocks
    got = pick.successor(s, Action.PICK)
    assert pick.states[got][4] == (HELD, LYING) and pick.goal_mask[got]
    drop = GridWorld("e6_objects_two_rooms", DropObject(obj=0))       # green trash can at (2, 13)
    s = drop.state_id(3, 13, 2)
    assert drop.states[s][4] == (HELD, LYING)
    done = drop.successor(s, Action.DROP)
    assert drop.states[done][4] == (DISPOSED, LYING) and drop.goal_mask[done]
    away = drop.state_id(5, 13, 2)
    assert drop.successor(away, Action.DROP) == away                   # no trash can in front: nothing happens
    a = drop.actions.index(Action.DROP)
    assert drop.reward[s, a, 0] == 99.75


def test_clean_rooms_needs_every_target_object():
    w = GridWorld("e3_clean_rooms", CleanRooms(colours=("blue", "red")))
    assert w.actions == (F, L, R, Action.PICK_DROP)
    assert not w.goal_mask[w.start_states].any()
    goal_status = {w.states[s][4] for s in np.flatnonzero(w.goal_mask)}
    assert goal_status == {(DISPOSED, DISPOSED)}
    # PICK-DROP picks when facing an object, drops when facing the trash can
    blue = next(o for o in w.grid.objects if o.colour == "blue")
    s = w.state_id(blue.x - 1, blue.y, 0)
    held = w.successor(s, Action.PICK_DROP)
    assert w.states[held][4][blue.index] == HELD


def test_gymnasium_api_and_model(two_rooms):
    ep = two_rooms.episode()
    obs, info = ep.reset(seed=5)
    assert isinstance(obs, int) and obs in set(two_rooms.start_states.tolist()) and "state" in info
    out = ep.step(0)
    assert len(out) == 5
    s = two_rooms.state_id(5, 5, 0)
    assert two_rooms.P[s][0] == [(1.0, two_rooms.state_id(6, 5, 0), -0.25, False)]


def test_same_seed_same_rollout():
    def rollout(seed):
        w = GridWorld("e1_four_rooms", stochastic=True)
        ep = w.episode(seed=seed)
        obs, _ = ep.reset()
        seq = [obs]
        for t in range(200):
            obs, *_ = ep.step(t % 3)
            seq.append(obs)
        return seq
    assert rollout(7) == rollout(7) and rollout(7) != rollout(8)


def test_truncation():
    w = GridWorld("e1_two_rooms", max_episode_steps=2)
    ep = w.episode()
    ep.reset(options={"state": (1, 1, 2)})
    assert ep.step(0)[3] is False and ep.step(0)[3] is True


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: GridWorld("e1_two_rooms", ReachDoor(goal=3)), "goal: expected a door index 0..0 of world 'e1_two_rooms', got 3"),
        (lambda: GridWorld("e1_two_rooms", PickObject(obj=0)), "obj: expected an object index 0..-1 of world 'e1_two_rooms', got 0"),
        (lambda: GridWorld("e1_two_rooms", CleanRooms()), "world 'e1_two_rooms' has no object to clean (colours=None)"),
        (lambda: GridWorld("e3_clean_rooms", CleanRooms(colours=("mauve",))), "colours: unknown colour 'mauve' (known: red, green, blue, yellow, purple, grey, white, orange, black)"),
        (lambda: GridWorld("e1_two_rooms", "door"), "task: expected a Task (ReachDoor, ReachTile, PickObject, DropObject, CleanRooms), got str"),
        (lambda: GridWorld("e1_two_rooms").state_id(0, 0, 0), "state (x=0, y=0, o=0, floor=0, status=()) is not a reachable state of world 'e1_two_rooms'"),
        (lambda: GridWorld("e1_two_rooms", max_episode_steps=0), "max_episode_steps: expected a positive int or None, got 0"),
    ],
)
def test_task_errors_are_pinned(make, message):
    with pytest.raises(TaskError) as info:
        make()
    assert str(info.value) == message


def test_step_before_reset_is_a_clear_error():
    with pytest.raises(ParameterError, match=r"^step\(\) called before reset\(\)$"):
        GridWorld("e1_two_rooms").episode().step(0)


def test_gridworld_no_longer_starts_with_an_unseeded_generator():
    # issue 31: GridWorld held an unseeded generator, so reset() without a seed gave a different episode each run
    w = GridWorld("e1_two_rooms")
    with pytest.raises(ParameterError, match=r"^reset: this episode has no random generator yet; pass seed="):
        w.episode().reset()
    ep = w.episode()
    a = [ep.reset(seed=3)[0]] + [ep.reset()[0] for _ in range(5)]
    b = [ep.reset(seed=3)[0]] + [ep.reset()[0] for _ in range(5)]
    assert a == b


def test_gridworld_holds_the_model_and_an_episode_holds_the_episode():
    # issue 31: GridWorld held both the model and one episode, so two users of one world moved each other's agent
    w = GridWorld("e1_four_rooms", stochastic=True)
    def run(ep, n):
        out = [ep.reset()[0]]
        out += [ep.step(t % 3)[0] for t in range(n)]
        return out
    alone = run(w.episode(seed=4), 50)
    a, b = w.episode(seed=4), w.episode(seed=4)
    first = run(a, 25)
    run(b, 10)                                    # another episode of the same world, interleaved
    assert first + [a.step(t % 3)[0] for t in range(25, 50)] == alone
    assert "_state" not in vars(w) and "_rng" not in vars(w)
    with pytest.warns(DeprecationWarning, match=r"use model\.episode\(seed=\.\.\.\)"):
        assert w.reset(seed=4)[0] == alone[0]     # the old spelling still works, for now
    with pytest.raises(ParameterError, match=r"^seed, rng: give one of them, not both$"):
        w.episode(seed=1, rng=np.random.default_rng(1))


def test_bad_action_is_a_clear_error(two_rooms):
    ep = two_rooms.episode(seed=0)
    ep.reset()
    with pytest.raises(ParameterError, match=r"action: expected an int 0..2 \(FORWARD, TURN-LEFT, TURN-RIGHT\), got 7"):
        ep.step(7)


def test_user_map_world():
    m = parse_map("floor 0:\n#####\n#...D\n#####\n", source="corridor.map")
    w = GridWorld(m)
    V, _ = value_iteration(w)
    s = w.state_id(1, 1, 0)
    # F, F, F reaches the door: -0.25 - 0.99*0.25 + 0.99^2 * 99.75
    assert V[s] == pytest.approx(-0.25 - 0.99 * 0.25 + 0.99**2 * 99.75)


TILE_MAP = "name: tiles\nfloor 0:\n#######\n#..#..#\n#..D.*#\n#..#..#\n#######\n"


def test_reach_tile_ends_on_the_goal_tile_facing_any_way():
    from polhom_logic.domain import tile_binding
    m = parse_map(TILE_MAP)
    assert [(t.x, t.y) for t in m.tiles] == [(5, 2)] and m.render().splitlines()[2] == "#..D.*#"
    w = GridWorld(m, ReachTile(tile=0))
    goals = {w.states[s][1:4] for s in np.flatnonzero(w.goal_mask)}
    assert {g[:2] for g in goals} == {(5, 2)} and len(goals) == 3        # entered from the west, north and south
    v = value_iteration(w).v
    assert v[w.state_id(4, 2, 0)] == pytest.approx(99.75)                # one FORWARD onto the tile (goal reward, step cost)
    assert tile_binding(m, 0) == {"kind": "tile", "index": 0, "x": 5, "y": 2, "floor": 0, "ax": 0, "ay": 0,
                                  "rooms": [1], "room_hops": [1, 0]}
    assert Task.from_dict(ReachTile(tile=0).to_dict()) == ReachTile(tile=0)


@pytest.mark.parametrize("text, task, message", [
    ("floor 0:\n#####\n#...D\n#####\n", lambda: ReachTile(tile=0), "tile: world 'w' has no goal tile ('*' in its map)"),
    (TILE_MAP, lambda: ReachTile(tile=2), "tile: expected a goal tile index 0..0 of world 'tiles', got 2"),
])
def test_reach_tile_errors_are_pinned(text, task, message):
    with pytest.raises(TaskError, match=re.escape(message)):
        GridWorld(parse_map(text, name="w"), task())


def test_a_world_without_doors_defaults_to_its_goal_tile():
    w = GridWorld(parse_map("floor 0:\n#####\n#..*#\n#####\n"))
    assert w.task == ReachTile(tile=0)


def test_grid_tasks_chooses_the_default_goal_in_the_library_not_the_cli():
    from polhom_logic.domain import grid_tasks, load_map
    four = load_map("e1_four_rooms")
    assert [t.goal for t in grid_tasks(four, all_doors=True, avoid_other_doors=True)] == [0, 1, 2, 3]
    assert grid_tasks(four, goal=(four.doors[2].x, four.doors[2].y))[0].goal == 2
    with pytest.raises(TaskError, match=r"^goal: world 'e1_four_rooms' marks no goal door and has 4 doors; "
                                        r"pass goal=DOOR or all_doors=True$"):
        grid_tasks(four)
    with pytest.raises(TaskError, match=r"^goal: world 'e1_four_rooms' has doors 0\.\.3, got 9$"):
        grid_tasks(four, goal=9)
    with pytest.raises(TaskError, match=r"^task: expected one of clean_rooms, drop_object, pick_object, reach_door, "
                                        r"reach_tile, got 'fly'$"):
        grid_tasks(four, "fly")
    objects = load_map("e6_objects_four_rooms")
    assert [t.obj for t in grid_tasks(objects, "drop_object", all_objects=True)] == list(range(len(objects.objects)))


def test_grid_tasks_errors_reach_the_cli_as_flags(capsys):
    from polhom_logic.cli import main
    assert main(["learn", "e1_four_rooms", "--out", "unused"]) == 2
    assert capsys.readouterr().err == ("polhom: error: --goal: world 'e1_four_rooms' marks no goal door and has 4 doors; "
                                       "give --goal DOOR or --all-doors\n")


def _attributes_one_state_at_a_time(w: GridWorld) -> dict:
    """The raw attributes as their docstring defines them, state by state (the reference the vectorised ones are held to)."""
    from polhom_logic.domain.grid.maps import COLOURS, Cell
    from polhom_logic.domain.grid.world import N_NEAREST, ORIENTATIONS, VIEW_CELLS
    g, cols = w.grid, {}

    def put(k, v):
        cols.setdefault(k, []).append(v)

    for (f, x, y, o, st) in w.states:
        dx, dy = ORIENTATIONS[o]
        rx, ry = -dy, dx
        for k, v in (("x", x), ("y", y), ("o", o), ("floor", f), ("fx", dx), ("fy", dy), ("holding", int(HELD in st))):
            put(k, v)
        rooms = g.rooms_at(x, y, f) or (-1,)
        put("room_a", rooms[0])
        put("room_b", rooms[-1])
        for v, (a, b) in VIEW_CELLS.items():
            cx, cy = x + a * dx + b * rx, y + a * dy + b * ry
            inside = 0 <= cx < g.width and 0 <= cy < g.height
            wall = not inside or g.cell(f, cx, cy) in (Cell.WALL, Cell.OBSTACLE, Cell.TRASH)
            at = [ob.index for ob in g.objects if (ob.floor, ob.x, ob.y) == (f, cx, cy)]
            put(f"blocked_{v}", int(wall or bool(at) and st[at[-1]] == LYING))
        near = sorted(g.doors, key=lambda d: (d.floor != f, abs(d.x - x) + abs(d.y - y), d.floor, d.y, d.x))
        for i in range(N_NEAREST):
            d = near[i] if i < len(near) else None
            for k in ("x", "y", "floor", "index"):
                put(f"door{i}_{k}", getattr(d, k) if d else -1)
            put(f"door{i}_present", int(d is not None))
        objs = sorted(((ob.floor, ob.x, ob.y) if st[ob.index] != HELD else (f, x, y), ob) for ob in g.objects
                      if st[ob.index] != DISPOSED)
        objs.sort(key=lambda t: (t[0][0] != f, abs(t[0][1] - x) + abs(t[0][2] - y), t[0][0], t[0][2], t[0][1], t[1].index))
        for i in range(N_NEAREST):
            if i < len(objs):
                (of, ox, oy), ob = objs[i]
                vals = (ox, oy, of, COLOURS.index(ob.colour), int(st[ob.index] == HELD), ob.index, 1)
            else:
                vals = (-1, -1, -1, -1, 0, -1, 0)
            for k, v in zip(("x", "y", "floor", "colour", "held", "index", "present"), vals):
                put(f"obj{i}_{k}", v)
        near_t = sorted(g.trash, key=lambda t: (t.floor != f, abs(t.x - x) + abs(t.y - y), t.floor, t.y, t.x))
        for k, v in zip(("x", "y", "floor", "present"), (near_t[0].x, near_t[0].y, near_t[0].floor, 1) if near_t
                        else (-1, -1, -1, 0)):
            put(f"trash_{k}", v)
    return {k: np.asarray(v, dtype=np.int64) for k, v in cols.items()}


def _worlds_of_every_kind():
    from polhom_logic.domain import list_worlds
    from polhom_logic.domain.grid.generate import generate_family, generate_map
    for name in list_worlds():
        yield GridWorld(name)
    yield GridWorld("e6_objects_two_rooms", PickObject(obj=0))
    yield GridWorld("e3_clean_rooms", CleanRooms())
    for family in ("chores", "tower", "tiles", "corridors"):
        yield GridWorld(generate_family(family, 3))
    yield GridWorld(generate_map(seed=5, rooms=3, objects=3, trash=1, obstacles=0.1, floors=2))


def test_vectorised_attributes_equal_the_state_by_state_definition():
    for w in _worlds_of_every_kind():
        got, want = w.attributes, _attributes_one_state_at_a_time(w)
        assert list(got) == list(want), w.grid.name
        for k in want:
            np.testing.assert_array_equal(got[k], want[k], err_msg=f"{w.grid.name}: {k}")
