"""The abstraction search and its verifier (thesis Chapter 4 and Section 6.3)."""

import copy
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polhom_logic.abstraction import (abstract_policies, load_skill, save_skill, skill_from_json, skill_to_json,
                                      verify_homomorphism)
from polhom_logic.cli import main
from polhom_logic.domain import GridWorld, ReachDoor, parse_map
from polhom_logic.exceptions import ParameterError, SkillFormatError
from polhom_logic.learning import value_iteration
from polhom_logic.policy import policy_graph, save_policy

E1 = [("e1_two_rooms", 0), ("e1_four_rooms", 0), ("e1_four_rooms", 1), ("e1_four_rooms", 2), ("e1_four_rooms", 3)]


def _graphs(specs, stochastic=False):
    out = []
    for name, goal in specs:
        w = GridWorld(name, ReachDoor(goal=goal), stochastic=stochastic)
        out.append(policy_graph(w, value_iteration(w)[1]))
    return out


@pytest.fixture(scope="module")
def e1():
    graphs = _graphs(E1)
    return graphs, abstract_policies(graphs, report_subsets=False)


def test_e1_search_passes_the_verifier(e1):
    graphs, res = e1
    rep = verify_homomorphism(res.general, graphs)
    assert rep.ok, [str(v) for v in rep.violations[:5]]
    assert rep.rule_precision == 1.0 and rep.checked_states == sum(len(m.h) for m in res.general.mappings)
    assert len(res.general.states) > 20
    assert all(c["mapped"] > 100 for c in res.general.coverage())


def test_table_7_1_situations_share_abstract_states(e1):
    """(6,5,0) in world 1 and (14,11,2) in world 2 (goal door (12,8)) — and the rest of both trajectories."""
    _, res = e1
    w1, w2 = GridWorld("e1_two_rooms"), GridWorld("e1_four_rooms", ReachDoor(goal=2))
    h1, h2 = res.general.mappings[0].h, res.general.mappings[3].h
    pairs = [((6, 5, 0), (14, 11, 2)), ((7, 5, 0), (13, 11, 2)), ((8, 5, 0), (12, 11, 2)),
             ((8, 5, 1), (12, 11, 3)), ((8, 6, 1), (12, 10, 3)), ((8, 7, 1), (12, 9, 3))]
    for a, b in pairs:
        ba, bb = h1.get(w1.state_id(*a)), h2.get(w2.state_id(*b))
        assert ba is not None and ba == bb, (a, b, ba, bb)


def test_general_policy_acts_like_the_base_policies(e1):
    graphs, res = e1
    gp = res.general
    from polhom_logic.features import graph_observations
    obs = graph_observations(graphs[0])
    acts = gp.actions(obs)
    for s, b in gp.mappings[0].h.items():
        if b != "goal":
            assert acts[s] in {d["action"] for _, _, d in graphs[0].out_edges(s, data=True)}


def test_which_for_one_raw_state(e1):
    graphs, res = e1
    w = GridWorld("e1_two_rooms")
    b, a = res.general.which(w.raw_state(w.state_id(8, 7, 1)), {"x": 8, "y": 8, "ax": 0, "ay": 1, "rooms": [0, 1]})
    assert (b, a) == ("S1", "FORWARD")


def _planted(res):
    return copy.deepcopy(res.general)


def test_planted_c1(e1):
    graphs, res = e1
    gp = _planted(res)
    b = next(x for x in gp.states if x.action == "FORWARD")
    b.action = "TURN-LEFT"
    vs = [v for v in verify_homomorphism(gp, graphs).violations if v.condition == "C1"]
    assert vs and vs[0].abstract == b.id and "abstract action TURN-LEFT but the policy takes FORWARD" in vs[0].detail


def test_planted_c2(e1):
    graphs, res = e1
    gp = _planted(res)
    b = gp.state("S2")
    target = next(iter(b.transitions))
    b.transitions[target] = 0.5
    vs = [v for v in verify_homomorphism(gp, graphs).violations if v.condition == "C2"]
    assert vs and all(v.abstract == "S2" for v in vs) and vs[0].amount == pytest.approx(0.5)


