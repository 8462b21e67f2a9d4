"""Benchmark: abstraction time and peak memory against the number of policies (issue 34).

REACH DOOR policies of seeded generated 4-room worlds (``generate_map(seed=1, 2, ...,
rooms=4)``, every door of each, value iteration), the first N for N in ``--policies``:
the single general policy (``abstract_policies``, with its maximal subsets) and, up to
``--lattice-up-to`` policies, the lattice (``utility.abstract_lattice``). Each
measurement runs in its own process (its peak memory is its own; the compiled kernels
load from numba's cache), a fresh interpreter each, after one warm-up abstraction of the five E1 policies there.
World size is ``bench_abstraction.py``'s. Prints the figures and writes
``benchmarks/results/scale.json``. Targets (issue 34): 40 policies single <= 20 s and
lattice <= 60 s; 160 policies single <= 60 s and lattice <= 4 min; time per policy flat
or falling from 20 to 160. Not a test: targets are reported beside the figures.

    python benchmarks/bench_scale.py [--policies 5 10 20 40 80 160] [--lattice-up-to 40] [--plot docs/img/scale.png]
    python benchmarks/bench_scale.py --policies 20 --lattice-backend dask --lattice-jobs 2 --out benchmarks/results/scale_dask2.json
"""

from __future__ import annotations

import argparse
from polhom_logic._io import atomic_write_text
import json
import resource
import subprocess
import sys
import time
from pathlib import Path


def generated_policies(n: int) -> list:
    """The first ``n`` REACH DOOR policies of generated 4-room worlds (seeds 1, 2, ...; every door)."""
    from polhom_logic.domain import GridWorld, ReachDoor
    from polhom_logic.domain.grid.generate import generate_map
    from polhom_logic.learning import value_iteration
    from polhom_logic.policy import policy_graph
    out, seed = [], 1
    while len(out) < n:
        m = generate_map(seed=seed, rooms=4, name=f"rooms4_{seed}")
        for d in m.doors:
            w = GridWorld(m, ReachDoor(goal=d.index))
            g = policy_graph(w, value_iteration(w).q)
            g.graph.update(converged=True, value_gap=0.0)
            out.append(g)
        seed += 1
    return out[:n]


def _measure(n: int, lattice: bool, jobs: int = 1, backend: str = "loky") -> dict:
    from polhom_logic.abstraction import abstract_policies
    from polhom_logic.datasets import load_reach_door_policies
    from polhom_logic.utility import abstract_lattice
    abstract_policies(load_reach_door_policies(), max_states=3)          # warm-up: kernels, sympy caches
    graphs = generated_policies(n)
    base_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    client = None
    if lattice and backend == "dask":        # the cluster is started before the clock, as a user's would be running
        from distributed import Client, LocalCluster
        client = Client(LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None))
    tic = time.perf_counter()
    if lattice:
        r = abstract_lattice(graphs, seed=0, jobs=jobs, backend=backend)
        detail = {"jobs": jobs, "backend": backend, "nodes": len(r.general.levels) + 1, "searches": len(r.searches),
                  "dropped": len(r.dropped), "abstract_states": len(r.general.decision_states)}
    else:
        r = abstract_policies(graphs, seed=0)
        detail = {"abstract_states": len(r.general.states), "maximal_subsets": [len(s) for s in r.maximal_subsets],
                  "stopped": r.stopped}
    sec = time.perf_counter() - tic
    if client is not None:
        cluster = client.cluster
        client.close()
        cluster.close()
    return {"policies": n, "lattice": lattice, "seconds": round(sec, 3), "seconds_per_policy": round(sec / n, 4),
            "states": sum(g.number_of_nodes() for g in graphs), "rss_before_mb": round(base_rss, 1),
            "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1), **detail}


def plot(rows: list, path: str) -> None:
    """Seconds against policies (log-log), the single general policy and the lattice (needs the ``plot`` extra)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for lattice, label in ((False, "single general policy"), (True, "lattice")):
        pts = [(r["policies"], r["seconds"]) for r in rows if r["lattice"] == lattice]
        if pts:
            ax.plot(*zip(*pts), marker="o", label=label)
    ax.set(xscale="log", yscale="log", xlabel="policies (REACH DOOR, generated 4-room worlds)",
           ylabel="seconds", title="Abstraction time against the number of policies")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)


TARGETS = {(40, False): 20.0, (40, True): 60.0, (160, False): 60.0, (160, True): 240.0}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policies", type=int, nargs="*", default=[5, 10, 20, 40, 80, 160])
    ap.add_argument("--lattice-up-to", type=int, default=40, help="measure the lattice only up to this many policies")
    ap.add_argument("--lattice-jobs", type=int, default=1, help="processes for the lattice's node searches")
    ap.add_argument("--lattice-backend", choices=["loky", "dask"], default="loky",
                    help="where the lattice's node searches run (dask: a local cluster of --lattice-jobs workers)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "scale.json"))
    ap.add_argument("--plot", default=None, help="also draw the figures into this PNG (e.g. docs/img/scale.png)")
    ap.add_argument("--one", nargs=4, metavar=("N", "LATTICE", "JOBS", "BACKEND"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:                     # one measurement, in this fresh process: its row as JSON
        print(json.dumps(_measure(int(args.one[0]), bool(int(args.one[1])), int(args.one[2]), args.one[3])))
        return {}
    rows = []
    for lattice in (False, True):
        for n in args.policies:
            if lattice and n > args.lattice_up_to:
                continue
            # a fresh interpreter (not a multiprocessing worker, in which the lattice's own worker pool would hang)
            done = subprocess.run([sys.executable, __file__, "--one", str(n), str(int(lattice)), str(args.lattice_jobs),
                                   args.lattice_backend],
                                  capture_output=True, text=True, check=True)
            row = json.loads(done.stdout.strip().splitlines()[-1])
            target = TARGETS.get((n, lattice))
            row["target_seconds"], row["met"] = target, None if target is None else row["seconds"] <= target
            rows.append(row)
            what = (f"lattice of {row['nodes']} nodes ({row['searches']} searches, {row['jobs']} process(es), "
                    f"{row['backend']})" if lattice
                    else f"single, {row['abstract_states']} abstract states, maximal subsets {row['maximal_subsets']}")
            print(f"{n:4d} policies: {row['seconds']:8.2f} s ({row['seconds_per_policy']:.3f} s per policy), {what}; "
                  f"peak memory {row['peak_rss_mb']:.0f} MB" + ("" if target is None else f"  [target {target:.0f} s: "
                                                                 f"{'met' if row['met'] else 'NOT met'}]"), flush=True)
    result = {"rows": rows, "note": "each row its own process; seconds are the abstraction call only"}
    atomic_write_text(Path(args.out), json.dumps(result, indent=1) + "\n")
    if args.plot:
        plot(rows, args.plot)
    return result


if __name__ == "__main__":
    main()
