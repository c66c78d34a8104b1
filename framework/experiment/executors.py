"""Executors: serial, local processes, Dask distributed.

Each yields one ``JobOutput`` per job as the jobs finish (in any order). A job that raises,
hangs or runs past the time limit gives failed rows; the sweep goes on.

- ``serial``: in this process, one job after another; the time limit is a ``SIGALRM`` (it
  interrupts Python code, not a C call that never returns). Child processes a job started
  (the OMPL planning jobs) are stopped when the alarm's exception unwinds the job.
- ``processes``: each job in its own child process, forked from a clean fork server (this
  process may already run OpenMP threads (the C kernels'), and GNU OpenMP does not survive a
  fork); the child gets the problem built here (B is built once per scene) and a
  process-global RNG such as OMPL's is per job. Each child leads its own process group
  (``framework.base.isolation``); a child that passes the time limit is stopped with its group
  (SIGTERM, so it stops its own children, then SIGKILL), and so are all children when this
  process gets SIGTERM or the sweep ends early.
  Seeders and refiners registered at run time (``SEEDERS.register``) are passed on to the
  children (a class goes by reference, so its module must be importable).
- ``dask``: ``Client(address)``, or a ``LocalCluster`` when no address is given; each job is
  one task (problems are built in the workers from the B cache); the time limit is enforced
  on the client side, which gives up on the task and cancels it.
"""

from __future__ import annotations

import dataclasses
import multiprocessing as mp
import os
import pickle
import signal
import threading
import time
import traceback
from collections import OrderedDict
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from framework.base import isolation
from framework.experiment.jobs import Job, JobOutput, JobTimeout, execute_job, failed_rows
from framework.problem import Problem

ProblemFor = Callable[[Job], Problem]


def _timeout_message(job: Job) -> str:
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
        out = JobOutput(job.job_id, failed_rows(job, "timeout", _timeout_message(job), time.perf_counter() - t0))
    except Exception as e:
        out = JobOutput(job.job_id, failed_rows(job, "error", f"{type(e).__name__}: {e}", time.perf_counter() - t0))
    for r in out.rows:
        r["seconds_warmup"] = warm
    return out


def _problem(problem_for: ProblemFor, job: Job) -> tuple[Problem, float]:
    """The job's problem (B and wavefront, built or loaded now or earlier) and the seconds it took."""
    t0 = time.perf_counter()
    prob = problem_for(job)
    return prob, time.perf_counter() - t0


def run_serial(jobs: list[Job], problem_for: ProblemFor) -> Iterator[JobOutput]:
    for job in jobs:
        try:
            prob, secs = _problem(problem_for, job)
        except Exception as e:
            yield JobOutput(job.job_id, failed_rows(job, "error", f"scene: {type(e).__name__}: {e}"))
            continue
        yield run_guarded(job, prob, secs)


# --- processes -----------------------------------------------------------------------------


def _registrations() -> dict:
    """The registries' entries, for children that did not see run-time registrations."""
    from framework.base.registry import REFINERS, SEEDERS

    return {"seeders": dict(SEEDERS._entries), "refiners": dict(REFINERS._entries)}


def _adopt(entries: dict) -> None:
    from framework.base.registry import REFINERS, SEEDERS

    for reg, key in ((SEEDERS, "seeders"), (REFINERS, "refiners")):
        for name, target in entries.get(key, {}).items():
            if name not in reg._entries:
                reg.register(name, target)


#: what a child sends once warm, before its job's timer starts (a pickle never starts so)
WARMED = b"warm"


def _child(job: Job, problem: Problem | None, conn, entries: dict | None = None, b_seconds: float = 0.0) -> None:
    isolation.own_group()  # the parent stops this child and whatever it starts as one group
    # Under the start method "forkserver", a lock made in this child (numba's thread launch made
    # one) is a named semaphore registered with the resource tracker; a child stopped at its time
    # limit never unregisters it ("leaked semaphore objects" at the end of the sweep). With
    # "fork" as this child's start method the semaphore is unlinked as soon as it is made. The child starts no
    # multiprocessing children of its own (its OMPL jobs are subprocesses).
    mp.set_start_method("fork", force=True)
    try:
        _adopt(entries or {})
        out = run_guarded(job, problem, b_seconds, warmed=lambda: conn.send_bytes(WARMED))
        data = pickle.dumps(out, protocol=pickle.HIGHEST_PROTOCOL)
    except BaseException as e:  # noqa: BLE001 - the parent must always get an answer
        data = pickle.dumps(JobOutput(job.job_id, failed_rows(job, "error", f"worker: {type(e).__name__}: {e}")))
        traceback.print_exc()
    try:
        conn.send_bytes(data)
    finally:
        conn.close()


_PRELOAD = ["framework.experiment.jobs", "framework.problem", "framework.planning.seeder", "framework.planning.refiner",
            "numpy", "pandas", "scipy.spatial"]


def _context():
    """A fork-server context whose server has imported the framework (but started no threads)."""
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(_PRELOAD)
    return ctx


def run_processes(jobs: list[Job], problem_for: ProblemFor, workers: int) -> Iterator[JobOutput]:
    """At most ``workers`` children at a time; each runs one job and is then gone."""
    ctx = _context()
    entries = _registrations()
    pending = list(jobs)
    running: dict = {}  # reader connection -> (job, process, start time)
    try:
        while pending or running:
            while pending and len(running) < workers:
                job = pending.pop(0)
                try:
                    prob, secs = _problem(problem_for, job)
                except Exception as e:
                    yield JobOutput(job.job_id, failed_rows(job, "error", f"scene: {type(e).__name__}: {e}"))
                    continue
                r, w = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_child, args=(job, prob, w, entries, secs), daemon=True)
                # the problem is pickled to the child: its B and wavefront come with it
                with isolation.starting():
                    proc.start()
                    isolation.adopt(proc.pid, _joiner(proc))
                w.close()
                running[r] = (job, proc, time.monotonic(), False)
            if not running:
                continue
            ready = mp.connection.wait(list(running), timeout=0.2)
            for r in ready:
                job, proc, t0, _ = running.pop(r)
                try:
                    data = r.recv_bytes()
                    if data == WARMED:  # the job's timer starts now
                        running[r] = (job, proc, time.monotonic(), True)
                        continue
                    out = pickle.loads(data)
                except (EOFError, OSError):
                    proc.join(1.0)
                    code = proc.exitcode
                    out = JobOutput(job.job_id, failed_rows(
                        job, "error", f"worker process died (exit code {code}) before finishing"))
                r.close()
                proc.join(5.0)
                isolation.stop(proc.pid)
                yield out
            now = time.monotonic()
            for r, (job, proc, t0, warm) in list(running.items()):
                # the child's alarm normally fires first; this catches a hang inside C code
                if now - t0 > job.time_limit + 2.0 + (0.0 if warm else job.warmup_limit):
                    isolation.stop(proc.pid)
                    r.close()
                    del running[r]
                    yield JobOutput(job.job_id, failed_rows(job, "timeout", _timeout_message(job), now - t0))
    finally:
        for r, (_job, proc, _, _) in running.items():
            isolation.stop(proc.pid)
            r.close()


def _joiner(proc):
    """``wait(timeout) -> ended?`` for a multiprocessing child (not this process's own child
    under the fork server, so ``os.waitpid`` cannot wait for it)."""

    def wait(timeout: float | None) -> bool:
        proc.join(timeout)
        return proc.exitcode is not None

    return wait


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
        _adopt(entries or {})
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
        entries = _registrations()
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
                        yield JobOutput(job.job_id, failed_rows(job, "timeout", _timeout_message(job), now - started[f.key]))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
