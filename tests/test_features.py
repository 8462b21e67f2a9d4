"""The feature grammar (thesis Sections 6.3.1 and 7.1): hand checks, pinned errors, safety, deduplication, vectorised evaluation."""

import builtins

import numpy as np
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from polhom_logic.domain import GridWorld, ReachDoor, load_map
from polhom_logic.exceptions import GrammarError, NotFittedError, ParameterError
from polhom_logic.domain import door_binding, goal_binding
from polhom_logic.domain.grid.observe import FAR
from polhom_logic.features import (FeatureSpace, evaluate_reference, list_grammars, load_grammar, observations,
                                   parse_grammar)


@pytest.fixture(scope="module")
def e1_space():
    """The door grammar fitted on all states of the five E1 training policies."""
    parts = []
    for name, goal in [("e1_two_rooms", 0), ("e1_four_rooms", 0), ("e1_four_rooms", 1), ("e1_four_rooms", 2), ("e1_four_rooms", 3)]:
        w = GridWorld(name, ReachDoor(goal=goal))
        parts.append(observations(w.attributes, goal_binding(w)))
    obs = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return FeatureSpace("door").fit(obs), obs


@pytest.mark.parametrize("world, state, goal", [("e1_two_rooms", (6, 5, 0), (8, 8)), ("e1_four_rooms", (14, 11, 2), (12, 8))])
def test_hand_checks(world, state, goal):
    w = GridWorld(world)
    obs = observations(w.attributes, {"x": goal[0], "y": goal[1]})
    space = FeatureSpace("door").fit(obs)
    row = space.transform(obs)[w.state_id(*state)]
    got = {n: row[space.index(n)] for n in ("DTF", "DTR", "DTB", "DTL", "ADFG", "AFHG", "ALHG")}
    assert got == {"DTF": 2, "DTR": 3, "DTB": -2, "DTL": -3, "ADFG": 5, "AFHG": 1, "ALHG": 0}


def test_table_7_1_rules_hold_on_their_states():
    """The thesis' S'_1..S'_6 functions are expressible and hold where Table 7.1 says."""
    w = GridWorld("e1_two_rooms")
    obs = observations(w.attributes, {"x": 8, "y": 8})
    space = FeatureSpace("door").fit(obs)
    X = space.transform(obs)

    def f(name, state):
        return X[w.state_id(*state), space.index(name)]
    s1 = (6, 5, 0)
    assert 1 < f("DTF", s1) <= 2 and 4 < f("ADFG", s1) <= 5 and f("ALHG", s1) == 0
    s2 = (7, 5, 0)
    assert f("DTR", s2) > 2 and f("AFHG", s2) == 1 and f("ADFG", s2) <= 4
    s4 = (8, 5, 1)
    assert 2 < f("DTF", s4) <= 3 and f("DTR", s4) <= 0 and f("ALHG", s4) == 0
    s6 = (8, 7, 1)
    assert f("DTF", s6) <= 1 and f("DTR", s6) <= 0 and f("AFHG", s6) == 1


def test_default_grammar_feature_count_and_names(e1_space):
    space, _ = e1_space
    n = len(space.features_)
    # the figure docs/grammar.md reports (31 kept of 32 distinct; the constant DZ dropped): pinned, so a
    # change of the grammar or of the deduplication shows here and in the docs together
    assert (n, space.n_candidates_, space.dropped_["constant"]) == (31, 32, 1), (n, space.n_candidates_, space.dropped_)
    named = {f.name for f in space.features_ if f.named}
    assert {"DTF", "DTR", "DTB", "DTL", "ADFG", "AFHG", "ALHG", "ADFO", "GCTO", "FADA"} <= named
    names = {f.name for f in space.features_}
    # the cells around the agent only where they block the way towards the goal, never bare
    assert {"(BF ∧ AFHG)", "(BL ∧ ALHG)", "(BR ∧ DTR > 0)", "(BB ∧ DTF < 0)"} <= names
    assert not names & {"BF", "BFL", "BFR", "BL", "BR", "BB", "BBL", "BBR"}


