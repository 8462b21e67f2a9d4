"""Skills over skills for CLEAN ROOMS: stairway bindings, subgoals, roles, own options, the experiment."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from polhom_logic.domain import HELD, LYING, CleanRooms, GridWorld, ReachDoor, parse_map
from polhom_logic.domain.grid.generate import generate_map
from polhom_logic.exceptions import ParameterError
from polhom_logic.domain import grid_bindings, stair_binding
from polhom_logic.reuse import general_options, run_option
from polhom_logic.reuse.chores import (chore_attributes, chore_bindings, chore_candidates, chore_roles,
                                       chore_subgoals, climb_options, job_at_hand, own_chore_options)
from polhom_logic.reuse.hierarchy import option_roles

TWO_FLOORS = """name: two_floors
floor 0:
#######
#.^.#.#
#...D.#
#######
floor 1:
#######
#.v.r.#
#....T#
#######
"""


@pytest.fixture(scope="module")
def small():
    return GridWorld(parse_map(TWO_FLOORS), CleanRooms())


def _house(seed: int, floors: int = 2) -> GridWorld:
    return GridWorld(generate_map(seed=seed, rooms=2, size=(11, 9), floors=floors, objects=2, trash=1), CleanRooms())


def test_stair_bindings_join_both_floors(small):
    up, down = grid_bindings(small.grid, "stair")
    assert (up["floor"], up["x"], up["y"]) == (0, 2, 1) and (down["floor"], down["x"], down["y"]) == (1, 2, 1)
    assert up["rooms"] == down["rooms"] == sorted(set(small.grid.rooms_at(2, 1, 0)) | set(small.grid.rooms_at(2, 1, 1)))
    assert up["room_hops"] == small.grid.room_hops(up["rooms"])


def test_stair_binding_index_out_of_range_is_a_clear_error(small):
    with pytest.raises(ParameterError, match=r"^index: expected a stairway end in 0\.\.1, got 2$"):
        stair_binding(small.grid, 2)


def test_subgoals_golden(small):
    w = small
    sub = chore_subgoals(w)
    kinds = [b["kind"] for b in chore_candidates(w)]
    assert kinds == ["object", "trash"]
    assert sub[w.state_id(1, 1, 0, floor=0)] == 0                     # empty-handed, object lying: the object
    assert sub[w.state_id(1, 1, 0, floor=0, status=(HELD,))] == 1     # holding it: the trash can
    assert (sub[w.goal_mask] == -1).all() and (sub[~w.goal_mask] >= 0).all()


def test_attributes_golden(small):
    w = small
    a = chore_attributes(w)
    s = w.state_id(1, 1, 0, floor=0)                  # floor 0, left room; the object is upstairs
    assert (a["sub_dfloor"][s], a["sub_left"][s], a["stair"][s]) == (1, 1, 0)
    assert a["sub_hops"][s] == 1                      # one stairway between the rooms
    assert a["stair"][w.state_id(2, 1, 0, floor=0)] == 1 and a["stair"][w.state_id(2, 1, 0, floor=1)] == -1
    assert a["sub_hops"][w.state_id(3, 2, 0, floor=1)] == 0


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 40))
def test_subgoal_is_the_nearest_job_at_hand(seed):
    """Brute force: the subgoal is a lying target when empty-handed, the trash when holding, and no candidate of
    that kind is nearer by (room hops, floors, Manhattan)."""
    w = _house(seed)
    goals = chore_candidates(w)
    sub = chore_subgoals(w)
    hops = chore_attributes(w)["sub_hops"]
    rng = np.random.default_rng(seed)
    for s in rng.choice(np.flatnonzero(~w.goal_mask), size=40):
        f, x, y, _, status = w.states[s]
        holding = HELD in status
        ok = [k for k, b in enumerate(goals) if (b["kind"] == "trash") == holding
              and (holding or status[b["index"]] == LYING)]
        assert sub[s] in ok

        def key(b):
            ra, rb = w.attributes["room_a"][s], w.attributes["room_b"][s]
            h = 0 if (x, y, f) == (b["x"], b["y"], b["floor"]) else min(b["room_hops"][r] for r in {ra, rb} if r >= 0)
            return (h, abs(b["floor"] - f), abs(b["x"] - x) + abs(b["y"] - y), goals.index(b))
        assert min(ok, key=lambda k: key(goals[k])) == sub[s]
        assert key(goals[sub[s]])[0] == hops[s]


@pytest.mark.parametrize("seed", [0, 3])
def test_roles_equal_option_roles_of_each_states_subgoal(seed):
    """Differential: the stitched roles are, state by state, option_roles with that state's subgoal as the goal."""
    w = _house(seed)
    opts, goals = own_chore_options(w)
    roles = chore_roles(w, opts, goals)
    sub = chore_subgoals(w)
    cands = chore_candidates(w)
    fam = {"reach_door": "way", "climb": "way"}
    direct = [option_roles(w, opts, goals, goal=c, families=fam) for c in cands]
    for s in range(0, w.n_states, 7):
        if sub[s] < 0:
            assert (roles.table[s] == -1).all()
            continue
        d = direct[sub[s]]
        for j, n in enumerate(roles.names):
            assert roles.table[s, j] == (d.table[s, d.names.index(n)] if n in d.names else -1)


