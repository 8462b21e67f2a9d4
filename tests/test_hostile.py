"""Hostile input: files and arguments other people wrote.

Every case asserts that only a ``PolhomError`` escapes (the CLI: exit status 2 and one
line on stderr, never a traceback), that the message names the file (or the flag), that
nothing is written outside ``--out`` or the store, and that no code runs. Every case runs
under an alarm, so a hang fails the test instead of stalling the suite.
"""

from __future__ import annotations

import copy
import json
import signal
from contextlib import contextmanager
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from polhom_logic.abstraction import abstract_policies, load_skill, save_skill
from polhom_logic.cli import main
from polhom_logic.domain import GridWorld, ReachDoor, parse_map
from polhom_logic.exceptions import PolhomError
from polhom_logic.features import parse_grammar
from polhom_logic.learning import value_iteration
from polhom_logic.memory import SkillStore
from polhom_logic.policy import load_policy, policy_graph, save_policy
from polhom_logic.rules import load_ruleset, save_ruleset, to_python

TINY = "name: tiny\nfloor 0:\n#######\n#..#..#\n#..D..#\n#..#..#\n#######\n"


@contextmanager
def bounded(seconds: int = 20):
    """Fail instead of hanging: SIGALRM after ``seconds``."""
    def fire(signum, frame):
        raise TimeoutError(f"no answer within {seconds} s")
    old = signal.signal(signal.SIGALRM, fire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def refused(fn, *args, names=None):
    """``fn(*args)`` raises a PolhomError whose one-line message names ``names`` (default: the first argument)."""
    with bounded():
        with pytest.raises(PolhomError) as exc:
            fn(*args)
    msg = str(exc.value)
    assert "\n" not in msg, msg
    want = str(args[0]) if names is None else names
    assert want in msg, f"{want!r} not in {msg!r}"
    return msg


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """Valid files of every kind, to mutate."""
    d = tmp_path_factory.mktemp("good")
    grid = parse_map(TINY, source="tiny.map")
    graphs = []
    for g in (0,):
        w = GridWorld(grid, ReachDoor(goal=g))
        graphs.append(policy_graph(w, value_iteration(w)[1]))
    save_policy(graphs[0], d / "policy.json")
    gp = abstract_policies(graphs, max_states=4).general
    save_skill(gp, d / "skill.json")
    save_ruleset(gp.ruleset, d / "rules.json")
    return {k: json.loads((d / f"{k}.json").read_text()) for k in ("policy", "skill", "rules")} | {"dir": d, "gp": gp}


READERS = {"policy": load_policy, "skill": load_skill, "rules": load_ruleset}

# ---------------------------------------------------------------------- raw bytes, any JSON reader
RAW = {
    "not utf-8": b"\xff\xfe\x00\x81garbage",
    "empty": b"",
    "truncated": b'{"schema": "polhom_logic.policy", ',
    "null": b"null",
    "a list": b"[]",
    "a number": b"42",
    "nested 100000 deep": b"[" * 100_000 + b"]" * 100_000,
    "nested objects 50000 deep": b'{"a":' * 50_000 + b"1" + b"}" * 50_000,
    "integer of 5000 digits": b'{"schema": ' + b"9" * 5000 + b"}",
    "integer of 400 digits": b'{"version": ' + b"7" * 400 + b"}",
    "NaN": b'{"schema": NaN}',
    "Infinity": b'{"version": Infinity}',
    "-Infinity": b'{"version": -Infinity}',
    "1e999": b'{"version": 1e999}',
    "lone surrogate": b'{"schema": "\\ud800"}',
    "BOM then garbage": b"\xef\xbb\xbf{garbage",
    "NUL bytes": b"\x00\x00\x00",
}


@pytest.mark.parametrize("kind", sorted(READERS))
@pytest.mark.parametrize("case", sorted(RAW))
def test_raw_bytes_are_refused_by_every_reader(tmp_path, kind, case):
    p = tmp_path / f"{kind}.json"
    p.write_bytes(RAW[case])
    refused(READERS[kind], p)


# ---------------------------------------------------------------------- structure: top-level keys
OTHER_VALUES = [None, True, "x", -1, 2.5, [], {}, [[1]], {"a": {}}]


def _type(v):
    return "number" if isinstance(v, (int, float)) and not isinstance(v, bool) else type(v).__name__


def _top_level_cases():
    out = []
    for kind, keys in (("policy", ["schema", "version", "graph", "n_states", "attributes", "roles", "q", "edges"]),
                       ("skill", ["schema", "version", "grammar", "epsilon", "rules", "states", "policies"]),
                       ("rules", ["schema", "version", "features", "rules"])):
        for key in keys:
            out.append((kind, key, "delete"))
            out += [(kind, key, i) for i in range(len(OTHER_VALUES))]
    return out


@pytest.mark.parametrize("kind,key,change", _top_level_cases())
def test_wrong_top_level_fields_are_refused(tmp_path, good, kind, key, change):
    doc = copy.deepcopy(good[kind])
    if change == "delete":
        del doc[key]
    else:
        new = OTHER_VALUES[change]
        if _type(new) == _type(doc[key]):
            pytest.skip("same JSON type as the valid value")
        doc[key] = new
    p = tmp_path / f"{kind}.json"
    p.write_text(json.dumps(doc))
    refused(READERS[kind], p)


# ---------------------------------------------------------------------- structure: nested fields
def _nested(doc_kind):
    """(path into the document, replacement) pairs that make a valid document invalid."""
    if doc_kind == "policy":
        return [(("graph", "actions"), []), (("graph", "actions"), ["FORWARD", "FORWARD", "TURN-LEFT"]),
                (("graph", "extra_key"), 1), (("graph", "incoming_graph_data"), [[0, 1]]),
                (("graph", "multigraph_input"), True), (("attributes", "x"), [1]), (("attributes",), {}),
                (("roles", "goal"), [10**9]), (("roles", "goal"), ["a"]), (("q", 0), [1.0]), (("q", 0, 0), "x"),
                (("edges", 0), [0, 1]), (("edges", 0), [0, 10**9, 0, 1.0, 1.0, 0.0]), (("edges", 0), [0, 1, 99, 1.0, 1.0, 0.0]),
                (("edges", 0, 3), 5.0), (("edges", 0, 4), 0.0), (("edges", 0, 5), "r"), (("edges",), []),
                (("n_states",), 0), (("n_states",), 10**6)]
    if doc_kind == "skill":
        return [(("epsilon",), 1.5), (("epsilon",), -0.1), (("states",), []), (("states", 0, "id"), "nope"),
                (("states", 0, "id"), ["unhashable"]), (("states", 0, "goal"), "yes"), (("states", 0, "transitions"), {"S9": 0.5}),
                (("states", 0, "transitions"), {"goal": 2.0}), (("states", 0, "extra"), 1), (("policies", 0), {}),
                (("policies", 0, "h"), [[0]]), (("policies", 0, "h"), [[0, "goal", "x"]]), (("policies", 0, "h"), [[0, ["x"], 1, 1, 0, 0]]),
                (("policies", 0, "h"), [[-1, "goal", 1, 1, 0, 0]]), (("policies", 0, "h"), {"0": "goal"}),
                (("policies", 0, "g"), {"FORWARD": 1}), (("policies", 0, "info"), []), (("policies", 0, "file"), 3),
                (("rules", "features", 0, "latex"), r"\write18{touch /tmp/polhom_pwned}"),
                (("rules", "features", 0, "latex"), r"\input{/etc/passwd}"), (("rules", "features", 0, "latex"), "x}"),
                (("rules", "features", 0, "latex"), "^^5cinput"), (("rules", "features", 0, "name"), "A\ud800"),
                (("rules", "features", 0, "expr"), {"op": "__import__", "args": []}),
                (("rules", "features", 0, "expr"), {"attr": "__class__"}), (("search",), [])]
    return [(("features",), {}), (("features", 0, "kind"), "string"), (("features", 0, "expr"), {"op": "eval", "args": []}),
            (("features", 0, "expr"), {"int": 10**30}), (("features", 0, "latex"), r"\def\x{y}"),
            (("features", 0, "latex"), r"\catcode`\^=7"), (("features", 0, "name"), "x\n"), (("rules",), {}),
            (("rules", 0), []), (("rules", 0, "any"), [[{"feature": "nope", "op": "<=", "value": 1}]]),
            (("rules", 0, "any"), [[{"feature": "x", "op": "~", "value": 1}]]), (("rules", 0, "id"), 7)]


def _set(doc, path, value):
    cur = doc
    for k in path[:-1]:
        cur = cur[k]
    last = path[-1]
    if isinstance(cur, list):
        cur[last] = value
    else:
        cur[last] = value


@pytest.mark.parametrize("kind,case", [(k, i) for k in ("policy", "skill", "rules") for i in range(len(_nested(k)))])
def test_wrong_nested_fields_are_refused(tmp_path, good, kind, case):
    path, value = _nested(kind)[case]
    doc = copy.deepcopy(good[kind])
    if kind == "rules" and path[:2] == ("rules", 0) and len(path) > 2 and path[2] == "any":
        value = json.loads(json.dumps(value).replace('"x"', json.dumps(doc["features"][0]["name"])))
    _set(doc, path, value)
    p = tmp_path / f"{kind}.json"
    p.write_text(json.dumps(doc))
    refused(READERS[kind], p)
    assert not Path("/tmp/polhom_pwned").exists()


def test_valid_files_load(good):
    for kind, reader in READERS.items():
        reader(good["dir"] / f"{kind}.json")


# ---------------------------------------------------------------------- fuzzing every reader
json_values = st.recursive(st.none() | st.booleans() | st.integers(-10**20, 10**20) | st.floats(allow_nan=False, allow_infinity=False)
                           | st.text(max_size=8), lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=6), kids, max_size=4),
                           max_leaves=20)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(kind=st.sampled_from(sorted(READERS)), key=st.sampled_from(["graph", "states", "rules", "features", "policies", "edges", "q"]),
       value=json_values)