def test_planted_c3(e1):
    graphs, res = e1
    gp = _planted(res)
    m = gp.mappings[0]
    s1 = next(s for s, b in m.h.items() if b == "S1")
    del m.h[s1]                       # its predecessors in S2 now lead out of the covered part
    vs = [v for v in verify_homomorphism(gp, graphs).violations if v.condition == "C3"]
    assert vs and vs[0].abstract == "S2" and vs[0].amount == pytest.approx(1.0)


def test_planted_c4(e1):
    graphs, res = e1
    gp = _planted(res)
    m = gp.mappings[1]
    s = next(s for s, b in m.h.items() if b == "S3")
    m.h[s] = "goal"
    rep = verify_homomorphism(gp, graphs)
    assert any(v.condition == "C4" and v.state == s and "non-goal state is mapped to the abstract goal" in v.detail
               for v in rep.violations)
    gp2 = _planted(res)
    gp2.state("S5").transitions = {"S5": 1.0}
    assert any(v.condition == "C4" and v.abstract == "S5" for v in verify_homomorphism(gp2, graphs).violations)


def test_planted_c5(e1):
    graphs, res = e1
    gp = _planted(res)
    m = gp.mappings[2]
    s = next(s for s, b in m.h.items() if b == "S4")
    m.h[s] = "S3"
    vs = [v for v in verify_homomorphism(gp, graphs).violations if v.condition == "C5"]
    assert any(v.state == s and "does not satisfy its abstract state's rule" in v.detail for v in vs)
    assert any(v.state == s and "the rules of S4 hold here too" in v.detail for v in vs)


def test_rule_precision_counts_the_rule_states_every_holding_rule_decides_right(e1):
    """Against a state-by-state count over every abstract state's rule, with two actions planted wrong."""
    from polhom_logic.abstraction.base import prepare
    from polhom_logic.abstraction.verify import pair_policies
    graphs, res = e1
    gp = _planted(res)
    for b in [x for x in gp.states if x.action == "FORWARD"][:2]:
        b.action = "TURN-LEFT"
    rep = verify_homomorphism(gp, graphs)
    total = correct = 0
    for base, m in zip(pair_policies(gp, prepare(graphs)), gp.mappings):
        held, inv_g = gp.holds(base.observations), m.inverse_g()
        for s in range(base.n_states):
            holding = [x for x in gp.states if not x.is_goal and held[x.id][s]]
            if holding:
                total += 1
                correct += int(not base.terminal[s] and all(any(a in base.actions[s] for a in inv_g.get(x.action, []))
                                                            for x in holding))
    assert (rep.precision_total, rep.precision_correct) == (total, correct) and 0 < correct < total


def test_same_seed_identical_skill_file(tmp_path):
    graphs = _graphs([("e4_types_open", 0), ("e4_types_open", 1)])
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    save_skill(abstract_policies(graphs, seed=3, max_states=40).general, a)
    save_skill(abstract_policies(graphs, seed=3, max_states=40).general, b)
    assert a.read_bytes() == b.read_bytes()


def test_skill_round_trip_and_refusals(tmp_path, e1):
    graphs, res = e1
    p = tmp_path / "skill.json"
    save_skill(res.general, p)
    back = load_skill(p)
    assert skill_to_json(back) == skill_to_json(res.general)
    assert verify_homomorphism(back, graphs).ok
    doc = skill_to_json(res.general)
    for edit, msg in [
        (lambda d: d.update(schema="x"), r"\$\.schema: expected 'polhom_logic.skill', got 'x'"),
        (lambda d: d.update(epsilon=2), r"\$\.epsilon: 2 is greater than or equal to the maximum of 1"),
        (lambda d: d["states"][1].update(id="nope"), r"\$\.states\[1\]\.id: expected the id of a rule in \$\.rules, got 'nope'"),
        (lambda d: d["states"][1]["transitions"].update(S1="0.5"), r"\$\.states\[1\]\.transitions\.S1: '0.5' is not of type 'number'"),
        (lambda d: d["policies"][0]["h"].__setitem__(0, ["0", "goal"]), r"\$\.policies\[0\]\.h\[0\]\[0\]: '0' is not of type 'integer'"),
        (lambda d: d["policies"][0]["h"].__setitem__(0, [0]), r"\$\.policies\[0\]\.h\[0\]: \[0\] is too short"),
        (lambda d: next(f for f in d["rules"]["features"] if "op" in f["expr"])["expr"].update(op="__import__"),
         r"unknown operator '__import__'"),
    ]:
        bad = json.loads(json.dumps(doc))
        edit(bad)
        with pytest.raises(SkillFormatError, match=msg):
            skill_from_json(bad, source="bad.json")