def test_roles_name_only_bindings_on_the_agents_floor(small):
    w = small
    opts, goals = own_chore_options(w)
    roles = chore_roles(w, opts, goals)
    for s in range(w.n_states):
        for k in roles.table[s][roles.table[s] >= 0]:
            assert goals[k]["floor"] == w.states[s][0]


def test_roles_skip_the_stairway_end_the_agent_stands_on(small):
    """On the stairway's top the way back down is no role (it would only undo the climb); UP/DOWN is a primitive."""
    w = small
    opts, goals = own_chore_options(w)
    roles = chore_roles(w, opts, goals)
    top = w.state_id(2, 1, 0, floor=1)
    down = next(k for k, b in enumerate(goals) if b["kind"] == "stair" and b["floor"] == 1)
    assert opts[down].available[top] and down not in roles.table[top]
    below = w.state_id(1, 1, 0, floor=1)
    assert down in roles.table[w.state_id(1, 1, 0, floor=1, status=(HELD,))] or down in roles.table[below]


def _bfs_steps(w: GridWorld, done: np.ndarray) -> np.ndarray:
    """Brute force: the fewest primitive steps from each state to a ``done`` state (deterministic world)."""
    preds: dict = {}
    for s in range(w.n_states):
        for a in range(w.n_actions):
            preds.setdefault(int(w.next_state[s, a, 0]), set()).add(s)
    dist = np.full(w.n_states, -1)
    q = deque(np.flatnonzero(done).tolist())
    dist[done] = 0
    while q:
        s2 = q.popleft()
        for s in preds.get(s2, ()):
            if dist[s] < 0:
                dist[s] = dist[s2] + 1
                q.append(s)
    return dist


