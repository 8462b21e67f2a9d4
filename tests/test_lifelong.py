"""The lifelong agent: a tiny curriculum end to end, resuming after a stop or a kill, retirement, and its errors."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from polhom_logic.experiments import lifelong
from polhom_logic.experiments.lifelong import load_curriculum, run_lifelong
from polhom_logic.exceptions import ParameterError

TINY = """
seed = 3
steps = 30000
abstract_every = 2
window = 4
lattice = false
max_states = 12
retire_below = {retire}

[[task]]
world = "e4_types_open"
goal = 0

[[task]]
world = "e4_types_open"
goal = 1

[[task]]
world = "generate:rooms:2"
goal = 0
"""


def _curriculum(tmp_path, retire=-1.0):
    p = tmp_path / "tiny.toml"
    p.write_text(TINY.format(retire=retire))
    return load_curriculum(p)


def _outcome(store, out):
    r = json.loads((out / "results.json").read_text())
    r.pop("seconds_this_call")
    r.pop("curriculum")          # the file's path
    skills = {p.name: p.read_bytes() for p in sorted((store / "skills").glob("*.json"))}
    return r, json.loads((store / "index.json").read_text())["skills"], skills


def test_a_tiny_curriculum_runs_end_to_end(uninterrupted):
    r = uninterrupted[0]
    rows = r["tasks"]
    assert [t["world"] for t in rows] == ["e4_types_open", "e4_types_open", "rooms_2"]
    assert rows[0]["action_set"] == [] and rows[1]["stored"] == ["reach_door_1"]
    assert rows[2]["action_set"] == ["reach_door_1"] and r["store"] == ["reach_door_1"]
    assert r["never_reached"] == {"memory": 0, "no_memory": 0} and r["store_sizes"] == [0, 1, 1]
    assert rows[0]["steps_to_90"] == rows[0]["steps_to_90_no_memory"]            # nothing in memory yet: the same run
    assert r["cumulative_steps_to_90"] == sum(t["steps_to_90"] for t in rows)
    assert r["ratio_bound"] == "="                       # issue 35: no task censored on either side


def test_the_lifelong_ratio_says_which_side_has_tasks_that_never_got_there():
    from polhom_logic.experiments.lifelong import _bound
    done, never = {"a": 5, "b": 7}, {"a": None, "b": 7}
    assert _bound([done], "a", "b") == "="
    assert _bound([never], "a", "b") == "≥"              # memory's total is a lower bound: the ratio is at least it
    assert _bound([{"a": 5, "b": None}], "a", "b") == "≤"
    assert _bound([never, {"a": 5, "b": None}], "a", "b") == "?"


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    d = tmp_path_factory.mktemp("uninterrupted")
    run_lifelong(_curriculum(d), d / "store", d / "out")
    return _outcome(d / "store", d / "out")


def test_stopping_and_resuming_gives_the_uninterrupted_result(tmp_path, monkeypatch, uninterrupted):
    c = _curriculum(tmp_path)
    # stopped between tasks
    run_lifelong(c, tmp_path / "b_store", tmp_path / "b", stop_after=1)
    assert json.loads((tmp_path / "b" / "state.json").read_text())["done"] == 1
    run_lifelong(c, tmp_path / "b_store", tmp_path / "b")
    assert _outcome(tmp_path / "b_store", tmp_path / "b") == uninterrupted
    # killed while the store was being changed: the logged change is finished on restart
    real = lifelong._apply

    def dies(skills, state, out, state_file):
        if state["pending"]["row"]["index"] == 1:
            skills.add("reach_door_1", state["pending"]["add"]["reach_door_1"], replace=True)
            raise KeyboardInterrupt("killed")
        real(skills, state, out, state_file)
    monkeypatch.setattr(lifelong, "_apply", dies)
    with pytest.raises(KeyboardInterrupt):
        run_lifelong(c, tmp_path / "c_store", tmp_path / "c")
    monkeypatch.setattr(lifelong, "_apply", real)
    run_lifelong(c, tmp_path / "c_store", tmp_path / "c")
    assert _outcome(tmp_path / "c_store", tmp_path / "c") == uninterrupted


def test_a_killed_command_resumes_with_the_same_store_and_results(tmp_path, uninterrupted):
    _curriculum(tmp_path)
    args = ["lifelong", str(tmp_path / "tiny.toml"), "--store", str(tmp_path / "k_store"), "--out", str(tmp_path / "k")]
    cmd = [sys.executable, "-c", "import sys; from polhom_logic.cli import main; sys.exit(main(sys.argv[1:]))", *args]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    state = tmp_path / "k" / "state.json"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if state.exists() and json.loads(state.read_text())["done"] >= 1:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    from polhom_logic.cli import main
    assert main([*args, "-q"]) == 0                  # the same command resumed (in this process: no second interpreter)
    assert _outcome(tmp_path / "k_store", tmp_path / "k") == uninterrupted


def test_a_skill_whose_utility_has_dropped_is_retired(tmp_path):
    r = run_lifelong(_curriculum(tmp_path, retire=0.9), tmp_path / "store", tmp_path / "out")
    rows = r["tasks"]
    assert rows[1]["stored"] == ["reach_door_1"] and rows[2]["retired"] == ["reach_door_1"]
    assert r["store"] == [] and not (tmp_path / "store" / "skills" / "reach_door_1.json").exists()


@pytest.mark.parametrize("text, message", [
    ("stepz = 3\n[[task]]\nworld = 'e1_two_rooms'\n", "stepz: unknown key"),
    ("[[task]]\nworld = 'generate:caves:1'\n", "task[0].world: expected generate:FAMILY:SEED with FAMILY one of rooms, "
                                                "corridors, open, tower, chores, tiles, cells, got 'generate:caves:1'"),
    ("steps = 10\n[[task]]\nworld = 'e1_two_rooms'\n", "steps: expected an int in 1000..100000000, got 10"),
    ("seed = 0\n", "task: expected at least one [[task]] table"),
    ("[[task]]\nworld = 'e1_two_rooms'\ngoal = -1\n", "task[0].goal: expected a door, tile or object index, got -1"),
    ("[[task\n", "not a TOML file"),
    ("prefer_weighted = 1\n[[task]]\nworld = 'e1_two_rooms'\n", "prefer_weighted: expected true or false, got 1"),
    ("evaluations = 0\n[[task]]\nworld = 'e1_two_rooms'\n", "evaluations: expected 'fine' or an int in 1..10000, got 0"),
    ("evaluations = 'often'\n[[task]]\nworld = 'e1_two_rooms'\n", "evaluations: expected 'fine' or an int in 1..10000, got 'often'"),
    ("second_level = 'yes'\n[[task]]\nworld = 'e1_two_rooms'\n", "second_level: expected true or false, got 'yes'"),
    ("[[task]]\nworld = 'e1_two_rooms'\nfloors = 3\n",
     "task[0].floors: only a generated world (generate:FAMILY:SEED) takes floors, got world 'e1_two_rooms'"),
    ("[[task]]\nworld = 'generate:tower:1'\nkind = 'clean_rooms'\nfloors = 9\n", "task[0].floors: expected an int in 1..8, got 9"),
    ("[[task]]\nworld = 'generate:tower:1'\nfloor = 2\n",
     "task[0].floor: unknown key (expected: world, kind, goal, steps, floors)"),
])
def test_curriculum_errors_are_pinned(tmp_path, text, message):
    p = tmp_path / "c.toml"
    p.write_text(text)
    with pytest.raises(ParameterError) as info:
        load_curriculum(p)
    assert str(info.value).startswith(f"{p}: ") and message in str(info.value)


def test_a_checkpoint_of_another_curriculum_is_refused(tmp_path):
    run_lifelong(_curriculum(tmp_path), tmp_path / "store", tmp_path / "out", stop_after=1)
    with pytest.raises(ParameterError, match=r"state.json: a checkpoint of another curriculum"):
        run_lifelong(_curriculum(tmp_path, retire=0.5), tmp_path / "store", tmp_path / "out")


def test_object_tasks_get_object_skills_and_keep_the_door_skill(tmp_path):
    """REACH DOOR then PICK OBJECT tasks: each kind's policies are abstracted with its own grammar, a PICK skill is
    stored and then offered, and the door skill is judged on door tasks only (so it is not retired meanwhile)."""
    from polhom_logic.domain.grid.generate import generate_map
    maps = []
    for s in (1, 2, 3):
        p = tmp_path / f"obj{s}.map"
        p.write_text(generate_map(seed=s, rooms=2, size=(11, 9), objects=1, trash=1, name=f"obj{s}").text)
        maps.append(p)
    tasks = "".join(f'[[task]]\nworld = "e4_types_open"\ngoal = {g}\n' for g in (0, 1))
    tasks += "".join(f'[[task]]\nworld = "{p}"\nkind = "pick_object"\ngoal = 0\n' for p in maps)
    c = tmp_path / "mixed.toml"
    c.write_text("seed = 1\nsteps = 20000\nabstract_every = 2\nwindow = 4\nlattice = false\nmax_states = 40\n" + tasks)
    r = run_lifelong(load_curriculum(c), tmp_path / "store", tmp_path / "out")
    rows = r["tasks"]
    assert rows[1]["stored"] == ["reach_door_1"] and rows[3]["stored"] == ["pick_object_3"]
    assert "pick_object_3" in rows[4]["action_set"] and r["store"] == ["pick_object_3", "reach_door_1"]
    skill = json.loads((tmp_path / "store" / "skills" / "pick_object_3.json").read_text())
    assert skill["grammar"] == "fetch"


def test_a_clean_rooms_task_is_learned_with_the_object_skills_and_not_abstracted(tmp_path):
    """PICK and DROP tasks give object skills; a CLEAN ROOMS task then offers them (one option per object, per trash
    can), learns with its own budget, keeps its policy in the history, and with ``second_level = false`` is not
    abstracted (no first-level grammar)."""
    from polhom_logic.domain.grid.generate import generate_map
    maps = []
    for s in (1, 2, 3):
        p = tmp_path / f"obj{s}.map"
        p.write_text(generate_map(seed=s, rooms=2, size=(11, 9), objects=1, trash=1, name=f"obj{s}").text)
        maps.append(p)
    tasks = "".join(f'[[task]]\nworld = "{p}"\nkind = "pick_object"\ngoal = 0\n' for p in maps[:2])
    tasks += "".join(f'[[task]]\nworld = "{p}"\nkind = "drop_object"\ngoal = 0\n' for p in maps[:2])
    tasks += "".join(f'[[task]]\nworld = "{p}"\nkind = "clean_rooms"\nsteps = 60000\n' for p in maps[1:])
    c = tmp_path / "clean.toml"
    c.write_text("seed = 1\nsteps = 20000\nabstract_every = 2\nwindow = 4\nlattice = false\nmax_states = 40\n"
                 "second_level = false\n" + tasks)
    r = run_lifelong(load_curriculum(c), tmp_path / "store", tmp_path / "out")
    rows = r["tasks"]
    assert rows[1]["stored"] == ["pick_object_1"] and rows[3]["stored"] == ["drop_object_3"]
    clean = rows[4:]
    assert all(t["second_level"] == {} and t["abstracted_over_skills"] is None for t in clean)
    assert not list((tmp_path / "out" / "policies").glob("*_over_skills.json"))
    assert [(t["kind"], t["goal"], t["budget"], t["stored"]) for t in clean] == [("clean_rooms", None, 60000, [])] * 2
    assert set(clean[0]["action_set"]) == {"pick_object_1", "drop_object_3"}
    assert all(t["steps_to_90"] is not None for t in clean)
    assert len(list((tmp_path / "out" / "policies").glob("task00[45]_obj*_clean_rooms.json"))) == 2
    md = (tmp_path / "out" / "results.md").read_text()
    assert "| 4 | obj2 | clean_rooms | " in md
    # issue 31: the heading named the curriculum's source ("<curriculum default>" for a built-in one), not the curriculum
    assert md.startswith(f"# Lifelong agent: curriculum {load_curriculum(c).name}\n")
    # action_set = "all": every stored skill is offered (the same tasks, the same store)
    c.write_text(c.read_text().replace("max_states = 40\n", 'max_states = 40\naction_set = "all"\n'))
    r_all = run_lifelong(load_curriculum(c), tmp_path / "store_all", tmp_path / "out_all", stop_after=5)
    assert [t["action_set"] for t in r_all["tasks"]][2:] == [["pick_object_1"]] * 2 + [["drop_object_3", "pick_object_1"]]
    assert [t["stored"] for t in r_all["tasks"]] == [t["stored"] for t in rows[:5]]


def test_clean_rooms_tasks_build_a_second_level_skill_and_later_ones_use_it(tmp_path):
    """Door, PICK and DROP tasks give the first level; the second cleaning task abstracts the two cleaning tasks'
    policies over skills (the ``chores`` grammar, verified) into a CLEAN ROOMS skill; the third is offered it, calling
    one stored skill of each kind, beside a learner with the first level only; a stop and a resume change nothing."""
    from polhom_logic.abstraction import load_skill
    from polhom_logic.domain.grid.generate import generate_map
    maps = []
    for s in (1, 2, 3, 4):
        p = tmp_path / f"obj{s}.map"
        p.write_text(generate_map(seed=s, rooms=2, size=(11, 9), objects=1, trash=1, name=f"obj{s}").text)
        maps.append(p)
    tasks = "".join(f'[[task]]\nworld = "e4_types_open"\ngoal = {g}\n' for g in (0, 1))
    tasks += "".join(f'[[task]]\nworld = "{p}"\nkind = "{k}"\ngoal = 0\n' for k in ("pick_object", "drop_object")
                     for p in maps[:2])
    tasks += "".join(f'[[task]]\nworld = "{p}"\nkind = "clean_rooms"\nsteps = 40000\n' for p in maps[1:])
    c = tmp_path / "levels.toml"
    c.write_text("seed = 1\nsteps = 20000\nabstract_every = 2\nwindow = 4\nlattice = false\nmax_states = 40\n" + tasks)
    r = run_lifelong(load_curriculum(c), tmp_path / "store", tmp_path / "out")
    rows = r["tasks"]
    assert [t["stored"] for t in rows] == [[], ["reach_door_1"], [], ["pick_object_3"], [], ["drop_object_5"], [],
                                           ["clean_rooms_7"], []]
    made = rows[7]["abstracted_over_skills"]
    assert made["policies"] == 2 and made["verified"] and made["gain"] > 0
    assert load_skill(tmp_path / "store" / "skills" / "clean_rooms_7.json").grammar == "chores"
    last = rows[8]
    assert "clean_rooms_7" in last["action_set"] and rows[6]["second_level"] == {} == rows[7]["second_level"]
    assert last["second_level"] == {"clean_rooms_7": ["drop_object_5", "pick_object_3", "reach_door_1"]}
    # the second level brings every skill it calls into the action set; the learner with the first level only has
    # the same action set without the second level
    assert {"drop_object_5", "pick_object_3", "reach_door_1"} <= set(last["action_set"])
    assert last["first_level_only"] == [n for n in last["action_set"] if n != "clean_rooms_7"]
    ends = last["second_level_calls"]["clean_rooms_7"]          # every sampled call ends in exactly one of three ways
    assert ends["tried"] > 0 and abs(ends["cleans"] + ends["no_rule"] + sum(ends["short"].values()) - 1) < 1e-9
    assert last["steps_to_90"] is not None            # a learner that never got there counts its budget below
    first = last["steps_to_90_first_level"] or last["budget"]
    assert r["second_level"]["tasks"] == [8] and r["second_level"]["ratio"] == last["steps_to_90"] / first
    assert len(list((tmp_path / "out" / "policies").glob("task00[678]_obj*_clean_rooms_over_skills.json"))) == 3
    assert "with the first level only" in (tmp_path / "out" / "results.md").read_text()
    # stopped after the second level is stored, then resumed: the same results and store
    run_lifelong(load_curriculum(c), tmp_path / "store2", tmp_path / "out2", stop_after=8)
    run_lifelong(load_curriculum(c), tmp_path / "store2", tmp_path / "out2")
    assert _outcome(tmp_path / "store2", tmp_path / "out2")[1:] == _outcome(tmp_path / "store", tmp_path / "out")[1:]
    a, b = (_outcome(tmp_path / d, tmp_path / o)[0] for d, o in (("store", "out"), ("store2", "out2")))
    assert json.dumps(a["tasks"]).replace("out2", "out") == json.dumps(b["tasks"]).replace("out2", "out")


@pytest.mark.parametrize("task, message", [
    ('kind = "clean_rooms"\ngoal = 0', "task[0].goal: clean_rooms cleans every object of its world and takes no goal, got 0"),
    ('steps = 10', "task[0].steps: expected an int in 1000..100000000, got 10"),
])
def test_clean_rooms_and_task_budgets_are_checked(tmp_path, task, message):
    p = tmp_path / "c.toml"
    p.write_text(f'[[task]]\nworld = "e6_objects_two_rooms"\n{task}\n')
    with pytest.raises(ParameterError) as err:
        load_curriculum(p)
    assert str(err.value) == f"{p}: {message}"


def test_an_unknown_action_set_is_refused(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text('action_set = "best"\n[[task]]\nworld = "e1_two_rooms"\n')
    with pytest.raises(ParameterError) as err:
        load_curriculum(p)
    assert str(err.value) == f"{p}: action_set: expected 'utility' or 'all', got 'best'"



def test_on_a_cleaning_task_a_reach_tile_skill_climbs_the_stairways():
    """A stored REACH TILE skill is offered on a tile task as one option per tile, and on a cleaning task in a world of
    several floors as one option per stairway end, which takes UP/DOWN on the stairway's cell (the climbing skill)."""
    from polhom_logic.datasets import load_chores_skills
    from polhom_logic.domain import CleanRooms, GridWorld, ReachTile
    from polhom_logic.domain.grid.generate import generate_family, generate_map
    from polhom_logic.experiments.curriculum import CurriculumTask
    from polhom_logic.domain import grid_bindings
    tile = load_chores_skills()["climb"]                     # a REACH TILE lattice
    house = GridWorld(generate_map(seed=1, rooms=2, size=(11, 9), floors=2, objects=1, trash=1), CleanRooms())
    opts = lifelong._options(tile, house, "reach_tile_4", 1.5, CurriculumTask("x", "clean_rooms", None))
    ends = grid_bindings(house.grid, "stair")
    assert [o.name for o in opts] == [f"reach_tile_4[{i}]" for i in range(len(ends))] and {o.weight for o in opts} == {1.5}
    b = ends[0]
    on = house.state_id(b["x"], b["y"], 0, floor=b["floor"])
    assert house.action_names[opts[0].action[on]] == "UP/DOWN"
    flat = GridWorld(generate_family("chores", 11), CleanRooms())
    assert lifelong._options(tile, flat, "reach_tile_4", 1.0, CurriculumTask("x", "clean_rooms", None)) == []
    tiles = GridWorld(generate_family("tiles", 1), ReachTile(tile=0))
    assert [o.name for o in lifelong._options(tile, tiles, "t", 1.0, CurriculumTask("x", "reach_tile", 0))] == ["t[0]", "t[1]"]


