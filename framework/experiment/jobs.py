"""Jobs of a sweep and how one job runs.

A job is one (scene with swept values, seeder, seed): the seeder is called once, then every
refiner pipeline of the sweep is applied to each of its trajectories. A job gives exactly
``n x pipelines`` rows, whatever happens: a failure, a timeout or a seeder that found fewer
trajectories than asked becomes rows with a status and an error text, never missing rows.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from framework.base.registry import SEEDERS
from framework.experiment.schema import Stage, Sweep, pipeline_label, plugin_overrides
from framework.motion.trajectory import Trajectory
from framework.planning.pipeline import METRICS, STATUSES, plan
from framework.problem import Problem, build_problem
from framework.problem.scene import apply_overrides, parse_scene

__all__ = ["METRICS", "STATUSES", "Job", "JobOutput", "JobTimeout", "execute_job", "expand", "failed_rows"]


class JobTimeout(BaseException):  # noqa: N818 - not an Exception, so no except-clause eats it
    """Raised inside a job that ran past the sweep's time limit."""


@dataclass
class Job:
    """One (scene, swept values, seeder, seed) with the pipelines to apply."""

    job_id: str
    order: int
    sweep_name: str
    scene: str
    scene_file: str
    base: str
    scene_data: dict
    swept: dict[str, Any]
    seeder: str
    seeder_label: str
    seeder_params: dict[str, Any]
    n: int
    seed: int
    pipelines: list[tuple[Stage, ...]]
    time_limit: float
    continuous_check: bool = True
    #: the sweep's limit on the warm-up before the job's timer starts (``executors.warm_up``)
    warmup_limit: float = 600.0
    #: the sweep's label of each pipeline (before swept parameters are applied)
    pipeline_labels: list[str] = field(default_factory=list)
    #: the ``git_commit`` column of the rows (``framework.experiment.provenance``)
    provenance: dict = field(default_factory=dict)

    @property
    def n_rows(self) -> int:
        return self.n * len(self.pipelines)

    @property
    def scene_swept(self) -> dict[str, Any]:
        """The swept scene keys (plug-in parameters aside)."""
        return plugin_overrides(self.swept)[0]

    @property
    def problem_key(self) -> str:
        return _digest({"data": self.scene_data, "swept": self.scene_swept, "base": self.base})

    def build_problem(self, use_cache: bool = True) -> Problem:
        swept = self.scene_swept
        data = apply_overrides(self.scene_data, swept, self.scene) if swept else self.scene_data
        spec = parse_scene(data, f"scene '{self.scene}'")
        return build_problem(spec, self.base, name=self.scene, use_cache=use_cache)


@dataclass
class JobOutput:
    """The rows of a job and the trajectory of each row (by row id)."""

    job_id: str
    rows: list[dict]
    trajectories: dict[str, dict] = field(default_factory=dict)


def _digest(obj: Any) -> str:
    return hashlib.sha1(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:12]


def expand(sweep: Sweep) -> list[Job]:
    """Every job of the sweep: scenes x swept combinations x seeders x seeds. Swept plug-in
    parameters (``seeders.NAME.PARAM``, ``refiners.NAME.PARAM``) go into the job's seeder
    parameters and pipelines; every swept value is a column of the job's rows."""
    jobs: list[Job] = []
    labels = [pipeline_label(p) for p in sweep.pipelines]
    for sc in sweep.scenes:
        for combo in sweep.combinations():
            _, seed_over, ref_over = plugin_overrides(combo)
            pipes = [_override_stages(p, ref_over) for p in sweep.pipelines]
            for se in sweep.seeders:
                params = {**se.params, **seed_over.get(se.name, {}), **seed_over.get(se.label or se.name, {})}
                for seed in sweep.seeds:
                    ident = {
                        "scene": sc.label, "data": sc.data, "swept": combo, "seeder": se.name,
                        "params": params, "n": se.n, "seed": seed,
                        "pipelines": [[(s.name, list(s.params)) for s in p] for p in pipes],
                        "continuous": sweep.continuous_check,
                    }
                    jobs.append(Job(
                        job_id=_digest(ident), order=len(jobs), sweep_name=sweep.name, scene=sc.label,
                        scene_file=sc.file, base=str(sc.base), scene_data=sc.data, swept=combo,
                        seeder=se.name, seeder_label=se.label or se.name, seeder_params=params,
                        n=se.n, seed=int(seed), pipelines=pipes, time_limit=sweep.time_limit,
                        continuous_check=sweep.continuous_check, pipeline_labels=labels,
                        warmup_limit=sweep.warmup_limit,
                        provenance=sweep.provenance,
                    ))
    return jobs


def _override_stages(stages: tuple[Stage, ...], over: dict[str, dict]) -> tuple[Stage, ...]:
    return tuple(Stage(st.name, tuple(sorted({**dict(st.params), **over[st.name]}.items()))) if st.name in over else st
                 for st in stages)


def row_id(job: Job, pipe: int, index: int) -> str:
    return f"{job.scene}-{job.seeder_label}-s{job.seed}-{job.job_id[:8]}-p{pipe}-{index:03d}"