@pytest.mark.parametrize("seed", [1, 5])
def test_own_options_take_the_fewest_steps(seed):
    w = _house(seed)
    opts, goals = own_chore_options(w)
    assert [o.name.split("[")[0] for o in opts] == [n for n, _ in chore_bindings(w)]
    for o, b in zip(opts, goals):
        dist = _bfs_steps(w, o.arrived)
        starts = np.flatnonzero(o.available)
        assert len(starts) > 0 and (dist[starts] > 0).all()
        assert not (o.available & ~job_at_hand(w, b)).any()
        for s in starts[:: max(1, len(starts) // 25)]:
            path = []
            end, *_ = run_option(w, o, int(s), 0.99, path=path)
            assert o.arrived[end] and len(path) == dist[s], (o.name, s)


def test_climb_takes_the_stairs(small):
    w = small
    up, down = climb_options(_one_tile_skill(), w)
    s = w.state_id(2, 1, 3, floor=0)
    assert w.action_names[up.action[s]] == "UP/DOWN" and up.available[s]
    end, *_ = run_option(w, up, s, 0.99)
    assert w.states[end][:3] == (1, 2, 1)                 # on the other floor, at the stairway's top
    assert not up.available[w.state_id(2, 1, 3, floor=1)]  # local: the stairway up is taken on floor 0 only


def test_climb_needs_updown():
    w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
    with pytest.raises(ParameterError, match=r"^world: expected UP/DOWN among the actions of 'e1_two_rooms'"):
        climb_options(_one_tile_skill(), w)


def test_local_options_stay_in_their_rooms():
    from polhom_logic.datasets import load_reach_door_skill
    w = _house(2)
    at = w.attributes
    for o, b in zip(general_options(load_reach_door_skill(), w, local=True), grid_bindings(w.grid, "door")):
        inside = (np.isin(at["room_a"], b["rooms"]) | np.isin(at["room_b"], b["rooms"])) & (at["floor"] == b["floor"])
        assert o.available.any() and not (o.available & ~inside).any()


def test_chores_need_a_clean_rooms_task():
    with pytest.raises(ParameterError, match=r"^world: expected a CLEAN ROOMS task, got 'reach_door' in 'e1_two_rooms'$"):
        chore_subgoals(GridWorld("e1_two_rooms", ReachDoor(goal=0)))


def _one_tile_skill():
    from polhom_logic.datasets import load_chores_skills
    return load_chores_skills()["climb"]


@pytest.fixture(scope="module")
def chores_run(tmp_path_factory):
    from polhom_logic.datasets import load_chores_skills
    from polhom_logic.experiments.chores import run_chores
    first = load_chores_skills()
    out = tmp_path_factory.mktemp("chores")
    return out, run_chores(out, runs=2, steps=6000, train_seeds=(0, 1, 2), train_rooms=2, train_size=(11, 9),
                           test_seeds=(7,), test_floors=3, rooms=2,
                           size=(11, 9), objects=1, first_skills=first, progress=False)


def test_experiment_end_to_end(chores_run):
    out, r = chores_run
    s2 = r["second_level"]
    assert s2["verified"] and sum(v for v in s2["violations"].values()) == 0
    assert any(x["action"] == "way~0" for x in s2["rules"]) and any(x["action"] == "pick_object~0" for x in s2["rules"])
    assert all(p["return_over_optimal"] > 0.95 for p in r["policies"])
    h = r["worlds"]["house_7"]
    assert set(h) == {"primitive", "first", "second", "_house", "_options"}
    assert all(h[c]["steps_to_50"]["runs"] == 2 for c in ("primitive", "first", "second"))
    assert (out / "curves_house_7.npz").is_file()
    x = h["_house"]
    assert x["floors"] == 3 and 0 < x["available"] <= 1
    assert abs(x["cleans"] + x["no_rule"] + sum(x["short"].values()) - 1) < 1e-9     # every call ends one of three ways
    assert (out / "results.md").read_text().startswith("# Skills over skills: a second-level CLEAN ROOMS skill")
    assert (out / "general" / "clean_rooms.json").is_file() and (out / "first" / "pick_object.json").is_file()


def test_the_stored_second_level_loads_and_runs_again(chores_run):
    """The skill file round-trips: loaded, it makes the same cleaning option in the unseen house."""
    from polhom_logic.abstraction import load_skill
    from polhom_logic.experiments.chores import chores_house, first_level_options
    from polhom_logic.reuse.chores import chore_skill_option
    out, _ = chores_run
    first = {n: load_skill(out / "first" / f"{n}.json") for n in ("reach_door", "climb", "pick_object", "drop_object")}
    second = load_skill(out / "general" / "clean_rooms.json")
    w = chores_house(7, 3, rooms=2, size=(11, 9), objects=1)
    opts, goals = first_level_options(first, w)
    o = chore_skill_option(second, w, opts, goals)
    assert float(o.available.mean()) == chores_run[1]["worlds"]["house_7"]["_house"]["available"]


def test_cli_first_skills_folder_must_hold_every_skill(tmp_path, capsys):
    from polhom_logic.cli import main
    (tmp_path / "reach_door.json").write_text("{}")
    code = main(["chores", "--out", str(tmp_path / "o"), "--first-skills", str(tmp_path), "--runs", "1"])
    err = capsys.readouterr().err
    assert code != 0 and "--first-skills: expected reach_door.json, climb.json, pick_object.json, drop_object.json" in err
    assert "missing climb.json" in err
