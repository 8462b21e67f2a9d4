"""Running independent tasks in parallel: a local process pool (loky's), a Dask cluster or Ray.

:func:`parallel_map` runs ``fn(*task)`` for each task, in order, on the backend asked for;
results never depend on the backend or the number of processes, because every random
choice is seeded by the task itself. The experiments run their learners through it and
the abstraction its lattice's node searches; :func:`on_engine` keeps one cluster for a
whole experiment. :func:`submit_map` starts tasks on the local pool and returns at once,
so that this process can work while they run (E1 learns its primitive-only runs while it
abstracts the skill the other conditions need).
"""

from __future__ import annotations

import functools
import importlib

import numpy as np

from .exceptions import ParameterError

__all__ = ["BACKENDS", "MAX_JOBS", "check_jobs", "check_backend", "parallel_map", "submit_map", "Pending", "start_pool", "on_engine"]

#: The parallel backends: the local process pool (loky's, which joblib ships), a Dask cluster, Ray.
BACKENDS = ("loky", "dask", "ray")
#: The most processes a caller may ask for.
MAX_JOBS = 1024


def check_jobs(jobs) -> int:
    """``jobs`` as an int, checked: a number of processes from 1 to :data:`MAX_JOBS`.

    Parameters
    ----------
    jobs : int

    Returns
    -------
    int

    Raises
    ------
    ParameterError
        Naming ``jobs`` and the value given.

    Examples
    --------
    >>> check_jobs(2)
    2
    """
    if isinstance(jobs, bool) or not isinstance(jobs, (int, np.integer)) or not 1 <= jobs <= MAX_JOBS:
        raise ParameterError(f"jobs: expected a number of processes from 1 to {MAX_JOBS}, got {jobs!r}")
    return int(jobs)


def check_backend(backend) -> str:
    """``backend``, checked: one of :data:`BACKENDS`.

    Parameters
    ----------
    backend : str

    Returns
    -------
    str

    Examples
    --------
    >>> check_backend("loky")
    'loky'
    """
    if backend not in BACKENDS:
        raise ParameterError(f"backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")
    return backend


def parallel_map(fn, tasks, *, jobs: int = 1, backend: str = "loky", scheduler: str | None = None):
    """``fn(*t)`` for each tuple ``t`` of ``tasks``, yielded in order; in parallel processes.

    ``backend="loky"``: a local pool of at most ``jobs`` processes, never starting more than
    there are tasks (loky's reusable executor, the one joblib uses: its processes stay up for
    the next call, so a later call starts none); ``jobs == 1`` runs in this process. ``"dask"``
    runs on the current ``dask.distributed`` client, or connects to ``scheduler`` (an
    address such as ``tcp://10.0.0.5:8786``), or starts a ``LocalCluster`` of
    ``min(jobs, tasks)`` single-threaded worker processes for this call, through joblib.
    ``"ray"`` runs on the Ray cluster at ``scheduler`` (or the one this process already
    joined, or a local one). Results do not depend on the backend: every random choice is
    seeded by the task itself.

    Parameters
    ----------
    fn : callable
    tasks : iterable of tuple
        The arguments of each call.
    jobs : int
    backend : {"loky", "dask", "ray"}
    scheduler : str, optional
        A Dask scheduler or Ray cluster address.

    Yields
    ------
    object
        ``fn(*t)``, in the order of ``tasks``.

    Examples
    --------
    >>> list(parallel_map(pow, [(2, 3), (3, 2)], jobs=1))
    [8, 9]
    """
    yield from submit_map(fn, tasks, jobs=jobs, backend=backend, scheduler=scheduler).results()


def submit_map(fn, tasks, *, jobs: int = 1, backend: str = "loky", scheduler: str | None = None) -> Pending:
    """Start ``fn(*t)`` for each tuple ``t`` of ``tasks`` and return at once; :meth:`Pending.results` yields them in order.

    On the local pool (``backend="loky"``, ``jobs`` > 1) the tasks run in the
    background from now on, while this process does other work (a single task too: one
    of the pool's processes runs it). On one process, and
    on Dask and Ray, they run when their results are asked for
    (:func:`parallel_map`'s engines live in a ``with`` block of the caller's), so the
    results are the same, only not overlapped.

    Parameters
    ----------
    fn, tasks, jobs, backend, scheduler
        As for :func:`parallel_map`.

    Returns
    -------
    Pending

    Examples
    --------
    >>> pending = submit_map(pow, [(2, 3), (3, 2)], jobs=2)
    >>> list(pending.results())
    [8, 9]
    """
    return Pending(fn, list(tasks), check_jobs(jobs), check_backend(backend), scheduler)


