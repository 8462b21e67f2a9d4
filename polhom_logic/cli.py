"""The ``polhom`` command line.

Every subcommand prints a readable report, or JSON with ``--json``. Errors of the
library (:class:`~polhom_logic.exceptions.PolhomError`) are printed as one line
``polhom: error: ...`` with exit status 2, never as a traceback.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import re
import sys
import time
from pathlib import Path

from .domain import CleanRooms, DropObject, GridWorld, PickObject, ReachDoor, ReachTile, list_worlds, load_map
from .domain.generate import FAMILIES
from .domain.maps import GridMap
from .exceptions import ParameterError, PolhomError, TaskError
from .experiments.common import MAX_JOBS, MAX_RUNS
from .learning import q_learning
from .policy import policy_graph, save_policy
from .rules import FORMATS

__all__ = ["main", "build_parser"]

MAX_STEPS = 10**10          # primitive steps of one learning run
MAX_SEED = 2**32 - 1
MAX_COUNT = 10**6           # trajectories, abstract states


def _int_in(lo: int, hi: int, what: str):
    """An argparse type: an integer from ``lo`` to ``hi`` (argparse names the flag in its error)."""
    def parse(text: str) -> int:
        try:
            v = int(text, 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what} (an integer from {lo:,} to {hi:,}), got {text!r:.40}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"expected {what} (an integer from {lo:,} to {hi:,}), got {v:,}")
        return v
    return parse


def _float_in(lo: float, hi: float, what: str, *, open_lo=False, open_hi=False):
    """An argparse type: a finite number in the interval (the ends open or closed)."""
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = float("nan")
        ok = math.isfinite(v) and (v > lo if open_lo else v >= lo) and (v < hi if open_hi else v <= hi)
        if not ok:
            interval = f"{'(' if open_lo else '['}{lo}, {hi}{')' if open_hi else ']'}"
            raise argparse.ArgumentTypeError(f"expected {what} in {interval}, got {text!r:.40}")
        return v
    return parse


class _Parser(argparse.ArgumentParser):
    """argparse, with its errors as one line (``polhom CMD: error: ...``, exit status 2) and no usage dump."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


SEED = _int_in(0, MAX_SEED, "a seed")
STEPS = _int_in(1, MAX_STEPS, "a number of steps")
#: every condition's initial action value (0 by default; -25, the floor of these rewards, is no optimism)
Q_INIT = _float_in(-1e6, 1e6, "an initial action value")
Q_INIT_HELP = "every condition's initial action value (default 0; -25, the return of never finishing, explores without optimism)"


def _door_arg(grid: GridMap, text: str) -> int:
    """A door given as its index or as ``X,Y`` (or ``X,Y,FLOOR``)."""
    parts = text.split(",")
    try:
        nums = [int(p) for p in parts]
    except ValueError:
        raise TaskError(f"--goal: expected a door index or X,Y, got {text!r}") from None
    if len(nums) == 1:
        k = nums[0]
        if not 0 <= k < len(grid.doors):
            raise TaskError(f"--goal: world {grid.name!r} has doors 0..{len(grid.doors) - 1}, got {k}")
        return k
    if len(nums) in (2, 3):
        x, y, f = nums[0], nums[1], nums[2] if len(nums) == 3 else 0
        d = grid.door_at(x, y, f)
        if d is None:
            raise TaskError(f"--goal: ({x}, {y}) on floor {f} is not a door of world {grid.name!r} (doors: "
                            + ", ".join(f"{e.index}=({e.x},{e.y})" for e in grid.doors) + ")")
        return d.index
    raise TaskError(f"--goal: expected a door index or X,Y, got {text!r}")


def _inside(folder: Path, name: str, flag: str) -> Path:
    """``folder / name``, refused unless it is a plain file name inside ``folder`` (no separators, no '..')."""
    if not name or name != Path(name).name or name in (".", "..") or "\\" in name or "\0" in name:
        raise TaskError(f"{flag}: the output file name {name!r} would leave {str(folder)!r}")
    return folder / name


def _cmd_worlds(args) -> int:
    rows = []
    for name in list_worlds():
        m = load_map(name)
        rows.append({"name": name, "title": m.title, "width": m.width, "height": m.height, "floors": m.n_floors,
                     "doors": len(m.doors), "objects": len(m.objects), "goal_door": m.goal_door})
    if args.json:
        print(json.dumps(rows, indent=1))
    else:
        for r in rows:
            print(f"{r['name']:24s} {r['width']}x{r['height']}x{r['floors']}  doors={r['doors']} objects={r['objects']}  {r['title']}")
    return 0


def _cmd_show(args) -> int:
    m = load_map(args.world)
    doors = [{"index": d.index, "x": d.x, "y": d.y, "floor": d.floor, "goal": d.index == m.goal_door,
              "rooms": sorted(m.door_rooms[d.index])} for d in m.doors]
    objects = [{"index": o.index, "x": o.x, "y": o.y, "floor": o.floor, "colour": o.colour} for o in m.objects]
    trash = [{"x": t.x, "y": t.y, "floor": t.floor, "colour": t.colour} for t in m.trash]
    tiles = [{"index": t.index, "x": t.x, "y": t.y, "floor": t.floor} for t in m.tiles]
    if args.json:
        print(json.dumps({"name": m.name, "title": m.title, "width": m.width, "height": m.height, "floors": m.n_floors,
                          "map": m.render(), "doors": doors, "objects": objects, "trash": trash, "tiles": tiles}, indent=1))
        return 0
    print(f"{m.name}: {m.title}")
    print(m.render(numbered=True))
    for d in doors:
        print(f"door {d['index']}: ({d['x']}, {d['y']}) floor {d['floor']}{'  [goal]' if d['goal'] else ''}")
    for o in objects:
        print(f"object {o['index']}: ({o['x']}, {o['y']}) floor {o['floor']} {o['colour']}")
    for t in trash:
        print(f"trash can: ({t['x']}, {t['y']}) floor {t['floor']} {t['colour']}")
    for t in tiles:
        print(f"goal tile {t['index']}: ({t['x']}, {t['y']}) floor {t['floor']}")
    return 0


