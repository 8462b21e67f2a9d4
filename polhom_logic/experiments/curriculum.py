"""Curricula for the lifelong agent: the TOML file of tasks and settings, and the curricula shipped with the package.

A curriculum file::

    seed = 0
    steps = 60000            # per task and learner
    abstract_every = 3       # abstract a kind's policies after every 3 of its tasks
    window = 6               # recent history: abstraction inputs, utility, retirement
    keep_above = 0.0         # store a new skill only above this incremental utility
    retire_below = 0.01      # retire a stored skill whose utility (added to the others') falls below this
    lattice = true           # abstract a generalisation lattice, not only its top
    prefer_weighted = true   # among actions of equal value, the heavier (a skill before a primitive)
    action_set = "utility"   # the skills offered: chosen by incremental utility, or "all" stored ones
    evaluations = "fine"     # when each learner's greedy policy is evaluated: "fine", or N evenly spaced
    second_level = true      # abstract cleaning tasks' policies over skills into a second-level skill

    [[task]]
    world = "generate:rooms:1"   # a generated world (family and seed), a built-in world or a .map file
    kind = "reach_door"          # reach_door, reach_tile, pick_object, drop_object or clean_rooms
    goal = 0                     # the door (tile, object) index; clean_rooms has none
    # steps = 300000             # this task's own budget per learner (default: the curriculum's)
    # floors = 3                 # a generated world's floors (default: drawn from its family)

Every fault names the file, the key and what was expected (:func:`load_curriculum`).

Examples
--------
>>> import pathlib, tempfile
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> _ = (d / "c.toml").write_text('steps = 5000\\n[[task]]\\nworld = "e1_two_rooms"\\ngoal = 0\\n')
>>> c = load_curriculum(d / "c.toml")
>>> c.name, c.steps, [(t.world, t.kind, t.goal) for t in c.tasks]
('c', 5000, [('e1_two_rooms', 'reach_door', 0)])
"""

from __future__ import annotations

import hashlib
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from ..domain.grid.generate import FAMILIES
from ..domain.grid.maps import MAX_FLOORS
from ..exceptions import ParameterError

__all__ = ["Curriculum", "CurriculumTask", "load_curriculum", "shipped_curriculum", "KINDS"]

KINDS = ("reach_door", "reach_tile", "pick_object", "drop_object", "clean_rooms")
_KEYS = {"seed", "steps", "abstract_every", "window", "keep_above", "retire_below", "trajectories", "lattice",
         "max_states", "prefer_weighted", "action_set", "second_level", "evaluations", "task"}


@dataclass(frozen=True)
class CurriculumTask:
    """One task of a curriculum.

    Parameters
    ----------
    world : str
        ``generate:FAMILY:SEED``, a built-in world's name or a ``.map`` file.
    kind : str
        ``reach_door``, ``reach_tile``, ``pick_object``, ``drop_object`` or ``clean_rooms``.
    goal : int or None
        The door's, tile's or object's index (``None`` for ``clean_rooms``: every object).
    steps : int or None
        This task's budget of primitive steps per learner (``None``: the curriculum's).
    floors : int or None
        A generated world's number of floors (``None``: drawn from its family).

    Examples
    --------
    >>> CurriculumTask("generate:rooms:2", "reach_door", 1).world
    'generate:rooms:2'
    """

    world: str
    kind: str = "reach_door"
    goal: int | None = 0
    steps: int | None = None
    floors: int | None = None


