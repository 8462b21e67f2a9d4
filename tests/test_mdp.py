"""Any tabular MDP: TabularMDP built three ways, GridWorld behind the same interface, a domain with no space at all."""

from __future__ import annotations

import json

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polhom_logic.abstraction import abstract_policies, load_skill, save_skill, verify_homomorphism
from polhom_logic.domain import MDP, GridWorld, ReachDoor, TabularMDP, check_mdp
from polhom_logic.exceptions import ParameterError
from polhom_logic.learning import greedy_policy, policy_evaluation, q_learning, value_iteration
from polhom_logic.policy import load_policy, policy_graph, policy_to_json, save_policy, world_of
from polhom_logic.reuse import general_options, run_option, smdp_q_learning
from polhom_logic.rules import export_ruleset

gym = pytest.importorskip("gymnasium", exc_type=ImportError)


def frozen_lake(slippery=True):
    return gym.make("FrozenLake-v1", is_slippery=slippery)


def arrays_of(env):
    """The model of a toy-text env as arrays, written out by hand from its P."""
    u = env.unwrapped
    S, A = u.observation_space.n, u.action_space.n
    K = max(len(u.P[s][a]) for s in range(S) for a in range(A))
    nxt = np.repeat(np.arange(S)[:, None, None], A, axis=1).repeat(K, axis=2)
    prob, rew, done = np.zeros(nxt.shape), np.zeros(nxt.shape), np.zeros(nxt.shape, dtype=bool)
    for s in range(S):
        for a in range(A):
            merged = {}
            for p, s2, r, d in u.P[s][a]:
                merged[(s2, r, d)] = merged.get((s2, r, d), 0.0) + p
            for k, ((s2, r, d), p) in enumerate(merged.items()):
                nxt[s, a, k], prob[s, a, k], rew[s, a, k], done[s, a, k] = s2, p, r, d
    return nxt, prob, rew, done


def three_ways(env):
    """The same FrozenLake from Gymnasium, from arrays and from a networkx graph."""
    g = TabularMDP.from_gymnasium(env)
    common = dict(action_names=g.action_names, start_states=g.start_states, name=g.name, source=g.source)
    a = TabularMDP.from_arrays(*arrays_of(env), attributes=g.attributes, **common)
    G = nx.MultiDiGraph()
    for s in range(g.n_states):
        G.add_node(s, **{k: int(v[s]) for k, v in g.attributes.items()})
    live = {s for s in range(g.n_states) if not g.terminal_mask[s]}
    for s in sorted(live):
        for j, name in enumerate(g.action_names):
            for k in range(g.prob.shape[2]):
                if g.prob[s, j, k] > 0:
                    G.add_edge(s, int(g.next_state[s, j, k]), action=name, prob=float(g.prob[s, j, k]),
                               reward=float(g.reward[s, j, k]), done=bool(g.done[s, j, k]))
    n = TabularMDP.from_networkx(G, start_states=list(g.start_states), **{k: v for k, v in common.items() if k != "start_states"})
    return g, a, n


@pytest.mark.parametrize("slippery", [False, True])
def test_three_constructors_give_byte_identical_policies(slippery):
    g, a, n = three_ways(frozen_lake(slippery))
    goal = {"tile": 3}
    docs = []
    for mdp in (g, a, n):
        task = mdp.with_goal(goal)
        assert np.array_equal(task.next_state * (task.prob > 0), g.with_goal(goal).next_state * (task.prob > 0))
        res = q_learning(task, steps=20_000, seed=0)
        docs.append(json.dumps(policy_to_json(policy_graph(task, res.q)), sort_keys=True))
    assert docs[0] == docs[1] == docs[2]


def mdps():
    w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
    ws = GridWorld("e1_two_rooms", ReachDoor(goal=0), stochastic=True)
    lake = TabularMDP.from_gymnasium(frozen_lake(True)).with_goal({"tile": 3})
    return {"grid": w, "grid_stochastic": ws, "frozen_lake": lake, "counter": counter().with_goal({"stock": 6})}


@pytest.fixture(params=["grid", "grid_stochastic", "frozen_lake", "counter"])
def mdp(request):
    return mdps()[request.param]


