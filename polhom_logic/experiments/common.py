"""What every experiment shares: learning its base policies, writing its outputs, a progress bar."""

from __future__ import annotations

import logging
import math
import os
import time
from pathlib import Path

import numpy as np

from .._io import atomic_write_json, atomic_write_text, file_sha256
from .._parallel import BACKENDS, MAX_JOBS, Pending, check_backend, check_jobs, on_engine, parallel_map, submit_map
from ..exceptions import ParameterError
from ..policy import save_policy
from .tasks import PolicySpec, learn_task

__all__ = ["PolicySpec", "learn_policies", "start_learning", "learned_policies", "write_general", "progress_bar", "check_jobs", "check_runs", "check_q_init", "Timer",
           "parallel_map", "submit_map", "on_engine", "check_backend", "tidy_rows", "BACKENDS", "MAX_RUNS", "MAX_JOBS"]

log = logging.getLogger(__name__)

MAX_RUNS = 10_000


def check_runs(runs) -> int:
    """``runs`` as an int, checked: a number of runs from 1 to :data:`MAX_RUNS`.

    Parameters
    ----------
    runs : int

    Returns
    -------
    int

    Examples
    --------
    >>> check_runs(0)
    Traceback (most recent call last):
    ...
    polhom_logic.exceptions.ParameterError: runs: expected a number of runs from 1 to 10000, got 0
    """
    if isinstance(runs, bool) or not isinstance(runs, (int, np.integer)) or not 1 <= runs <= MAX_RUNS:
        raise ParameterError(f"runs: expected a number of runs from 1 to {MAX_RUNS}, got {runs!r}")
    return int(runs)


def check_q_init(q_init, name: str = "q_init") -> float:
    """``q_init`` as a float, checked: every condition's initial action value, a finite number.

    The experiments start every value at 0 (:data:`~polhom_logic.experiments.LEARNER`):
    above what a tried action is worth while the goal's value has not reached it, so the
    learner explores by optimism. The floor, ``-0.25 / (1 - 0.99) = -25`` (the return of
    never finishing), is a learner with no optimism (``docs/results.md``, "what limits").

    Parameters
    ----------
    q_init : float
    name : str
        The parameter the message names.

    Returns
    -------
    float

    Examples
    --------
    >>> check_q_init(-25)
    -25.0
    >>> check_q_init(float("nan"))
    Traceback (most recent call last):
    ...
    polhom_logic.exceptions.ParameterError: q_init: expected a finite number, got nan
    """
    ok = isinstance(q_init, (int, float, np.integer, np.floating)) and not isinstance(q_init, bool)
    if not ok or not math.isfinite(q_init):
        raise ParameterError(f"{name}: expected a finite number, got {q_init!r}")
    return float(q_init)


def learn_policies(specs: list[PolicySpec], *, seed: int = 0, jobs: int = 1, source: str = "learned",
                   steps: int = 10_000_000, out: str | os.PathLike | None = None, backend: str = "loky",
                   scheduler: str | None = None):
    """Learn every policy of ``specs`` (in parallel processes with ``jobs`` > 1).

    ``source`` is ``"learned"`` (Q-learning until the greedy policy is optimal, within
    the world's tolerance, or ``steps`` run out) or ``"optimal"`` (value iteration).
    Policy ``k`` is learned with seed ``seed * 1000 + k``, so the result does not depend
    on ``jobs`` or the ``backend`` (see :func:`parallel_map`). With ``out`` the policy files
    are written to ``out/policies/ID.json``.

    Parameters
    ----------
    specs : list of PolicySpec
    seed : int
    jobs : int
    source : {"learned", "optimal"}
    steps : int
        Q-learning's budget per policy.
    out : path, optional
    backend, scheduler
        See :func:`parallel_map`.

    Returns
    -------
    graphs : list of networkx.MultiDiGraph
        Each with ``policy_id``, ``converged`` and ``value_gap``.
    infos : list of dict
        Per policy: source, steps, value gap, optimal, world, task, seconds (and ``path``).

    Examples
    --------
    >>> from polhom_logic.domain import ReachDoor
    >>> graphs, infos = learn_policies([PolicySpec("d0", "e1_two_rooms", ReachDoor(goal=0), False)], source="optimal")
    >>> graphs[0].graph["policy_id"], infos[0]["optimal"]
    ('d0', True)
    """
    return learned_policies(start_learning(specs, seed=seed, jobs=jobs, source=source, steps=steps, backend=backend,
                                           scheduler=scheduler), out=out)


