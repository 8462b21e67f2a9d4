"""Rules (thesis Section 6.3): induction, simplification, export and safe import."""

import builtins
import json
import sqlite3

import numpy as np
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from polhom_logic.domain import GridWorld
from polhom_logic.exceptions import NotFittedError, RuleError, SkillFormatError
from polhom_logic.features import FeatureSpace, observations
from polhom_logic.learning import value_iteration
from polhom_logic.domain import goal_binding
from polhom_logic.policy import policy_graph, policy_matrix
from polhom_logic.rules import (Conjunction, Literal, Rule, RuleInducer, RuleSet, export_ruleset, load_ruleset,
                                ruleset_from_json, ruleset_to_json, save_ruleset, simplify_conjunction, simplify_rule,
                                to_latex, to_python, to_sql, to_sympy, to_text)

S1_RAW = [Literal("DTF", ">", 1, True), Literal("DTF", "<=", 2, True), Literal("ADFG", ">", 4, True),
          Literal("ADFG", "<=", 5, True), Literal("ALHG", "is", False)]


def test_golden_thesis_rule_s1():
    assert str(simplify_rule(Rule.conjunction(S1_RAW))) == "DTF = 2 ∧ ADFG = 5 ∧ ¬ALHG"


@pytest.mark.parametrize("lits, text", [
    ([Literal("DTF", ">", 1.5, True), Literal("DTF", "<=", 2.5, True)], "DTF = 2"),
    ([Literal("DTF", ">", 1.5, True)], "DTF ≥ 2"),
    ([Literal("DTF", "<=", -0.5, True)], "DTF ≤ -1"),
    ([Literal("DTF", ">", 0.5, True), Literal("DTF", ">", 2.5, True), Literal("DTF", "<=", 7.5, True)], "DTF ≥ 3 ∧ DTF ≤ 7"),
    ([Literal("x", ">", 0.5), Literal("x", "<=", 2.0)], "x > 0.5 ∧ x ≤ 2"),
    ([Literal("x", ">=", 2.0), Literal("x", "<=", 2.0)], "x = 2"),
    ([Literal("b", "is", True), Literal("b", "is", True)], "b"),
])
def test_interval_merging(lits, text):
    assert str(simplify_conjunction(Conjunction(tuple(lits)))) == text


def test_unsatisfiable_conjunction():
    assert simplify_conjunction(Conjunction((Literal("DTF", ">", 2.5, True), Literal("DTF", "<=", 2.2, True)))) is None
    assert simplify_conjunction(Conjunction((Literal("b", "is", True), Literal("b", "is", False)))) is None


def test_implied_literal_is_dropped_only_when_training_values_stay():
    X = np.array([[0, 1], [1, 1], [2, 0], [3, 0]], dtype=float)    # b == (x <= 1) on these states
    c = Conjunction((Literal("x", "<=", 1, True), Literal("b", "is", True)))
    s = simplify_conjunction(c, training=(X, ["x", "b"]))
    assert str(s) == "x ≤ 1"
    assert np.array_equal(s.evaluate(X, ["x", "b"]), c.evaluate(X, ["x", "b"]))


def test_simplify_logic_limit_is_loud():
    terms = tuple(Conjunction((Literal(f"b{i}", "is", True),)) for i in range(9))
    with pytest.raises(RuleError, match=r"the rule's union has 9 atoms; sympy's simplify_logic minimises only up to 8 unless forced"):
        simplify_rule(Rule(terms))
    assert len(simplify_rule(Rule(terms), force=True).terms) == 9


def test_union_absorption_through_sympy():
    a, b = Literal("a", "is", True), Literal("b", "is", True)
    r = simplify_rule(Rule((Conjunction((a,)), Conjunction((a, b)))))
    assert str(r) == "a"


literal = st.one_of(
    st.builds(lambda f, op, v: Literal(f, op, v / 2, True), st.sampled_from(["p", "q", "r"]),
              st.sampled_from(["<=", "<", ">=", ">", "=="]), st.integers(-10, 10)),
    st.builds(lambda f, v: Literal(f, "is", v), st.sampled_from(["a", "b"]), st.booleans()),
)


def _random_states(rng, n: int):
    """``n`` random integer states over the features ``literal`` draws: three numbers in -6..6, two bits."""
    X = np.column_stack([rng.integers(-6, 7, n) for _ in range(3)] + [rng.integers(0, 2, n) for _ in range(2)])
    return X.astype(float), ["p", "q", "r", "a", "b"]


