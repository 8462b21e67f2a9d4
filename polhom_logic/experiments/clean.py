"""E3 and E6 (thesis Chapter 7): CLEAN ROOMS with general policies as options.

* **E3** — pick the blue and red objects and drop them into the trash can of
  ``e3_clean_rooms`` (stochastic), with REACH DOOR (abstracted from the E1 training
  policies, stochastic, ``epsilon = 0.2``) as one option per door, and PICK-DROP a
  primitive action.
* **E6** — REACH DOOR, PICK OBJECT and DROP OBJECT general policies are abstracted in
  17×17 deterministic training worlds (objects at (8,3), (13,13) in
  ``e6_objects_two_rooms`` and (4,4), (12,4), (4,12), (12,12) in
  ``e6_objects_four_rooms``; PICK and DROP over the ``fetch`` grammar, :data:`SKILL_GRAMMARS`),
  then all three are reused to clean the two-floor
  stochastic ``e6_two_floors`` (stairways, UP/DOWN): one option per door, per object
  (pick) and per trash can (drop), each PICK or DROP option offered where its job is at hand
  (:func:`offered_options`). PICK and DROP act as the world's PICK-DROP.

Conditions, as in E1: primitive actions only, primitives plus the general policies, and
primitives plus the untransformed training policies (naive transfer); and a control, primitives
plus random options of the general policies' lengths (:func:`~polhom_logic.reuse.random_options`:
temporally extended exploration without skill knowledge). Two learners, every condition the same
(:data:`LEARNERS`): the strong one (model backups and planning sweeps) and the thesis' own.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

from ..abstraction import abstract_policies, verify_homomorphism
from ..domain import CleanRooms, DropObject, GridWorld, PickObject, load_map
from ..exceptions import ParameterError
from ..reuse import bindings, general_options, option_lengths, random_options, source_options
from ..reuse.chores import offer_where_at_hand
from ..reuse.options import _check_start
from ..utility import UtilityGain, abstract_lattice, choose_action_set, sample_tasks
from .common import (PolicySpec, Timer, check_backend, check_jobs, check_q_init, check_runs, learn_policies, on_engine,
                     progress_bar, write_general, write_results)
from .checkpoint import RUNS_FOLDER
from .reuse import E1_TRAINING, LEARNER, _option_start, _world_outputs, reach_door_specs, run_conditions
from .tables import _markdown

__all__ = ["run_clean", "object_specs", "offered_options", "SKILL_GRAMMARS", "CLEAN_STEPS", "CLEAN_EVAL_EVERY",
           "CLEAN_LEARNER", "THESIS_LEARNER", "LEARNERS"]

E6_TRAINING = ("e6_objects_two_rooms", "e6_objects_four_rooms")
#: Primitive steps per learning run, per experiment: E3's naive transfer needs 20M to reach 90% of the optimum
#: in 28 of 30 runs (19 by 5M, 24 by 10M); E6 takes 451 s with 5M, against its 10-minute budget
CLEAN_STEPS = {"E3": 20_000_000, "E6": 5_000_000}
#: At least this often the greedy policy is evaluated (on the fine schedule: step 0, every 500 steps to
#: 10,000, log-spaced after; in a shorter run every 1% of it), per experiment
CLEAN_EVAL_EVERY = {"E3": 20_000, "E6": 50_000}
# every condition's learner (docs/reuse.md, "CLEAN ROOMS"): model backups, the expected backup
# under the outcome frequencies seen so far, and a planning sweep over that model every 5,000
# steps. A sampled backup needs a rate that both carries the goal's value ~100 steps back and
# averages the 80/20 outcomes away; no rate did both (ω = 0.3 took 11M steps to 90% of the
# optimum in E3). Model backups reach it in about 3M, and with the sweeps in about 0.4M: a
# value that improved no longer waits for the learner to come back to the states before it.
# A sweep every 2,500 steps was 15% faster to 90% for primitives in E6 but took E6 to 792 s,
# over its 10-minute budget (docs/decisions.md)
CLEAN_LEARNER = dict(LEARNER, backup="model", plan_every=5000)
#: The thesis-faithful learner (Sections 3.1.2, 3.1.3, 3.2.3 and 7.1.1): sampled SMDP Q-learning at the
#: rate 1/(1 + visits), Boltzmann exploration whose temperature decays until ~10% of the choices are
#: not greedy (the base policies' schedule, :func:`~polhom_logic.learning.q_learning`), Q0 = 0, no
#: model and no planning. Exploration weights and ties as for the strong learner.
THESIS_LEARNER = dict(LEARNER, epsilon=0.0, omega=1.0, backup="sample", exploration="boltzmann", temperature=1.0,
                      decay=2e-5, nongreedy_target=0.10)
#: ``run_clean(learner=...)``: the two regimes every CLEAN ROOMS result is reported in.
LEARNERS = {"strong": CLEAN_LEARNER, "thesis": THESIS_LEARNER}
#: The grammar each skill is abstracted with. PICK and DROP take ``fetch`` (the door grammar plus what the agent
#: holds), as the lifelong agent's do: offered where their job is at hand, DROP's object-grammar rules (whose goal
#: rule reads the nearest object) arrived from 68.8% of its starts in ``e6_two_floors``, ``fetch``'s from 83.3%
#: (docs/decisions.md)
SKILL_GRAMMARS = {"reach_door": "door", "pick_object": "fetch", "drop_object": "fetch"}


def object_specs(kind: str, worlds=E6_TRAINING) -> list[PolicySpec]:
    """The PICK OBJECT (or DROP OBJECT) policies of E6: one per object of each training world.

    Parameters
    ----------
    kind : {"pick", "drop"}
    worlds : sequence of str

    Returns
    -------
    list of PolicySpec

    Examples
    --------
    >>> [s.id for s in object_specs("pick")][:3]
    ['two_rooms_pick0', 'two_rooms_pick1', 'four_rooms_pick0']
    """
    cls = PickObject if kind == "pick" else DropObject
    return [PolicySpec(f"{w.removeprefix('e6_objects_')}_{kind}{k}", w, cls(obj=k), False)
            for w in worlds for k in range(len(load_map(w).objects))]


def offered_options(general, world: GridWorld, *, name: str, kind: str, weight: float = 1.0, start: str = "any") -> list:
    """The options E3 and E6 offer for one skill: one per binding of ``kind``, a PICK or DROP option only where its
    job is at hand (its object lies and the hands are empty; an object is held), as the CLEAN ROOMS second level's are.

    Elsewhere its rules may hold too — they read positions, not whether the object is still
    there — and the option could not arrive.

    Parameters
    ----------
    general : GeneralPolicy
    world : GridWorld
        A CLEAN ROOMS world.
    name : str
    kind : {"door", "object", "trash"}
    weight : float
    start : {"any", "top"}
        Where the options may start (:func:`~polhom_logic.reuse.general_options`).

    Returns
    -------
    list of Option

    Examples
    --------
    >>> from polhom_logic.datasets import load_chores_skills
    >>> w = GridWorld(load_map("e3_clean_rooms"), CleanRooms())
    >>> pick = load_chores_skills()["pick_object"]
    >>> opts = offered_options(pick, w, name="pick_object", kind="object")
    >>> [(int(r.available.sum()), int(o.available.sum()))           # its rules hold / its job is at hand too
    ...  for r, o in zip(general_options(pick, w, kind="object"), opts)]
    [(156, 112), (132, 96)]
    """
    goals = bindings(world, kind)
    return offer_where_at_hand(general_options(general, world, name=name, goals=goals, weight=weight, start=start),
                               world, goals)


def _abstract(graphs, grammar, eps, seed, trajectories, max_states):
    tasks = sample_tasks(graphs, trajectories, seed=seed)
    # a policy its learner did not finish is used, and flagged in results.json ("unconverged")
    res = abstract_policies(graphs, grammar=grammar, epsilon=eps, seed=seed, scorer=UtilityGain(tasks), max_states=max_states,
                            allow_unconverged=True)
    rep = verify_homomorphism(res.general, graphs, epsilon=eps, allow_unconverged=True)
    return res, rep


def _abstract_lattice(graphs, grammar, eps, seed, trajectories, max_states):
    """The skill as the safe lattice (``option_start="top"``), with :func:`_abstract`'s results."""
    res = abstract_lattice(graphs, grammar=grammar, epsilon=eps, seed=seed, trajectories=trajectories,
                           max_states=max_states, allow_unconverged=True)
    rep = verify_homomorphism(res.general, graphs, epsilon=eps, allow_unconverged=True)
    return SimpleNamespace(general=res.general, stopped=f"lattice of {len(res.general.levels) + 1} nodes"), rep


