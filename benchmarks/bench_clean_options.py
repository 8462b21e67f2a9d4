"""How often the CLEAN ROOMS experiments' options arrive, and why the others do not.

For E3 (``e3_clean_rooms``, REACH DOOR) and E6 (``e6_two_floors``, REACH DOOR, PICK OBJECT,
DROP OBJECT) the skills a ``polhom run E3|E6`` wrote (``RUN/general/*.json``) become the
options the experiment offers (:func:`polhom_logic.experiments.clean.offered_options`, one per binding; a
PICK or DROP option where its job is at hand).
Each option is run from every state where it is available, ``--rollouts`` times in the
stochastic world (80/20 slips; seeded), and each run's end is classified:

* ``arrived`` — it reached its own goal (the door, the object picked, the object in the can);
  ``arrived_task_done`` of those, the step that reached it also finished CLEAN ROOMS (a
  DROP of the last object);
* ``task_done`` — the episode ended (CLEAN ROOMS finished) on the way, short of its goal;
* ``left_rules`` — it stepped into a state where none of its rules holds (its termination):
  ``after_slip`` if one of its steps slipped (the 10% outcomes), else ``no_slip`` (the rules
  do not cover the way on);
* ``looped`` — it came back to a state too often (the option's cycle guard; again split
  by a slip on the way), and ``bound`` — it ran out of steps.

The same options are also run once from every start in the world without slips
(``deterministic_arrived``): what the rules alone achieve. And ``coverage``: where some option
is available, where an available option's action is optimal (value iteration of the task),
and the share of the optimal policy's expected steps from the task's starts that fall on such
states — what an agent that followed the skills exactly where they are right could take from
them.

Writes ``benchmarks/results/clean_options.json``.

    polhom run E3 --runs 1 --out runs/E3 && polhom run E6 --runs 1 --out runs/E6
    python benchmarks/bench_clean_options.py --e3 runs/E3 --e6 runs/E6 [--rollouts 20]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from polhom_logic._io import atomic_write_text
from polhom_logic.abstraction import load_skill
from polhom_logic.domain import CleanRooms, GridWorld, load_map
from polhom_logic.experiments.clean import offered_options
from polhom_logic.reuse import bindings, run_option
from polhom_logic.kernels import SLIP_VISITS

KINDS = {"reach_door": "door", "pick_object": "object", "drop_object": "trash"}
WORLDS = {"E3": ("e3_clean_rooms", ("blue", "red")), "E6": ("e6_two_floors", None)}


def classify(world, opt, start: int, rng, path: list | None = None) -> tuple[str, bool]:
    """One run of ``opt`` from ``start``: how it ended, and whether any of its steps slipped (its steps into ``path``)."""
    path = [] if path is None else path
    end, _, steps, done = run_option(world, opt, start, 0.99, rng, path)
    slipped = any(s2 != int(world.next_state[s, a, 0]) for s, a, _, s2, _ in path)
    if opt.arrived[end]:              # a DROP whose drop also finished CLEAN ROOMS arrived too
        return ("arrived_task_done" if done else "arrived"), slipped
    if done:
        return "task_done", slipped
    if not opt.may_run[end]:
        return "left_rules", slipped
    if steps >= opt.bound:
        return "bound", slipped
    return "looped", slipped


def optimal_coverage(world, options, horizon: int = 2000) -> dict:
    """How much of the optimal behaviour the options can take: value iteration of the task (ties within 1e-9
    count as optimal), the optimal policy's expected state visits from the task's start states (the lowest-numbered
    optimal action, every slip followed, until ``horizon`` steps), and per state whether some available option
    (not yet arrived) takes an optimal action there."""
    from polhom_logic.domain.mdp import terminal_states
    from polhom_logic.learning import value_iteration
    q = value_iteration(world).q
    best = q.max(axis=1, keepdims=True)
    optimal = q >= best - 1e-9
    live = ~terminal_states(world)
    S = world.n_states
    avail = np.zeros(S, dtype=bool)
    helps = np.zeros(S, dtype=bool)
    for o in options:
        where = o.available & ~o.arrived & live
        avail |= where
        helps |= where & optimal[np.arange(S), np.maximum(o.action, 0)]
    a_star = np.argmax(optimal, axis=1)
    nxt, prob = world.next_state[np.arange(S), a_star], world.prob[np.arange(S), a_star]
    d = np.zeros(S)
    np.add.at(d, world.start_states, 1.0 / len(world.start_states))
    visits = np.zeros(S)
    for _ in range(horizon):
        d = np.where(live, d, 0.0)
        if d.sum() < 1e-12:
            break
        visits += d
        d = np.bincount(nxt.ravel(), weights=(d[:, None] * prob).ravel(), minlength=S)
    return {"live_states": int(live.sum()), "available_share": float(avail[live].mean()),
            "optimal_where_available": float(helps[avail].mean()) if avail.any() else 0.0,
            "optimal_path_covered": float(visits[helps].sum() / visits.sum()),
            "optimal_path_steps_from_a_start": float(visits.sum())}


def measure(run_folder: Path, experiment: str, rollouts: int, seed: int) -> dict:
    name, colours = WORLDS[experiment]
    task = CleanRooms(colours=colours) if colours else CleanRooms()
    world = GridWorld(load_map(name), task, stochastic=True)
    det = GridWorld(load_map(name), task, stochastic=False)
    out = {}
    every = []
    # the options the run offered: where they start is recorded in its results.json (polhom run --option-start)
    results = run_folder / "results.json"
    start = json.loads(results.read_text()).get("option_start", "any") if results.exists() else "any"
    for skill_file in sorted((run_folder / "general").glob("*.json")):
        if skill_file.stem in KINDS:
            every += offered_options(load_skill(skill_file), world, name=skill_file.stem, kind=KINDS[skill_file.stem],
                                     start=start)
    coverage = optimal_coverage(world, every)
    if rollouts == 0:
        return {"world": name, "states": world.n_states, "coverage": coverage, "skills": out}
    for skill_file in sorted((run_folder / "general").glob("*.json")):
        skill = load_skill(skill_file)
        kind = KINDS.get(skill_file.stem)
        if kind is None:
            continue
        counts = {"arrived": 0, "arrived_task_done": 0, "task_done": 0, "left_rules_after_slip": 0, "left_rules_no_slip": 0,
                  "looped_after_slip": 0, "looped_no_slip": 0, "bound": 0}
        starts = 0
        per_option = {}
        rng = np.random.default_rng([seed, len(out)])
        for opt in offered_options(skill, world, name=skill_file.stem, kind=kind, start=start):
            avail = np.flatnonzero(opt.available & ~opt.arrived)
            got = 0
            for s in avail:
                for _ in range(rollouts):
                    how, slipped = classify(world, opt, int(s), rng)
                    key = f"{how}_{'after_slip' if slipped else 'no_slip'}" if how in ("left_rules", "looped") else how
                    counts[key] += 1
                    if how == "arrived_task_done":        # counted among the arrivals as well
                        counts["arrived"] += 1
                    got += how.startswith("arrived")
            starts += len(avail)
            per_option[opt.name] = {"available_starts": int(len(avail)),
                                    "arrived": got / max(1, len(avail) * rollouts)}
        total = max(1, starts * rollouts)
        # the same options without slips: what the rules do when every step goes where it was meant to
        det_got = det_starts = other = other_got = 0
        for opt, b in zip(offered_options(skill, det, name=skill_file.stem, kind=kind, start=start), bindings(det, kind)):
            for s in np.flatnonzero(opt.available & ~opt.arrived):
                end, _, _, done = run_option(det, opt, int(s), 0.99)
                det_got += bool(opt.arrived[end])
                det_starts += 1
                if det.states[s][0] != b["floor"]:        # available for a goal on another floor
                    other += 1
                    other_got += bool(opt.arrived[end])
        out[skill_file.stem] = {"available_starts": starts, "rollouts_per_start": rollouts,
                                "shares": {k: v / total for k, v in counts.items()}, "per_option": per_option,
                                "deterministic_arrived": det_got / max(1, det_starts),
                                "deterministic_starts": det_starts, "other_floor_starts": other,
                                "other_floor_arrived": other_got}
    return {"world": name, "states": world.n_states, "option_start": start, "coverage": coverage, "skills": out}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--e3", help="an output folder of polhom run E3")
    ap.add_argument("--e6", help="an output folder of polhom run E6")
    ap.add_argument("--rollouts", type=int, default=20, help="runs of each option from each start (0: only the coverage)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "clean_options.json"))
    a = ap.parse_args(argv)
    if not a.e3 and not a.e6:
        ap.error("--e3/--e6: expected at least one output folder of polhom run E3 or E6")
    result = {"rollouts": a.rollouts, "seed": a.seed, "slip_visits": SLIP_VISITS}
    for exp, folder in (("E3", a.e3), ("E6", a.e6)):
        if folder is None:
            continue
        tic = time.perf_counter()
        result[exp] = measure(Path(folder), exp, a.rollouts, a.seed)
        result[exp]["seconds"] = round(time.perf_counter() - tic, 1)
        c = result[exp]["coverage"]
        print(f"{exp}: some option available at {100 * c['available_share']:.1f}% of {c['live_states']} live states; "
              f"an available option's action optimal at {100 * c['optimal_where_available']:.1f}% of those; "
              f"{100 * c['optimal_path_covered']:.1f}% of the optimal policy's expected steps from the starts "
              f"({c['optimal_path_steps_from_a_start']:.0f} per start) are states where one is")
        for skill, r in result[exp]["skills"].items():
            sh = r["shares"]
            print(f"{exp} {skill}: {r['available_starts']} available starts x {a.rollouts}: arrived "
                  f"{100 * sh['arrived']:.1f}% ({100 * sh['arrived_task_done']:.1f}% finishing the task with it), "
                  f"task done short of its goal {100 * sh['task_done']:.1f}%, left its rules "
                  f"{100 * sh['left_rules_after_slip']:.1f}% after a slip and {100 * sh['left_rules_no_slip']:.1f}% "
                  f"without, looped {100 * sh['looped_after_slip']:.1f}% after a slip and "
                  f"{100 * sh['looped_no_slip']:.1f}% without, out of steps {100 * sh['bound']:.1f}%; without slips "
                  f"it arrives from {100 * r['deterministic_arrived']:.1f}% of {r['deterministic_starts']} starts "
                  f"({r['other_floor_starts']} of them on another floor than the goal, {r['other_floor_arrived']} arrived)")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(Path(a.out), json.dumps(result, indent=1))
    return result


if __name__ == "__main__":
    main()