def test_fuzzed_documents_raise_only_polhom_errors(tmp_path, good, kind, key, value):
    doc = copy.deepcopy(good[kind])
    doc[key] = value
    p = tmp_path / f"{kind}.json"
    p.write_text(json.dumps(doc))
    with bounded():
        try:
            READERS[kind](p)
        except PolhomError as exc:
            assert "\n" not in str(exc) and str(p) in str(exc)


def _store_reader(p):
    p.rename(p.parent / "index.json")
    try:
        return SkillStore(p.parent)
    finally:
        (p.parent / "index.json").rename(p)


@settings(max_examples=60, deadline=None)
@given(st.binary(max_size=200) | json_values.map(lambda v: json.dumps(
    {"schema": "polhom_logic.store", "version": 1, "skills": v, "concepts": {}}).encode()))
def test_fuzzed_bytes_raise_only_polhom_errors(data):
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "x.json"
        p.write_bytes(data)
        for reader in [*READERS.values(), _store_reader]:
            with bounded():
                try:
                    reader(p)
                except PolhomError as exc:
                    assert "\n" not in str(exc)


@settings(max_examples=80, deadline=None)
@given(st.text(alphabet=st.sampled_from(list("#.D:G@$oT ^v<>\n\r\t\x1d\u2028abc019 =-")), max_size=200))
def test_fuzzed_maps_raise_only_map_errors(text):
    with bounded():
        try:
            parse_map("floor 0:\n" + text, source="fuzz.map")
        except PolhomError as exc:
            assert "\n" not in str(exc) and "fuzz.map" in str(exc)