def _tasks_for(args, grid: GridMap) -> list[tuple[str, object]]:
    if args.task == "reach_door":
        if args.all_doors:
            goals = [d.index for d in grid.doors]
            if not goals:
                raise TaskError(f"--all-doors: world {grid.name!r} has no doors")
        elif args.goal is not None:
            goals = [_door_arg(grid, args.goal)]
        elif grid.goal_door is not None:
            goals = [grid.goal_door]
        elif len(grid.doors) == 1:
            goals = [0]
        else:
            raise TaskError(f"--goal: world {grid.name!r} marks no goal door and has {len(grid.doors)}; give --goal DOOR or --all-doors")
        suffix = "_task2" if args.task2 else ""
        return [(f"door{k}{suffix}", ReachDoor(goal=k, avoid_other_doors=args.task2)) for k in goals]
    if args.task == "reach_tile":
        if not grid.tiles:
            raise TaskError(f"--task reach_tile: world {grid.name!r} has no goal tile ('*' in its map)")
        tile = args.tile if args.tile is not None else 0
        return [(f"tile{tile}", ReachTile(tile=tile))]
    if args.task in ("pick_object", "drop_object"):
        cls = PickObject if args.task == "pick_object" else DropObject
        if not grid.objects:
            raise TaskError(f"--task {args.task}: world {grid.name!r} has no objects")
        objs = range(len(grid.objects)) if args.all_objects else [args.object if args.object is not None else 0]
        return [(f"{args.task.split('_')[0]}{k}", cls(obj=k)) for k in objs]
    return [("clean", CleanRooms(colours=tuple(args.colours.split(",")) if args.colours else None))]


def _learn_one(grid: GridMap, label: str, task, args) -> dict:
    tic = time.perf_counter()
    world = GridWorld(grid, task, stochastic=args.stochastic)
    res = q_learning(world, steps=args.steps, seed=args.seed, gamma=args.gamma, stop_when_optimal=True)
    graph = policy_graph(world, res.q, gamma=args.gamma)
    graph.graph["converged"], graph.graph["value_gap"] = bool(res.optimal), float(res.value_gap)   # polhom abstract checks
    out = _inside(Path(args.out), f"{grid.name}_{label}{'_stochastic' if args.stochastic else ''}.json", "--out")
    save_policy(graph, out)
    return {"world": grid.name, "task": task.to_dict(), "stochastic": args.stochastic, "seed": args.seed,
            "states": world.n_states, "steps": res.steps, "seconds": round(res.seconds, 4),
            "total_seconds": round(time.perf_counter() - tic, 4), "value_gap": res.value_gap,
            "optimal": res.optimal, "tolerance": res.tol, "path": str(out)}


def _cmd_learn(args) -> int:
    grid = load_map(args.world)
    if args.jobs < 1:
        raise TaskError(f"--jobs: expected a positive number of processes, got {args.jobs}")
    tasks = _tasks_for(args, grid)
    if args.jobs > 1 and len(tasks) > 1:
        from joblib import Parallel, delayed
        results = Parallel(n_jobs=min(args.jobs, len(tasks)))(delayed(_learn_one)(grid, lab, t, args) for lab, t in tasks)
    else:
        results = [_learn_one(grid, lab, t, args) for lab, t in tasks]
    if args.json:
        print(json.dumps(results if len(results) > 1 else results[0], indent=1))
        return 0
    for r in results:
        flag = "optimal" if r["optimal"] else f"NOT optimal (tolerance {r['tolerance']})"
        print(f"{r['path']}: {r['states']} states, {r['steps']} steps in {r['seconds']:.2f} s, value gap {r['value_gap']:.3g} — {flag}")
    return 0


def _ints(text: str, what: str, n: tuple[int, ...]) -> list[int]:
    try:
        vals = [int(v) for v in text.split(",")]
    except ValueError:
        vals = []
    if len(vals) not in n:
        forms = " or ".join(("X,Y", "X,Y,O", "X,Y,O,FLOOR")[k - 2] for k in n)
        raise TaskError(f"{what}: expected {forms}, got {text!r}")
    return vals


def _default_world(grammar_name: str) -> str:
    return "e6_objects_four_rooms" if grammar_name == "object" else "e1_four_rooms"


def _fitted_space(grammar, world_name: str | None, goal: dict | None):
    from .features import FeatureSpace, load_grammar, observations
    from .policy import goal_binding

    g = load_grammar(grammar)
    grid = load_map(world_name or _default_world(g.name))
    world = GridWorld(grid, PickObject(obj=0) if g.name == "object" and grid.objects else None)
    goal = goal or goal_binding(world)
    obs = observations(world.attributes, goal)
    return g, world, obs, FeatureSpace(g).fit(obs)


def _cmd_features(args) -> int:
    x, y, o, *f = _ints(args.state, "--state", (3, 4))
    gx, gy, *gf = _ints(args.goal, "--goal", (2, 3))
    goal = {"x": gx, "y": gy, "floor": gf[0] if gf else 0}
    g, world, obs, space = _fitted_space(args.grammar, args.world, goal)
    s = world.state_id(x, y, o, f[0] if f else 0)
    row = space.transform(obs)[s]
    feats = [{"name": ft.name, "expression": str(ft.expr), "text": ft.text, "kind": ft.kind,
              "value": bool(v) if ft.kind == "boolean" else (int(v) if float(v).is_integer() else float(v))}
             for ft, v in zip(space.features_, row)]
    if args.json:
        print(json.dumps({"grammar": g.name, "world": world.grid.name, "state": [x, y, o] + f, "goal": goal,
                          "features": feats}, indent=1))
        return 0
    print(f"grammar {g.name}, world {world.grid.name}, state ({x}, {y}, {o}), goal ({gx}, {gy}): {len(feats)} features")
    width = max(len(ft["name"]) for ft in feats)
    for ft in feats:
        print(f"{ft['name']:<{width}}  = {str(ft['value']):>6}    {ft['text'] if ft['text'] != ft['name'] else ''}")
    return 0


