"""E4 and E5 (thesis Chapter 7): task types from Task 1 and Task 2 policies in three worlds.

Six base policies — REACH DOOR G (Task 1) and REACH DOOR G while keeping away from the
room's other door (Task 2) in ``e4_types_open``, ``e4_types_pillars`` and
``e4_types_walls`` — are learned, abstracted into GP1, split, and scored
(:func:`~polhom_logic.utility.identify_task_types`). E5 is the same in stochastic
worlds with the approximate homomorphism (``epsilon = 0.2``).
"""

from __future__ import annotations

from pathlib import Path

from ..domain import ReachDoor, load_map
from ..utility import identify_task_types
from .common import PolicySpec, Timer, learn_policies, on_engine, progress_bar, write_general, write_results

__all__ = ["E4_WORLDS", "task_type_specs", "run_task_types"]

E4_WORLDS = ("e4_types_open", "e4_types_pillars", "e4_types_walls")


def task_type_specs(stochastic: bool = False, worlds=E4_WORLDS) -> list[PolicySpec]:
    """The six policies of E4 (or E5): ``WORLD_task1`` and ``WORLD_task2`` for each world.

    Parameters
    ----------
    stochastic : bool
    worlds : sequence of str

    Returns
    -------
    list of PolicySpec

    Examples
    --------
    >>> [s.id for s in task_type_specs()][:2]
    ['open_task1', 'open_task2']
    """
    specs = []
    for w in worlds:
        goal = load_map(w).goal_door
        short = w.removeprefix("e4_types_")
        for t in (1, 2):
            specs.append(PolicySpec(f"{short}_task{t}", w, ReachDoor(goal=goal, avoid_other_doors=t == 2), stochastic))
    return specs


@on_engine
def run_task_types(out, *, stochastic: bool = False, seed: int = 0, jobs: int = 1, source: str = "learned",
                   epsilon: float | None = None, trajectories: int | None = None, eval_trajectories: int = 1000,
                   progress: bool = True, worlds=E4_WORLDS, backend: str = "loky", scheduler: str | None = None) -> dict:
    """Run E4 (``stochastic=False``) or E5 and write its outputs into ``out``.

    Parameters
    ----------
    out : path
    stochastic : bool
    seed, jobs : int
    source : {"learned", "optimal"}
    epsilon : float, optional
    trajectories : int, optional
        Trajectories per policy for the search's utility.
    eval_trajectories : int
        Trajectories per policy to score candidate sets.
    progress : bool
    worlds : sequence of str
    backend, scheduler
        Where the policies are learned (see :func:`~polhom_logic.experiments.common.parallel_map`).

    Returns
    -------
    dict
        The content of ``results.json``.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     r = run_task_types(d, source="optimal", trajectories=20, eval_trajectories=50, progress=False,
    ...                        worlds=("e4_types_open",))
    >>> r["experiment"], len(r["policies"])
    ('E4', 2)
    """
    name = "E5" if stochastic else "E4"
    eps = (0.2 if stochastic else 0.0) if epsilon is None else float(epsilon)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    timer = Timer()
    specs = task_type_specs(stochastic, worlds)
    bar = progress_bar(3, name, progress)
    bar.set_postfix_str("learning 6 policies")
    graphs, infos = learn_policies(specs, seed=seed, jobs=jobs, source=source, out=out, backend=backend, scheduler=scheduler)
    timer.mark("learn")
    bar.update(1)
    bar.set_postfix_str("abstracting GP1")
    log = []

    def note(msg: str) -> None:
        log.append(msg)
        bar.set_postfix_str(msg[:60])

    # as E1-E3 and E6 do: a policy that did not converge is used and flagged, not refused
    tt = identify_task_types(graphs, epsilon=eps, seed=seed, trajectories=trajectories,
                             eval_trajectories=eval_trajectories, progress=note, allow_unconverged=True)
    timer.mark("abstract_and_split")
    bar.update(1)
    general = {}
    for node in tt.nodes():
        paths = write_general(node.general, out / "general", node.name, regions=node in tt.chosen or node is tt.root)
        general[node.name] = {"policies": [tt.names[i] for i in node.policies], "abstract_states": len(node.general.states),
                              "coverage": node.general.coverage(), "stopped": node.result.stopped, "files": paths}
    timer.mark("write")
    bar.update(1)
    bar.close()

    single = next(u for names, u in tt.candidates if names == [tt.root.name])
    splits = [(names, u) for names, u in tt.candidates if names != [tt.root.name]]
    best_split = splits[0] if splits else None
    expected = [[s.id for s in specs if s.task.avoid_other_doors == t2] for t2 in (False, True)]
    found = sorted(sorted(t) for t in tt.task_types)
    results = {
        "experiment": name, "seed": seed, "stochastic": stochastic, "epsilon": eps, "source": source,
        "policies": infos,
        "utility_single": single.to_dict(),
        "utility_split": None if best_split is None else {"set": best_split[0], **best_split[1].to_dict()},
        "chosen": [n.name for n in tt.chosen],
        "task_types": tt.task_types,
        "expected_task_types": expected,
        "task_types_match": found == sorted(sorted(t) for t in expected),
        "split_beats_single": best_split is not None and best_split[1].value > single.value,
        "candidates": [{"set": names, "utility": u.value, "stderr": u.stderr, "saved": u.saved,
                        "complexity": u.complexity, "penalty": u.penalty} for names, u in tt.candidates],
        "conflicts": None if tt.root.conflicts is None else tt.root.conflicts.round(4).tolist(),
        "general_policies": general,
        "unconverged": tt.root.general.search.get("unconverged", []),
        "log": log,
        "seconds": {**timer.parts, "total": timer.total},
    }
    write_results(out, results, _markdown(results))
    return results


def _markdown(r: dict) -> str:
    lines = [f"# {r['experiment']}: task types ({'stochastic, ε = ' + str(r['epsilon']) if r['stochastic'] else 'deterministic'})",
             "", f"seed {r['seed']}; policies from {r['source']}; {r['seconds']['total']:.1f} s", ""]
    if r.get("unconverged"):
        gaps = {p["id"]: p["value_gap"] for p in r["policies"]}
        lines += ["Policies that did not converge (used, flagged): "
                  + ", ".join(f"{n} (value gap {gaps.get(n, float('nan')):.2f})" for n in r["unconverged"]) + ".", ""]
    lines += [
             "| set of general policies | utility | ± s.e. | saved | complexity | penalty |", "|---|---|---|---|---|---|"]
    for c in r["candidates"]:
        lines.append(f"| {{{', '.join(c['set'])}}} | {c['utility']:.4f} | {c['stderr']:.4f} | {c['saved']:.4f} | "
                     f"{c['complexity']:.4f} | {c['penalty']:.4f} |")
    lines += ["", f"Kept: {{{', '.join(r['chosen'])}}}. Task types:", ""]
    for name, t in zip(r["chosen"], r["task_types"]):
        lines.append(f"- {name}: {', '.join(t)}")
    lines += ["", f"Task types are the Task 1 and the Task 2 policies: **{r['task_types_match']}**; "
              f"the split scores higher than GP1: **{r['split_beats_single']}**.", "",
              "| general policy | base policies | abstract states | covered |", "|---|---|---|---|"]
    for name, g in r["general_policies"].items():
        cov = ", ".join(f"{100 * c['share']:.0f}%" for c in g["coverage"])
        lines.append(f"| {name} | {', '.join(g['policies'])} | {g['abstract_states']} | {cov} |")
    return "\n".join(lines) + "\n"
