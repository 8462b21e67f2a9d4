"""The lifelong agent: task after task, a memory of skills that grows by abstraction and prunes itself.

The thesis frames its method for a life-long learning agent (Chapters 1, 6 and 8). For each
task of a curriculum (a world, a task kind and its goal binding) the agent

1. chooses its action set from the store by incremental utility over its recent history
   (:func:`~polhom_logic.utility.choose_action_set`; thesis Chapter 5, action-set control),
2. learns the task by SMDP Q-learning with those skills as options, beside a learner
   without memory (primitive actions only, the same seed and settings), and records each
   one's primitive steps to 90% of the optimal return,
3. learns the task's situation-specific policy to convergence (Q-learning, as ``polhom
   learn``) and keeps it in its history,
4. every ``abstract_every`` tasks of a kind, abstracts the kind's last ``window`` policies
   into a general policy (the thesis' search) and stores it when its incremental utility
   over the recent history exceeds ``keep_above``,
5. retires stored skills whose utility over the recent history has fallen below
   ``retire_below`` — the incremental utility a skill adds to the rest of the store
   (``U(D) − U(D \\ {π})``, thesis Chapter 5), worst first, so a skill superseded by a
   newer, more general one goes even though it would still help on its own.

It is resumable: after each task the store (written atomically by
:class:`~polhom_logic.memory.SkillStore`) and a checkpoint are on disk, every random
choice comes from the curriculum's seed and the task's index, so a run killed at any
point and restarted with the same command ends with the same store and results as one
that was never stopped. ``polhom lifelong CURRICULUM.toml --store DIR --out DIR`` runs it.

The curriculum file is read by :mod:`polhom_logic.experiments.curriculum`.

A ``clean_rooms`` task (thesis Chapter 7) puts every object of its world into a trash can.
It is learned with the store's skills as options like any other task — a door skill gives
one option per door, a PICK OBJECT skill one per object, a DROP OBJECT skill one per trash
can — and its policy joins the history. Its kind has no first-level grammar; with
``second_level = true`` (the default) it is abstracted one level up instead, as the
thesis' future work asks (Chapter 8: skills over skills):

* the task also records its **policy over skills**: the SMDP policy graph of the world over
  its own optimal first-level options, named by roles against each state's subgoal
  (:func:`~polhom_logic.reuse.chores.chore_policy_graph`, as ``polhom chores`` builds them);
* every ``abstract_every`` cleaning tasks their last ``window`` such graphs are abstracted
  with the ``chores`` grammar; the result is stored only when the verifier passes on those
  graphs and its incremental utility over the other second-level skills exceeds
  ``keep_above``, and it is retired like any skill, against the skills of its own level;
* a later cleaning task is offered each stored second-level skill as one option
  (:func:`~polhom_logic.reuse.chores.chore_skill_option`, call and return, weight
  :data:`SECOND_WEIGHT`), calling for each kind the world needs the stored first-level skill
  the action set chose (else the newest of that kind). The skills it calls join the action
  set beside the chosen first-level options, so where none of its rules holds the agent
  still has them; a third learner with that action set but no second level measures what
  the second level adds.
"""

from __future__ import annotations

import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .._text import steps_text
from .._io import atomic_write_json, atomic_write_text, read_json
from ..abstraction import abstract_policies, save_skill, verify_homomorphism
from ..domain import CleanRooms, DropObject, GridWorld, PickObject, ReachDoor, ReachTile, load_map
from ..domain.grid.generate import generate_family
from ..exceptions import NoHomomorphism, ParameterError
from ..learning import q_learning, value_iteration
from ..memory import SkillStore
from ..policy import load_policy, policy_graph, save_policy
from ..reuse import general_options, ratio_bound, smdp_q_learning
from ..reuse.chores import chore_policy_graph, chore_skill_option, climb_options, own_chore_options
from ..utility import abstract_lattice, choose_action_set, exploration_weights, incremental_utility, sample_tasks, utility
from .chores import call_ends, first_level_options
from .curriculum import Curriculum, CurriculumTask, load_curriculum, shipped_curriculum
from .tables import bound_prefix

__all__ = ["Curriculum", "CurriculumTask", "load_curriculum", "run_lifelong", "shipped_curriculum"]