@given(st.lists(literal, min_size=1, max_size=10), st.integers(0, 2**32 - 1))
@settings(max_examples=200, deadline=None)
def test_simplification_keeps_the_value_on_random_integer_states(lits, seed):
    rng = np.random.default_rng(seed)
    X, cols = _random_states(rng, 300)
    conj = Conjunction(tuple(lits))
    want = conj.evaluate(X, cols)
    for training in (None, (X, cols)):
        s = simplify_conjunction(conj, training=training)
        got = np.zeros(len(X), dtype=bool) if s is None else s.evaluate(X, cols)
        assert np.array_equal(got, want), (str(conj), str(s))


def _prune_loop(lits, X, cols, pos, neg):
    """The greedy prune as it reads: try dropping each literal, keep the drop that admits most positives."""
    keep = list(range(len(lits)))
    M = np.stack([lit.evaluate(X[:, cols.index(lit.feature)]) for lit in lits])
    while keep:
        best = None
        for k, i in enumerate(keep):
            rest = keep[:k] + keep[k + 1:]
            sat = M[rest].all(axis=0) if rest else np.ones(len(X), dtype=bool)
            if not sat[neg].any() and (best is None or (int(sat[pos].sum()), k) > best[0]):
                best = ((int(sat[pos].sum()), k), i)
        if best is None:
            break
        keep.remove(best[1])
    return [lits[i] for i in keep]


@given(st.lists(literal, max_size=12), st.integers(0, 2**32 - 1))
@settings(max_examples=200, deadline=None)
def test_the_vectorised_prune_and_implied_literal_drop_equal_their_plain_loops(lits, seed):
    from polhom_logic.rules.induce import _prune
    from polhom_logic.rules.simplify import _drop_implied
    rng = np.random.default_rng(seed)
    X, cols = _random_states(rng, 80)
    pos = rng.random(80) < 0.4
    assert _prune(lits, X, cols, pos, ~pos) == (_prune_loop(lits, X, cols, pos, ~pos) if lits else [])
    target = Conjunction(tuple(lits)).evaluate(X, cols)
    kept = list(lits)
    for lit in reversed(lits):                   # last first, as the docstring says
        trial = [k for k in kept if k is not lit]
        if np.array_equal(Conjunction(tuple(trial)).evaluate(X, cols), target):
            kept = trial
    assert _drop_implied(lits, X, cols) == kept


@pytest.fixture(scope="module")
def forward_data():
    """States of e1_two_rooms where FORWARD is the only optimal action (positives) vs the rest."""
    w = GridWorld("e1_two_rooms")
    obs = observations(w.attributes, goal_binding(w))
    space = FeatureSpace("door").fit(obs)
    X = space.transform(obs)
    pi = policy_matrix(policy_graph(w, value_iteration(w)[1]))
    live = ~w.goal_mask
    return space, X[live], (pi[live, 0] == 1.0), obs


def test_inducer_rules_exclude_every_negative_and_keep_training_values(forward_data):
    space, X, y, _ = forward_data
    ind = RuleInducer(random_state=0).fit(X, y, features=space.features_)
    cols = space.names_
    assert ind.rules_ and all(not r.evaluate(X, cols)[~y].any() for r in ind.rules_)
    union = np.zeros(len(y), dtype=bool)
    for r in ind.rules_:
        union |= r.evaluate(X, cols)
    # the leaves together cover every positive that no negative shares its feature vector with
    neg_rows = {row.tobytes() for row in X[~y]}
    separable = np.array([yy and row.tobytes() not in neg_rows for row, yy in zip(X, y)])
    assert separable.sum() > 0.9 * y.sum() and union[separable].all()
    for raw in ind.raw_rules_:                       # simplification alone keeps training values
        simple = simplify_conjunction(raw.terms[0], training=(X, cols))
        assert np.array_equal(simple.evaluate(X, cols), raw.evaluate(X, cols))
    assert len(ind.rules_[0].literals) <= len(ind.raw_rules_[0].literals)