@settings(max_examples=80, deadline=None)
@given(st.text(alphabet=st.sampled_from(list("()\",:|$\\ \nabcdefghijklmnopqrstuvwxyz0123456789_")), max_size=200))
def test_fuzzed_grammars_raise_only_grammar_errors(text):
    with bounded():
        try:
            parse_grammar("grammar fuzz\n" + text, source="fuzz.grammar")
        except PolhomError as exc:
            assert "\n" not in str(exc) and "fuzz.grammar" in str(exc)


# ---------------------------------------------------------------------- maps
MAP_CASES = {
    "no floor line": "#####\n#...#\n#####\n",
    "unknown symbol": "floor 0:\n#####\n#.?.#\n#####\n",
    "ragged rows": "floor 0:\n#####\n#..#\n#####\n",
    "hole in the border": "floor 0:\n#####\n....#\n#####\n",
    "2 x 2": "floor 0:\n##\n##\n",
    "no free cell": "floor 0:\n###\n###\n###\n",
    "name with a path": "name: ../../evil\nfloor 0:\n#####\n#...#\n#####\n",
    "absolute name": "name: /tmp/evil\nfloor 0:\n#####\n#...#\n#####\n",
    "name with a slash": "name: a/b\nfloor 0:\n#####\n#...#\n#####\n",
    "name twice": "name: a\nname: b\nfloor 0:\n#####\n#...#\n#####\n",
    "unknown key": "colour: red\nfloor 0:\n#####\n#...#\n#####\n",
    "legend bad kind": "legend: X = dragon\nfloor 0:\n#####\n#.X.#\n#####\n",
    "legend bad colour": "legend: X = object mauve\nfloor 0:\n#####\n#.X.#\n#####\n",
    "legend reserved": "legend: : = wall\nfloor 0:\n#####\n#...#\n#####\n",
    "floor numbered 1 first": "floor 1:\n#####\n#...#\n#####\n",
    "floors of different sizes": "floor 0:\n#####\n#...#\n#####\nfloor 1:\n###\n#.#\n###\n",
    "empty floor": "floor 0:\nfloor 1:\n#####\n#...#\n#####\n",
    "row of 300 cells": "floor 0:\n" + "#" * 300 + "\n",
    "300 rows": "floor 0:\n" + "#####\n" * 300,
    "2000 x 2000": "floor 0:\n" + ("#" * 2000 + "\n") * 2000,
    "9 floors": "".join(f"floor {i}:\n###\n#.#\n###\n" for i in range(9)),
    "U+001D inside a row": "floor 0:\n#####\n#.\x1d.#\n#####\n",
    "U+2028 inside a row": "floor 0:\n#####\n#.\u2028.#\n#####\n",
    "NUL inside a row": "floor 0:\n#####\n#.\x00.#\n#####\n",
    "tab inside a row": "floor 0:\n#####\n#.\t.#\n#####\n",
    "only a header": "name: a\n",
    "empty": "",
    "goal twice": "floor 0:\n#####\n#...G\n#.G.#\n#####\n",
    "stairs on the border": "floor 0:\n##^##\n#...#\n#####\n",
}