class Pending:
    """Tasks submitted by :func:`submit_map`: running on the local pool, or waiting to run when asked for.

    Parameters
    ----------
    fn : callable
    tasks : list of tuple
    jobs : int
    backend : str
    scheduler : str or None

    Examples
    --------
    >>> p = Pending(abs, [(-1,), (-2,)], 1, "loky", None)
    >>> len(p), list(p.results())
    (2, [1, 2])
    """

    def __init__(self, fn, tasks: list, jobs: int, backend: str, scheduler: str | None):
        self.fn, self.tasks, self.backend, self.scheduler = fn, tasks, backend, scheduler
        self.n = min(jobs, max(len(tasks), 1))
        self._futures = None
        if backend == "loky" and jobs > 1:       # in the background, even a single task
            pool = _local_pool(self.n, jobs)
            self._futures = [_submit(pool, fn, *t) for t in tasks]

    def __len__(self) -> int:
        return len(self.tasks)

    def cancel(self) -> None:
        """Cancel the tasks that have not started on the local pool (running ones finish; nothing else to cancel)."""
        for f in self._futures or ():
            f.cancel()

    def results(self):
        """``fn(*t)`` for each task, in order; waits for those still running (a task's error is raised here).

        Yields
        ------
        object
        """
        if self._futures is not None:
            yield from (f.result() for f in self._futures)
        elif self.backend == "loky":
            yield from (self.fn(*t) for t in self.tasks)
        else:
            from joblib import Parallel, delayed, parallel_config

            with _engine(self.backend, self.n, self.scheduler):
                with parallel_config(backend=self.backend, n_jobs=-1):
                    # Ray's joblib backend returns results only all at once
                    yield from Parallel(return_as="list" if self.backend == "ray" else "generator")(
                        delayed(self.fn)(*t) for t in self.tasks)


def start_pool(jobs: int, module: str | None = None) -> None:
    """Start the local pool's ``jobs`` processes now, each importing ``module``, and return at once.

    They start while this process imports and prepares its own work, so the first
    :func:`parallel_map` or :func:`submit_map` of ``jobs`` or more tasks finds them up
    (``polhom run`` does this before importing its experiment: a worker's start is 0.7 s).

    Parameters
    ----------
    jobs : int
        The pool's size; 1 starts nothing.
    module : str, optional
        A module each process imports, e.g. the one whose functions it will be sent.

    Examples
    --------
    >>> start_pool(1)          # one process: the work runs in this one
    """
    if check_jobs(jobs) <= 1:
        return
    pool = _local_pool(jobs, jobs)
    for _ in range(jobs if module else 0):
        _submit(pool, _import, module)


#: The size last asked of loky's pool (a singleton), and the tasks submitted to it that have not ended: a busy
#: pool is never resized (loky would wait for every task it runs first), and one that is already between what a
#: call needs and what it allows is kept.
_pool_size = 0
_running: set = set()


def _local_pool(n: int, jobs: int):
    """loky's reusable pool for a call that needs ``n`` processes and allows ``jobs``: the pool as it is when it is
    busy or already within ``[n, jobs]``, else one of ``n``; its idle processes end after 300 s, as joblib's."""
    global _pool_size
    from joblib.externals.loky import get_reusable_executor
    if not (_pool_size and (_running or n <= _pool_size <= jobs)):
        _pool_size = n
    return get_reusable_executor(max_workers=_pool_size, timeout=300)


def _submit(pool, fn, *args):
    """``pool.submit(fn, *args)``, the future counted as running (:data:`_running`) until it ends."""
    f = pool.submit(fn, *args)
    _running.add(f)
    f.add_done_callback(_running.discard)
    return f


def _import(module: str) -> None:
    importlib.import_module(module)


def on_engine(fn):
    """Run an experiment function inside one engine context (a Dask or Ray cluster started once, not per call).

    Parameters
    ----------
    fn : callable
        An experiment function taking ``jobs``, ``backend`` and ``scheduler`` keywords.

    Returns
    -------
    callable
        ``fn``, run inside the engine context its keywords name.

    Examples
    --------
    >>> @on_engine
    ... def job(*, jobs=1, backend="loky", scheduler=None):
    ...     return list(parallel_map(abs, [(-1,), (-2,)], jobs=jobs, backend=backend))
    >>> job()
    [1, 2]
    """
    @functools.wraps(fn)
    def wrapper(*args, jobs: int = 1, backend: str = "loky", scheduler: str | None = None, **kw):
        with _engine(check_backend(backend), check_jobs(jobs), scheduler):
            return fn(*args, jobs=jobs, backend=backend, scheduler=scheduler, **kw)
    return wrapper


class _engine:
    """Connect to (or start) a distributed engine while the context lasts; shut down only what it started.

    Nested uses find the engine the outer one connected to (a current Dask client, an
    initialised Ray) and start nothing.
    """

    def __init__(self, backend: str, n: int, scheduler: str | None):
        self.backend, self.n, self.scheduler = backend, n, scheduler
        self._close = []

    def __enter__(self):
        if self.backend == "loky":
            return self
        if self.backend == "dask":
            try:
                from distributed import Client, LocalCluster, get_client
            except ImportError:
                raise ParameterError("backend: 'dask' needs the distributed package: pip install 'polhom_logic[dask]'") from None
            try:
                get_client()                # a client of this process's already: use it
            except ValueError:
                if self.scheduler is not None:
                    self._close.append(Client(self.scheduler).close)
                else:                       # no client yet: a local cluster while this lasts
                    cluster = LocalCluster(n_workers=self.n, threads_per_worker=1, processes=True,
                                           dashboard_address=None)
                    self._close += [Client(cluster).close, cluster.close]
        elif self.backend == "ray":
            try:
                import ray
                from ray.util.joblib import register_ray
            except ImportError:
                raise ParameterError("backend: 'ray' needs ray: pip install 'polhom_logic[ray]'") from None
            register_ray()
            if not ray.is_initialized():
                ray.init(address=self.scheduler, num_cpus=None if self.scheduler else self.n, include_dashboard=False)
                self._close.append(ray.shutdown)
        return self

    def __exit__(self, *exc):
        for close in self._close:          # what this context started, in the order it started it
            close()
        return False
