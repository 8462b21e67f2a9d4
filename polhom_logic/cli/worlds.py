"""``polhom worlds``, ``show``, ``generate``, ``import-minigrid`` and ``learn``: worlds and the policies learned in them.
"""

from __future__ import annotations

import json
import re
import time
from pathlib import Path

from .._text import counted
from ..domain import GridWorld, list_worlds, load_map
from ..domain.grid.gridmap import Cell
from ..domain.grid.maps import GridMap
from ..exceptions import TaskError
from ..policy import learn_policy, save_policy
from .arguments import _door_arg, _inside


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
    legend = ["0-9 doors (then A-Z)", "a-z objects" if objects else "", "T trash can" if trash else "",
              "* goal tile" if tiles else "", "^ v stairways up/down" if m.n_floors > 1 else "",
              "X obstacle" if (m.cells == Cell.OBSTACLE).any() else "", "# wall"]
    print("legend: " + ", ".join(x for x in legend if x))
    for d in doors:
        print(f"door {d['index']}: ({d['x']}, {d['y']}) floor {d['floor']}{'  [goal]' if d['goal'] else ''}")
    for o in objects:
        print(f"object {o['index']} ({'abcdefghijklmnopqrstuvwxyz'[o['index'] % 26]}): ({o['x']}, {o['y']}) "
              f"floor {o['floor']} {o['colour']}")
    for t in trash:
        print(f"trash can: ({t['x']}, {t['y']}) floor {t['floor']} {t['colour']}")
    for t in tiles:
        print(f"goal tile {t['index']}: ({t['x']}, {t['y']}) floor {t['floor']}")
    return 0


def _tasks_for(args, grid: GridMap) -> list:
    """The tasks ``polhom learn`` means by its flags (the library chooses the default goal)."""
    from ..domain.grid.tasks import grid_tasks
    return grid_tasks(grid, args.task, goal=None if args.goal is None else _door_arg(args.goal),
                      all_doors=args.all_doors, avoid_other_doors=args.task2, tile=args.tile, obj=args.object,
                      all_objects=args.all_objects, colours=args.colours.split(",") if args.colours else None)


def _cmd_learn(args) -> int:
    from ..experiments.common import parallel_map
    if args.world.startswith("gym:"):
        jobs = _gym_tasks(args)
    else:
        for flag in ("actions", "blocked"):
            if getattr(args, flag):
                raise TaskError(f"--{flag}: only for a Gymnasium environment (gym:ENV-ID), not the map {args.world!r}")
        grid = load_map(args.world)
        worlds = [GridWorld(grid, task, stochastic=args.stochastic) for task in _tasks_for(args, grid)]
        jobs = [(w, w.policy_id) for w in worlds]
    results = list(parallel_map(_learn_one, [(w, name, args.seed, args.steps, args.gamma, args.out) for w, name in jobs],
                                jobs=args.jobs))
    if args.json:
        print(json.dumps(results if len(results) > 1 else results[0], indent=1))
        return 0
    for r in results:
        flag = (f"≤ tolerance {r['tolerance']:.3g}: optimal" if r["optimal"]
                else f"> tolerance {r['tolerance']:.3g}: NOT optimal")
        print(f"{r['path']}: {r['states']} states, {r['steps']:,} steps in {r['seconds']:.2f} s, "
              f"value gap {r['value_gap']:.3g} {flag}")
    return 0


def _gym_tasks(args) -> list:
    """``polhom learn gym:ENV-ID``: one task per goal binding of ``--goal``."""
    from ..domain.mdp import parse_binding
    from ..domain.gymnasium import gymnasium_mdp
    if args.stochastic:
        raise TaskError("--stochastic: a Gymnasium environment brings its own dynamics (e.g. FrozenLake-v1 slips)")
    mdp = gymnasium_mdp(args.world, actions=args.actions.split(",") if args.actions else None, blocked=args.blocked)
    if not args.goal:
        raise TaskError(f"--goal: expected a goal binding NAME=VALUE[,NAME=VALUE] for {args.world} "
                        f"(its attributes: {', '.join(mdp.attributes)}), e.g. --goal "
                        + ",".join(f"{k}={int(v[0])}" for k, v in list(mdp.attributes.items())[:2]))
    base = re.sub(r"[^A-Za-z0-9_.-]", "_", args.world[4:])
    out = []
    for text in args.goal.split(";"):
        goal = parse_binding(text)
        label = "_".join(f"{k}{v}" for k, v in goal.items())
        out.append((mdp.with_goal(goal, name=f"{base}_{label}"), f"{base}_{label}"))
    return out


def _learn_one(world, name: str, seed: int, steps: int, gamma: float, folder: str) -> dict:
    tic = time.perf_counter()
    graph, info = learn_policy(world, seed=seed, steps=steps, gamma=gamma, policy_id=name)
    out = _inside(Path(folder), f"{name}.json", "--out")
    save_policy(graph, out)
    task = world.task.to_dict() if hasattr(world, "task") else {"kind": "reach", "goal": dict(world.goal)}
    return {"world": world.name, "task": task, "stochastic": world.stochastic, "seed": seed,
            "states": world.n_states, "steps": info["steps"], "seconds": round(info["seconds"], 4),
            "total_seconds": round(time.perf_counter() - tic, 4), "value_gap": info["value_gap"],
            "optimal": info["optimal"], "tolerance": info["tolerance"], "path": str(out)}


def _cmd_import_minigrid(args) -> int:
    try:
        import gymnasium as gym
        import minigrid  # noqa: F401  (registers the MiniGrid envs)
    except ImportError:
        raise TaskError("import-minigrid: needs MiniGrid: pip install 'polhom_logic[minigrid]'") from None
    from .._io import atomic_write_text
    from ..envs.minigrid import minigrid_world

    if args.env_id not in gym.registry:
        known = sorted(k for k in gym.registry if k.startswith("MiniGrid-"))[:6]
        raise TaskError(f"ENV-ID: {args.env_id!r} is not a registered Gymnasium env (e.g. {', '.join(known)}, ...)")
    env = gym.make(args.env_id)
    env.reset(seed=args.seed)
    u = env.unwrapped
    m = minigrid_world(env, name=re.sub(r"[^A-Za-z0-9_.-]", "_", f"{args.env_id}_seed{args.seed}"))   # validated
    atomic_write_text(args.out, m.text)
    print(f"{args.out}: {m.width}x{m.height}, {counted(len(m.doors), 'door')}, {counted(len(m.objects), 'object')} "
          f"(agent at {tuple(int(v) for v in u.agent_pos)}, direction {int(u.agent_dir)})")
    return 0


def _cmd_generate(args) -> int:
    from .._io import atomic_write_text
    from ..domain.grid.generate import generate_family, generate_map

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
    tiles = f", {counted(len(m.tiles), 'tile')}" if m.tiles else ""
    rooms = len({int(r) for r in m.rooms.flat if r >= 0})
    print(f"{args.out}: {m.width}x{m.height}, {counted(m.n_floors, 'floor')}, {counted(len(m.doors), 'door')}, "
          f"{counted(rooms, 'room')}, {counted(len(m.objects), 'object')}, {counted(len(m.trash), 'trash can')}{tiles}")
    return 0