#: The grammar each kind's policies are abstracted with.
GRAMMARS = {"reach_door": "door", "reach_tile": "door", "pick_object": "fetch", "drop_object": "fetch"}
#: Kinds abstracted at the second level, from their SMDP policies over first-level skills, and their grammar.
SECOND_LEVEL = {"clean_rooms": "chores"}
#: The first-level skill a second-level CLEAN ROOMS skill calls with a stored skill, by what that skill binds (a REACH
#: TILE skill climbs stairways).
CALLS = {"door": "reach_door", "tile": "climb", "object": "pick_object", "trash": "drop_object"}
#: A second-level skill's exploration weight (its callees weigh at most 2, the action-set boost), and the value a role
#: may give up to be taken in a CLEAN ROOMS policy over skills (as in ``polhom chores``).
SECOND_WEIGHT, SLACK = 3.0, 10.0

def _world(task: CurriculumTask, shift: int) -> tuple[GridWorld, int]:
    """The task's world, and the goal index it uses (a shifted draw wraps the index around)."""
    if task.world.startswith("generate:"):
        _, family, seed = task.world.split(":")
        grid = generate_family(family, int(seed) + shift, floors=task.floors)
    else:
        grid = load_map(task.world)
    if task.kind == "clean_rooms":
        return GridWorld(grid, CleanRooms()), None
    index = task.goal
    count = {"reach_door": len(grid.doors), "reach_tile": len(grid.tiles)}.get(task.kind, len(grid.objects))
    if shift and task.world.startswith("generate:"):        # another draw of the world: the index wraps around
        index %= max(1, count)
    make = {"reach_door": lambda k: ReachDoor(goal=k), "reach_tile": lambda k: ReachTile(tile=k),
            "pick_object": lambda k: PickObject(obj=k), "drop_object": lambda k: DropObject(obj=k)}[task.kind]
    return GridWorld(grid, make(index)), index


def _binds(skill) -> str:
    """What a stored skill's goal binds to (door, tile, object, trash), from its base policies' goals."""
    return next(((m.info.get("goal") or {}).get("kind") for m in skill.mappings if m.info.get("goal")), "door")


def _task_seed(seed: int, index: int) -> int:
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


