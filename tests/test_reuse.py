"""Reuse (thesis Sections 3.2 and 6.1): options on hand-made states, the SMDP backup by hand, learning curves."""

import numpy as np
import pytest

from polhom_logic.abstraction import abstract_policies
from polhom_logic.domain import GridWorld, ReachDoor, parse_map
from polhom_logic.exceptions import ParameterError, PolhomError
from polhom_logic.learning import value_iteration
from polhom_logic.policy import policy_graph
from polhom_logic.reuse import (Curve, LevelStats, Option, curve_summary, general_options, macro_table, run_option, smdp_q_learning,
                                smdp_update, source_options)

CORRIDOR = "floor 0:\n#######\n#.....D\n#######\n"
E, S, W, N = 0, 1, 2, 3


def _corridor(stochastic=False):
    return GridWorld(parse_map(CORRIDOR, source="corridor.map"), ReachDoor(goal=0), stochastic=stochastic)


def _forward_option(w, cells):
    """Available facing east on ``cells``: FORWARD."""
    avail = np.zeros(w.n_states, dtype=bool)
    for x in cells:
        avail[w.state_id(x, 1, E)] = True
    action = np.where(avail, w.action_names.index("FORWARD"), -1)
    return Option("forward", avail, action, w.goal_mask.copy())


def test_option_runs_to_its_goal_and_stops_where_no_rule_holds():
    w = _corridor()
    opt = _forward_option(w, range(1, 6))
    s2, r, tau, done = run_option(w, opt, w.state_id(2, 1, E), 0.9)
    assert (tau, done) == (4, True) and w.goal_mask[s2]
    assert r == pytest.approx(-0.25 * (1 + 0.9 + 0.81) + 0.729 * 99.75)
    short = _forward_option(w, [1, 2])       # not available from (3,1) on: ends there
    s2, r, tau, done = run_option(w, short, w.state_id(1, 1, E), 0.9)
    assert (w.states[s2][1:3], tau, done) == ((3, 1), 2, False)
    with pytest.raises(PolhomError, match=r"^option 'forward' is not available in state \d+$"):
        run_option(w, short, w.state_id(4, 1, E), 0.9)


def test_option_ends_on_a_blocked_move_and_on_a_repeated_state():
    w = _corridor()
    west = np.zeros(w.n_states, dtype=bool)
    west[[w.state_id(x, 1, W) for x in range(1, 6)]] = True
    blocked = Option("west", west, np.where(west, w.action_names.index("FORWARD"), -1), w.goal_mask.copy())
    s2, _, tau, done = run_option(w, blocked, w.state_id(2, 1, W), 0.9)
    assert (w.states[s2][1:4], tau, done) == ((1, 1, W), 2, False)      # moved to (1,1), then bumped the wall
    spin = np.zeros(w.n_states, dtype=bool)
    spin[[w.state_id(3, 1, o) for o in range(4)]] = True
    turning = Option("spin", spin, np.where(spin, w.action_names.index("TURN-LEFT"), -1), w.goal_mask.copy())
    s2, _, tau, _ = run_option(w, turning, w.state_id(3, 1, E), 0.9)
    assert tau == 4 and s2 == w.state_id(3, 1, E)                       # back where it started: a repeat


def test_option_step_bound():
    w = _corridor()
    opt = _forward_option(w, range(1, 6))
    opt.bound = 2
    _, _, tau, done = run_option(w, opt, w.state_id(1, 1, E), 0.9)
    assert (tau, done) == (2, False)


def test_smdp_update_by_hand():
    # Q(s,o) = (1 - a) Q + a (r + g^tau max Q(s'))
    assert smdp_update(2.0, -0.75, 3, 50.0, 0.25, 0.9, False) == pytest.approx(0.75 * 2.0 + 0.25 * (-0.75 + 0.729 * 50.0))
    assert smdp_update(2.0, 99.0, 3, 50.0, 1.0, 0.9, True) == 99.0


