"""A "reach the goal" skill for FrozenLake, abstracted on generated lakes and reused on unseen ones.

Policies that cross several seeded 8x8 lakes from Gymnasium's ``generate_random_map``
to the goal are learned, abstracted into a general policy (a lattice) over the
features of ``grammar/frozenlake.grammar``, and checked by the verifier. On unseen lakes
the skill runs as an option (availability, and success where it is available) and
SMDP Q-learning with it is compared with primitive actions alone.

    python examples/frozenlake_skill.py [--slippery] [--epsilon E] [--runs 30] [--json]

With ``--json`` the last line is a JSON object of the figures.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from polhom_logic.abstraction import verify_homomorphism
from polhom_logic.domain import TabularMDP
from polhom_logic.domain.gymnasium import hole_attributes
from polhom_logic.domain.mdp import blocked_attributes
from polhom_logic.learning import value_iteration
from polhom_logic.policy import learn_policy
from polhom_logic.reuse import curve_summary, general_options, run_option, smdp_q_learning
from polhom_logic.utility import abstract_lattice

GOAL = {"row": 7, "col": 7}          # generate_random_map puts the goal in the bottom-right corner


def lake(seed: int, slippery: bool) -> TabularMDP:
    """A generated 8x8 lake with the goal bound, and the holes beside each cell as raw attributes."""
    import gymnasium as gym
    from gymnasium.envs.toy_text.frozen_lake import generate_random_map
    desc = generate_random_map(size=8, p=0.8, seed=seed)
    m = TabularMDP.from_gymnasium(gym.make("FrozenLake-v1", desc=desc, is_slippery=slippery), name=f"lake{seed}")
    return m.with_attributes({**hole_attributes(m), **blocked_attributes(m)}).with_goal(GOAL)


def skill_success(general, mdp: TabularMDP, seed: int) -> tuple[int, int, int]:
    """Over the lake's live states: how many, where the skill is available, and from where it reaches the goal."""
    opt = general_options(general, mdp, goals=[GOAL], name="cross")[0]
    rng = np.random.default_rng(seed)
    live = np.flatnonzero(~mdp.terminal_mask)
    reached = sum(bool(mdp.goal_mask[run_option(mdp, opt, int(s), 0.99, rng=rng)[0]]) for s in live if opt.available[s])
    return len(live), int(opt.available[live].sum()), int(reached)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--slippery", action="store_true", help="FrozenLake's slippery ice (each move slips sideways 2/3 of the time)")
    ap.add_argument("--epsilon", type=float, default=None, help="approximate homomorphism (default 0; 0.7 slippery)")
    ap.add_argument("--train", type=int, default=4, help="training lakes (seeds 0..N-1)")
    ap.add_argument("--test", type=int, default=10, help="unseen lakes (seeds 100..)")
    ap.add_argument("--runs", type=int, default=30, help="learning runs per side on each of three unseen lakes")
    ap.add_argument("--steps", type=int, default=200_000, help="primitive steps per learning run")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    eps = args.epsilon if args.epsilon is not None else (0.7 if args.slippery else 0.0)

    # value iteration on slippery lakes: Q-learning's visit-count rates need millions of steps there
    graphs = [learn_policy(lake(k, args.slippery), seed=k, steps=2_000_000, policy_id=f"lake{k}",
                           source="optimal" if args.slippery else "learned")[0] for k in range(args.train)]
    lat = abstract_lattice(graphs, grammar="frozenlake", epsilon=eps)
    gp = lat.general
    rep = verify_homomorphism(gp, graphs)
    print(f"lattice of {len(gp.levels) + 1} nodes, {sum(len(n.states) for n in gp.levels) + len(gp.states)} abstract "
          f"states, {lat.seconds:.2f} s (epsilon {eps}); verifier: {'no violation' if rep.ok else rep.counts()}")
    tot = av = ok = 0
    for seed in range(100, 100 + args.test):
        t, a, r = skill_success(gp, lake(seed, args.slippery), seed)
        tot, av, ok = tot + t, av + a, ok + r
    print(f"unseen lakes: available in {av}/{tot} live states, reaches the goal from {ok}/{av}")
    figures = {"slippery": args.slippery, "epsilon": eps, "available": av / tot, "success": ok / av if av else 0.0,
               "counts": [tot, av, ok], "reuse": []}
    for seed in range(100, 103):
        m = lake(seed, args.slippery)
        v_star = value_iteration(m).v
        opts = general_options(gp, m, goals=[GOAL], name="cross")
        row = {"lake": seed}
        for label, o in (("primitive", []), ("cross", opts)):
            curves = [smdp_q_learning(m, o, steps=args.steps, seed=run, eval_every=max(args.steps // 40, 50),
                                      v_star=v_star).curve for run in range(args.runs)]
            row[label] = vars(curve_summary(curves).steps_to_90)
        p, o = row["primitive"], row["cross"]
        row["ratio"] = o["mean"] / p["mean"] if o["mean"] is not None and p["mean"] else None
        figures["reuse"].append(row)
        print(f"lake {seed}: steps to 90% of optimal: cross {o['mean']} ({o['reached']}/{o['runs']} runs reached it), "
              f"primitive {p['mean']} ({p['reached']}/{p['runs']}); ratio {row['ratio']}")
    if args.json:
        print(json.dumps(figures))
    return figures


if __name__ == "__main__":
    main()
