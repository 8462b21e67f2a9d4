"""SMDP Q-learning over primitive actions and options, with learning curves (thesis Sections 3.2 and 6.1).

``Q(s,o) ← (1−α) Q(s,o) + α [r + γ^τ max_o' Q(s',o')]`` with ``r`` the discounted reward
over the ``τ`` primitive steps of option ``o`` (``τ = 1`` for a primitive action). The
maximum runs over the actions available in ``s'``: every primitive action and each
option whose table says it is available there.

Exploration is ε-greedy; the random choice, and the choice among greedy ties, is drawn in
proportion to the actions' exploration weights (primitive actions 1, options their
:class:`~polhom_logic.reuse.Option` weight, from action-set control). Episodes start in a
uniformly drawn start state of the world and end at the goal or after
``max_episode_steps`` primitive steps.

The learning curve counts **primitive steps**. Every ``eval_every`` steps the greedy
policy is evaluated from the world's start states: exactly in deterministic worlds (each
state's greedy choice, primitive or option, is one known transition, so the returns are
sums along chains, computed by pointer doubling), by Monte Carlo rollouts from a fixed sample of starts in
stochastic ones. The hot loops (learning, option execution, rollouts) are the compiled
kernels of :mod:`polhom_logic.kernels`; :func:`smdp_reference` is the learner's readable twin.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..domain.mdp import MDP, check_mdp, terminal_states
from ..learning import check_engine
from ..exceptions import ParameterError
from ..kernels import MODEL_ENDS, SMDP_STATE, cumulative_weights, greedy_chain_returns, model_sweep, rollout_return, smdp_buffer_need, smdp_run
from .curves import Curve, never_finishing_return
from .macro import _exact_return, _option_arrays, _powers, macro_table
from .reference import NEG, smdp_reference, sweep_reference

__all__ = ["SMDPResult", "smdp_q_learning", "smdp_update"]


@dataclass
class SMDPResult:
    """What :func:`smdp_q_learning` learned.

    Parameters
    ----------
    q : ndarray, shape (n_states, n_actions + n_options)
        The Q-table (``-inf`` where an action is not available).
    curve : Curve
    steps, episodes : int
        Primitive steps taken and episodes begun.
    option_calls, option_steps : int
        How often options ran, and their primitive steps in all.
    seconds : float
    names : list of str
        The columns of ``q``: primitive actions, then options.
    model_overflow : int
        ``backup="model"``: option executions whose end state found all of the start
        state's :data:`~polhom_logic.kernels.MODEL_ENDS` model slots taken (their weight
        joined the last slot's end state, an approximation); 0 otherwise.
    temperature : float or None
        ``exploration="boltzmann"``: the final temperature; None with ε-greedy.
    nongreedy, decisions : int
        Choices of an action below the state's best value, and all choices (primitive
        actions and option calls).

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> r = smdp_q_learning(GridWorld("e1_two_rooms", ReachDoor(goal=0)), steps=2000, eval_every=1000)
    >>> r.q.shape[1] == len(r.names), r.steps
    (True, 2000)
    """
    q: np.ndarray
    curve: Curve
    steps: int
    episodes: int
    option_calls: int
    option_steps: int
    seconds: float
    names: list = field(default_factory=list)
    model_overflow: int = 0
    temperature: float | None = None
    nongreedy: int = 0
    decisions: int = 0


def smdp_update(q_so: float, reward: float, tau: int, q_next_max: float, alpha: float, gamma: float, done: bool) -> float:
    """One SMDP backup: ``q + α (r + γ^τ max Q(s', ·) − q)`` (no bootstrap at the episode's end).

    Thesis Section 6.4, Eq. 6.3; a primitive action is the ``τ = 1`` case. The compiled
    learner (:func:`smdp_q_learning`) and the learner through a Gymnasium wrapper
    (:func:`polhom_logic.envs.skill_wrapper.learn_with_options`) make this update, in this
    arithmetic form.

    Parameters
    ----------
    q_so : float
        ``Q(s, o)`` before.
    reward : float
        The discounted reward the option collected.
    tau : int
        Its primitive steps.
    q_next_max : float
        ``max Q(s', ·)`` where it ended.
    alpha, gamma : float
    done : bool
        The episode ended.

    Returns
    -------
    float

    Examples
    --------
    >>> round(smdp_update(0.0, -0.5, 2, 10.0, 0.5, 0.9, False), 6)
    3.8
    """
    target = reward + (0.0 if done else gamma ** tau * q_next_max)
    return q_so + alpha * (target - q_so)


#: ``exploration="boltzmann"``: the temperature decays once per block of this many primitive steps (as
#: :func:`~polhom_logic.learning.q_learning`'s does).
TEMPERATURE_BLOCK = 1000

#: ``prefer_weighted``: an action's initial value is ``q_init + TIE_BIAS · (weight − 1)`` (primitive actions weigh 1).
TIE_BIAS = 1e-9


def _episode_starts(world: MDP, episode_starts, starts: np.ndarray) -> np.ndarray:
    """The states learning episodes begin in (see :func:`smdp_q_learning`'s ``episode_starts``)."""
    if isinstance(episode_starts, str):
        if episode_starts == "task":
            return starts
        if episode_starts == "any":
            return np.flatnonzero(~terminal_states(world)).astype(np.int64)
        raise ParameterError(f"episode_starts: expected 'task', 'any' or state ids, got {episode_starts!r}")
    ids = np.asarray(episode_starts)
    if ids.ndim != 1 or not len(ids) or ids.dtype.kind not in "iu":
        raise ParameterError(f"episode_starts: expected 'task', 'any' or a non-empty sequence of state ids, "
                             f"got {episode_starts!r:.80}")
    if ids.min() < 0 or ids.max() >= world.n_states:
        raise ParameterError(f"episode_starts: expected state ids 0..{world.n_states - 1}, got {ids.min()}..{ids.max()}")
    ended = terminal_states(world)[ids]
    if ended.any():
        raise ParameterError(f"episode_starts: state {int(ids[ended][0])} is terminal; an episode cannot begin there")
    return ids.astype(np.int64)


def smdp_q_learning(world: MDP, options=(), *, steps: int = 150_000, gamma: float = 0.99,
                    alpha: float | None = None, omega: float = 0.55, epsilon: float = 0.1, q_init: float = 0.0,
                    seed: int | None = 0, eval_every: int = 5_000, eval_at=None, eval_share: float = 0.01,
                    eval_starts: int = 100, eval_cap: int = 500,
                    max_episode_steps: int = 1000, v_star: np.ndarray | None = None, table=None,
                    intra_option: bool | str = True, engine: str = "compiled", episode_starts="task",
                    prefer_weighted: bool = False, backup: str = "sample", plan_every: int | None = None,
                    exploration: str = "epsilon", temperature: float = 1.0, decay: float = 2e-5,
                    nongreedy_target: float = 0.10, option_q_init: float | None = None) -> SMDPResult:
    """SMDP Q-learning on ``world`` with primitive actions and ``options``.

    Parameters
    ----------
    world : MDP
        Any tabular MDP (:class:`~polhom_logic.domain.TabularMDP`, :class:`~polhom_logic.domain.GridWorld`);
        its ``step_reward`` sets the learning curve's floor.
    options : sequence of Option
    steps : int
        Budget of primitive steps (an option's steps all count).
    gamma : float
    alpha : float, optional
        Constant learning rate; default 1 in deterministic worlds, ``1/(1+n)^omega`` per
        (state, action) in stochastic ones.
    omega : float
        Exponent of the visit-count rate.
    epsilon : float
        Exploration rate of the ε-greedy choice.
    exploration : {"epsilon", "boltzmann"}
        ε-greedy, or the thesis' Boltzmann "soft-max" (Section 3.1.3): an available action
        ``b`` is drawn with probability ∝ ``weight(b) · exp(Q(s, b) / ρ)``, the temperature
        ``ρ_t = temperature · exp(−decay · t)`` decaying, as the base policies' learner's
        does (:func:`~polhom_logic.learning.q_learning`), until the share of choices below
        the state's best value in a block of 1,000 primitive steps falls to
        ``nongreedy_target``, and held there (thesis Section 7.1.1: "until the exploration
        drops to approximately 10%"). ``epsilon`` is then unused.
    temperature, decay : float
        ``ρ_0`` (in units of Q) and ``λ`` per primitive step, with ``exploration="boltzmann"``.
    nongreedy_target : float
        Where the temperature stops decaying.
    q_init : float
        Initial value of every available action.
    option_q_init : float, optional
        The options' initial value instead (default ``q_init``). The floor, the return
        of never finishing (``step_reward / (1 − γ)``), makes an option cost no
        exploration: the greedy choice never picks an untried option over an untried
        primitive, so options are tried only by exploration draws and kept where their
        outcomes prove them.
    seed : int or None
        Seeds every random choice (episode starts, exploration, outcomes, evaluation).
    eval_every : int
        Primitive steps between evaluations of the greedy policy (where ``eval_at`` is not given).
    eval_at : "fine", "every" or sequence of int, optional
        The steps at which the greedy policy is evaluated instead: ``"fine"`` for
        :func:`~polhom_logic.reuse.evaluation.evaluation_schedule` of the budget (step 0,
        every 500 steps to 10,000, then log-spaced and every 1% of the budget), ``"every"``
        for step 0 and then every ``eval_every`` steps, or increasing steps from 0 to
        ``steps``. An evaluation at step 0 is the greedy policy
        before any learning (the jumpstart).
    eval_share : float
        With ``eval_at="fine"``: the schedule's spacing as a share of the budget (at most
        0.01, every 1%; E3 evaluates every 0.1% of its 20M steps).
    eval_starts, eval_cap : int
        Stochastic worlds: rollouts per evaluation (from a fixed sample of start states)
        and their step cap.
    max_episode_steps : int
        An episode ends after this many primitive steps.
    v_star : ndarray, optional
        Optimal values (value iteration) for the curve's reference return.
    table : MacroTable, optional
        A precomputed :func:`macro_table` (deterministic worlds), shared across runs.
    intra_option : bool or "all"
        Also learn from the primitive steps inside each option: after an option ends,
        each of its steps updates that primitive action's value by one-step Q-learning,
        last step first, and the option's value at each later state of its path is
        updated with the rest of the path's return (intra-option learning, Sutton, Precup
        & Singh 1999). The SMDP update of the option at its start state is unchanged.
        ``"all"`` (with ``backup="sample"``): besides, every primitive step — taken alone or
        inside an option — updates every other option that would have taken the same
        action in that state (:func:`polhom_logic.kernels.consistent_update`: one-step
        intra-option Q-learning, so an option's value is learned without running it).
    engine : {"compiled", "reference"}
        The numba kernel :func:`polhom_logic.kernels.smdp_run` or its readable twin
        :func:`smdp_reference` (same result, for reading and testing).
    episode_starts : {"task", "any"} or sequence of int
        Where learning episodes begin: the task's start states, any state that is not
        terminal (exploring starts), or these states (drawn uniformly). The greedy policy
        is evaluated from the task's start states either way.
    prefer_weighted : bool
        Among actions of equal value take the one of highest exploration weight: each
        starts at ``q_init + TIE_BIAS · (weight − 1)``, so the learner's greedy choice and
        the evaluated greedy policy both take an untried skill before an untried primitive
        action (action-set control). Without it the learner draws among tied actions in
        proportion to their weights and the evaluated policy takes the first of them (a
        primitive action). Primitive actions weigh 1 and get no bias, so a learner without
        options is unchanged bit for bit; with options the bias (10⁻⁹ per unit of weight)
        reaches other values only through the maximum over untried options.
    backup : {"sample", "model"}
        ``"sample"``: each update moves ``Q(s, a)`` a step (the rate) towards the one
        outcome just seen. ``"model"`` (stochastic worlds): the learner counts the outcomes
        it has seen and each update sets ``Q(s, a)`` to the expected backup under their
        frequencies, ``Σ_j n_j / n · (r_j + γ max Q(s'_j))``; an option keeps the
        same for its executions from each start state (its multi-time model: mean
        discounted reward, and per end state the summed ``γ^τ``). Nothing is averaged
        away with a decaying rate, so values follow the goal as fast as α = 1 does in a
        deterministic world and settle where the outcomes' frequencies do. ``alpha`` and
        ``omega`` are unused. In a deterministic world both are the same as α = 1.
    plan_every : int, optional
        ``backup="model"`` in a stochastic world: every ``plan_every`` primitive steps,
        one planning sweep backs up every tried action of every state again with the
        model learned so far (:func:`polhom_logic.kernels.model_sweep`, alternately in
        state order and backwards; Dyna, Sutton 1990). A value that improved reaches the
        states before it without waiting for the learner to come back to them. The
        primitive steps count as before; the sweeps are computation only.

    Returns
    -------
    SMDPResult

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> from polhom_logic.reuse import general_options
    >>> w = GridWorld("e1_novel_two_rooms", ReachDoor(goal=0))
    >>> res = smdp_q_learning(w, general_options(load_reach_door_skill(), w, weight=2.0), steps=20_000, eval_every=5000)
    >>> res.names[3:], res.option_calls > 0, len(res.curve.returns)
    (['reach_door[0]', 'reach_door[1]'], True, 4)

    References
    ----------
    .. [1] S. Rajendran, "Autonomous abstraction of policies based on policy
       homomorphism", PhD thesis, UT Arlington, 2009, Section 7.1.
    """
    for nm, val in (("steps", steps), ("eval_every", eval_every), ("max_episode_steps", max_episode_steps)):
        if not isinstance(val, (int, np.integer)) or val < 1:
            raise ParameterError(f"{nm}: expected a positive int, got {val!r}")
    if not 0.0 <= epsilon <= 1.0:
        raise ParameterError(f"epsilon: expected a probability in [0, 1], got {epsilon!r}")
    if alpha is not None and not 0.0 < alpha <= 1.0:
        raise ParameterError(f"alpha: expected a learning rate in (0, 1] or None, got {alpha!r}")
    check_engine(engine)
    schedule = _schedule(eval_at, eval_every, steps, eval_share)
    if exploration not in ("epsilon", "boltzmann"):
        raise ParameterError(f"exploration: expected 'epsilon' or 'boltzmann', got {exploration!r}")
    if exploration == "boltzmann" and not (temperature > 0 and decay >= 0 and 0.0 <= nongreedy_target < 1.0):
        raise ParameterError("temperature, decay, nongreedy_target: expected temperature > 0, decay >= 0 and a share "
                             f"in [0, 1), got {temperature!r}, {decay!r}, {nongreedy_target!r}")
    if backup not in ("sample", "model"):
        raise ParameterError(f"backup: expected 'sample' or 'model', got {backup!r}")
    if plan_every is not None:
        if not isinstance(plan_every, (int, np.integer)) or isinstance(plan_every, bool) or plan_every < 1:
            raise ParameterError(f"plan_every: expected a positive int or None, got {plan_every!r}")
        if backup != "model" or not world.stochastic:
            raise ParameterError("plan_every: planning sweeps need backup='model' in a stochastic world, got "
                                 f"backup={backup!r} in a {'stochastic' if world.stochastic else 'deterministic'} world")
    if not (isinstance(intra_option, bool) or intra_option == "all"):
        raise ParameterError(f"intra_option: expected True, False or 'all', got {intra_option!r}")
    if intra_option == "all" and backup == "model":
        raise ParameterError("intra_option: 'all' updates options by sampled one-step backups; with backup='model' an "
                             "option's value is its model of whole executions (use intra_option=True)")
    intra = 2 if intra_option == "all" else int(bool(intra_option))
    check_mdp(world)
    run = smdp_run if engine == "compiled" else smdp_reference
    sweep = model_sweep if engine == "compiled" else sweep_reference
    options = list(options)
    tic = time.perf_counter()
    S, A, K = world.n_states, world.n_actions, len(options)
    rng = np.random.default_rng(seed)
    det = not world.stochastic
    if v_star is None:
        from ..learning import value_iteration
        v_star = value_iteration(world, gamma=gamma)[0]
    if det and table is None:
        table = macro_table(world, options, gamma)

    # per state: the available actions and their normalised cumulative exploration weights
    avail = np.ones((S, A + K), dtype=bool)
    for k, o in enumerate(options):
        avail[:, A + k] = o.available
    avail[terminal_states(world)] = False
    weights = np.concatenate([np.ones(A), [o.weight for o in options]])
    uniform_w = bool(np.all(weights == 1.0))
    start = np.full(A + K, float(q_init))
    if option_q_init is not None:
        if (isinstance(option_q_init, bool) or not isinstance(option_q_init, (int, float, np.number))
                or not math.isfinite(option_q_init)):
            raise ParameterError(f"option_q_init: expected a finite number or None, got {option_q_init!r}")
        start[A:] = float(option_q_init)
    Q = np.where(avail, start + (TIE_BIAS * (weights - 1.0) if prefer_weighted else 0.0), NEG)
    rows, act_idx = np.nonzero(avail)
    act_ptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=S))]).astype(np.int64)
    w_of = weights[act_idx]
    act_cum = cumulative_weights(np.ascontiguousarray(w_of, dtype=float), act_ptr)
    model = backup == "model" and not det
    counting = alpha is None and not det and not model
    visits = np.zeros((S, A + K), dtype=np.int64)
    const_alpha = 1.0 if alpha is None else float(alpha)
    # the learned model: outcome counts of the primitives, the options' multi-time models
    ms, mk = (S, max(K, 1)) if model else (1, 1)
    counts = np.zeros((ms, A if model else 1, world.next_state.shape[2]), dtype=np.int64)
    ends = np.full((ms, mk, MODEL_ENDS if model else 1), -1, dtype=np.int64)
    wts = np.zeros(ends.shape)
    rsum = np.zeros((ms, mk))
    n_opt = np.zeros((ms, mk), dtype=np.int64)

    opt_action, opt_avail, opt_arrived, bound = _option_arrays(world, options)
    nxt_w, cum, rew_w, done_w = world.kernel_arrays
    max_bound = int(bound.max()) if K else 1
    gpow = _powers(gamma, max_bound)
    if det:
        tn, tr, tdisc, tdone, ttau = (np.ascontiguousarray(x) for x in (table.next, table.reward, table.discount,
                                                                         table.done, table.steps))
        path_ptr, path = table.path_ptr, table.path
    else:
        tn = ttau = np.zeros((1, 1), dtype=np.int64)
        tr = tdisc = np.zeros((1, 1))
        tdone = np.zeros((1, 1), dtype=np.bool_)
        path_ptr = np.zeros(1, dtype=np.int64)
        path = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0, dtype=np.int64),
                np.zeros(0, dtype=np.bool_))
    starts = world.start_states.astype(np.int64)
    learn_from = _episode_starts(world, episode_starts, starts)
    if det:
        optimal = float(v_star[starts].mean())
    else:
        ev_starts = np.random.default_rng([0 if seed is None else seed, 7]).choice(starts, size=min(eval_starts, len(starts)), replace=False)
        optimal = float(v_star[ev_starts].mean())

    def evaluate(k: int) -> float:
        if det:
            if engine != "compiled":
                return _exact_return(Q, table, starts)
            return float(greedy_chain_returns(Q, tn, tr, tdisc, tdone, starts, 12).mean())
        draws = np.random.default_rng([0 if seed is None else seed, 11, k]).random(len(ev_starts) * (eval_cap + max_bound))
        return rollout_return(np.argmax(Q, axis=1), ev_starts, nxt_w, cum, rew_w, done_w, opt_action, opt_avail,
                              opt_arrived, bound, gamma, gpow, eval_cap, draws)

    need = smdp_buffer_need(max_bound)
    st = np.zeros(len(SMDP_STATE), dtype=np.int64)
    T, BI, EPISODES, CALLS, OPT_STEPS, OVERFLOW, DECISIONS, NONGREEDY = (
        SMDP_STATE.index(k) for k in ("t", "bi", "episodes", "calls", "opt_steps", "model_overflow", "decisions", "nongreedy"))
    seen = np.zeros((S, 2), dtype=np.int64)
    buf = rng.random(max(65536, 4 * need))
    eval_pts, eval_ret = [], []
    at = 0

    def evaluate_due() -> int:
        """Evaluate at every scheduled step reached (step 0 before any learning; an option may carry t past
        several); the next scheduled step."""
        nonlocal at
        while at < len(schedule) and st[T] >= schedule[at]:
            eval_pts.append(int(schedule[at]))
            eval_ret.append(evaluate(len(eval_pts)))
            at += 1
        return int(schedule[at]) if at < len(schedule) else steps + 1
    next_eval = evaluate_due()
    next_plan, n_plans = (plan_every or steps + 1), 0
    vwork = np.zeros(S)
    boltzmann = exploration == "boltzmann"
    rho = float(temperature) if boltzmann else 0.0
    held = not boltzmann
    block_t, block_d, block_n = 0, 0, 0            # where the temperature's current block began
    next_block = TEMPERATURE_BLOCK if boltzmann else steps + 1
    while st[T] < steps:
        if st[BI] + need > len(buf):
            buf = rng.random(len(buf))
            st[BI] = 0
        run(Q, visits, act_ptr, act_idx, act_cum, weights, uniform_w, learn_from, nxt_w, cum, rew_w, done_w, not det,
            tn, tr, tdone, ttau, path_ptr, *path, opt_action, opt_avail, opt_arrived, bound,
            gamma, gpow, epsilon, rho, const_alpha, omega, counting, intra, max_episode_steps, steps,
            min(next_eval, next_plan, next_block, steps), buf, need, st, seen, model, counts, ends, wts, rsum, n_opt)
        if not held and st[T] >= next_block:       # a block ended: decay the temperature, or hold it from now on
            made, below = st[DECISIONS] - block_d, st[NONGREEDY] - block_n
            if made and below / made <= nongreedy_target:
                held = True
            else:
                rho *= math.exp(-decay * (int(st[T]) - block_t))
            block_t, block_d, block_n = int(st[T]), int(st[DECISIONS]), int(st[NONGREEDY])
            next_block = steps + 1 if held else block_t + TEMPERATURE_BLOCK
        while plan_every and st[T] >= next_plan:      # an option may carry t past several sweep points: one sweep each
            sweep(Q, visits, counts, nxt_w, rew_w, done_w, gamma, ends, wts, rsum, n_opt, vwork, n_plans % 2 == 1)
            n_plans += 1
            next_plan += plan_every
        next_eval = evaluate_due()
    curve = Curve(np.array(eval_pts, dtype=float), np.array(eval_ret), optimal, never_finishing_return(world.step_reward, gamma))
    names = list(world.action_names) + [o.name for o in options]
    return SMDPResult(q=Q, curve=curve, steps=int(st[T]), episodes=int(st[EPISODES]), option_calls=int(st[CALLS]),
                      option_steps=int(st[OPT_STEPS]), seconds=time.perf_counter() - tic, names=names,
                      model_overflow=int(st[OVERFLOW]), temperature=rho if boltzmann else None,
                      nongreedy=int(st[NONGREEDY]), decisions=int(st[DECISIONS]))


def _schedule(eval_at, eval_every: int, steps: int, share: float = 0.01) -> np.ndarray:
    """The evaluation steps of a run: every ``eval_every``, or ``eval_at`` ("fine", "every" or explicit steps), checked."""
    if eval_at is None or eval_at == "every":
        return np.arange(eval_every if eval_at is None else 0, steps + 1, eval_every, dtype=np.int64)
    if isinstance(eval_at, str):
        if eval_at != "fine":
            raise ParameterError(f"eval_at: expected 'fine', 'every' or increasing steps from 0 to the budget, got {eval_at!r}")
        from .evaluation import evaluation_schedule
        return evaluation_schedule(steps, share=min(0.01, share))
    pts = np.asarray(eval_at)
    if (pts.ndim != 1 or not len(pts) or not np.issubdtype(pts.dtype, np.integer) or np.any(np.diff(pts) <= 0)
            or pts[0] < 0 or pts[-1] > steps):
        raise ParameterError(f"eval_at: expected increasing whole steps from 0 to the budget ({steps:,}), got "
                             f"{np.asarray(eval_at).tolist()[:6]}{' ...' if np.size(eval_at) > 6 else ''}")
    return pts.astype(np.int64)
