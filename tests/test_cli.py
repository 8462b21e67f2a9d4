"""The polhom command line: each subcommand, its JSON, and its errors."""

import json
import shutil
import subprocess
import sys

import pytest

from polhom_logic.cli import main
from polhom_logic.policy import load_policy


def test_worlds_json(capsys):
    assert main(["worlds", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {"e1_two_rooms", "e6_two_floors"} <= {r["name"] for r in rows}


def test_show_numbers_doors(capsys):
    assert main(["show", "e1_four_rooms"]) == 0
    out = capsys.readouterr().out
    assert "door 2: (12, 8) floor 0" in out and "###1########2####" in out
    assert main(["show", "e1_four_rooms", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["doors"][2]["x"] == 12


def test_learn_writes_a_policy_and_reports(tmp_path, capsys):
    assert main(["learn", "e1_two_rooms", "--goal", "8,8", "--out", str(tmp_path), "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["optimal"] and r["value_gap"] < 1e-6 and r["steps"] > 0 and r["seconds"] > 0
    g = load_policy(r["path"])
    assert g.graph["goal"]["x"] == 8


def test_learn_all_doors(tmp_path, capsys):
    assert main(["learn", "e4_types_open", "--all-doors", "--task2", "--out", str(tmp_path), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["path"].rsplit("/", 1)[1] for r in rows] == ["e4_types_open_door0_task2.json", "e4_types_open_door1_task2.json"]


def test_errors_are_one_line(tmp_path, capsys):
    assert main(["learn", "e1_two_rooms", "--goal", "3,3", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err == "polhom: error: --goal: (3, 3) on floor 0 is not a door of world 'e1_two_rooms' (doors: 0=(8,8))\n"
    assert main(["show", "nowhere"]) == 2
    assert "unknown world 'nowhere'" in capsys.readouterr().err
    bad = tmp_path / "bad.map"
    bad.write_text("floor 0:\n#D#\n#?#\n###\n")
    assert main(["show", str(bad)]) == 2
    assert capsys.readouterr().err.strip().endswith("bad.map:3:2: unknown symbol '?' (expected one of: # . X D G * T ^ v r g b y p)")


def test_installed_package_ships_the_worlds(tmp_path):
    """Run outside the checkout, so the installed package (not the source tree) is imported."""
    code = ("import polhom_logic.domain as d, polhom_logic.features as f; "
            "print(len(d.list_worlds()), d.load_map('e6_two_floors').n_floors, f.list_grammars())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=tmp_path)
    assert out.stdout.strip() == "12 2 ['chores', 'door', 'fetch', 'frozenlake', 'object', 'skills', 'taxi']"
    script = shutil.which("polhom")
    if script is None:
        pytest.skip("the polhom console script is not on PATH")
    out = subprocess.run([script, "worlds"], capture_output=True, text=True, check=True, cwd=tmp_path)
    assert "e1_two_rooms" in out.stdout


def test_the_executable_exits_with_the_commands_status_and_its_files_written(tmp_path):
    """``python -m polhom_logic.cli`` (the console script's path: main, then gc.freeze before the exit)."""
    run = subprocess.run([sys.executable, "-m", "polhom_logic.cli", "learn", "e1_two_rooms", "--out", str(tmp_path / "p")],
                         capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    (policy,) = (tmp_path / "p").glob("*.json")
    assert json.loads(policy.read_text())["graph"]["policy_id"] == "e1_two_rooms_door0"
    bad = subprocess.run([sys.executable, "-m", "polhom_logic.cli", "run", "E9"], capture_output=True, text=True)
    assert bad.returncode == 2 and "invalid choice: 'E9'" in bad.stderr


def test_learn_jobs_do_not_change_the_files(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["learn", "e1_four_rooms", "--all-doors", "--out", str(a)]) == 0
    assert main(["learn", "e1_four_rooms", "--all-doors", "--jobs", "2", "--out", str(b)]) == 0
    capsys.readouterr()
    names = sorted(p.name for p in a.iterdir())
    assert len(names) == 4 and names == sorted(p.name for p in b.iterdir())
    assert all((a / n).read_bytes() == (b / n).read_bytes() for n in names)


def test_features_command(capsys):
    assert main(["features", "--state", "6,5,0", "--goal", "8,8", "--world", "e1_two_rooms", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    vals = {f["name"]: f["value"] for f in out["features"]}
    assert (vals["DTF"], vals["DTR"], vals["ADFG"], vals["ALHG"]) == (2, 3, 5, False)
    assert main(["features", "--state", "14,11,2", "--goal", "12,8"]) == 0
    text = capsys.readouterr().out
    assert "world e1_four_rooms" in text and any(line.split()[:3] == ["DTF", "=", "2"] for line in text.splitlines())


def test_grammar_check_command(tmp_path, capsys):
    assert main(["grammar", "check", "door", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["features"] == 31 and rep["sorts"] == {"num": "number", "bool": "boolean", "vec": "vector"}
    bad = tmp_path / "bad.grammar"
    bad.write_text("grammar bad\nsort num : number\noperator dott(num) -> num\n")
    assert main(["grammar", "check", str(bad)]) == 2
    assert capsys.readouterr().err.startswith(f"polhom: error: {bad}:3:10: unknown operator 'dott'")


def test_rules_induce_and_export(tmp_path, capsys):
    assert main(["learn", "e1_two_rooms", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    pol = tmp_path / "e1_two_rooms_door0.json"
    out = tmp_path / "rules.json"
    assert main(["rules", "induce", str(pol), "--out", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert [r["action"] for r in rep["rules"]] == ["FORWARD", "TURN-LEFT", "TURN-RIGHT"]
    for fmt, probe in [("text", "FORWARD: "), ("markdown", "| id | rule | features |"), ("latex", "\\begin{aligned}"),
                       ("python", "def FORWARD(f):"), ("sql", "CASE WHEN"), ("sympy", "FORWARD: "), ("json", '"schema": "polhom_logic.rules"')]:
        assert main(["rules", "export", str(out), "--format", fmt]) == 0
        assert probe in capsys.readouterr().out, fmt
    dnf = tmp_path / "dnf.json"
    assert main(["rules", "induce", str(pol), "--dnf", "--out", str(dnf)]) == 0
    capsys.readouterr()
    from polhom_logic.rules import load_ruleset
    assert len(load_ruleset(dnf).rules["FORWARD"].terms) > 1
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema": "polhom_logic.rules", "version": 1, "attributes": {}, "features": [], "rules": [{"id": "x", "any": "all"}]}')
    assert main(["rules", "export", str(bad)]) == 2
    assert capsys.readouterr().err == f"polhom: error: {bad}: $.rules[0].any: 'all' is not of type 'array'\n"


def test_verbose_reports_stages_and_quiet_only_errors(tmp_path, capsys):
    assert main(["-q", "learn", "e1_two_rooms", "--steps", "2000", "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().err == ""
    pol = next(tmp_path.glob("*.json"))
    assert main(["-v", "abstract", str(pol), "--max-states", "3", "--score", "coverage", "--allow-unconverged",
                 "--out", str(tmp_path / "s.json")]) == 0
    err = capsys.readouterr().err
    assert err.startswith("polhom: general policy of 1 policy: 4 abstract states in ") and err.endswith("(reached --max-states 3)\n")
    assert main(["abstract", str(pol), "--max-states", "3", "--score", "coverage", "--allow-unconverged",
                 "--out", str(tmp_path / "t.json")]) == 0
    assert capsys.readouterr().err == ""                 # by default: warnings only


def test_a_policy_that_did_not_converge_is_a_logged_warning(caplog):
    import logging

    from polhom_logic.domain import ReachDoor
    from polhom_logic.experiments.common import PolicySpec, learn_policies
    with caplog.at_level(logging.INFO, logger="polhom_logic"):
        _, infos = learn_policies([PolicySpec("short", "e1_two_rooms", ReachDoor(goal=0))], steps=1000)
    assert not infos[0]["optimal"]
    warn = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warn) == 1 and warn[0].getMessage().startswith("policy short did not converge: value gap")
    assert any(r.getMessage().startswith("policy short: q-learning, 1000 steps") for r in caplog.records)


def test_learn_reach_tile(tmp_path, capsys):
    m = tmp_path / "tiles.map"
    m.write_text("name: tiles\nfloor 0:\n#######\n#..#..#\n#..D.*#\n#..#..#\n#######\n")
    assert main(["learn", str(m), "--task", "reach_tile", "--out", str(tmp_path), "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["optimal"] and r["task"] == {"kind": "reach_tile", "tile": 0} and r["path"].endswith("tiles_tile0.json")
    assert load_policy(r["path"]).graph["goal"]["kind"] == "tile"
    assert main(["show", str(m)]) == 0
    assert "goal tile 0: (5, 2) floor 0" in capsys.readouterr().out
    assert main(["learn", "e1_two_rooms", "--task", "reach_tile", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err == ("polhom: error: --task: world 'e1_two_rooms' has no goal tile "
                                       "('*' in its map), which --task reach_tile needs\n")


def test_a_broken_pipe_ends_quietly_not_with_the_oserror_message(monkeypatch, capsys):
    # issue 31: `except BrokenPipeError` came after `except OSError`, its base class, so `polhom worlds | head -1`
    # printed "polhom: error: Broken pipe" and exited 2
    import io
    import polhom_logic.cli.parser as parser

    def pipe_closed(args):
        raise BrokenPipeError(32, "Broken pipe")
    monkeypatch.setattr(parser, "_cmd_worlds", pipe_closed)
    monkeypatch.setattr(sys, "stdout", io.StringIO())
    assert main(["worlds"]) == 0
    assert capsys.readouterr().err == ""
