"""The ``processes`` executor: a pool of long-lived local worker processes.

Each worker is forked from a clean fork server (this process may already run OpenMP threads,
the C kernels', and GNU OpenMP does not survive a fork) and runs jobs one after another, as the
serial executor does, so it warms each kind of job once (``executors.warm_up``) and keeps the
problems it was sent (B and wavefront; at most ``WORKER_PROBLEMS``, sent once per worker).
Each worker leads its own process group (``framework.base.isolation``): a job that passes its
time limit inside C code, or a worker that dies, is stopped with its group (its OMPL children
too) and the worker is replaced; so is a worker whose job timed out or failed, so that no job
runs in a process that an interrupted job may have left half-changed. All workers are stopped
when this process gets SIGTERM or the sweep ends early. OMPL's process-global RNG is no
concern here: every OMPL planning job runs in a fresh process of its own
(``seeders/ompl/jobs.py``). Seeders and refiners registered at run time
(``SEEDERS.register``) are passed on to the workers (a class goes by reference, so its module
must be importable).
"""

from __future__ import annotations

import multiprocessing as mp
import pickle
import time
import traceback
from collections import OrderedDict
from collections.abc import Iterator

from framework.base import isolation
from framework.experiment.executors import (
    WORKER_PROBLEMS,
    ProblemFor,
    adopt_registrations,
    registrations,
    run_guarded,
    timed_problem,
    timeout_message,
)
from framework.experiment.jobs import Job, JobOutput, failed_rows
from framework.problem import Problem

#: what a worker sends once warm, before its job's timer starts (a pickle never starts so)
WARMED = b"warm"
#: statuses after which a worker is replaced rather than given another job
RETIRE = ("timeout", "error")

_PRELOAD = ["framework.experiment.jobs", "framework.problem", "framework.planning.seeder",
            "framework.planning.refiner", "numpy", "pandas", "scipy.spatial"]


def _remember(held: OrderedDict, key: str, value=None) -> bool:
    """Mark ``key`` as the most recent of ``held`` (storing ``value`` when given), dropping the
    oldest beyond ``WORKER_PROBLEMS`` (the Dask worker's rule, ``executors._worker_problem``);
    returns whether it was held before. The parent and the worker apply the same rule, so the
    parent knows which problems a worker still holds."""
    known = key in held
    old = held.pop(key, None)
    held[key] = old if value is None else value
    while len(held) > WORKER_PROBLEMS:
        held.popitem(last=False)
    return known


def _serve(conn, entries: dict) -> None:
    """A worker: ``(job, problem or None, seconds of B)`` in, ``WARMED`` then the pickled
    ``JobOutput`` out, until the pipe closes."""
    isolation.own_group()  # the parent stops this worker and whatever it starts as one group
    # Under "forkserver", a lock made in this process is a named semaphore registered with the
    # resource tracker, and a worker stopped at a time limit never unregisters it ("leaked
    # semaphore objects" at the end of the sweep); under "fork" it is unlinked at once. A worker
    # starts no multiprocessing children of its own (its OMPL jobs are subprocesses).
    mp.set_start_method("fork", force=True)
    adopt_registrations(entries)
    problems: OrderedDict[str, Problem] = OrderedDict()
    while True:
        try:
            job, problem, b_seconds = pickle.loads(conn.recv_bytes())
        except (EOFError, OSError):
            return
        try:
            _remember(problems, job.problem_key, problem)
            out = run_guarded(job, problems[job.problem_key], b_seconds,
                              warmed=lambda: conn.send_bytes(WARMED))
            data = pickle.dumps(out, protocol=pickle.HIGHEST_PROTOCOL)
        except BaseException as e:  # noqa: BLE001 - the parent must always get an answer
            data = pickle.dumps(JobOutput(job.job_id, failed_rows(job, "error", f"worker: {type(e).__name__}: {e}")))
            traceback.print_exc()
        conn.send_bytes(data)