@on_engine
def run_clean(out, *, experiment: str = "E3", runs: int = 30, seed: int = 0, jobs: int = 1, steps: int | None = None,
              source: str = "learned", progress: bool = True, trajectories: int | None = None,
              max_states: int | None = None, door_training=None, object_training=E6_TRAINING,
              backend: str = "loky", scheduler: str | None = None, q_init: float = 0.0, learner: str = "strong",
              option_q_init: float | None = None, option_start: str = "any") -> dict:
    """Run E3 or E6 into ``out``; returns the content of ``results.json``.

    Parameters
    ----------
    out : path
    experiment : {"E3", "E6"}
    runs, seed, jobs : int
    steps : int, optional
        Primitive steps per run (default: the experiment's :data:`CLEAN_STEPS`). The greedy
        policy is evaluated every :data:`CLEAN_EVAL_EVERY` steps, or every 1/50 of a shorter
        budget.
    source : {"learned", "optimal"}
    progress : bool
    trajectories : int, optional
    max_states : int, optional
        Caps each general policy (quick runs).
    door_training : sequence of (world, doors), optional
        The REACH DOOR training worlds (default: E1's).
    object_training : sequence of str
        E6's PICK / DROP training worlds.
    backend, scheduler
        See :func:`~polhom_logic.experiments.common.parallel_map`.
    q_init : float
        Every condition's initial action value (default 0, :data:`CLEAN_LEARNER`'s; the
        floor ``-25`` is a learner with no optimism: ``docs/results.md``, "what limits").
    learner : {"strong", "thesis"}
        Every condition's learner (:data:`LEARNERS`): model backups with planning sweeps,
        or the thesis' sampled SMDP Q-learning with Boltzmann exploration.
    option_q_init : float, optional
        The options' initial value (default ``q_init``; at the floor, ``-25``, an option
        costs no exploration).
    option_start : {"any", "top"}
        ``"any"`` (default): each skill is one general policy, whose options start wherever
        its rules hold. ``"top"``: each skill is the safe lattice
        (:func:`~polhom_logic.utility.abstract_lattice`), whose options start where its top
        node decides and, once started, go on by every node
        (:func:`~polhom_logic.reuse.general_options`, ``start="top"``): where a slip leaves
        the top node's rules a lower node may still hold. With ``option_q_init=-25`` it is
        the setting under which E3 meets both its strong-learner ratio targets and E6 its
        one to 90% (``docs/decisions.md``); it is not the default, as the floor costs E1
        its lead.

    Returns
    -------
    dict

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     r = run_clean(d, runs=1, steps=3000, source="optimal", max_states=3, trajectories=10, progress=False,
    ...                   door_training=(("e1_two_rooms", (0,)),))
    >>> sorted(c for c in r["worlds"]["e3_clean_rooms"] if not c.startswith("_"))
    ['general', 'naive', 'primitive', 'random']
    """
    if experiment not in ("E3", "E6"):
        raise ParameterError(f"experiment: expected 'E3' or 'E6', got {experiment!r}")
    jobs, runs, backend = check_jobs(jobs), check_runs(runs), check_backend(backend)
    steps = CLEAN_STEPS[experiment] if steps is None else steps
    q_init = check_q_init(q_init)
    start = _option_start(option_q_init)
    _check_start(option_start, "option_start")
    abstract = _abstract if option_start == "any" else _abstract_lattice
    if learner not in LEARNERS:
        raise ParameterError(f"learner: expected one of {', '.join(map(repr, LEARNERS))}, got {learner!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    timer = Timer()
    bar = progress_bar(4 * runs, experiment, progress)
    skills = {}
    groups = {}
    if experiment == "E3":
        groups["reach_door"] = (reach_door_specs(True, door_training or E1_TRAINING), SKILL_GRAMMARS["reach_door"], 0.2, "door")
        world = GridWorld(load_map("e3_clean_rooms"), CleanRooms(colours=("blue", "red")), stochastic=True)
    else:
        groups["reach_door"] = (reach_door_specs(False, door_training or E1_TRAINING), SKILL_GRAMMARS["reach_door"], 0.0, "door")
        groups["pick_object"] = (object_specs("pick", object_training), SKILL_GRAMMARS["pick_object"], 0.0, "object")
        groups["drop_object"] = (object_specs("drop", object_training), SKILL_GRAMMARS["drop_object"], 0.0, "trash")
        world = GridWorld(load_map("e6_two_floors"), CleanRooms(), stochastic=True)
    infos, all_graphs, general = [], [], {}
    for name, (specs, grammar, eps, kind) in groups.items():
        bar.set_postfix_str(f"learning {name}")
        graphs, inf = learn_policies(specs, seed=seed, jobs=jobs, source=source, out=out, backend=backend,
                                     scheduler=scheduler)
        infos += inf
        all_graphs += graphs
        bar.set_postfix_str(f"abstracting {name}")
        res, rep = abstract(graphs, grammar, eps, seed, trajectories, max_states)
        skills[name] = (res.general, kind)
        general[name] = {"abstract_states": len(res.general.states), "coverage": res.general.coverage(), "stopped": res.stopped,
                         "verified": rep.ok, "violations": rep.counts(), "rule_precision": rep.rule_precision,
                         "unconverged": res.general.search.get("unconverged", []),
                         "files": write_general(res.general, out / "general", name, policy_files={i["id"]: i["path"] for i in inf})}
    timer.mark("learn_and_abstract")
    aset = choose_action_set({n: gp for n, (gp, _) in skills.items()}, all_graphs, trajectories=300, seed=seed)
    options = []
    for n in aset.chosen:
        gp, kind = skills[n]
        options += offered_options(gp, world, name=n, kind=kind, weight=aset.weights[n], start=option_start)
    conditions = {"primitive": [], "general": options, "naive": source_options(all_graphs, world),
                  "random": random_options(options, world, seed=seed)}
    lengths = {c: dict(zip((o.name for o in opts), option_lengths(world, opts, seed=seed).round(2).tolist()))
               for c, opts in conditions.items() if c in ("general", "random")}
    settings = dict(LEARNERS[learner], **start, q_init=q_init, steps=steps, eval_starts=100, eval_at="fine",
                    eval_share=min(0.01, CLEAN_EVAL_EVERY[experiment] / steps))
    bar.set_postfix_str(world.grid.name)
    r = run_conditions(world, conditions, runs=runs, seed=seed, jobs=jobs, settings=settings, bar=bar,
                       backend=backend, scheduler=scheduler, checkpoint=out / RUNS_FOLDER)
    bar.close()
    timer.mark("reuse")
    summary, plot = _world_outputs(out, world.grid.name, r, conditions, f"{experiment}: {world.grid.name} (clean rooms, stochastic)")
    results = {
        "experiment": experiment, "seed": seed, "runs": runs, "stochastic": True, "source": source, "learner": settings,
        "regime": learner, "option_start": option_start, "option_lengths": lengths,
        "policies": infos, "general_policies": general, "action_set": aset.to_dict(),
        "worlds": {world.grid.name: summary}, "curve_plots": {world.grid.name: plot},
        "seconds": {**timer.parts, "total": timer.total},
    }
    first = next(iter(general.values()))
    results["general_policy"] = {**first, "verified": all(g["verified"] for g in general.values())}
    write_results(out, results, _markdown(results))
    return results
