"""Executors: serial, local processes, Dask distributed.

Each yields one ``JobOutput`` per job as the jobs finish (in any order). A job that raises,
hangs or runs past the time limit gives failed rows; the sweep goes on.

- ``serial``: in this process, one job after another; the time limit is a ``SIGALRM`` (it
  interrupts Python code, not a C call that never returns). Child processes a job started
  (the OMPL planning jobs) are stopped when the alarm's exception unwinds the job.
- ``processes``: a pool of long-lived local worker processes, each warmed once per kind of
  job (``framework.experiment.workers``).
- ``dask``: ``Client(address)``, or a ``LocalCluster`` when no address is given; each job is
  one task (problems are built in the workers from the B cache); the time limit is enforced
  on the client side, which gives up on the task and cancels it.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from framework.base import isolation
from framework.experiment.jobs import Job, JobOutput, JobTimeout, execute_job, failed_rows
from framework.problem import Problem

ProblemFor = Callable[[Job], Problem]


def timeout_message(job: Job) -> str:
    return f"timed out after {job.time_limit:g} s (the sweep's time_limit)"


@contextmanager
def _alarm(seconds: float):
    """Raise ``JobTimeout`` in this thread after ``seconds`` (main thread only, else no limit)."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "setitimer"):
        yield
        return

    def handler(signum, frame):
        if isolation.spawning():  # a child is being started: raise once it is registered
            signal.setitimer(signal.ITIMER_REAL, 0.01)
            return
        raise JobTimeout()

    old = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


#: grid resolution of the warm-up's dry run (small: it is there to load/compile kernels)
WARM_L = 12
#: seconds a wall-clock-budgeted plug-in (a ``time_limit`` parameter, the OMPL peers) gets in
#: the dry run
WARM_BUDGET = 0.1
_WARMED: set[str] = set()


def _warm_key(job: Job) -> str:
    mech = (job.scene_data.get("mechanism") or {}).get("kind", "")
    return repr((mech, job.seeder, sorted(job.seeder_params.items(), key=str),
                 [[(st.name, st.params) for st in p] for p in job.pipelines]))


def warm_up(job: Job) -> float:
    """Load (or compile) every kernel the job's seeder, refiners and evaluation use, once per
    process and kind of job, before the job's timer starts; returns its seconds (0 when this
    process is warm already). It is a dry run of the job on its scene at ``grid.L = WARM_L``
    with one trajectory (a failing dry run is ignored: it only warms), stopped after the
    sweep's ``warmup_limit`` seconds."""
    key = _warm_key(job)
    if key in _WARMED:
        return 0.0
    t0 = time.perf_counter()
    params = {k: (min(float(v), WARM_BUDGET) if k == "time_limit" and isinstance(v, (int, float)) else v)
              for k, v in job.seeder_params.items()}
    dry = dataclasses.replace(job, n=1, swept={**job.swept, "grid.L": WARM_L}, seeder_params=params)
    try:
        from framework.planning.paths import warm_up as warm_paths

        with _alarm(job.warmup_limit):
            warm_paths()
            execute_job(dry)
    except (JobTimeout, Exception):  # noqa: BLE001 - a dry run only warms
        pass
    _WARMED.add(key)
    return time.perf_counter() - t0


def run_guarded(job: Job, problem: Problem | None, warm_seconds: float = 0.0,
                warmed: Callable[[], None] | None = None) -> JobOutput:
    """``warm_up``, then ``execute_job`` with the time limit as an alarm (the warm-up is not in
    it); ``warmed()`` is called between the two. Every row gets ``seconds_warmup`` (the
    warm-up here plus ``warm_seconds``, the time the caller spent building or loading B); a
    crash of the harness itself is rows too."""
    warm = warm_seconds + warm_up(job)
    if warmed is not None:
        warmed()
    t0 = time.perf_counter()
    try:
        with _alarm(job.time_limit):
            out = execute_job(job, problem)
    except JobTimeout:
        out = JobOutput(job.job_id, failed_rows(job, "timeout", timeout_message(job), time.perf_counter() - t0))
    except Exception as e:
        out = JobOutput(job.job_id, failed_rows(job, "error", f"{type(e).__name__}: {e}", time.perf_counter() - t0))
    for r in out.rows:
        r["seconds_warmup"] = warm
    return out


def timed_problem(problem_for: ProblemFor, job: Job) -> tuple[Problem, float]:
    """The job's problem (B and wavefront, built or loaded now or earlier) and the seconds it took."""
    t0 = time.perf_counter()
    prob = problem_for(job)
    return prob, time.perf_counter() - t0


