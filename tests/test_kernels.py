"""Compiled kernels = their readable twins, exactly (same seed, same Q, curves and option durations)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polhom_logic.domain import CleanRooms, GridWorld, ReachDoor, load_map, parse_map
from polhom_logic.exceptions import ParameterError, PolhomError
from polhom_logic.kernels import MODEL_ENDS, model_backup, model_sweep, rollout_return
from polhom_logic.learning import q_learning, value_iteration
from polhom_logic.reuse import Option, macro_table, run_option, smdp_q_learning
from polhom_logic.reuse.macro import _option_arrays, _powers
from polhom_logic.reuse.reference import rollout_reference, sweep_reference

ROOMS = "floor 0:\n#########\n#...#...#\n#...D...#\n#...#...#\n#########\n"


def _rooms(stochastic):
    return GridWorld(parse_map(ROOMS, source="rooms.map"), ReachDoor(goal=0), stochastic=stochastic)


def _options(w, seed=0):
    """Two options of random actions on random states (their own goal: the door's cells)."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(2):
        avail = (rng.random(w.n_states) < 0.6) & ~w.goal_mask
        action = np.where(avail, rng.integers(w.n_actions, size=w.n_states), -1)
        out.append(Option(f"o{k}", avail, action, w.goal_mask.copy(), weight=1.0 + k, bound=7))
    return out


@pytest.mark.parametrize("stochastic", [False, True])
@pytest.mark.parametrize("alpha", [None, 0.3])
def test_q_learning_kernel_equals_reference(stochastic, alpha):
    w = _rooms(stochastic)
    a = q_learning(w, steps=6000, seed=5, alpha=alpha, max_episode_steps=40)
    b = q_learning(w, steps=6000, seed=5, alpha=alpha, max_episode_steps=40, engine="reference")
    assert np.array_equal(a.q, b.q) and (a.episodes, a.temperature) == (b.episodes, b.temperature)
    assert a.episodes > 100          # the restarts were exercised


def test_q_learning_kernel_equals_reference_with_four_actions():
    w = GridWorld(load_map("e3_clean_rooms"), CleanRooms(colours=("blue",)), stochastic=True)
    assert w.n_actions == 4
    a = q_learning(w, steps=3000, seed=1, max_episode_steps=200)
    b = q_learning(w, steps=3000, seed=1, max_episode_steps=200, engine="reference")
    assert np.array_equal(a.q, b.q)


@pytest.mark.parametrize("stochastic", [False, True])
@pytest.mark.parametrize("intra", [False, True, "all"])
def test_smdp_kernel_equals_reference(stochastic, intra):
    w = _rooms(stochastic)
    opts = _options(w)
    kw = dict(steps=4000, seed=2, eval_every=500, eval_starts=10, eval_cap=60, max_episode_steps=50, intra_option=intra)
    a = smdp_q_learning(w, opts, **kw)
    b = smdp_q_learning(w, opts, engine="reference", **kw)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.curve.returns, b.curve.returns)
    assert (a.steps, a.episodes, a.option_calls, a.option_steps) == (b.steps, b.episodes, b.option_calls, b.option_steps)
    assert a.option_calls > 50 and a.episodes > 20


@pytest.mark.parametrize("stochastic", [False, True])
def test_smdp_kernel_equals_reference_with_options_that_go_on_beyond_their_starts(stochastic):
    """Options started on part of where they run (general_options(start="top"), random_options): the same learner."""
    from dataclasses import replace
    w = _rooms(stochastic)
    rng = np.random.default_rng(3)
    opts = [replace(o, available=o.available & (rng.random(w.n_states) < 0.3), continues=o.available) for o in _options(w)]
    kw = dict(steps=4000, seed=2, eval_every=500, eval_starts=10, eval_cap=60, max_episode_steps=50)
    a = smdp_q_learning(w, opts, **kw)
    b = smdp_q_learning(w, opts, engine="reference", **kw)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.curve.returns, b.curve.returns)
    assert (a.steps, a.option_calls, a.option_steps) == (b.steps, b.option_calls, b.option_steps)
    started = smdp_q_learning(w, [replace(o, continues=None) for o in opts], **kw)
    assert a.option_steps / a.option_calls > started.option_steps / started.option_calls   # they run further


