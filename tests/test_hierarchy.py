"""Skills over skills: roles, SMDP policy graphs (version 2 files), call-and-return options, the second-level search."""

import json

import numpy as np
import pytest

from polhom_logic.abstraction import abstract_policies, save_skill, load_skill, verify_homomorphism
from polhom_logic.cli import main
from polhom_logic.domain import GridWorld, ReachDoor, parse_map
from polhom_logic.domain.grid.generate import generate_map
from polhom_logic.exceptions import ParameterError, PolicyFormatError
from polhom_logic.experiments.hierarchy import _smdp_graph, far_door, house
from polhom_logic.reuse.hierarchy import own_door_options
from polhom_logic.features.observe import observations, observe_one
from polhom_logic.learning import value_iteration
from polhom_logic.domain import door_binding
from polhom_logic.policy import load_policy, policy_graph, policy_to_json, save_policy
from polhom_logic.reuse import ChainOption, bindings, macro_table, run_option, smdp_q_learning
from polhom_logic.reuse.hierarchy import option_roles, skill_options, smdp_policy_graph, smdp_values

# three rooms in a row, A | B | C: door 0 joins A and B, door 1 joins B and C
ROW = """name: row
floor 0:
###########
#..#...#..#
#..D...D..#
#..#...#..#
###########
"""


@pytest.fixture(scope="module")
def row():
    return GridWorld(parse_map(ROW), ReachDoor(goal=1))




@pytest.fixture(scope="module")
def houses():
    """Three training houses' SMDP policy graphs over their own door policies."""
    return [_smdp_graph(house(s, 6, (21, 17)), 10.0) for s in range(3)]


def test_room_hops_count_doorways_and_reach_the_observations(row):
    m = row.grid
    assert m.room_hops([0]) == [0, 1, 2] and m.room_hops([2]) == [2, 1, 0]
    G = door_binding(m, 1)
    assert G["rooms"] == [1, 2] and G["room_hops"] == [1, 0, 0]
    obs = observations(row.attributes, G)
    for s in range(row.n_states):
        raw = {k: int(v[s]) for k, v in row.attributes.items()}
        assert observe_one(raw, G)["goal_hops"] == obs["goal_hops"][s]
    x = row.attributes["x"]
    assert set(obs["goal_hops"][x <= 2].tolist()) == {1} and set(obs["goal_hops"][x >= 4].tolist()) == {0}
    with pytest.raises(ParameterError, match=r"^goal: expected 'room_hops' to be a list of ints, got 'far'$"):
        observations(row.attributes, {**G, "room_hops": "far"})


def test_roles_name_the_door_towards_the_goal(row):
    opts = own_door_options(row)
    roles = option_roles(row, opts, bindings(row, "door"))
    assert roles.names == ["reach_door~0", "reach_door~1"]
    assert roles.option(row.state_id(1, 2, 0), "reach_door~0") == 0          # room A: its only door
    assert roles.option(row.state_id(5, 2, 0), "reach_door~0") == 1          # room B: the goal door first
    assert roles.option(row.state_id(5, 2, 0), "reach_door~1") == 0
    on_door0 = row.state_id(3, 2, 0)                                          # on door 0: it does not count itself
    assert roles.option(on_door0, "reach_door~0") == 1 and roles.option(on_door0, "reach_door~1") == -1
    with pytest.raises(ParameterError, match=r"^goals: expected one binding per option \(2\), got 1$"):
        option_roles(row, opts, bindings(row, "door")[:1])


def test_smdp_values_solve_the_smdp(row):
    assert np.allclose(smdp_values(row, []), value_iteration(row).q)
    opts = own_door_options(row)
    t = macro_table(row, opts, 0.99)
    q = smdp_values(row, opts, table=t)
    v = np.nanmax(q, axis=1)
    assert np.allclose(v, value_iteration(row).v)                             # options add no value beyond the optimum
    ok = (t.next >= 0) & ~row.goal_mask[:, None]
    target = t.reward + t.discount * np.where(t.done, 0.0, v[np.maximum(t.next, 0)])
    assert np.allclose(q[ok], target[ok])                                     # Bellman's equation, option by option
    with pytest.raises(ParameterError, match=r"^world: expected a deterministic world"):
        smdp_values(GridWorld(row.grid, ReachDoor(goal=1), stochastic=True), [])