@pytest.mark.parametrize("case", sorted(MAP_CASES))
def test_bad_maps_are_refused(case):
    refused(lambda t: parse_map(t, source="hostile.map"), MAP_CASES[case], names="hostile.map")


def test_a_byte_order_mark_and_crlf_are_read_as_text():
    m = parse_map("\ufeffname: bom\r\nfloor 0:\r\n#####\r\n#...#\r\n#####\r\n", source="bom.map")
    assert (m.name, m.width, m.height) == ("bom", 5, 3)


def test_undecodable_map_file(tmp_path):
    from polhom_logic.domain import load_map
    p = tmp_path / "bad.map"
    p.write_bytes(b"floor 0:\n\xff\xfe\n")
    assert "not UTF-8" in refused(load_map, p)


def test_a_door_touching_no_room_is_not_a_goal():
    grid = parse_map("floor 0:\n#######\n#..#D##\n#..####\n#######\n", source="sealed.map")
    assert "touches no room" in refused(GridWorld, grid, ReachDoor(goal=0), names="sealed")


# ---------------------------------------------------------------------- grammars
GRAMMAR_CASES = {
    "nested 10000 deep": "grammar g\nsort num: number\nattribute a: num = x\noperator neg(num) -> num\n"
                         "rule r: num = " + "neg(" * 10_000 + "a" + ")" * 10_000 + "\nfeatures r\n",
    "integer of 400 digits": "grammar g\nsort num: number\nattribute a: num = x\nrule r: num = " + "9" * 400 + "\nfeatures r\n",
    "limit of 30 digits": "grammar g\nlimit depth " + "9" * 30 + "\n",
    "limit over its maximum": "grammar g\nlimit candidates 99999999\n",
    "unknown operator": "grammar g\nsort num: number\nattribute a: num = x\nrule r: num = frob(a)\nfeatures r\n",
    "unterminated string": 'grammar g "title\n',
    "latex write18": 'grammar g\nsort num: number\noperator neg(num) -> num latex "\\write18{$0}"\n',
    "latex input": 'grammar g\nsort num: number\noperator neg(num) -> num latex "\\input{/etc/passwd}$0"\n',
    "latex unbalanced": 'grammar g\nsort num: number\noperator neg(num) -> num latex "}$0"\n',
    "defined twice": "grammar g\nsort num: number\nsort num: number\n",
    "continuation without a rule": "grammar g\n| a\n",
    "unknown statement": "grammar g\nfrobnicate x\n",
    "two grammar lines": "grammar g\ngrammar h\n",
    "unknown limit": "grammar g\nlimit speed 3\n",
    "limit twice": "grammar g\nlimit depth 3\nlimit depth 4\n",
}


