"""Experiments configured from a TOML file: ``polhom run --config exp.toml``.

A file names one experiment and the settings it changes; anything it leaves out keeps the
experiment's default. Every key is checked (its name, type and range) before any work
starts, and a fault is one line naming the file and the key. A world or grammar that is
not built in is a file, relative to the TOML file's folder; each is read (and a training
world's goal doors checked) before any work starts too.

.. code-block:: toml

    experiment = "E1"            # E1 E2 E3 E4 E5 E6
    runs = 10
    seed = 3
    steps = 100000               # primitive steps per learning run
    q_init = -25.0               # every condition's initial action value (default 0)
    option_q_init = -25.0        # the options' own (default: q_init's)
    epsilon = 0.0                # the homomorphism's approximation bound
    grammar = "door"             # or a .grammar file
    conditions = ["primitive", "general"]
    novel = ["e1_novel_two_rooms", "maps/my_world.map"]

    [[training]]                 # the base policies: a world and its goal doors
    world = "e1_two_rooms"
    goals = [0]

Examples
--------
>>> import pathlib, tempfile
>>> p = pathlib.Path(tempfile.mkdtemp()) / "exp.toml"
>>> _ = p.write_text('experiment = "E1"\\nruns = 2\\nnovel = ["e1_novel_two_rooms"]\\n'
...                  '[[training]]\\nworld = "e1_two_rooms"\\ngoals = [0]\\n')
>>> name, kwargs = load_config(p)
>>> name, kwargs["runs"], kwargs["training"]
('E1', 2, (('e1_two_rooms', (0,)),))
"""

from __future__ import annotations

import math
import os
import tomllib
from pathlib import Path

from ..exceptions import ParameterError
from .common import MAX_RUNS
from ..reuse.options import OPTION_STARTS
from .reuse import CONDITIONS

__all__ = ["load_config", "run_config", "EXPERIMENTS"]

EXPERIMENTS = ("E1", "E2", "E3", "E4", "E5", "E6")


def _int(lo, hi):
    def check(v):
        return isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi, f"an integer from {lo:,} to {hi:,}"
    return check


def _unit(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v < 1, "a number in [0, 1)"


def _str(v):
    return isinstance(v, str) and 0 < len(v) <= 4096, "a non-empty string"


def _strings(v):
    return isinstance(v, list) and len(v) > 0 and all(_str(x)[0] for x in v), "a non-empty list of strings"


def _conditions(v):
    ok = isinstance(v, list) and v and all(c in CONDITIONS for c in v) and len(set(v)) == len(v)
    return ok, f"a list of distinct conditions from {', '.join(CONDITIONS)}"


def _training(v):
    ok = (isinstance(v, list) and v and all(isinstance(t, dict) and set(t) == {"world", "goals"} and _str(t["world"])[0]
                                            and isinstance(t["goals"], list) and t["goals"]
                                            and all(_int(0, 1000)(g)[0] for g in t["goals"]) for t in v))
    return ok, "[[training]] tables, each with 'world' (a string) and 'goals' (a list of door indices)"


def _number(v):
    return (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)), "a finite number"


def _source(v):
    return v in ("learned", "optimal"), "'learned' or 'optimal'"


def _learner(v):
    return v in ("strong", "thesis"), "'strong' or 'thesis'"


def _option_start(v):
    return v in OPTION_STARTS, "'any' or 'top'"


COMMON = {"experiment": _str, "seed": _int(0, 2**32 - 1), "source": _source, "trajectories": _int(1, 10**6)}
REUSE = {"runs": _int(1, MAX_RUNS), "steps": _int(1, 10**10), "max_states": _int(1, 10**6), "q_init": _number,
         "option_q_init": _number}
KEYS = {
    "E1": {**COMMON, **REUSE, "epsilon": _unit, "grammar": _str, "conditions": _conditions, "novel": _strings,
           "training": _training},
    "E3": {**COMMON, **REUSE, "door_training": _training, "learner": _learner,  # learner: "strong" or "thesis"
           "option_start": _option_start},
    "E6": {**COMMON, **REUSE, "door_training": _training, "object_training": _strings, "learner": _learner,
           "option_start": _option_start},
    "E4": {**COMMON, "epsilon": _unit, "worlds": _strings, "eval_trajectories": _int(1, 10**6)},
}
KEYS["E2"], KEYS["E5"] = KEYS["E1"], KEYS["E4"]


