"""A lattice that is safe to execute: the verifier checks what options run, construction passes it, rules widen safely."""

from __future__ import annotations

import dataclasses
import json
import shutil

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polhom_logic.abstraction import prepare, verify_homomorphism
from polhom_logic.abstraction.refine import _SortedColumns, _widen_term, _widen_term_sorted, decided, secure_decisions, widen_rules
from polhom_logic.datasets import load_reach_door_lattice, load_reach_door_policies
from polhom_logic.domain import GridWorld, ReachDoor
from polhom_logic.features import FeatureSpace
from polhom_logic.reuse import bindings, general_options
from polhom_logic.rules import Literal, Rule, RuleSet
from polhom_logic.rules.model import Conjunction
from polhom_logic.utility import abstract_lattice


@pytest.fixture(scope="module")
def bases():
    return prepare(load_reach_door_policies())


@pytest.fixture(scope="module")
def space(bases):
    obs = {k: np.concatenate([b.observations[k] for b in bases]) for k in bases[0].observations}
    return FeatureSpace("door").fit(obs)


def _planted(lattice, bases):
    """The lattice with one state of node n1 (open_door0's) also holding at a state of open_door1 where its action is wrong.

    The extra term pins that state's features exactly, so the node's own policy is untouched
    wherever its features differ; returns (planted lattice, the state, the abstract state).
    """
    other = bases[1]
    cols = [f.name for f in lattice.ruleset.features]
    X = lattice.ruleset.transform(other.observations)
    first, arrived = decided(lattice, X, cols)
    n1 = next(n for n in lattice.levels if n.id == "n1")
    ids = [b.id for b in lattice.decision_states]
    for b in n1.states:
        for s in np.flatnonzero((first < 0) & ~arrived & ~other.terminal):
            if b.action not in other.actions[s]:
                pin = Conjunction(tuple(Literal(c, "==", float(X[s, j])) for j, c in enumerate(cols)))
                rules = dict(lattice.ruleset.rules)
                rules[b.id] = Rule(rules[b.id].terms + (pin,))
                rs = RuleSet(lattice.ruleset.features, rules, lattice.ruleset.attributes, lattice.ruleset.title)
                planted = dataclasses.replace(lattice, ruleset=rs)
                k, _ = decided(planted, X[s:s + 1], cols)
                if k[0] == ids.index(b.id):
                    return planted, int(s), b
    raise AssertionError("no state to plant a wrong decision on")


def test_a_lower_node_firing_wrongly_for_another_policy_fails_verify(bases):
    lattice = load_reach_door_lattice()
    assert verify_homomorphism(lattice, bases).ok
    planted, s, b = _planted(lattice, bases)
    rep = verify_homomorphism(planted, bases)
    assert not rep.ok
    o = bases[1].observations
    mine = [v for v in rep.violations if v.policy == "open_door1" and v.state == s]
    assert [str(v) for v in mine] == [
        f"C1 [node n1, policy open_door1, state {s}, abstract state {b.id}]: the lattice as options run it decides "
        f"{b.action} here (x {o['x'][s]}, y {o['y'][s]}, o {o['o'][s]}, floor {o['floor'][s]}), by node n1's rule, "
        f"but the policy takes {', '.join(sorted(bases[1].actions[s]))}"]
    assert rep.execution_precision < 1.0


def test_secure_decisions_removes_a_planted_wrong_decision_and_keeps_the_node(bases, space):
    planted, s, b = _planted(load_reach_door_lattice(), bases)
    fixed, report = secure_decisions(planted, bases, space)
    assert report["wrong_before"] >= 1 and report["rounds"] >= 1 and report["dropped"] == []
    rep = verify_homomorphism(fixed, bases)
    assert rep.ok and rep.execution_precision == 1.0
    assert "n1" in [n.id for n in fixed.levels]
    if b.id in fixed.ruleset.rules:       # restricted: the node's own policy sees the same rule as before
        own = planted.ruleset.evaluate(bases[0].observations)[b.id]
        assert (fixed.ruleset.evaluate(bases[0].observations)[b.id] == own).all()
    else:                                 # the same features as a state of its own: removed, with what leads into it
        assert report["pruned"] >= 1