def start_learning(specs: list[PolicySpec], *, seed: int = 0, jobs: int = 1, source: str = "learned",
                   steps: int = 10_000_000, backend: str = "loky", scheduler: str | None = None) -> Pending:
    """:func:`learn_policies`'s first half: start learning (in the background on the local pool) and return at once.

    Parameters
    ----------
    specs, seed, jobs, source, steps, backend, scheduler
        As for :func:`learn_policies`.

    Returns
    -------
    Pending
        For :func:`learned_policies`.

    Examples
    --------
    >>> from polhom_logic.domain import ReachDoor
    >>> pending = start_learning([PolicySpec("d0", "e1_two_rooms", ReachDoor(goal=0), False)], source="optimal")
    >>> graphs, infos = learned_policies(pending)
    >>> infos[0]["id"]
    'd0'
    """
    if source not in ("learned", "optimal"):
        raise ParameterError(f"source: expected 'learned' or 'optimal', got {source!r}")
    seeds = [seed * 1000 + k for k in range(len(specs))]
    return submit_map(learn_task, [(s, k, source, steps) for s, k in zip(specs, seeds)], jobs=jobs,
                      backend=backend, scheduler=scheduler)


def learned_policies(pending: Pending, *, out: str | os.PathLike | None = None):
    """:func:`learn_policies`'s second half: wait for the policies :func:`start_learning` started, and write them.

    Parameters
    ----------
    pending : Pending
    out : path, optional
        As for :func:`learn_policies`.

    Returns
    -------
    graphs, infos
        As for :func:`learn_policies`.

    Examples
    --------
    >>> import tempfile
    >>> from polhom_logic.domain import ReachDoor
    >>> pending = start_learning([PolicySpec("d1", "e1_two_rooms", ReachDoor(goal=0), False)], source="optimal")
    >>> with tempfile.TemporaryDirectory() as d:
    ...     graphs, infos = learned_policies(pending, out=d)
    ...     infos[0]["path"].endswith("policies/d1.json")
    True
    """
    pairs = list(pending.results())
    graphs = [g for g, _ in pairs]
    infos = [i for _, i in pairs]
    for i in infos:
        log.info("policy %s: %s, %d steps, value gap %.3g, %.2f s", i["id"], i["source"], i["steps"], i["value_gap"], i["seconds"])
        if not i["optimal"]:
            log.warning("policy %s did not converge: value gap %.3g after %d steps", i["id"], i["value_gap"], i["steps"])
    if out is not None:
        folder = Path(out) / "policies"
        folder.mkdir(parents=True, exist_ok=True)
        for g, i in zip(graphs, infos):
            path = folder / f"{i['id']}.json"
            save_policy(g, path)
            i["path"] = str(path)
    return graphs, infos


def write_general(general, out: str | os.PathLike, name: str, *, regions: bool = True, policy_files=None) -> dict:
    """Write a general policy (``NAME.json``), its rules (``.txt``, ``.md``, ``.tex``) and region plot.

    Parameters
    ----------
    general : GeneralPolicy
    out : path
        The folder.
    name : str
        The skill's name and the files' stem.
    regions : bool
        Also the region plot (needs matplotlib).
    policy_files : dict, optional
        ``policy_id`` -> the file :func:`learn_policies` wrote it to (with ``out``): each
        mapping records its policy's file and SHA-256, so ``polhom verify`` pairs them
        whatever they are called later.

    Returns
    -------
    dict
        What was written: ``skill``, ``rules_text``, ``rules_markdown``, ``rules_latex``, ``regions``.

    Examples
    --------
    >>> import tempfile
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> with tempfile.TemporaryDirectory() as d:
    ...     sorted(write_general(load_reach_door_skill(), d, "reach_door", regions=False))
    ['rules_latex', 'rules_markdown', 'rules_text', 'skill']
    """
    import dataclasses

    from ..abstraction import save_skill
    from ..rules import export_ruleset

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    general = dataclasses.replace(general, name=name)
    if policy_files:
        general.mappings = [dataclasses.replace(m, file=str(policy_files[m.name]), sha256=file_sha256(policy_files[m.name]))
                            if m.name in policy_files else m for m in general.mappings]
    paths = {"skill": str(out / f"{name}.json")}
    save_skill(general, paths["skill"])
    for fmt, ext in (("text", "txt"), ("markdown", "md"), ("latex", "tex")):
        p = out / f"{name}_rules.{ext}"
        atomic_write_text(p, export_ruleset(general.ruleset, fmt))
        paths[f"rules_{fmt}"] = str(p)
    if regions:
        try:
            from ..plots import save_region_plot
            p = out / f"{name}_regions.png"
            save_region_plot(general, p, title=f"{name}: states covered ({len(general.states)} abstract states)")
            paths["regions"] = str(p)
        except ImportError:          # matplotlib is the optional 'plot' extra
            paths["regions"] = None
    return paths


