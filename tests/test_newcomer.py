"""The newcomer's path: each break a first walk through the README and the docs met, pinned by a test named after it."""

import json
import re
from pathlib import Path

import pytest

from polhom_logic.cli import FLAGS, build_parser, cli_words, main
from polhom_logic.domain import GridWorld, ReachDoor
from polhom_logic.policy import learn_policy, save_policy

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def policy_files(tmp_path_factory):
    """A stochastic and a deterministic REACH DOOR policy of e1_two_rooms, as ``polhom learn`` writes them."""
    folder = tmp_path_factory.mktemp("policies")
    out = {}
    for stochastic in (True, False):
        world = GridWorld("e1_two_rooms", ReachDoor(goal=0), stochastic=stochastic)
        graph, _ = learn_policy(world, policy_id=world.policy_id)
        out[stochastic] = str(folder / f"{world.policy_id}.json")
        save_policy(graph, out[stochastic])
    return out


def test_abstracting_one_stochastic_policy_names_epsilon_instead_of_a_traceback(policy_files, tmp_path, capsys):
    assert main(["abstract", policy_files[True], "--out", str(tmp_path / "s.json")]) == 0
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "rule precision n/a" in out
    assert err == ("polhom: the general policy covers no state beyond the goal: the policies are stochastic, and an "
                   "exact homomorphism (--epsilon 0) groups states only where their outcome probabilities agree exactly; "
                   "an approximate one allows for the slips, e.g. --epsilon 0.2 (the thesis' 80/20 dynamics)\n")


def test_a_stochastic_and_a_deterministic_policy_together_warn_that_the_top_covers_nothing(policy_files, tmp_path, capsys):
    assert main(["abstract", policy_files[True], policy_files[False], "--no-lattice", "--score", "coverage",
                 "--out", str(tmp_path / "s.json")]) == 0
    err = capsys.readouterr().err
    assert err == ("polhom: the general policy of all 2 policies covers no state beyond the goal: "
                   "e1_two_rooms_door0_stochastic is stochastic and e1_two_rooms_door0 deterministic, and no abstract "
                   "state maps both kinds; abstract each kind on its own\n")


