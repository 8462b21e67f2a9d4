"""Goal-based policy graphs (Def. 1): structure, ties, JSON, sampling, determinism."""

import json

import networkx as nx
import numpy as np
import pytest

from polhom_logic.domain import GridWorld, ReachDoor
from polhom_logic.exceptions import PolicyFormatError
from polhom_logic.learning import q_learning, value_iteration
from polhom_logic.policy import (load_policy, policy_graph, policy_matrix, sample_trajectories, sample_trajectory,
                                 save_policy, world_of)


@pytest.fixture(scope="module")
def graph(two_rooms):
    return policy_graph(two_rooms, value_iteration(two_rooms)[1])


def test_graph_structure(two_rooms, graph):
    assert isinstance(graph, nx.MultiDiGraph) and graph.number_of_nodes() == two_rooms.n_states
    assert graph.graph["actions"] == ["FORWARD", "TURN-LEFT", "TURN-RIGHT"]
    assert graph.graph["goal"] == {"kind": "door", "index": 0, "x": 8, "y": 8, "floor": 0, "ax": 0, "ay": 1,
                                   "rooms": [0, 1], "room_hops": [0, 0]}
    goals = [s for s in graph if graph.nodes[s]["goal"]]
    assert len(goals) == 2 and all(graph.nodes[s]["termination"] and graph.out_degree(s) == 0 for s in goals)
    s = two_rooms.state_id(6, 5, 0)
    n = graph.nodes[s]
    assert (n["x"], n["y"], n["o"], n["initiation"], n["goal"]) == (6, 5, 0, True, False)
    assert {"blocked_front", "door0_x", "obj0_present"} <= set(n)


def test_greedy_ties_split_evenly_in_the_graph(two_rooms, graph):
    s = two_rooms.state_id(8, 5, 3)   # facing away from the door below: turning either way costs the same
    out = {d["action"]: d["pi"] for _, _, d in graph.out_edges(s, data=True)}
    assert out == {"TURN-LEFT": 0.5, "TURN-RIGHT": 0.5}


def test_stochastic_edges_carry_T():
    w = GridWorld("e1_two_rooms", stochastic=True)
    g = policy_graph(w, value_iteration(w)[1])
    s = w.state_id(8, 6, 1)
    edges = [(d["action"], d["T"]) for _, _, d in g.out_edges(s, data=True)]
    assert sorted(edges) == [("FORWARD", 0.1), ("FORWARD", 0.1), ("FORWARD", 0.8)]
    pi = policy_matrix(g)
    live = ~w.goal_mask
    np.testing.assert_allclose(pi[live].sum(axis=1), 1.0)


def test_json_round_trip_is_identical(tmp_path, graph):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    save_policy(graph, a)
    g2 = load_policy(a)
    save_policy(g2, b)
    assert a.read_bytes() == b.read_bytes()
    assert dict(g2.nodes(data=True)) == dict(graph.nodes(data=True))
    assert sorted(g2.edges(keys=True, data=True)) == sorted(graph.edges(keys=True, data=True))
    assert g2.graph["goal"] == graph.graph["goal"]


def test_world_of_rebuilds_the_world(graph, two_rooms):
    w = world_of(graph)
    assert w.states == two_rooms.states and np.array_equal(w.next_state, two_rooms.next_state)


def test_same_seed_identical_policy_file(tmp_path):
    def learn(seed, name):
        w = GridWorld("e1_four_rooms", ReachDoor(goal=1))
        res = q_learning(w, steps=60_000, seed=seed)
        save_policy(policy_graph(w, res.q), tmp_path / name)
        return (tmp_path / name).read_bytes()
    assert learn(4, "a.json") == learn(4, "b.json")
    assert learn(4, "a.json") != learn(5, "c.json")


def test_sampled_trajectories_reach_the_goal(two_rooms, graph):
    for traj in sample_trajectories(graph, 20, seed=1):
        assert graph.nodes[traj[-1][2]]["goal"]
        for s, a, s2 in traj:
            assert graph.has_edge(s, s2, key=a)
    t1 = sample_trajectory(graph, seed=9)
    assert t1 == sample_trajectory(graph, seed=9)