def test_smdp_policy_graphs_are_version_2_files(tmp_path, row):
    opts = own_door_options(row)
    g = smdp_policy_graph(row, opts, option_roles(row, opts, bindings(row, "door")))
    acts = {d["action"] for _, _, d in g.edges(data=True)}
    assert "reach_door~0" in acts and all(d["tau"] >= 1 for _, _, d in g.edges(data=True))
    # from room A the policy takes the door skill: one edge to door 0, as long as the walk there
    a = row.state_id(1, 2, 0)
    (e,) = g.out_edges(a, data=True)
    assert e[2]["action"] == "reach_door~0" and row.states[e[1]][1:3] == (3, 2) and e[2]["tau"] >= 2
    save_policy(g, tmp_path / "p.json")
    doc = json.loads((tmp_path / "p.json").read_text())
    assert doc["version"] == 2 and len(doc["edges"][0]) == 7 and None in doc["q"][a]
    back = load_policy(tmp_path / "p.json")
    assert sorted(back.edges(data="tau")) == sorted(g.edges(data="tau")) and back.graph["options"] == g.graph["options"]
    flat = policy_to_json(policy_graph(row, value_iteration(row).q))
    assert flat["version"] == 1 and len(flat["edges"][0]) == 6                # a flat policy is written as before

    def refused(edit, message):
        d = json.loads(json.dumps(doc))
        edit(d)
        (tmp_path / "bad.json").write_text(json.dumps(d))
        with pytest.raises(PolicyFormatError, match=message):
            load_policy(tmp_path / "bad.json")
    refused(lambda d: d["edges"][0].pop(), r"bad\.json: \$\.edges\[0\]: expected \[s, s', action, pi, T, reward, tau\]")
    refused(lambda d: d.update(version=1), r"\$\.graph\.options: expected with version 2 \(an SMDP policy\) and only then")
    refused(lambda d: d["graph"]["options"].update({"fly": {"skill": "x", "kind": "door", "rank": 0}}),
            r"\$\.graph\.options\.fly: names no action of \$\.graph\.actions")
    refused(lambda d: d["edges"][0].__setitem__(6, 0), r"\$\.edges\[0\]: tau \(primitive steps\) must lie in 1\.\.1000000, got 0")
    flat["q"][0][0] = None
    (tmp_path / "flat.json").write_text(json.dumps(flat))
    with pytest.raises(PolicyFormatError, match=r"\$\.q\[0\]: expected 3 finite numbers$"):
        load_policy(tmp_path / "flat.json")


def test_a_call_and_return_skill_is_the_chain_of_its_options(row):
    opts = own_door_options(row)
    roles = option_roles(row, opts, bindings(row, "door"))
    gp = abstract_policies([_smdp_graph(row, 0.0)], grammar="skills").general
    chain = skill_options(gp, row, opts, roles, name="far")
    assert isinstance(chain, ChainOption)
    t = macro_table(row, opts + [chain], 0.99)
    k = row.n_actions + len(opts)
    for s in np.flatnonzero(chain.available):
        path = []
        end, reward, steps, done = run_option(row, chain, int(s), 0.99, path=path)
        assert (t.next[s, k], t.steps[s, k], bool(t.done[s, k])) == (end, steps, done)
        assert np.isclose(t.reward[s, k], reward) and t.option_path(len(opts), int(s)) == path
        assert done and row.goal_mask[end]                                    # in its own world it always arrives
    polled = skill_options(gp, row, opts, roles, execution="polled")
    assert not isinstance(polled, ChainOption) and (polled.available == chain.available).all()
    wet = GridWorld(row.grid, ReachDoor(goal=1), stochastic=True)
    with pytest.raises(ParameterError, match=r"option 'far': a call-and-return skill runs in deterministic worlds"):
        smdp_q_learning(wet, [skill_options(gp, wet, own_door_options(wet), option_roles(wet, own_door_options(wet), bindings(wet, "door")), name="far")], steps=10)
    with pytest.raises(ParameterError, match=r"^execution: expected 'call' or 'polled', got 'eager'$"):
        skill_options(gp, row, opts, roles, execution="eager")