@pytest.mark.parametrize("stochastic", [False, True])
@pytest.mark.parametrize("intra", [False, True, "all"])
def test_smdp_boltzmann_kernel_equals_reference(stochastic, intra):
    """The thesis regime's learner: Boltzmann exploration, a decaying temperature, the 1/(1+n) rate."""
    w = _rooms(stochastic)
    opts = _options(w)
    kw = dict(steps=5000, seed=4, eval_every=500, eval_starts=10, eval_cap=60, max_episode_steps=50, intra_option=intra,
              exploration="boltzmann", temperature=2.0, decay=1e-3, omega=1.0)
    a = smdp_q_learning(w, opts, **kw)
    b = smdp_q_learning(w, opts, engine="reference", **kw)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.curve.returns, b.curve.returns)
    assert (a.steps, a.episodes, a.option_calls, a.decisions, a.nongreedy, a.temperature) == \
        (b.steps, b.episodes, b.option_calls, b.decisions, b.nongreedy, b.temperature)
    assert a.option_calls > 50 and 0 < a.nongreedy < a.decisions
    # a different learner from the ε-greedy one on the same seed
    assert not np.array_equal(a.q, smdp_q_learning(w, opts, **{**kw, "exploration": "epsilon"}).q)


def test_boltzmann_temperature_decays_then_holds():
    """ρ_t = ρ_0 exp(−λ t) per block of 1,000 steps until ≤ 10% of a block's choices are below the best value."""
    w = _rooms(False)
    kw = dict(steps=40_000, seed=1, eval_every=40_000, max_episode_steps=50, exploration="boltzmann")
    hot = smdp_q_learning(w, [], temperature=50.0, decay=0.0, **kw)
    assert hot.temperature == 50.0 and hot.nongreedy / hot.decisions > 0.4      # no decay: it never cools
    r = smdp_q_learning(w, [], temperature=50.0, decay=2e-4, **kw)
    blocks = round(np.log(50.0 / r.temperature) / 0.2)                          # whole blocks of decay
    assert r.temperature == pytest.approx(50.0 * np.exp(-0.2 * blocks), rel=1e-12)
    assert 5 < blocks < 39, blocks            # held before the run's 40 blocks ended
    assert r.nongreedy / r.decisions < hot.nongreedy / hot.decisions


@given(st.integers(0, 2**32 - 1), st.floats(0.05, 5.0))
@settings(max_examples=20, deadline=None, derandomize=True)
def test_boltzmann_choice_frequencies_are_the_soft_max(seed, rho):
    """One state, four actions of random values, exploration weights 1 and 2: the compiled learner's choices
    follow p(b) ∝ w(b) exp(Q(b) / ρ) (chi-square on 3,000 one-decision calls with Q reset each time, p > 1e-4).

    The examples are fixed (``derandomize``): a test of a distribution at p > 1e-4 fails by chance once in some
    10,000 draws, and drawn anew each run it did (seed 9643651, ρ = 2: p = 5.8e-5 on 3,000 calls, 0.40 on 30,000).
    """
    from scipy.stats import chisquare
    from polhom_logic.kernels import SMDP_STATE, smdp_run
    rng = np.random.default_rng(seed)
    A, n = 4, 3000
    q0 = np.vstack([rng.normal(size=A), np.full(A, -np.inf)])
    weights = np.array([1.0, 2.0, 1.0, 2.0])
    i64, f, b = (lambda *s: np.zeros(s, dtype=np.int64)), (lambda *s: np.zeros(s)), (lambda *s: np.zeros(s, dtype=bool))
    model_args = (False, i64(1, 1, 1), np.full((1, 1, 1), -1, dtype=np.int64), f(1, 1, 1), f(1, 1), i64(1, 1))
    chosen = np.zeros(A, dtype=np.int64)
    buf = rng.random(2 * n + 1)
    state = i64(len(SMDP_STATE))
    for _ in range(n):            # one decision per call, every one from the same values
        Q, visits = q0.copy(), i64(2, A)
        smdp_run(Q, visits, np.array([0, A, A]), np.arange(A), np.cumsum(weights) / weights.sum(), weights, False,
                 np.array([0]), i64(2, A, 3), np.ones((2, A, 3)), f(2, A, 3), b(2, A, 3), False,
                 i64(1, 1), f(1, 1), b(1, 1), i64(1, 1), i64(1), i64(0), i64(0), f(0), i64(0), b(0),
                 i64(0, 2), b(0, 2), b(0, 2), i64(0), 0.9, np.ones(2), 0.0, rho, 0.0, 1.0, True, False,
                 10**9, 10**9, int(state[5]) + 1, buf, 2, state, i64(2, 2), *model_args)
        chosen += visits[0]       # the visit-count rate counts the one action chosen
    p = weights * np.exp((q0[0] - q0[0].max()) / rho)
    assert chosen.sum() == n == state[SMDP_STATE.index("decisions")]
    assert chisquare(chosen, n * p / p.sum()).pvalue > 1e-4
    assert state[SMDP_STATE.index("nongreedy")] == n - chosen[np.argmax(q0[0])]


