"""Rules compiled once = rules interpreted, on every state of the E1 worlds (batch and one state at a time)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polhom_logic.abstraction import abstract_policies
from polhom_logic.domain import GridWorld, ReachDoor
from polhom_logic.features import observations
from polhom_logic.features.observe import observe_one
from polhom_logic.learning import value_iteration
from polhom_logic.domain import door_binding
from polhom_logic.policy import policy_graph
from polhom_logic.rules import Literal, Rule
from polhom_logic.rules.compiled import CompiledRules

E1_WORLDS = ["e1_two_rooms", "e1_four_rooms", "e1_novel_two_rooms", "e1_novel_three_rooms", "e1_novel_four_rooms"]


@pytest.fixture(scope="module")
def general():
    graphs = [policy_graph(w, value_iteration(w)[1]) for w in (GridWorld("e4_types_open", ReachDoor(goal=g)) for g in (0, 1))]
    return abstract_policies(graphs, max_states=40).general


def _interpreted(gp, obs, include_goal=True):
    """The first abstract state whose rule holds, rule by rule (the definition)."""
    held = gp.ruleset.evaluate(obs)
    first = np.full(len(obs["x"]), -1)
    for k, b in enumerate(gp.states):
        if include_goal or not b.is_goal:
            first = np.where((first < 0) & held[b.id], k, first)
    return first


@pytest.mark.parametrize("name", E1_WORLDS)
def test_compiled_equals_interpreted_on_every_state(general, name):
    w = GridWorld(name)
    fast = general.compile()
    for d in w.grid.doors:
        G = door_binding(w.grid, d.index)
        obs = observations(w.attributes, G)
        for include_goal in (True, False):
            expected = _interpreted(general, obs, include_goal)
            assert np.array_equal(fast.state_index(obs, include_goal=include_goal), expected)
        batch = fast.state_index(obs)
        assert (batch >= 0).any() and (batch < 0).any()      # both cases occur
        for s in range(0, w.n_states, 7):                   # one state at a time, scalars only
            raw = {k: int(v[s]) for k, v in w.attributes.items()}
            b, a = fast.decide(raw, G)
            k = batch[s]
            assert (b, a) == ((None, None) if k < 0 else (general.states[k].id, general.states[k].action))


@pytest.mark.parametrize("name", ["e1_four_rooms", "e6_two_floors"])
def test_scalar_observation_equals_the_vectorised_row(name):
    w = GridWorld(name)
    for d in w.grid.doors[:3]:
        G = door_binding(w.grid, d.index)
        obs = observations(w.attributes, G)
        for s in range(w.n_states):
            one = observe_one({k: int(v[s]) for k, v in w.attributes.items()}, G)
            assert {k: int(v[s]) for k, v in obs.items()} == one


def test_the_compiled_form_follows_edits(general):
    gp = abstract_policies([policy_graph(w, value_iteration(w)[1]) for w in
                            (GridWorld("e4_types_open", ReachDoor(goal=g)) for g in (0, 1))], max_states=10).general
    w = GridWorld("e4_types_open")
    G = door_binding(w.grid, 0)
    obs = observations(w.attributes, G)
    before = gp.state_index(obs)
    first = gp.states[0]
    first.action = "TURN-LEFT" if first.action != "TURN-LEFT" else "TURN-RIGHT"
    s = int(np.flatnonzero(before == 0)[0])
    raw = {k: int(v[s]) for k, v in w.attributes.items()}
    assert gp.which(raw, G) == (first.id, first.action)         # not the cached old action
    gp.ruleset.rules[first.id] = Rule(())                       # a rule that never holds
    assert not (gp.state_index(obs) == 0).any()


literals = st.builds(lambda f, op, v: Literal(f, op, v, True) if op != "is" else Literal(f, "is", bool(v % 2)),
                     st.sampled_from(["a", "b", "c"]), st.sampled_from(["<=", "<", ">=", ">", "==", "is"]),
                     st.integers(-3, 3))
rules = st.lists(st.lists(st.lists(literals, max_size=3), min_size=0, max_size=3), min_size=1, max_size=5)


@settings(max_examples=60, deadline=None)
@given(rules, st.lists(st.lists(st.integers(-4, 4), min_size=3, max_size=3), min_size=1, max_size=20))
def test_rule_matrix_equals_rule_evaluation(terms, rows):
    """Random DNF rules (empty conjunctions and empty rules included) on random feature rows."""
    rs = {f"r{i}": Rule(tuple(Rule.conjunction(t).terms[0] for t in r)) for i, r in enumerate(terms)}
    X = np.array(rows, dtype=float)
    c = CompiledRules.from_matrix_columns(rs, ["a", "b", "c"])
    expected = np.column_stack([r.evaluate(X, ["a", "b", "c"]) for r in rs.values()])
    assert np.array_equal(c.holds_matrix(X), expected)
    for i, x in enumerate(X):
        assert np.array_equal(c.holds_vector(x), expected[i])
        hits = np.flatnonzero(expected[i])
        assert c.first_vector(x) == (int(hits[0]) if len(hits) else -1)
    # every row at once, and with some rules not allowed
    first = np.where(expected.any(axis=1), np.argmax(expected, axis=1), -1)
    assert np.array_equal(c.first_matrix(X), first)
    allowed = np.arange(len(rs)) % 2 == 0
    masked = expected & allowed
    assert np.array_equal(c.first_matrix(X, allowed), np.where(masked.any(axis=1), np.argmax(masked, axis=1), -1))


@settings(max_examples=80, deadline=None)
@given(rules, st.lists(st.lists(st.one_of(st.integers(-4, 4), st.just(float("nan"))), min_size=3, max_size=3),
                       min_size=0, max_size=25), st.integers(0, 2**32 - 1))
def test_first_matrix_through_sorted_columns_is_the_row_by_row_pass(terms, rows, seed):
    """The sorted-column path of first_matrix (many rules over many rows) gives the row-by-row kernel's answer,
    NaN features (never inside an interval) and disallowed rules included."""
    from unittest import mock

    from polhom_logic.rules import compiled
    rs = {f"r{i}": Rule(tuple(Rule.conjunction(t).terms[0] for t in r)) for i, r in enumerate(terms)}
    X = np.array(rows, dtype=float).reshape(-1, 3)
    c = CompiledRules.from_matrix_columns(rs, ["a", "b", "c"])
    allowed = np.random.default_rng(seed).random(len(rs)) < 0.7
    expected = c.first_matrix(X, allowed)                      # small: the row-by-row kernel
    with mock.patch.object(compiled, "SORTED_ABOVE", -1):
        got = c.first_matrix(X, allowed)
    assert got.tolist() == expected.tolist()
    held = c.holds_matrix(X) & allowed
    assert expected.tolist() == np.where(held.any(axis=1), np.argmax(held, axis=1), -1).tolist()


@settings(max_examples=60, deadline=None)
@given(st.lists(literals, min_size=1, max_size=4), st.lists(st.lists(st.integers(-4, 4), min_size=3, max_size=3), min_size=1, max_size=30),
       st.integers(0, 2**32 - 1))
def test_rows_where_is_the_conjunction_on_the_rows_in_scope(lits, rows, seed):
    """kernels.rows_where (the abstraction search's check of a trial rule) against the rule's own evaluation."""
    from polhom_logic.kernels import rows_where
    from polhom_logic.rules.compiled import literal_interval
    X = np.asfortranarray(np.array(rows, dtype=float))
    rng = np.random.default_rng(seed)
    in_scope = rng.random(len(X)) < 0.7
    cand = rng.permutation(len(X))[: rng.integers(0, len(X) + 1)]
    cols = ["a", "b", "c"]
    held = Rule.conjunction(lits).evaluate(X, cols)
    iv = [literal_interval(lit) for lit in lits]
    col, lo, hi = np.array([cols.index(lit.feature) for lit in lits]), np.array([a for a, _ in iv]), np.array([b for _, b in iv])
    got = rows_where(X, cand, in_scope, col, lo, hi)
    assert got.tolist() == sorted(int(r) for r in cand if in_scope[r] and held[r])
    # through sorted columns (its candidates: the narrowest literal's rows, or the scope's): every row in scope
    from polhom_logic.kernels import rows_where_sorted
    order = np.argsort(X.T, axis=1, kind="stable")
    got = rows_where_sorted(X, np.take_along_axis(X.T, order, 1), order, in_scope, np.flatnonzero(in_scope), col, lo, hi)
    assert got.tolist() == np.flatnonzero(in_scope & held).tolist()
    # once per distinct row (the search's check on many similar worlds' states): the same rows, with the scope's rows
    # given whole or as a few, so that both of its paths run
    from polhom_logic._arrays import distinct_rows, sorted_columns
    from polhom_logic.kernels import rows_where_distinct
    first, ptr, members = distinct_rows(X)
    U = np.asfortranarray(X[first])
    assert sorted(members.tolist()) == list(range(len(X))) and all(
        (X[members[ptr[u]:ptr[u + 1]]] == X[first[u]]).all() for u in range(len(first)))
    for scope_rows in (np.flatnonzero(in_scope), np.flatnonzero(in_scope)[:1]):
        part = np.zeros(len(X), dtype=bool)
        part[scope_rows] = True
        got = rows_where_distinct(X, U, *sorted_columns(U), ptr, members, part, scope_rows, col, lo, hi)
        assert got.tolist() == np.flatnonzero(part & held).tolist()
