"""What the duration refiners share: the input check and the duration they compare."""

from __future__ import annotations

import numpy as np

from framework.base.status import Status
from framework.motion.dynamics import duration_for
from framework.motion.trajectory import Trajectory
from framework.planning.refiner import RefineResult
from framework.problem import Problem
from framework.space.safety import path_safety


def input_problem(problem: Problem, trajectory: Trajectory) -> str:
    """Why a trajectory cannot be refined ('' when it can): it must join C0 to CK and be
    segment-safe (the exact test of ``framework.space.safety``)."""
    fidx = trajectory.index_coords(problem.grid)
    ends = np.rint(fidx[[0, -1]]).astype(np.int64)
    if tuple(ends[0]) != tuple(problem.start) or tuple(ends[1]) != tuple(problem.goal):
        return "input does not start at C0 and end at CK"
    pt_ok, seg_ok = path_safety(problem.free, fidx)
    if not (pt_ok.all() and seg_ok.all()):
        return (f"input is not segment-safe ({int((~pt_ok).sum())} unsafe points, "
                f"{int((~seg_ok).sum())} unsafe segments)")
    return ""


def precheck(problem: Problem, trajectory: Trajectory):
    """The start of a refiner of corners: the input's duration, the ``info`` with it and the
    drive limits, or the ``RefineResult`` that returns the input (unsafe input, or no
    acceleration limit, where corners cost nothing)."""
    why = input_problem(problem, trajectory)
    if why:
        return RefineResult(trajectory, Status.input_unsafe, f"input returned unchanged: {why}")
    t_in = duration(problem, trajectory)
    info: dict = {"duration_input": t_in}
    limits = problem.limits
    if limits.amax is None:
        return RefineResult(trajectory, Status.not_improved, "without an acceleration limit corners "
                            "cost nothing", info=info)
    return t_in, info, limits


def duration(problem: Problem, trajectory: Trajectory) -> float:
    """The duration a result row reports (``duration_dynamic``): rest at sharp corners,
    TOPP-RA along blended curves (``framework.motion.dynamics.duration_for``)."""
    return duration_for(problem, trajectory)