CORRIDOR = "floor 0:\n########\n#......#\n#####D##\n#.....##\n########\n"


@pytest.mark.parametrize("stochastic", [False, True])
def test_consistent_options_learn_without_running(stochastic):
    """An option the learner does not run (its start value below every return, its exploration weight 1e-12) still
    learns its value from the primitive steps that take its action: with intra_option='all' it ends at the optimal
    value (exactly in a deterministic world), and without it stays at its start value, never run."""
    w = GridWorld(parse_map(CORRIDOR, source="corridor.map"), ReachDoor(goal=0), stochastic=stochastic)
    v = value_iteration(w, gamma=0.9)
    best = v.q.argmax(axis=1)
    live = ~w.goal_mask
    greedy = Option("greedy", live.copy(), np.where(live, best, -1), w.goal_mask.copy(), weight=1e-12)
    below = w.step_reward / (1 - 0.9) - 1.0          # under the return of never finishing: no value falls that low
    kw = dict(steps=60_000, seed=3, gamma=0.9, eval_every=60_000, eval_starts=5, episode_starts="any", option_q_init=below)
    off = smdp_q_learning(w, [greedy], intra_option=True, **kw)
    on = smdp_q_learning(w, [greedy], intra_option="all", **kw)
    A, rows = w.n_actions, np.flatnonzero(live)
    assert off.option_calls == 0 and (off.q[rows, A] == below).all()
    if stochastic:      # sampled at the rate (1 + n)^-0.55: near the optimum, and near the same primitive's estimate
        err, prim = np.abs(on.q[rows, A] - v.v[rows]), np.abs(on.q[rows, best[rows]] - v.v[rows])
        assert err.mean() < 0.02 * v.v[rows].max() and err.mean() < 2 * prim.mean(), (err.mean(), prim.mean())
    else:
        assert np.allclose(on.q[rows, A], v.v[rows], rtol=0, atol=1e-9)


def test_consistent_option_updates_are_refused_with_model_backups():
    w = _rooms(True)
    with pytest.raises(ParameterError, match=r"^intra_option: 'all' updates options by sampled one-step backups"):
        smdp_q_learning(w, _options(w), steps=10, backup="model", intra_option="all")
    with pytest.raises(ParameterError, match=r"^intra_option: expected True, False or 'all', got 2"):
        smdp_q_learning(w, _options(w), steps=10, intra_option=2)