def test_one_option_call_is_the_smdp_backup():
    w = _corridor()
    opt = _forward_option(w, range(1, 6))
    opt.weight = 1e12          # greedy ties go to the option
    table = macro_table(w, [opt], 0.99)
    A = w.n_actions
    s = w.state_id(2, 1, E)
    assert table[0][s, A] == w.state_id(6, 1, E) and table[4][s, A] == 4 and table[3][s, A]
    for seed in range(50):      # one action only (a budget of one step); find a run whose first action is the option
        res = smdp_q_learning(w, [opt], steps=1, seed=seed, epsilon=0.0, eval_every=1, table=table, intra_option=False)
        if res.option_calls:
            break
    s0 = int(np.flatnonzero(np.isfinite(res.q[:, A]) & (res.q[:, A] != 0))[0])
    R, tau, done = table[1][s0, A], int(table[4][s0, A]), bool(table[3][s0, A])
    expected = smdp_update(0.0, R, tau, 0.0 if done else max(0.0, 0.0), 1.0, 0.99, done)
    assert res.q[s0, A] == pytest.approx(expected) and res.steps == tau
    assert np.count_nonzero(res.q[np.isfinite(res.q)]) == 1        # nothing else was touched


def test_general_options_come_from_rules_and_keep_their_door():
    graphs = [policy_graph(w, value_iteration(w)[1]) for w in (GridWorld("e4_types_open", ReachDoor(goal=g)) for g in (0, 1))]
    gp = abstract_policies(graphs, max_states=25).general
    novel = GridWorld("e1_novel_three_rooms")
    opts = general_options(gp, novel, name="reach_door")
    assert [o.name for o in opts] == ["reach_door[0]", "reach_door[1]", "reach_door[2]"]
    for k, o in enumerate(opts):
        d = novel.grid.doors[k]
        arrived = np.flatnonzero(o.arrived)
        assert len(arrived) and all(novel.states[s][1:3] == (d.x, d.y) for s in arrived)
        assert not (o.available & o.arrived).any() and (o.action[o.available] >= 0).all() and (o.action[~o.available] == -1).all()
    # the options differ only by their binding: the same rule tables, different states
    assert not np.array_equal(opts[0].available, opts[1].available)
    naive = source_options(graphs, novel)
    assert len(naive) == 2 and all(o.available.any() for o in naive)


def test_learning_curves_are_seeded_and_count_primitive_steps():
    w = _corridor()
    opt = _forward_option(w, range(1, 6))
    a = smdp_q_learning(w, [opt], steps=3000, seed=3, eval_every=500)
    b = smdp_q_learning(w, [opt], steps=3000, seed=3, eval_every=500)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.curve.returns, b.curve.returns)
    assert a.curve.steps.tolist() == [500, 1000, 1500, 2000, 2500, 3000] and a.option_steps <= a.steps
    # the corridor is learned exactly (in 18 of the first 20 seeds within 3,000 steps: stale values of
    # untried turns can keep a start state a few steps off for longer)
    assert a.curve.returns[-1] == pytest.approx(a.curve.optimal, abs=1e-6)
    s = curve_summary([a.curve, b.curve])
    assert s.steps_to_90.reached == 2 and 0 < s.auc <= 1.0 + 1e-9
    assert s.to_dict()["steps_to_90"]["runs"] == 2 and s.to_row()["steps_to_90_reached"] == 2


def test_stochastic_learning_and_its_monte_carlo_evaluation():
    w = _corridor(stochastic=True)
    res = smdp_q_learning(w, [_forward_option(w, range(1, 6))], steps=3000, seed=0, eval_every=1000, eval_starts=10)
    assert len(res.curve.returns) == 3 and res.option_calls > 0


def test_curve_levels():
    c = Curve(np.array([1.0, 2.0, 3.0]), np.array([-25.0, 40.0, 95.0]), 100.0, -25.0)
    assert c.steps_to(0.9) == 3.0 and c.steps_to(0.99) is None
    neg = Curve(np.array([1.0, 2.0]), np.array([-20.0, -8.0]), -7.0, -25.0)       # a long task: optimum below 0
    assert neg.level(0.9) == pytest.approx(-25 + 0.9 * 18) and neg.steps_to(0.9) == 2.0


def test_learner_errors_name_the_parameter():
    w = _corridor()
    with pytest.raises(PolhomError, match=r"^epsilon: expected a probability in \[0, 1\], got 2$"):
        smdp_q_learning(w, [], steps=10, epsilon=2)
    with pytest.raises(PolhomError, match=r"^steps: expected a positive int, got 0$"):
        smdp_q_learning(w, [], steps=0)
    with pytest.raises(PolhomError, match=r"^macro_table: the world is stochastic"):
        macro_table(_corridor(stochastic=True), [], 0.99)