def test_the_shipped_tower_curriculum_reads_and_its_worlds_have_floors_and_tiles():
    c = lifelong.shipped_curriculum("tower")
    kinds = [t.kind for t in c.tasks]
    assert kinds.count("reach_tile") == 3 and kinds.count("clean_rooms") == 6 and c.evaluations == 100
    from polhom_logic.domain.grid.generate import generate_family
    towers = [generate_family("tower", int(t.world.split(":")[2])) for t in c.tasks if t.kind == "clean_rooms"]
    assert {m.n_floors for m in towers} == {2, 3}
    assert all(len(generate_family("tiles", int(t.world.split(":")[2])).tiles) == 2 for t in c.tasks if t.kind == "reach_tile")


def test_tower_floors_is_the_tower_curriculum_with_its_cleaning_towers_floors_fixed():
    c, base = lifelong.shipped_curriculum("tower_floors"), lifelong.shipped_curriculum("tower")
    assert [(t.world, t.kind, t.goal, t.steps) for t in c.tasks] == [(t.world, t.kind, t.goal, t.steps) for t in base.tasks]
    assert c.text.split("seed = 0", 1)[1].replace("floors = 2\n", "").replace("floors = 3\n", "") == \
        base.text.split("seed = 0", 1)[1]
    for shift in (0, 300):          # in every draw: two floors, then three, whatever the family would have drawn
        worlds = [lifelong._world(t, shift)[0] for t in c.tasks if t.kind == "clean_rooms"]
        assert [w.grid.n_floors for w in worlds] == [2, 2, 3, 3, 3, 3]
