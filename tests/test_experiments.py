"""The experiments as commands: outputs, the facts they must show, determinism."""

import json

import pytest

from polhom_logic.cli import main
from polhom_logic.experiments import run_clean, run_reuse, run_task_types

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


def test_run_rejects_bad_jobs(tmp_path, capsys):
    assert main(["run", "E4", "--out", str(tmp_path), "--jobs", "0"]) == 2
    assert capsys.readouterr().err.strip() == ("polhom run: error: argument --jobs: expected a number of processes "
                                               "(an integer from 1 to 1,024), got 0 (see polhom run --help)")


QUICK = dict(seed=1, source="optimal", progress=False, max_states=15, trajectories=50)


def test_e1_smoke_is_the_same_whatever_jobs(tmp_path):
    small = {**QUICK, "max_states": 6}          # a small lattice: what is compared is the runs' determinism
    a = run_reuse(tmp_path / "a", runs=2, steps=3000, jobs=1, novel=("e1_novel_two_rooms",), **small)
    b = run_reuse(tmp_path / "b", runs=2, steps=3000, jobs=2, novel=("e1_novel_two_rooms",), **small)
    assert a["worlds"] == b["worlds"]
    w = a["worlds"]["e1_novel_two_rooms"]
    assert set(w) == {"primitive", "general", "general_bound", "naive", "_options"}
    for c in ("primitive", "general", "naive"):
        assert {"steps_to_90", "steps_to_99", "auc", "final_return"} <= set(w[c])
    out = tmp_path / "a"
    assert (out / "curves_e1_novel_two_rooms.png").stat().st_size > 0 and (out / "results.md").exists()
    import csv
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [(r["world"], r["condition"]) for r in rows] == [("e1_novel_two_rooms", c) for c in ("primitive", "general", "general_bound", "naive")]
    assert float(rows[0]["optimal_return"]) == pytest.approx(w["primitive"]["optimal_return"]) and rows[0]["steps_to_90_ratio"] == ""
    for suffix in (".json", "_rules.txt", "_rules.md", "_rules.tex", "_regions.png"):
        assert (out / "general" / f"reach_door{suffix}").exists()


def test_e2_smoke(tmp_path):
    r = run_reuse(tmp_path, stochastic=True, runs=1, steps=2000, novel=("e1_novel_two_rooms",), **{**QUICK, "max_states": 5})
    assert r["experiment"] == "E2" and r["epsilon"] == 0.2 and r["general_policy"]["verified"]


@pytest.mark.parametrize("experiment", ["E3", "E6"])
def test_clean_rooms_smoke(tmp_path, experiment):
    r = run_clean(tmp_path, experiment=experiment, runs=1, steps=2000, door_training=(("e1_two_rooms", (0,)),),
                  object_training=("e6_objects_two_rooms",), **{**QUICK, "max_states": 6})
    (world, conds), = r["worlds"].items()
    assert world == ("e3_clean_rooms" if experiment == "E3" else "e6_two_floors")
    assert {"primitive", "general", "naive"} <= set(conds)
    assert json.loads((tmp_path / "results.json").read_text())["experiment"] == experiment


def test_cli_run_e1_prints_its_table(tmp_path, capsys):
    cfg = tmp_path / "quick.toml"
    cfg.write_text('experiment = "E1"\nmax_states = 10\ntrajectories = 50\n')      # a small lattice: a quick run
    assert main(["run", "e1", "--config", str(cfg), "--runs", "1", "--steps", "2000", "--source", "optimal", "--no-progress",
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"E1: {tmp_path}/results.json") and "| e1_novel_four_rooms | naive |" in out
    assert json.loads((tmp_path / "results.json").read_text())["runs"] == 1
    _check_report(tmp_path, capsys)


def _check_report(folder, capsys):
    """Issue 35: `polhom report` on a run's folder is one self-contained page with every figure of the run."""
    import html.parser
    import shutil
    import subprocess
    assert (folder / "command.txt").read_text().startswith("polhom run e1 --config ")
    assert main(["report", str(folder)]) == 0
    assert capsys.readouterr().out.strip() == f"report: {folder}/report.html"
    page = (folder / "report.html").read_text()

    class Tags(html.parser.HTMLParser):
        def __init__(self):
            super().__init__()
            self.open, self.seen, self.sources = [], [], []

        def handle_starttag(self, tag, attrs):
            self.seen.append(tag)
            self.sources += [v for k, v in attrs if k in ("src", "href")]
            if tag not in ("meta", "img", "br"):
                self.open.append(tag)

        def handle_endtag(self, tag):
            assert self.open and self.open.pop() == tag, f"unbalanced </{tag}>"
    t = Tags()
    t.feed(page)
    assert t.open == []
    pngs = sorted(folder.rglob("*.png"))
    assert len(pngs) >= 4 and t.seen.count("img") == len(pngs)            # the 3 worlds' curves, the regions
    assert all(s.startswith("data:image/png;base64,") for s in t.sources)  # nothing fetched
    assert t.seen.count("table") >= 3 and "polhom run e1 --config" in page and "node top" in page
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        return
    shot = folder / "shot.png"
    subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--window-size=1200,1600",
                    f"--screenshot={shot}", (folder / "report.html").as_uri()], capture_output=True, timeout=120)
    pytest.importorskip("matplotlib")
    from matplotlib.image import imread
    pixels = imread(shot)
    assert pixels.std() > 0.05                                            # not a blank page