def _cmd_grammar_check(args) -> int:
    g, world, obs, space = _fitted_space(args.file, args.world, None)
    report = {"grammar": g.name, "title": g.title, "source": g.source,
              "sorts": {s.name: s.kind for s in g.sorts.values()},
              "attributes": {a.name: {"sort": a.sort, "raw": list(a.raw)} for a in g.attributes.values()},
              "operators": {o.name: f"({', '.join(o.args)}) -> {o.result}" for o in g.operators.values()},
              "rules": {r.name: r.sort for r in g.rules.values()}, "features_from": g.features, "limits": g.limits,
              "names": list(g.names), "world": world.grid.name, "states": world.n_states,
              "candidates": space.n_candidates_, "dropped": space.dropped_, "features": len(space.features_)}
    if args.json:
        print(json.dumps(report, indent=1))
        return 0
    print(f"{g.source}: grammar {g.name} is valid")
    print(f"  sorts: {', '.join(f'{k} ({v})' for k, v in report['sorts'].items())}")
    print(f"  attributes: {', '.join(report['attributes'])}")
    print(f"  operators: {', '.join(f'{k}{v}' for k, v in report['operators'].items())}")
    print(f"  rules: {', '.join(report['rules'])}; features from {', '.join(g.features)}")
    print(f"  limits: {', '.join(f'{k} {v}' for k, v in g.limits.items())}")
    print(f"  on the {world.n_states} states of {world.grid.name}: {space.n_candidates_} distinct expressions, "
          f"{space.dropped_['duplicate']} duplicate and {space.dropped_['constant']} constant dropped, "
          f"{len(space.features_)} features")
    return 0


def _cmd_rules_induce(args) -> int:
    from .policy import load_policy
    from .rules import save_ruleset
    from .rules.actions import action_rules

    res = action_rules(load_policy(args.policy), grammar=args.grammar, seed=args.seed, dnf=args.dnf)
    save_ruleset(res.ruleset, args.out)
    report = res.report
    if args.json:
        print(json.dumps({"out": args.out, "features": res.features, "rules": report}, indent=1))
    else:
        for r in report:
            flag = "" if r["consistent"] or args.dnf else "  (one conjunction does not cover them all: --dnf writes the union of the tree's rules)"
            print(f"{r['id']} ({r['positives']} states): {r['rule']}{flag}")
        print(f"wrote {args.out}")
    return 0


def _cmd_rules_export(args) -> int:
    from ._io import read_json
    from .exceptions import SkillFormatError
    from .rules import export_ruleset, ruleset_from_json

    data = read_json(args.file, SkillFormatError)
    if isinstance(data, dict) and data.get("schema") == "polhom_logic.skill":   # a general policy: its rules
        data = data.get("rules")
        source = f"{args.file}: $.rules"
    else:
        source = args.file
    sys.stdout.write(export_ruleset(ruleset_from_json(data, source=source), args.format))
    return 0


def _cmd_abstract(args) -> int:
    from .abstraction import abstract_policies, save_skill, verify_homomorphism

    lattice = None
    if args.depth is not None and args.score == "utility":
        from .utility import abstract_lattice
        lattice = abstract_lattice(args.policies, grammar=args.grammar, epsilon=args.epsilon, seed=args.seed,
                                   trajectories=args.trajectories, depth=args.depth, max_states=args.max_states,
                                   allow_unconverged=args.allow_unconverged)
        general, res, seconds = lattice.general, lattice.searches["top"], lattice.seconds
    else:
        scorer = None
        if args.score == "utility":
            from .utility import UtilityGain, sample_tasks
            scorer = UtilityGain(sample_tasks(args.policies, args.trajectories, seed=args.seed))
        res = abstract_policies(args.policies, grammar=args.grammar, epsilon=args.epsilon, seed=args.seed,
                                max_states=args.max_states, scorer=scorer, allow_unconverged=args.allow_unconverged)
        general, seconds = res.general, res.seconds
    stem = Path(args.out).stem
    general.name = stem if re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}", stem) else ""
    save_skill(general, args.out)
    if args.regions:
        from .plots import save_region_plot
        save_region_plot(general, args.regions)
    rep = verify_homomorphism(general, args.policies, allow_unconverged=args.allow_unconverged)
    summary = {"out": args.out, "abstract_states": len(general.states), "seconds": round(seconds, 3),
               "score": "utility" if lattice is not None else args.score, "stopped": res.stopped,
               "maximal_subsets": res.maximal_subsets, "coverage": general.coverage(),
               "verified": rep.ok, "violations": rep.counts(), "rule_precision": rep.rule_precision,
               "unconverged": general.search.get("unconverged", [])}
    if lattice is not None:
        g = general.lattice()
        summary["lattice"] = [{"node": n, "level": d["level"], "policies": d["policies"], "abstract_states": d["abstract_states"],
                               "gain": d["gain"]} for n, d in g.nodes(data=True)]
        summary["lattice_dropped"] = lattice.dropped
    if args.json:
        print(json.dumps(summary, indent=1))
        return 0
    print(f"{args.out}: {len(general.states)} abstract states in {seconds:.2f} s; stopped: {res.stopped}")
    for c in summary["coverage"]:
        print(f"  {c['policy']}: {c['mapped']} of {c['live_states']} states covered ({100 * c['share']:.1f}%)")
    if res.maximal_subsets:
        print("  maximal subsets that could go on: " + "; ".join(", ".join(s) for s in res.maximal_subsets))
    for row in summary.get("lattice", [])[1:]:
        print(f"  lattice node {row['node']} (level {row['level']}): {row['abstract_states']} abstract states over "
              f"{', '.join(row['policies'])}; utility gain {row['gain']:.4f}")
    if summary.get("lattice_dropped"):
        print(f"  dropped by utility: {', '.join(summary['lattice_dropped'])}")
    if summary["unconverged"]:
        print(f"  WARNING: used policies that did not converge: {', '.join(summary['unconverged'])}")
    print(f"  verifier: {'no violation' if rep.ok else rep.counts()}; rule precision {rep.rule_precision:.3f}")
    return 0


