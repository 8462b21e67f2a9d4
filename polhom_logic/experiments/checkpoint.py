"""Finished learning runs kept on disk, so an experiment stopped part-way resumes where it stopped.

Each run of a condition is seeded on its own (``seed * 100000 + r``), so a finished run
can be stored and read back instead of repeated: its file is named by a fingerprint of
everything the run depends on — the world's model, the condition's options (every array
they carry), the learner's settings and the run's seed. A rerun of the same command finds
the runs it already did, whatever ``--jobs`` or backend it now uses; anything changed gives
another fingerprint, and the run is done again. The files are ``.npz`` (read without
pickles: nothing in them is executed), written atomically.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from .._io import atomic_write_npz, read_npz
from ..reuse import Curve

__all__ = ["RUNS_FOLDER", "condition_fingerprint", "load_run", "save_run"]

#: where an experiment's output folder keeps its finished runs
RUNS_FOLDER = ".runs"


def _feed(h, value) -> None:
    if isinstance(value, np.ndarray):
        h.update(f"{value.dtype.str}{value.shape}".encode())
        h.update(np.ascontiguousarray(value).tobytes())
    elif isinstance(value, (list, tuple)):
        h.update(f"[{len(value)}".encode())
        for v in value:
            _feed(h, v)
    elif isinstance(value, dict):
        h.update(f"{{{len(value)}".encode())
        for k in sorted(value, key=str):
            h.update(str(k).encode())
            _feed(h, value[k])
    elif hasattr(value, "__dict__") and not isinstance(value, type):
        h.update(type(value).__name__.encode())
        _feed(h, vars(value))
    else:
        h.update(repr(value).encode())


def condition_fingerprint(world, options, settings: dict) -> str:
    """A digest of what every run of a condition depends on, but its seed.

    Parameters
    ----------
    world : MDP
        Its model arrays (``kernel_arrays``) and start states enter the digest.
    options : list of Option
        Every attribute of every option (names, arrays, weights).
    settings : dict
        The learner's keyword arguments.

    Returns
    -------
    str

    Examples
    --------
    >>> from polhom_logic.domain import GridWorld, ReachDoor
    >>> w = GridWorld("e1_two_rooms", ReachDoor(goal=0))
    >>> a = condition_fingerprint(w, [], {"steps": 1000})
    >>> a == condition_fingerprint(w, [], {"steps": 1000}), a == condition_fingerprint(w, [], {"steps": 2000})
    (True, False)
    """
    h = hashlib.sha256()
    _feed(h, list(world.kernel_arrays))
    _feed(h, np.asarray(world.start_states))
    _feed(h, list(options))
    h.update(json.dumps(settings, sort_keys=True, default=repr).encode())
    return h.hexdigest()[:32]


def _path(folder, fingerprint: str, run_seed: int) -> Path:
    return Path(folder) / f"{fingerprint}_{int(run_seed)}.npz"


def save_run(folder, fingerprint: str, run_seed: int, curve: Curve, option_calls, steps) -> None:
    """Keep one finished run (its curve, option calls and steps) in ``folder``.

    Parameters
    ----------
    folder : path
        Made if missing.
    fingerprint : str
        :func:`condition_fingerprint` of the run's world, options and settings.
    run_seed : int
    curve : Curve
    option_calls, steps : int
        What :func:`~polhom_logic.reuse.smdp_q_learning` reported.

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> save_run(d, "abc", 7, Curve(np.array([1.0]), np.array([99.0]), 100.0, -25.0), 0, 1000)
    >>> os.listdir(d)
    ['abc_7.npz']
    """
    atomic_write_npz(_path(folder, fingerprint, run_seed), steps=curve.steps, returns=curve.returns,
                     optimal=np.float64(curve.optimal), floor=np.float64(curve.floor),
                     option_calls=np.asarray(option_calls), primitive_steps=np.asarray(steps))


def load_run(folder, fingerprint: str, run_seed: int):
    """``(curve, option_calls, steps)`` of a run :func:`save_run` kept, or ``None`` (absent or unreadable: done again).

    Parameters
    ----------
    folder : path
    fingerprint : str
    run_seed : int

    Returns
    -------
    tuple or None

    Examples
    --------
    >>> import tempfile
    >>> c = Curve(np.array([1.0, 2.0]), np.array([50.0, 99.0]), 100.0, -25.0)
    >>> d = tempfile.mkdtemp()
    >>> save_run(d, "abc", 7, c, 3, 2000)
    >>> curve, calls, steps = load_run(d, "abc", 7)
    >>> curve.returns.tolist(), int(calls), int(steps), load_run(d, "abc", 8)
    ([50.0, 99.0], 3, 2000, None)
    """
    path = _path(folder, fingerprint, run_seed)
    if not path.is_file():
        return None
    try:
        f = read_npz(path)
        curve = Curve(f["steps"], f["returns"], float(f["optimal"]), float(f["floor"]))
        return curve, f["option_calls"].item(), f["primitive_steps"].item()
    except (OSError, ValueError, KeyError):
        return None
