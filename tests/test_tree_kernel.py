"""The compiled tree builder = scikit-learn's DecisionTreeClassifier, tree for tree (kernels.grow_tree)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.tree import DecisionTreeClassifier

from polhom_logic.exceptions import RuleError
from polhom_logic.kernels.tree import RAND_R_MAX, dense_ranks, grow_tree
from polhom_logic.rules import RuleInducer


def _sklearn_tree(X, y, criterion, max_depth, min_samples_leaf, seed):
    t = DecisionTreeClassifier(criterion=criterion, max_depth=max_depth, min_samples_leaf=min_samples_leaf,
                               random_state=seed).fit(X, y).tree_
    return t.children_left, t.children_right, t.feature, t.threshold, t.n_node_samples


def _compiled_tree(X, y, criterion, max_depth, min_samples_leaf, seed, ranked=None, rows=None):
    X32 = np.ascontiguousarray(X, dtype=np.float32)
    rank, value, n_values = dense_ranks(X32 if ranked is None else np.ascontiguousarray(ranked, dtype=np.float32))
    if rows is not None:
        rank = rank[rows]
    left, right, feature, threshold, count = grow_tree(
        X32, y, rank, value, n_values, np.iinfo(np.int32).max if max_depth is None else max_depth, min_samples_leaf,
        criterion != "gini", np.random.RandomState(seed).randint(0, RAND_R_MAX))
    return left, right, feature, threshold, count.sum(axis=1).astype(int)


def _matrix(kind, rng, n, f):
    if kind == "small integers":
        return rng.integers(-3, 4, size=(n, f)).astype(float)
    if kind == "reals":
        return rng.normal(size=(n, f)).round(2)
    if kind == "booleans and a constant":
        X = rng.integers(0, 2, size=(n, f)).astype(float)
        X[:, 0] = 5.0
        return X
    X = rng.normal(size=(n, f))            # values closer than scikit-learn's 1e-7 split apart count as one
    X[:, 0] = 1.0 + rng.integers(0, 2, n) * 5e-8
    return X


@settings(max_examples=120, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 120), f=st.integers(1, 8),
       kind=st.sampled_from(["small integers", "reals", "booleans and a constant", "near ties"]),
       criterion=st.sampled_from(["gini", "entropy", "log_loss"]), max_depth=st.sampled_from([None, 1, 2, 4]),
       min_samples_leaf=st.sampled_from([1, 2, 3]), share=st.floats(0.05, 0.95), extra=st.integers(0, 200))
def test_the_compiled_tree_is_scikit_learns_tree(seed, n, f, kind, criterion, max_depth, min_samples_leaf, share, extra):
    rng = np.random.default_rng(seed)
    X = _matrix(kind, rng, n, f)
    y = rng.random(n) < share
    if y.all() or not y.any():
        y[0] = not y[0]
    want = _sklearn_tree(X, y, criterion, max_depth, min_samples_leaf, seed % 1000)
    got = _compiled_tree(X, y, criterion, max_depth, min_samples_leaf, seed % 1000)
    for a, b, name in zip(want, got, ["children_left", "children_right", "feature", "threshold", "n_node_samples"]):
        assert np.array_equal(a, b), name
    # ranks taken from a larger matrix whose rows X are (as the abstraction search passes them): the same tree
    big = np.vstack([X, _matrix(kind, rng, extra, f)])
    perm = rng.permutation(len(big))
    got = _compiled_tree(X, y, criterion, max_depth, min_samples_leaf, seed % 1000, ranked=big[perm],
                         rows=np.argsort(perm)[:n])
    for a, b in zip(want, got):
        assert np.array_equal(a, b)


def test_a_larger_tree_both_ways_of_reading_a_column():
    """Columns of few values are read off a histogram, of many values off a sort: one tree."""
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.integers(0, 6, 900), rng.normal(size=900), rng.integers(-40, 40, 900), rng.random(900) < 0.5])
    y = (X[:, 0] > 2) & (X[:, 1] < 0.3) | (X[:, 2] % 7 == 0)
    want = _sklearn_tree(X, y, "gini", None, 1, 11)
    got = _compiled_tree(X, y, "gini", None, 1, 11)
    assert len(want[0]) > 100
    for a, b in zip(want, got):
        assert np.array_equal(a, b)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(1, 60), f=st.integers(1, 5))
def test_dense_ranks_are_the_distinct_values_in_order(seed, n, f):
    rng = np.random.default_rng(seed)
    X = np.where(rng.random((n, f)) < 0.5, rng.integers(-5, 5, (n, f)), rng.normal(size=(n, f)) * 100).astype(np.float32)
    X[:, 0] = rng.integers(-10**6, 10**6, n)          # integers too far apart to count: sorted instead
    rank, value, n_values = dense_ranks(np.ascontiguousarray(X))
    for j in range(f):
        distinct, inverse = np.unique(X[:, j], return_inverse=True)
        assert n_values[j] == len(distinct)
        assert np.array_equal(value[j, :n_values[j]], distinct) and np.array_equal(rank[:, j], inverse)


def test_both_builders_give_the_same_rules():
    rng = np.random.default_rng(0)
    X = rng.integers(0, 5, size=(300, 6)).astype(float)
    y = (X[:, 0] >= 3) & (X[:, 2] <= 1) | (X[:, 4] == 0) & (X[:, 5] > 2)
    names = [f"F{j}" for j in range(6)]
    a = RuleInducer(random_state=4).fit(X, y, feature_names=names)
    b = RuleInducer(random_state=4, builder="sklearn").fit(X, y, feature_names=names)
    assert [str(r) for r in a.raw_rules_] == [str(r) for r in b.raw_rules_] and len(a.raw_rules_) > 2
    assert str(a.rule_) == str(b.rule_) and [str(r) for r in a.rules_] == [str(r) for r in b.rules_]
    assert a.estimator_ is None and isinstance(b.estimator_, DecisionTreeClassifier)


@pytest.mark.parametrize("param, value, message", [
    ("builder", "xgboost", r"builder: expected 'compiled' or 'sklearn', got 'xgboost'"),
    ("criterion", "mse", r"criterion: expected 'gini', 'entropy' or 'log_loss', got 'mse'"),
    ("min_samples_leaf", 0, r"min_samples_leaf: expected an int >= 1 or a float in \(0, 1\), got 0"),
    ("min_samples_leaf", 1.5, r"min_samples_leaf: expected an int >= 1 or a float in \(0, 1\), got 1.5"),
])
def test_bad_tree_parameters_are_named(param, value, message):
    with pytest.raises(RuleError, match=message):
        RuleInducer(**{param: value}).fit(np.array([[0.0], [1.0]]), [0, 1])


def test_a_fractional_min_samples_leaf_is_scikit_learns():
    rng = np.random.default_rng(1)
    X = rng.integers(0, 9, size=(200, 3)).astype(float)
    y = X[:, 0] + X[:, 1] > 8
    a = RuleInducer(min_samples_leaf=0.05).fit(X, y)
    b = RuleInducer(min_samples_leaf=0.05, builder="sklearn").fit(X, y)
    assert [str(r) for r in a.raw_rules_] == [str(r) for r in b.raw_rules_]


def test_a_prepared_sample_is_the_sample_prepared():
    """RuleInducer.prepare of rows cut from a prepared larger matrix is what preparing those rows gives, for the tree."""
    rng = np.random.default_rng(2)
    big = np.column_stack([rng.integers(0, 7, 400), rng.normal(size=400).round(1), rng.integers(-3, 3, 400) + 0.5])
    rows = np.sort(rng.choice(400, 120, replace=False))
    X, y = big[rows], big[rows, 0] + big[rows, 1] > 3
    whole = RuleInducer.prepare(big)
    cut, own = RuleInducer.prepare(X, whole, rows), RuleInducer.prepare(X)
    assert np.array_equal(cut[0], own[0]) and np.array_equal(cut[1], own[1])
    a = RuleInducer().fit(X, y, check_input=False, prepared=cut)
    b = RuleInducer().fit(X, y, check_input=False, prepared=own)
    assert [str(r) for r in a.raw_rules_] == [str(r) for r in b.raw_rules_]
    with pytest.raises(RuleError, match=r"^whole, rows: expected RuleInducer.prepare of the larger matrix"):
        RuleInducer.prepare(X, whole)
