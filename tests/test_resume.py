"""A stopped experiment resumes: finished runs are read back from the output folder, never repeated, and the
results are the same bit for bit."""

import numpy as np

from polhom_logic.datasets import load_reach_door_skill
from polhom_logic.domain import GridWorld, ReachDoor
from polhom_logic.experiments import LEARNER, run_conditions
from polhom_logic.experiments.checkpoint import condition_fingerprint
from polhom_logic.experiments.reuse import reuse_conditions

SETTINGS = dict(LEARNER, steps=3000, eval_every=1000)


def _conditions(world):
    return reuse_conditions(world, load_reach_door_skill(), 1, ("primitive", "general"))


def test_runs_read_back_from_the_checkpoint_equal_the_runs_done_again(tmp_path, monkeypatch):
    from polhom_logic.experiments import runs
    world = GridWorld("e1_novel_three_rooms", ReachDoor(goal=1))
    conds = _conditions(world)
    plain = run_conditions(world, conds, runs=3, seed=4, jobs=1, settings=SETTINGS)
    first = run_conditions(world, conds, runs=3, seed=4, jobs=1, settings=SETTINGS, checkpoint=tmp_path)
    assert len(list(tmp_path.glob("*.npz"))) == 6                      # 2 conditions x 3 runs
    (next(iter(sorted(tmp_path.glob("*_400001.npz"))))).unlink()       # a run of one condition lost: "stopped"
    done = []
    real = runs.learning_runs
    monkeypatch.setattr(runs, "learning_runs", lambda *a: done.append(a[4]) or real(*a))
    again = run_conditions(world, conds, runs=3, seed=4, jobs=1, settings=SETTINGS, checkpoint=tmp_path)
    assert done == [[400001]]                                          # only the lost run is learned again
    for r in (first, again):
        for c in conds:
            assert [k.returns.tolist() for k in r["curves"][c]] == [k.returns.tolist() for k in plain["curves"][c]]
            assert r["option_calls"][c] == plain["option_calls"][c]


def test_anything_a_run_depends_on_changes_its_fingerprint():
    world = GridWorld("e1_novel_three_rooms", ReachDoor(goal=1))
    conds = _conditions(world)
    base = condition_fingerprint(world, conds["general"], SETTINGS)
    assert base == condition_fingerprint(world, _conditions(world)["general"], dict(SETTINGS))
    assert base != condition_fingerprint(world, conds["primitive"], SETTINGS)
    assert base != condition_fingerprint(world, conds["general"], dict(SETTINGS, steps=4000))
    assert base != condition_fingerprint(GridWorld("e1_novel_three_rooms", ReachDoor(goal=0)), conds["general"], SETTINGS)
    heavier = [type(o)(**{**vars(o), "weight": 3.0}) for o in conds["general"]]
    assert base != condition_fingerprint(world, heavier, SETTINGS)
    moved = [type(o)(**{**vars(o), "action": np.roll(o.action, 1)}) for o in conds["general"]]
    assert base != condition_fingerprint(world, moved, SETTINGS)


def test_an_unreadable_run_file_is_done_again(tmp_path):
    world = GridWorld("e1_novel_two_rooms", ReachDoor(goal=0))
    conds = {"primitive": []}
    a = run_conditions(world, conds, runs=1, seed=0, jobs=1, settings=SETTINGS, checkpoint=tmp_path)
    f, = tmp_path.glob("*.npz")
    f.write_bytes(b"not a zip")
    b = run_conditions(world, conds, runs=1, seed=0, jobs=1, settings=SETTINGS, checkpoint=tmp_path)
    assert a["curves"]["primitive"][0].returns.tolist() == b["curves"]["primitive"][0].returns.tolist()


def test_polhom_run_resumes_with_the_same_results(tmp_path, capsys):
    from polhom_logic.cli import main
    cfg = tmp_path / "exp.toml"
    cfg.write_text('experiment = "E1"\nruns = 2\nsteps = 3000\nsource = "optimal"\nmax_states = 5\ntrajectories = 20\n'
                   'novel = ["e1_novel_two_rooms"]\nconditions = ["primitive", "general"]\n')
    out = tmp_path / "out"
    assert main(["run", "--config", str(cfg), "--out", str(out), "-q"]) == 0
    csv = (out / "results.csv").read_bytes()
    runs = sorted(p.name for p in (out / ".runs").glob("*.npz"))
    assert len(runs) == 4
    (out / "results.csv").unlink()
    assert main(["run", "--config", str(cfg), "--out", str(out), "-q"]) == 0
    capsys.readouterr()
    assert (out / "results.csv").read_bytes() == csv and sorted(p.name for p in (out / ".runs").glob("*.npz")) == runs