def load_config(path: str | os.PathLike) -> tuple[str, dict]:
    r"""``(experiment, keyword arguments of its runner)`` from a TOML file, every key checked.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    experiment : str
    kwargs : dict

    Raises
    ------
    ParameterError
        Naming the file and the key (or the TOML syntax error's line and column).

    Examples
    --------
    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "exp.toml")
    ...     _ = open(p, "w").write('experiment = "E1"\nruns = 3\nnovel = ["e1_novel_two_rooms"]\n')
    ...     load_config(p)
    ('E1', {'runs': 3, 'novel': ('e1_novel_two_rooms',)})
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_bytes().decode("utf-8"))
    except OSError as exc:
        raise ParameterError(f"{path}: cannot read the experiment file ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise ParameterError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: not valid TOML ({' '.join(str(exc).split())})") from None
    name = data.get("experiment")
    if name not in EXPERIMENTS:
        raise ParameterError(f"{path}: experiment: expected one of {', '.join(EXPERIMENTS)}, got {name!r:.60}")
    allowed = KEYS[name]
    for key, value in data.items():
        if key not in allowed:
            raise ParameterError(f"{path}: {key}: not a setting of {name} (known: {', '.join(sorted(allowed))})")
        ok, what = allowed[key](value)
        if not ok:
            raise ParameterError(f"{path}: {key}: expected {what}, got {value!r:.80}")
    _resolve_files(data, path)
    kwargs = {k: v for k, v in data.items() if k != "experiment"}
    for key in ("training", "door_training"):
        if key in kwargs:
            kwargs[key] = tuple((t["world"], tuple(t["goals"])) for t in kwargs[key])
    for key in ("novel", "object_training", "worlds"):
        if key in kwargs:
            kwargs[key] = tuple(kwargs[key])
    if "conditions" in kwargs:
        kwargs["conditions"] = tuple(kwargs["conditions"])
    return name, kwargs


def _resolve_files(data: dict, path: Path) -> None:
    """Make every world and grammar file of ``data`` a path from the TOML file's folder, and read each once.

    A built-in world or shipped grammar is kept by name; anything else is a file, relative to
    the folder of ``path``. A file that does not load, or a goal door a world lacks, is a
    one-line error naming the TOML file and the key, before any work starts.
    """
    from ..domain import list_worlds, load_map
    from ..exceptions import PolhomError
    from ..features import list_grammars, load_grammar

    base, builtin = path.parent, set(list_worlds())

    def local(name: str, known) -> str:
        return name if name in known or Path(name).is_absolute() else str(base / name)

    def world(name: str, key: str):
        try:
            return load_map(name)
        except PolhomError as exc:
            raise ParameterError(f"{path}: {key}: {exc}") from None

    for key in ("novel", "object_training", "worlds"):
        if key in data:
            data[key] = [local(v, builtin) for v in data[key]]
            for i, v in enumerate(data[key]):
                world(v, f"{key}[{i}]")
    for key in ("training", "door_training"):
        for i, t in enumerate(data.get(key, [])):
            t["world"] = local(t["world"], builtin)
            grid = world(t["world"], f"{key}[{i}].world")
            bad = [g for g in t["goals"] if g >= len(grid.doors)]
            if bad:
                raise ParameterError(f"{path}: {key}[{i}].goals: world {grid.name!r} has doors 0..{len(grid.doors) - 1}, "
                                     f"got {bad[0]}")
    if "grammar" in data:
        data["grammar"] = local(data["grammar"], set(list_grammars()))
        try:
            load_grammar(data["grammar"])
        except PolhomError as exc:
            raise ParameterError(f"{path}: grammar: {exc}") from None


def run_config(path: str | os.PathLike, out, **where) -> dict:
    r"""Run the experiment a TOML file describes into ``out``.

    Parameters
    ----------
    path : str or os.PathLike
    out : path
    **where
        ``jobs``, ``backend``, ``scheduler``, ``progress``, and flags that win over the file
        (``runs``, ``seed``, ``steps``, ``source``).

    Returns
    -------
    dict
        The content of ``results.json``.

    Examples
    --------
    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "exp.toml")
    ...     _ = open(p, "w").write('experiment = "E1"\nruns = 1\nsteps = 2000\nsource = "optimal"\nmax_states = 5\n'
    ...                            'trajectories = 20\nnovel = ["e1_novel_two_rooms"]\nconditions = ["primitive"]\n')
    ...     r = run_config(p, os.path.join(d, "out"), progress=False)
    >>> r["experiment"], list(r["worlds"])
    ('E1', ['e1_novel_two_rooms'])
    """
    from .clean import run_clean
    from .reuse import run_reuse
    from .task_types import run_task_types

    name, kwargs = load_config(path)
    if name in ("E1", "E2"):
        return run_reuse(out, stochastic=name == "E2", **kwargs, **where)
    if name in ("E3", "E6"):
        return run_clean(out, experiment=name, **kwargs, **where)
    return run_task_types(out, stochastic=name == "E5", **kwargs, **where)