def test_separate_bounds_just_short_of_the_nearest_excluded_row():
    from polhom_logic.abstraction.refine import _separate
    M = np.array([[1.0, 0.0], [2.0, 1.0]])           # must keep
    N = np.array([[5.0, 0.0], [2.0, 3.0]])           # must exclude
    P = np.array([[4.0, 0.0]])                        # better kept
    lits, left = _separate(M, N, P, ["d", "e"], np.array([True, True]), np.array([False, False]))
    assert not left and [str(x) for x in lits] == ["d < 5", "e < 3"]
    _, left = _separate(M, np.array([[1.5, 0.5]]), P, ["d", "e"], np.array([True, True]), np.array([False, False]))
    assert left                                       # inside the kept rows' bounds: no conjunction excludes it


def test_a_built_lattice_passes_the_executed_check_and_options_agree_with_the_verifier(bases):
    res = abstract_lattice(bases, max_states=15)
    rep = verify_homomorphism(res.general, bases)
    assert rep.ok and rep.execution_precision == 1.0 and rep.executed_total > 0
    # what the verifier calls the decision is what general_options executes in the training world
    for base, door in zip(bases, (0, 1)):
        world = GridWorld("e4_types_open", ReachDoor(goal=door))
        opt = general_options(res.general, world, goals=[bindings(world)[door]])[0]
        for s in np.flatnonzero(opt.available):
            assert world.action_names[opt.action[s]] in base.actions[s]


def test_lattice_node_ids_are_one_namespace_after_a_partial_drop(bases):
    res = abstract_lattice(bases, max_states=6, min_gain=0.2)       # a high bar: some nodes do not pay
    kept = [n.id for n in res.general.levels]
    assert res.dropped and set(kept).isdisjoint(res.dropped)
    assert set(kept) | set(res.dropped) == set(res.searches) - {"top"} == set(res.gains)
    for n in res.general.levels:      # a kept node is the search of the same id
        assert [m.name for m in res.searches[n.id].general.mappings] == n.policies
        assert res.gains[n.id] == n.gain
    assert all(res.why_dropped[n] in ("utility", "unsafe") for n in res.dropped)


def test_widening_keeps_every_training_decision_and_reaches_further(bases, space):
    res = abstract_lattice(bases, max_states=15)
    gp = res.general
    assert gp.search["widened"]["widened"] > 0
    wide, rep = widen_rules(gp, bases, space)
    for b in bases:
        before, after = gp.ruleset.evaluate(b.observations), wide.ruleset.evaluate(b.observations)
        assert all((before[k] == after[k]).all() for k in before)
    assert rep["widened"] == 0          # widening a widened lattice moves nothing


literals = st.tuples(st.integers(0, 2), st.sampled_from(["<=", "<", ">=", ">", "=="]), st.integers(-3, 3))


@settings(max_examples=150, deadline=None)
@given(X=st.lists(st.tuples(st.integers(-4, 4), st.integers(-4, 4), st.integers(-4, 4)), min_size=1, max_size=30),
       lits=st.lists(literals, min_size=1, max_size=4),
       probe=st.lists(st.tuples(st.integers(-9, 9), st.integers(-9, 9), st.integers(-9, 9)), min_size=1, max_size=30))
def test_widening_never_changes_a_training_decision_and_only_admits_more(X, lits, probe):
    cols = ["a", "b", "c"]
    index = {c: j for j, c in enumerate(cols)}
    X = np.array(X, dtype=float)
    conj = [Literal(cols[j], op, float(v), True) for j, op, v in lits]
    rule = Rule.conjunction(conj)
    target = rule.evaluate(X, index)
    from polhom_logic.rules.simplify import merge_intervals
    merged = merge_intervals(conj)
    if merged is None:          # unsatisfiable: nothing to widen
        return
    new, _ = _widen_term(list(merged), X, index, target, {c: False for c in cols})
    wide = Rule.conjunction(new)
    assert (wide.evaluate(X, index) == target).all()
    Y = np.array(probe, dtype=float)
    assert (wide.evaluate(Y, index) | ~rule.evaluate(Y, index)).all()


@settings(max_examples=200, deadline=None)
@given(X=st.lists(st.tuples(st.integers(-4, 4), st.integers(-4, 4), st.sampled_from([-2.0, 0.0, 1.0, np.nan])),
                  min_size=1, max_size=40),
       terms=st.lists(st.lists(literals, min_size=1, max_size=4), min_size=1, max_size=3), guard=st.booleans())