@pytest.mark.parametrize("case", sorted(GRAMMAR_CASES))
def test_bad_grammars_are_refused(case):
    refused(lambda t: parse_grammar(t, source="hostile.grammar"), GRAMMAR_CASES[case], names="hostile.grammar")


def test_undecodable_grammar_file(tmp_path):
    from polhom_logic.features import load_grammar
    p = tmp_path / "bad.grammar"
    p.write_bytes(b"grammar g\n\xff\n")
    assert "not UTF-8" in refused(load_grammar, p)


# ---------------------------------------------------------------------- exports of hostile names
@pytest.mark.parametrize("name", ['AFHG"', "a'b", 'x"""y', "back\\slash", "new\u2028line", "é"])
def test_python_export_compiles_and_runs_whatever_the_feature_name(name):
    from polhom_logic.rules import Literal, Rule
    src = to_python(Rule.conjunction([Literal(name, "<=", 2, True)]))
    scope: dict = {}
    exec(compile(src, "<export>", "exec"), scope)      # the export is ours; compiling it is the test
    assert scope["rule"]({name: 1}) is True and scope["rule"]({name: 3}) is False


# ---------------------------------------------------------------------- stores
@pytest.fixture
def store(tmp_path, good):
    s = SkillStore(tmp_path / "store", create=True)
    s.add("door", good["dir"] / "skill.json")
    return tmp_path / "store"


def _index(store_dir, change):
    p = store_dir / "index.json"
    doc = json.loads(p.read_text())
    change(doc)
    p.write_text(json.dumps(doc))


def _entry(key, value):
    return lambda doc: doc["skills"]["door"].__setitem__(key, value)