def _assert_distinct(space, obs):
    X = space.transform(obs)
    seen = set()
    for j, f in enumerate(space.features_):
        col = X[:, j]
        assert not np.all(col == col[0]), f"{f.name} is constant"
        sig = (col if f.kind == "number" or not col[0] else 1 - col).tobytes()
        assert sig not in seen, f"{f.name} duplicates another feature"
        seen.add(sig)


def test_no_two_features_are_equal_or_complementary(e1_space):
    _assert_distinct(*e1_space)


def test_no_two_features_are_equal_on_sampled_states(e1_space):
    """Property: fitted on any random sample of states, the surviving features are pairwise distinct there."""
    _, obs = e1_space
    n = len(obs["x"])

    @given(st.integers(0, 2**32 - 1), st.integers(20, 400))
    @settings(max_examples=15, deadline=None)
    def check(seed, k):
        idx = np.random.default_rng(seed).choice(n, size=k, replace=False)
        sample = {key: v[idx] for key, v in obs.items()}
        _assert_distinct(FeatureSpace("door").fit(sample), sample)
    check()


def test_commutative_arguments_are_a_set():
    g = parse_grammar('''
grammar t
sort num : number
attribute a : num = p
attribute b : num = q
operator add(num, num) -> num commutative
operator sub(num, num) -> num
rule S : num = add(R, R) | sub(R, R)
rule R : num = a | b
features S
''', source="t.grammar")
    from polhom_logic.features import enumerate_expressions
    texts = sorted(str(e.value) for e in enumerate_expressions(g))
    assert texts == ["-p + q", "p + q", "p - q"]        # no b + a beside a + b, no a - a, no a + a


def test_vectorised_equals_reference_on_random_states(e1_space):
    space, _ = e1_space

    @given(st.integers(1, 30), st.integers(1, 30), st.sampled_from([(1, 0), (0, 1), (-1, 0), (0, -1)]),
           st.integers(1, 30), st.integers(1, 30), st.integers(1, 30), st.integers(1, 30),
           st.lists(st.integers(0, 1), min_size=8, max_size=8), st.sampled_from([(0, 1), (1, 0), (0, 0)]),
           st.integers(0, 1))
    @settings(max_examples=60, deadline=None)
    def check(x, y, f, gx, gy, ox, oy, bits, axis, room):
        state = {"x": x, "y": y, "fx": f[0], "fy": f[1], "goal_x": gx, "goal_y": gy, "other_x": ox, "other_y": oy,
                 "goal_dfloor": 0, "goal_ax": axis[0], "goal_ay": axis[1], "goal_room": room}
        for k, b in zip(["blocked_front", "blocked_front_left", "blocked_front_right", "blocked_left", "blocked_right",
                         "blocked_back", "blocked_back_left", "blocked_back_right"], bits):
            state[k] = b
        obs = {k: np.array([v]) for k, v in state.items()}
        fast = space.transform(obs)[0]
        slow = evaluate_reference(space.features_, state)
        np.testing.assert_array_equal(fast, slow)
    check()


def test_other_door_absent_is_far():
    w = GridWorld("e1_two_rooms")
    obs = observations(w.attributes, {"x": 8, "y": 8})
    assert np.all(obs["other_present"] == 0) and np.all(obs["other_x"] == obs["x"] + FAR)


def test_shipped_grammars():
    assert list_grammars() == ["chores", "door", "fetch", "frozenlake", "object", "skills", "taxi"]
    assert load_grammar("object").name == "object"


def test_use_before_fit_is_a_clear_error():
    with pytest.raises(NotFittedError, match=r"this FeatureSpace is not fitted yet: call fit\(observations\) first"):
        FeatureSpace().transform({})


def test_missing_raw_attribute_names_the_grammar_line():
    with pytest.raises(GrammarError, match=r"grammar/door.grammar:\d+:\d+: attribute 'O' reads raw attribute 'other_x', which the observations do not supply"):
        w = GridWorld("e1_two_rooms")
        obs = {k: v for k, v in observations(w.attributes, {"x": 8, "y": 8}).items() if not k.startswith("other")}
        FeatureSpace("door").fit(obs)


HEAD = "grammar t\nsort num : number\nsort bool : boolean\nsort vec : vector\n"