@dataclass(frozen=True)
class Curriculum:
    """A curriculum: the tasks in order and the agent's settings (see the module docstring).

    Parameters
    ----------
    tasks : tuple of CurriculumTask
    seed, steps, abstract_every, window, trajectories : int
    keep_above, retire_below : float
    lattice : bool
        Abstract a generalisation lattice (its top and every subset's and policy's node), not
        only the top general policy.
    evaluations : "fine" or int
        When each learner's greedy policy is evaluated: ``"fine"`` (the default) on
        :func:`~polhom_logic.reuse.evaluation_schedule` of the task's budget (step 0, every
        500 steps to 10,000, at least every 1% of it); an int ``N`` at step 0 and then every
        ``steps // N`` primitive steps, at least 1,000. It sets the resolution of the steps to 90%.
    max_states : int or None
        At most this many abstract states per search (lattice node).
    prefer_weighted : bool
        Both learners take, among actions of equal value, the one of highest exploration
        weight (:func:`~polhom_logic.reuse.smdp_q_learning`); it changes nothing for the
        learner without memory (every primitive action weighs 1).
    action_set : {"utility", "all"}
        The skills a task is offered: those action-set control chooses by incremental
        utility over the recent history (thesis Chapter 5), or every stored skill, each
        weighted by its own utility there.
    second_level : bool
        Abstract CLEAN ROOMS tasks' policies over first-level skills into a second-level
        cleaning skill, and offer it on later cleaning tasks.
    source : str
        Where it was read from.
    name : str
        What it is called: a shipped curriculum's name, or its file's name without ``.toml``.
    text : str
        Its text (a checkpoint records its hash).

    Examples
    --------
    >>> c = shipped_curriculum()
    >>> len(c.tasks) >= 20, len({t.world for t in c.tasks}) >= 8
    (True, True)
    """

    tasks: tuple
    seed: int = 0
    steps: int = 60_000
    abstract_every: int = 3
    window: int = 6
    keep_above: float = 0.0
    retire_below: float = 0.0
    trajectories: int = 200
    lattice: bool = True
    evaluations: int | str = "fine"
    max_states: int | None = None
    prefer_weighted: bool = True
    action_set: str = "utility"
    second_level: bool = True
    source: str = "<curriculum>"
    name: str = "curriculum"
    text: str = field(default="", repr=False)

    @property
    def digest(self) -> str:
        return hashlib.sha256(self.text.encode()).hexdigest()[:16]


def _fail(source, where, msg) -> ParameterError:
    return ParameterError(f"{source}: {where}: {msg}")


def load_curriculum(path) -> Curriculum:
    """Read and check a curriculum TOML file (nothing in it is evaluated).

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    Curriculum

    Raises
    ------
    ParameterError
        Naming the file, the key and what was expected.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "bad.toml"
    >>> _ = p.write_text('[[task]]\\nworld = "e1_two_rooms"\\nkind = "fly"\\n')
    >>> load_curriculum(p)
    Traceback (most recent call last):
    ...
    polhom_logic.exceptions.ParameterError: ...bad.toml: task[0].kind: expected one of reach_door, reach_tile, pick_object, drop_object, clean_rooms, got 'fly'
    """
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
        data = tomllib.loads(text)
    except FileNotFoundError:
        raise ParameterError(f"{path}: no such curriculum file") from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ParameterError(f"{path}: not a TOML file: {exc}") from None
    return _curriculum(data, str(path), text, path.stem)