STORE_CASES = {
    "file ../../victim": _entry("file", "../../victim.json"),
    "absolute file": _entry("file", "/tmp/victim.json"),
    "file of another skill": _entry("file", "skills/other.json"),
    "file not a string": _entry("file", 7),
    "sha256 not hex": _entry("sha256", "zz"),
    "sha256 missing": lambda doc: doc["skills"]["door"].pop("sha256"),
    "grammar missing": lambda doc: doc["skills"]["door"].pop("grammar"),
    "policies not a list": _entry("policies", "p"),
    "abstract_states a string": _entry("abstract_states", "3"),
    "epsilon true": _entry("epsilon", True),
    "entry a list": lambda doc: doc["skills"].__setitem__("door", []),
    "bad skill name": lambda doc: doc["skills"].__setitem__("../x", doc["skills"].pop("door")),
    "skills a list": lambda doc: doc.__setitem__("skills", []),
    "concepts missing": lambda doc: doc.pop("concepts"),
    "schema wrong": lambda doc: doc.__setitem__("schema", "other"),
    "version 99": lambda doc: doc.__setitem__("version", 99),
}


@pytest.mark.parametrize("case", sorted(STORE_CASES))
def test_bad_store_indexes_are_refused(store, case):
    victim = store.parent / "victim.json"
    victim.write_text("keep me")
    _index(store, STORE_CASES[case])
    refused(SkillStore, store, names=str(store))
    assert victim.read_text() == "keep me"