@st.composite
def two_door_worlds(draw):
    w, h = draw(st.integers(5, 8)), draw(st.integers(5, 7))
    inner = draw(st.lists(st.lists(st.sampled_from("....X"), min_size=w - 2, max_size=w - 2), min_size=h - 2, max_size=h - 2))
    rows = ["#" * w] + ["#" + "".join(r) + "#" for r in inner] + ["#" * w]
    d1, d2 = draw(st.integers(1, w - 2)), draw(st.integers(1, w - 2))
    rows[0] = rows[0][:d1] + "D" + rows[0][d1 + 1:]
    rows[-1] = rows[-1][:d2] + "D" + rows[-1][d2 + 1:]
    rows[1] = rows[1][:d1] + "." + rows[1][d1 + 1:]
    rows[-2] = rows[-2][:d2] + "." + rows[-2][d2 + 1:]
    return "floor 0:\n" + "\n".join(rows) + "\n", draw(st.booleans())


@given(two_door_worlds())
@settings(max_examples=12, deadline=None)
def test_verifier_passes_every_search_result_on_random_worlds(case):
    text, stochastic = case
    m = parse_map(text, source="r.map")
    graphs = []
    for goal in (0, 1):
        w = GridWorld(m, ReachDoor(goal=goal), stochastic=stochastic)
        graphs.append(policy_graph(w, value_iteration(w)[1]))
    eps = 0.2 if stochastic else 0.0
    res = abstract_policies(graphs, epsilon=eps, report_subsets=False)
    rep = verify_homomorphism(res.general, graphs)
    assert rep.ok, [str(v) for v in rep.violations[:3]]


