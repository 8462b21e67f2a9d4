"""Utility (thesis Chapter 5): the worked example, an oracle for decisions, the properties the thesis asks for."""

from functools import lru_cache

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polhom_logic.abstraction import abstract_policies, prepare
from polhom_logic.domain import GridWorld, ReachDoor, parse_map
from polhom_logic.exceptions import ParameterError, PolhomError
from polhom_logic.learning import value_iteration
from polhom_logic.policy import policy_graph
from polhom_logic.utility import (TaskSample, UtilityGain, candidate_splits, choose_action_set, conflicts,
                                  exploration_weights, incremental_utility, sample_tasks, utility)
from polhom_logic.utility.estimate import _terms

CORRIDOR = "floor 0:\n######\n#....D\n######\n"
E, S, W, N = 0, 1, 2, 3


@lru_cache(maxsize=None)
def _corridor():
    w = GridWorld(parse_map(CORRIDOR, source="corridor.map"), ReachDoor(goal=0))
    return w, prepare([policy_graph(w, value_iteration(w)[1])])[0]


def _option(w, states, reproduces=True):
    on = np.zeros(w.n_states, dtype=bool)
    on[states] = True
    return on, (on.copy() if reproduces else np.zeros_like(on))


@lru_cache(maxsize=None)
def _two_door_graphs():
    return tuple(policy_graph(w, value_iteration(w)[1])
                 for w in (GridWorld("e4_types_open", ReachDoor(goal=g)) for g in (0, 1)))


def test_worked_example_by_hand():
    w, base = _corridor()
    sid = lambda x, o: w.state_id(x, 1, o)     # noqa: E731
    h1 = [sid(1, E), sid(2, E), sid(3, E), sid(4, E)]
    h2 = [sid(2, W), sid(2, N), sid(2, E), sid(3, E), sid(4, E)]
    task = TaskSample(base, np.array(h1 + h2), np.array([0, 4]), np.array([4, 9]))
    A = _option(w, [sid(2, E), sid(3, E), sid(4, E)])
    Nv = _option(w, [sid(1, E), sid(2, W)], reproduces=False)
    e_dec = 4.5
    u = utility([A], [task])
    assert u.value == pytest.approx(((2 - 0.25) + (2 - 0.4)) / 2 / e_dec)
    assert u.saved == pytest.approx(2 / e_dec) and u.complexity == 0
    assert u.penalty == pytest.approx((0.25 + 0.4) / 2 / e_dec)
    dup = utility([A, A], [task])
    assert dup.value == pytest.approx(((2 - 1 - 0.5) + (2 - 1 - 0.8)) / 2 / e_dec)
    assert dup.complexity == pytest.approx(1 / e_dec)
    assert utility([A, Nv], [task]).value == pytest.approx(((2 - 1.25) + (2 - 1.4)) / 2 / e_dec)
    assert incremental_utility(A, [A], [task]) < 0
    assert utility([], [task]).value == 0.0


def _brute_decisions(match: list, avail: list) -> tuple[int, int]:
    """Fewest decisions for one trajectory, over every way to use the options (stretches of any length), and
    the decision complexity of the fewest-decision decomposition that takes the longest stretch first: at
    each decision point, every available option beyond the first is a redundant choice."""
    L = len(match[0]) if match else 0

    def all_ways(t):                        # every decomposition of [t, L): list of (decision points)
        if t == L:
            return [[]]
        out = [[t] + rest for rest in all_ways(t + 1)]          # a primitive step
        for m in match:
            k = 0
            while t + k < L and m[t + k]:
                k += 1
                out += [[t] + rest for rest in all_ways(t + k)]  # the option, for k of its steps
        return out

    ways = all_ways(0)
    fewest = min(len(w) for w in ways)
    # longest stretch first: the lexicographically largest sequence of stretch lengths
    chosen = max((w for w in ways if len(w) == fewest), key=lambda w: [b - a for a, b in zip(w, w[1:] + [L])])
    dc = sum(max(sum(bool(a[t]) for a in avail) - 1, 0) for t in chosen) if len(match) > 1 else 0
    return fewest, dc


@settings(max_examples=150, deadline=None)
@given(st.integers(1, 3), st.lists(st.integers(1, 8), min_size=1, max_size=4), st.data())
def test_decisions_match_a_brute_force_oracle(n_opts, lengths, data):
    w, base = _corridor()
    total = sum(lengths)
    states = np.zeros(total, dtype=np.int64)
    ends = np.cumsum(lengths)
    task = TaskSample(base, states, ends - np.array(lengths), ends)
    match = [np.array(data.draw(st.lists(st.booleans(), min_size=total, max_size=total))) for _ in range(n_opts)]
    avail = [m | np.array(data.draw(st.lists(st.booleans(), min_size=total, max_size=total))) for m in match]
    saved, dc, _ = _terms(task, avail, match)
    for h, (a, b) in enumerate(zip(task.starts, task.ends)):
        dec, complexity = _brute_decisions([m[a:b] for m in match], [x[a:b] for x in avail])
        assert saved[h] == lengths[h] - dec
        assert dc[h] == complexity