@pytest.mark.parametrize(
    "body, message",
    [
        ("operator dott(num) -> num\n", "t.grammar:5:10: unknown operator 'dott' (known: abs, add, and, cross, dot, eq, ge, gt, le, lt, max, min, mul, ne, neg, norm1, not, or, sub, vadd, vneg, vsub)"),
        ("attribute a : num = p\nattribute b : bool = q\noperator add(num, num) -> num\nrule R : num = add(b, a)\n",
         "t.grammar:8:16: sort mismatch: add expects (num, num), got (bool, num)"),
        ("attribute a : num = p\nattribute a : num = q\n", "t.grammar:6:11: 'a' is defined twice (first as an attribute at line 5)"),
        ("attribute a : num = p\nrule R : num = b\n", "t.grammar:6:16: unknown attribute, rule or name 'b' (known: a, R)"),
        ("attribute a : num = p q\n", "t.grammar:5:23: expected a quoted string, got 'q'"),
        ("attribute a : int = p\n", "t.grammar:5:15: unknown sort 'int' (declared: num, bool, vec)"),
        ("sort s : integer\n", "t.grammar:5:10: unknown kind 'integer' (known: number, boolean, vector)"),
        ("limit depth 50\n", "t.grammar:5:13: limit depth 50 is outside 1..12"),
        ("limit width 3\n", "t.grammar:5:7: unknown limit 'width' (known: depth, size, features, candidates)"),
        ("attribute a : vec = p\n", "t.grammar:5:21: attribute 'a' of sort 'vec' takes 2 raw attribute(s), got 1"),
        ("operator sub(num, num) -> num commutative\n", "t.grammar:5:31: operator 'sub' is not commutative"),
        ("operator dot(num, num) -> num\n", "t.grammar:5:10: operator 'dot' takes (vector, vector) -> number; declared (number, number) -> number"),
        ("operator neg(num) -> num text \"-$1\"\n", "t.grammar:5:26: text template '-$1': use $0..$0 for the arguments and $$ for '$'"),
        ("| a\n", "t.grammar:5:1: a continuation line '|' must follow a rule"),
        ("attribute a : num = p\nfeatures a\n", "t.grammar:6:10: features: 'a' is not a rule (rules: none)"),
        ("attribute v : vec = p, q\nrule V : vec = v\nfeatures V\n", "t.grammar:7:10: features: rule 'V' is of a vector sort; features are numbers or booleans"),
        ("attribute a : num = lambda\nrule R : num = a\nfeatures R\n", None),
        ("frobnicate x\n", "t.grammar:5:1: unknown statement 'frobnicate' (known: grammar, sort, attribute, operator, rule, features, limit, name, guard)"),
        ("attribute a : num = p ; q\n", "t.grammar:5:23: unexpected character ';'"),
        ("attribute a : bool = p\noperator neg(num) -> num\nname N = neg(a)\n", "t.grammar:7:10: sort mismatch: neg expects (num), got (bool)"),
        ("attribute a : num = p\nrule R : bool = a\n", "t.grammar:6:17: sort mismatch: rule 'R' is of sort 'bool', this alternative is 'num'"),
        ("attribute a : num = p\noperator neg(num) -> num\nrule R : num = neg(a, a)\n", "t.grammar:7:16: operator 'neg' takes 1 argument(s), got 2"),
        ("attribute a : bool = p\nguard a\n", "t.grammar:6:7: guard: 'a' is not a name (names: none)"),
        ("attribute a : num = p\nname N = a\nguard N\n", "t.grammar:7:7: guard: name 'N' is not boolean; a guard is a condition"),
        ("attribute a : bool = p\nname N = a\nguard N, N\n", "t.grammar:7:10: guard: 'N' is given twice"),
    ],
)
def test_grammar_errors_are_pinned(body, message):
    with pytest.raises(GrammarError) as info:
        g = parse_grammar(HEAD + body, source="t.grammar")
        if message is None:   # a Python keyword as a raw attribute: refused when the symbols are made
            FeatureSpace(g).fit({"lambda": np.array([1, 2])})
    if message is None:
        assert str(info.value) == "t.grammar:5:11: raw attribute name 'lambda' is a Python keyword"
    else:
        assert str(info.value) == message


def test_no_grammar_line():
    with pytest.raises(GrammarError, match=r"^t.grammar:1:1: expected a 'grammar NAME' line$"):
        parse_grammar("sort num : number\n", source="t.grammar")