def test_cli_abstract_verify_inspect(tmp_path, capsys):
    files = []
    for g in (0, 1):
        w = GridWorld("e4_types_open", ReachDoor(goal=g))
        p = tmp_path / f"p{g}.json"
        save_policy(policy_graph(w, value_iteration(w)[1]), p)
        files.append(str(p))
    skill = tmp_path / "skill.json"
    assert main(["abstract", *files, "--max-states", "30", "--out", str(skill), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["verified"] and out["abstract_states"] > 5
    assert main(["verify", str(skill), *files]) == 0
    assert capsys.readouterr().out.startswith("OK: ")
    gp = load_skill(skill)
    gp.state("S1").action = "TURN-RIGHT"
    save_skill(gp, skill)
    assert main(["verify", str(skill), *files, "--json"]) == 1
    assert json.loads(capsys.readouterr().out)["violations"]["C1"] > 0
    assert main(["inspect", str(skill), "--format", "markdown"]) == 0
    assert capsys.readouterr().out.startswith("| id | rule | action |")
    assert main(["inspect", str(skill), "--trajectory", files[0], "--start", "2,2,0"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["state", "action", "abstract", "rule"]
    assert lines[1].startswith("(2, 2, 0)") and "goal" in lines[-1] and lines[-1].split()[3] == "-"
    assert lines[1].split()[3] in ("FORWARD", "TURN-LEFT", "TURN-RIGHT")         # the action the policy took there


def test_region_plot(tmp_path, e1):
    pytest.importorskip("matplotlib")
    from polhom_logic.plots import region_image, save_region_plot
    _, res = e1
    p = tmp_path / "regions.png"
    save_region_plot(res.general, p)
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    m = res.general.mappings[0]
    img = region_image(m.info["map_text"], [m.where[s] for s in m.h if m.h[s] != "goal"])
    assert img[8, 8] >= 0                               # the door cell is no wall
    assert img[0, 0] == -1 and img[7, 8] >= 1           # (8, 7) is covered in some orientation
    assert img.max() <= 4


TINY = ["floor 0:\n#####\n#...D\n#####\n", "floor 0:\n######\n#....D\n######\n", "floor 0:\n#####\n#...#\n#...D\n#####\n",
        "floor 0:\n######\n#.X..#\n#....D\n######\n"]


def _oracle_setup(texts):
    import sys
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
    import oracle
    from polhom_logic.abstraction.base import prepare
    graphs = []
    for t in texts:
        w = GridWorld(parse_map(t, source="tiny.map"), ReachDoor(goal=0))
        graphs.append(policy_graph(w, value_iteration(w)[1]))
    res = abstract_policies(graphs, report_subsets=False)
    bases = prepare(graphs)
    from polhom_logic.features import FeatureSpace
    obs = {k: np.concatenate([b.observations[k] for b in bases]) for k in bases[0].observations}
    space = FeatureSpace("door").fit(obs)
    X = np.vstack([space.transform(b.observations) for b in bases])
    offsets = np.cumsum([0] + [b.n_states for b in bases])
    kinds = [f.kind for f in space.features_]
    return oracle, res, bases, X, offsets, kinds


@pytest.mark.parametrize("pair, exhaustive", [((0, 1), True), ((0, 2), True), ((1, 3), False), ((2, 3), False)])
def test_search_agrees_with_brute_force_on_what_is_maximal(pair, exhaustive):
    oracle, res, bases, X, offsets, kinds = _oracle_setup([TINY[i] for i in pair])
    h = [dict(m.h) for m in res.general.mappings]
    # no extension is left where the search stopped ...
    assert res.stopped == "no extension covers every policy in play"
    assert oracle.extensions(bases, X, offsets, kinds, h) == []
    # ... and no order of extensions covers more than the search did (every order: only on the smallest pairs)
    if not exhaustive:
        return
    goal_only = [{s: "goal" for s in np.flatnonzero(b.goal)} for b in bases]
    assert oracle.max_coverage(bases, X, offsets, kinds, goal_only) == sum(len(x) for x in h)


def test_rules_export_reads_a_skill_file(tmp_path, e1, capsys):
    _, res = e1
    p = tmp_path / "skill.json"
    save_skill(res.general, p)
    assert main(["rules", "export", str(p), "--format", "text"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "goal: ADFG = 0 ∧ IGR" and out[1] == "S1: ADFG ≤ 1 ∧ AFHG ∧ IGR" and len(out) == len(res.general.states)


def test_an_edited_graph_is_read_as_it_is_now():
    """No cache between the search and the verifier: an action edited in place is seen by the next reader."""
    from polhom_logic.abstraction.base import prepare
    w = GridWorld("e4_types_open", ReachDoor(goal=0))
    g = policy_graph(w, value_iteration(w)[1])
    before = prepare([g])[0]
    s = next(s for s in g.nodes if set(before.actions[s]) == {"FORWARD"})
    for _, _, d in g.out_edges(s, data=True):
        d["action"] = "TURN-LEFT"                   # same node and edge counts
    after = prepare([g])[0]
    assert set(after.actions[s]) == {"TURN-LEFT"}


def test_plots_return_figures_draw_into_given_axes_and_keep_the_backend(e1):
    matplotlib = pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    from polhom_logic.plots import plot_curves, plot_regions
    from polhom_logic.reuse import Curve
    backend = matplotlib.get_backend()
    _, res = e1
    fig = plot_regions(res.general)
    assert isinstance(fig, Figure) and len(fig.axes) == len(res.general.mappings)
    mine = Figure()
    ax = mine.subplots()
    c = Curve(np.array([1.0, 2.0]), np.array([10.0, 90.0]), 100.0, -25.0)
    assert plot_curves({"general": [c]}, ax=ax) is mine and len(ax.lines) == 3     # the mean and two levels
    axes = mine.subplots(1, len(res.general.mappings), squeeze=False)[0]
    assert plot_regions(res.general, axes=axes) is mine
    with pytest.raises(ValueError, match=r"^axes: expected 5 axes \(one per base policy\), got 1$"):
        plot_regions(res.general, axes=[ax])
    assert matplotlib.get_backend() == backend


@pytest.mark.parametrize("fmt", ["text", "markdown", "latex", "json"])
def test_inspect_prints_the_librarys_table(tmp_path, capsys, fmt):
    from polhom_logic.abstraction.tables import abstract_state_table
    from polhom_logic.datasets import load_reach_door_skill
    gp = load_reach_door_skill()
    save_skill(gp, tmp_path / "s.json")
    assert main(["inspect", str(tmp_path / "s.json"), "--format", fmt]) == 0
    assert capsys.readouterr().out == abstract_state_table(gp, fmt) + "\n"


def test_guards_change_nothing_where_the_rules_were_found(e1):
    """``guard IGR`` (the door grammar) conjoins IGR to each rule whose states all satisfy it: the search without the
    guard finds the same abstract states and mappings, and its rules hold on the same training states; in a new
    world the guarded rules hold on fewer states, none outside the goal door's rooms."""
    from polhom_logic.features import graph_observations, load_grammar, observations, parse_grammar
    from polhom_logic.domain import door_binding
    graphs, res = e1
    gp = res.general
    assert all(any(lit.feature == "IGR" for t in r.terms for lit in t.literals) for r in gp.ruleset.rules.values())
    text = load_grammar("door").text
    assert "\nguard IGR\n" in text
    unguarded = abstract_policies(graphs, grammar=parse_grammar(text.replace("\nguard IGR\n", "\n"), source="no-guard"),
                                  report_subsets=False).general
    assert [b.id for b in unguarded.states] == [b.id for b in gp.states]
    assert [m.h for m in unguarded.mappings] == [m.h for m in gp.mappings]
    assert sum("IGR" in str(r) for r in unguarded.ruleset.rules.values()) < len(gp.ruleset.rules)
    for g in graphs:
        obs = graph_observations(g)
        np.testing.assert_array_equal(gp.state_index(obs), unguarded.state_index(obs))
    w = GridWorld("e1_novel_three_rooms")
    fewer = 0
    for d in w.grid.doors:
        obs = observations(w.attributes, door_binding(w.grid, d.index))
        on, off = gp.state_index(obs) >= 0, unguarded.state_index(obs) >= 0
        assert not (on & ~off).any() and not (on & (obs["goal_room"] == 0)).any()
        fewer += int((off & ~on).sum())
    assert fewer > 0


def test_best_returns_one_shape_whether_or_not_it_keeps_all():
    # issue 31: `best()` returned 2 or 3 values depending on keep_all, and candidates were bare tuples read as found[3]
    from polhom_logic.abstraction import Candidate, Choice, CoverageScore
    from polhom_logic.datasets import load_reach_door_policies
    res = abstract_policies(load_reach_door_policies(), max_states=2)
    st = res._state
    groups = [st.frontier(i) for i in range(len(st.bases))]
    one = st.best([0, 1], groups, 5000, 25, CoverageScore())
    every = st.best([0, 1], groups, 5000, 25, CoverageScore(), keep_all=True)
    assert isinstance(one, Choice) and isinstance(every, Choice)
    assert one.candidates == [] and every.candidates[0].score == every.best.score
    assert isinstance(one.best, Candidate) and one.best.score == every.best.score
    assert set(one.best.covered) == {0, 1} and all(one.best.covered.values())


def test_a_scorer_is_checked_against_the_protocol_not_by_hasattr():
    # issue 31: the scorer protocol was detected with hasattr; an object lacking a method failed deep in the search
    from polhom_logic.datasets import load_reach_door_policies

    class OnlyGain:
        def gain(self, covered):
            return 1.0

    with pytest.raises(ParameterError, match=r"^scorer: expected a Scorer \(check, bound_part, gain, commit, fork, value\), "
                                             r"got OnlyGain, which lacks check, bound_part, commit, fork, value$"):
        abstract_policies(load_reach_door_policies(), scorer=OnlyGain())


def test_the_lattice_is_built_by_the_abstraction_stage_with_utility_as_its_scorer():
    # issue 31: the lattice's construction lived in utility/ only because it created a UtilityGain
    from polhom_logic.abstraction import build_lattice
    from polhom_logic.datasets import load_reach_door_policies
    from polhom_logic.utility import UtilityGain, abstract_lattice, sample_tasks
    graphs = load_reach_door_policies()
    thesis = abstract_lattice(graphs, max_states=15, seed=3)
    built = build_lattice(graphs, scorer=UtilityGain(sample_tasks(graphs, seed=3)), max_states=15, seed=3)
    assert thesis.gains == built.gains and thesis.dropped == built.dropped
    assert [b.id for b in thesis.general.decision_states] == [b.id for b in built.general.decision_states]
    covered = build_lattice(graphs, max_states=15, seed=3)           # the default scorer: states mapped
    top = {m.name: len(m.h) for m in covered.searches["top"].general.mappings}
    for n, g in covered.gains.items():
        (m,) = covered.searches[n].general.mappings
        assert g == len(m.h) - top[m.name] > 0
