"""Value iteration, policy evaluation and Q-learning (thesis Section 3.1)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polhom_logic.domain import GridWorld, parse_map
from polhom_logic.exceptions import PolhomError
from polhom_logic.learning import greedy_policy, policy_evaluation, q_learning, value_gap, value_iteration


def test_value_iteration_golden(two_rooms):
    V, Q = value_iteration(two_rooms)
    assert V[two_rooms.state_id(8, 7, 1)] == pytest.approx(99.75)
    # (6,5,0): F F R F F F, six actions, the last one enters the door
    expected = sum(-0.25 * 0.99**k for k in range(5)) + 0.99**5 * 99.75
    assert V[two_rooms.state_id(6, 5, 0)] == pytest.approx(expected)
    assert np.all(V[two_rooms.goal_mask] == 0)


def test_policy_evaluation_of_the_optimal_policy_is_v_star(two_rooms):
    V, Q = value_iteration(two_rooms)
    np.testing.assert_allclose(policy_evaluation(two_rooms, greedy_policy(Q)), V, atol=1e-8)


def test_a_bad_policy_has_a_gap(two_rooms):
    _, Q = value_iteration(two_rooms)
    always_left = np.zeros_like(Q)
    always_left[:, 1] = 1.0
    assert value_gap(two_rooms, always_left) == pytest.approx(99.75 + 25.0, rel=1e-3)   # -25 forever vs reaching the door


def test_greedy_ties_split_evenly():
    pi = greedy_policy(np.array([[2.0, 2.0, 1.0], [0.0, 1.0, 1.0 - 1e-12]]))
    np.testing.assert_allclose(pi, [[0.5, 0.5, 0.0], [0.0, 0.5, 0.5]])


def test_q_learning_finds_the_optimal_policy_deterministic(two_rooms):
    res = q_learning(two_rooms, steps=1_000_000, seed=3, stop_when_optimal=True)
    assert res.optimal and res.value_gap < 1e-6 and res.steps < 1_000_000
    assert res.checks and res.checks[-1][1] == res.value_gap


def test_q_learning_stochastic_small_world():
    m = parse_map("floor 0:\n#######\n#.....#\n#.X...D\n#.....#\n#######\n", source="small.map")
    w = GridWorld(m, stochastic=True)
    res = q_learning(w, steps=2_000_000, seed=0, stop_when_optimal=True, check_every=20_000)
    assert res.optimal and res.value_gap <= 0.5


def test_visit_count_rate_one_over_n_is_the_slow_choice():
    """The thesis' 1/(1+n) rate (omega=1) against the default omega: documented in docs/learning.md."""
    m = parse_map("floor 0:\n#########\n#.......#\n#.......D\n#.......#\n#########\n", source="room.map")
    w = GridWorld(m, stochastic=True)
    slow = q_learning(w, steps=150_000, seed=0, omega=1.0)
    fast = q_learning(w, steps=150_000, seed=0)
    assert fast.value_gap < slow.value_gap


def test_same_seed_same_q():
    w = GridWorld("e1_two_rooms", stochastic=True)
    a = q_learning(w, steps=30_000, seed=11)
    b = q_learning(w, steps=30_000, seed=11)
    c = q_learning(w, steps=30_000, seed=12)
    assert np.array_equal(a.q, b.q) and not np.array_equal(a.q, c.q)


def test_temperature_decays_then_holds(two_rooms):
    res = q_learning(two_rooms, steps=200_000, seed=0, temperature=5.0, decay=1e-4)
    assert res.temperature < 5.0
    assert res.temperature > 5.0 * np.exp(-1e-4 * 200_000)   # held before the schedule ran out


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"gamma": 1.0}, "gamma: expected a discount in (0, 1), got 1.0"),
        ({"steps": 0}, "steps: expected a positive int, got 0"),
        ({"alpha": 1.5}, "alpha: expected a learning rate in (0, 1] or None, got 1.5"),
        ({"temperature": 0.0}, "temperature, decay: expected temperature > 0 and decay >= 0, got 0.0, 2e-05"),
        ({"nongreedy_target": 1.0}, "nongreedy_target: expected a share in [0, 1), got 1.0"),
        ({"omega": 0.2}, "omega: expected a visit-count exponent in (0.5, 1], got 0.2"),
    ],
)
def test_q_learning_errors_are_pinned(two_rooms, kwargs, message):
    with pytest.raises(PolhomError) as info:
        q_learning(two_rooms, **kwargs)
    assert str(info.value) == message


@st.composite
def small_worlds(draw):
    w, h = draw(st.integers(4, 7)), draw(st.integers(4, 6))
    inner = draw(st.lists(st.lists(st.sampled_from("....X"), min_size=w - 2, max_size=w - 2), min_size=h - 2, max_size=h - 2))
    rows = ["#" * w] + ["#" + "".join(r) + "#" for r in inner] + ["#" * w]
    rows[1] = "#." + rows[1][2:]
    rows[0] = "#D" + rows[0][2:]
    return parse_map("floor 0:\n" + "\n".join(rows) + "\n", source="h.map"), draw(st.booleans())


@given(small_worlds())
@settings(max_examples=25, deadline=None)
def test_optimal_greedy_policy_has_no_gap_and_rows_sum_to_one(case):
    m, stochastic = case
    w = GridWorld(m, stochastic=stochastic)
    np.testing.assert_allclose(w.prob.sum(axis=2), 1.0)
    V, Q = value_iteration(w)
    assert value_gap(w, Q, v_star=V) <= 1e-7
    assert np.all(V <= 99.75 + 1e-9)


def test_sampled_return_agrees_with_the_exact_greedy_return():
    from polhom_logic.learning import greedy_return, sampled_return
    w = GridWorld("e1_two_rooms", stochastic=True)
    _, Q = value_iteration(w)
    exact = greedy_return(w, Q)
    mean, se = sampled_return(w, Q, episodes=2000, seed=1)
    assert abs(mean - exact) < 4 * se + 1e-9 and se > 0


def test_check_every_that_is_not_a_multiple_of_the_block_still_checks_that_often(two_rooms):
    # issue 31: t advances in blocks of 1,000 and `t % check_every == 0` checked 1,500 only at 3,000, 6,000, ...
    res = q_learning(two_rooms, steps=9_000, seed=0, stop_when_optimal=True, check_every=1_500, tol=-1.0)
    assert [t for t, _ in res.checks] == [2_000, 3_000, 5_000, 6_000, 8_000, 9_000]
    res = q_learning(two_rooms, steps=60_000, seed=0, stop_when_optimal=True, check_every=20_000, tol=-1.0)
    assert [t for t, _ in res.checks] == [20_000, 40_000, 60_000]
