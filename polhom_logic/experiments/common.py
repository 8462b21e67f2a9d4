"""What every experiment shares: learning its base policies, writing its outputs, a progress bar."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._io import atomic_write_json, atomic_write_text
from ..domain import GridWorld, load_map
from ..exceptions import PolhomError
from ..learning import q_learning, value_iteration
from ..policy import policy_graph, save_policy
from ..rules import export_ruleset

__all__ = ["PolicySpec", "learn_policies", "write_general", "progress_bar", "check_jobs", "check_runs", "Timer"]


@dataclass(frozen=True)
class PolicySpec:
    """One base policy to learn: a world (built-in name or map file), a task, the dynamics."""

    id: str
    world: str
    task: object
    stochastic: bool = False

    def build(self) -> GridWorld:
        return GridWorld(load_map(self.world), self.task, stochastic=self.stochastic)


def check_jobs(jobs) -> int:
    if not isinstance(jobs, (int, np.integer)) or jobs < 1:
        raise PolhomError(f"jobs: expected a positive number of processes, got {jobs!r}")
    return int(jobs)


def check_runs(runs) -> int:
    if not isinstance(runs, (int, np.integer)) or runs < 1:
        raise PolhomError(f"runs: expected a positive number of runs, got {runs!r}")
    return int(runs)


def _learn(spec: PolicySpec, seed: int, source: str, steps: int):
    tic = time.perf_counter()
    world = spec.build()
    if source == "optimal":
        q = value_iteration(world)[1]
        info = {"source": "value iteration", "steps": 0, "value_gap": 0.0, "optimal": True}
    else:
        res = q_learning(world, steps=steps, seed=seed, stop_when_optimal=True)
        q = res.q
        info = {"source": "q-learning", "steps": int(res.steps), "value_gap": float(res.value_gap), "optimal": bool(res.optimal)}
    graph = policy_graph(world, q)
    graph.graph["policy_id"] = spec.id
    info.update({"id": spec.id, "world": world.grid.name, "task": spec.task.to_dict(), "stochastic": spec.stochastic,
                 "states": world.n_states, "seconds": round(time.perf_counter() - tic, 3)})
    return graph, info


def learn_policies(specs: list[PolicySpec], *, seed: int = 0, jobs: int = 1, source: str = "learned",
                   steps: int = 10_000_000, out: str | os.PathLike | None = None):
    """Learn every policy of ``specs`` (in parallel processes with ``jobs`` > 1).

    ``source`` is ``"learned"`` (Q-learning until the greedy policy is optimal, within
    the world's tolerance, or ``steps`` run out) or ``"optimal"`` (value iteration).
    Policy ``k`` is learned with seed ``seed * 1000 + k``, so the result does not depend
    on ``jobs``. With ``out`` the policy files are written to ``out/policies/ID.json``.
    """
    if source not in ("learned", "optimal"):
        raise PolhomError(f"source: expected 'learned' or 'optimal', got {source!r}")
    jobs = check_jobs(jobs)
    seeds = [seed * 1000 + k for k in range(len(specs))]
    if jobs > 1 and len(specs) > 1:
        from joblib import Parallel, delayed
        pairs = Parallel(n_jobs=min(jobs, len(specs)))(delayed(_learn)(s, k, source, steps) for s, k in zip(specs, seeds))
    else:
        pairs = [_learn(s, k, source, steps) for s, k in zip(specs, seeds)]
    graphs = [g for g, _ in pairs]
    infos = [i for _, i in pairs]
    if out is not None:
        folder = Path(out) / "policies"
        folder.mkdir(parents=True, exist_ok=True)
        for g, i in zip(graphs, infos):
            path = folder / f"{i['id']}.json"
            save_policy(g, path)
            i["path"] = str(path)
    return graphs, infos


def write_general(general, out: str | os.PathLike, name: str, *, regions: bool = True) -> dict:
    """Write a general policy (``NAME.json``), its rules (``.txt``, ``.md``, ``.tex``) and region plot."""
    from ..abstraction import save_skill

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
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


def write_results(out: str | os.PathLike, results: dict, markdown: str) -> None:
    out = Path(out)
    atomic_write_json(out / "results.json", results)
    atomic_write_text(out / "results.md", markdown)


def progress_bar(total: int, desc: str, enabled: bool = True):
    """A tqdm progress bar (on stderr), or a silent stand-in."""
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, disable=not enabled, leave=False, dynamic_ncols=True)


class Timer:
    def __init__(self):
        self.t0 = time.perf_counter()
        self.parts: dict = {}
        self._last = self.t0

    def mark(self, name: str) -> None:
        now = time.perf_counter()
        self.parts[name] = round(now - self._last, 3)
        self._last = now

    @property
    def total(self) -> float:
        return round(time.perf_counter() - self.t0, 3)