@pytest.mark.parametrize("intra", [False, True])
def test_smdp_model_backup_kernel_equals_reference(intra):
    w = _rooms(True)
    opts = _options(w)
    kw = dict(steps=4000, seed=3, eval_every=500, eval_starts=10, eval_cap=60, max_episode_steps=50, intra_option=intra,
              backup="model")
    a = smdp_q_learning(w, opts, **kw)
    b = smdp_q_learning(w, opts, engine="reference", **kw)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.curve.returns, b.curve.returns)
    assert (a.steps, a.episodes, a.option_calls, a.model_overflow) == (b.steps, b.episodes, b.option_calls, b.model_overflow)
    assert a.option_calls > 50
    # and it is a different learner from the sampled one
    assert not np.array_equal(a.q, smdp_q_learning(w, opts, **{**kw, "backup": "sample"}).q)


def test_model_backup_is_the_sampled_backup_in_a_deterministic_world():
    w = _rooms(False)
    kw = dict(steps=3000, seed=1, eval_every=1000, max_episode_steps=50)
    assert np.array_equal(smdp_q_learning(w, _options(w), backup="model", **kw).q,
                          smdp_q_learning(w, _options(w), **kw).q)


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=40, deadline=None)
def test_model_backup_is_the_frequency_weighted_backup(seed):
    """The kernel's expected backup against the formula written with numpy, on random outcome counts."""
    rng = np.random.default_rng(seed)
    S, A = 5, 2
    Q = rng.normal(size=(S, A))
    nxt = rng.integers(S, size=(S, A, 3))
    rew = rng.normal(size=(S, A, 3))
    dne = rng.random((S, A, 3)) < 0.3
    counts = rng.integers(0, 4, size=(S, A, 3))
    counts[0, 0, 0] += 1
    s, a = 0, 0
    n = int(counts[s, a].sum())
    values = np.where(dne[s, a], rew[s, a], rew[s, a] + 0.9 * Q[nxt[s, a]].max(axis=1))
    assert model_backup(Q, counts, n, s, a, nxt, rew, dne, 0.9) == pytest.approx(float(counts[s, a] @ values) / n, rel=1e-12)


def test_model_backup_learns_the_optimal_values():
    """Differential test against value iteration: in a stochastic world the model learner's values are Q* up to
    the sampling error of the outcome frequencies (episodes start everywhere, so every action is tried often)."""
    w = _rooms(True)
    r = smdp_q_learning(w, [], steps=150_000, seed=6, eval_every=150_000, max_episode_steps=60, backup="model",
                        episode_starts="any")
    q_star = value_iteration(w).q
    tried = np.isfinite(r.q)
    tried[w.goal_mask] = False
    err = np.abs(r.q - q_star)[tried]
    assert tried.sum() > 100 and err.max() < 1.0, err.max()
    # the sampled learner, same budget, is further off (its rate averages the outcomes away slowly)
    s = smdp_q_learning(w, [], steps=150_000, seed=6, eval_every=150_000, max_episode_steps=60, episode_starts="any")
    assert np.abs(s.q - q_star)[tried].max() > err.max()


@pytest.mark.parametrize("intra", [False, True])
def test_smdp_planning_kernel_equals_reference(intra):
    w = _rooms(True)
    kw = dict(steps=4000, seed=3, eval_every=500, eval_starts=10, eval_cap=60, max_episode_steps=50, intra_option=intra,
              backup="model", plan_every=97)
    a = smdp_q_learning(w, _options(w), **kw)
    b = smdp_q_learning(w, _options(w), engine="reference", **kw)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.curve.returns, b.curve.returns)
    assert not np.array_equal(a.q, smdp_q_learning(w, _options(w), **{**kw, "plan_every": None}).q)