def test_candidate_limit_is_an_error():
    text = HEAD + """attribute a : num = p
attribute b : num = q
operator add(num, num) -> num commutative
operator mul(num, num) -> num commutative
rule R : num = a | b | add(R, R) | mul(R, R)
features R
limit depth 6
limit size 64
limit candidates 500
"""
    with pytest.raises(GrammarError, match=r"t.grammar:9:\d+: enumeration passed limit candidates = 500 "):
        FeatureSpace(parse_grammar(text, source="t.grammar")).fit({"p": np.arange(5), "q": np.arange(5) ** 2})


@pytest.mark.parametrize("hostile", [
    "grammar x\nsort num : number\nattribute a : num = __import__('os')\n",
    "grammar x\nname X = __import__(\"os\").system(\"echo pwned\")\n",
    "grammar x\nsort num : number\nattribute a : num = p \"\"\"; import os\n",
    "grammar x\nsort num : number\nrule R : num = exec(\"print(1)\")\n",
    "grammar x\nsort num : number\nlimit depth 1e9\n",
])
def test_hostile_grammar_text_runs_nothing(hostile, monkeypatch):
    def trap(*a, **k):
        raise AssertionError("the parser evaluated text")
    monkeypatch.setattr(builtins, "eval", trap)
    monkeypatch.setattr(sympy, "sympify", trap)
    monkeypatch.setattr(sympy, "parse_expr", trap, raising=False)
    with pytest.raises(GrammarError):
        parse_grammar(hostile, source="h.grammar")


def test_default_grammar_parses_without_eval_or_sympify(monkeypatch):
    def trap(*a, **k):
        raise AssertionError("the parser evaluated text")
    monkeypatch.setattr(builtins, "eval", trap)
    monkeypatch.setattr(sympy, "sympify", trap)
    g = load_grammar("door")
    assert "DTF" in g.names


def test_user_grammar_file(tmp_path):
    p = tmp_path / "mine.grammar"
    p.write_text("grammar mine\nsort num : number\nsort vec : vector\nattribute A : vec = x, y\n"
                 "attribute G : vec = goal_x, goal_y\noperator vsub(vec, vec) -> vec\noperator norm1(vec) -> num\n"
                 "rule D : num = norm1(vsub(G, A))\nfeatures D\nname DIST = norm1(vsub(G, A))\n")
    w = GridWorld("e1_two_rooms")
    obs = observations(w.attributes, {"x": 8, "y": 8})
    space = FeatureSpace(str(p)).fit(obs)
    assert space.names_ == ["DIST"] and space.transform(obs)[w.state_id(6, 5, 0), 0] == 5
    with pytest.raises(GrammarError, match=r"unknown grammar 'nope': expected one of chores, door, fetch, frozenlake, object, skills, taxi or a path to a .grammar file"):
        load_grammar("nope")


def test_feature_space_is_a_scikit_learn_transformer(e1_space):
    """clone, parameters, fit returning self, fit_transform, NotFittedError (also scikit-learn's); its tags say
    it reads named attributes, not a matrix, and check_estimator passes the checks that apply."""
    import warnings

    from sklearn.base import clone
    from sklearn.exceptions import NotFittedError as SkNotFitted
    from sklearn.utils.estimator_checks import check_estimator
    from sklearn.utils import get_tags

    _, obs = e1_space
    space = FeatureSpace("door")
    assert clone(space).get_params() == {"grammar": "door"} and space.set_params(grammar="door") is space
    with pytest.raises(SkNotFitted):
        space.transform(obs)
    assert space.fit(obs) is space
    assert np.array_equal(FeatureSpace("door").fit_transform(obs), space.transform(obs))
    tags = get_tags(space)
    assert tags.input_tags.dict and not tags.input_tags.two_d_array
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        results = check_estimator(FeatureSpace(), on_fail=None)
    assert results and not [r for r in results if r["status"] == "failed"]
    # issue 31: "no check failed" also held when nothing was checked. A transformer of dicts declares no 2-D input,
    # so check_estimator runs only its cloning check; run the checks that take no data by name, and the data ones
    # (pickling, idempotent fit, parameters untouched by fit) on observations here
    import pickle

    import sklearn.utils.estimator_checks as ec
    for name in ("check_no_attributes_set_in_init", "check_get_params_invariance", "check_set_params",
                 "check_parameters_default_constructible", "check_estimator_repr", "check_valid_tag_types"):
        getattr(ec, name)("FeatureSpace", FeatureSpace())
    fitted = FeatureSpace("door").fit(obs)
    params = fitted.get_params()
    again = pickle.loads(pickle.dumps(fitted))
    assert np.array_equal(again.transform(obs), fitted.transform(obs))
    assert np.array_equal(fitted.fit(obs).transform(obs), again.transform(obs)) and fitted.get_params() == params


