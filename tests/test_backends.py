"""Runs on an existing distributed engine give the same results as in one process; pools are sized by the work."""

import pytest

from polhom_logic.exceptions import PolhomError
from polhom_logic.experiments import run_reuse
from polhom_logic.experiments.common import parallel_map

QUICK = dict(seed=1, source="optimal", progress=False, max_states=5, trajectories=40, steps=2000,
             novel=("e1_novel_two_rooms",))


def _pid(_):
    import os
    return os.getpid()


def test_results_are_the_same_on_a_dask_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    import json
    from polhom_logic.abstraction import skill_to_json
    from polhom_logic.datasets import load_reach_door_policies
    from polhom_logic.utility import abstract_lattice
    serial = run_reuse(tmp_path / "serial", runs=3, jobs=1, **QUICK)
    lattice = abstract_lattice(load_reach_door_policies(), max_states=12, seed=0)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            on_dask = run_reuse(tmp_path / "dask", runs=3, jobs=2, backend="dask", **QUICK)
            assert len(client.scheduler_info()["workers"]) == 2
            # issue 34: the lattice's node searches on the same cluster give the same skill, to the byte
            lattice_on_dask = abstract_lattice(load_reach_door_policies(), max_states=12, seed=0, jobs=2, backend="dask")
        # an address instead of a current client: the same tasks reach the same cluster's workers
        by_address = list(parallel_map(_pid, [(k,) for k in range(4)], jobs=2, backend="dask",
                                       scheduler=cluster.scheduler_address))
    assert serial["worlds"] == on_dask["worlds"]
    assert json.dumps(skill_to_json(lattice.general), sort_keys=True) == json.dumps(skill_to_json(lattice_on_dask.general), sort_keys=True)
    assert lattice.gains == lattice_on_dask.gains and len(lattice.searches) == 3
    import os
    assert by_address == [os.getpid()] * 4          # processes=False: the workers are threads of this process


def test_loky_pool_is_sized_by_the_work():
    pids = set(parallel_map(_pid, [(k,) for k in range(2)], jobs=12))
    assert 1 <= len(pids) <= 2          # two tasks never start twelve processes


def test_backend_and_limits_are_checked():
    with pytest.raises(PolhomError, match=r"^backend: expected one of loky, dask, ray, got 'spark'$"):
        list(parallel_map(_pid, [(1,)], backend="spark"))
    with pytest.raises(PolhomError, match=r"^jobs: expected a number of processes from 1 to 1024, got 0$"):
        list(parallel_map(_pid, [(1,)], jobs=0))
    with pytest.raises(PolhomError, match=r"^runs: expected a number of runs from 1 to 10000, got 1000000000$"):
        run_reuse("unused", runs=10**9)


def _slow(k):
    import time
    time.sleep(0.3)
    return k


def test_a_busy_pool_is_never_resized(monkeypatch):
    """loky waits for every running task before it resizes (and warns): a later call that needs fewer processes, or
    more, while the pool is busy gets the pool as it is."""
    import os
    import warnings

    from polhom_logic import _parallel
    from polhom_logic._parallel import submit_map
    monkeypatch.setattr(_parallel, "_pool_size", 0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        first = submit_map(_slow, [(k,) for k in range(4)], jobs=3)
        second = submit_map(_slow, [(k,) for k in range(2)], jobs=3)
        assert list(second.results()) == [0, 1] and list(first.results()) == [0, 1, 2, 3]
        assert list(parallel_map(_slow, [(5,), (6,)], jobs=2)) == [5, 6]
        alone = submit_map(_slow, [(7,)], jobs=2)          # one task, on one of the pool's processes
        more = submit_map(_pid, [(k,) for k in range(3)], jobs=3)
        assert list(alone.results()) == [7] and os.getpid() not in set(more.results())


def test_cancelled_tasks_that_have_not_started_never_run():
    from concurrent.futures import CancelledError

    from polhom_logic._parallel import submit_map
    pending = submit_map(_slow, [(k,) for k in range(10)], jobs=2)
    pending.cancel()
    with pytest.raises(CancelledError):
        list(pending.results())
