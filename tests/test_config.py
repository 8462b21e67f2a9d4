"""Experiments configured from TOML files: every setting reaches the runner; bad files are one clear line."""

import json

import pytest

from polhom_logic.cli import main
from polhom_logic.exceptions import PolhomError
from polhom_logic.experiments import run_reuse
from polhom_logic.experiments.config import load_config

SMALL = """experiment = "E1"
runs = 2
steps = 3000
seed = 4
source = "optimal"
max_states = 8
trajectories = 40
epsilon = 0.0
grammar = "door"
conditions = ["primitive", "general"]
novel = ["e1_novel_two_rooms"]

[[training]]
world = "e1_two_rooms"
goals = [0]
"""


def test_a_config_runs_what_it_says(tmp_path, capsys):
    cfg = tmp_path / "exp.toml"
    cfg.write_text(SMALL)
    # on two processes (the pool started before the experiment is imported, the skill-free runs during the
    # abstraction) against the library's run in this one: the same runs
    assert main(["run", "--config", str(cfg), "--jobs", "2", "--no-progress", "--json", "--out", str(tmp_path / "a")]) == 0
    got = json.loads(capsys.readouterr().out)
    direct = run_reuse(tmp_path / "b", runs=2, steps=3000, seed=4, source="optimal", max_states=8, trajectories=40,
                       conditions=("primitive", "general"), novel=("e1_novel_two_rooms",),
                       training=(("e1_two_rooms", (0,)),), progress=False)
    assert got["runs"] == 2 and set(got["worlds"]["e1_novel_two_rooms"]) == {"primitive", "general", "_options"}
    assert got["worlds"] == json.loads(json.dumps(direct["worlds"]))
    # a flag given on the command line wins over the file
    assert main(["run", "--config", str(cfg), "--runs", "1", "--no-progress", "--json", "--out", str(tmp_path / "c")]) == 0
    assert json.loads(capsys.readouterr().out)["runs"] == 1


@pytest.mark.parametrize("text, message", [
    ('experiment = "E9"\n', r"experiment: expected one of E1, E2, E3, E4, E5, E6, got 'E9'"),
    ('experiment = "E1"\nrunz = 3\n', r"runz: not a setting of E1 \(known: .*runs.*\)"),
    ('experiment = "E1"\nruns = 0\n', r"runs: expected an integer from 1 to 10,000, got 0"),
    ('experiment = "E1"\nruns = true\n', r"runs: expected an integer"),
    ('experiment = "E1"\nepsilon = 1.5\n', r"epsilon: expected a number in \[0, 1\), got 1.5"),
    ('experiment = "E1"\nconditions = ["general", "general"]\n', r"conditions: expected a list of distinct conditions"),
    ('experiment = "E1"\nnovel = []\n', r"novel: expected a non-empty list of strings"),
    ('experiment = "E1"\n[[training]]\nworld = "w"\n', r"training: expected \[\[training\]\] tables"),
    ('experiment = "E4"\nruns = 3\n', r"runs: not a setting of E4"),
    ('experiment = "E1"\nq_init = "high"\n', r"q_init: expected a finite number, got 'high'"),
    ('experiment = "E3"\nq_init = nan\n', r"q_init: expected a finite number, got nan"),
    ('experiment = "E4"\nq_init = -25.0\n', r"q_init: not a setting of E4"),
    ('experiment = "E6"\noption_start = "bottom"\n', r"option_start: expected 'any' or 'top', got 'bottom'"),
    ('experiment = "E1"\noption_start = "top"\n', r"option_start: not a setting of E1"),
    ("experiment = \n", r"not valid TOML \(Invalid value \(at line 1, column 14\)\)"),
])
def test_bad_configs_name_the_file_and_the_key(tmp_path, text, message):
    cfg = tmp_path / "exp.toml"
    cfg.write_text(text)
    with pytest.raises(PolhomError, match=rf"^{tmp_path}/exp\.toml: {message}"):
        load_config(cfg)


