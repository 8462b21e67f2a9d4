"""The experiments as commands: outputs, the facts they must show, determinism."""

import json

import pytest

from polhom_logic.cli import main
from polhom_logic.experiments import run_task_types

TWO_WORLDS = ("e4_types_open", "e4_types_pillars")


@pytest.fixture(scope="module")
def e4_small(tmp_path_factory):
    out = tmp_path_factory.mktemp("e4")
    return out, run_task_types(out, seed=0, source="optimal", worlds=TWO_WORLDS, eval_trajectories=300, progress=False)


def test_task_types_of_two_worlds_are_the_two_tasks(e4_small):
    out, r = e4_small
    assert r["task_types_match"] and r["split_beats_single"]
    assert sorted(map(sorted, r["task_types"])) == [["open_task1", "pillars_task1"], ["open_task2", "pillars_task2"]]
    assert r["utility_split"]["value"] > r["utility_single"]["value"]
    on_disk = json.loads((out / "results.json").read_text())
    assert on_disk["task_types"] == r["task_types"] and "utility_single" in on_disk and "utility_split" in on_disk
    for name in ["GP1"] + r["chosen"]:
        for suffix in (".json", "_rules.txt", "_rules.md", "_rules.tex", "_regions.png"):
            assert (out / "general" / f"{name}{suffix}").stat().st_size > 0
    assert "| set of general policies | utility |" in (out / "results.md").read_text()
    assert sorted(p.name for p in (out / "policies").iterdir()) == [f"{w}_task{t}.json" for w in ("open", "pillars") for t in (1, 2)]


def test_same_seed_same_result_whatever_jobs(e4_small, tmp_path):
    _, r = e4_small
    again = run_task_types(tmp_path, seed=0, jobs=2, source="optimal", worlds=TWO_WORLDS, eval_trajectories=300, progress=False)
    assert again["candidates"] == r["candidates"] and again["task_types"] == r["task_types"]


def test_run_rejects_bad_jobs(tmp_path, capsys):
    assert main(["run", "E4", "--out", str(tmp_path), "--jobs", "0"]) == 2
    assert capsys.readouterr().err.strip() == "polhom: error: jobs: expected a positive number of processes, got 0"