@given(st.integers(0, 2**32 - 1), st.booleans())
@settings(max_examples=30, deadline=None)
def test_model_sweep_equals_its_twin_and_the_model_backups(seed, backwards):
    """On random models: the compiled sweep = the readable one, bit for bit; a sweep changes only tried actions, and
    a state's values come from the values of the states swept before it (Gauss-Seidel)."""
    rng = np.random.default_rng(seed)
    S, A, K = 6, 2, 2
    Q = rng.normal(size=(S, A + K))
    counts = rng.integers(0, 3, size=(S, A, 3)) * (rng.random((S, A, 1)) < 0.7)
    visits = np.zeros((S, A + K), dtype=np.int64)
    visits[:, :A] = counts.sum(axis=2)
    nxt = rng.integers(S, size=(S, A, 3))
    rew = rng.normal(size=(S, A, 3))
    dne = rng.random((S, A, 3)) < 0.2
    ends = np.full((S, K, MODEL_ENDS), -1)
    wts = np.zeros(ends.shape)
    n_opt = rng.integers(0, 3, size=(S, K))
    for s, k in zip(*np.nonzero(n_opt)):
        m = rng.integers(1, 4)
        ends[s, k, :m] = rng.choice(S, m, replace=False)
        wts[s, k, :m] = rng.random(m)
    rsum = rng.normal(size=(S, K))
    q1, q2 = Q.copy(), Q.copy()
    d1 = model_sweep(q1, visits, counts, nxt, rew, dne, 0.9, ends, wts, rsum, n_opt, np.zeros(S), backwards)
    d2 = sweep_reference(q2, visits, counts, nxt, rew, dne, 0.9, ends, wts, rsum, n_opt, np.zeros(S), backwards)
    assert np.array_equal(q1, q2) and d1 == d2
    tried = np.concatenate([visits[:, :A] > 0, n_opt > 0], axis=1)
    assert np.array_equal(q1[~tried], Q[~tried])
    assert d1 == pytest.approx(np.abs(q1 - Q).max())
    first = S - 1 if backwards else 0              # the first state swept sees the values as they were
    for b in np.flatnonzero(visits[first, :A]):
        assert q1[first, b] == pytest.approx(model_backup(Q, counts, visits[first, b], first, b, nxt, rew, dne, 0.9))


def test_planning_sweeps_carry_the_values_sooner():
    """Differential test against value iteration: with the same primitive steps, the learner that sweeps its model
    every 50 steps is far nearer Q* than the one that backs up only where it acts (5 seeds: mean error 4.1 against
    20.7)."""
    w = _rooms(True)
    q_star = value_iteration(w).q
    errs = {None: [], 50: []}
    for seed in range(5):
        for pe in errs:
            r = smdp_q_learning(w, [], steps=5000, seed=seed, eval_every=5000, max_episode_steps=60, backup="model",
                                episode_starts="any", plan_every=pe)
            tried = np.isfinite(r.q)
            tried[w.goal_mask] = False
            errs[pe].append(np.abs(r.q - q_star)[tried].mean())
    assert np.mean(errs[50]) < 8 < 15 < np.mean(errs[None]), errs


def test_planning_needs_model_backups_in_a_stochastic_world():
    with pytest.raises(PolhomError, match=r"^plan_every: planning sweeps need backup='model' in a stochastic world, "
                                          r"got backup='sample' in a stochastic world$"):
        smdp_q_learning(_rooms(True), [], steps=10, plan_every=5)
    with pytest.raises(PolhomError, match=r"^plan_every: planning sweeps need backup='model' in a stochastic world, "
                                          r"got backup='model' in a deterministic world$"):
        smdp_q_learning(_rooms(False), [], steps=10, plan_every=5, backup="model")
    for bad in (0, -3, 2.5, True):
        with pytest.raises(PolhomError, match=rf"^plan_every: expected a positive int or None, got {bad!r}$"):
            smdp_q_learning(_rooms(True), [], steps=10, plan_every=bad, backup="model")


def test_macro_table_durations_equal_run_option():
    w = _rooms(False)
    opts = _options(w, seed=3)
    table = macro_table(w, opts, 0.9)
    A = w.n_actions
    for k, o in enumerate(opts):
        for s in np.flatnonzero(o.available):
            path = []
            s2, r, tau, d = run_option(w, o, int(s), 0.9, path=path)
            assert (table.next[s, A + k], table.steps[s, A + k], table.done[s, A + k]) == (s2, tau, d)
            assert table.reward[s, A + k] == r and table.discount[s, A + k] == 0.9 ** tau
            assert table.option_path(k, int(s)) == path
        assert (table.next[~o.available, A + k] == -1).all()


