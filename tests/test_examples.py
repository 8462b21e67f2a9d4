"""Every script in examples/ runs, on a tiny budget."""

import runpy
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

CASES = {
    "reach_door_rules.py": (["--steps", "300000"], "FORWARD"),
    "abstract_reach_door.py": (["--max-states", "8"], "Table 7.1"),
    "own_map_own_grammar.py": ([], "FORWARD, first rule found:"),
    "reuse_stored_skill.py": (["--runs", "1", "--steps", "3000", "--max-states", "10"], "with REACH DOOR: steps to 90%"),
    "clean_rooms.py": (["--steps", "3000", "--max-states", "5"], "option calls took"),
    "minigrid_skill.py": (["--max-states", "20"], "the option of door 0 is available in"),
    "frozenlake_skill.py": (["--runs", "2", "--steps", "2000", "--test", "2", "--json"], "unseen lakes: available in"),
    "taxi_navigation.py": (["--runs", "2", "--steps", "3000", "--json"], "5x5: available in 96/96 (landmark, state) pairs, reaches the landmark from 96/96"),
}
NEEDS = {"minigrid_skill.py": "minigrid", "taxi_navigation.py": "gymnasium", "frozenlake_skill.py": "gymnasium"}


def test_every_example_has_a_case():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_example_runs(name, tmp_path, monkeypatch, capsys):
    """Run as ``python examples/NAME ARGS`` would, in this process (a new interpreter per example cost 2 s each)."""
    args, probe = CASES[name]
    if name in NEEDS:
        pytest.importorskip(NEEDS[name], exc_type=ImportError)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", [str(EXAMPLES / name), *args])
    try:
        runpy.run_path(str(EXAMPLES / name), run_name="__main__")
    except SystemExit as exc:               # an example may end with sys.exit(main())
        assert exc.code in (0, None), capsys.readouterr().err
    assert probe in capsys.readouterr().out
