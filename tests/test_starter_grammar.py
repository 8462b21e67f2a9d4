"""`starter_grammar` / `polhom grammar init`: a grammar over any MDP's attributes, pinned text, errors, and the pipeline on it."""

import json

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from polhom_logic.cli import main
from polhom_logic.domain import TabularMDP
from polhom_logic.exceptions import ParameterError
from polhom_logic.features import FeatureSpace, graph_observations, parse_grammar
from polhom_logic.features.starter import starter_grammar
from polhom_logic.learning import value_iteration
from polhom_logic.policy import policy_graph, save_policy


def _grid(width=5, height=4, extra=None):
    """A plain width x height grid (UP, DOWN, LEFT, RIGHT; walls at the edges), attributes row and col (and ``extra``)."""
    cells = [(r, c) for r in range(height) for c in range(width)]
    idx = {rc: i for i, rc in enumerate(cells)}
    moves = [(-1, 0), (1, 0), (0, -1), (0, 1)]
    nxt = np.array([[idx.get((r + dr, c + dc), idx[(r, c)]) for dr, dc in moves] for r, c in cells])
    attrs = {"row": np.array([r for r, _ in cells]), "col": np.array([c for _, c in cells])}
    attrs.update(extra or {})
    return TabularMDP.from_arrays(nxt, reward=-1.0, attributes=attrs, action_names=["UP", "DOWN", "LEFT", "RIGHT"],
                                  name="grid")


def _policy(mdp, goal, pid=None):
    task = mdp.with_goal(goal)
    g = policy_graph(task, value_iteration(task).q)
    g.graph.update(policy_id=pid or "_".join(f"{k}{v}" for k, v in goal.items()), converged=True, value_gap=0.0)
    return g


def test_the_grammar_of_a_grid_is_the_differences_signs_distance_and_places():
    g = _policy(_grid(), {"row": 0, "col": 4})
    text = starter_grammar([g], name="grid")
    body = [l for l in text.splitlines() if l.startswith(("attribute", "rule", "features", "name"))]
    assert body == [
        'attribute ROW   : num  = row       "the state\'s row (0 to 3)"',
        'attribute G_ROW : num  = goal_row  "the goal\'s row"',
        'attribute COL   : num  = col       "the state\'s col (0 to 4)"',
        'attribute G_COL : num  = goal_col  "the goal\'s col"',
        "rule Delta : num  = sub(G_ROW, ROW) | sub(G_COL, COL)",
        "rule Dist  : num  = add(abs(sub(G_ROW, ROW)), abs(sub(G_COL, COL)))",
        "rule Raw   : num  = ROW | COL",
        "rule Num   : num  = Delta | Dist | Raw",
        "rule Sign  : bool = gt(Delta, 0) | lt(Delta, 0) | eq(Delta, 0)",
        "rule Bool  : bool = Sign",
        "features Num, Bool",
        'name D_ROW = sub(G_ROW, ROW)  "row still to go (the goal\'s minus the state\'s)"',
        'name D_COL = sub(G_COL, COL)  "col still to go (the goal\'s minus the state\'s)"',
        'name DIST  = add(abs(sub(G_ROW, ROW)), abs(sub(G_COL, COL)))  "the Manhattan distance from the goal over row, col"',
    ]
    space = FeatureSpace(parse_grammar(text)).fit(graph_observations(g))
    assert space.names_ == ["D_COL", "D_ROW", "DIST", "COL", "ROW", "D_COL = 0", "D_ROW = 0"]   # "< 0", "> 0": one value each here, or the complement of "= 0"
    X = space.transform(graph_observations(g))
    dist = X[:, space.names_.index("DIST")]
    obs = graph_observations(g)
    np.testing.assert_array_equal(dist, np.abs(0 - obs["row"]) + np.abs(4 - obs["col"]))