def test_smdp_result_reads_the_kernel_state_by_its_field_names():
    # issue 31: smdp_q_learning read the kernel's state vector as st[5], st[6], st[2] and built SMDPResult positionally
    import ast
    import inspect
    from polhom_logic.kernels import SMDP_STATE
    from polhom_logic.reuse import smdp
    src = inspect.getsource(smdp.smdp_q_learning)
    literal = [n for n in ast.walk(ast.parse(src)) if isinstance(n, ast.Subscript) and isinstance(n.value, ast.Name)
               and n.value.id == "st" and isinstance(n.slice, ast.Constant)]
    assert not literal and set(SMDP_STATE) >= {"t", "bi", "episodes", "calls", "opt_steps", "model_overflow"}


def test_the_monte_carlo_evaluation_agrees_with_exact_policy_evaluation():
    # issue 31: the stochastic curve's Monte-Carlo estimate was never compared with policy_evaluation
    from polhom_logic.learning import policy_evaluation
    w = GridWorld("e1_two_rooms", ReachDoor(goal=0), stochastic=True)
    res = smdp_q_learning(w, [], steps=100_000, seed=0, eval_every=100_000, eval_starts=600)
    greedy = np.zeros_like(res.q)
    greedy[np.arange(w.n_states), np.argmax(res.q, axis=1)] = 1.0
    v = policy_evaluation(w, greedy)
    starts = w.start_states.astype(np.int64)
    ev = np.random.default_rng([0, 7]).choice(starts, size=min(600, len(starts)), replace=False)   # the curve's starts
    exact, mc = float(v[ev].mean()), float(res.curve.returns[-1])
    # one episode per start, returns spread over about ±15: a standard error near 0.6
    assert abs(mc - exact) < 2.5, (mc, exact)


def test_steps_to_share_in_chores_is_curve_steps_to_not_its_own_copy():
    # issue 31: experiments/chores.py `_steps_to_share` re-implemented Curve.steps_to without its rule for a
    # non-positive optimum (there 50% "of" a negative optimum lay above it: never reached)
    from polhom_logic.reuse import level_stats
    neg = Curve(np.array([1.0, 2.0, 3.0]), np.array([-24.0, -15.0, -8.0]), -7.0, -25.0)
    assert neg.level(0.5) == -16.0
    got = level_stats([neg], 0.5)
    assert (got.mean, got.std, got.median, got.reached, got.runs) == (2.0, 0.0, 2.0, 1, 1)
    assert got == LevelStats(2.0, 0.0, 2.0, 1, 1, budget=3.0, censored_mean=2.0, km_median=2.0, ci=None)


def test_a_curve_floor_is_the_tasks_never_finishing_return_with_no_silent_default():
    # issue 31: three floors for one concept (0.0 in the env learner, step_reward/(1-γ) in SMDP, -25 as Curve's default)
    from polhom_logic.reuse import never_finishing_return
    with pytest.raises(TypeError):
        Curve(np.array([1.0]), np.array([0.0]), 1.0)                 # the floor is the task's: no default
    assert never_finishing_return(-0.25, 0.99) == pytest.approx(-25.0)
    with pytest.raises(ParameterError, match=r"^gamma: expected a discount in \(0, 1\) for a curve's floor, got 1$"):
        never_finishing_return(-0.25, 1)


