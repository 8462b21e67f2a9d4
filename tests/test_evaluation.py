"""Evaluation a reviewer trusts (issue 35): the schedule, censored runs, intervals, tests and transfer metrics."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polhom_logic.exceptions import ParameterError
from polhom_logic.reuse import (Curve, bootstrap_interval, censored_times, compare_times, curve_summary,
                                evaluation_schedule, interquartile_mean, kaplan_meier_median, level_stats,
                                smdp_q_learning, summarise_conditions)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 6_000_000))
def test_the_schedule_resolves_the_start_and_every_percent(steps):
    s = evaluation_schedule(steps)
    assert s[0] == 0 and s[-1] == steps and np.all(np.diff(s) > 0)
    gaps = np.diff(s)
    every = max(1, round(steps * 0.01))
    assert gaps.max() <= every                           # never coarser than 1% of the budget
    early = s[s <= 10_000]
    assert np.all(np.diff(early) <= 500)                 # a level in the first 10,000 steps is resolved to 500


def test_schedule_errors_name_the_parameter():
    with pytest.raises(ParameterError, match=r"^steps: expected a positive int, got 0$"):
        evaluation_schedule(0)
    with pytest.raises(ParameterError, match=r"^share: expected a share of the budget in \(0, 1\], got 2$"):
        evaluation_schedule(100, share=2)


def _curve(steps, returns, optimal=100.0):
    return Curve(np.asarray(steps, dtype=float), np.asarray(returns, dtype=float), optimal, -25.0)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-25, 100), min_size=1, max_size=40), st.integers(1, 5000))
def test_auc_of_evenly_spaced_evaluations_is_their_mean(values, every):
    c = _curve(every * np.arange(1, len(values) + 1), values)
    assert c.auc() == pytest.approx(float(c.normalised().mean()), abs=1e-12)


def test_auc_does_not_weight_a_finely_evaluated_start():
    # nine evaluations in the first 10% at 0, one at the budget at 1: the area is 0.9, not the mean 0.1
    c = _curve([10, 20, 30, 40, 50, 60, 70, 80, 90, 1000], [-25.0] * 9 + [100.0])
    assert c.auc() == pytest.approx(0.91) and c.normalised().mean() == pytest.approx(0.1)


@settings(max_examples=80, deadline=None)
@given(st.lists(st.integers(1, 40), min_size=1, max_size=25), st.data())
def test_kaplan_meier_median_with_censoring_at_the_budget_is_the_lower_median(times, data):
    budget = 50
    censored = data.draw(st.lists(st.booleans(), min_size=len(times), max_size=len(times)))
    t = np.array([budget if c else v for v, c in zip(times, censored)], dtype=float)
    reached = ~np.array(censored)
    got = kaplan_meier_median(t, reached)
    ordered = np.sort(t)
    lower = ordered[(len(t) + 1) // 2 - 1]               # the smallest time with at least half the runs at or before it
    assert got == (None if lower >= budget and not reached[t == lower].any() else float(lower))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(1, 9), min_size=1, max_size=12), st.lists(st.integers(1, 9), min_size=1, max_size=12))
def test_probability_of_improvement_counts_the_pairs(a, b):
    ta, tb = np.array(a, float), np.array(b, float)
    c = compare_times(ta, np.ones(len(a), bool), tb, np.ones(len(b), bool))
    brute = sum((x < y) + 0.5 * (x == y) for x, y in itertools.product(a, b)) / (len(a) * len(b))
    assert c["p_faster"] == pytest.approx(brute)
    assert c["ratio"] == pytest.approx(np.mean(a) / np.mean(b)) and c["ratio_bound"] == "="


def test_ratio_bounds_say_which_side_is_censored():
    t = np.array([100.0, 200.0]); ok = np.array([True, True]); cens = np.array([True, False])
    assert compare_times(t, ok, t, cens)["ratio_bound"] == "≤"          # the baseline's mean is at least its censored mean
    assert compare_times(t, cens, t, ok)["ratio_bound"] == "≥"
    assert compare_times(t, cens, t, cens)["ratio_bound"] == "?"
    c = compare_times(t, cens, t, ok)
    assert (c["runs"], c["base_runs"], c["censored"], c["base_censored"]) == (2, 2, 1, 0)


def test_bootstrap_is_seeded_and_covers_the_estimate():
    x = np.random.default_rng(3).exponential(1000.0, 30)
    assert bootstrap_interval(x, seed=1) == bootstrap_interval(x, seed=1) != bootstrap_interval(x, seed=2)
    lo, hi = bootstrap_interval(x, seed=1)
    assert lo < x.mean() < hi
    with pytest.raises(ParameterError, match=r"^samples: expected at least one value"):
        bootstrap_interval(np.array([]))


def test_level_stats_count_the_runs_that_never_got_there():
    up = _curve([0, 500, 1000], [-25, 95, 95])
    flat = _curve([0, 500, 1000], [-25, -20, 10])
    s = level_stats([up, flat, flat], 0.9)
    assert (s.reached, s.runs, s.censored, s.budget) == (1, 3, 2, 1000.0)
    assert s.mean == 500.0                                  # over the one run that reached it, as named
    assert s.censored_mean == pytest.approx(2500 / 3) and s.km_median is None
    assert s.text() == "≥ 833 (1/3 reached)" and s.text("km_median") == "> 1,000 (1/3 reached)"


def test_transfer_metrics_against_the_baseline():
    fast = _curve([0, 500, 1000], [90.0, 95.0, 100.0])
    slow = _curve([0, 500, 1000], [-25.0, 0.0, 95.0])
    s = summarise_conditions({"primitive": [slow, slow], "general": [fast, fast]})
    g, p = s["general"], s["primitive"]
    assert g["jumpstart"] == pytest.approx(0.92) and p["jumpstart"] == 0.0
    assert g["vs_primitive"]["jumpstart"] == pytest.approx(0.92)
    assert g["vs_primitive"]["transfer_ratio"] == pytest.approx(g["auc"] / p["auc"] - 1)
    assert g["asymptotic"] == 1.0 and g["vs_primitive"]["asymptotic"] == pytest.approx(1 - 0.96)
    assert g["steps_to_90"]["censored_mean"] == 0.0 and g["steps_to_90_ratio"] == 0.0
    assert set(g["vs_primitive"]) == {"steps_to_50", "steps_to_90", "steps_to_99", "transfer_ratio", "jumpstart",
                                      "asymptotic"}
    assert "vs_primitive" not in p


def test_interquartile_mean_is_the_trimmed_mean_of_the_middle_half():
    x = np.arange(1.0, 9.0)                                  # 1..8: the middle half is 3..6
    r = interquartile_mean(x)
    assert r["iqm"] == pytest.approx(4.5) and r["n"] == 8 and r["ci"][0] <= 4.5 <= r["ci"][1]


def test_a_fine_schedule_evaluates_before_learning_and_as_often_as_it_says(two_rooms):
    r = smdp_q_learning(two_rooms, steps=3000, eval_at="fine", seed=0)
    assert r.curve.steps.tolist() == evaluation_schedule(3000).tolist()
    s = curve_summary([r.curve])
    assert s.jumpstart == pytest.approx(r.curve.normalised()[0])
    # explicit points are the old every-N schedule when they are its multiples
    a = smdp_q_learning(two_rooms, steps=3000, eval_every=1000, seed=4)
    b = smdp_q_learning(two_rooms, steps=3000, eval_at=[1000, 2000, 3000], seed=4)
    assert a.curve.returns.tolist() == b.curve.returns.tolist()
    # "every": step 0 (the jumpstart) and then the every-N points, the learner untouched
    c = smdp_q_learning(two_rooms, steps=3000, eval_every=1000, eval_at="every", seed=4)
    assert c.curve.steps.tolist() == [0, 1000, 2000, 3000]
    assert c.curve.returns.tolist()[1:] == a.curve.returns.tolist() and np.array_equal(c.q, a.q)


def test_eval_at_errors_name_the_parameter(two_rooms):
    with pytest.raises(ParameterError, match=r"^eval_at: expected 'fine', 'every' or increasing steps"):
        smdp_q_learning(two_rooms, steps=100, eval_at="often")
    with pytest.raises(ParameterError, match=r"^eval_at: expected increasing whole steps from 0 to the budget \(100\), "
                                             r"got \[50, 50\]$"):
        smdp_q_learning(two_rooms, steps=100, eval_at=[50, 50])


def test_censored_times_of_curves_without_the_level():
    flat = _curve([100, 200], [0.0, 1.0])
    t, ok = censored_times([flat], 0.5)
    assert t.tolist() == [200.0] and ok.tolist() == [False]


def test_tables_print_bounds_and_the_runs_each_side_never_a_subset_mean():
    """Issue 35: where primitive runs never reach 90% the ratio is an upper bound and says so; where no run of either
    side does, no ratio is printed."""
    from polhom_logic.experiments.tables import table_lines
    steps = [0, 500, 1000]
    never = _curve(steps, [-25.0, -20.0, 0.0])
    late = _curve(steps, [-25.0, 0.0, 95.0])
    fast = _curve(steps, [-25.0, 95.0, 95.0])
    s = summarise_conditions({"primitive": [never] * 9 + [late], "general": [fast] * 10})
    row = next(line for line in table_lines({"w": s}, "world") if "| general |" in line)
    cells = [c.strip() for c in row.split("|")]
    assert cells[5] == "500 (10/10)"                                             # steps to 90%: every run counted
    assert cells[6] == "≤ 0.50 (10 vs 10 runs; 9 of primitive censored)"        # no spread: no interval
    prim = next(line for line in table_lines({"w": s}, "world") if "| primitive |" in line)
    assert "≥ 1,000 (1/10)" in prim
    s2 = summarise_conditions({"primitive": [never] * 3, "general": [never] * 3})
    row2 = next(line for line in table_lines({"w": s2}, "world") if "| general |" in line)
    assert "— (no run reached it: 3 vs 3)" in row2