def test_the_general_policy_speeds_up_learning_in_a_novel_world(tmp_path):
    """Not just keys: with the general REACH DOOR lattice the novel two-room task reaches 90% of optimal sooner."""
    r = run_reuse(tmp_path, runs=4, steps=80_000, novel=("e1_novel_two_rooms",), source="optimal", seed=0, progress=False,
                  max_states=80, conditions=("primitive", "general"))       # 80 abstract states per lattice node
    w = r["worlds"]["e1_novel_two_rooms"]
    assert w["primitive"]["steps_to_90"]["reached"] == w["general"]["steps_to_90"]["reached"] == 4
    assert w["general"]["steps_to_90_ratio"] < 0.5        # 0.33 here; 0.32 over 30 runs with the whole lattice (docs/results.md)


def test_jobs_is_bounded_by_the_work(monkeypatch):
    # issue 31: `polhom run E1 --runs 1 --jobs 12` started 8 processes for 3 chunks of work
    from joblib.externals import loky

    from polhom_logic import _parallel
    from polhom_logic.experiments import common
    monkeypatch.setattr(_parallel, "_pool_size", 0)       # no pool kept from an earlier test
    asked = []
    real = loky.get_reusable_executor

    def spy(**kwargs):
        asked.append(kwargs["max_workers"])
        return real(**kwargs)
    monkeypatch.setattr(loky, "get_reusable_executor", spy)
    assert list(common.parallel_map(abs, [(-1,), (-2,), (-3,)], jobs=12)) == [1, 2, 3]
    assert asked == [3]                       # three tasks: three processes, not twelve


def test_clean_rooms_offers_pick_and_drop_only_where_their_job_is_at_hand():
    """Issue 36: E6 offered a PICK option where its object was already in the trash (rules read positions only), so
    it could not arrive from 1,758 of its 3,750 starts; E3/E6 now build them as the CLEAN ROOMS second level does."""
    import numpy as np
    from polhom_logic.datasets import load_chores_skills
    from polhom_logic.domain import DISPOSED, HELD, LYING, CleanRooms, GridWorld, load_map
    from polhom_logic.experiments.clean import SKILL_GRAMMARS, offered_options
    from polhom_logic.reuse import bindings, general_options, run_option
    assert SKILL_GRAMMARS == {"reach_door": "door", "pick_object": "fetch", "drop_object": "fetch"}
    world = GridWorld(load_map("e6_two_floors"), CleanRooms(), stochastic=False)
    status = np.array([st for *_, st in world.states])
    skills = load_chores_skills()
    held = (status == HELD).any(axis=1)
    for name, kind in (("pick_object", "object"), ("drop_object", "trash")):
        raw = general_options(skills[name], world, name=name, kind=kind)
        for o, r, b in zip(offered_options(skills[name], world, name=name, kind=kind), raw, bindings(world, kind)):
            at_hand = (~held & (status[:, b["index"]] == LYING)) if kind == "object" else held
            assert o.available.any() and not (o.available & ~at_hand).any()
            if kind == "object":      # a PICK rule alone holds where its object is in the trash (DROP's read HOLD)
                assert (r.available & ~at_hand).any()
            assert (o.action[~o.available] == -1).all() and (o.action[o.available] == r.action[o.available]).all()
    pick = general_options(skills["pick_object"], world, name="p", kind="object")[0]
    gone = [int(s) for s in np.flatnonzero(pick.available & ~pick.arrived) if status[s, 0] == DISPOSED][:5]
    assert gone and not any(pick.arrived[run_option(world, pick, s, 0.99)[0]] for s in gone)   # nothing to pick there