def _cmd_verify(args) -> int:
    from .abstraction import load_skill, verify_homomorphism

    rep = verify_homomorphism(load_skill(args.skill), args.policies, epsilon=args.epsilon,
                              allow_unconverged=args.allow_unconverged)
    if args.json:
        print(json.dumps(rep.to_dict(), indent=1))
    else:
        for v in rep.violations:
            print(v)
        prec = "n/a" if rep.rule_precision is None else f"{rep.rule_precision:.3f}"
        print(f"{'OK' if rep.ok else 'VIOLATED'}: {rep.checked_states} mapped states checked, "
              f"violations {rep.counts()}, rule precision {prec} ({rep.precision_correct}/{rep.precision_total})")
        if rep.execution_precision is not None:
            print(f"lattice as options run it: options act as the policies at {rep.execution_precision:.1%} of the "
                  f"{rep.executed_total} states where it decides ({rep.executed_correct}/{rep.executed_total})")
    return 0 if rep.ok else 1


def _cmd_inspect(args) -> int:
    from .abstraction import load_skill
    from .abstraction.tables import abstract_state_table

    gp = load_skill(args.skill)
    if args.trajectory:
        from .features import graph_observations
        from .policy import load_policy, sample_trajectory
        graph = load_policy(args.trajectory)
        x, y, o, *f = _ints(args.start, "--start", (3, 4))
        start = next((s for s in graph.nodes if (graph.nodes[s]["x"], graph.nodes[s]["y"], graph.nodes[s]["o"],
                                                 graph.nodes[s]["floor"]) == (x, y, o, f[0] if f else 0)), None)
        if start is None:
            raise TaskError(f"--start: ({x}, {y}, {o}) is not a state of {args.trajectory}")
        traj = sample_trajectory(graph, seed=args.seed, start=start)
        path = [start] + [s2 for _, _, s2 in traj]
        obs = graph_observations(graph)
        labels = gp.abstract_states(obs)
        for s in path:
            n = graph.nodes[s]
            b = labels[s]
            rule = "" if b is None else str(gp.ruleset.rules[b])
            print(f"({n['x']}, {n['y']}, {n['o']})  {b or '-':>5}  {rule}")
        return 0
    if gp.levels and args.format == "text":
        g = gp.lattice()
        print(f"lattice of {len(g)} general policies (most general first):")
        for n, d in g.nodes(data=True):
            gain = "" if d["gain"] is None else f", utility gain {d['gain']:.4f}"
            print(f"  {'  ' * d['level']}{n} (level {d['level']}): {d['abstract_states']} abstract states "
                  f"({d['added']} its own) over {', '.join(d['policies'])}{gain}")
        print()
    print(abstract_state_table(gp if args.node is None else gp.node(args.node), args.format))
    return 0


def _cmd_import_minigrid(args) -> int:
    try:
        import gymnasium as gym
        import minigrid  # noqa: F401  (registers the MiniGrid envs)
    except ImportError:
        raise TaskError("import-minigrid: needs MiniGrid: pip install 'polhom_logic[minigrid]'") from None
    from ._io import atomic_write_text
    from .minigrid import minigrid_world

    if args.env_id not in gym.registry:
        known = sorted(k for k in gym.registry if k.startswith("MiniGrid-"))[:6]
        raise TaskError(f"ENV-ID: {args.env_id!r} is not a registered Gymnasium env (e.g. {', '.join(known)}, ...)")
    env = gym.make(args.env_id)
    env.reset(seed=args.seed)
    u = env.unwrapped
    m = minigrid_world(env, name=re.sub(r"[^A-Za-z0-9_.-]", "_", f"{args.env_id}_seed{args.seed}"))   # validated
    atomic_write_text(args.out, m.text)
    print(f"{args.out}: {m.width}x{m.height}, {len(m.doors)} doors, {len(m.objects)} objects "
          f"(agent at {tuple(int(v) for v in u.agent_pos)}, direction {int(u.agent_dir)})")
    return 0


def _size_arg(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d{1,4})\s*[x×X]\s*(\d{1,4})\s*", text)
    if not m:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT (e.g. 17x17), got {text!r}")
    return int(m.group(1)), int(m.group(2))


def _cmd_generate(args) -> int:
    from ._io import atomic_write_text
    from .domain.generate import generate_family, generate_map

    name = Path(args.out).stem if re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}", Path(args.out).stem) else None
    if args.family:
        given = [f"--{k}" for k in ("rooms", "size", "floors", "objects", "trash", "obstacles", "tiles")
                 if getattr(args, k) is not None]
        if given:
            raise TaskError(f"--family {args.family}: its parameters come from the family; drop {', '.join(given)}")
        m = generate_family(args.family, args.seed, name=name)
    else:
        m = generate_map(seed=args.seed, rooms=args.rooms or 4, size=args.size or (17, 17), floors=args.floors or 1,
                         objects=args.objects or 0, trash=args.trash or 0, obstacles=args.obstacles or 0.0,
                         tiles=args.tiles or 0, name=name)
    atomic_write_text(args.out, m.text)
    tiles = f", {len(m.tiles)} tiles" if m.tiles else ""
    print(f"{args.out}: {m.width}x{m.height}, {m.n_floors} floor(s), {len(m.doors)} doors, "
          f"{len({int(r) for r in m.rooms.flat if r >= 0})} rooms, {len(m.objects)} objects, {len(m.trash)} trash cans{tiles}")
    return 0


def _cmd_lifelong(args) -> int:
    from .experiments.lifelong import load_curriculum, run_lifelong, shipped_curriculum

    c = shipped_curriculum(args.curriculum) if not args.curriculum.endswith(".toml") else load_curriculum(args.curriculum)
    r = run_lifelong(c, args.store, args.out, world_shift=args.world_shift, progress=not args.json)
    if args.json:
        print(json.dumps({k: v for k, v in r.items() if k != "tasks"}, indent=1))
        return 0
    print(f"{r['tasks_done']} tasks: cumulative steps to 90% {r['cumulative_steps_to_90']:,} with memory, "
          f"{r['cumulative_steps_to_90_no_memory']:,} without (ratio {r['ratio']:.3f}); store {r['store']}; "
          f"{args.out}/results.json and results.md")
    return 0


def _cmd_hierarchy(args) -> int:
    from .experiments.hierarchy import run_hierarchy

    r = run_hierarchy(args.out, runs=args.runs, seed=args.seed, jobs=args.jobs, steps=args.steps, slack=args.slack,
                      first_skill=args.first_skill, progress=not args.no_progress)
    if args.json:
        print(json.dumps({k: r[k] for k in ("second_level", "worlds", "seconds")}, indent=1, default=str))
        return 0
    sys.stdout.write((Path(args.out) / "results.md").read_text())
    return 0