def test_single_consistent_conjunction_when_one_exists():
    """A target that is a conjunction is found exactly, with only the literals it needs."""
    rng = np.random.default_rng(0)
    X = np.column_stack([rng.integers(-5, 6, 2000), rng.integers(0, 11, 2000), rng.integers(0, 2, 2000),
                         rng.integers(-5, 6, 2000)]).astype(float)
    y = (X[:, 0] == 2) & (X[:, 1] <= 5) & (X[:, 2] == 0)
    ind = RuleInducer().fit(X, y, feature_names=["DTF", "ADFG", "ALHG", "noise"],
                            feature_kinds=["number", "number", "boolean", "number"])
    assert ind.consistent_ and set(ind.rule_.features) == {"DTF", "ADFG", "ALHG"}
    assert np.array_equal(ind.predict(X), y)


def test_inducer_estimator_contract():
    ind = RuleInducer(max_depth=3)
    assert ind.max_depth == 3 and not hasattr(ind, "rule_")
    with pytest.raises(NotFittedError, match=r"this RuleInducer is not fitted yet: call fit\(X, y, \.\.\.\) first"):
        ind.predict(np.zeros((1, 1)))
    X = np.array([[0.0], [1.0]])
    assert ind.fit(X, [False, True]) is ind
    with pytest.raises(RuleError, match=r"y: expected 2 labels \(one per row of X\), got shape \(3,\)"):
        RuleInducer().fit(X, [0, 1, 1])
    with pytest.raises(RuleError, match=r"y: no positive state to find a rule for"):
        RuleInducer().fit(X, [0, 0])
    with pytest.raises(RuleError, match=r"X: contains NaN or infinite values"):
        RuleInducer().fit(np.array([[np.nan], [1.0]]), [0, 1])
    with pytest.raises(RuleError, match=r"max_depth: expected a positive int or None, got 0"):
        RuleInducer(max_depth=0).fit(X, [0, 1])


def test_literal_errors():
    with pytest.raises(RuleError, match=r"literal on 'x': unknown operator '=>' \(known: <=, <, >=, >, ==, is\)"):
        Literal("x", "=>", 1)
    with pytest.raises(RuleError, match=r"literal on 'b': 'is' takes True or False, got 1"):
        Literal("b", "is", 1)
    with pytest.raises(RuleError, match=r"literal on 'x': expected a finite number after '<=', got inf"):
        Literal("x", "<=", float("inf"))


@pytest.fixture(scope="module")
def ruleset(forward_data):
    space, X, y, obs = forward_data
    ind = RuleInducer().fit(X, y, features=space.features_)
    s1 = simplify_rule(Rule.conjunction(S1_RAW))
    return RuleSet.from_space(space, {"S1": s1, **{f"F{i}": r for i, r in enumerate(ind.rules_[:4])}}, title="test")


def test_printers(ruleset):
    s1 = ruleset.rules["S1"]
    assert to_text(s1) == "DTF = 2 ∧ ADFG = 5 ∧ ¬ALHG"
    assert to_text(s1, ascii=True) == "DTF = 2 and ADFG = 5 and not ALHG"
    assert to_latex(s1) == r"\mathit{DTF} = 2 \land \mathit{ADFG} = 5 \land \neg \mathit{ALHG}"
    assert to_sql(s1) == 'CASE WHEN ("DTF" = 2 AND "ADFG" = 5 AND "ALHG" = 0) THEN 1 ELSE 0 END'
    assert str(to_sympy(s1)) == "~ALHG & Eq(ADFG, 5) & Eq(DTF, 2)"
    raw = to_sympy(s1, ruleset.features)
    assert raw.free_symbols and all(s.name in ("x", "y", "fx", "fy", "goal_x", "goal_y") for s in raw.free_symbols)
    md = export_ruleset(ruleset, "markdown")
    assert md.splitlines()[2] == "| S1 | DTF = 2 ∧ ADFG = 5 ∧ ¬ALHG | DTF, ADFG, ALHG |"
    assert export_ruleset(ruleset, "latex").startswith("\\begin{aligned}")
    with pytest.raises(RuleError, match=r"format: expected one of text, ascii, markdown, latex, python, sql, sympy, json, got 'pdf'"):
        export_ruleset(ruleset, "pdf")