def test_duplicate_and_empty_general_policies_add_nothing():
    graphs = list(_two_door_graphs())
    gp = abstract_policies(graphs, max_states=30).general
    nothing = abstract_policies(graphs, max_states=0).general          # the goal only: never available
    tasks = sample_tasks(graphs, 300, seed=0)
    assert utility([gp], tasks).value > 0
    assert incremental_utility(gp, [gp], tasks) <= 0
    assert utility([nothing], tasks).value <= 0
    assert incremental_utility(nothing, [gp], tasks) <= 0


def test_choices_that_are_never_useful_lower_utility():
    graphs = list(_two_door_graphs())
    gp = abstract_policies(graphs, max_states=30).general
    tasks = sample_tasks(graphs, 300, seed=0)
    base = utility([gp], tasks).value
    for t in tasks:
        assert t.base.n_states == tasks[0].base.n_states
    useless = (~tasks[0].base.terminal, np.zeros(tasks[0].base.n_states, dtype=bool))   # everywhere, reproduces nothing
    assert utility([gp, useless], tasks).value < base
    assert utility([useless], tasks).value < 0


def test_sampling_is_seeded_and_stratified():
    graphs = list(_two_door_graphs())
    a, b = sample_tasks(graphs, seed=3), sample_tasks(graphs, seed=3)
    assert all(np.array_equal(x.states, y.states) for x, y in zip(a, b))
    assert not np.array_equal(a[0].states, sample_tasks(graphs, seed=4)[0].states)
    base = a[0].base
    live = set(np.flatnonzero(base.initiation & ~base.terminal))
    assert set(a[0].states[a[0].starts].tolist()) == live          # one trajectory from every start state
    assert len(live) < int((~base.terminal).sum())                  # the other door's cell is no start
    assert not base.terminal[a[0].states].any()                     # decision states only
    assert utility([], a).trajectories == sum(int((t.base.initiation & ~t.base.terminal).sum()) for t in a)
    g = abstract_policies(graphs, max_states=10).general
    assert utility([g], a).value == utility([g], b).value


def test_scorer_total_equals_the_utility_of_its_result():
    graphs = list(_two_door_graphs())
    tasks = sample_tasks(graphs, seed=0)
    res = abstract_policies(graphs, scorer=UtilityGain(tasks), max_states=40)
    assert res.scorer.total == pytest.approx(utility([res.general], tasks).value, abs=1e-12)
    assert res.steps[0]["score"] <= 0 < res.steps[1]["score"]      # one reproduced step saves nothing yet


def test_a_scorer_fork_is_independent_though_it_shares_arrays_until_written():
    """UtilityGain.fork copies a policy's arrays only when one side commits to them: each side sees its own commits."""
    graphs = list(_two_door_graphs())
    bases = prepare(graphs)
    tasks = sample_tasks(graphs, seed=0)
    parent = UtilityGain(tasks)
    live = [np.flatnonzero(~b.terminal & ~b.goal) for b in bases]
    parent.commit({0: live[0][:5]}, "FORWARD")
    snapshot = [a.copy() for a in parent.m]
    child = parent.fork()
    assert child.m[1] is parent.m[1]                                  # shared until written
    child.commit({0: live[0][5:9], 1: live[1][:4]}, "FORWARD")
    assert all(np.array_equal(a, b) for a, b in zip(parent.m, snapshot))   # the parent does not see the child's
    assert not np.array_equal(child.m[0], parent.m[0]) and not np.array_equal(child.m[1], parent.m[1])
    parent.commit({1: live[1][4:8]}, "FORWARD")                       # nor the child the parent's
    fresh = UtilityGain(tasks)
    fresh.commit({0: live[0][:5]}, "FORWARD")
    fresh.commit({0: live[0][5:9], 1: live[1][:4]}, "FORWARD")
    assert all(np.array_equal(a, b) for a, b in zip(child.m, fresh.m)) and child.total == pytest.approx(fresh.total)
    assert child.gain({1: live[1][4:8]}) == pytest.approx(fresh.gain({1: live[1][4:8]}))


def test_errors_name_the_parameter():
    graphs = list(_two_door_graphs())
    with pytest.raises(PolhomError, match=r"^n: expected a positive number of trajectories per policy, got 0$"):
        sample_tasks(graphs, 0)
    with pytest.raises(PolhomError, match=r"^weights: expected 2 non-negative task weights"):
        sample_tasks(graphs, 5, weights=[1.0])
    tasks = sample_tasks(graphs, 5)
    with pytest.raises(PolhomError, match=r"skill: expected two boolean arrays over the \d+ states of"):
        utility([(np.zeros(3, bool), np.zeros(3, bool))], tasks)
    with pytest.raises(PolhomError, match=r"^tasks: expected at least one sampled task$"):
        utility([], [])
    with pytest.raises(PolhomError, match=r"^scorer: UtilityGain's tasks must be sampled from the policies"):
        abstract_policies(graphs, scorer=UtilityGain(tasks[:1]))


