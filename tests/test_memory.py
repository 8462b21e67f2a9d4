"""The skills and concepts memory: a persisted, atomically written store of general policies."""

import json

import pytest

from polhom_logic.abstraction import abstract_policies, save_skill
from polhom_logic.cli import main
from polhom_logic.domain import GridWorld, ReachDoor
from polhom_logic.exceptions import PolhomError, SkillFormatError
from polhom_logic.learning import value_iteration
from polhom_logic.memory import SkillStore
from polhom_logic.policy import policy_graph


@pytest.fixture(scope="module")
def skills():
    def gp(world, goals, n):
        graphs = []
        for g in goals:
            w = GridWorld(world, ReachDoor(goal=g))
            graphs.append(policy_graph(w, value_iteration(w)[1]))
        return abstract_policies(graphs, max_states=n, report_subsets=False).general
    return gp("e4_types_open", (0, 1), 6), gp("e1_four_rooms", (0, 2), 4)


def test_add_list_load_remove(tmp_path, skills):
    a, b = skills
    store = SkillStore(tmp_path / "s", create=True)
    store.add("two_rooms", a)
    store.add("four_rooms", b)
    assert store.names() == ["four_rooms", "two_rooms"]
    assert store.info("two_rooms")["abstract_states"] == len(a.states)
    again = SkillStore(tmp_path / "s")                       # reopened from disk
    assert [x.id for x in again.load("two_rooms").states] == [x.id for x in a.states]
    concepts = again.concepts()
    users = {u[0] for u in concepts["ADFG"]["used_by"]}
    assert users == {"two_rooms", "four_rooms"}               # one concept, used by both skills
    again.remove("two_rooms")
    assert again.names() == ["four_rooms"] and not (tmp_path / "s" / "skills" / "two_rooms.json").exists()
    assert all(u[0] == "four_rooms" for c in again.concepts().values() for u in c["used_by"])


def test_errors(tmp_path, skills):
    a, _ = skills
    with pytest.raises(PolhomError, match=r"no skill store here \(expected .*index.json\); .polhom skills add. creates one"):
        SkillStore(tmp_path / "none")
    store = SkillStore(tmp_path / "s", create=True)
    store.add("x", a)
    with pytest.raises(PolhomError, match=r"a skill called 'x' is stored already \(pass replace=True to overwrite it\)"):
        store.add("x", a)
    store.add("x", a, replace=True)
    with pytest.raises(PolhomError, match=r"name: expected letters, digits"):
        store.add("../evil", a)
    with pytest.raises(PolhomError, match=r"no skill called 'y' \(stored: x\)"):
        store.load("y")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"schema": "polhom_logic.skill", "version": 1, "epsilon": 5}))
    with pytest.raises(SkillFormatError, match=r"bad.json: \$: 'grammar' is a required property"):
        store.add("bad", bad)
    assert store.names() == ["x"]                            # nothing stored


def test_tampered_skill_file_is_refused(tmp_path, skills):
    a, _ = skills
    store = SkillStore(tmp_path / "s", create=True)
    store.add("x", a)
    f = tmp_path / "s" / "skills" / "x.json"
    f.write_text(f.read_text().replace('"FORWARD"', '"TURN-LEFT"', 1))
    with pytest.raises(SkillFormatError, match=r"x.json: the file does not match the SHA-256 recorded in"):
        SkillStore(tmp_path / "s").load("x")


def test_index_survives_a_failed_write(tmp_path, skills, monkeypatch):
    a, b = skills
    store = SkillStore(tmp_path / "s", create=True)
    store.add("x", a)
    before = (tmp_path / "s" / "index.json").read_bytes()
    import polhom_logic._io as io

    def boom(*args, **kw):
        raise OSError("disk full")
    monkeypatch.setattr(io.os, "replace", boom)
    with pytest.raises(OSError):
        store.add("y", b)
    monkeypatch.undo()
    assert (tmp_path / "s" / "index.json").read_bytes() == before
    assert SkillStore(tmp_path / "s").names() == ["x"]


def test_cli(tmp_path, skills, capsys):
    a, _ = skills
    f = tmp_path / "reach.json"
    save_skill(a, f)
    st = str(tmp_path / "store")
    assert main(["skills", "add", st, str(f)]) == 0
    assert main(["skills", "list", st, "--json"]) == 0
    out = capsys.readouterr().out
    assert json.loads(out[out.index("["):])[0]["name"] == "reach"
    assert main(["skills", "show", st, "reach"]) == 0
    assert "S1  FORWARD" in capsys.readouterr().out
    assert main(["skills", "concepts", st]) == 0
    assert "ADFG" in capsys.readouterr().out
    assert main(["skills", "remove", st, "reach"]) == 0
    assert main(["skills", "show", st, "reach"]) == 2
    assert "no skill called 'reach'" in capsys.readouterr().err


def test_cli_choose_puts_one_of_two_duplicates_in_the_action_set(tmp_path, skills, capsys):
    from polhom_logic.policy import save_policy
    a, _ = skills
    f = tmp_path / "reach.json"
    save_skill(a, f)
    st = str(tmp_path / "store")
    assert main(["skills", "add", st, str(f)]) == 0
    assert main(["skills", "add", st, str(f), "--name", "copy"]) == 0
    pols = []
    for g in (0, 1):
        w = GridWorld("e4_types_open", ReachDoor(goal=g))
        pols.append(str(tmp_path / f"p{g}.json"))
        save_policy(policy_graph(w, value_iteration(w)[1]), pols[-1])
    capsys.readouterr()
    assert main(["skills", "choose", st, *pols, "--trajectories", "100", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert len(r["chosen"]) == 1 and len(r["rejected"]) == 1 and list(r["rejected"].values())[0] <= 0
    assert r["weights"] == {r["chosen"][0]: 2.0}


@pytest.mark.parametrize("concepts,where", [
    ({"ADFG": 3}, r"\$\.concepts\[\"ADFG\"\]: expected an object, got int"),
    ({"ADFG": {"text": "d", "kind": "number", "expr": "x", "used_by": 5}}, r"\$\.concepts\[\"ADFG\"\]\.used_by: expected a list of \[skill, abstract state\] pairs"),
    ({"ADFG": {"text": 1, "kind": "number", "expr": "x", "used_by": []}}, r"\$\.concepts\[\"ADFG\"\]\.text: expected a string"),
])
def test_a_concepts_index_of_the_wrong_shape_is_refused_where_it_is_wrong(tmp_path, concepts, where):
    # issue 31: `polhom skills concepts STORE` on such an index gave TypeError: 'int' object is not iterable
    from polhom_logic.exceptions import SkillFormatError
    from polhom_logic.memory import SkillStore
    store = tmp_path / "store"
    SkillStore(store, create=True)
    index = store / "index.json"
    doc = json.loads(index.read_text())
    doc["concepts"] = concepts
    index.write_text(json.dumps(doc))
    with pytest.raises(SkillFormatError, match=where):
        SkillStore(store).concepts()