def test_a_config_chooses_where_clean_rooms_options_start(tmp_path):
    cfg = tmp_path / "exp.toml"
    cfg.write_text('experiment = "E3"\noption_start = "top"\noption_q_init = -25.0\n')
    assert load_config(cfg) == ("E3", {"option_start": "top", "option_q_init": -25.0})


def test_config_and_experiment_must_agree(tmp_path, capsys):
    cfg = tmp_path / "exp.toml"
    cfg.write_text(SMALL)
    assert main(["run", "E4", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err == f"polhom: error: --config: {cfg} describes E1, not E4\n"
    assert main(["run", "--out", str(tmp_path / "o")]) == 2
    assert "expected an experiment (E1-E6) or --config FILE" in capsys.readouterr().err


def test_q_init_reaches_every_condition_s_learner(tmp_path, capsys):
    cfg = tmp_path / "exp.toml"
    cfg.write_text(SMALL)
    assert main(["run", "--config", str(cfg), "--q-init", "-25", "--no-progress", "--out", str(tmp_path / "a")]) == 0
    capsys.readouterr()
    got = json.loads((tmp_path / "a" / "results.json").read_text())
    assert got["learner"]["q_init"] == -25.0
    base = got["worlds"]["e1_novel_two_rooms"]
    direct = run_reuse(tmp_path / "b", runs=2, steps=3000, seed=4, source="optimal", max_states=8, trajectories=40,
                       conditions=("primitive", "general"), novel=("e1_novel_two_rooms",),
                       training=(("e1_two_rooms", (0,)),), progress=False, q_init=-25)
    assert base == json.loads(json.dumps(direct["worlds"]["e1_novel_two_rooms"]))
    zero = run_reuse(tmp_path / "c", runs=2, steps=3000, seed=4, source="optimal", max_states=8, trajectories=40,
                     conditions=("primitive", "general"), novel=("e1_novel_two_rooms",),
                     training=(("e1_two_rooms", (0,)),), progress=False)
    # the same seeds learn something else from another start: the setting is used, not only recorded
    assert zero["worlds"]["e1_novel_two_rooms"]["primitive"] != direct["worlds"]["e1_novel_two_rooms"]["primitive"]


@pytest.mark.parametrize("argv, message", [
    (["run", "E1", "--q-init", "inf"], "argument --q-init: expected an initial action value in [-1000000.0, 1000000.0], got 'inf'"),
    (["run", "E4", "--q-init", "-25"], "--q-init: E4 learns no new task (it is for E1-E3 and E6)"),
    (["run", "E1", "--learner", "thesis"], "--learner: E1 has one learner (the two regimes are E3's and E6's)"),
    (["run", "E5", "--option-q-init", "-25"], "--option-q-init: E5 learns no new task (it is for E1-E3 and E6)"),
    (["run", "E3", "--learner", "dyna"], "argument --learner: invalid choice: 'dyna' (choose from"),
    (["run", "E1", "--option-start", "top"], "--option-start: E1's skill is not chosen this way (the choice is E3's and "
                                             "E6's; E1 and E2 reuse the whole lattice)"),
    (["run", "E6", "--option-start", "bottom"], "argument --option-start: invalid choice: 'bottom' (choose from"),
])
def test_bad_q_init_is_one_line(tmp_path, capsys, argv, message):
    assert main(argv + ["--out", str(tmp_path / "o")]) == 2
    assert message in capsys.readouterr().err


def test_q_init_checked_before_any_work(tmp_path):
    from polhom_logic.experiments import run_clean
    with pytest.raises(PolhomError, match=r"^q_init: expected a finite number, got True$"):
        run_clean(tmp_path / "o", q_init=True, progress=False)
    with pytest.raises(PolhomError, match=r"^learner: expected one of 'strong', 'thesis', got 'dyna'$"):
        run_clean(tmp_path / "o", learner="dyna", progress=False)
    with pytest.raises(PolhomError, match=r"^option_q_init: expected a finite number, got True$"):
        run_clean(tmp_path / "o", option_q_init=True, progress=False)
    with pytest.raises(PolhomError, match=r"^option_start: expected 'any' or 'top', got 'bottom'$"):
        run_clean(tmp_path / "o", option_start="bottom", progress=False)
    assert not (tmp_path / "o").exists()


def test_option_q_init_changes_only_the_conditions_with_options(tmp_path):
    """The options' own initial value: primitive-only is the same learner (the same curves), the skill's is not;
    the setting is recorded with the learner's."""
    from polhom_logic.experiments import run_reuse
    kw = dict(runs=2, steps=3000, seed=4, source="optimal", max_states=8, trajectories=40, conditions=("primitive", "general"),
              novel=("e1_novel_two_rooms",), training=(("e1_two_rooms", (0,)),), progress=False)
    base = run_reuse(tmp_path / "a", **kw)
    floor = run_reuse(tmp_path / "b", option_q_init=-25, **kw)
    assert "option_q_init" not in base["learner"] and floor["learner"]["option_q_init"] == -25.0
    a, b = base["worlds"]["e1_novel_two_rooms"], floor["worlds"]["e1_novel_two_rooms"]
    assert a["primitive"] == b["primitive"] and a["general"] != b["general"]


def test_the_thesis_learner_reaches_every_condition_of_clean_rooms(tmp_path):
    """run_clean(learner="thesis"): recorded, used (the same seed calls the options another number of times than
    under the strong learner), and the random-options control is the fourth condition."""
    from polhom_logic.experiments import run_clean
    kw = dict(runs=1, steps=3000, source="optimal", max_states=3, trajectories=10, progress=False,
              door_training=(("e1_two_rooms", (0,)),))
    thesis = run_clean(tmp_path / "t", learner="thesis", **kw)
    strong = run_clean(tmp_path / "s", **kw)
    assert thesis["regime"] == "thesis" and strong["regime"] == "strong"
    assert thesis["learner"]["exploration"] == "boltzmann" and thesis["learner"]["omega"] == 1.0
    assert "exploration" not in strong["learner"] and strong["learner"]["backup"] == "model"
    a, b = thesis["worlds"]["e3_clean_rooms"], strong["worlds"]["e3_clean_rooms"]
    assert sorted(c for c in a if not c.startswith("_")) == ["general", "naive", "primitive", "random"]
    assert set(thesis["option_lengths"]) == {"general", "random"}
    assert all(a[c]["option_calls_mean"] != b[c]["option_calls_mean"] for c in ("general", "random"))


def test_clean_rooms_with_options_started_at_the_lattices_top_node(tmp_path):
    """run_clean(option_start="top"): the skill written is the safe lattice, verified; its options start only where
    the top node decides (fewer starts than where any node does) and the setting is recorded. The primitive-only
    condition is the same learner either way."""
    from polhom_logic.abstraction import load_skill
    from polhom_logic.domain import CleanRooms, GridWorld, load_map
    from polhom_logic.experiments import run_clean
    from polhom_logic.reuse import general_options
    kw = dict(runs=1, steps=3000, source="optimal", max_states=6, trajectories=20, progress=False,
              door_training=(("e1_two_rooms", (0,)), ("e1_four_rooms", (0,))))
    top = run_clean(tmp_path / "top", option_start="top", option_q_init=-25, **kw)
    shipped = run_clean(tmp_path / "any", **kw)
    assert top["option_start"] == "top" and shipped["option_start"] == "any"
    assert top["general_policies"]["reach_door"]["verified"]
    assert top["general_policies"]["reach_door"]["stopped"].startswith("lattice of ")
    skill = load_skill(tmp_path / "top" / "general" / "reach_door.json")
    assert skill.levels                                   # a lattice: nodes below the top
    world = GridWorld(load_map("e3_clean_rooms"), CleanRooms(colours=("blue", "red")), stochastic=True)
    starts = [int(o.available.sum()) for o in general_options(skill, world, start="top")]
    anywhere = [int(o.available.sum()) for o in general_options(skill, world)]
    assert all(s <= a for s, a in zip(starts, anywhere)) and sum(starts) < sum(anywhere)
    a, b = top["worlds"]["e3_clean_rooms"], shipped["worlds"]["e3_clean_rooms"]
    assert a["primitive"] == b["primitive"] and a["general"] != b["general"]