def test_goal_room_is_the_goal_door_s_rooms():
    w = GridWorld("e1_four_rooms")                # door 0 at (8, 5) joins the two top rooms
    obs = observations(w.attributes, door_binding(w.grid, 0))
    inside = {(x, y) for f, x, y, o, st in (w.states[s] for s in np.flatnonzero(obs["goal_room"]))}
    top = {(x, y) for f, x, y, o, st in w.states if y < 8 and w.grid.rooms[0, y, x] >= 0}
    assert inside == top | {(8, 5), (3, 8), (12, 8)}          # the top rooms, door 0, and the doorways out of them
    assert obs["goal_room"][w.state_id(6, 12, 0)] == 0


def test_goal_rooms_from_the_states_equal_the_binding_s():
    from polhom_logic.domain import list_worlds
    from polhom_logic.domain.grid.observe import _rooms_around
    from polhom_logic.domain import object_binding, trash_binding
    for name in list_worlds():
        m = load_map(name)
        attrs = GridWorld(m).attributes
        binds = ([door_binding(m, d.index) for d in m.doors] + [object_binding(m, o.index) for o in m.objects]
                 + [trash_binding(m, i) for i in range(len(m.trash))])
        for b in binds:
            assert _rooms_around(attrs, b["x"], b["y"], b["floor"]) == b["rooms"], (name, b)
        if binds:      # a binding without rooms (one written by hand) gets the same goal_room
            b = {k: v for k, v in binds[0].items() if k != "rooms"}
            np.testing.assert_array_equal(observations(attrs, b)["goal_room"], observations(attrs, binds[0])["goal_room"])


def test_one_state_without_the_binding_s_rooms_says_what_is_missing():
    from polhom_logic.datasets import load_reach_door_skill
    from polhom_logic.exceptions import RuleError
    w = GridWorld("e1_two_rooms")
    with pytest.raises(RuleError, match=r"raw attribute 'goal_room' is missing .*the goal binding's 'rooms'"):
        load_reach_door_skill().which(w.raw_state(0), {"x": 8, "y": 8})
    with pytest.raises(ParameterError, match=r"goal: expected 'rooms' to be a list of room ids, got 'all'"):
        observations(w.attributes, {"x": 8, "y": 8, "rooms": "all"})


def test_a_feature_subset_computed_by_its_compiled_superset_equals_its_own_compilation(e1_space):
    """A list whose features a compiled list contains is computed by that list (its columns picked out): the same
    values as compiling the subset alone, whose first evaluation is also checked against the sympy reference."""
    from polhom_logic.features import feature_matrix
    from polhom_logic.features import space as space_mod
    space, obs = e1_space
    feats = space.features_
    full = feature_matrix(feats, obs)
    subset = [feats[j] for j in (5, 0, 17, 3)]
    via_superset = feature_matrix(subset, obs)
    assert np.array_equal(via_superset, full[:, [5, 0, 17, 3]])
    space_mod._clear_caches()
    alone = feature_matrix(subset, obs)
    assert np.array_equal(alone, via_superset)
    s0 = {k: int(v[7]) for k, v in obs.items()}
    assert evaluate_reference(subset, s0) == alone[7].tolist()


def test_a_grammar_is_enumerated_again_when_it_changes_and_callers_get_a_copy():
    from polhom_logic.features import enumerate_expressions
    g = load_grammar("door")
    first = enumerate_expressions(g)
    first.clear()                                   # the caller's list: the kept enumeration is untouched
    assert len(enumerate_expressions(g)) == 32
    deeper = len(enumerate_expressions(g))
    g.limits["size"] = 5                            # an edited grammar is enumerated anew, not served from the cache
    assert len(enumerate_expressions(g)) < deeper


