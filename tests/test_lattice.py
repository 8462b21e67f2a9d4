"""The generalisation lattice, its options, and the verifier of what an option executes (issue: reuse that pays)."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from polhom_logic.abstraction import (abstract_policies, load_skill, save_skill, skill_from_json, skill_to_json,
                                      verify_homomorphism)
from polhom_logic.abstraction.general import TOP
from polhom_logic.datasets import load_reach_door_lattice, load_reach_door_policies, load_reach_door_skill
from polhom_logic.domain import GridWorld, ReachDoor
from polhom_logic.exceptions import ParameterError, SkillFormatError
from polhom_logic.features.observe import observations
from polhom_logic.reuse import general_options, bindings
from polhom_logic.rules import Literal, Rule
from polhom_logic.rules.model import Conjunction
from polhom_logic.utility import abstract_lattice


@pytest.fixture(scope="module")
def lattice():
    return load_reach_door_lattice()


@pytest.fixture(scope="module")
def graphs():
    return load_reach_door_policies()


def test_every_node_passes_the_verifier(lattice, graphs):
    by_id = {g.graph["policy_id"]: g for g in graphs}
    for n in lattice.lattice():
        node = lattice.node(n)
        rep = verify_homomorphism(node, [by_id[m.name] for m in node.mappings])
        assert rep.ok, (n, rep.counts())
    assert verify_homomorphism(lattice, graphs).ok


def test_a_child_covers_what_its_parent_covers(lattice):
    g = lattice.lattice()
    assert g.has_edge(TOP, "n1") and g.has_edge(TOP, "n2")
    for parent, child in g.edges:
        p, c = lattice.node(parent), lattice.node(child)
        assert set(g.nodes[child]["policies"]) < set(g.nodes[parent]["policies"])
        pm = {m.name: m.h for m in p.mappings}
        for m in c.mappings:
            assert set(pm[m.name].items()) <= set(m.h.items())
            assert len(m.h) > len(pm[m.name])              # and more: the node was kept for what it adds
        assert [b.id for b in p.states] == [b.id for b in c.states[:len(p.states)]]


def test_nodes_utility_keeps_and_drops(graphs):
    res = abstract_lattice(graphs, max_states=15, min_gain=10.0)     # no node can gain that much
    assert res.dropped == ["n1", "n2"] and not res.general.levels
    assert all(v > 0 for v in res.gains.values())


def _oracle_actions(gp, obs):
    """Brute force: the top's rules in order, then each node's added states in order; the first that holds decides."""
    held = gp.ruleset.evaluate(obs)
    n = len(next(iter(obs.values())))
    out = []
    for s in range(n):
        act = None
        for node in [TOP] + [lv.id for lv in gp.levels]:
            states = gp.states if node == TOP else gp._level(node).states
            hit = next((b for b in states if not b.is_goal and held[b.id][s]), None)
            if hit is not None:
                act = hit.action
                break
        out.append(act)
    return out


@pytest.mark.parametrize("world", ["e1_novel_two_rooms", "e4_types_open"])
def test_an_option_acts_by_the_most_general_node_that_holds(lattice, world):
    w = GridWorld(world, ReachDoor(goal=0))
    names = w.action_names
    for G, opt in zip(bindings(w), general_options(lattice, w, name="reach_door")):
        expect = _oracle_actions(lattice, observations(w.attributes, G))
        goal_rule = lattice.ruleset.rules[lattice.goal.id]
        at_goal = goal_rule.evaluate(lattice.ruleset.transform(observations(w.attributes, G)),
                                     [f.name for f in lattice.ruleset.features])
        for s in range(w.n_states):
            want = -1 if (expect[s] is None or at_goal[s] or w.goal_mask[s]) else names.index(expect[s])
            assert opt.action[s] == want, (s, expect[s])
    # the lattice covers more than its top: options are available in more states
    top = lattice.node(TOP)
    assert sum(o.available.sum() for o in general_options(lattice, w)) > sum(o.available.sum() for o in general_options(top, w))


def test_skill_file_holds_the_lattice(lattice, tmp_path):
    path = tmp_path / "lat.json"
    save_skill(lattice, path)
    back = load_skill(path)
    assert skill_to_json(back) == skill_to_json(lattice)
    assert [b.id for b in back.decision_states] == [b.id for b in lattice.decision_states]
    assert json.loads(path.read_text())["version"] == 2


def test_version_1_files_still_load_and_unknown_versions_fail_clearly(lattice):
    doc = skill_to_json(load_reach_door_skill())
    doc["version"] = 1
    del doc["lattice"]
    gp = skill_from_json(doc, source="old.json")
    assert not gp.levels and len(gp.states) > 10
    doc["version"] = 3
    with pytest.raises(SkillFormatError, match=r"old\.json: \$\.version: expected one of 1, 2 .*got 3"):
        skill_from_json(doc, source="old.json")
    bad = skill_to_json(lattice)
    bad["lattice"][1]["parent"] = "n7"
    with pytest.raises(SkillFormatError, match=r"\$\.lattice\[1\]\.parent: expected 'top' or a node listed before it"):
        skill_from_json(bad, source="x.json")
    bad = skill_to_json(lattice)
    bad["lattice"][0]["policies"] = ["nobody"]
    with pytest.raises(SkillFormatError, match=r"\$\.lattice\[0\]\.policies: expected distinct policies of its parent"):
        skill_from_json(bad, source="x.json")


def test_a_mapping_to_a_dropped_abstract_state_is_named_by_the_reader_and_refused_by_the_writer(lattice, tmp_path):
    node = lattice.levels[0]
    name, h = next(iter(node.h.items()))
    state = sorted(h)[0]
    bad = skill_to_json(lattice)
    pair = next(p for p in bad["lattice"][0]["h"][name] if p[0] == state)
    pair[1] = "n1_S999"
    with pytest.raises(SkillFormatError, match=rf"^x\.json: \$\.lattice\[0\]\.h\.{name}\[0\]: maps state {state} to "
                                               r"'n1_S999', which is not one of the abstract states it may map to$"):
        skill_from_json(bad, source="x.json")
    cut = copy.deepcopy(lattice)
    cut.levels[0].states = [b for b in cut.levels[0].states if b.id != h[state]]   # a state cut, its mapping kept
    with pytest.raises(ParameterError, match=rf"^gp: lattice node n1 maps state {state} of '{name}' to '{h[state]}', "
                                             r"which is not one of its abstract states$"):
        save_skill(cut, tmp_path / "cut.json")
    assert not (tmp_path / "cut.json").exists()


def _loosened(gp, graphs):
    """The skill with one threshold of one rule loosened so the rule holds at a state the mapping leaves out."""
    feats = [f.name for f in gp.ruleset.features]
    for b in gp.states[1:]:
        rule = gp.ruleset.rules[b.id]
        for j, lit in enumerate(rule.terms[0].literals):
            if lit.op not in ("<=", ">"):
                continue
            for step in (1, 2):
                new = Literal(lit.feature, lit.op, lit.value + (step if lit.op == "<=" else -step), lit.integer)
                lits = list(rule.terms[0].literals)
                lits[j] = new
                cand = copy.deepcopy(gp)
                cand.ruleset.rules[b.id] = Rule((Conjunction(tuple(lits)),))
                cand._compiled = None
                for g, m in zip(graphs, cand.mappings):
                    from polhom_logic.abstraction import prepare
                    base = prepare([g])[0]
                    X = cand.ruleset.transform(base.observations)
                    held = cand.ruleset.rules[b.id].evaluate(X, feats)
                    extra = [s for s in np.flatnonzero(held) if s not in m.h and not base.terminal[s]]
                    if extra:
                        return cand, b.id, m.name, int(extra[0])
    raise AssertionError("no loosening found")


def test_a_loosened_rule_is_caught_where_it_acts(graphs):
    gp = load_reach_door_skill()
    assert verify_homomorphism(gp, graphs).ok
    bad, bid, policy, state = _loosened(gp, graphs)
    rep = verify_homomorphism(bad, graphs)
    assert not rep.ok
    hits = [v for v in rep.violations if v.policy == policy and v.state == state]
    assert hits and all("leaves out" in v.detail for v in hits)


def test_policy_order_does_not_change_the_report(graphs):
    gp = load_reach_door_skill()
    bad, *_ = _loosened(gp, graphs)
    a = verify_homomorphism(bad, graphs).to_dict()
    b = verify_homomorphism(bad, graphs[::-1]).to_dict()
    assert a == b and not a["ok"]


def test_missing_and_extra_policies_are_named(graphs):
    gp = load_reach_door_skill()
    with pytest.raises(ParameterError, match=r"policies: expected the skill's 2 base policies \(open_door0, open_door1\); "
                                             r"the skill maps 'open_door1', not given"):
        verify_homomorphism(gp, graphs[:1])
    other = copy.deepcopy(graphs[1])
    other.graph["policy_id"] = "stranger"
    with pytest.raises(ParameterError, match=r"'stranger' is not the skill's"):
        verify_homomorphism(gp, [graphs[0], other])


def test_a_policy_that_did_not_converge_is_refused_by_name(graphs):
    g = copy.deepcopy(graphs)
    g[1].graph["converged"] = False
    g[1].graph["value_gap"] = 0.61
    msg = r"policies: 'open_door1' did not converge \(value gap 0\.61\)"
    with pytest.raises(ParameterError, match=msg):
        abstract_policies(g, max_states=3)
    with pytest.raises(ParameterError, match=msg):
        verify_homomorphism(load_reach_door_skill(), g)
    res = abstract_policies(g, max_states=3, allow_unconverged=True)
    assert res.general.search["unconverged"] == ["open_door1"]
    assert verify_homomorphism(res.general, g, allow_unconverged=True).ok


def test_skill_records_how_ties_were_resolved():
    gp = load_reach_door_skill()
    assert "equally good actions" in gp.search["ties"]
    assert all(isinstance(m.info["tied_states"], int) for m in gp.mappings)


# ---------------------------------------------------------------------- the command line
@pytest.fixture(scope="module")
def policy_files(tmp_path_factory, graphs):
    from polhom_logic.policy import save_policy
    d = tmp_path_factory.mktemp("pols")
    out = []
    for g in graphs:
        p = d / f"{g.graph['policy_id']}.json"
        save_policy(g, p)
        out.append(str(p))
    return out


def test_cli_abstract_writes_a_lattice_that_inspect_and_verify_read(policy_files, tmp_path, capsys):
    from polhom_logic.cli import main
    skill = tmp_path / "reach_door.json"
    assert main(["abstract", *policy_files, "--max-states", "8", "--out", str(skill), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert [r["node"] for r in summary["lattice"]] == ["top", "n1", "n2"] and summary["verified"]
    assert main(["inspect", str(skill)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("lattice of 3 general policies (most general first):")
    assert "n1 (level 1): 17 abstract states (8 its own) over open_door0" in out
    assert main(["inspect", str(skill), "--node", "n2", "--format", "json"]) == 0
    assert len(json.loads(capsys.readouterr().out)) == 17
    assert main(["verify", str(skill), *policy_files[::-1]]) == 0       # any order
    assert main(["verify", str(skill), policy_files[0]]) == 2
    assert "the skill maps 'open_door1', not given" in capsys.readouterr().err


def test_cli_reuse_on_a_users_map(tmp_path, capsys):
    from polhom_logic.cli import main
    skill = tmp_path / "s.json"
    save_skill(load_reach_door_lattice(), skill)
    mp = tmp_path / "mine.map"
    import shutil
    from pathlib import Path
    import polhom_logic
    shutil.copy(Path(polhom_logic.__file__).parent / "domain" / "worlds" / "e1_novel_two_rooms.map", mp)
    out = tmp_path / "out"
    assert main(["reuse", str(skill), str(mp), "--goal", "1", "--runs", "2", "--steps", "3000", "--no-progress",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "| mine | general_bound |" in text and (out / "curves_mine.npz").exists()
    r = json.loads((out / "results.json").read_text())
    assert r["goal"] == 1 and set(r["worlds"]["mine"]) >= {"primitive", "general", "general_bound"}
    assert r["learner"]["q_init"] == 0.0
    assert main(["reuse", str(skill), str(mp), "--goal", "1", "--runs", "1", "--steps", "3000", "--q-init", "-25",
                 "--conditions", "primitive", "--no-progress", "--out", str(tmp_path / "floor")]) == 0
    assert json.loads((tmp_path / "floor" / "results.json").read_text())["learner"]["q_init"] == -25.0
    # options of the lattice started only where its top node decides: fewer starts, the same learner otherwise
    assert main(["reuse", str(skill), str(mp), "--goal", "1", "--runs", "1", "--steps", "3000", "--start", "top",
                 "--conditions", "general", "--no-progress", "--out", str(tmp_path / "top")]) == 0
    top = json.loads((tmp_path / "top" / "results.json").read_text())
    anywhere = {o["name"]: o["available_states"] for o in r["worlds"]["mine"]["_options"]["general"]}
    started = {o["name"]: o["available_states"] for o in top["worlds"]["mine"]["_options"]["general"]}
    assert top["start"] == "top" and r["start"] == "any" and started.keys() == anywhere.keys()
    assert all(started[k] < anywhere[k] for k in started)
    said = "The options start only where the skill's top node decides and go on by every node (start 'top')."
    assert said in (tmp_path / "top" / "results.md").read_text() and said not in text
    assert main(["reuse", str(skill), str(mp), "--goal", "7", "--out", str(out)]) == 2
    assert "goal: expected a door of" in capsys.readouterr().err


def test_an_option_survives_a_slip_in_a_stochastic_world():
    """A corridor: FORWARD, a slip turns the agent, the corrective turn revisits a state; the option goes on."""
    from polhom_logic.kernels import SLIP_VISITS
    from polhom_logic.reuse import run_option

    w = GridWorld("e4_types_open", ReachDoor(goal=0), stochastic=True)
    opt = next(o for o in general_options(load_reach_door_lattice(), w) if o.name.endswith("[0]"))

    class Draws:            # uniforms read in order: below 0.8 the intended outcome, 0.85 the first slip
        def __init__(self, us):
            self.us = list(us)

        def random(self):
            return self.us.pop(0) if self.us else 0.0

    # from every available state, a slip at the first step: the old rule ended the option on the revisit
    ended_old = ended_now = 0
    import polhom_logic.reuse.options as om
    for s in np.flatnonzero(opt.available)[:200]:
        for limit in (1, SLIP_VISITS):
            om.SLIP_VISITS = limit
            try:
                s2, _, _, _ = run_option(w, opt, int(s), 0.99, Draws([0.85]))
            finally:
                om.SLIP_VISITS = SLIP_VISITS
            if opt.arrived[s2]:
                if limit == 1:
                    ended_old += 1
                else:
                    ended_now += 1
    assert ended_now > ended_old


def test_policy_files_keep_convergence_and_the_cli_refuses(tmp_path, graphs, capsys):
    from polhom_logic.cli import main
    from polhom_logic.policy import load_policy, save_policy
    g = copy.deepcopy(graphs[0])
    g.graph.update(converged=False, value_gap=0.61)
    p = tmp_path / "late.json"
    save_policy(g, p)
    back = load_policy(p)
    assert (back.graph["converged"], back.graph["value_gap"], back.graph["policy_id"]) == (False, 0.61, "open_door0")
    assert main(["abstract", str(p), "--out", str(tmp_path / "s.json")]) == 2
    assert "policies: 'open_door0' (late.json) did not converge (value gap 0.61)" in capsys.readouterr().err
    assert main(["abstract", str(p), "--max-states", "3", "--allow-unconverged", "--json", "--out", str(tmp_path / "s.json")]) == 0
    assert json.loads(capsys.readouterr().out)["unconverged"] == ["open_door0"]     # named by its policy_id


def test_smdp_episode_starts_and_reuse_errors(tmp_path):
    from polhom_logic.experiments.reuse import reuse_skill
    from polhom_logic.reuse import smdp_q_learning
    w = GridWorld("e1_novel_two_rooms", ReachDoor(goal=0))
    a = smdp_q_learning(w, steps=3000, eval_every=1000, episode_starts="any")
    b = smdp_q_learning(w, steps=3000, eval_every=1000)
    assert a.episodes != b.episodes             # episodes begin elsewhere
    c = smdp_q_learning(w, steps=3000, eval_every=1000, episode_starts=w.start_states.tolist())
    assert (c.q == b.q).all() and c.episodes == b.episodes      # the task's starts given as ids: the same learner
    with pytest.raises(ParameterError, match=r"^episode_starts: expected 'task', 'any' or state ids, got 'all'"):
        smdp_q_learning(w, steps=10, episode_starts="all")
    with pytest.raises(ParameterError, match=r"^episode_starts: expected state ids 0\.\.\d+, got 0\.\.99999"):
        smdp_q_learning(w, steps=10, episode_starts=[0, 99_999])
    goal = int(np.flatnonzero(w.goal_mask)[0])
    with pytest.raises(ParameterError, match=rf"^episode_starts: state {goal} is terminal"):
        smdp_q_learning(w, steps=10, episode_starts=[goal])
    with pytest.raises(ParameterError, match=r"^episode_starts: expected 'task', 'any' or a non-empty sequence"):
        smdp_q_learning(w, steps=10, episode_starts=[])
    with pytest.raises(ParameterError, match=r"conditions: expected some of primitive, general, general_bound, got \['naive'\]"):
        reuse_skill(load_reach_door_skill(), "e1_novel_two_rooms", tmp_path, conditions=("naive",))


def test_a_node_that_adds_no_abstract_state_is_dropped_and_its_children_hang_from_its_parent(tmp_path):
    """CliffWalking's four goals: a subset's search finds nothing beyond the goal; its single-policy child is kept."""
    import gymnasium as gym
    from polhom_logic.abstraction import verify_homomorphism
    from polhom_logic.domain import TabularMDP
    from polhom_logic.features import starter_grammar
    from polhom_logic.learning import value_iteration
    from polhom_logic.policy import policy_graph
    from polhom_logic.utility import abstract_lattice
    cliff = TabularMDP.from_gymnasium(gym.make("CliffWalking-v1"))
    graphs = []
    for r, c in ((0, 11), (3, 11), (0, 0), (2, 5)):
        task = cliff.with_goal({"row": r, "col": c})
        g = policy_graph(task, value_iteration(task).q)
        g.graph.update(policy_id=f"cliff_{r}_{c}", converged=True, value_gap=0.0)
        graphs.append(g)
    grammar = tmp_path / "cliff.grammar"
    grammar.write_text(starter_grammar(graphs, name="cliff"))
    res = abstract_lattice(graphs, grammar=str(grammar))
    empty = [n for n, why in res.why_dropped.items() if why == "empty"]
    assert empty and all(n in res.dropped for n in empty)
    gp = res.general
    assert all(len(node.states) > 0 for node in gp.levels)               # every kept node decides somewhere
    parents = {n.id: n.parent for n in gp.levels}
    assert not set(parents.values()) & set(empty)                        # no kept node hangs from a dropped one
    rep = verify_homomorphism(gp, graphs)
    assert rep.ok and rep.execution_precision == 1.0