def run_lifelong(curriculum: Curriculum, store, out, *, world_shift: int = 0, progress: bool = False,
                 stop_after: int | None = None) -> dict:
    """Run (or resume) the lifelong agent over ``curriculum`` (see the module docstring).

    Parameters
    ----------
    curriculum : Curriculum
    store : str or os.PathLike
        The skill store's folder (made if missing).
    out : str or os.PathLike
        The output folder: ``state.json`` (the checkpoint), ``policies/``, ``skills/``,
        ``results.json``, ``results.md`` and ``lifelong.png`` (cumulative steps and the
        store's size over the tasks; with the ``plot`` extra).
    world_shift : int
        Added to every generated world's seed (another draw of the same curriculum; a goal
        index beyond the new world's doors wraps around).
    progress : bool
        Print one line per task.
    stop_after : int, optional
        Stop after this many tasks in all (a resumable stop, as a kill would be).

    Returns
    -------
    dict
        Per task: its world and goal, the action set chosen, steps to 90% with and without
        memory, what was stored and retired, the store afterwards; and their totals.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "tiny.toml").write_text("steps = 3000\\nabstract_every = 2\\nlattice = false\\nmax_states = 10\\n"
    ...                                  + "".join(f'[[task]]\\nworld = "e4_types_open"\\ngoal = {g}\\n' for g in (0, 1)))
    >>> r = run_lifelong(load_curriculum(d / "tiny.toml"), d / "store", d / "out")
    >>> [t["stored"] for t in r["tasks"]], r["store"]
    ([[], ['reach_door_1']], ['reach_door_1'])
    """
    out, store_path = Path(out), Path(store)
    out.mkdir(parents=True, exist_ok=True)
    (out / "policies").mkdir(exist_ok=True)
    skills = SkillStore(store_path, create=not (store_path / "index.json").exists())
    state_file = out / "state.json"
    state = {"curriculum": curriculum.digest, "world_shift": world_shift, "done": 0, "tasks": [], "history": [],
             "last_abstract": {}, "pending": None, "skill_kinds": {}, "over_skills": []}
    if state_file.exists():
        saved = read_json(state_file, ParameterError)
        if saved.get("curriculum") != curriculum.digest or saved.get("world_shift") != world_shift:
            raise ParameterError(f"{state_file}: a checkpoint of another curriculum (or world shift); "
                                 "give another --out to start afresh")
        state = saved
        state.setdefault("skill_kinds", {})
        state.setdefault("over_skills", [])
    tic = time.perf_counter()
    graphs: dict = {}                   # policy file -> its graph, read once per call
    if state.get("pending"):            # killed while changing the store: finish the change, then the task
        _apply(skills, state, out, state_file)
    for i in range(state["done"], len(curriculum.tasks)):
        if stop_after is not None and i >= stop_after:
            break
        # the task's work reads the store as the last finished task left it and changes nothing on disk but its own
        # files; its store changes are logged in the checkpoint first, then made (so a kill anywhere is recoverable)
        row, adds = _one_task(curriculum, i, state, skills, out, world_shift, graphs)
        state["pending"] = {"row": row, "add": adds}
        atomic_write_json(state_file, state)
        _apply(skills, state, out, state_file)
        if progress:
            what = row["kind"] if row["goal"] is None else f"{row['kind']} {row['goal']}"
            first = (f", {steps_text(row['steps_to_90_first_level'])} with the first level only"
                     if row["second_level"] else "")
            print(f"task {i}: {row['world']} {what}: steps to 90% {steps_text(row['steps_to_90'])} with memory, "
                  f"{steps_text(row['steps_to_90_no_memory'])} without{first}; options {row['action_set']}; "
                  f"stored {row['stored']}, retired {row['retired']}; store {row['store']}", flush=True)
    result = _summary(curriculum, state, time.perf_counter() - tic)
    if result["tasks"]:
        try:
            from ..plots import save_lifelong_plot
            save_lifelong_plot(result, out / "lifelong.png", title=f"curriculum {curriculum.name}: {result['tasks_done']} tasks")
            result["plot"] = "lifelong.png"          # in the output folder
        except ImportError:        # matplotlib is the optional 'plot' extra
            result["plot"] = None
    atomic_write_json(out / "results.json", result)
    atomic_write_text(out / "results.md", _markdown(result))
    return result


def _apply(skills: SkillStore, state: dict, out: Path, state_file: Path) -> None:
    """Make a logged task's store changes (each one idempotent), then record the task as done."""
    row, adds = state["pending"]["row"], state["pending"]["add"]
    for name, path in adds.items():
        skills.add(name, path, replace=True)
    for name in row["retired"]:
        if name in skills.names():
            skills.remove(name)
    state["tasks"].append(row)
    state["done"] = row["index"] + 1
    state["pending"] = None
    atomic_write_json(state_file, state)


def _options(skill, world: GridWorld, name: str, weight: float, task: CurriculumTask) -> list:
    """A first-level skill's options in ``world``: one per binding of its kind; on a cleaning task a REACH TILE skill
    climbs the world's stairways instead (:func:`~polhom_logic.reuse.chores.climb_options`)."""
    kind = _binds(skill)
    if kind == "tile" and task.kind == "clean_rooms":
        return climb_options(skill, world, name=name, weight=weight) if world.grid.n_floors > 1 else []
    return general_options(skill, world, name=name, kind=kind, weight=weight)


def _level(skill) -> int:
    """2 for a skill over skills (abstracted with a second-level grammar), else 1."""
    return 2 if skill.grammar in SECOND_LEVEL.values() else 1