def test_inspect_an_unknown_node_prints_nothing_before_the_error(policy_files, tmp_path, capsys):
    skill = tmp_path / "d.json"
    assert main(["abstract", policy_files[False], "--max-states", "3", "--out", str(skill)]) == 0
    capsys.readouterr()
    assert main(["inspect", str(skill), "--node", "n99"]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err == "polhom: error: --node: expected 'top' or a node of the lattice (it has none), got 'n99'\n"


def test_cli_errors_name_flags_not_python_parameters(policy_files, tmp_path, capsys):
    doc = json.loads(Path(policy_files[False]).read_text())
    doc["graph"]["converged"] = False
    unconverged = tmp_path / "unconverged.json"
    unconverged.write_text(json.dumps(doc))
    assert main(["abstract", str(unconverged), "--out", str(tmp_path / "s.json")]) == 2
    err = capsys.readouterr().err
    assert "or give --allow-unconverged to use it anyway" in err and "allow_unconverged" not in err
    skill = tmp_path / "skill.json"
    assert main(["abstract", policy_files[False], "--max-states", "2", "--out", str(skill)]) == 0
    store = tmp_path / "store"
    assert main(["skills", "add", str(store), str(skill)]) == 0
    capsys.readouterr()
    assert main(["skills", "add", str(store), str(skill)]) == 2
    assert capsys.readouterr().err.endswith("a skill called 'skill' is stored already (give --replace to overwrite it)\n")


def _flags_of(parser) -> set[str]:
    out = set()
    for action in parser._actions:
        out.update(s for s in action.option_strings if s.startswith("--"))
        if isinstance(action.choices, dict):           # sub-commands
            for sub in action.choices.values():
                out |= _flags_of(sub)
    return out


def test_every_parameter_a_library_message_names_reads_as_its_cli_flag():
    flags = _flags_of(build_parser())
    named = set()
    for path in (ROOT / "polhom_logic").rglob("*.py"):
        named |= set(re.findall(r"pass ([a-z_]+)=", path.read_text()))
    assert {"allow_unconverged", "replace"} <= named
    for name in named:
        flag = "--" + name.replace("_", "-")
        if flag in flags:                    # a parameter the CLI sets: its messages must say the flag
            assert FLAGS.get(name) == flag, name
    assert all(f in flags for f in FLAGS.values())
    assert cli_words("pass force=True (cost grows)") == "pass force=True (cost grows)"      # no such flag: kept


def test_loudness_flags_work_after_the_subcommand_too(tmp_path, capsys):
    assert main(["learn", "e1_two_rooms", "--steps", "2000", "--out", str(tmp_path), "-q"]) == 0
    assert capsys.readouterr().err == ""
    assert main(["learn", "e1_two_rooms", "--out", str(tmp_path), "-v"]) == 0
    err = capsys.readouterr().err
    assert err.startswith("polhom: learning e1_two_rooms_door0 on e1_two_rooms by Q-learning, seed 0")
    assert "polhom: q-learning: optimal after " in err
    assert main(["-v", "worlds", "-q"]) == 2
    assert capsys.readouterr().err == "polhom: error: -v/--verbose, -q/--quiet: give one of them, not both\n"


def test_an_unknown_flag_is_reported_before_a_missing_required_one(capsys):
    assert main(["learn", "e1_two_rooms", "--goal", "0", "--bogus"]) == 2
    assert capsys.readouterr().err == "polhom learn: error: unrecognized arguments: --bogus (see polhom learn --help)\n"
    assert main(["learn", "e1_two_rooms", "--goal", "0"]) == 2
    assert "the following arguments are required: --out" in capsys.readouterr().err
    assert main(["reuse", "s.json", "m.map", "--q-init", "-25"]) == 2          # a negative value is no flag
    assert "the following arguments are required: --out" in capsys.readouterr().err


def test_learn_prints_the_tolerance_its_optimal_is_judged_by(tmp_path, capsys):
    assert main(["learn", "e1_two_rooms", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert re.search(r"value gap \S+ ≤ tolerance 1e-06: optimal$", out.strip())


CONFIG = """experiment = "E1"
runs = 1
steps = 2000
novel = ["e1_novel_two_rooms", "maps/my_house.map"]

[[training]]
world = "e1_two_rooms"
goals = [0]
"""


def test_config_files_are_checked_whole_with_paths_relative_to_the_file_before_any_work(tmp_path, monkeypatch, capsys):
    from polhom_logic.experiments.config import load_config
    folder = tmp_path / "exp"
    folder.mkdir()
    (folder / "exp.toml").write_text(CONFIG)
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--config", "exp/exp.toml", "--out", "out"]) == 2
    assert capsys.readouterr().err == ("polhom: error: exp/exp.toml: novel[1]: exp/maps/my_house.map: cannot read map "
                                       "file (No such file or directory)\n")
    assert not (tmp_path / "out").exists()
    (folder / "maps").mkdir()
    assert main(["generate", "--seed", "3", "--out", "exp/maps/my_house.map"]) == 0
    name, kwargs = load_config(folder / "exp.toml")
    assert kwargs["novel"] == ("e1_novel_two_rooms", str(folder / "maps" / "my_house.map"))
    (folder / "exp.toml").write_text(CONFIG.replace("goals = [0]", "goals = [0, 4]"))
    assert main(["run", "--config", "exp/exp.toml", "--out", "out"]) == 2
    assert capsys.readouterr().err == ("polhom: error: exp/exp.toml: training[0].goals: world 'e1_two_rooms' has "
                                       "doors 0..0, got 4\n")
    (folder / "exp.toml").write_text('grammar = "mine.grammar"\n' + CONFIG)
    assert main(["run", "--config", "exp/exp.toml", "--out", "out"]) == 2
    assert capsys.readouterr().err.startswith("polhom: error: exp/exp.toml: grammar: exp/mine.grammar: cannot read")


@pytest.mark.parametrize("argv", [["grammar", "check", "grammar/chores.grammar"],
                                  ["grammar", "check", "chores", "--world", "e6_two_floors"]])
def test_grammar_check_of_the_chores_grammar_reads_clean_rooms_subgoals(argv, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "on the 27724 states of e6_two_floors: 8 distinct expressions" in out and out.rstrip().endswith("8 features")


def test_features_of_the_thesis_state_show_fada_and_the_documented_count(capsys):
    assert main(["features", "--state", "6,5,0", "--goal", "8,8", "--world", "e1_two_rooms", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    names = {f["name"]: f["value"] for f in r["features"]}
    assert len(names) == 29 and names["FADA"] is False and names["IGR"] is True
    assert (names["DTF"], names["DTR"], names["ADFG"]) == (2, 3, 5)
    assert main(["features", "--state", "6,5,0", "--goal", "8,8"]) == 2
    assert capsys.readouterr().err == (
        "polhom: error: --goal: (8, 8) on floor 0 is a wall of world 'e1_four_rooms' (the grammar's default world); "
        "give a free cell or door of it, or give --world WORLD (it is a door of e1_two_rooms, e4_types_open, e4_types_pillars)\n")


def test_a_policy_graph_is_named_by_its_world_and_task_not_its_list_position():
    from polhom_logic.abstraction import prepare
    from polhom_logic.learning import value_iteration
    from polhom_logic.policy import policy_graph
    graphs = [policy_graph(w, value_iteration(w).q) for w in
              (GridWorld("e1_four_rooms", ReachDoor(goal=k)) for k in (1, 0, 0))]
    assert [g.graph["policy_id"] for g in graphs] == ["e1_four_rooms_door1", "e1_four_rooms_door0", "e1_four_rooms_door0"]
    assert [b.name for b in prepare(graphs)] == ["e1_four_rooms_door1", "e1_four_rooms_door0", "e1_four_rooms_door0#2"]


def test_rules_induce_names_actions_as_everywhere_and_thresholds_by_the_grammars_names(tmp_path, capsys):
    from polhom_logic.datasets import load_reach_door_policies
    pol = tmp_path / "p.json"
    save_policy(load_reach_door_policies()[0], pol)
    assert main(["rules", "induce", str(pol), "--out", str(tmp_path / "r.json")]) == 0
    out = capsys.readouterr().out
    assert [line.split(" ")[0] for line in out.splitlines()[:-1]] == ["FORWARD", "TURN-LEFT", "TURN-RIGHT"]
    assert "DTB ≤ -1" not in out and "DTL ≥ 1" not in out
    assert main(["rules", "export", str(tmp_path / "r.json"), "--format", "python"]) == 0
    assert re.findall(r"^def (\w+)\(f\)", capsys.readouterr().out, re.M) == ["FORWARD", "TURN_LEFT", "TURN_RIGHT"]


def test_a_nonnegative_feature_bounded_at_zero_reads_as_an_equality():
    from polhom_logic.datasets import load_reach_door_skill
    from polhom_logic.rules import Literal
    from polhom_logic.rules.simplify import name_literals
    features = load_reach_door_skill().ruleset.features
    lits = [Literal("ADFG", "<=", 0, True), Literal("|DTR|", "<=", 0.5, True), Literal("DTR", "<=", 0, True)]
    assert [str(x) for x in name_literals(lits, features)] == ["ADFG = 0", "|DTR| = 0", "DTR ≤ 0"]


def test_reports_count_in_words_not_1_policies(policy_files, tmp_path, capsys):
    assert main(["abstract", policy_files[False], "--max-states", "1", "--out", str(tmp_path / "one.json")]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{tmp_path / 'one.json'}: 1 abstract state in ")
    store = tmp_path / "store"
    assert main(["skills", "add", str(store), str(tmp_path / "one.json")]) == 0
    capsys.readouterr()
    assert main(["skills", "list", str(store)]) == 0
    assert "from 1 policy" in capsys.readouterr().out
    assert main(["generate", "--seed", "0", "--out", str(tmp_path / "g.map")]) == 0
    assert ", 1 floor, " in capsys.readouterr().out


def test_verify_names_states_by_their_attributes_and_says_what_it_counts(policy_files, tmp_path, capsys):
    from polhom_logic.datasets import load_reach_door_policies
    pols = []
    for g in load_reach_door_policies():
        pols.append(str(tmp_path / f"{g.graph['policy_id']}.json"))
        save_policy(g, pols[-1])
    skill = tmp_path / "s.json"
    assert main(["abstract", *pols, "--max-states", "6", "--out", str(skill)]) == 0
    capsys.readouterr()
    assert main(["verify", str(skill), *pols]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^OK: \d+ mapped states checked over 3 lattice nodes \(a state counts once per node that maps it\)",
                     out, re.M)
    doc = json.loads(skill.read_text())
    doc["states"][1]["action"] = "TURN-LEFT" if doc["states"][1]["action"] != "TURN-LEFT" else "FORWARD"
    skill.write_text(json.dumps(doc))
    assert main(["verify", str(skill), *pols]) == 1
    first = capsys.readouterr().out.splitlines()[0]
    assert re.match(r"C1 \[node top, policy open_door\d, state \d+ \(x \d+, y \d+, o \d, floor 0\), abstract state S1\]", first)


def test_the_ascii_export_is_ascii_feature_names_included(capsys, tmp_path):
    from polhom_logic.abstraction import save_skill
    from polhom_logic.datasets import load_reach_door_skill
    skill = tmp_path / "s.json"
    save_skill(load_reach_door_skill(), skill)
    assert main(["rules", "export", str(skill), "--format", "ascii"]) == 0
    out = capsys.readouterr().out
    assert out.isascii() and " and " in out and "(BF and AFHG)" in out


def test_show_letters_objects_apart_from_numbered_doors_with_a_legend(capsys):
    assert main(["show", "e6_two_floors"]) == 0
    out = capsys.readouterr().out
    assert "#......#..a....#" in out and "#......0.......#" in out
    assert "legend: 0-9 doors (then A-Z), a-z objects, T trash can, ^ v stairways up/down, # wall" in out
    assert "object 0 (a): (10, 10) floor 0 blue" in out


def test_inspect_trajectory_shows_the_action_taken(policy_files, tmp_path, capsys):
    skill = tmp_path / "s.json"
    assert main(["abstract", policy_files[False], "--max-states", "8", "--out", str(skill)]) == 0
    capsys.readouterr()
    assert main(["inspect", str(skill), "--trajectory", policy_files[False], "--start", "8,5,1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["state", "action", "abstract", "rule"]
    assert [line.split()[3] for line in lines[1:]] == ["FORWARD", "FORWARD", "FORWARD", "-"]
    assert lines[-1].split()[4] == "goal"


def test_rules_induce_on_a_pick_policy_takes_the_fetch_grammar_and_says_so(tmp_path, capsys):
    """PICK and DROP policy files take the grammar every experiment's PICK and DROP skills are abstracted with."""
    assert main(["learn", "e6_objects_four_rooms", "--task", "pick_object", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    pol = str(tmp_path / "e6_objects_four_rooms_pick0.json")
    assert main(["rules", "induce", pol, "--out", str(tmp_path / "r.json"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["grammar"] == "fetch"
    assert main(["rules", "induce", pol, "--out", str(tmp_path / "r.json")]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == (f"wrote {tmp_path / 'r.json'}: grammar fetch "
                                                        "(for the pick_object task; --grammar to choose)")
    assert main(["rules", "induce", pol, "--grammar", "object", "--out", str(tmp_path / "r.json"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["grammar"] == "object"


def test_abstract_without_a_grammar_for_a_foreign_task_asks_for_one(tmp_path, capsys):
    import numpy as np
    from polhom_logic.domain import TabularMDP
    nxt = np.array([[max(s - 1, 0), min(s + 1, 9)] for s in range(10)])
    shop = TabularMDP.from_arrays(nxt, reward=-1.0, attributes={"stock": np.arange(10)}, name="shop")
    graph, _ = learn_policy(shop.with_goal({"stock": 3}))
    save_policy(graph, tmp_path / "p.json")
    assert main(["abstract", str(tmp_path / "p.json"), "--out", str(tmp_path / "s.json")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("polhom: error: --grammar: no shipped grammar is the default for "
                          "policies of task reach; give --grammar (a .grammar file, or one of ")
    assert err.endswith("); polhom grammar init POLICY... --out FILE writes a starting one from the policies' attributes\n")
    assert main(["grammar", "init", str(tmp_path / "p.json"), "--out", str(tmp_path / "shop.grammar")]) == 0
    capsys.readouterr()
    assert main(["abstract", str(tmp_path / "p.json"), "--grammar", str(tmp_path / "shop.grammar"),
                 "--out", str(tmp_path / "s.json")]) == 0


def test_the_region_plot_counts_states_as_the_cli_does_and_names_each_panels_node():
    pytest.importorskip("matplotlib")
    from polhom_logic.datasets import load_reach_door_lattice
    from polhom_logic.plots import plot_lattice_regions, plot_regions
    gp = load_reach_door_lattice()
    cov = gp.coverage()
    titles = [ax.get_title() for ax in plot_regions(gp).axes]
    assert titles == [f"{c['policy']}\n{c['mapped']} of {c['live_states']} states ({100 * c['share']:.1f}%)" for c in cov]
    titles = [ax.get_title().split(":")[0] for ax in plot_lattice_regions(gp).axes]
    assert titles == ["level 0, node top", "level 0, node top", "level 1, node n1", "level 1, node n2"]


def test_verify_transfer_measures_a_skill_on_policies_of_another_world(policy_files, tmp_path, capsys):
    from polhom_logic.abstraction import transfer_agreement
    from polhom_logic.datasets import load_reach_door_skill
    skill = tmp_path / "s.json"
    from polhom_logic.abstraction import save_skill
    save_skill(load_reach_door_skill(), skill)
    assert main(["verify", str(skill), policy_files[False]]) == 2          # not the skill's own: refused
    assert "not the skill's" in capsys.readouterr().err
    assert main(["verify", str(skill), policy_files[False], "--transfer", "--json"]) == 0
    row, = json.loads(capsys.readouterr().out)
    expect, = transfer_agreement(load_reach_door_skill(), [policy_files[False]])
    assert row == expect and row["policy"] == "e1_two_rooms_door0" and row["live_states"] == 832
    assert 0 < row["decided"] <= 832 and 0 <= row["agree"] <= row["decided"]
    assert main(["verify", str(skill), policy_files[False], "--transfer", "--epsilon", "0.1"]) == 2
    assert "--epsilon: only for checking the skill's own policies" in capsys.readouterr().err


def test_transfer_agreement_against_a_brute_force_count(policy_files):
    from polhom_logic.abstraction import prepare, transfer_agreement
    from polhom_logic.datasets import load_reach_door_skill
    gp = load_reach_door_skill()
    base, = prepare([policy_files[False]])
    row, = transfer_agreement(gp, [base])
    decided = agree = 0
    for s in range(base.n_states):
        if base.terminal[s] or base.goal[s]:
            continue
        obs = {k: v[s:s + 1] for k, v in base.observations.items()}
        act = gp.actions(obs)[0]
        if act is not None:
            decided += 1
            agree += act in base.actions[s]
    assert (row["decided"], row["agree"]) == (decided, agree)


def test_reuse_takes_a_store_and_a_skill_name(tmp_path, capsys):
    from polhom_logic.abstraction import save_skill
    from polhom_logic.datasets import load_reach_door_skill
    save_skill(load_reach_door_skill(), tmp_path / "door.json")
    store = str(tmp_path / "store")
    assert main(["skills", "add", store, str(tmp_path / "door.json")]) == 0
    assert main(["reuse", "--store", store, "nope", "e4_types_open", "--out", str(tmp_path / "r")]) == 2
    assert capsys.readouterr().err.endswith("no skill called 'nope' (stored: door)\n")
    assert main(["reuse", "--store", store, "door", "e4_types_open", "--runs", "1", "--steps", "2000",
                 "--conditions", "general", "--out", str(tmp_path / "r"), "--json", "-q"]) == 0
    assert "e4_types_open" in json.loads(capsys.readouterr().out)


def test_plot_compares_curve_files_of_one_task(tmp_path, capsys):
    import numpy as np
    from polhom_logic.reuse import Curve, save_curves
    steps = np.array([1000.0, 2000.0, 3000.0])
    a = {"primitive": [Curve(steps, np.array([0.0, 50.0, 95.0]), 100.0, -25.0)] * 2,
         "general": [Curve(steps, np.array([95.0, 99.5, 100.0]), 100.0, -25.0)] * 2}
    save_curves(tmp_path / "seed0.npz", a)
    save_curves(tmp_path / "seed1.npz", {"primitive": [Curve(steps, np.array([0.0, 0.0, 0.0]), 100.0, -25.0)]})
    assert main(["plot", str(tmp_path / "seed0.npz"), str(tmp_path / "seed1.npz"), "--json"]) == 0
    rows = {r["curves"]: r for r in json.loads(capsys.readouterr().out)}
    assert rows["seed0: general"]["steps_to_90"] == 1000.0 and rows["seed0: general"]["reached_99"] == 2
    assert rows["seed0: primitive"]["steps_to_90"] == 3000.0 and rows["seed1: primitive"]["reached_90"] == 0
    assert main(["plot", str(tmp_path / "seed1.npz")]) == 0
    # issue 35: a run that never reached the level counts at its last evaluation, so the mean is a lower bound
    assert capsys.readouterr().out.splitlines()[1].split() == ["primitive", "≥", "3,000", "0/1", "≥", "3,000",
                                                              "0/1", "0.200"]
    save_curves(tmp_path / "other.npz", {"primitive": [Curve(steps, np.zeros(3), 50.0, -25.0)]})
    assert main(["plot", str(tmp_path / "seed1.npz"), str(tmp_path / "other.npz")]) == 2
    assert "the files are of different tasks" in capsys.readouterr().err
    np.savez(tmp_path / "old.npz", primitive_steps=steps, primitive_returns=np.zeros((1, 3)))
    assert main(["plot", str(tmp_path / "old.npz")]) == 2
    assert "no optimal return in the file" in capsys.readouterr().err


def test_abstract_reports_its_progress_with_v(tmp_path, capsys):
    from polhom_logic.datasets import load_reach_door_policies
    pols = []
    for g in load_reach_door_policies():
        pols.append(str(tmp_path / f"{g.graph['policy_id']}.json"))
        save_policy(g, pols[-1])
    assert main(["abstract", *pols, "--max-states", "25", "--out", str(tmp_path / "s.json"), "-v"]) == 0
    captured = capsys.readouterr()
    err = captured.err
    # issue 34: the report states how many nodes the lattice kept of how many searches
    assert re.search(r"^  lattice: 3 nodes kept of 3 searches \(the top, 0 policy subsets, 2 single policies\)$",
                     captured.out, flags=re.M), captured.out
    assert "polhom:   10 abstract states so far over 2 policies (" in err
    assert "polhom: lattice node n1 (level 1): searching over open_door0" in err


def test_the_readme_lists_every_export_format():
    from polhom_logic.rules import FORMATS
    readme = (ROOT / "README.md").read_text()
    row = next(line for line in readme.splitlines() if "polhom rules export" in line)
    assert re.search(r"--format ([a-z\\|]+)", row)[1].split("\\|") == list(FORMATS)


def test_score_coverage_says_it_builds_no_lattice(tmp_path, capsys):
    from polhom_logic.datasets import load_reach_door_policies
    pols = []
    for g in load_reach_door_policies():
        pols.append(str(tmp_path / f"{g.graph['policy_id']}.json"))
        save_policy(g, pols[-1])
    assert main(["abstract", *pols, "--max-states", "4", "--score", "coverage", "--out", str(tmp_path / "s.json")]) == 0
    assert "  no lattice: --score coverage gives one general policy (a lattice keeps its nodes by utility)" in \
        capsys.readouterr().out.splitlines()


def test_python_dash_m_runs_the_command():
    import subprocess
    import sys
    run = subprocess.run([sys.executable, "-m", "polhom_logic.cli", "worlds", "--json"], capture_output=True, text=True)
    assert run.returncode == 0 and {"e1_two_rooms", "e1_four_rooms"} <= {w["name"] for w in json.loads(run.stdout)}


def test_a_folder_named_like_a_shipped_grammar_or_map_does_not_shadow_it(tmp_path, monkeypatch):
    """`polhom chores --out chores`, run again from the same folder, read the output folder as the grammar."""
    from polhom_logic.domain import load_map
    from polhom_logic.features import load_grammar
    (tmp_path / "chores").mkdir()
    (tmp_path / "e1_two_rooms").mkdir()
    monkeypatch.chdir(tmp_path)
    assert load_grammar("chores").name == "chores"
    assert load_map("e1_two_rooms").name == "e1_two_rooms"