def _cmd_chores(args) -> int:
    from .experiments.chores import FIRST_SKILLS, run_chores

    first = None
    if args.first_skills:
        first = {n: str(Path(args.first_skills) / f"{n}.json") for n, _, _ in FIRST_SKILLS}
        missing = [f for f in first.values() if not Path(f).is_file()]
        if missing:
            raise ParameterError(f"--first-skills: expected {', '.join(Path(f).name for f in first.values())} "
                                 f"in {args.first_skills}, missing {Path(missing[0]).name}")
    r = run_chores(args.out, runs=args.runs, seed=args.seed, jobs=args.jobs, steps=args.steps, slack=args.slack,
                   first_skills=first, progress=not args.no_progress)
    if args.json:
        print(json.dumps({k: r[k] for k in ("second_level", "worlds", "seconds")}, indent=1, default=str))
        return 0
    sys.stdout.write((Path(args.out) / "results.md").read_text())
    return 0


def _cmd_reuse(args) -> int:
    from .experiments.reuse import reuse_skill

    conds = tuple(args.conditions.split(",")) if args.conditions else ("primitive", "general", "general_bound")
    r = reuse_skill(args.skill, args.map, args.out, goal=args.goal, stochastic=args.stochastic, runs=args.runs,
                    seed=args.seed, jobs=args.jobs, steps=args.steps, conditions=conds, progress=not args.no_progress,
                    q_init=args.q_init)
    if args.json:
        print(json.dumps(r["worlds"], indent=1, default=str))
        return 0
    sys.stdout.write((Path(args.out) / "results.md").read_text())
    return 0


def _cmd_skills(args) -> int:
    from .memory import SkillStore

    store = SkillStore(args.store, create=args.skills_command == "add")
    if args.skills_command == "choose":
        from .utility import choose_action_set
        aset = choose_action_set(store, args.policies, trajectories=args.trajectories, seed=args.seed, boost=args.boost)
        if args.json:
            print(json.dumps(aset.to_dict(), indent=1))
            return 0
        print(f"action set for {len(aset.history)} tasks: primitive actions"
              + "".join(f" + {n}" for n in aset.chosen) + f"  (utility {aset.utility.value:.4f} ± {aset.utility.stderr:.4f})")
        for n in aset.chosen:
            print(f"  {n:<20} incremental utility {aset.gains[n]:+.4f}  exploration weight {aset.weights[n]:.3f}")
        for n, g in aset.rejected.items():
            print(f"  {n:<20} left out: incremental utility {g:+.4f}")
        return 0
    if args.skills_command == "check":
        report = store.check(repair=args.repair)
        if args.json:
            print(json.dumps({**report, "repaired": args.repair}, indent=1))
        else:
            for kind, paths in report.items():
                for p in paths:
                    fixed = " (deleted)" if args.repair and kind in ("orphans", "temporary") else ""
                    print(f"{kind[:-1] if kind.endswith('s') else kind}: {p}{fixed}")
            if not any(report.values()):
                print(f"{args.store}: {len(store.names())} skills, nothing to repair")
        return 1 if report["missing"] or report["mismatched"] else 0
    if args.skills_command == "add":
        name = args.name or Path(args.skill).stem
        store.add(name, args.skill, replace=args.replace)
        print(f"{args.store}: added {name}")
    elif args.skills_command == "remove":
        store.remove(args.name)
        print(f"{args.store}: removed {args.name}")
    elif args.skills_command == "show":
        gp = store.load(args.name)
        info = store.info(args.name)
        if args.json:
            print(json.dumps({"name": args.name, **info, "states": [
                {"id": b.id, "action": b.action, "rule": str(gp.ruleset.rules[b.id])} for b in gp.states]}, indent=1))
        else:
            print(f"{args.name}: {info['abstract_states']} abstract states, grammar {info['grammar']}, "
                  f"epsilon {info['epsilon']}, from {', '.join(info['policies'])}")
            for b in gp.states:
                print(f"{b.id:>5}  {b.action or 'goal':<10}  {gp.ruleset.rules[b.id]}")
    elif args.skills_command == "concepts":
        concepts = store.concepts()
        if args.json:
            print(json.dumps(concepts, indent=1))
        else:
            for name, c in concepts.items():
                skills = sorted({u[0] for u in c["used_by"]})
                print(f"{name:<14} {c['kind']:<8} used {len(c['used_by'])}x in {', '.join(skills)}    {c['text']}")
    else:
        rows = [{"name": n, **store.info(n)} for n in store.names()]
        if args.json:
            print(json.dumps(rows, indent=1))
        else:
            for r in rows:
                print(f"{r['name']:<20} {r['abstract_states']:>4} abstract states  grammar {r['grammar']}  "
                      f"epsilon {r['epsilon']}  from {len(r['policies'])} policies")
    return 0