def test_a_macro_table_s_memory_follows_its_paths_not_its_step_caps():
    """Options whose step cap is a billion (own options cap at ten times the states) but whose runs are short: the
    table's path buffers grow with the runs (sized by every cap at once they could not be allocated)."""
    from dataclasses import replace
    w = _rooms(False)
    opts = _options(w, seed=3)
    free = [replace(o, bound=w.n_states + 1) for o in opts]     # a deterministic option's run ends where a state repeats
    big = [replace(o, bound=10**9) for o in opts]
    small, large = macro_table(w, free, 0.9), macro_table(w, big, 0.9)
    assert (small.next == large.next).all() and (small.steps == large.steps).all()
    assert (small.path_ptr == large.path_ptr).all() and all((a == b).all() for a, b in zip(small.path, large.path))


def test_rollout_kernel_equals_reference():
    w = _rooms(True)
    opts = _options(w, seed=4)
    act, avail, arrived, bound = _option_arrays(w, opts)
    rng = np.random.default_rng(0)
    choice = np.where(avail[0], w.n_actions, rng.integers(w.n_actions, size=w.n_states))
    starts = w.start_states[:20].astype(np.int64)
    gpow = _powers(0.99, int(bound.max()))
    buf = rng.random(len(starts) * (80 + int(bound.max())))
    args = (choice, starts, w.next_state, w.cum_prob, w.reward, w.done, act, avail, arrived, bound, 0.99, gpow, 80, buf)
    assert rollout_return(*args) == rollout_reference(*args)


def test_unknown_engine_is_refused():
    w = _rooms(False)
    # issue 31: the two learners worded this error differently; one check_engine serves all three
    with pytest.raises(PolhomError, match=r"^engine: expected 'compiled' or 'reference', got 'fast'$"):
        q_learning(w, steps=10, engine="fast")
    with pytest.raises(PolhomError, match=r"^engine: expected 'compiled' or 'reference', got 'fast'$"):
        smdp_q_learning(w, [], steps=10, engine="fast")
    with pytest.raises(PolhomError, match=r"^backup: expected 'sample' or 'model', got 'planned'$"):
        smdp_q_learning(w, [], steps=10, backup="planned")


def test_the_utility_kernels_equal_their_numpy_twin():
    """The search's utility scorer: compiled and reference engines give the same gains, commits and search."""
    from polhom_logic.abstraction import abstract_policies
    from polhom_logic.datasets import load_reach_door_policies
    from polhom_logic.utility import sample_tasks
    from polhom_logic.utility.scoring import UtilityGain

    graphs = load_reach_door_policies()
    tasks = sample_tasks(graphs, 200, seed=3)
    a, b = UtilityGain(tasks), UtilityGain(tasks, engine="reference")
    rng = np.random.default_rng(0)
    for step in range(40):
        cand = {i: rng.choice(t.base.n_states, size=int(rng.integers(1, 60)), replace=False) for i, t in enumerate(tasks)}
        assert a.gain(cand) == b.gain(cand)
        if step % 3 == 0:
            a.commit(cand, "FORWARD")
            b.commit(cand, "FORWARD")
            assert a.total == b.total and all(np.array_equal(x, y) for x, y in zip(a.runs, b.runs))
    runs = [abstract_policies(graphs, scorer=UtilityGain(sample_tasks(graphs, seed=0), engine=e), max_states=25).steps
            for e in ("compiled", "reference")]
    assert runs[0] == runs[1]
    with pytest.raises(ParameterError, match=r"^engine: expected 'compiled' or 'reference', got 'gpu'$"):
        UtilityGain(tasks, engine="gpu")


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([0.0, 1.0, 2.0]))
def test_the_compiled_greedy_return_is_its_numpy_twin_to_the_bit(seed, ties):
    """Issue 35: the learning curve's evaluation in a deterministic world, compiled; the same returns."""
    from polhom_logic.datasets import load_reach_door_skill
    from polhom_logic.kernels import greedy_chain_returns
    from polhom_logic.reuse import general_options
    from polhom_logic.reuse.macro import _exact_return
    w = _novel_three_rooms()
    opts = general_options(load_reach_door_skill(), w, weight=2.0)
    table = macro_table(w, opts, 0.99)
    rng = np.random.default_rng(seed)
    q = np.round(rng.normal(size=(w.n_states, w.n_actions + len(opts))), 0) * ties      # ties: first maximum wins
    arrays = [np.ascontiguousarray(x) for x in table[:4]]
    assert float(greedy_chain_returns(q, *arrays, w.start_states, 12).mean()) == _exact_return(q, table, w.start_states)