def _second_level_options(world: GridWorld, loaded: dict, chosen: list, weights: dict, order: list) -> tuple[list, dict]:
    """The stored second-level skills as options in ``world``, each calling one stored first-level skill per kind.

    The callees: for each kind the world's bindings need (:func:`first_level_options`), the
    stored first-level skill of that kind the action set chose with the highest weight, else
    the newest of that kind (``order``: the names in the order they were stored). Returns the
    options and, per option, the skills it calls; a world whose bindings need a kind the
    store lacks gets none.
    """
    by_call: dict = {}
    for n in sorted(loaded):
        if _level(loaded[n]) == 1:
            by_call.setdefault(CALLS[_binds(loaded[n])], []).append(n)
    rank = {n: j for j, n in enumerate(order)}
    pick = {k: max(ns, key=lambda n: (n in chosen, weights.get(n, 0.0), rank.get(n, -1), n)) for k, ns in by_call.items()}
    try:
        first, goals = first_level_options({k: loaded[n] for k, n in pick.items()}, world)
    except ParameterError:         # the store lacks a kind this world needs
        return [], {}
    opts, calls = [], {}
    for n in sorted(loaded):
        if _level(loaded[n]) == 2:
            o = chore_skill_option(loaded[n], world, first, goals, name=n, weight=SECOND_WEIGHT)
            if o.available.any():
                opts.append(o)
                calls[n] = sorted({pick[f.name.split("[")[0]] for f in first})
    return opts, calls


def _over_skills(world: GridWorld, i: int, task: CurriculumTask, out: Path):
    """The task's SMDP policy graph over the world's own optimal first-level options (the second level's input)."""
    opts, goals = own_chore_options(world)
    g = chore_policy_graph(world, opts, goals, slack=SLACK)
    g.graph.update(policy_id=f"task{i:03d}_{world.grid.name}_{task.kind}_over_skills", converged=True, value_gap=0.0)
    path = out / "policies" / f"{g.graph['policy_id']}.json"
    save_policy(g, path)
    return g, str(path)