def _cmd_run(args) -> int:
    from .experiments import run_clean, run_reuse, run_task_types
    from .experiments.common import check_jobs

    check = check_jobs(args.jobs)
    where = dict(jobs=check, backend=args.backend, scheduler=args.scheduler, progress=not args.no_progress)
    given = {k: getattr(args, k) for k in ("runs", "seed", "steps", "source", "q_init") if getattr(args, k) is not None}
    settings: dict = {}
    if args.config is not None:
        from .experiments.config import load_config
        name, settings = load_config(args.config)
        if args.experiment is not None and args.experiment != name:
            raise TaskError(f"--config: {args.config} describes {name}, not {args.experiment}")
        args.experiment = name
    elif args.experiment is None:
        raise TaskError("run: expected an experiment (E1-E6) or --config FILE")
    settings.update(given)                      # flags given on the command line win over the file
    if args.experiment in ("E4", "E5"):
        if "q_init" in given:
            raise TaskError(f"--q-init: {args.experiment} learns no new task (it is for E1-E3 and E6)")
        settings.pop("runs", None), settings.pop("steps", None)
    if args.experiment in ("E1", "E2", "E3", "E6"):
        if args.experiment in ("E1", "E2"):
            r = run_reuse(args.out, stochastic=args.experiment == "E2", **settings, **where)
        else:
            r = run_clean(args.out, experiment=args.experiment, **settings, **where)
        if args.json:
            print(json.dumps({k: r[k] for k in ("experiment", "runs", "worlds", "seconds")}, indent=1))
            return 0
        print(f"{r['experiment']}: {args.out}/results.json, results.md and curves_*.png in {r['seconds']['total']:.1f} s")
        print((Path(args.out) / "results.md").read_text().split("\n\n", 3)[-1].rstrip())
        return 0
    if args.experiment in ("E4", "E5"):
        r = run_task_types(args.out, stochastic=args.experiment == "E5", **settings, **where)
        if args.json:
            print(json.dumps({k: r[k] for k in ("experiment", "utility_single", "utility_split", "chosen", "task_types",
                                                "task_types_match", "split_beats_single", "seconds")}, indent=1))
            return 0
        print(f"{r['experiment']}: {args.out}/results.json in {r['seconds']['total']:.1f} s")
        for c in r["candidates"]:
            print(f"  U({{{', '.join(c['set'])}}}) = {c['utility']:.4f} ± {c['stderr']:.4f}")
        for name, t in zip(r["chosen"], r["task_types"]):
            print(f"  task type {name}: {', '.join(t)}")
        print(f"  task types are Task 1 / Task 2: {r['task_types_match']}; split beats GP1: {r['split_beats_single']}")
        return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``polhom`` command's argument parser (one sub-command per pipeline stage and experiment).

    Returns
    -------
    argparse.ArgumentParser

    Examples
    --------
    >>> args = build_parser().parse_args(["reuse", "skill.json", "my.map", "--goal", "2", "--out", "out"])
    >>> args.command, args.goal, args.runs
    ('reuse', 2, 30)
    """
    from . import __version__

    p = _Parser(prog="polhom", description="Policy homomorphism with readable rules.")
    p.add_argument("--version", action="version", version=f"polhom_logic {__version__}")
    loud = p.add_mutually_exclusive_group()
    loud.add_argument("-v", "--verbose", action="store_true", help="report each stage's progress on stderr")
    loud.add_argument("-q", "--quiet", action="store_true", help="no progress bars, and only errors on stderr")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("worlds", help="list the built-in worlds")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_worlds)

    s = sub.add_parser("show", help="print a world's map with its doors and objects numbered")
    s.add_argument("world", help="built-in world name or .map file")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_show)

    s = sub.add_parser("learn", help="learn situation-specific policies by Q-learning and write their graphs")
    s.add_argument("world", help="built-in world name or .map file")
    s.add_argument("--task", choices=["reach_door", "reach_tile", "pick_object", "drop_object", "clean_rooms"], default="reach_door")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--goal", help="goal door: index or X,Y (default: the map's marked goal door)")
    g.add_argument("--all-doors", action="store_true", help="one policy per door")
    s.add_argument("--task2", action="store_true", help="Task 2: keep away from the goal room's other doors")
    s.add_argument("--object", type=_int_in(0, 10**6, "an object index"), help="object index for pick_object / drop_object")
    s.add_argument("--tile", type=_int_in(0, 10**6, "a goal tile index"), help="goal tile index for reach_tile (default 0)")
    s.add_argument("--all-objects", action="store_true", help="one policy per object")
    s.add_argument("--colours", help="clean_rooms: comma-separated colours to clean (default all)")
    s.add_argument("--stochastic", action="store_true", help="80/20 dynamics (thesis Section 7.1)")
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--steps", type=STEPS, default=10_000_000, help="budget of primitive steps (stops early once optimal)")
    s.add_argument("--gamma", type=_float_in(0, 1, "a discount", open_lo=True, open_hi=True), default=0.99)
    s.add_argument("--jobs", type=_int_in(1, MAX_JOBS, "a number of processes"), default=1, help="processes for several policies (results do not depend on it)")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_learn)

    s = sub.add_parser("features", help="print every feature's name, expression and value at one state")
    s.add_argument("--grammar", default="door", help="shipped grammar name or .grammar file (default: door)")
    s.add_argument("--world", help="world whose states the features are fitted on (default: by grammar)")
    s.add_argument("--state", required=True, help="X,Y,O or X,Y,O,FLOOR")
    s.add_argument("--goal", required=True, help="GX,GY or GX,GY,FLOOR: the goal binding G")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_features)

    s = sub.add_parser("grammar", help="grammar tools")
    gsub = s.add_subparsers(dest="grammar_command", required=True)
    c = gsub.add_parser("check", help="report a grammar's errors, or its sorts, operators and feature count")
    c.add_argument("file", help="a .grammar file or a shipped grammar name")
    c.add_argument("--world", help="world whose states the features are counted on (default: by grammar)")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=_cmd_grammar_check)

    s = sub.add_parser("rules", help="rule tools")
    rsub = s.add_subparsers(dest="rules_command", required=True)
    c = rsub.add_parser("export", help="print a rules file as text, markdown, latex, python, sql, sympy or json")
    c.add_argument("file", help="a rules JSON file, or a skill file (its abstract states' rules)")
    c.add_argument("--format", default="text", choices=list(FORMATS))
    c.set_defaults(func=_cmd_rules_export)
    c = rsub.add_parser("induce", help="for each action, the rule of the states where a policy takes only that action")
    c.add_argument("policy", help="a policy JSON file (from polhom learn)")
    c.add_argument("--grammar", default="door")
    c.add_argument("--seed", type=SEED, default=0)
    c.add_argument("--dnf", action="store_true", help="write the union of the tree's rules where one conjunction is not enough")
    c.add_argument("--out", required=True, help="rules JSON file to write")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=_cmd_rules_induce)

    s = sub.add_parser("abstract", help="abstract a general policy from situation-specific policies")
    s.add_argument("policies", nargs="+", help="policy JSON files")
    s.add_argument("--grammar", default="door")
    s.add_argument("--epsilon", type=_float_in(0, 1, "an approximation bound", open_hi=True), default=0.0, help="0: partial homomorphism; > 0: approximate")
    s.add_argument("--max-states", type=_int_in(1, MAX_COUNT, "a number of abstract states"), help="stop after this many abstract states")
    s.add_argument("--score", choices=["utility", "coverage"], default="utility",
                   help="score extensions by utility gain (thesis Chapter 4 and Section 6.3, default) or by states covered "
                        "(faster; one general policy, no lattice: its nodes are kept by utility)")
    s.add_argument("--trajectories", type=_int_in(1, MAX_COUNT, "a number of trajectories"), help="trajectories per policy for the utility (default: one per state)")
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--out", required=True, help="skill JSON file to write")
    s.add_argument("--regions", help="also write a PNG of the covered states on each map (needs matplotlib)")
    s.add_argument("--depth", type=_int_in(0, 8, "a number of lattice levels"), default=1,
                   help="levels of maximal subsets in the generalisation lattice below the top (default 1); "
                        "each policy alone is the lowest level")
    s.add_argument("--no-lattice", dest="depth", action="store_const", const=None,
                   help="one general policy, no lattice (then --score applies)")
    s.add_argument("--allow-unconverged", action="store_true",
                   help="use policies their learner recorded as not converged (flagged in the skill)")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_abstract)

    s = sub.add_parser("verify", help="check a general policy against base policies (exit 1 on any violation)")
    s.add_argument("skill")
    s.add_argument("policies", nargs="+")
    s.add_argument("--epsilon", type=_float_in(0, 1, "an approximation bound", open_hi=True), help="default: the skill's own epsilon")
    s.add_argument("--allow-unconverged", action="store_true", help="check policies their learner recorded as not converged")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_verify)

    s = sub.add_parser("inspect", help="print a general policy's abstract states (as the thesis' Table 7.1)")
    s.add_argument("skill")
    s.add_argument("--format", default="text", choices=["text", "markdown", "latex", "json"])
    s.add_argument("--trajectory", help="a policy file: follow one of its trajectories and show its abstract states")
    s.add_argument("--start", default="6,5,0", help="X,Y,O start of the trajectory")
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--node", help="the abstract states of one lattice node (e.g. n3) as a general policy of its own")
    s.set_defaults(func=_cmd_inspect)

    s = sub.add_parser("import-minigrid", help="convert a MiniGrid env's grid (after reset with --seed) into a .map file")
    s.add_argument("env_id", metavar="ENV-ID", help="e.g. MiniGrid-MultiRoom-N4-S5-v0")
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--out", required=True, help="the .map file to write")
    s.set_defaults(func=_cmd_import_minigrid)

    s = sub.add_parser("generate", help="write a seeded random world (rooms joined by doors) as a .map file")
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--rooms", type=_int_in(1, 1000, "a number of rooms"), help="rooms per floor (default 4)")
    s.add_argument("--size", type=_size_arg, help="WIDTHxHEIGHT of each floor, walls included (default 17x17)")
    s.add_argument("--floors", type=_int_in(1, 8, "a number of floors"), help="floors joined by stairways (default 1)")
    s.add_argument("--objects", type=_int_in(0, 1000, "a number of objects"), help="objects to place (default 0)")
    s.add_argument("--trash", type=_int_in(0, 100, "a number of trash cans"), help="trash cans to place (default 0)")
    s.add_argument("--obstacles", type=_float_in(0, 0.5, "a share of cells", open_hi=True),
                   help="share of room cells that become obstacles (default 0)")
    s.add_argument("--tiles", type=_int_in(0, 100, "a number of goal tiles"), help="goal tiles (*) to place (default 0)")
    s.add_argument("--family", choices=sorted(FAMILIES), help="draw every parameter from a family instead")
    s.add_argument("--out", required=True, help="the .map file to write")
    s.set_defaults(func=_cmd_generate)

    s = sub.add_parser("lifelong", help="the lifelong agent: a curriculum of tasks, a skill store that grows and prunes itself")
    s.add_argument("curriculum", metavar="CURRICULUM", help="a curriculum .toml file, or a shipped one: 'default', 'household', 'tower' or 'tower_floors'")
    s.add_argument("--store", required=True, help="the skill store's folder (made if missing)")
    s.add_argument("--out", required=True, help="output folder; rerun the same command to resume a stopped run")
    s.add_argument("--world-shift", type=SEED, default=0, help="added to every generated world's seed")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_lifelong)

    s = sub.add_parser("hierarchy", help="skills over skills: abstract a second-level REACH DOOR skill over door skills "
                                         "in generated houses and measure its reuse in unseen ones")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--runs", type=_int_in(1, MAX_RUNS, "a number of runs"), default=30, help="learning runs per condition")
    s.add_argument("--steps", type=STEPS, default=150_000, help="primitive steps per run (default 150,000)")
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--jobs", type=_int_in(1, MAX_JOBS, "a number of processes"), default=1)
    s.add_argument("--slack", type=_float_in(0, 1e6, "a value"), default=10.0,
                   help="value a door skill may give up to be chosen in the SMDP policies (reward units; a step costs 0.25)")
    s.add_argument("--first-skill", help="a first-level REACH DOOR skill file (default: abstracted from E1 and four generated worlds)")
    s.add_argument("--no-progress", action="store_true")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_hierarchy)

    s = sub.add_parser("chores", help="skills over skills: abstract a second-level CLEAN ROOMS skill over door, stairway, "
                                      "PICK and DROP skills in two-floor houses and measure its reuse in unseen three-floor ones")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--runs", type=_int_in(1, MAX_RUNS, "a number of runs"), default=30, help="learning runs per condition")
    s.add_argument("--steps", type=STEPS, default=4_000_000, help="primitive steps per run (default 4,000,000)")
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--jobs", type=_int_in(1, MAX_JOBS, "a number of processes"), default=1)
    s.add_argument("--slack", type=_float_in(0, 1e6, "a value"), default=10.0,
                   help="value a skill may give up to be chosen in the SMDP policies (reward units; a step costs 0.25)")
    s.add_argument("--first-skills", metavar="DIR",
                   help="a folder with the first-level skill files reach_door.json, climb.json, pick_object.json, "
                        "drop_object.json (e.g. an earlier run's first/; default: abstracted here)")
    s.add_argument("--no-progress", action="store_true")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_chores)

    s = sub.add_parser("reuse", help="learn a door of your own map with a stored skill as options, against primitive actions only")
    s.add_argument("skill", help="a skill JSON file (from polhom abstract or polhom run)")
    s.add_argument("map", help="a .map file or a built-in world name")
    s.add_argument("--goal", type=_int_in(0, 255, "a door number"), help="the door to reach (default: the map's goal door, else 0)")
    s.add_argument("--stochastic", action="store_true", help="the 80/20 dynamics")
    s.add_argument("--runs", type=_int_in(1, MAX_RUNS, "a number of runs"), default=30)
    s.add_argument("--steps", type=STEPS, help="primitive steps per run (default 150,000; 400,000 stochastic)")
    s.add_argument("--q-init", type=Q_INIT, default=0.0, help=Q_INIT_HELP)
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--jobs", type=_int_in(1, MAX_JOBS, "a number of processes"), default=1)
    s.add_argument("--conditions", help="comma-separated, of primitive, general (an option per door), general_bound "
                   "(the goal door's option only); default all three")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--no-progress", action="store_true")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_reuse)

    s = sub.add_parser("skills", help="the skills and concepts memory: a store of general policies")
    ksub = s.add_subparsers(dest="skills_command", required=True)
    for cmd, helptext in (("list", "the stored skills"), ("show", "one skill's abstract states"),
                          ("add", "store a skill file (creates the store)"), ("remove", "forget a skill"),
                          ("concepts", "the features the stored rules use, and where"),
                          ("check", "report (and with --repair delete) orphan and temporary files; exit 1 on missing or altered skills"),
                          ("choose", "choose the options for a new task by incremental utility over a history of tasks")):
        c = ksub.add_parser(cmd, help=helptext)
        c.add_argument("store", help="the store's folder")
        if cmd == "add":
            c.add_argument("skill", help="a skill JSON file (from polhom abstract)")
            c.add_argument("--name", help="name in the store (default: the file's stem)")
            c.add_argument("--replace", action="store_true")
        if cmd in ("show", "remove"):
            c.add_argument("name")
        if cmd == "check":
            c.add_argument("--repair", action="store_true", help="delete orphan and temporary files")
        if cmd == "choose":
            c.add_argument("policies", nargs="+", help="policy files of the tasks met so far")
            c.add_argument("--trajectories", type=_int_in(1, MAX_COUNT, "a number of trajectories"), default=1000, help="trajectories sampled per task")
            c.add_argument("--seed", type=SEED, default=0)
            c.add_argument("--boost", type=_float_in(1, 1000, "an exploration weight"), default=2.0, help="exploration weight of the best option")
        c.add_argument("--json", action="store_true")
        c.set_defaults(func=_cmd_skills)

    s = sub.add_parser("run", help="run one of the thesis' experiments (thesis Chapter 7) into an output folder")
    s.add_argument("experiment", nargs="?", choices=["E1", "E2", "E3", "E4", "E5", "E6"], type=str.upper,
                   help="E1/E2: REACH DOOR reused in novel worlds (deterministic/stochastic); E3: clean rooms with "
                        "REACH DOOR; E4/E5: task types (deterministic/stochastic); E6: clean rooms on two floors")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--config", metavar="FILE.toml", help="the experiment and its settings from a TOML file "
                   "(worlds, grammar, epsilon, budgets, conditions, runs; see docs/reuse.md); flags given here win")
    s.add_argument("--runs", type=_int_in(1, MAX_RUNS, "a number of runs"), help="learning runs per condition (E1-E3, E6; default 30)")
    s.add_argument("--steps", type=STEPS, help="primitive steps per learning run (default: per experiment)")
    s.add_argument("--q-init", type=Q_INIT, help=Q_INIT_HELP + " (E1-E3, E6)")
    s.add_argument("--seed", type=SEED, help="default 0")
    s.add_argument("--jobs", type=_int_in(1, MAX_JOBS, "a number of processes"), default=1, help="processes (results do not depend on it)")
    s.add_argument("--backend", choices=["loky", "dask", "ray"], default="loky",
                   help="where the runs go: joblib's process pool (default), a Dask cluster, a Ray cluster")
    s.add_argument("--scheduler", metavar="ADDRESS",
                   help="the Dask scheduler or Ray cluster to connect to (default: a local one for this run)")
    s.add_argument("--source", choices=["learned", "optimal"],
                   help="base policies by Q-learning (default) or value iteration")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_run)
    return p


class _StderrHandler(logging.StreamHandler):
    """Writes to whatever ``sys.stderr`` is when a record comes (not the stream of the first call)."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):
        pass