def test_a_policy_written_before_room_hops_observes_like_a_current_one():
    # policy files of older versions carry no `rooms` / `room_hops` in their goal binding;
    # abstracting them beside current files once failed with a KeyError deep in the search
    from polhom_logic.datasets import load_reach_door_policies
    from polhom_logic.features import graph_observations
    g = load_reach_door_policies()[0]
    old = g.copy()
    old.graph["goal"] = {k: v for k, v in g.graph["goal"].items() if k not in ("rooms", "room_hops")}
    new, was = graph_observations(g), graph_observations(old)
    assert "goal_hops" in new and sorted(was) == sorted(new)
    for k in new:
        np.testing.assert_array_equal(was[k], new[k], err_msg=k)


def test_module_caches_hand_out_shared_mutable_objects_no_more():
    # issue 31: `_ENUMERATED` handed every caller the same list and dict; one caller's edit changed
    # every later feature space of that grammar. What it hands out is now read-only.
    from polhom_logic.features.space import _enumerate
    g = load_grammar("door")
    exprs, named = _enumerate(g)
    assert isinstance(exprs, tuple)
    with pytest.raises(TypeError):
        named["X"] = None
    with pytest.raises(AttributeError):
        exprs[0].key = "changed"                    # the expressions themselves are frozen
    again, _ = _enumerate(g)
    assert again is exprs                           # still one enumeration per grammar, shared safely


def test_a_grammar_is_shown_on_its_world_by_the_library_not_the_cli():
    from polhom_logic.exceptions import TaskError
    from polhom_logic.experiments import grammar_goal, grammar_on_world, grammar_world
    assert [grammar_world(n) for n in ("door", "door_rooms", "object", "chores")] == [
        "e1_four_rooms", "e1_four_rooms", "e6_objects_four_rooms", "e6_two_floors"]
    g, world, obs, space = grammar_on_world("chores")
    assert world.task.kind == "clean_rooms" and "sub_hops" in obs          # the second level's attributes
    door = grammar_goal("door", 8, 8, world="e1_two_rooms")
    assert door["kind"] == "door" and door["rooms"] == [0, 1]
    assert grammar_goal("object", 8, 8, world="e1_two_rooms") == {"x": 8, "y": 8, "floor": 0}   # a cell, not a door
    with pytest.raises(TaskError, match=r"^goal: \(0, 0\) on floor 0 is a wall of world 'e1_four_rooms' \(the grammar's "
                                        r"default world\); give a free cell or door of it, or pass world=WORLD$"):
        grammar_goal("door", 0, 0)
    with pytest.raises(TaskError, match=r"is outside of world 'e1_two_rooms'; "):
        grammar_goal("door", 99, 0, world="e1_two_rooms")


def test_object_rules_learned_on_one_floor_do_not_hold_on_another():
    """The object grammar's floor guard (issue 36): E6 trains PICK in one-floor worlds, where the goal's floor never
    varies; without the guard `GIF -> PICK` held straight above the object on e6_two_floors, PICK did nothing and the
    option looped."""
    import numpy as np
    from polhom_logic.abstraction import abstract_policies
    from polhom_logic.domain import CleanRooms, GridWorld, load_map
    from polhom_logic.experiments.clean import object_specs
    from polhom_logic.experiments.common import learn_policies
    from polhom_logic.features import load_grammar
    from polhom_logic.reuse import bindings, general_options
    assert "SAMEF" in load_grammar("object").guards
    graphs, _ = learn_policies(object_specs("pick", ("e6_objects_two_rooms",)), seed=0, source="optimal")
    gp = abstract_policies(graphs, grammar="object", max_states=6, seed=0).general
    assert all("SAMEF" in str(gp.ruleset.rules[b.id]) for b in gp.states if not b.is_goal)
    world = GridWorld(load_map("e6_two_floors"), CleanRooms(), stochastic=False)
    for opt, b in zip(general_options(gp, world, name="pick", kind="object"), bindings(world, "object")):
        floors = np.array([s[0] for s in world.states])
        assert opt.available.any() and not opt.available[floors != b["floor"]].any()