class _Worker:
    """The parent's handle on one worker: its pipe, the problems it holds and its job."""

    def __init__(self, ctx, entries: dict) -> None:
        self.conn, child = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(target=_serve, args=(child, entries), daemon=True)
        with isolation.starting():
            self.proc.start()
            isolation.adopt(self.proc.pid, _joiner(self.proc))
        child.close()
        self.held: OrderedDict[str, None] = OrderedDict()
        self.job: Job | None = None
        self.t0 = 0.0
        self.warm = False

    def send(self, job: Job, problem: Problem, b_seconds: float) -> None:
        known = _remember(self.held, job.problem_key)
        data = pickle.dumps((job, None if known else problem, b_seconds), protocol=pickle.HIGHEST_PROTOCOL)
        self.job, self.t0, self.warm = job, time.monotonic(), False
        self.conn.send_bytes(data)

    def late(self, now: float) -> bool:
        """Past the job's time limit (plus the warm-up limit until it is warm) and a margin:
        the worker's own alarm normally fires first; this catches a hang inside C code."""
        job = self.job
        return now - self.t0 > job.time_limit + 2.0 + (0.0 if self.warm else job.warmup_limit)

    def stop(self) -> None:
        self.conn.close()
        self.proc.join(0.5)
        isolation.stop(self.proc.pid)


def fork_context():
    """A fork-server context whose server has imported the framework (but started no threads)."""
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(_PRELOAD)
    return ctx


def run_processes(jobs: list[Job], problem_for: ProblemFor, workers: int) -> Iterator[JobOutput]:
    """The jobs on at most ``workers`` long-lived workers, in order; outputs as they finish."""
    ctx = fork_context()
    entries = registrations()
    pending = list(jobs)
    idle: list[_Worker] = []
    busy: dict = {}  # connection -> worker
    try:
        while pending or busy:
            while pending and len(busy) < workers:
                job = pending.pop(0)
                try:
                    prob, secs = timed_problem(problem_for, job)
                except Exception as e:
                    yield JobOutput(job.job_id, failed_rows(job, "error", f"scene: {type(e).__name__}: {e}"))
                    continue
                w = idle.pop() if idle else _Worker(ctx, entries)
                w.send(job, prob, secs)
                busy[w.conn] = w
            if not busy:
                continue
            for conn in mp.connection.wait(list(busy), timeout=0.2):
                w = busy.pop(conn)
                out = _receive(w)
                if out is None:  # warm: the job's timer starts now
                    busy[conn] = w
                    continue
                if any(r["status"] in RETIRE for r in out.rows) or not w.proc.is_alive():
                    w.stop()
                else:
                    idle.append(w)
                yield out
            now = time.monotonic()
            for conn, w in list(busy.items()):
                if w.late(now):
                    del busy[conn]
                    w.stop()
                    yield JobOutput(w.job.job_id, failed_rows(w.job, "timeout", timeout_message(w.job), now - w.t0))
    finally:
        for w in [*busy.values(), *idle]:
            w.stop()


def _receive(w: _Worker) -> JobOutput | None:
    """The worker's next message: ``None`` for ``WARMED``, else its job's output (error rows
    when the worker died before answering)."""
    try:
        data = w.conn.recv_bytes()
    except (EOFError, OSError):
        w.proc.join(1.0)
        return JobOutput(w.job.job_id, failed_rows(
            w.job, "error", f"worker process died (exit code {w.proc.exitcode}) before finishing"))
    if data == WARMED:
        w.t0, w.warm = time.monotonic(), True
        return None
    return pickle.loads(data)


def _joiner(proc):
    """``wait(timeout) -> ended?`` for a multiprocessing child (not this process's own child
    under the fork server, so ``os.waitpid`` cannot wait for it)."""

    def wait(timeout: float | None) -> bool:
        proc.join(timeout)
        return proc.exitcode is not None

    return wait
