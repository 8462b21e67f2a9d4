"""SMDP Q-learning over primitive actions and options, with learning curves (SPEC §7).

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
stochastic ones. The hot loop is plain Python over integer state ids and lists, as in
:func:`~polhom_logic.learning.q_learning`.
"""

from __future__ import annotations

import bisect
import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..domain import GridWorld
from ..domain.tasks import STEP_REWARD
from ..exceptions import PolhomError
from .options import Option, outcome, run_option

__all__ = ["Curve", "SMDPResult", "smdp_q_learning", "macro_table", "curve_summary", "smdp_update"]

NEG = -math.inf


@dataclass
class Curve:
    """Greedy expected return after each ``eval_every`` primitive steps.

    ``floor`` is the return of never finishing (every step's cost, forever:
    ``-0.25 / (1 - γ)``). Where the optimal return is positive, "90% of optimal" is
    ``0.9 · optimal`` (SPEC §7); where it is not (a long task whose discounted goal reward
    does not outweigh its step costs, as in E6), it is 90% of the way from ``floor`` to
    the optimum. The AUC is always the mean of ``(return − floor) / (optimal − floor)``.
    """

    steps: np.ndarray
    returns: np.ndarray
    optimal: float
    floor: float = -25.0

    def level(self, share: float) -> float:
        if self.optimal > 0:
            return share * self.optimal
        return self.floor + share * (self.optimal - self.floor)

    def steps_to(self, share: float) -> float | None:
        """Primitive steps until the greedy return first reaches ``share`` of the optimal one (None: never)."""
        hit = np.flatnonzero(self.returns >= self.level(share))
        return None if not len(hit) else float(self.steps[hit[0]])

    def normalised(self) -> np.ndarray:
        return (self.returns - self.floor) / (self.optimal - self.floor)


@dataclass
class SMDPResult:
    q: np.ndarray
    curve: Curve
    steps: int
    episodes: int
    option_calls: int
    option_steps: int
    seconds: float
    names: list = field(default_factory=list)


def smdp_update(q_so: float, reward: float, tau: int, q_next_max: float, alpha: float, gamma: float, done: bool) -> float:
    """One SMDP backup: ``(1−α) q + α (r + γ^τ max Q(s', ·))`` (no bootstrap at the episode's end).

    >>> round(smdp_update(0.0, -0.5, 2, 10.0, 0.5, 0.9, False), 6)
    3.8
    """
    target = reward + (0.0 if done else gamma ** tau * q_next_max)
    return (1.0 - alpha) * q_so + alpha * target


def macro_table(world: GridWorld, options: list[Option], gamma: float):
    """Deterministic worlds: every state's outcome under every action, primitive and option.

    Returns ``(next, reward, discount, done, steps, paths)``: arrays of shape
    ``(n_states, A + K)`` (unavailable options have ``next = -1``) and, per option, a dict
    from start state to the primitive steps ``(s, a, r, s', done)`` it takes.
    """
    if world.stochastic:
        raise PolhomError("macro_table: the world is stochastic; options must be run step by step")
    S, A = world.n_states, world.n_actions
    K = len(options)
    nxt = np.full((S, A + K), -1, dtype=np.int64)
    rew = np.zeros((S, A + K))
    disc = np.zeros((S, A + K))
    done = np.zeros((S, A + K), dtype=bool)
    taus = np.ones((S, A + K), dtype=np.int64)
    nxt[:, :A] = world.next_state[:, :, 0]
    rew[:, :A] = world.reward[:, :, 0]
    disc[:, :A] = gamma
    done[:, :A] = world.done[:, :, 0]
    paths = []
    for k, opt in enumerate(options):
        pk = {}
        for s in np.flatnonzero(opt.available):
            pk[int(s)] = path = []
            s2, r, tau, d = run_option(world, opt, int(s), gamma, path=path)
            nxt[s, A + k], rew[s, A + k], disc[s, A + k], done[s, A + k], taus[s, A + k] = s2, r, gamma ** tau, d, tau
        paths.append(pk)
    return nxt, rew, disc, done, taus, paths


def _exact_return(q: np.ndarray, table, starts: np.ndarray, doublings: int = 12) -> float:
    """The greedy policy's return from each start, averaged: exact on a deterministic world.

    Each state's greedy choice is one known transition ``(next, reward, discount)``, so the
    returns follow the chain of choices; pointer doubling sums ``2^doublings`` (4,096)
    transitions in ``doublings`` vectorised steps — beyond that the discount left is
    ``0.99^4096 < 1e-17`` (and 0 past the end of an episode).
    """
    nxt, rew, disc, done = table[:4]
    rows = np.arange(q.shape[0])
    choice = np.argmax(q, axis=1)
    N = nxt[rows, choice]
    R = rew[rows, choice].astype(float)
    D = disc[rows, choice] * ~done[rows, choice]
    N = np.where(N < 0, rows, N)
    for _ in range(doublings):
        R = R + D * R[N]
        D = D * D[N]
        N = N[N]
    return float(R[starts].mean())


