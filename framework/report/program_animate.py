"""``tripod animate JOB.yaml DIR/schedule.csv``: a whole job played from its schedule
(docs/program.md). The frames are the schedule interpolated at ``fps``, drawn by
``framework.report.animate``'s renderer."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from framework.base.errors import TripodError


def is_job(path: str | Path) -> bool:
    """Whether a YAML file is a job file (it has ``program:``)."""
    from framework.base.validation import load_yaml

    data = load_yaml(path)
    return isinstance(data, dict) and "program" in data


def read_schedule(path: str | Path, m: int) -> pd.DataFrame:
    path = Path(path)
    if not path.exists():
        raise TripodError(f"schedule: file not found: {path}")
    df = pd.read_csv(path)
    need = ["t"] + [f"{c}{j + 1}" for c in "lv" for j in range(m)]
    missing = [c for c in need if c not in df.columns]
    if missing:
        raise TripodError(f"schedule {path}: missing columns {', '.join(missing)} (the job has {m} drives)")
    if len(df) == 0 or not np.all(np.diff(df["t"].to_numpy()) >= 0):
        raise TripodError(f"schedule {path}: needs rows with non-decreasing t")
    return df


def job_frames(problem, df: pd.DataFrame, fps: float):
    """``Frames`` at ``t_k = k / fps`` and the last instant, interpolated from the schedule."""
    from framework.report.frames import Frames, frame_count

    t_all = df["t"].to_numpy()
    T = float(t_all[-1])
    n = frame_count(T, fps)
    t = np.minimum(np.arange(n) / fps, T)
    m = problem.m
    L = np.stack([np.interp(t, t_all, df[f"l{j + 1}"]) for j in range(m)], axis=1)
    V = np.stack([np.interp(t, t_all, df[f"v{j + 1}"]) for j in range(m)], axis=1)
    poses = tool = None
    clear = np.full(n, np.inf)
    if problem.mechanism.has_fk:
        poses = problem.path_poses(L)
        tool = problem.mechanism.tool_xy(np.nan_to_num(poses))
        if problem.workpiece is not None and problem.workpiece.A.any():
            clear = problem.workpiece.clearance(tool)
    working = np.isin(np.searchsorted(t_all, t, side="right") - 1, np.flatnonzero(
        df["segment"].astype(str).str.startswith("stage").to_numpy())) if "segment" in df else np.zeros(n, bool)
    violated = (clear < problem.clearance) & ~working  # the tool machines during a stage
    return Frames(t, L, V, poses, tool, clear, violated)


def animate_job(args) -> int:
    """The ``animate`` command for a job file and its ``schedule.csv``."""
    from framework.program.spec import load_job
    from framework.report.animate import FORMATS, Renderer, _images, write_strip
    from framework.report.video import find_ffmpeg, write_gif, write_mp4

    out = Path(args.out)
    if out.suffix.lower() not in FORMATS:
        raise TripodError(f"--out {out}: unknown format '{out.suffix}'; use .gif, .mp4 or .png (a frame strip)")
    if not (math.isfinite(args.fps) and args.fps > 0):
        raise TripodError(f"--fps: must be a positive number (got {args.fps:g})")
    job = load_job(args.scene, L=args.L)
    df = read_schedule(args.traj, job.space.m)
    first = job.stages[0].start
    prob = move_problem_free(job, first)
    frames = job_frames(prob, df, args.fps)
    renderer = Renderer(prob, frames)
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        if out.suffix.lower() == ".gif":
            k = write_gif(_images(renderer, range(len(frames))), out, args.fps)
        elif out.suffix.lower() == ".mp4":
            ff = find_ffmpeg()
            if ff is None:
                raise TripodError(f"--out {out}: writing MP4 needs ffmpeg, which is not on PATH")
            k = write_mp4(_images(renderer, range(len(frames))), out, args.fps, ff)
        else:
            k = write_strip(renderer, out, args.frames)
    finally:
        renderer.close()
    print(f"wrote {out}: {k} frames, job {frames.duration:.3f} s at {args.fps:g} fps ({job.n} stages)")
    return 0


def move_problem_free(job, target):
    """A ``Problem`` on the job's space (the renderer reads its mechanism, workpiece, B)."""
    from framework.problem.build import objective_of_scene
    from framework.problem.definition import Problem

    return Problem(name=job.name, space=job.space, start=target.cell, goal=target.cell,
                   objective=objective_of_scene(job.spec), vmax=job.spec.vmax, spec=job.spec)


__all__ = ["animate_job", "is_job", "job_frames", "read_schedule"]