def _corrupt(tmp_path, graph, edit):
    p = tmp_path / "p.json"
    save_policy(graph, p)
    data = json.loads(p.read_text())
    edit(data)
    p.write_text(json.dumps(data))
    return p


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda d: d.update(schema="other"), r"\$\.schema: expected 'polhom_logic.policy', got 'other'"),
        (lambda d: d.update(version=99), r"\$\.version: expected one of 1, 2, got 99"),
        (lambda d: d.update(n_states="many"), r"\$\.n_states: 'many' is not of type 'integer'"),
        (lambda d: d["attributes"].update(x=[1, 2]), r"\$\.attributes\.x: expected a list of 834 numbers \(ints or finite floats\)"),
        (lambda d: d["edges"].__setitem__(0, [0, 1, 0, 2.0, 1.0, -0.25]), r"\$\.edges\[0\]: pi and T must lie in \(0, 1\], got pi=2.0, T=1.0"),
        (lambda d: d["edges"].__setitem__(0, ["__import__('os')", 1, 0, 1.0, 1.0, 0]), r"\$\.edges\[0\]: expected \[s, s', action, pi, T, reward\]"),
        (lambda d: d["edges"].pop(0), r"\$\.edges: non-terminal state 0 has no action"),
        (lambda d: d["graph"].update(task="reach"), r"\$\.graph\.task: 'reach' is not of type 'object'"),
        (lambda d: d["q"].__setitem__(3, [1.0]), r"\$\.q\[3\]: expected 3 finite numbers"),
    ],
)
def test_bad_policy_files_are_refused(tmp_path, graph, edit, message):
    p = _corrupt(tmp_path, graph, edit)
    with pytest.raises(PolicyFormatError, match=message):
        load_policy(p)


def test_not_json_and_missing(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text("{nope")
    with pytest.raises(PolicyFormatError, match=r"bad.json:1:2: not valid JSON"):
        load_policy(p)
    with pytest.raises(PolicyFormatError, match=r"missing.json: cannot read file"):
        load_policy(tmp_path / "missing.json")


def test_atomic_write_keeps_old_file_on_failure(tmp_path, graph, monkeypatch):
    p = tmp_path / "p.json"
    save_policy(graph, p)
    before = p.read_bytes()
    import polhom_logic._io as io

    def boom(*a, **k):
        raise OSError("disk full")
    monkeypatch.setattr(io.os, "replace", boom)
    with pytest.raises(OSError):
        save_policy(graph, p)
    assert p.read_bytes() == before and [f.name for f in tmp_path.iterdir()] == ["p.json"]


def test_node_link_round_trip_and_refusals():
    import json

    from polhom_logic.exceptions import PolhomError
    from polhom_logic.policy import from_node_link, policy_to_json, to_node_link
    w = GridWorld("e1_two_rooms", ReachDoor(goal=0), stochastic=True)
    g = policy_graph(w, value_iteration(w)[1])
    data = json.loads(json.dumps(to_node_link(g)))                 # through text, as a file would be
    assert policy_to_json(from_node_link(data)) == policy_to_json(g)
    bad = [None, {}, {"nodes": [], "edges": "x"}, {**data, "directed": False},
           {**data, "nodes": [{**data["nodes"][0], "id": "0"}] + data["nodes"][1:]},
           {**data, "nodes": data["nodes"][1:]},
           {**data, "edges": [{**data["edges"][0], "action": "JUMP"}] + data["edges"][1:]},
           {**data, "edges": [{**data["edges"][0], "pi": "1"}] + data["edges"][1:]},
           {**data, "graph": {**data["graph"], "incoming_graph_data": [[0, 1]]}}]
    for doc in bad:
        with pytest.raises(PolhomError, match=r"^nl\.json: \$"):
            from_node_link(doc, source="nl.json")


def test_the_published_schemas_are_the_shipped_ones():
    """docs/formats.md shows each JSON Schema the readers use, as shipped (no stale copy)."""
    import re
    from pathlib import Path
    docs = (Path(__file__).resolve().parents[1] / "docs" / "formats.md").read_text()
    shown = {json.loads(b)["$id"]: json.loads(b) for b in re.findall(r"```json\n(.*?)```", docs, re.S)}
    shipped = {}
    for f in (Path(__file__).resolve().parents[1] / "polhom_logic" / "schemas").glob("*.json"):
        d = json.loads(f.read_text())
        shipped[d["$id"]] = d
    assert shown == shipped


def test_a_rounding_below_zero_is_no_value_gap(tmp_path):
    """CliffWalking's learned policy once evaluated 3.6e-15 above V*: the gap is 0 and the file it is written to loads."""
    from gymnasium import make
    from polhom_logic.domain import TabularMDP
    from polhom_logic.learning import value_gap, value_iteration
    cliff = TabularMDP.from_gymnasium(make("CliffWalking-v1")).with_goal({"row": 0, "col": 11})
    q = value_iteration(cliff).q
    assert value_gap(cliff, q) == 0.0
    g = policy_graph(cliff, q)
    g.graph.update(policy_id="cliff", converged=True, value_gap=-3.552713678800501e-15)   # as an earlier release wrote it
    path = tmp_path / "cliff.json"
    save_policy(g, path)
    assert load_policy(path).graph["value_gap"] == 0.0