@settings(max_examples=60, deadline=None)
@given(st.integers(4, 7), st.data())
def test_candidate_splits_are_partitions_with_tight_blocks(n, data):
    vals = data.draw(st.lists(st.floats(0, 1), min_size=n * (n - 1) // 2, max_size=n * (n - 1) // 2))
    rates = np.zeros((n, n))
    rates[np.triu_indices(n, 1)] = vals
    rates = rates + rates.T
    for part in candidate_splits(list(range(n)), rates, max_types=3, min_block=1):
        assert sorted(x for b in part for x in b) == list(range(n)) and 2 <= len(part) <= 3
        # complete linkage: inside a block no pair conflicts more than the level at which blocks would join
        inside = max((rates[i, j] for b in part for i in b for j in b), default=0.0)
        joins = min(max(rates[i, j] for i in a for j in b) for a in part for b in part if a is not b)
        assert inside <= joins + 1e-12


def test_conflicts_are_symmetric_and_zero_for_one_world_two_goals_far_apart():
    graphs = list(_two_door_graphs())
    res = abstract_policies(graphs, max_states=5)
    rates = conflicts(res)
    assert rates.shape == (2, 2) and rates[0, 1] == rates[1, 0] and np.all(np.diag(rates) == 0)
    assert rates[0, 1] == 0.0          # the same task twice, goals in different rooms: nothing conflicts


def test_action_set_gives_a_duplicate_no_place():
    graphs = list(_two_door_graphs())
    gp = abstract_policies(graphs, max_states=30).general
    small = abstract_policies(graphs, max_states=8).general
    aset = choose_action_set({"reach_door": gp, "copy": gp, "small": small}, graphs, trajectories=200, seed=0)
    assert aset.chosen == ["copy"] or aset.chosen == ["reach_door"]
    assert all(g <= 0 for g in aset.rejected.values()) and len(aset.rejected) == 2
    assert aset.weights == {aset.chosen[0]: 2.0}
    assert exploration_weights({"a": 0.0}) == {}
    with pytest.raises(PolhomError, match=r"^boost: expected a number >= 1, got 0.5$"):
        exploration_weights({"a": 1.0}, boost=0.5)
    with pytest.raises(PolhomError, match=r"^history: expected at least one task$"):
        choose_action_set({"a": gp}, [])


def test_a_skill_of_another_kind_is_judged_on_a_cleaning_task_under_every_binding_of_its_kind():
    """CLEAN ROOMS is made of reaching doors, picking and dropping: a door skill is judged there as its options are
    offered, one per door (available where one of them is, reproducing where one of those reproduces the policy);
    on a task of another single kind (PICK OBJECT) it is still never available."""
    from polhom_logic.datasets import load_reach_door_skill
    from polhom_logic.domain import CleanRooms, PickObject
    from polhom_logic.domain.grid.generate import generate_map
    from polhom_logic.features import graph_observations
    from polhom_logic.domain import door_binding
    from polhom_logic.utility.estimate import option_table
    grid = parse_map(generate_map(seed=3, rooms=3, size=(13, 9), objects=1, trash=1, name="clean3").text)
    assert len(grid.doors) >= 2
    skill = load_reach_door_skill()
    clean = GridWorld(grid, CleanRooms())
    graph = policy_graph(clean, value_iteration(clean).q)
    task = sample_tasks([graph], 20, seed=0)[0]
    avail, ok = option_table(skill, task)
    want_a = np.zeros(clean.n_states, dtype=bool)
    want_ok = want_a.copy()
    for k in range(len(grid.doors)):
        acts = skill.actions(graph_observations(graph, door_binding(grid, k)))
        a = np.array([x is not None for x in acts]) & ~task.base.terminal
        want_a |= a
        want_ok |= a & np.array([x in task.base.actions[s] for s, x in enumerate(acts)])
    assert np.array_equal(avail, want_a) and np.array_equal(ok, want_ok)
    assert ok.sum() > 0 and (ok <= avail).all()
    pick = GridWorld(grid, PickObject(obj=0))
    pick_task = sample_tasks([policy_graph(pick, value_iteration(pick).q)], 20, seed=0)[0]
    assert not option_table(skill, pick_task)[0].any()


def test_task_types_refuse_an_unconverged_policy_unless_allowed_and_then_flag_it():
    # E5's stochastic Task 2 policies do not all converge; the experiment uses them flagged, as E1-E3 and E6 do
    from polhom_logic.datasets import load_reach_door_policies
    from polhom_logic.utility import identify_task_types
    graphs = load_reach_door_policies()
    graphs[1].graph.update(converged=False, value_gap=0.8)
    with pytest.raises(ParameterError, match=r"policies: 'open_door1' did not converge \(value gap 0\.8\)"):
        identify_task_types(graphs, max_depth=0, eval_trajectories=50, max_states=5)
    tt = identify_task_types(graphs, max_depth=0, eval_trajectories=50, max_states=5, allow_unconverged=True)
    assert tt.root.general.search["unconverged"] == ["open_door1"]