def _one_task(c: Curriculum, i: int, state: dict, skills: SkillStore, out: Path, shift: int, cache: dict):
    def policy(path):
        if path not in cache:
            cache[path] = load_policy(path)
        return cache[path]

    task = c.tasks[i]
    seed = _task_seed(c.seed, i)
    world, goal = _world(task, shift)
    v_star = value_iteration(world).v
    history = [policy(p) for p in state["history"][-c.window:]]
    names = skills.names()
    loaded = {n: skills.load(n) for n in names}       # each skill file read (and its features rebuilt) once
    first = {n: sk for n, sk in loaded.items() if _level(sk) == 1}   # judged on the history's primitive policies
    chosen, options, weights = [], [], {}
    if first and history:
        recent = sample_tasks(history, c.trajectories, seed=seed)
        if c.action_set == "all":          # every stored skill, weighted by its own utility on the recent tasks
            chosen, weights = sorted(first), exploration_weights({n: utility([first[n]], recent).value for n in first})
        else:
            aset = choose_action_set(first, recent, seed=seed)
            chosen, weights = aset.chosen, aset.weights
        for n in chosen:
            options += _options(first[n], world, n, weights.get(n, 1.0), task)
    over, calls = [], {}
    if task.kind in SECOND_LEVEL and c.second_level and len(first) < len(loaded):
        over, calls = _second_level_options(world, loaded, chosen, weights, list(state["skill_kinds"]))
    budget = task.steps or c.steps
    schedule = dict(eval_at="fine") if c.evaluations == "fine" else dict(eval_at="every", eval_every=max(1000, budget // c.evaluations))
    settings = dict(steps=budget, **schedule, seed=seed, v_star=v_star, prefer_weighted=c.prefer_weighted)
    # a second-level skill brings the skills it calls into the action set: where none of its rules holds
    # the agent still has them (docs/decisions.md); the third learner, without the second level, has the same
    called = sorted({n for ns in calls.values() for n in ns} - set(chosen))
    options += [o for n in called for o in _options(first[n], world, n, weights.get(n, 1.0), task)]
    first_level = list(chosen) + called
    with_memory = smdp_q_learning(world, options + over, **settings)
    without = smdp_q_learning(world, [], **settings)
    # the second level's own gain: the same task with the first level only
    first_only = smdp_q_learning(world, options, **settings) if over else None
    # the task's situation-specific policy, learned to convergence, joins the history
    learned = q_learning(world, steps=2_000_000, seed=seed, stop_when_optimal=True)
    graph = policy_graph(world, learned.q)
    graph.graph["converged"], graph.graph["value_gap"] = bool(learned.optimal), float(learned.value_gap)
    pfile = out / "policies" / f"task{i:03d}_{world.grid.name}_{task.kind}{'' if task.goal is None else task.goal}.json"
    save_policy(graph, pfile)
    state["history"].append(str(pfile))
    cache[str(pfile)] = graph
    if task.kind in SECOND_LEVEL and c.second_level:     # ... and, for a kind abstracted over skills, its policy over them
        g, path = _over_skills(world, i, task, out)
        state["over_skills"].append([i, path])
        cache[path] = g
    stored, retired, adds, made = [], [], {}, None

    def recent_of(kind, level=1):     # the last `window` policies of a kind (history entry j is task j's)
        pairs = zip(c.tasks, state["history"]) if level == 1 else ((c.tasks[j], p) for j, p in state["over_skills"])
        return [policy(p) for t, p in pairs if t.kind == kind][-c.window:]

    def sampled(kind, level=1):       # ... sampled, for the utilities (thesis Chapter 5)
        graphs = recent_of(kind, level)
        return sample_tasks(graphs, c.trajectories, seed=seed) if graphs else []
    level = 2 if task.kind in SECOND_LEVEL else 1
    grammar = SECOND_LEVEL.get(task.kind) if c.second_level else None
    grammar = GRAMMARS.get(task.kind, grammar)
    tasks = sampled(task.kind, level) if grammar else []
    since = i - state["last_abstract"].get(task.kind, -1)
    graphs = recent_of(task.kind, level)
    if grammar and len(graphs) >= 2 and since >= c.abstract_every:
        state["last_abstract"][task.kind] = i
        try:
            if c.lattice:
                gp = abstract_lattice(graphs, grammar=grammar, seed=seed, trajectories=c.trajectories,
                                      max_states=c.max_states, allow_unconverged=True).general
            else:
                gp = abstract_policies(graphs, grammar=grammar, seed=seed, report_subsets=False,
                                       max_states=c.max_states, allow_unconverged=True).general
        except NoHomomorphism:
            gp = None
        if gp is not None and level == 2:       # a skill over skills is checked by the verifier on its SMDP policies
            rep = verify_homomorphism(gp, graphs)
            made = {"policies": len(graphs), "abstract_states": len(gp.decision_states), "verified": rep.ok}
            gp = gp if rep.ok else None
        if gp is not None:
            gain = incremental_utility(gp, [sk for sk in loaded.values() if _level(sk) == level], tasks)
            if made is not None:
                made["gain"] = float(gain)
            if gain > c.keep_above:
                name = f"{task.kind}_{i}"
                state["skill_kinds"][name] = task.kind
                (out / "skills").mkdir(exist_ok=True)
                adds[name] = str(out / "skills" / f"{name}.json")
                save_skill(gp, adds[name])
                stored.append(name)
    # retire, worst first, each stored skill whose incremental utility over the others of its level (on the recent
    # tasks of the kind it was abstracted from) falls below the threshold
    kept = dict(loaded)
    kind_of = {n: (state["skill_kinds"].get(n, task.kind), _level(sk)) for n, sk in kept.items()}
    samples = {k: (tasks if k == (task.kind, level) else sampled(*k)) for k in set(kind_of.values())}
    tables: dict = {}           # each skill's option tables on the sampled tasks, computed once for every round
    while kept:
        drops = {n: incremental_utility(sk, [o for m, o in kept.items() if m != n and kind_of[m][1] == kind_of[n][1]],
                                        samples[kind_of[n]], tables=tables)
                 if samples[kind_of[n]] else float("inf") for n, sk in kept.items()}
        worst = min(sorted(drops), key=lambda n: drops[n])
        if drops[worst] >= c.retire_below:
            break
        retired.append(worst)
        del kept[worst]
    after = sorted((set(names) - set(retired)) | set(stored))
    return {"index": i, "world": world.grid.name, "kind": task.kind, "goal": goal, "states": world.n_states,
            "floors": world.grid.n_floors,
            "action_set": first_level + [o.name for o in over], "second_level": calls,
            "first_level_only": first_level if over else None,
            "second_level_calls": {o.name: call_ends(world, o) for o in over},     # how its calls end, from sampled states
            "steps_to_90": with_memory.curve.steps_to(0.9), "steps_to_90_no_memory": without.curve.steps_to(0.9),
            "steps_to_90_first_level": None if first_only is None else first_only.curve.steps_to(0.9), "budget": budget,
            "final_return": float(with_memory.curve.returns[-1]), "final_return_no_memory": float(without.curve.returns[-1]),
            "optimal": float(with_memory.curve.optimal), "abstracted_over_skills": made,
            "stored": stored, "retired": retired, "store": after}, adds


def _summary(c: Curriculum, state: dict, seconds: float) -> dict:
    rows = state["tasks"]

    def total(key, rows=rows):       # a learner that never reached 90% counts its whole budget (a lower bound)
        return int(sum(r[key] if r[key] is not None else r["budget"] for r in rows))
    mem, none = total("steps_to_90"), total("steps_to_90_no_memory")
    over = [r for r in rows if r.get("second_level")]      # tasks offered a second-level skill
    both = {k: total(k, over) for k in ("steps_to_90", "steps_to_90_first_level")}
    return {"curriculum": c.source, "name": c.name, "digest": c.digest, "tasks_done": state["done"], "tasks": rows,
            "cumulative_steps_to_90": mem, "cumulative_steps_to_90_no_memory": none,
            "ratio": mem / none if none else None,
            # "≥": only the learner with memory has tasks that never reached 90% (counted at their budget), so the
            # true ratio is at least this; "≤": only the one without; "?": both; "=": neither
            "ratio_bound": _bound(rows, "steps_to_90", "steps_to_90_no_memory"),
            "second_level": {"tasks": [r["index"] for r in over], **both,
                             "ratio": both["steps_to_90"] / both["steps_to_90_first_level"]
                             if over and both["steps_to_90_first_level"] else None},
            "never_reached": {"memory": sum(r["steps_to_90"] is None for r in rows),
                              "no_memory": sum(r["steps_to_90_no_memory"] is None for r in rows)},
            "store": rows[-1]["store"] if rows else [], "store_sizes": [len(r["store"]) for r in rows],
            "seconds_this_call": round(seconds, 1), "settings": {k: v for k, v in asdict(c).items()
                                                                  if k not in ("tasks", "text", "source", "name")}}


def _bound(rows, key, base_key) -> str:
    return ratio_bound(any(r[key] is None for r in rows), any(r[base_key] is None for r in rows))


def _steps(v) -> str:
    return "never" if v is None else f"{int(v):,}"


def _markdown(r: dict) -> str:
    lines = [f"# Lifelong agent: curriculum {r.get('name') or r['curriculum']}", "",
             f"{r['tasks_done']} tasks; cumulative primitive steps to 90% of optimal: {r['cumulative_steps_to_90']:,} "
             f"with memory, {r['cumulative_steps_to_90_no_memory']:,} without (ratio "
             f"{bound_prefix(r.get('ratio_bound'))}{r['ratio']:.3f}; a learner that never reached 90% counts its budget: "
             f"{r['never_reached']['memory']} with memory, {r['never_reached']['no_memory']} without)."
             if r["ratio"] is not None else "", "",
             "| task | world | goal | options | steps to 90% (memory / none) | first level only | stored | retired | "
             "store size |", "|---|---|---|---|---|---|---|---|---|"]
    for t in r["tasks"]:
        goal = "" if t["goal"] is None else f" {t['goal']}"
        first = _steps(t.get("steps_to_90_first_level")) if t.get("second_level") else "—"
        lines.append(f"| {t['index']} | {t['world']} | {t['kind']}{goal} | {', '.join(t['action_set']) or '—'} | "
                     f"{_steps(t['steps_to_90'])} / {_steps(t['steps_to_90_no_memory'])} | {first} | "
                     f"{', '.join(t['stored']) or '—'} | {', '.join(t['retired']) or '—'} | {len(t['store'])} |")
    s2 = r.get("second_level") or {}
    if s2.get("ratio") is not None:
        lines += ["", f"Tasks with a second-level skill ({', '.join(map(str, s2['tasks']))}): cumulative steps to 90% "
                      f"{s2['steps_to_90']:,} with it, {s2['steps_to_90_first_level']:,} with the first level only "
                      f"(ratio {s2['ratio']:.3f})."]
    return "\n".join(lines) + "\n"