_WORLDS = {}


def _novel_three_rooms():
    if "w" not in _WORLDS:
        g = load_map("e1_novel_three_rooms")
        _WORLDS["w"] = GridWorld(g, ReachDoor(goal=g.goal_door))
    return _WORLDS["w"]


@settings(max_examples=40, deadline=None)
@given(st.lists(st.lists(st.floats(0.01, 5.0), min_size=0, max_size=6), min_size=1, max_size=8))
def test_cumulative_weights_are_numpy_s_per_state(segments):
    from polhom_logic.kernels import cumulative_weights
    w = np.array([x for seg in segments for x in seg], dtype=float)
    ptr = np.concatenate([[0], np.cumsum([len(seg) for seg in segments])]).astype(np.int64)
    got = cumulative_weights(w, ptr)
    for s, seg in enumerate(segments):
        if seg:
            c = np.cumsum(np.array(seg))
            assert got[ptr[s]:ptr[s + 1]].tolist() == (c / c[-1]).tolist()


def test_options_from_the_floor_are_tried_only_by_exploration():
    """option_q_init: the options' own initial value. At the floor with ε = 0 no option is ever called (the greedy
    choice takes an untried primitive first); from 0 they are; the primitives' values start where they did."""
    w = _rooms(False)
    kw = dict(steps=3000, seed=2, eval_every=1000, max_episode_steps=50)
    floor = w.step_reward / (1 - 0.99)
    greedy = smdp_q_learning(w, _options(w), epsilon=0.0, option_q_init=floor, **kw)
    assert greedy.option_calls == 0
    assert smdp_q_learning(w, _options(w), epsilon=0.0, **kw).option_calls > 0
    explore = smdp_q_learning(w, _options(w), option_q_init=floor, **kw)
    assert explore.option_calls > 0
    with pytest.raises(ParameterError, match=r"^option_q_init: expected a finite number or None, got 'low'$"):
        smdp_q_learning(w, _options(w), option_q_init="low", **kw)


@given(st.lists(st.integers(-2**40, 2**40), max_size=60))
@settings(max_examples=60, deadline=None)
def test_the_kernels_int_sort_is_numpys(values):
    """The heapsort the rule and utility kernels use instead of numba's quicksort gives numpy's order."""
    from polhom_logic.kernels._common import _sorted_ints
    assert _sorted_ints(np.array(values, dtype=np.int64)).tolist() == sorted(values)


@pytest.mark.parametrize("kw, message", [
    (dict(exploration="softmax"), "exploration: expected 'epsilon' or 'boltzmann', got 'softmax'"),
    (dict(exploration="boltzmann", temperature=0.0), "temperature, decay, nongreedy_target: expected temperature > 0, "
                                                     "decay >= 0 and a share in [0, 1), got 0.0, 2e-05, 0.1"),
    (dict(exploration="boltzmann", nongreedy_target=1.0), "temperature, decay, nongreedy_target: expected temperature > 0, "
                                                          "decay >= 0 and a share in [0, 1), got 1.0, 2e-05, 1.0"),
])
def test_bad_exploration_settings_are_one_line(kw, message):
    w = _rooms(False)
    with pytest.raises(ParameterError) as err:
        smdp_q_learning(w, [], steps=100, **kw)
    assert str(err.value) == message