def _configure_logging(args) -> None:
    """The library logs through ``polhom_logic.*`` loggers; the CLI shows them on stderr (warnings by default)."""
    level = logging.INFO if args.verbose else logging.ERROR if args.quiet else logging.WARNING
    logger = logging.getLogger("polhom_logic")
    logger.setLevel(level)
    if not any(isinstance(h, _StderrHandler) for h in logger.handlers):
        handler = _StderrHandler()
        handler.setFormatter(logging.Formatter("polhom: %(message)s"))
        logger.addHandler(handler)
    if args.quiet and hasattr(args, "no_progress"):
        args.no_progress = True


def _one_line(exc: BaseException) -> str:
    text = str(exc)
    return text if "\n" not in text and "\r" not in text else " ".join(text.split())


def main(argv: list[str] | None = None) -> int:
    """Run the ``polhom`` command; bad input ends with a one-line error naming what was wrong.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 on success, 1 when a check fails (``verify``, ``skills check``),
        2 on bad input.

    Examples
    --------
    >>> main(["worlds"]) == 0  # doctest: +ELLIPSIS
    e1_four_rooms ...
    True
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:       # --help, --version, or a bad argument (reported on one line)
        return int(exc.code or 0)
    _configure_logging(args)
    try:
        return args.func(args)
    except PolhomError as exc:
        print(f"polhom: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:            # the file system said no: name the file, never a traceback
        where = exc.filename if exc.filename is not None else ""
        print(f"polhom: error: {where}{': ' if where else ''}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into head & co.
        sys.stderr.close()
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