def test_every_mdp_implements_the_interface(mdp):
    assert isinstance(mdp, MDP) and check_mdp(mdp) is mdp
    S, A, K = mdp.next_state.shape
    assert (S, A) == (mdp.n_states, mdp.n_actions) and len(mdp.action_names) == A and K >= 3
    assert mdp.prob.shape == mdp.reward.shape == mdp.done.shape == (S, A, K)
    np.testing.assert_allclose(mdp.prob.sum(axis=2), 1.0)
    assert all(len(v) == S for v in mdp.attributes.values())
    assert not mdp.goal_mask[mdp.start_states].any()
    # goals are absorbing and end the episode
    g = np.flatnonzero(mdp.goal_mask)
    assert (mdp.next_state[g][mdp.prob[g] > 0] == np.repeat(g, (mdp.prob[g] > 0).sum(axis=(1, 2)))).all()
    # Gymnasium's P is the arrays
    for s in (0, S // 2, S - 1):
        for a in range(A):
            out = [(p, s2, r, d) for p, s2, r, d in mdp.P[s][a]]
            live = mdp.prob[s, a] > 0
            assert sorted(out) == sorted(zip(mdp.prob[s, a][live].tolist(), mdp.next_state[s, a][live].tolist(),
                                             mdp.reward[s, a][live].tolist(), mdp.done[s, a][live].tolist()))
    assert isinstance(mdp.describe(int(mdp.start_states[0])), str)


def test_step_draws_the_models_outcomes_from_the_seed(mdp):
    def episode(seed):
        ep = mdp.episode(seed=seed)
        s, _ = ep.reset()
        out = [s]
        for t in range(30):
            a = t % mdp.n_actions
            s2, r, term, trunc, _ = ep.step(a)
            k = [k for k in range(mdp.prob.shape[2]) if mdp.prob[s, a, k] > 0 and mdp.next_state[s, a, k] == s2]
            assert k and r in mdp.reward[s, a, k] and term in mdp.done[s, a, k]
            out.append(s2)
            if term:
                s, _ = ep.reset()
            else:
                s = s2
        return out
    assert episode(7) == episode(7)


def test_value_iteration_agrees_with_policy_evaluation(mdp):
    vi = value_iteration(mdp)
    v = policy_evaluation(mdp, greedy_policy(vi.q), gamma=0.99)
    np.testing.assert_allclose(v, vi.v, atol=1e-6)


# ---------------------------------------------------------------------- a domain with no space at all
def counter(n=10):
    """A stock counter: SELL lowers the stock, BUY raises it, WAIT keeps it; each step costs 1."""
    nxt = np.array([[[max(s - 1, 0)], [min(s + 1, n - 1)], [s]] for s in range(n)])
    return TabularMDP.from_arrays(nxt, reward=-1.0, attributes={"stock": np.arange(n)},
                                  action_names=["SELL", "BUY", "WAIT"], name="counter")


COUNTER_GRAMMAR = """
grammar counter "Features of (s, G) for a stock counter"
sort num : number
sort bool : boolean
attribute N : num = stock       "units in stock"
attribute T : num = goal_stock  "the stock level to reach"
operator sub(num, num) -> num   text "$0 - $1"
operator lt(num, num) -> bool   text "$0 < $1"
operator gt(num, num) -> bool   text "$0 > $1"
rule Num  : num  = N | T | sub(T, N)
rule Bool : bool = lt(Num, 0) | gt(Num, 0)
features Num, Bool
"""


def test_a_counter_goes_through_learn_abstract_verify_export_reuse(tmp_path):
    grammar = tmp_path / "counter.grammar"
    grammar.write_text(COUNTER_GRAMMAR)
    base = counter()
    files = []
    for t in (2, 7):
        task = base.with_goal({"stock": t})
        res = q_learning(task, steps=50_000, seed=t, stop_when_optimal=True)
        assert res.optimal
        g = policy_graph(task, res.q)
        g.graph.update(policy_id=f"stock{t}", converged=True)
        save_policy(g, tmp_path / f"stock{t}.json")
        files.append(tmp_path / f"stock{t}.json")
    back = load_policy(files[0])
    assert "x" not in back.nodes[0] and back.graph["goal"] == {"stock": 2}
    w = world_of(back)
    assert isinstance(w, TabularMDP) and np.array_equal(w.next_state[:, :, 0], base.with_goal({"stock": 2}).next_state[:, :, 0])
    gp = abstract_policies(files, grammar=grammar).general
    assert len(gp.states) >= 3
    rep = verify_homomorphism(gp, files)
    assert rep.ok, rep.counts()
    assert "T - N" in export_ruleset(gp.ruleset, "text")
    for fmt in ("latex", "python", "json"):
        assert export_ruleset(gp.ruleset, fmt)
    save_skill(gp, tmp_path / "skill.json")
    gp = load_skill(tmp_path / "skill.json")
    # reuse: a stock level never trained on
    task = base.with_goal({"stock": 4})
    opt = general_options(gp, task, goals=[{"stock": 4}], name="restock")[0]
    reached = [bool(task.goal_mask[run_option(task, opt, int(s), 0.99)[0]]) for s in np.flatnonzero(opt.available)]
    assert reached and all(reached)
    r = smdp_q_learning(task, [opt], steps=2_000, eval_every=500, seed=0)
    assert r.curve.floor == pytest.approx(-1.0 / 0.01)          # the counter's own step cost, not the grid's


# ---------------------------------------------------------------------- errors a new user meets
def test_a_gymnasium_env_is_refused_with_the_way_to_wrap_it():
    env = gym.make("Taxi-v4")
    with pytest.raises(ParameterError, match=r"^world: expected a tabular MDP \(polhom_logic.domain.TabularMDP or GridWorld\), "
                                             r"got TimeLimit, which lacks n_states, .*; a Gymnasium environment becomes one "
                                             r"with TabularMDP.from_gymnasium\(env\)$"):
        q_learning(env)
    with pytest.raises(ParameterError, match=r"got TaxiEnv, which lacks"):
        value_iteration(env.unwrapped)
    with pytest.raises(ParameterError, match=r"^grid: expected a GridMap, a built-in world name or a map file path, got "
                                             r"TimeLimit; a Gymnasium environment becomes an MDP with"):
        GridWorld(env)


def test_gymnasium_env_without_a_model_is_refused():
    with pytest.raises(ParameterError, match=r"^env: expected a Gymnasium environment with Discrete observation and action "
                                             r"spaces and a model P"):
        TabularMDP.from_gymnasium(gym.make("CartPole-v1"))


def test_a_graph_that_is_not_a_policy_graph_is_refused():
    G = nx.MultiDiGraph()
    G.add_node(0, stock=0, termination=False, goal=False)
    G.add_node(1, stock=1, termination=True, goal=True)
    G.add_edge(0, 1, action="BUY", pi=1.0)
    G.graph.update(actions=["BUY"], goal={"stock": 1})
    with pytest.raises(ParameterError, match=r"^policy 'policy#0': edge 0 -> 1 lacks T \(a policy graph's edges carry"):
        abstract_policies([G])


def test_options_on_a_tabular_mdp_need_their_goals():
    gp = pytest.importorskip("polhom_logic.datasets").load_reach_door_skill()
    with pytest.raises(ParameterError, match=r"^goals: expected the goal bindings to make options for .* only a grid world "
                                             r"has doors to default to, got TabularMDP$"):
        general_options(gp, counter())


@pytest.mark.parametrize("make,message", [
    (lambda: TabularMDP([[[0], [1]]], attributes={"i": [0]}), r"^next_state: expected state ids 0..0, got 1 \(state 0, action 1, outcome 0\)$"),
    (lambda: TabularMDP([[[0, 0]]], [[[0.5, 0.4]]], attributes={"i": [0]}), r"^prob: expected the outcomes of each state and action to sum to 1, got 0.9 \(state 0, action 0\)$"),
    (lambda: TabularMDP([[[0, 0]]], attributes={"i": [0]}), r"^prob: expected probabilities of shape \(1, 1, 2\) \(needed when K = 2 > 1\)$"),
    (lambda: TabularMDP([[[0]]], attributes={"i": [0, 1]}), r"^attributes\['i'\]: expected 1 numbers \(one per state\), got shape \(2,\)$"),
    (lambda: TabularMDP([[[0]]], attributes={"i": ["a"]}), r"^attributes\['i'\]: expected 1 numbers \(one per state\), got values of type <U1$"),
    (lambda: TabularMDP([[[0]]], attributes={"i": [0]}, action_names=["A", "B"]), r"^action_names: expected 1 distinct names"),
    (lambda: TabularMDP([[[0]]], reward=[[[np.nan]]], attributes={"i": [0]}), r"^reward: expected finite numbers, got nan$"),
    (lambda: counter().with_goal({"level": 3}), r"^goal: names attribute 'level', which the states do not have \(they have: stock\)$"),
    (lambda: counter().with_goal({"stock": 99}), r"^goal: no state of 'counter' has \{'stock': 99\}$"),
    (lambda: counter().with_goal({"stock": True}), r"^goal: expected a number for attribute 'stock', got True$"),
    (lambda: counter().restrict([0, 1]), r"^states: expected a set closed under the model, but state 1 \(action BUY\) leads to state 2, outside it$"),
    (lambda: TabularMDP([[[0]]], done=True, attributes={"i": [0]}), r"^start_states: expected at least one start state that is not terminal"),
    (lambda: TabularMDP.from_networkx(nx.MultiDiGraph([(0, 1, {"prob": 1.0})])), r"^G: expected every edge to carry 'action', got edge 0 -> 1 with \['prob'\]$"),
])
def test_bad_models_get_pinned_errors(make, message):
    with pytest.raises(ParameterError, match=message):
        make()


def test_a_networkx_node_missing_an_action_is_named():
    G = nx.MultiDiGraph()
    G.add_nodes_from([(0, {"i": 0}), (1, {"i": 1}), (2, {"i": 2})])
    G.add_edge(0, 1, action="go")
    G.add_edge(0, 0, action="stay")
    G.add_edge(1, 2, action="go")
    with pytest.raises(ParameterError, match=r"^G: node 1 has no edge for action 'stay'; every node with out-edges needs "
                                             r"every action \(go, stay\)$"):
        TabularMDP.from_networkx(G)


def test_a_policy_file_whose_embedded_model_is_broken_is_refused(tmp_path):
    task = counter().with_goal({"stock": 3})
    doc = policy_to_json(policy_graph(task, value_iteration(task).q))
    doc["graph"]["mdp"]["next_state"][0][0][0] = 99
    p = tmp_path / "p.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(Exception, match=r"p.json: \$\.graph\.mdp: next_state: expected state ids 0..9, got 99 "
                                        r"\(state 0, action 0, outcome 0\)$"):
        load_policy(p)