def test_random_options_control_for_the_skills_availability_weight_and_length():
    """The control of temporally extended exploration: where and how heavily each skill is offered, for as many
    steps as it runs on average, but repeating one random action (no skill knowledge)."""
    from polhom_logic.datasets import load_reach_door_skill
    from polhom_logic.reuse import option_lengths, random_options
    w = GridWorld("e1_four_rooms", ReachDoor(goal=0))
    skills = general_options(load_reach_door_skill(), w, weight=2.0)
    lengths = option_lengths(w, skills)
    rand = random_options(skills, w, seed=3)
    assert [o.name for o in rand] == [f"random[{o.name}]" for o in skills]
    live = ~w.goal_mask
    for o, r, n in zip(skills, rand, lengths):
        assert np.array_equal(r.available, o.available) and r.weight == o.weight == 2.0
        assert r.bound == int(np.ceil(n)) and not r.arrived.any()
        # it starts where the skill does and goes on anywhere the episode does, repeating one action
        assert np.array_equal(r.may_run, live) and np.array_equal(o.may_run, o.available)
        acts = np.unique(r.action[live])
        assert len(acts) == 1 and np.all(r.action[~live] == -1)
    # the actions are a permutation of the primitives over the options: none is favoured
    firsts = [int(r.action[r.available][0]) for r in rand]
    assert len(set(firsts[:w.n_actions])) == min(len(rand), w.n_actions)
    # they run no longer than their bound; the ones that walk (FORWARD) run longer than one step
    runs = option_lengths(w, rand)
    forward = [k for k, r in enumerate(rand) if w.action_names[r.action[r.available][0]] == "FORWARD"]
    assert np.all(runs <= [r.bound for r in rand]) and forward and np.all(runs[forward] > 1)
    # seeded: the same seed, the same options; another seed, other actions somewhere
    again = random_options(skills, w, seed=3)
    assert all(np.array_equal(a.action, b.action) for a, b in zip(rand, again))
    assert any(not np.array_equal(a.action, b.action) for a, b in zip(rand, random_options(skills, w, seed=4)))


def test_option_lengths_golden_on_a_corridor():
    """FORWARD facing east, available on x = 1..4 of the corridor: from x it runs until it leaves them at x = 5,
    5 - x steps (4, 3, 2, 1: mean 2.5, exact in a deterministic world); an option available nowhere: 0."""
    from polhom_logic.reuse import option_lengths
    w = _corridor()
    opt = _forward_option(w, range(1, 5))
    opt.arrived = w.goal_mask.copy()
    assert option_lengths(w, [opt, Option("none", np.zeros(w.n_states, bool), np.full(w.n_states, -1),
                                          w.goal_mask.copy())]).tolist() == [2.5, 0.0]


def test_curves_file_keeps_each_runs_optimum(tmp_path):
    """A stochastic world's runs each have their own optimum (their own sample of evaluation starts): the curves
    file keeps it, so the levels read back are the ones the run summarised (it used to keep the first run's)."""
    from polhom_logic.reuse import load_curves, save_curves
    from polhom_logic.reuse.curves import curve_summary
    steps = np.array([0.0, 1000.0, 2000.0])
    runs = [Curve(steps, np.array([-25.0, 80.0, 95.0]), 100.0, -25.0),
            Curve(steps, np.array([-25.0, 80.0, 95.0]), 84.0, -25.0)]
    save_curves(tmp_path / "c.npz", {"general": runs})
    back = load_curves(tmp_path / "c.npz")["general"]
    assert [c.optimal for c in back] == [100.0, 84.0]
    assert [c.steps_to(0.9) for c in back] == [2000.0, 1000.0] == [c.steps_to(0.9) for c in runs]
    assert curve_summary(back).to_dict() == curve_summary(runs).to_dict()


def test_options_started_at_the_top_node_go_on_by_the_whole_lattice():
    """start="top": the same actions and goals, started only where the top node decides, going on wherever any node does."""
    from polhom_logic.datasets import load_reach_door_lattice
    gp = load_reach_door_lattice()
    novel = GridWorld("e1_novel_three_rooms")
    anywhere = general_options(gp, novel, name="d")
    top = general_options(gp, novel, name="d", start="top")
    alone = general_options(gp.node("top"), novel, name="d")
    for a, t, o in zip(anywhere, top, alone):
        assert np.array_equal(t.action, a.action) and np.array_equal(t.arrived, a.arrived)
        assert np.array_equal(t.may_run, a.available)                   # goes on by every node
        assert np.array_equal(t.available, a.available & o.available)  # starts where the top's own rules decide
        assert t.available.sum() < a.available.sum()
        s = int(np.flatnonzero(t.available & ~t.arrived)[0])
        assert run_option(novel, t, s, 0.99)[:3] == run_option(novel, a, s, 0.99)[:3]
    # without a lattice the top is all there is
    single = general_options(gp.node("top"), novel, name="d", start="top")
    assert all(np.array_equal(x.available, y.available) and x.continues is None for x, y in zip(single, alone))
    with pytest.raises(ParameterError, match=r"^start: expected 'any' or 'top', got 'first'$"):
        general_options(gp, novel, start="first")