def test_widening_by_sorted_columns_is_the_plain_widening(X, terms, guard):
    from polhom_logic.rules.simplify import merge_intervals
    cols = ["a", "b", "c"]
    index = {c: j for j, c in enumerate(cols)}
    X = np.array(X, dtype=float)
    conjs = [merge_intervals([Literal(cols[j], op, float(v), True) for j, op, v in t]) for t in terms]
    if any(c is None for c in conjs):
        return
    rule = Rule(tuple(Conjunction(tuple(c)) for c in conjs))
    target = rule.evaluate(X, index)
    boolean, guards = {c: False for c in cols}, ({"b"} if guard else set())
    for c in conjs:
        assert (_widen_term_sorted(list(c), _SortedColumns(X), index, rule, boolean, guards)
                == _widen_term(list(c), X, index, target, boolean, guards))


def test_verify_accepts_what_polhom_run_writes_whatever_the_files_are_called(tmp_path, capsys):
    from polhom_logic.cli import main
    cfg = tmp_path / "e1.toml"
    cfg.write_text('experiment = "E1"\nruns = 1\nsteps = 2000\nsource = "optimal"\nmax_states = 8\ntrajectories = 40\n'
                   'conditions = ["primitive", "general"]\nnovel = ["e1_novel_two_rooms"]\n')
    out = tmp_path / "E1"
    assert main(["run", "--config", str(cfg), "--no-progress", "--out", str(out)]) == 0
    capsys.readouterr()
    skill = json.loads((out / "general" / "reach_door.json").read_text())
    assert all(p["sha256"] and p["file"] for p in skill["policies"])       # run records both
    files = sorted(str(p) for p in (out / "policies").glob("*.json"))
    assert len(files) == 5
    assert main(["verify", str(out / "general" / "reach_door.json"), *files]) == 0
    assert "options act as the policies at 100.0%" in capsys.readouterr().out
    # renamed copies pair by the policy_id they record
    renamed = []
    for k, f in enumerate(files):
        renamed.append(str(tmp_path / f"copy_{k}.json"))
        shutil.copy(f, renamed[-1])
    assert main(["verify", str(out / "general" / "reach_door.json"), *renamed[::-1], "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["ok"] and rep["execution_precision"] == 1.0


def _doorway_runs(skill, seeds):
    """(runs, arrivals) of every door's option from every doorway where it is available, in held-out cells worlds."""
    from polhom_logic.domain.grid.generate import generate_family
    from polhom_logic.reuse import run_option
    runs = arrived = 0
    for seed in seeds:
        grid = generate_family("cells", seed)
        w = GridWorld(grid, ReachDoor(goal=0))
        doorways = {(d.x, d.y) for d in grid.doors}
        for opt, door in zip(general_options(skill, w), grid.doors):
            for s in np.flatnonzero(opt.available):
                _, x, y, _, _ = w.states[s]
                if (x, y) in doorways and (x, y) != (door.x, door.y):
                    end, _, _, _ = run_option(w, opt, int(s), 0.99)
                    runs += 1
                    arrived += bool(opt.arrived[end])
    return runs, arrived


def test_options_starting_on_a_doorway_beside_doorways_reach_their_door_once_such_worlds_are_seen():
    """KeyCorridor's shape (docs/minigrid.md): the E1 worlds' rules walk into the wall beside a doorway; two
    policies of generated ``cells`` worlds (one-cell rooms, doorways beside doorways) in the abstraction fix it."""
    from polhom_logic.abstraction import abstract_policies
    from polhom_logic.datasets import load_reach_door_policies
    from polhom_logic.domain.grid.generate import generate_family
    from polhom_logic.learning import value_iteration
    from polhom_logic.policy import policy_graph

    def optimal(grid, goal, name):
        w = GridWorld(grid, ReachDoor(goal=goal))
        g = policy_graph(w, value_iteration(w).q)
        g.graph["policy_id"] = name
        return g

    e1 = load_reach_door_policies("e1_two_rooms") + load_reach_door_policies("e1_four_rooms")
    cells = [optimal(generate_family("cells", 1), 3, "cells_1_door3"), optimal(generate_family("cells", 6), 4, "cells_6_door4")]
    held_out = range(100, 104)                     # worlds of the family none of the policies comes from
    runs, arrived = _doorway_runs(abstract_policies(e1, max_states=40).general, held_out)
    assert (runs, arrived) == (69, 37)             # 54%: FORWARD into the wall beside the doorway, and the like
    runs, arrived = _doorway_runs(abstract_policies(e1 + cells, max_states=40).general, held_out)
    assert (runs, arrived) == (32, 32)             # every one arrives, from fewer doorways (the narrower rules)
