"""Every script in examples/ runs, on a tiny budget."""

import subprocess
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
}
NEEDS = {"minigrid_skill.py": "minigrid"}


def test_every_example_has_a_case():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_example_runs(name, tmp_path):
    args, probe = CASES[name]
    if name in NEEDS:
        pytest.importorskip(NEEDS[name], exc_type=ImportError)
    out = subprocess.run([sys.executable, str(EXAMPLES / name), *args], capture_output=True, text=True, cwd=tmp_path,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    assert probe in out.stdout