def test_flags_constants_and_unbound_numbers():
    n = 20
    mdp = _grid(extra={"lava": np.isin(np.arange(n), [6, 7]), "zone": np.arange(n) // 7, "level": np.zeros(n, dtype=int)})
    text = starter_grammar([_policy(mdp, {"col": 2})])
    assert 'attribute LAVA  : bool = lava      "the state\'s lava holds (0 or 1)"' in text
    assert 'attribute ZONE  : num  = zone      "the state\'s zone (0 to 2)"' in text
    assert "# left out, the same on every state: level (0)\n" in text
    assert "rule Delta : num  = sub(G_COL, COL)\n" in text and "Dist" not in text   # one bound attribute: no distance
    assert "rule Raw   : num  = COL | ROW | ZONE" in text and "rule Flag  : bool = LAVA" in text


def _renamed(g, old, new):
    """``g`` with node attribute ``old`` called ``new`` (a graph built by hand, not through TabularMDP's checks)."""
    for _, d in g.nodes(data=True):
        d[new] = d.pop(old)
    return g


@pytest.mark.parametrize("make,message", [
    (lambda: starter_grammar([]), "graphs: expected at least one policy graph, got none"),
    (lambda: starter_grammar([_policy(_grid(), {"row": 1})], name="my grammar"),
     "name: expected an identifier (letters, digits, '_'), got 'my grammar'"),
    (lambda: starter_grammar([_renamed(_policy(_grid(), {"row": 1}), "col", "zone-id")]),
     "policies: attribute 'zone-id' is not a name a grammar can read (letters, digits and '_', not starting with a "
     "digit); rename it in the MDP's attributes"),
])
def test_errors_are_pinned(make, message):
    with pytest.raises(ParameterError) as exc:
        make()
    assert str(exc.value) == message


def test_a_domain_whose_attributes_never_vary_has_no_grammar():
    mdp = TabularMDP.from_arrays(np.array([[1], [1]]), reward=-1.0, attributes={"k": np.zeros(2, dtype=int)}, name="flat")
    g = policy_graph(mdp, np.zeros((2, 1)))
    with pytest.raises(ParameterError, match=r"graphs: no attribute varies over their states \(k\): a grammar would have no feature"):
        starter_grammar([g])


@settings(max_examples=25, deadline=None)
@given(st.lists(st.sampled_from(["a", "b_1", "Speed", "x2", "goal_like"]), min_size=1, max_size=4, unique=True),
       st.data())
def test_any_attributes_give_a_grammar_that_reads_them(names, data):
    """Whatever the attribute names and values, the text parses, reads only attributes the states have, and fits."""
    n = 12
    attrs = {k: np.array(data.draw(st.lists(st.integers(-3, 3), min_size=n, max_size=n), label=k)) for k in names}
    attrs["i"] = np.arange(n)                           # the goal is state n - 1 alone
    nxt = np.array([[(s + 1) % n, s] for s in range(n)])
    mdp = TabularMDP.from_arrays(nxt, reward=-1.0, attributes=attrs, name="any")
    bound = data.draw(st.sets(st.sampled_from(names), max_size=len(names)), label="bound")
    goal = {"i": n - 1, **{k: int(attrs[k][n - 1]) for k in bound}}
    g = _policy(mdp, goal, pid="p")
    text = starter_grammar([g])
    grammar = parse_grammar(text)
    obs = graph_observations(g)
    assert set(grammar.raw_attributes()) <= set(obs)
    space = FeatureSpace(grammar).fit(obs)
    assert space.transform(obs).shape == (n, len(space.features_))
    for k in goal:                                      # every bound attribute's difference is named
        assert f'{k} still to go' in text
    varying = [k for k in attrs if k not in goal and len(set(attrs[k].tolist())) > 1]
    assert all(f"= {k} " in text for k in varying)     # and every other attribute that varies is read


def test_cli_writes_a_grammar_the_pipeline_runs_on(tmp_path, capsys):
    mdp = _grid()
    files = []
    for goal in ({"row": 0, "col": 0}, {"row": 3, "col": 4}, {"row": 0, "col": 4}):
        files.append(str(tmp_path / f"p{len(files)}.json"))
        save_policy(_policy(mdp, goal), files[-1])
    out = tmp_path / "grid.grammar"
    assert main(["grammar", "init", *files, "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert said.startswith(f"{out}: grammar grid, ") and f"--grammar {out}" in said
    assert main(["grammar", "init", *files, "--out", str(out)]) == 2
    assert f"--out: {out} exists; give --replace to write over it, or another file" in capsys.readouterr().err
    assert main(["grammar", "init", files[0], "--out", str(out), "--replace", "--name", "g2"]) == 0
    assert "grammar g2 " in out.read_text()
    assert main(["grammar", "init", files[0], "--out", str(tmp_path / "g.grammar"), "--name", "a b"]) == 2
    assert capsys.readouterr().err == "polhom: error: --name: expected an identifier (letters, digits, '_'), got 'a b'\n"
    assert main(["grammar", "init", files[0], "--out", str(tmp_path / "2d.grammar")]) == 0
    assert "grammar g_2d " in (tmp_path / "2d.grammar").read_text()      # a stem starting with a digit
    assert main(["grammar", "init", *files, "--out", str(out), "--replace"]) == 0
    assert main(["grammar", "check", str(out), "--policy", files[0]]) == 0
    capsys.readouterr()
    skill = tmp_path / "skill.json"
    assert main(["abstract", *files, "--grammar", str(out), "--out", str(skill)]) == 0
    assert main(["verify", str(skill), *files]) == 0
    assert "options act as the policies at 100.0%" in capsys.readouterr().out
    assert main(["rules", "export", str(skill), "--format", "json"]) == 0
    rules = json.loads(capsys.readouterr().out)
    assert rules and "DIST" in json.dumps(rules)