def test_the_second_level_reads_rooms_and_passes_the_verifier(tmp_path, houses):
    res = abstract_policies(houses, grammar="skills")
    gp = res.general
    rules = {str(gp.ruleset.rules[b.id]): b.action for b in gp.states if not b.is_goal}
    assert rules.get("RHG ≤ 0 ∧ ADFG ≥ 1 ∧ IGR") == "reach_door~0"         # in the goal door's rooms: that door
    assert any(r.startswith("RHG = 1") and a == "reach_door~0" for r, a in rules.items())
    assert verify_homomorphism(gp, houses).ok
    save_skill(gp, tmp_path / "far.json")
    assert load_skill(tmp_path / "far.json").states[1].action == "reach_door~0"
    # an option edge moved to another end state breaks the homomorphism, and the verifier says where
    g = houses[0].copy()
    s, s2, key = next((s, s2, k) for s, s2, k, d in g.edges(keys=True, data=True) if d["action"] == "reach_door~0"
                      and not g.nodes[s2]["goal"])
    d = g.edges[s, s2, key]
    g.remove_edge(s, s2, key)
    g.add_edge(s, s, key=key, **d)
    rep = verify_homomorphism(gp, [g, *houses[1:]])
    assert not rep.ok and any(v.state == s for v in rep.violations)


def test_prefer_weighted_breaks_ties_and_nothing_else(row):
    base = smdp_q_learning(row, [], steps=3000, seed=4, eval_every=1000)
    same = smdp_q_learning(row, [], steps=3000, seed=4, eval_every=1000, prefer_weighted=True)
    assert np.array_equal(base.q, same.q) and np.array_equal(base.curve.returns, same.curve.returns)   # primitives: no bias
    opts = own_door_options(row)
    for o in opts:
        o.weight = 3.0
    r = smdp_q_learning(row, opts, steps=1, seed=0, eval_every=1, prefer_weighted=True)
    a = row.state_id(1, 2, 0)
    assert np.argmax(r.q[a]) >= row.n_actions                                 # untried: the heavier option first


def test_far_door_and_houses():
    m = generate_map(seed=3, rooms=6, size=(21, 17))
    k = far_door(m)
    hops = [max(m.room_hops(m.rooms_at(d.x, d.y))) for d in m.doors]
    assert hops[k] == max(hops) and house(3, 6, (21, 17)).task.goal == k
    with pytest.raises(ParameterError, match=r"^world 'strip' has no door$"):
        far_door(parse_map("floor 0:\n#####\n#...#\n#####\n", name="strip"))


def test_cli_refuses_a_negative_slack(capsys):
    assert main(["hierarchy", "--out", "x", "--slack", "-1"]) == 2
    assert "argument --slack: expected a value in [0, 1000000.0], got '-1'" in capsys.readouterr().err


def test_own_options_are_one_shortest_path_solver_checked_against_networkx():
    # issue 31: own-door options (hierarchy) and own chore options (CLEAN ROOMS) had two solvers
    import networkx as nx
    from polhom_logic.reuse import shortest_path_option
    w = GridWorld("e1_four_rooms", ReachDoor(goal=2))
    done = w.goal_mask
    opt = shortest_path_option(w, "door2", done)
    nxt = w.next_state[:, :, 0]
    g = nx.DiGraph((int(s), int(nxt[s, a])) for s in range(w.n_states) for a in range(w.n_actions) if not done[s])
    dist = nx.multi_source_dijkstra_path_length(g.reverse(), [int(s) for s in np.flatnonzero(done)])
    for s in np.flatnonzero(opt.available):
        a = opt.action[s]
        assert dist[int(nxt[s, a])] == dist[int(s)] - 1                          # one step nearer
        assert all(dist.get(int(nxt[s, b]), np.inf) >= dist[int(s)] - 1 for b in range(a))   # the lowest such action
    assert set(np.flatnonzero(opt.available)) == {s for s in dist if not done[s]}
    q = value_iteration(GridWorld("e1_four_rooms", ReachDoor(goal=1))).q
    row = GridWorld("e1_four_rooms", ReachDoor(goal=1))
    door1 = own_door_options(row)[1]
    best = np.isclose(q, q.max(axis=1, keepdims=True), atol=1e-9)
    live = np.flatnonzero(door1.available)
    assert best[live, door1.action[live]].all()              # the own option takes an optimal action of its own task
    with pytest.raises(ParameterError, match=r"^world: expected a deterministic world \(option 'x' is solved on its dynamics\)$"):
        shortest_path_option(GridWorld("e1_two_rooms", stochastic=True), "x", done[:0])