def _base_row(job: Job, pipe: int, index: int) -> dict:
    stages = job.pipelines[pipe]
    row = {
        "row_id": row_id(job, pipe, index), "job_id": job.job_id, "order": job.order,
        "sweep": job.sweep_name, "scene": job.scene, "scene_file": job.scene_file,
    }
    for k, v in job.swept.items():
        row[k] = v
    row.update({
        "seeder": job.seeder_label, "seeder_name": job.seeder,
        "seeder_params": json.dumps(job.seeder_params, sort_keys=True, default=str),
        "pipeline": job.pipeline_labels[pipe] if job.pipeline_labels else pipeline_label(stages),
        "pipeline_index": pipe, "seed": job.seed, "index": index,
        "status": "error", "error": "", "deterministic": True,
        "git_commit": job.provenance.get("git_commit", ""),
    })
    for m in METRICS:
        row[m] = math.nan
    row.update({"seed_chebyshev_length": math.nan, "seed_objective": math.nan,
                "L": math.nan, "alpha": math.nan, "seconds_B": math.nan, "B_cached": False, "seconds_warmup": math.nan,
                "seconds_wavefront": math.nan, "seconds_seeding": math.nan, "seconds_refine": math.nan,
                "seconds_total": math.nan, "seeder_info": "", "cost_progress": ""})
    return row


def _seeder_info(info: dict) -> tuple[str, list]:
    """``SeedResult.info`` as JSON for every row of the job, without ``cost_progress``: that is
    one list of (seconds, F) per returned trajectory, so each row gets its own (its column)."""
    progress = info.get("cost_progress")
    rest = {k: v for k, v in info.items() if k != "cost_progress"}
    return json.dumps(rest, sort_keys=True, default=str), (progress if isinstance(progress, list) else [])


def failed_rows(job: Job, status: str, error: str, seconds: float = math.nan) -> list[dict]:
    """The rows of a job that produced nothing (an error before seeding ended, a timeout)."""
    rows = []
    for p in range(len(job.pipelines)):
        for i in range(job.n):
            r = _base_row(job, p, i)
            r.update(status=status, error=error, seconds_total=seconds)
            if "alpha" in job.swept:
                r["alpha"] = job.swept["alpha"]
            rows.append(r)
    return rows


def _one_line(e: BaseException) -> str:
    text = f"{type(e).__name__}: {e}".replace("\n", " ").strip()
    return text[:500]


def _poses(problem: Problem, traj: Trajectory) -> np.ndarray | None:
    """One FK pose of the aspect per point, for the trajectory CSV (None without FK)."""
    try:
        return problem.path_poses(traj.lengths)
    except Exception:
        return None


def execute_job(job: Job, problem: Problem | None = None) -> JobOutput:
    """Run one job in this process (the executors add the isolation and the time limit)."""
    t_job = time.perf_counter()
    try:
        if problem is None:
            problem = job.build_problem()
            _ = problem.dist  # the wavefront is timed on its own, not inside the seeder
        seeder = SEEDERS.make(job.seeder, **job.seeder_params)
        made = {st: st.make() for pipe in job.pipelines for st in pipe}
        pipes = [tuple(made[st] for st in pipe) for pipe in job.pipelines]
        res = plan(problem, seeder, pipes, job.n, np.random.default_rng(job.seed), job.continuous_check)
    except Exception as e:  # a failing seeder is a row, never the end of the sweep
        return JobOutput(job.job_id, failed_rows(job, "error", _one_line(e), time.perf_counter() - t_job))
    gr = problem.grid_result
    common = {
        "L": problem.grid.L, "alpha": problem.alpha,
        "seconds_B": float(gr.build_seconds) if gr is not None else math.nan,
        "B_cached": bool(gr.cached) if gr is not None else False,
        "seconds_wavefront": res.seconds["wavefront"], "deterministic": bool(res.seeds.deterministic),
    }
    info_json, progress = _seeder_info(res.seeds.info or {})
    common["seeder_info"] = info_json
    out = JobOutput(job.job_id, [])
    for prow, traj in zip(res.rows, res.trajectories, strict=True):
        p, i = prow.pop("pipeline_index"), prow.pop("index")
        row = _base_row(job, p, i)
        row.update(common)
        prow.pop("pipeline")  # the sweep's label (with the stages' parameters) stays
        row.update(prow)
        if i < len(progress):
            row["cost_progress"] = json.dumps(progress[i])
        out.rows.append(row)
        if traj is not None:
            out.trajectories[row["row_id"]] = {
                "lengths": traj.lengths, "idx": traj.idx, "poses": _poses(problem, traj),
                "pose_names": problem.mechanism.pose_names,
            }
    total = time.perf_counter() - t_job
    for r in out.rows:
        r["seconds_total"] = total
    return out


def write_job_trajectories(out: JobOutput, folder: Path) -> None:
    """One CSV per row in the core's trajectory format, named by the row id."""
    from framework.motion.trajectory import write_csv

    folder.mkdir(parents=True, exist_ok=True)
    for rid, t in out.trajectories.items():
        traj = Trajectory(t["lengths"], t["idx"])
        names = t.get("pose_names") or ("x", "y", "phi")
        write_csv(traj, folder / f"{rid}.csv", t.get("poses"), names)