def test_python_export_agrees_with_the_rule_on_every_state(ruleset, forward_data):
    space, X, y, obs = forward_data
    X = ruleset.transform(obs)
    cols = [f.name for f in ruleset.features]
    namespace = {}
    exec(export_ruleset(ruleset, "python"), namespace)   # our own generated source, in a test
    for rid, rule in ruleset.rules.items():
        fn = namespace[rid]
        want = rule.evaluate(X, cols)
        got = np.array([fn(dict(zip(cols, row))) for row in X])
        assert np.array_equal(got, want), rid


def test_sql_export_agrees_with_the_rule(ruleset, forward_data):
    _, _, _, obs = forward_data
    X = ruleset.transform(obs)
    cols = [f.name for f in ruleset.features]
    db = sqlite3.connect(":memory:")
    db.execute("CREATE TABLE s (" + ", ".join('"' + c.replace('"', '""') + '" REAL' for c in cols) + ")")
    db.executemany("INSERT INTO s VALUES (" + ",".join("?" * len(cols)) + ")", X.tolist())
    for rid, rule in ruleset.rules.items():
        got = np.array([r[0] for r in db.execute(f"SELECT {to_sql(rule)} FROM s")], dtype=bool)
        assert np.array_equal(got, rule.evaluate(X, cols)), rid
    first = [r[0] for r in db.execute(f"SELECT {export_ruleset(ruleset, 'sql')} FROM s")]
    evals = ruleset.evaluate(obs)
    for i, v in enumerate(first):
        holding = [rid for rid in ruleset.rules if evals[rid][i]]
        assert v == (holding[0] if holding else None)


def test_json_round_trip_is_identical(tmp_path, ruleset, forward_data):
    _, _, _, obs = forward_data
    doc = ruleset_to_json(ruleset)
    again = ruleset_from_json(json.loads(json.dumps(doc)))
    assert ruleset_to_json(again) == doc
    p = tmp_path / "rules.json"
    save_ruleset(ruleset, p)
    back = load_ruleset(p)
    before, after = ruleset.evaluate(obs), back.evaluate(obs)
    assert before.keys() == after.keys() and all(np.array_equal(before[k], after[k]) for k in before)
    assert str(back.rules["S1"]) == "DTF = 2 ∧ ADFG = 5 ∧ ¬ALHG"


def _hostile(doc, path_edit):
    d = json.loads(json.dumps(doc))
    path_edit(d)
    return d


def _nest(depth):
    t = {"attr": "A"}
    for _ in range(depth):
        t = {"op": "neg", "args": [t]}
    return t


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["features"][0]["expr"].update(op="__import__('os').system('echo x')"), r"\$\.features\[0\]\.expr\.op: unknown operator"),
    (lambda d: d["features"][0].update(expr={"op": "eval", "args": [{"int": 1}]}), r"\$\.features\[0\]\.expr\.op: unknown operator 'eval'"),
    (lambda d: d["attributes"].update({"os.system('x')": {"kind": "number", "raw": ["x"]}}), r"\$\.attributes\.os\.system\('x'\): expected an identifier"),
    (lambda d: d["attributes"]["A"].update(raw=["lambda", "y"]), r"\$\.attributes\.A\.raw\[0\]: expected an identifier \(letters, digits, '_'\), got 'lambda'"),
    (lambda d: d["attributes"]["A"].update(raw=["x; import os", "y"]), r"\$\.attributes\.A\.raw\[0\]: expected an identifier"),
    (lambda d: d["rules"][0]["any"][0][0].update(value="2"), r"\$\.rules\[0\]\.any\[0\]\[0\]\.value: '2' is not of type 'number', 'boolean'"),
    (lambda d: d["rules"][0]["any"][0][0].update(op="~="), r"\$\.rules\[0\]\.any\[0\]\[0\]\.op: '~=' is not one of \['<=', '<', '>=', '>', '==', 'is'\]"),
    (lambda d: d["rules"][0]["any"][0][0].update(feature="nope"), r"\$\.rules\[0\]\.any\[0\]\[0\]\.feature: unknown feature 'nope'"),
    (lambda d: d.update(version=2), r"\$\.version: expected 1, got 2"),
    (lambda d: d.update(extra=1), r"\$: Additional properties are not allowed \('extra' was unexpected\)"),
    (lambda d: d["features"][0].update(expr=_nest(40)), r"expression nested deeper than 32"),
    (lambda d: d["features"][0].update(kind="boolean"), r"\$\.features\[0\]\.expr: the expression is a number, the feature says boolean"),
    (lambda d: d["features"][0].update(expr={"op": "dot", "args": [{"attr": "A"}]}), r"\$\.features\[0\]\.expr\.args: operator 'dot' takes 2 argument\(s\)"),
    (lambda d: d["features"][0].update(expr={"op": "dot", "args": [{"int": 1}, {"int": 2}]}), r"\$\.features\[0\]\.expr: operator 'dot' takes \(vector, vector\), got \(number, number\)"),
    (lambda d: d.update(rules="S1"), r"\$\.rules: 'S1' is not of type 'array'"),
    (lambda d: d["features"][0].update(name="x\n"), r"\$\.features\[0\]\.name: expected a printable string"),
])
def test_hostile_json_is_refused_and_runs_nothing(ruleset, edit, message, monkeypatch):
    doc = ruleset_to_json(ruleset)
    doc["attributes"]["A"] = doc["attributes"].get("A", {"kind": "vector", "raw": ["x", "y"]})
    bad = _hostile(doc, edit)
    with pytest.raises(SkillFormatError, match=message):    # once untrapped: the checker's own imports (jsonschema's
        ruleset_from_json(bad, source="bad.json")           # classes are made by exec) happen here, not below

    def trap(*a, **k):
        raise AssertionError("the importer evaluated a string")
    monkeypatch.setattr(builtins, "eval", trap)
    monkeypatch.setattr(builtins, "exec", trap)
    monkeypatch.setattr(sympy, "sympify", trap)
    with pytest.raises(SkillFormatError, match=message):
        ruleset_from_json(bad, source="bad.json")