def _curriculum(data: dict, source: str, text: str, name: str) -> Curriculum:
    extra = sorted(set(data) - _KEYS)
    if extra:
        raise _fail(source, extra[0], f"unknown key (expected: {', '.join(sorted(_KEYS))})")
    ints = {"seed": (0, 2**32 - 1), "steps": (1000, 10**8), "abstract_every": (1, 10**4), "window": (2, 10**4),
            "trajectories": (10, 10**5), "max_states": (1, 10**6), "evaluations": (1, 10**4)}
    kw = {}
    if data.get("evaluations") == "fine":
        kw["evaluations"] = "fine"
    for k, (lo, hi) in ints.items():
        if k in data and not (k == "evaluations" and data[k] == "fine"):
            v = data[k]
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                what = f"'fine' or an int in {lo}..{hi}" if k == "evaluations" else f"an int in {lo}..{hi}"
                raise _fail(source, k, f"expected {what}, got {v!r}")
            kw[k] = v
    for k in ("lattice", "prefer_weighted", "second_level"):
        if k in data:
            if not isinstance(data[k], bool):
                raise _fail(source, k, f"expected true or false, got {data[k]!r}")
            kw[k] = data[k]
    if "action_set" in data:
        if data["action_set"] not in ("utility", "all"):
            raise _fail(source, "action_set", f"expected 'utility' or 'all', got {data['action_set']!r}")
        kw["action_set"] = data["action_set"]
    for k in ("keep_above", "retire_below"):
        if k in data:
            v = data[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not -1.0 <= v <= 1.0:
                raise _fail(source, k, f"expected a number in -1..1, got {v!r}")
            kw[k] = float(v)
    tasks = data.get("task")
    if not isinstance(tasks, list) or not tasks:
        raise _fail(source, "task", "expected at least one [[task]] table")
    out = []
    for i, t in enumerate(tasks):
        where = f"task[{i}]"
        if not isinstance(t, dict):
            raise _fail(source, where, "expected a table")
        bad = sorted(set(t) - {"world", "kind", "goal", "steps", "floors"})
        if bad:
            raise _fail(source, f"{where}.{bad[0]}", "unknown key (expected: world, kind, goal, steps, floors)")
        world = t.get("world")
        if not isinstance(world, str) or not world:
            raise _fail(source, f"{where}.world", f"expected a world (generate:FAMILY:SEED, a name or a .map file), got {world!r}")
        if world.startswith("generate:"):
            parts = world.split(":")
            if len(parts) != 3 or parts[1] not in FAMILIES or not parts[2].isdigit():
                raise _fail(source, f"{where}.world", f"expected generate:FAMILY:SEED with FAMILY one of "
                                                      f"{', '.join(FAMILIES)}, got {world!r}")
        kind = t.get("kind", "reach_door")
        if kind not in KINDS:
            raise _fail(source, f"{where}.kind", f"expected one of {', '.join(KINDS)}, got {kind!r}")
        if kind == "clean_rooms":
            if "goal" in t:
                raise _fail(source, f"{where}.goal", f"clean_rooms cleans every object of its world and takes no goal, "
                                                     f"got {t['goal']!r}")
            goal = None
        else:
            goal = t.get("goal", 0)
            if isinstance(goal, bool) or not isinstance(goal, int) or goal < 0:
                raise _fail(source, f"{where}.goal", f"expected a door, tile or object index, got {goal!r}")
        steps = t.get("steps")
        if steps is not None and (isinstance(steps, bool) or not isinstance(steps, int) or not 1000 <= steps <= 10**8):
            raise _fail(source, f"{where}.steps", f"expected an int in 1000..100000000, got {steps!r}")
        floors = t.get("floors")
        if floors is not None:
            if not world.startswith("generate:"):
                raise _fail(source, f"{where}.floors", f"only a generated world (generate:FAMILY:SEED) takes floors, "
                                                       f"got world {world!r}")
            if isinstance(floors, bool) or not isinstance(floors, int) or not 1 <= floors <= MAX_FLOORS:
                raise _fail(source, f"{where}.floors", f"expected an int in 1..{MAX_FLOORS}, got {floors!r}")
        out.append(CurriculumTask(world, kind, goal, steps, floors))
    return Curriculum(tuple(out), source=source, name=name, text=text, **kw)


def shipped_curriculum(name: str = "default") -> Curriculum:
    """A curriculum shipped with the package.

    Parameters
    ----------
    name : {"default", "household", "tower", "tower_floors"}
        ``default``: 24 REACH DOOR tasks over ten generated worlds; ``household``: REACH
        DOOR, PICK OBJECT and DROP OBJECT tasks, then CLEAN ROOMS, in ``chores`` worlds;
        ``tower``: the same with REACH TILE tasks (``tiles`` worlds) added, then CLEAN
        ROOMS in ``tower`` worlds of two or three floors; ``tower_floors``: ``tower`` with
        its first two cleaning towers two floors high and the other four three.

    Returns
    -------
    Curriculum

    Examples
    --------
    >>> shipped_curriculum().tasks[0].world, shipped_curriculum("tower").name
    ('generate:rooms:1', 'tower')
    >>> sorted({t.kind for t in shipped_curriculum("household").tasks})
    ['clean_rooms', 'drop_object', 'pick_object', 'reach_door']
    >>> [t.floors for t in shipped_curriculum("tower_floors").tasks if t.kind == "clean_rooms"]
    [2, 2, 3, 3, 3, 3]
    """
    ref = resources.files("polhom_logic.experiments.curricula") / f"{name}.toml"
    if not ref.is_file():
        raise ParameterError(f"curriculum: no shipped curriculum {name!r}")
    text = ref.read_text(encoding="utf-8")
    return _curriculum(tomllib.loads(text), f"<curriculum {name}>", text, name)


