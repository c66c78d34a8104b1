"""``tripod run SWEEP.yaml``: validate, expand, run (resuming), store, summarise, plot."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from framework.base.errors import TripodError
from framework.experiment.executors import run_dask, run_serial
from framework.experiment.jobs import Job, expand
from framework.experiment.provenance import collect
from framework.experiment.schema import Sweep, load_sweep
from framework.experiment.store import ResultStore
from framework.experiment.summary import write_summary
from framework.experiment.workers import run_processes
from framework.problem import Problem

#: what a sweep's tables are handed to: (sweep, folder, table, paper extras, figures, log) -> files
Outputs = Callable[[Sweep, Path, pd.DataFrame, dict, bool, Callable], list[str]]


@dataclass
class RunReport:
    sweep: Sweep
    table: pd.DataFrame
    jobs: int
    skipped: int
    ran: int
    failed_rows: int
    seconds: float
    files: list[str] = field(default_factory=list)
    extras: dict = field(default_factory=dict)


class ProblemCache:
    """One Problem (B, wavefront) per distinct scene and swept values, built on first use."""

    def __init__(self, log=None) -> None:
        self._problems: dict[str, Problem] = {}
        self.log = log

    def __call__(self, job: Job) -> Problem:
        key = job.problem_key
        if key not in self._problems:
            prob = job.build_problem()
            _ = prob.dist  # computed here, so forked workers inherit it
            gr = prob.grid_result
            if self.log is not None and gr is not None:
                how = "from cache" if gr.cached else f"built in {gr.build_seconds:.2f} s"
                sw = ", ".join(f"{k}={v}" for k, v in job.scene_swept.items())
                self.log(f"B for {job.scene}{' (' + sw + ')' if sw else ''}: L={prob.grid.L}, "
                         f"{100 * float(prob.free.mean()):.1f} % allowed, {how}")
            self._problems[key] = prob
        return self._problems[key]


def run_sweep(
    sweep: Sweep | str | Path,
    fresh: bool = False,
    workers: int | None = None,
    executor: str | None = None,
    progress: bool = True,
    figures: bool = True,
    log=None,
    outputs: Outputs | None = None,
) -> RunReport:
    """Run every job of a sweep that has no finished part yet, then write the tables and hand
    them to ``outputs`` (figures and reports: ``framework.report.sweep_outputs.run_sweep``
    passes them; this layer draws nothing)."""
    t0 = time.perf_counter()
    sw = sweep if isinstance(sweep, Sweep) else load_sweep(sweep)
    sw.provenance = collect()
    log = log or (lambda msg: print(msg, file=sys.stderr))
    store = ResultStore(sw.output)
    if fresh:
        store.reset()
    store.prepare()
    jobs = expand(sw)
    done = store.done()
    todo = [j for j in jobs if j.job_id not in done]
    skipped = len(jobs) - len(todo)
    kind = executor or sw.executor.kind
    n_workers = int(workers or sw.executor.workers)
    if kind not in ("serial", "processes", "dask"):
        raise TripodError(f"executor: unknown kind '{kind}' (serial, processes, dask)")
    total_rows = sum(j.n_rows for j in jobs)
    log(f"sweep {sw.name}: {len(jobs)} jobs ({total_rows} rows); {skipped} already done, "
        f"{len(todo)} to run with {kind}{'' if kind == 'serial' else f' x {n_workers}'} -> {sw.output}")

    holder: dict = {}

    def say(msg: str) -> None:  # above the progress bar, not through it
        bar = holder.get("bar")
        if bar is not None:
            bar.write(msg, file=sys.stderr)
        else:
            log(msg)

    problems = ProblemCache(say)
    stream = _stream(kind, todo, problems, n_workers, sw)
    bar = holder["bar"] = _bar(total_rows, sum(j.n_rows for j in jobs if j.job_id in done), progress)
    try:
        failed = _consume(stream, store, bar)
    finally:
        if bar is not None:
            bar.close()
        holder.pop("bar", None)
    report = finish(sw, store, jobs, log=log, figures=figures, problems=problems, outputs=outputs)
    report.skipped, report.ran, report.failed_rows = skipped, len(todo), failed
    report.seconds = time.perf_counter() - t0
    return report


def _stream(kind: str, todo: list[Job], problems: ProblemCache, n_workers: int, sw: Sweep):
    if kind == "dask":
        return run_dask(todo, n_workers, sw.executor.address, sw.executor.processes)
    if kind == "processes" and n_workers > 1:
        return run_processes(todo, problems, n_workers)
    return run_serial(todo, problems)


def _consume(stream, store: ResultStore, bar) -> int:
    """Store each job's output as it arrives; returns the rows that are not ok."""
    failed = 0
    for out in stream:
        store.write(out)
        failed += sum(r["status"] != "ok" for r in out.rows)
        if bar is not None:
            bar.update(len(out.rows))
            bar.set_postfix(failed=failed, refresh=False)
    return failed


def _bar(total: int, initial: int, enabled: bool):
    if not enabled:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=initial, unit="row", desc="rows", dynamic_ncols=True,
                file=sys.stderr, mininterval=0.5)


def write_scene_views(folder: Path, df: pd.DataFrame, meta: dict, jobs: list[Job],
                      problems: ProblemCache | None = None) -> None:
    """Keep each experiment's scene and B summary in the folder (``framework.experiment.views``), so
    that ``tripod report`` of a copied folder still draws its scenes."""
    from framework.experiment.results import Results, experiment_jobs
    from framework.experiment.views import write_views
    from framework.problem.scene import apply_overrides

    problems = problems or ProblemCache()
    chosen = experiment_jobs(Results(folder, df, meta), jobs)
    keep = {}
    for name, job in chosen.items():
        try:
            prob = problems(job)
        except Exception:  # noqa: BLE001 - a scene that cannot be built has its error rows already
            continue
        data = apply_overrides(job.scene_data, job.scene_swept, job.scene) if job.scene_swept else job.scene_data
        keep[name] = (data, prob)
    write_views(folder, keep)


def finish(sw: Sweep, store: ResultStore, jobs: list[Job], log=print, figures: bool = True,
           problems: ProblemCache | None = None, outputs: Outputs | None = None) -> RunReport:
    """Consolidate the parts, write summary.md, the scene views and the paper's tables, then
    the ``outputs`` (figures, reports)."""
    meta = sw.describe()
    df = store.consolidate(jobs, meta=meta)
    if not df.empty:
        write_scene_views(store.folder, df, meta, jobs, problems)
    notes: list[str] = []
    extras: dict = {}
    if sw.paper is not None:
        from framework.experiment.paper_extras.extras import make_paper

        extras = make_paper(sw, store.folder, df, log=log)
        notes += extras.get("notes", [])
    write_summary(df, store.folder, f"Sweep '{sw.name}'", notes)
    files = ["results.parquet", "results.csv", "summary.md"]
    if outputs is not None:
        files += outputs(sw, store.folder, df, extras, figures, log)
    return RunReport(sw, df, len(jobs), 0, 0, int((df["status"] != "ok").sum()) if len(df) else 0, 0.0,
                     files, extras)
