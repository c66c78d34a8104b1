"""What each frame of an animation shows: the executable schedule of a trajectory sampled at the frame rate, with the pose and clearance at each frame (docs/look.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from framework.base.errors import TripodError
from framework.motion.trajectory import Trajectory


def frame_count(duration: float, fps: float) -> int:
    """Frames of a motion of ``duration`` seconds at ``fps``: ``ceil(T fps) + 1`` (t = 0 and t = T
    included; a float tolerance of 1e-9 frames keeps T fps = 20 at 21 frames)."""
    return int(math.ceil(duration * fps - 1e-9)) + 1 if duration > 0 else 1


def schedule_of(problem, traj: Trajectory, rate: float) -> pd.DataFrame:
    """How the animation is timed: the executable schedule of ``framework.motion.dynamics``
    (``t, l1..lm, v1..vm, a1..am`` at ``rate`` Hz, first row at C0, last row at CK), under the
    scene's drive limits, or the paper's eq. 1 timing when the scene sets only ``vmax``."""
    from framework.motion.dynamics import schedule_for

    return schedule_for(problem, traj, rate)


@dataclass
class Frames:
    """The state at every frame: time, drive lengths and speeds, pose and tool point (None
    without FK), the tool's clearance from the workpiece (inf without one) and whether it is
    below the scene's clearance R."""

    t: np.ndarray
    lengths: np.ndarray
    speeds: np.ndarray
    poses: np.ndarray | None
    tool: np.ndarray | None
    clearance: np.ndarray
    violated: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        return float(self.t[-1])


def frames_of(problem, traj: Trajectory, fps: float) -> Frames:
    """Sample the schedule at ``fps`` and put each instant through the forward kinematics."""
    sched = schedule_of(problem, traj, fps)
    m = problem.m
    L = sched[[f"l{j + 1}" for j in range(m)]].to_numpy()
    V = sched[[f"v{j + 1}" for j in range(m)]].to_numpy()
    poses = tool = None
    clear = np.full(len(L), np.inf)
    if problem.mechanism.has_fk:
        poses = problem.path_poses(L)
        if np.isnan(poses).any():
            k = int(np.argwhere(np.isnan(poses).any(axis=1))[0, 0])
            raise TripodError(f"trajectory: at t = {sched['t'].iloc[k]:.4g} s the lengths "
                              f"{np.round(L[k], 6).tolist()} have no pose of the chosen aspect")
        tool = problem.mechanism.tool_xy(poses)
        if problem.workpiece is not None and problem.workpiece.A.any():
            clear = problem.workpiece.clearance(tool)
    violated = clear < problem.clearance
    return Frames(sched["t"].to_numpy(), L, V, poses, tool, clear, violated)