def test_python_export_function_name_is_checked():
    with pytest.raises(RuleError, match=r"name: expected a Python identifier for the function, got 'not ok'"):
        to_python(Rule.conjunction(S1_RAW), "not ok")


def test_the_cli_and_the_library_give_the_same_action_rules(tmp_path, capsys):
    import json as _json

    from polhom_logic.cli import main
    from polhom_logic.domain import GridWorld, ReachDoor
    from polhom_logic.learning import value_iteration
    from polhom_logic.policy import policy_graph, save_policy
    from polhom_logic.rules import action_rules, load_ruleset
    w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
    g = policy_graph(w, value_iteration(w)[1])
    save_policy(g, tmp_path / "p.json")
    assert main(["rules", "induce", str(tmp_path / "p.json"), "--out", str(tmp_path / "r.json"), "--json"]) == 0
    cli = _json.loads(capsys.readouterr().out)
    lib = action_rules(g)
    assert cli["rules"] == lib.report and load_ruleset(tmp_path / "r.json").rules == lib.ruleset.rules


def test_rule_inducer_is_a_scikit_learn_estimator():
    """clone works and scikit-learn's own estimator checks pass (binary-only, declared through its tags)."""
    import warnings

    from sklearn.base import clone
    from sklearn.utils.estimator_checks import check_estimator

    from polhom_logic.rules import RuleInducer
    ind = RuleInducer(max_depth=3, random_state=2)
    assert clone(ind).get_params() == ind.get_params()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        results = check_estimator(RuleInducer(), on_fail=None)
    failed = [(r["check_name"], str(r["exception"])[:200]) for r in results if r["status"] == "failed"]
    assert not failed and len(results) >= 50, failed


def test_a_prepared_matrix_gives_the_same_rules_and_is_checked(forward_data):
    space, X, y, _ = forward_data
    plain = RuleInducer(random_state=0).fit(X, y, features=space.features_, check_input=False)
    prep = RuleInducer(random_state=0).fit(X, y, features=space.features_, check_input=False,
                                           prepared=RuleInducer.prepare(X))
    assert str(prep.rule_) == str(plain.rule_) and [str(r) for r in prep.rules_] == [str(r) for r in plain.rules_]
    with pytest.raises(RuleError, match=r"^prepared: only with check_input=False"):
        RuleInducer().fit(X, y, prepared=RuleInducer.prepare(X))
    with pytest.raises(RuleError, match=r"^prepared: expected RuleInducer.prepare of X \(shape \(\d+, \d+\)\), got shape \(3, "):
        RuleInducer().fit(X, y, check_input=False, prepared=RuleInducer.prepare(X[:3]))