def test_remove_and_show_never_leave_the_store(store, capsys):
    victim = store.parent / "victim.json"
    victim.write_text("keep me")
    _index(store, _entry("file", "../victim.json"))
    for argv in (["skills", "remove", str(store), "door"], ["skills", "show", str(store), "door"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "skills/door.json" in err and "Traceback" not in err
    assert victim.read_text() == "keep me"


def test_a_symlink_out_of_the_store_is_refused(store, good):
    outside = store.parent / "outside.json"
    outside.write_bytes((store / "skills" / "door.json").read_bytes())
    (store / "skills" / "door.json").unlink()
    (store / "skills" / "door.json").symlink_to(outside)
    assert "outside the store" in refused(SkillStore(store).load, "door", names="door.json")


def test_a_tampered_neighbour_is_caught_when_concepts_are_rebuilt(store, good):
    s = SkillStore(store)
    p = store / "skills" / "door.json"
    p.write_text(p.read_text().replace('"epsilon": 0.0', '"epsilon": 0.5'))
    assert "SHA-256" in refused(s.add, "second", good["dir"] / "skill.json", names="door.json")


def test_check_reports_and_repairs_leftovers(store, capsys):
    (store / "skills" / "k9.json").write_text("{}")            # a killed add
    (store / ".index.json.abc.tmp").write_text("half")          # a killed atomic write
    assert main(["skills", "check", str(store)]) == 0
    out = capsys.readouterr().out
    assert "orphan: " in out and "k9.json" in out and "temporary: " in out
    assert main(["skills", "check", str(store), "--repair", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["repaired"] and not (store / "skills" / "k9.json").exists() and not (store / ".index.json.abc.tmp").exists()
    assert (store / "skills" / "door.json").exists()
    (store / "skills" / "door.json").write_text("{}")
    assert main(["skills", "check", str(store)]) == 1 and "mismatched" in capsys.readouterr().out


# ---------------------------------------------------------------------- the command line
def _cli(argv, capsys, code=2):
    with bounded(60):
        rc = main([str(a) for a in argv])
    cap = capsys.readouterr()
    assert rc == code, (rc, cap.err)
    assert cap.err.count("\n") == 1 and "Traceback" not in cap.err, cap.err
    return cap.err


NUMBERS = {"0": "0", "negative": "-1", "word": "abc", "float": "1.5", "exponent": "1e9", "nan": "nan", "huge": "9" * 40}


@pytest.mark.parametrize("flag,cmd", [("--steps", ["learn", "e1_two_rooms", "--out", "O"]),
                                      ("--seed", ["learn", "e1_two_rooms", "--out", "O"]),
                                      ("--jobs", ["learn", "e1_two_rooms", "--out", "O"]),
                                      ("--runs", ["run", "E1", "--out", "O"]),
                                      ("--max-states", ["abstract", "P.json", "--out", "S.json"]),
                                      ("--trajectories", ["abstract", "P.json", "--out", "S.json"])])
@pytest.mark.parametrize("value", sorted(NUMBERS))
def test_bad_numbers_name_the_flag(tmp_path, capsys, flag, cmd, value):
    if value == "0" and flag == "--seed":
        pytest.skip("0 is a valid seed")
    argv = [a.replace("O", str(tmp_path / "o")).replace("P.json", str(tmp_path / "p.json")) for a in cmd]
    err = _cli(argv + [flag, NUMBERS[value]], capsys)
    assert f"argument {flag}:" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("flag,value", [("--gamma", "1"), ("--gamma", "0"), ("--gamma", "inf"), ("--gamma", "nan")])
def test_bad_discounts_name_the_flag(tmp_path, capsys, flag, value):
    assert f"argument {flag}:" in _cli(["learn", "e1_two_rooms", "--out", tmp_path, flag, value], capsys)


@pytest.mark.parametrize("value", ["1", "-0.1", "nan", "x"])
def test_bad_epsilon_names_the_flag(tmp_path, capsys, value):
    assert "argument --epsilon:" in _cli(["abstract", tmp_path / "p.json", "--out", tmp_path / "s.json", "--epsilon", value], capsys)


def test_the_map_name_cannot_lead_outside_out(tmp_path, capsys):
    m = tmp_path / "evil.map"
    m.write_text("name: ../../escaped\nfloor 0:\n#####\n#...D\n#####\n")
    out = tmp_path / "a" / "b"
    assert "evil.map" in _cli(["learn", m, "--out", out], capsys)
    assert not list(tmp_path.rglob("escaped*"))


def test_out_that_is_a_file_and_missing_inputs(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert str(f) in _cli(["learn", "e1_two_rooms", "--out", f, "--steps", "10"], capsys)
    assert "no.json" in _cli(["abstract", tmp_path / "no.json", "--out", tmp_path / "s.json"], capsys)
    assert not (tmp_path / "s.json").exists()
    assert "no.json" in _cli(["verify", tmp_path / "no.json", tmp_path / "no2.json"], capsys)
    assert "no.json" in _cli(["rules", "export", tmp_path / "no.json"], capsys)
    assert "no.json" in _cli(["inspect", tmp_path / "no.json"], capsys)
    assert str(tmp_path) in _cli(["skills", "list", tmp_path / "nostore"], capsys)
    assert "is a directory" in _cli(["rules", "export", tmp_path], capsys).lower()


def test_worlds_without_doors_or_objects(tmp_path, capsys):
    m = tmp_path / "plain.map"
    m.write_text("floor 0:\n#####\n#...#\n#####\n")
    assert "--all-doors" in _cli(["learn", m, "--all-doors", "--out", tmp_path / "o"], capsys)
    assert "no objects" in _cli(["learn", m, "--task", "pick_object", "--out", tmp_path / "o"], capsys)
    assert not (tmp_path / "o").exists() or not list((tmp_path / "o").iterdir())


@pytest.mark.parametrize("argv", [["features", "--state", "1,2", "--goal", "3,4"], ["features", "--state", "a,b,c", "--goal", "3,4"],
                                  ["features", "--state", "1,1,0", "--goal", "x"], ["learn", "e1_two_rooms", "--goal", "9,9", "--out", "O"],
                                  ["learn", "e1_two_rooms", "--goal", "77", "--out", "O"], ["show", "no_such_world"],
                                  ["learn", "e1_two_rooms", "--object", "-1", "--task", "pick_object", "--out", "O"]])
def test_malformed_arguments(tmp_path, capsys, argv):
    _cli([a.replace("O", str(tmp_path / "o")) if a == "O" else a for a in argv], capsys)


def test_a_killed_writer_leaves_nothing_behind_the_next_write(tmp_path):
    import subprocess
    import sys

    from polhom_logic._io import atomic_write_text
    target = tmp_path / "policy.json"
    code = ("import os, sys; from polhom_logic import _io; _io.os.replace = lambda a, b: os.kill(os.getpid(), 9); "
            f"_io.atomic_write_text({str(target)!r}, 'x' * 1000)")
    assert subprocess.run([sys.executable, "-c", code]).returncode == -9           # SIGKILLed mid-write
    left = list(tmp_path.glob(".policy.json.*.tmp"))
    assert len(left) == 1 and not target.exists()
    mine = tmp_path / f".policy.json.{__import__('os').getpid()}.live.tmp"       # a live writer's file stays
    mine.write_text("in progress")
    atomic_write_text(target, "done")
    assert target.read_text() == "done" and not left[0].exists() and mine.exists()


def test_a_grammar_at_its_limits_stops_at_its_candidate_limit():
    """Depth 12 and size 64, the largest allowed: the enumeration stops at the candidate limit (work bounded by it)."""
    text = ("grammar big\nsort num: number\nattribute a: num = x\nattribute b: num = y\nattribute c: num = goal_x\n"
            "operator add(num, num) -> num\noperator sub(num, num) -> num\noperator mul(num, num) -> num\n"
            "rule e: num = a | b | c | add(e, e) | sub(e, e) | mul(e, e)\nfeatures e\n"
            "limit depth 12\nlimit size 64\nlimit candidates 2000\n")
    from polhom_logic.features.space import enumerate_expressions
    g = parse_grammar(text, source="big.grammar")
    msg = refused(enumerate_expressions, g, names="big.grammar")
    assert "limit candidates = 2,000" in msg and "about 1 ms each" in msg
    with pytest.raises(PolhomError, match=r"limit candidates 2000000 is outside 1\.\.50000"):
        parse_grammar(text.replace("candidates 2000", "candidates 2000000"), source="big.grammar")


# ---------------------------------------------------------------------- the compiled schema check against jsonschema's
def _mutate(doc, walk, value):
    """Replace the value at the place ``walk`` leads to (each step picks a key or an index, modulo the size)."""
    node = doc
    for i, step in enumerate(walk):
        keys = sorted(node) if isinstance(node, dict) else range(len(node))
        if not keys:
            break
        k = list(keys)[step % len(keys)]
        if i == len(walk) - 1 or not isinstance(node[k], (dict, list)) or not node[k]:
            node[k] = value
            return doc
        node = node[k]
    return doc


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(kind=st.sampled_from(["policy", "skill", "rules"]), walk=st.lists(st.integers(0, 60), min_size=1, max_size=5),
       value=json_values)
def test_the_compiled_schema_check_agrees_with_jsonschema(good, kind, walk, value):
    """A differential test: the fast check (jsonschema-rs) passes exactly the documents jsonschema passes, so a valid
    file skips the slow check and an invalid one still gets jsonschema's message."""
    from polhom_logic._io import _fast_validator, _validator
    doc = _mutate(copy.deepcopy({k: v for k, v in good[kind].items()}), walk, value)
    fast = _fast_validator(kind)
    assert fast is not None
    try:
        quick = fast.is_valid(doc)
    except (ValueError, TypeError, OverflowError):          # a number it cannot read: the full check decides
        return
    assert quick == (next(_validator(kind).iter_errors(doc), None) is None)


@pytest.mark.parametrize("text,where", [
    ('{"schema": "polhom_logic.policy", "q": [[1.0, NaN]]}', r"\$\.q\[0\]\[1\]: NaN is not a number JSON allows"),
    ('{"epsilon": 1e999}', r"\$\.epsilon: the number 1e999 is out of range"),
    ('{"rules": {"S1": [{"value": -Infinity}]}}', r"\$\.rules\.S1\[0\]\.value: -Infinity is not a number JSON allows"),
])
def test_non_finite_numbers_in_json_are_refused_naming_their_json_path(tmp_path, text, where):
    # issue 31: NaN/Infinity/1e999 were refused without the JSON path every other error names
    p = tmp_path / "bad.json"
    p.write_text(text)
    with pytest.raises(PolhomError, match=r"bad\.json: " + where):
        load_policy(p)
