"""Planning a job's moves in parallel (docs/program.md, "Planning the moves").

``executor_for(kind, workers, setup)`` opens a ``concurrent.futures`` executor whose workers
hold the job (its space and B, built once here) and the planner's settings: ``processes``, a
process pool forked from the clean fork server of framework/experiment/executors.py (this
process may run the C kernels' OpenMP threads, which do not survive a fork); ``dask``, a
``LocalCluster``'s ``Client.get_executor()`` with the settings scattered to every worker.
``plan_all`` plans every distinct pair of targets on it; each task gets only its entry
target's wavefront. A move gets the same seed wherever and whenever it runs, so the results
equal the serial run's.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager

import numpy as np

from framework.base.errors import TripodError
from framework.program.moves import Planner, Setup, plan_move
from framework.program.spec import Target

EXECUTORS = ("serial", "processes", "dask")

_SETUP: Setup | None = None


def _init(setup: Setup, entries: dict, threads: int) -> None:
    from framework.experiment.executors import adopt_registrations

    global _SETUP
    # the C kernels' OpenMP threads share the cores with the other workers (docs/native.md)
    os.environ.setdefault("TRIPOD_THREADS", str(threads))
    adopt_registrations(entries)  # seeders and refiners registered at run time
    _SETUP = setup


def _task(field: np.ndarray, a: Target, b: Target, bound: float, setup: Setup | None = None) -> tuple:
    s = setup if setup is not None else _SETUP
    if s is None:
        raise RuntimeError("a program worker without its job (the pool's initializer did not run)")
    return plan_move(s, field, a, b, bound)


def _warm() -> None:
    from framework.planning.paths import warm_up

    warm_up()


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


@contextmanager
def executor_for(kind: str, workers: int, setup: Setup) -> Iterator[Executor | None]:
    """An executor for ``plan_all`` (``None`` for ``serial``), closed on exit."""
    if kind not in EXECUTORS:
        raise TripodError(f"--executor must be one of {', '.join(EXECUTORS)}, not {kind!r}")
    if workers < 1:
        raise TripodError(f"--workers must be at least 1, not {workers}")
    if kind == "serial":
        yield None
        return
    from framework.experiment.executors import registrations
    from framework.experiment.workers import fork_context

    threads = max(1, default_workers() // workers)
    if kind == "processes":
        with ProcessPoolExecutor(workers, mp_context=fork_context(), initializer=_init,
                                 initargs=(setup, registrations(), threads)) as ex:
            for _ in range(workers):  # the workers start (and load the kernels) while the bounds run
                ex.submit(_warm)
            yield ex
        return
    from dask.distributed import Client, LocalCluster  # dask: only for --executor dask

    with LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=None,
                      silence_logs=40) as cluster, Client(cluster) as client:
        client.run(_init, setup, registrations(), threads)
        yield client.get_executor(pure=False)


def plan_all(planner: Planner, pairs: Iterable[tuple[Target, Target]], executor: Executor | None) -> None:
    """Plan every pair not yet in ``planner.cache`` (each once), on ``executor`` when given."""
    todo: dict[tuple[str, str], tuple[Target, Target]] = {}
    for a, b in pairs:
        k = (a.name, b.name)
        if k not in planner.cache and k not in todo:
            todo[k] = (a, b)
    if executor is None:
        for a, b in todo.values():
            planner.move(a, b)
        return
    costs = planner.costs
    futs = [(a, b, executor.submit(_task, costs.fields[b.cell], a, b, costs.of(a, b)))
            for a, b in todo.values()]
    for a, b, f in futs:  # adopted in submission order: the same cache as the serial run
        planner.adopt(a, b, f.result())


__all__ = ["EXECUTORS", "default_workers", "executor_for", "plan_all"]