def run_serial(jobs: list[Job], problem_for: ProblemFor) -> Iterator[JobOutput]:
    for job in jobs:
        try:
            prob, secs = timed_problem(problem_for, job)
        except Exception as e:
            yield JobOutput(job.job_id, failed_rows(job, "error", f"scene: {type(e).__name__}: {e}"))
            continue
        yield run_guarded(job, prob, secs)


# --- processes -----------------------------------------------------------------------------


def registrations() -> dict:
    """The registries' entries, for children that did not see run-time registrations."""
    from framework.base.registry import REFINERS, SEEDERS

    return {"seeders": dict(SEEDERS._entries), "refiners": dict(REFINERS._entries)}


def adopt_registrations(entries: dict) -> None:
    from framework.base.registry import REFINERS, SEEDERS

    for reg, key in ((SEEDERS, "seeders"), (REFINERS, "refiners")):
        for name, target in entries.get(key, {}).items():
            if name not in reg._entries:
                reg.register(name, target)


# --- dask ----------------------------------------------------------------------------------

#: problems a Dask worker keeps built (the most recently used; each holds B and its wavefront)
WORKER_PROBLEMS = 4
_WORKER_PROBLEMS: OrderedDict[str, Problem] = OrderedDict()


def _worker_problem(job: Job) -> Problem:
    """The job's problem, built on this worker once while among its ``WORKER_PROBLEMS``."""
    prob = _WORKER_PROBLEMS.pop(job.problem_key, None)
    if prob is None:
        prob = job.build_problem()
        _ = prob.dist
    _WORKER_PROBLEMS[job.problem_key] = prob  # now the most recent
    while len(_WORKER_PROBLEMS) > WORKER_PROBLEMS:
        _WORKER_PROBLEMS.popitem(last=False)
    return prob


def _dask_task(job: Job, entries: dict | None = None) -> JobOutput:
    """One job on a Dask worker; the worker keeps the problems it has built."""
    try:
        adopt_registrations(entries or {})
        t0 = time.perf_counter()
        prob = _worker_problem(job)
        secs = time.perf_counter() - t0
    except Exception as e:
        return JobOutput(job.job_id, failed_rows(job, "error", f"scene: {type(e).__name__}: {e}"))
    return run_guarded(job, prob, secs, warmed=_dask_warmed)


def _dask_warmed() -> None:
    """Tell the client that this task's timer starts now (an event of topic ``tripod-warm``)."""
    try:
        from distributed import get_worker

        w = get_worker()
        w.log_event("tripod-warm", str(w.get_current_task()))
    except Exception:  # noqa: BLE001 - without the event the client allows the warm-up limit
        pass


def run_dask(jobs: list[Job], workers: int, address: str | None = None, processes: bool = True) -> Iterator[JobOutput]:
    from dask.distributed import Client, LocalCluster, wait

    cluster = None
    if address:
        client = Client(address)
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=processes,
                               dashboard_address=None, silence_logs=40)
        client = Client(cluster)
    try:
        entries = registrations()
        futures = {client.submit(_dask_task, job, entries, pure=False, key=f"tripod-{job.job_id}-{os.getpid()}"): job
                   for job in jobs}
        started: dict = {}
        warm: set[str] = set()
        remaining = set(futures)
        while remaining:
            try:
                done, _ = wait(list(remaining), timeout=0.5, return_when="FIRST_COMPLETED")
            except TimeoutError:
                done = set()
            for f in done:
                remaining.discard(f)
                job = futures[f]
                try:
                    yield f.result()
                except Exception as e:
                    yield JobOutput(job.job_id, failed_rows(job, "error", f"dask: {type(e).__name__}: {e}"))
            # a task counts from when it started processing (queued tasks are not late)
            now = time.monotonic()
            processing = {k for ks in client.processing().values() for k in ks}
            for _, key in client.get_events("tripod-warm"):
                if key not in warm:
                    warm.add(key)
                    started[key] = now  # the job's timer starts when its worker is warm
            for f in list(remaining):
                if f.key in processing:
                    started.setdefault(f.key, now)
                    job = futures[f]
                    allow = 0.0 if str(f.key) in warm else job.warmup_limit
                    if now - started[f.key] > job.time_limit + 5.0 + allow:
                        f.cancel()
                        remaining.discard(f)
                        yield JobOutput(job.job_id, failed_rows(job, "timeout", timeout_message(job), now - started[f.key]))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