# ---------------------------------------------------------------------- properties
@st.composite
def random_mdp(draw):
    S, A, K = draw(st.integers(2, 6)), draw(st.integers(1, 3)), draw(st.integers(1, 4))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    nxt = rng.integers(0, S, size=(S, A, K))
    prob = rng.random((S, A, K)) + 0.05
    prob /= prob.sum(axis=2, keepdims=True)
    rew = np.round(rng.normal(size=(S, A, K)), 3)
    return TabularMDP(nxt, prob, rew, attributes={"i": np.arange(S), "w": rng.random(S)}, name="random")


@settings(max_examples=40, deadline=None)
@given(random_mdp())
def test_the_embedded_model_rebuilds_the_same_mdp(mdp):
    rec = mdp.policy_record()
    back = TabularMDP.from_record(rec["mdp"], mdp.attributes, actions=mdp.action_names, name=mdp.name)
    for a, b in ((mdp.prob, back.prob), (mdp.reward, back.reward)):
        live = mdp.prob > 0
        assert sorted(a[live].tolist()) == sorted(b[back.prob > 0].tolist())
    # the same expected backups: value iteration on both agrees
    np.testing.assert_allclose(value_iteration(mdp, gamma=0.9).v, value_iteration(back, gamma=0.9).v, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(random_mdp(), st.integers(0, 5))
def test_a_goal_makes_its_states_absorbing_ends(mdp, i):
    i = i % mdp.n_states
    if mdp.start_states.tolist() == [i]:
        return
    g = mdp.with_goal({"i": i}, goal_reward=5.0)
    assert g.goal_mask.tolist() == [s == i for s in range(mdp.n_states)]
    assert (g.next_state[i, :, 0] == i).all() and g.done[i, :, 0].all()
    entering = (mdp.next_state == i) & (mdp.prob > 0)
    entering[i] = False                                       # the goal's own row becomes an absorbing end
    assert g.done[entering].all()
    np.testing.assert_allclose(g.reward[entering], mdp.reward[entering] + 5.0)
    assert value_iteration(g, gamma=0.9).v[i] == 0.0


def test_restricting_taxi_to_one_passenger_keeps_the_moves():
    taxi = TabularMDP.from_gymnasium(gym.make("Taxi-v4"), actions=[0, 1, 2, 3])
    at = taxi.attributes
    nav = taxi.restrict((at["passenger"] == 0) & (at["destination"] == 1), attributes=["taxi_row", "taxi_col"])
    assert nav.n_states == 25 and list(nav.attributes) == ["taxi_row", "taxi_col"]
    s = int(np.flatnonzero((nav.attributes["taxi_row"] == 0) & (nav.attributes["taxi_col"] == 1))[0])
    east = nav.action_names.index("EAST")
    assert nav.next_state[s, east, 0] == s                  # Taxi's wall right of (0, 1)


# ---------------------------------------------------------------------- the command line on a Gymnasium MDP
def test_cli_learns_abstracts_verifies_and_exports_taxi(tmp_path, capsys):
    from polhom_logic.cli import main
    goals = "taxi_row=0,taxi_col=0;taxi_row=4,taxi_col=0"
    assert main(["learn", "gym:Taxi-v4", "--actions", "SOUTH,NORTH,EAST,WEST", "--blocked", "--goal", goals,
                 "--out", str(tmp_path), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["optimal"] for r in rows] == [True, True] and rows[0]["states"] == 500
    files = sorted(str(p) for p in tmp_path.glob("Taxi-v4_*.json"))
    g = load_policy(files[0])
    assert g.graph["policy_id"] == "Taxi-v4_taxi_row0_taxi_col0" and g.graph["goal"] == {"taxi_row": 0, "taxi_col": 0}
    assert main(["grammar", "check", "taxi", "--policy", files[0]]) == 0
    assert "on the 500 states of" in capsys.readouterr().out
    assert main(["abstract", *files, "--grammar", "taxi", "--out", str(tmp_path / "skill.json")]) == 0
    assert main(["verify", str(tmp_path / "skill.json"), *files]) == 0
    assert "options act as the policies at 100.0%" in capsys.readouterr().out
    assert main(["rules", "export", str(tmp_path / "skill.json"), "--format", "text"]) == 0
    assert "goal: DIST = 0" in capsys.readouterr().out
    # a trajectory of any MDP's policy, its start named by attributes (issue 31: inspect looked states up by x, y, o)
    assert main(["inspect", str(tmp_path / "skill.json"), "--trajectory", files[0],
                 "--start", "taxi_row=3,taxi_col=3,passenger=0,destination=1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].startswith("taxi_row 3, taxi_col 3, passenger 0, destination 1") and "goal" in lines[-1]
    assert main(["inspect", str(tmp_path / "skill.json"), "--trajectory", files[0], "--start", "taxi_row=3"]) == 2
    assert "100 states have taxi_row 3; give more attributes to tell them apart (taxi_col, passenger, destination" \
        in capsys.readouterr().err
    # reuse on the task a policy file embeds, with an option for another landmark too
    assert main(["reuse", str(tmp_path / "skill.json"), files[1], "--goals", "taxi_row=0,taxi_col=0", "--runs", "2",
                 "--steps", "2000", "--out", str(tmp_path / "reuse"), "--no-progress", "--json"]) == 0
    row = json.loads(capsys.readouterr().out)["Taxi-v4_taxi_row4_taxi_col0"]
    assert [o["name"] for o in row["_options"]["general"]] == ["skill[0]", "skill[1]"]
    assert row["primitive"]["steps_to_90"]["runs"] == 2


def test_cli_frozenlake_with_blocked_gives_the_attributes_the_frozenlake_grammar_reads(tmp_path, capsys):
    from polhom_logic.cli import main
    from polhom_logic.domain.gymnasium import hole_attributes
    assert main(["learn", "gym:FrozenLake-v1", "--blocked", "--goal", "row=3,col=3;row=0,col=3", "--out", str(tmp_path),
                 "--json"]) == 0
    capsys.readouterr()
    files = sorted(str(p) for p in tmp_path.glob("FrozenLake-v1_*.json"))
    assert main(["grammar", "check", "frozenlake", "--policy", files[0]]) == 0
    assert "on the 16 states of" in capsys.readouterr().out
    g = load_policy(files[0])
    assert g.nodes[1]["hole_south"] == 1 and g.nodes[1]["hole_north"] == 0      # (0, 1) lies above a hole
    assert main(["abstract", *files, "--grammar", "frozenlake", "--epsilon", "0.2", "--out", str(tmp_path / "s.json")]) == 0
    with pytest.raises(ParameterError, match=r"^mdp: expected a FrozenLake MDP's row, col and tile attributes, tile "
                                             r"missing \(it has: row, col\)$"):
        hole_attributes(TabularMDP.from_gymnasium(gym.make("CliffWalking-v1")))


@pytest.mark.parametrize("argv,message", [
    (["learn", "gym:Taxi-v4", "--out", "o"], "--goal: expected a goal binding NAME=VALUE[,NAME=VALUE] for gym:Taxi-v4 "
                                             "(its attributes: taxi_row, taxi_col, passenger, destination), e.g. --goal taxi_row=0,taxi_col=0"),
    (["learn", "gym:Taxi-v4", "--goal", "taxi_row", "--out", "o"], "--goal: expected NAME=VALUE[,NAME=VALUE...] (e.g. row=0,col=4), got 'taxi_row'"),
    (["learn", "gym:Taxi-v4", "--goal", "row=0", "--out", "o"], "goal: names attribute 'row', which the states do not have (they have: taxi_row, taxi_col, passenger, destination)"),
    (["learn", "gym:Taxi-v9", "--goal", "taxi_row=0", "--out", "o"], "gym:Taxi-v9: not a registered Gymnasium environment id (did you mean Taxi-v4?)"),
    (["learn", "gym:Taxi-v4", "--actions", "UP", "--goal", "taxi_row=0", "--out", "o"], "actions: expected action numbers or names (SOUTH, NORTH, EAST, WEST, PICKUP, DROPOFF), got 'UP'"),
    (["learn", "gym:FrozenLake-v1", "--stochastic", "--goal", "tile=3", "--out", "o"], "--stochastic: a Gymnasium environment brings its own dynamics (e.g. FrozenLake-v1 slips)"),
    (["learn", "e1_two_rooms", "--blocked", "--out", "o"], "--blocked: only for a Gymnasium environment (gym:ENV-ID), not the map 'e1_two_rooms'"),
    (["reuse", "s.json", "e1_two_rooms", "--goals", "x=1", "--out", "o"], "cannot read"),
    (["grammar", "check", "taxi", "--attributes", "taxi_row"], "attribute 'C' reads raw attribute 'taxi_col', which --attributes does not supply (it has: taxi_row)"),
    (["grammar", "check", "taxi"], "which the observations do not supply (they have: blocked_back, blocked_back_left, "
                                   "blocked_back_right, blocked_front, blocked_front_left, blocked_front_right, blocked_left, "
                                   "blocked_right, door0_floor, door0_index, door0_present, door0_x, ...); a grammar of "
                                   "another domain is checked against a policy of it (--policy FILE) or its attribute names"),
    (["grammar", "check", "taxi", "--attributes", "a", "--world", "e1_two_rooms"], "--world, --attributes: give one of --world, --policy and --attributes"),
])
def test_cli_errors_on_a_gymnasium_mdp_are_one_line(argv, message, tmp_path, monkeypatch, capsys):
    from polhom_logic.cli import main
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err


@pytest.mark.parametrize("grammar,attributes", [
    ("chores", "holding,sub_hops,sub_dfloor,stair,sub_left"),
    ("taxi", "taxi_row,taxi_col,goal_taxi_row,goal_taxi_col,blocked_north,blocked_south,blocked_east,blocked_west"),
    ("frozenlake", "row,col,goal_row,goal_col,hole_north,hole_south,hole_east,hole_west,blocked_up,blocked_down,"
                   "blocked_right,blocked_left"),
])
def test_grammars_for_other_domains_check_clean_against_their_attributes(grammar, attributes, capsys):
    from polhom_logic.cli import main
    assert main(["grammar", "check", grammar, "--attributes", attributes]) == 0
    assert "is valid and reads only the given attributes" in capsys.readouterr().out


def test_every_shipped_grammar_checks_clean_with_the_command_its_docs_give(capsys):
    import re
    import shlex
    from pathlib import Path
    from polhom_logic.cli import main
    from polhom_logic.features import list_grammars
    doc = (Path(__file__).resolve().parents[1] / "docs" / "grammar.md").read_text()
    commands = [shlex.split(line.split("#")[0])[1:] for line in re.findall(r"^polhom grammar check .*$", doc, re.M)]
    assert sorted(c[2] for c in commands) == list_grammars()
    for argv in commands:
        assert main(argv) == 0, argv
    capsys.readouterr()