def _rollout_return(world, q, options, A, gamma, starts, rng, cap) -> float:
    total = 0.0
    nxt, prob, rew, done = world.next_state, world.prob, world.reward, world.done
    for s0 in starts:
        s, g, ret, t = int(s0), 1.0, 0.0, 0
        while t < cap:
            b = int(np.argmax(q[s]))
            if b < A:
                k = outcome(prob[s, b], rng.random())
                ret += g * rew[s, b, k]
                g *= gamma
                t += 1
                d = done[s, b, k]
                s = int(nxt[s, b, k])
            else:
                s, r, tau, d = run_option(world, options[b - A], s, gamma, rng)
                ret += g * r
                g *= gamma ** tau
                t += tau
            if d:
                break
        total += ret
    return total / len(starts)


def smdp_q_learning(world: GridWorld, options=(), *, steps: int = 150_000, gamma: float = 0.99,
                    alpha: float | None = None, omega: float = 0.55, epsilon: float = 0.1, q_init: float = 0.0,
                    seed: int | None = 0, eval_every: int = 5_000, eval_starts: int = 100, eval_cap: int = 500,
                    max_episode_steps: int = 1000, v_star: np.ndarray | None = None, table=None,
                    intra_option: bool = True) -> SMDPResult:
    """SMDP Q-learning on ``world`` with primitive actions and ``options``.

    Parameters
    ----------
    steps : int
        Budget of primitive steps (an option's steps all count).
    alpha : float, optional
        Constant learning rate; default 1 in deterministic worlds, ``1/(1+n)^omega`` per
        (state, action) in stochastic ones.
    epsilon : float
        Exploration rate of the ε-greedy choice.
    q_init : float
        Initial value of every available action.
    eval_every : int
        Primitive steps between evaluations of the greedy policy.
    eval_starts, eval_cap : int
        Stochastic worlds: rollouts per evaluation (from a fixed sample of start states)
        and their step cap.
    v_star : ndarray, optional
        Optimal values (value iteration) for the curve's reference return.
    table : tuple, optional
        A precomputed :func:`macro_table` (deterministic worlds), shared across runs.
    intra_option : bool
        Also learn from the primitive steps inside each option: after an option ends,
        each of its steps updates that primitive action's value by one-step Q-learning,
        last step first, and the option's value at each later state of its path is
        updated with the rest of the path's return (intra-option learning, Sutton, Precup
        & Singh 1999). The SMDP update of the option at its start state is unchanged.
    """
    for nm, val in (("steps", steps), ("eval_every", eval_every), ("max_episode_steps", max_episode_steps)):
        if not isinstance(val, (int, np.integer)) or val < 1:
            raise PolhomError(f"{nm}: expected a positive int, got {val!r}")
    if not 0.0 <= epsilon <= 1.0:
        raise PolhomError(f"epsilon: expected a probability in [0, 1], got {epsilon!r}")
    if alpha is not None and not 0.0 < alpha <= 1.0:
        raise PolhomError(f"alpha: expected a learning rate in (0, 1] or None, got {alpha!r}")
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

    # per state: the available actions, their exploration weights (cumulative), and Q with -inf where unavailable
    avail = np.ones((S, A + K), dtype=bool)
    for k, o in enumerate(options):
        avail[:, A + k] = o.available
    avail[world.goal_mask] = False
    weights = np.concatenate([np.ones(A), [o.weight for o in options]])
    weights_l = weights.tolist()
    uniform_w = bool(np.all(weights == 1.0))
    Q = [[q_init if avail[s, b] else NEG for b in range(A + K)] for s in range(S)]
    acts = [np.flatnonzero(avail[s]).tolist() for s in range(S)]
    cumw = []
    for s in range(S):
        c = np.cumsum(weights[acts[s]]) if acts[s] else np.array([1.0])
        cumw.append((c / c[-1]).tolist())
    visits = [[0] * (A + K) for _ in range(S)] if alpha is None and not det else None
    const_alpha = 1.0 if (alpha is None and det) else alpha

    if det:
        tn, tr, _, tdone, tau_of = (x.tolist() for x in table[:5])
        opt_paths = table[5]
    else:
        nxt_l = world.next_state.tolist()
        rew_l = world.reward.tolist()
        done_l = world.done.tolist()
        cp = np.cumsum(world.prob, axis=2).tolist()
    starts = world.start_states
    eval_pts, eval_ret = [], []
    if det:
        optimal = float(v_star[starts].mean())
        ev_starts = starts
    else:
        ev_starts = np.random.default_rng([0 if seed is None else seed, 7]).choice(starts, size=min(eval_starts, len(starts)), replace=False)
        optimal = float(v_star[ev_starts].mean())

    def evaluate(k: int) -> float:
        q = np.array(Q)
        if det:
            return _exact_return(q, table, starts)
        return _rollout_return(world, q, options, A, gamma, ev_starts, np.random.default_rng([0 if seed is None else seed, 11, k]), eval_cap)

    buf = rng.random(65536).tolist()
    bi = 0
    t = 0
    episodes = calls = opt_steps = 0
    next_eval = eval_every
    gpow = [gamma ** k for k in range(max([o.bound for o in options], default=1) + 2)]
    counting = visits is not None
    n_starts = len(starts)
    _max, _bisect = max, bisect.bisect_right
    while t < steps:
        s = int(starts[int(rng.integers(n_starts))])
        ep_t = 0
        episodes += 1
        while True:
            if bi >= 65000:
                buf = rng.random(65536).tolist()
                bi = 0
            row = Q[s]
            if buf[bi] < epsilon:
                ac = acts[s]
                b = ac[_bisect(cumw[s], buf[bi + 1])] if len(ac) > 1 else ac[0]
            else:
                m = _max(row)
                b = row.index(m)
                if row.count(m) > 1:
                    ties = [i for i, v in enumerate(row) if v == m]
                    if uniform_w:
                        b = ties[int(buf[bi + 1] * len(ties))]
                    else:   # ties are broken in proportion to the exploration weights too
                        cw = list(itertools.accumulate(weights_l[i] for i in ties))
                        b = ties[_bisect(cw, buf[bi + 1] * cw[-1])]
            bi += 2
            if b < A:
                if det:
                    s2, r, d = tn[s][b], tr[s][b], tdone[s][b]
                else:
                    c = cp[s][b]
                    u = buf[bi]
                    bi += 1
                    k = 0 if u < c[0] else (1 if u < c[1] else 2)
                    s2, r, d = nxt_l[s][b][k], rew_l[s][b][k], done_l[s][b][k]
                if counting:
                    visits[s][b] += 1
                    a_ = 1.0 / (1.0 + visits[s][b]) ** omega
                else:
                    a_ = const_alpha
                row[b] += a_ * ((r if d else r + gamma * _max(Q[s2])) - row[b])
                t += 1
                ep_t += 1
            else:
                calls += 1
                if det:
                    s2, r, d, tau = tn[s][b], tr[s][b], tdone[s][b], tau_of[s][b]
                    path = opt_paths[b - A][s] if intra_option else None
                else:
                    path = [] if intra_option else None
                    s2, r, tau, d = run_option(world, options[b - A], s, gamma, rng, path)
                opt_steps += tau
                if path:
                    # intra-option learning, last step first: each primitive step, and the option's
                    # own value at each later state of its path (the rest of the path is what the
                    # option does from there)
                    tail = 0.0 if d else _max(Q[s2])
                    ret = 0.0
                    n_path = len(path)
                    for j in range(n_path - 1, -1, -1):
                        ps, pa, pr, ps2, pd = path[j]
                        if counting:
                            visits[ps][pa] += 1
                            pa_ = 1.0 / (1.0 + visits[ps][pa]) ** omega
                        else:
                            pa_ = const_alpha
                        prow = Q[ps]
                        prow[pa] += pa_ * ((pr if pd else pr + gamma * _max(Q[ps2])) - prow[pa])
                        ret = pr + gamma * ret
                        if j > 0 and prow[b] != NEG:
                            prow[b] += pa_ * (ret + gpow[n_path - j] * tail - prow[b])
                if counting:
                    visits[s][b] += 1
                    a_ = 1.0 / (1.0 + visits[s][b]) ** omega
                else:
                    a_ = const_alpha
                row[b] += a_ * ((r if d else r + gpow[tau] * _max(Q[s2])) - row[b])
                t += tau
                ep_t += tau
            if t >= next_eval:
                while t >= next_eval and next_eval <= steps:
                    eval_pts.append(next_eval)
                    eval_ret.append(evaluate(len(eval_pts)))
                    next_eval += eval_every
            s = s2
            if d or ep_t >= max_episode_steps or t >= steps:
                break
    curve = Curve(np.array(eval_pts, dtype=float), np.array(eval_ret), optimal, STEP_REWARD / (1.0 - gamma))
    names = list(world.action_names) + [o.name for o in options]
    return SMDPResult(np.array(Q), curve, t, episodes, calls, opt_steps, time.perf_counter() - tic, names)


def curve_summary(curves: list[Curve]) -> dict:
    """Across runs: steps to 90% / 99% of the optimal return (mean over runs that got there), AUC, final return."""
    if not curves:
        raise PolhomError("curves: expected at least one learning curve")
    def stat(vals):
        got = [v for v in vals if v is not None]
        return {"mean": float(np.mean(got)) if got else None, "std": float(np.std(got)) if got else None,
                "median": float(np.median(got)) if got else None, "reached": len(got), "runs": len(vals)}
    R = np.array([c.returns for c in curves])
    opt = np.array([c.optimal for c in curves])
    return {
        "steps_to_90": stat([c.steps_to(0.9) for c in curves]),
        "steps_to_99": stat([c.steps_to(0.99) for c in curves]),
        "auc": float(np.mean([c.normalised().mean() for c in curves])),
        "final_return": float(R[:, -1].mean()) if R.shape[1] else None,
        "optimal_return": float(opt.mean()),
    }