@pytest.fixture(scope="module")
def door_space():
    from polhom_logic.domain import door_binding
    worlds = [GridWorld("e1_four_rooms"), GridWorld("e4_types_walls")]
    obs = [observations(w.attributes, door_binding(w.grid, k)) for w in worlds for k in range(len(w.grid.doors))]
    obs = {key: np.concatenate([o[key] for o in obs]) for key in obs[0]}
    space = FeatureSpace("door").fit(obs)
    return space, space.transform(obs)


@pytest.mark.parametrize("lit, text", [
    (Literal("DTB", "<=", -1, True), "AFHG"),               # -DTF <= -1: DTF >= 1, which AFHG (DTF > 0) is
    (Literal("DTF", ">", 0.5, True), "AFHG"),
    (Literal("DTF", "<=", 0, True), "¬AFHG"),
    (Literal("DTL", ">=", 1, True), "ALHG"),
    (Literal("DTR", "<=", -1, True), "ALHG"),
    (Literal("DTF", "<=", 1, True), "DTF ≤ 1"),              # no named feature says this
    (Literal("DTF", "==", 1, True), "DTF = 1"),
    (Literal("ADFG", "<=", 1, True), "ADFG ≤ 1"),
])
def test_a_threshold_literal_that_states_a_named_condition_is_written_as_the_name(door_space, lit, text):
    from polhom_logic.rules.simplify import name_literals
    space, _ = door_space
    assert [str(x) for x in name_literals([lit], space.features_)] == [text]


def test_a_name_already_in_the_conjunction_is_not_repeated(door_space):
    from polhom_logic.rules.simplify import name_literals
    space, _ = door_space
    lits = [Literal("AFHG", "is", True), Literal("ADFG", "<=", 3, True), Literal("DTB", "<=", -1, True)]
    assert [str(x) for x in name_literals(lits, space.features_)] == ["AFHG", "ADFG ≤ 3"]


@given(st.data())
@settings(max_examples=300, deadline=None)
def test_naming_a_literal_keeps_its_value_on_every_state(door_space, data):
    from polhom_logic.rules.simplify import name_literals
    space, X = door_space
    numeric = [j for j, f in enumerate(space.features_) if f.kind == "number"]
    j = data.draw(st.sampled_from(numeric))
    op = data.draw(st.sampled_from(["<=", "<", ">=", ">", "=="]))
    v = data.draw(st.integers(-12, 12)) + data.draw(st.sampled_from([0.0, 0.5]))
    lit = Literal(space.features_[j].name, op, v, True)
    (new,) = name_literals([lit], space.features_)
    np.testing.assert_array_equal(new.evaluate(X[:, space.index(new.feature)]), lit.evaluate(X[:, j]))


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([0.0, 1.0, 2.0, -1.0, float("nan")]), st.sampled_from([0.0, 1.0, float("nan")]),
                          st.sampled_from([0.0, 1.0, 3.0]), st.booleans()), min_size=2, max_size=25))
def test_the_bounding_box_admits_a_negative_exactly_where_its_literals_hold_on_one(rows):
    """RuleInducer._bounding_box checks its box against the negatives (compiled: kernels.any_in_box); that check is the box's
    literals (a number feature between the positives' least and greatest value, a boolean one fixed where they
    agree) evaluated on the negatives, NaN features included (never inside an interval, neither side of 0.5)."""
    X = np.array([r[:3] for r in rows])
    pos = np.array([r[3] for r in rows])
    X[pos] = np.nan_to_num(X[pos])                 # the positives' bounds are finite numbers
    if pos.all() or not pos.any():
        return
    ind = RuleInducer(prune=False)
    ind._kinds, ind._integer = ["number", "boolean", "number"], np.array([True, True, True])
    cols = {"a": 0, "b": 1, "c": 2}
    lits = []
    for j, name in enumerate(cols):
        lo, hi = X[pos, j].min(), X[pos, j].max()
        if ind._kinds[j] == "boolean":
            lits += [Literal(name, "is", bool(lo > 0.5))] if lo == hi else []
        else:
            lits += [Literal(name, ">=", float(lo), True), Literal(name, "<=", float(hi), True)]
    admits = Conjunction(tuple(lits)).evaluate(X, cols)[~pos].any()
    box = ind._bounding_box(X, cols, pos, ~pos)
    assert (box is None) == bool(admits)
    if box is not None:
        held = box.evaluate(X, cols)
        assert held[pos].all() and not held[~pos].any()