def tidy_rows(results: dict) -> list[dict]:
    """The results as a tidy table: one row per (world, condition), or per candidate set of task types.

    Columns are plain numbers and strings (``results.csv``; ``pandas.read_csv`` reads it).

    Parameters
    ----------
    results : dict
        The content of an experiment's ``results.json``.

    Returns
    -------
    list of dict

    Examples
    --------
    >>> tidy_rows({"experiment": "E1", "seed": 0, "worlds": {}})
    []
    """
    rows = []
    for world, conds in results.get("worlds", {}).items():
        for cond, s in conds.items():
            if cond.startswith("_"):
                continue
            row = {"experiment": results["experiment"], "seed": results["seed"], "world": world, "condition": cond}
            vs = s.get("vs_primitive") or {}
            for level in ("steps_to_50", "steps_to_90", "steps_to_99"):
                if level not in s:
                    continue
                st = s[level]
                for k in ("censored_mean", "km_median", "reached", "runs", "mean", "std", "median"):
                    row[f"{level}_{k}"] = st.get(k)
                ci = st.get("ci") or (None, None)
                row[f"{level}_ci_low"], row[f"{level}_ci_high"] = ci
                v = vs.get(level) or {}
                row[f"{level}_ratio"] = v.get("ratio", s.get(f"{level}_ratio"))
                row[f"{level}_ratio_bound"] = v.get("ratio_bound")
                rci = v.get("ratio_ci") or (None, None)
                row[f"{level}_ratio_ci_low"], row[f"{level}_ratio_ci_high"] = rci
                row[f"{level}_mannwhitney_p"] = v.get("mannwhitney_p")
            row.update(jumpstart=s.get("jumpstart"), asymptotic=s.get("asymptotic"), auc=s["auc"],
                       transfer_ratio=vs.get("transfer_ratio"), final_return=s["final_return"],
                       optimal_return=s["optimal_return"])
            rows.append(row)
    for c in results.get("candidates", []):
        rows.append({"experiment": results["experiment"], "seed": results["seed"], "set": " ".join(c["set"]),
                     **{k: c[k] for k in ("utility", "stderr", "saved", "complexity", "penalty")}})
    return rows


def write_results(out: str | os.PathLike, results: dict, markdown: str) -> None:
    """``results.json``, ``results.md`` and the tidy ``results.csv`` (:func:`tidy_rows`), each written atomically."""
    import csv
    import io

    out = Path(out)
    atomic_write_json(out / "results.json", results)
    atomic_write_text(out / "results.md", markdown)
    rows = tidy_rows(results)
    if rows:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows({k: ("" if v is None else v) for k, v in r.items()} for r in rows)
        atomic_write_text(out / "results.csv", buf.getvalue())


def progress_bar(total: int, desc: str, enabled: bool = True):
    """A tqdm progress bar (on stderr), or a silent stand-in.

    Parameters
    ----------
    total : int
    desc : str
    enabled : bool

    Returns
    -------
    tqdm.tqdm or a stand-in with the same ``update``, ``set_postfix_str`` and ``close``

    Examples
    --------
    >>> bar = progress_bar(3, "runs", False)
    >>> bar.update(1); bar.close()
    """
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, disable=not enabled, leave=False, dynamic_ncols=True)


class Timer:
    """Wall time per named part of an experiment, and in all.

    Examples
    --------
    >>> t = Timer()
    >>> t.mark("learn")
    >>> list(t.parts), t.total >= t.parts["learn"]
    (['learn'], True)
    """
    def __init__(self):
        self.t0 = time.perf_counter()
        self.parts: dict = {}
        self._last = self.t0

    def mark(self, name: str) -> None:
        now = time.perf_counter()
        self.parts[name] = round(now - self._last, 3)
        self._last = now
        log.info("%s: %.1f s", name.replace("_", " "), self.parts[name])

    @property
    def total(self) -> float:
        return round(time.perf_counter() - self.t0, 3)
