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

from framework.experiment.schema import Stage, Sweep, pipeline_label
from framework.problem import Problem, build_problem
from framework.registry import SEEDERS
from framework.scene import apply_overrides, parse_scene
from framework.trajectory import Trajectory

#: metric columns of a row (from ``Problem.evaluate``), NaN where there is no trajectory
METRICS = [
    "chebyshev_length", "euclidean_length", "objective", "duration", "n_points", "reversals",
    "point_safe", "segment_safe", "unsafe_segments", "endpoints_match", "on_grid",
    "lower_bound", "objective_bound", "gap", "min_clearance", "min_jacobian",
]
#: statuses of a row; only ``ok`` counts as a success
STATUSES = ("ok", "unsafe", "refiner_gave_up", "no_trajectory", "error", "timeout")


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

    @property
    def n_rows(self) -> int:
        return self.n * len(self.pipelines)

    @property
    def problem_key(self) -> str:
        return _digest({"data": self.scene_data, "swept": self.swept, "base": self.base})

    def build_problem(self, use_cache: bool = True) -> Problem:
        data = apply_overrides(self.scene_data, self.swept, self.scene) if self.swept else self.scene_data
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
    """Every job of the sweep: scenes x swept combinations x seeders x seeds."""
    jobs: list[Job] = []
    for sc in sweep.scenes:
        for combo in sweep.combinations():
            for se in sweep.seeders:
                for seed in sweep.seeds:
                    ident = {
                        "scene": sc.label, "data": sc.data, "swept": combo, "seeder": se.name,
                        "params": se.params, "n": se.n, "seed": seed,
                        "pipelines": [[(s.name, list(s.params)) for s in p] for p in sweep.pipelines],
                        "continuous": sweep.continuous_check,
                    }
                    jobs.append(Job(
                        job_id=_digest(ident), order=len(jobs), sweep_name=sweep.name, scene=sc.label,
                        scene_file=sc.file, base=str(sc.base), scene_data=sc.data, swept=combo,
                        seeder=se.name, seeder_label=se.label or se.name, seeder_params=dict(se.params),
                        n=se.n, seed=int(seed), pipelines=list(sweep.pipelines), time_limit=sweep.time_limit,
                        continuous_check=sweep.continuous_check,
                    ))
    return jobs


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
        "pipeline": pipeline_label(stages), "pipeline_index": pipe, "seed": job.seed, "index": index,
        "status": "error", "error": "", "deterministic": True,
    })
    for m in METRICS:
        row[m] = math.nan
    row.update({"seed_chebyshev_length": math.nan, "seed_objective": math.nan,
                "L": math.nan, "alpha": math.nan, "seconds_B": math.nan, "B_cached": False,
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
        rng = np.random.default_rng(job.seed)
        res = seeder(problem, job.n, rng)
    except Exception as e:  # a failing seeder is a row, never the end of the sweep
        return JobOutput(job.job_id, failed_rows(job, "error", _one_line(e), time.perf_counter() - t_job))
    gr = problem.grid_result
    common = {
        "L": problem.grid.L, "alpha": problem.alpha,
        "seconds_B": float(gr.build_seconds) if gr is not None else math.nan,
        "B_cached": bool(gr.cached) if gr is not None else False,
        "seconds_wavefront": float(problem.dist_seconds),
        "seconds_seeding": res.seconds, "deterministic": bool(res.deterministic),
    }
    info_json, progress = _seeder_info(res.info or {})
    common["seeder_info"] = info_json
    trajs = list(res.trajectories)[: job.n]
    out = JobOutput(job.job_id, [])
    # pipelines that share a prefix reuse it: [discrete_local] and [discrete_local, casadi]
    # refine each seed with discrete_local once
    for i in range(job.n):
        seed_traj = trajs[i] if i < len(trajs) else None
        seed_ev = None
        if seed_traj is not None:
            try:
                seed_ev = problem.evaluate(seed_traj, continuous=False)
            except Exception:
                seed_ev = None
        cache: dict[tuple[Stage, ...], tuple[Trajectory | None, list[dict], str | None]] = {(): (seed_traj, [], None)}
        for p, stages in enumerate(job.pipelines):
            row = _base_row(job, p, i)
            row.update(common)
            if i < len(progress):
                row["cost_progress"] = json.dumps(progress[i])
            if seed_traj is None:
                row.update(status="no_trajectory",
                           error=res.reason or f"the seeder returned {len(trajs)} of {job.n} trajectories")
                out.rows.append(row)
                continue
            if seed_ev is not None:
                row["seed_chebyshev_length"] = seed_ev["chebyshev_length"]
                row["seed_objective"] = seed_ev["objective"]
            traj, stage_info, err = _run_stages(problem, stages, cache)
            secs: dict[str, float] = {}
            gave_up = []
            for st in stage_info:
                key = f"seconds_{st['name']}"
                secs[key] = secs.get(key, 0.0) + st["seconds"]
                if not st["success"]:
                    gave_up.append(f"{st['name']}: {st['status']}" + (f" ({st['message']})" if st["message"] else ""))
            row.update(secs)
            row["seconds_refine"] = float(sum(st["seconds"] for st in stage_info))
            row["seconds_per_trajectory"] = res.seconds / max(len(trajs), 1) + row["seconds_refine"]
            row["refine_iterations"] = int(sum(st["iterations"] for st in stage_info))
            row["refine_status"] = ";".join(f"{st['name']}={st['status']}" for st in stage_info)
            if err is not None:
                row.update(status="error", error=err)
                out.rows.append(row)
                continue
            try:
                ev = problem.evaluate(traj, continuous=job.continuous_check)
            except Exception as e:
                row.update(status="error", error=f"evaluation failed: {_one_line(e)}")
                out.rows.append(row)
                continue
            for m in METRICS:
                if m in ev:
                    row[m] = ev[m]
            if not (ev["segment_safe"] and ev["endpoints_match"]):
                row["status"] = "unsafe"
                row["error"] = ("not segment-safe" if not ev["segment_safe"] else "") + (
                    "" if ev["endpoints_match"] else " does not join C0 and CK")
            elif gave_up:
                row.update(status="refiner_gave_up", error="; ".join(gave_up))
            else:
                row["status"] = "ok"
            if res.reason and i == len(trajs) - 1 and len(trajs) < job.n:
                row["error"] = (row["error"] + "; " if row["error"] else "") + res.reason
            out.rows.append(row)
            out.trajectories[row["row_id"]] = {
                "lengths": traj.lengths, "idx": traj.idx, "poses": _poses(problem, traj),
                "pose_names": problem.mechanism.pose_names,
            }
    total = time.perf_counter() - t_job
    for r in out.rows:
        r["seconds_total"] = total
    return out


def _run_stages(problem: Problem, stages: tuple[Stage, ...], cache: dict) -> tuple[Trajectory | None, list[dict], str | None]:
    """Apply ``stages`` (reusing the longest cached prefix); an exception stops the pipeline."""
    if stages in cache:
        return cache[stages]
    prev_traj, prev_info, prev_err = _run_stages(problem, stages[:-1], cache)
    if prev_err is not None or prev_traj is None:
        cache[stages] = (prev_traj, prev_info, prev_err)
        return cache[stages]
    st = stages[-1]
    t0 = time.perf_counter()
    try:
        refiner = st.make()
        r = refiner(problem, prev_traj)
        info = {"name": st.name, "seconds": float(r.seconds), "success": bool(r.success),
                "status": str(r.status), "message": r.message, "iterations": int(r.iterations or 0)}
        cache[stages] = (r.trajectory, prev_info + [info], None)
    except Exception as e:
        info = {"name": st.name, "seconds": time.perf_counter() - t0, "success": False,
                "status": "exception", "message": _one_line(e), "iterations": 0}
        cache[stages] = (prev_traj, prev_info + [info], f"{st.name}: {_one_line(e)}")
    return cache[stages]


def write_job_trajectories(out: JobOutput, folder: Path) -> None:
    """One CSV per row in the core's trajectory format, named by the row id."""
    from framework.trajectory import write_csv

    folder.mkdir(parents=True, exist_ok=True)
    for rid, t in out.trajectories.items():
        traj = Trajectory(t["lengths"], t["idx"])
        names = t.get("pose_names") or ("x", "y", "phi")
        write_csv(traj, folder / f"{rid}.csv", t.get("poses"), names)
