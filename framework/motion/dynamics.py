"""Durations and schedules under drive limits, exact path following (docs/dynamics.md).

A piecewise-linear joint path is split into maximal straight runs; the drives come to rest
at every corner, and each run is a rest-to-rest profile of its leading drive (the drive
with the largest travel; the others are scaled so all drives stay on the line): the paper's
constant speed without ``amax``, a trapezoid with ``amax``, a double-S profile with ``jmax``.
``duration_bound`` is a certified lower bound on the duration of any rest-to-rest trajectory
whose Chebyshev length is at least ``s_min``. Smooth paths (blended corners) are timed by
TOPP-RA (framework/motion/topp.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from framework.base.errors import TripodError
from framework.model.drives import DriveLimits
from framework.motion.objective import Objective
from framework.motion.profiles import (
    double_s_phases,
    duration_bound,
    rest_to_rest_time,
)
from framework.motion.sampling import (
    RunPiece,
    assemble,
    assemble_arrays,
    check_rate,
    schedule_frame,
)
from framework.motion.topp import SmoothPiece, spline_deviation

if TYPE_CHECKING:  # start-up cost: pandas only where a table is made
    import pandas as pd

__all__ = [
    "DriveObjective", "double_s_phases", "duration_bound", "polyline_duration", "polyline_schedule",
    "rest_to_rest_time", "smooth_duration", "smooth_schedule", "straight_runs",
]

#: directions of consecutive segments closer than this (unit vectors) belong to one run
RUN_RTOL = 1e-9


def straight_runs(lengths: np.ndarray, rtol: float = RUN_RTOL) -> list[tuple[int, int]]:
    """Maximal straight runs ``(i0, i1)`` (point indices) of the path ``lengths (K+1, m)``.

    Consecutive segments merge when their unit directions differ by at most ``rtol`` (so
    collinear steps in the same direction merge, a reversal does not). Segments shorter than
    ``rtol`` times the longest one (repeated points) belong to no run and break none.
    """
    L = np.asarray(lengths, dtype=float)
    if L.ndim != 2 or len(L) < 2:
        return []
    d = np.diff(L, axis=0)
    n = np.linalg.norm(d, axis=1)
    moving = n > rtol * max(float(n.max()), np.finfo(float).tiny)
    ks = np.flatnonzero(moving)
    if len(ks) == 0:
        return []
    u = d[ks] / n[ks, None]
    brk = np.flatnonzero(np.linalg.norm(np.diff(u, axis=0), axis=1) > rtol)
    starts = np.concatenate([[0], brk + 1])
    ends = np.concatenate([brk, [len(ks) - 1]])
    return [(int(ks[a]), int(ks[b]) + 1) for a, b in zip(starts, ends, strict=True)]


def run_travels(lengths: np.ndarray, runs: list[tuple[int, int]] | None = None) -> np.ndarray:
    """Leading-drive travel ``max_j |L_{i1,j} - L_{i0,j}|`` of each straight run."""
    L = np.asarray(lengths, dtype=float)
    runs = straight_runs(L) if runs is None else runs
    if not runs:
        return np.zeros(0)
    r = np.asarray(runs)
    return np.abs(L[r[:, 1]] - L[r[:, 0]]).max(axis=1)


def polyline_duration(lengths: np.ndarray, limits: DriveLimits) -> float:
    """Duration of a piecewise-linear path followed exactly, at rest at every corner.

    Without ``amax`` this is the paper's ``S_inf / vmax`` (eq. 1).
    """
    L = np.asarray(lengths, dtype=float)
    if limits.amax is None:
        d = np.abs(np.diff(L, axis=0))
        return float(d.max(axis=1).sum()) / limits.vmax if len(d) else 0.0
    return float(np.sum(rest_to_rest_time(run_travels(L), limits)))


# --- schedules -----------------------------------------------------------------------------


def polyline_schedule(lengths: np.ndarray, limits: DriveLimits, rate: float = 1000.0) -> pd.DataFrame:
    """Positions, speeds, accelerations of every drive at ``rate`` Hz along the path, at rest at
    every corner: columns ``t, l1..lm, v1..vm, a1..am`` (and ``j1..jm`` under ``jmax``); first
    and last rows are the path's
    exact end points, the last at ``t = T`` (``polyline_duration``)."""
    L = np.asarray(lengths, dtype=float)
    pieces = [RunPiece(L[i0], L[i1], limits) for i0, i1 in straight_runs(L)]
    return assemble(pieces, L[0], L[-1], rate, rest=limits.amax is not None, limits=limits)


def smooth_duration(samples: np.ndarray, limits: DriveLimits, n_grid: int = 1000) -> float:
    """TOPP-RA's least duration along the smooth curve through dense ``samples (K, m)``, from
    rest to rest under per-drive ``vmax`` and ``amax`` (``jmax`` is not modelled by TOPP-RA);
    without ``amax`` the paper's ``S_inf / vmax`` of the samples' polyline.
    The corners of a polyline must be blended first (see framework/motion/topp.py)."""
    if limits.amax is None:  # the paper's model: constant Chebyshev speed, exact
        return polyline_duration(samples, limits)
    return SmoothPiece(samples, limits, n_grid).duration


def smooth_schedule(samples: np.ndarray, limits: DriveLimits, rate: float = 1000.0,
                    n_grid: int = 1000) -> pd.DataFrame:
    """The schedule (as ``polyline_schedule``) of ``smooth_duration``'s time-optimal motion."""
    q = np.asarray(samples, dtype=float)
    if limits.amax is None:
        return polyline_schedule(q, limits, rate)
    piece = SmoothPiece(q, limits, n_grid)
    return assemble([piece] if piece.duration > 0 else [], q[0], q[-1], rate, rest=True, limits=limits)


#: turns sharper than this (degrees) are corners where the drives stop; gentler turns (the
#: dense samples of a blended curve) stay inside one smooth piece timed by TOPP-RA
CORNER_DEG = 10.0


def path_pieces(lengths: np.ndarray, corner_deg: float = CORNER_DEG) -> list[tuple[int, int]]:
    """The path split at its sharp corners: point ranges ``(i0, i1)``, each one straight run or
    a chain of runs that turn by at most ``corner_deg`` from one to the next."""
    L = np.asarray(lengths, dtype=float)
    runs = straight_runs(L)
    if len(runs) < 2:
        return runs
    r = np.asarray(runs)
    u = L[r[:, 1]] - L[r[:, 0]]
    u /= np.linalg.norm(u, axis=1)[:, None]
    sharp = np.flatnonzero((u[:-1] * u[1:]).sum(axis=1) < math.cos(math.radians(corner_deg)))
    starts = np.concatenate([[0], sharp + 1])
    ends = np.concatenate([sharp, [len(runs) - 1]])
    return [(runs[a][0], runs[b][1]) for a, b in zip(starts, ends, strict=True)]


def path_motion(lengths: np.ndarray, limits: DriveLimits, corner_deg: float = CORNER_DEG,
                smooth_tol: float | None = None, n_grid: int = 1000) -> list:
    """The motion pieces of a path: a ``RunPiece`` per straight run between sharp corners, a
    TOPP-RA ``SmoothPiece`` per chain of gentle turns (with ``amax``; when the spline through
    its points stays within ``smooth_tol`` of them, if given; else the chain stops at every
    turn too; always with ``jmax``, which TOPP-RA does not model). Without ``amax`` it is the
    paper's model, straight runs at full speed."""
    L = np.asarray(lengths, dtype=float)
    pieces: list = []
    for i0, i1 in path_pieces(L, corner_deg):
        seg = L[i0 : i1 + 1]
        runs = straight_runs(seg)
        # TOPP-RA limits speed and acceleration only: under a jerk limit every run rests
        smooth = len(runs) > 1 and limits.amax is not None and limits.jmax is None
        if smooth and smooth_tol is not None:
            smooth = spline_deviation(seg) <= smooth_tol
        if smooth:
            pieces.append(SmoothPiece(seg, limits, n_grid))
        else:
            pieces.extend(RunPiece(seg[a], seg[b], limits) for a, b in runs)
    return pieces


def path_duration(lengths: np.ndarray, limits: DriveLimits, **kw) -> float:
    """Duration of ``path_motion``: ``polyline_duration`` for a path without gentle turns."""
    return float(sum(p.duration for p in path_motion(lengths, limits, **kw)))


def path_schedule(lengths: np.ndarray, limits: DriveLimits, rate: float = 1000.0, **kw) -> pd.DataFrame:
    """The schedule of ``path_motion`` (columns as ``polyline_schedule``)."""
    L = np.asarray(lengths, dtype=float)
    check_rate(rate)
    return assemble(path_motion(L, limits, **kw), L[0], L[-1], rate, rest=limits.amax is not None,
                    limits=limits)


@dataclass(frozen=True)
class Motion:
    """A trajectory's own time law: ``pieces`` one after the other (each with ``duration`` and
    ``at(t) -> (pos, vel, acc)``), within ``limits`` by construction of whoever built it."""

    pieces: tuple
    limits: DriveLimits

    @property
    def duration(self) -> float:
        return float(sum(p.duration for p in self.pieces))


def motion_of(problem, traj) -> list:
    """The motion pieces that time ``traj`` under the problem's limits: its own ``Motion``
    when it was built under those limits, else ``path_motion`` of its points."""
    limits = problem.limits
    own = getattr(traj, "motion", None)
    if isinstance(own, Motion) and own.limits == limits:
        return list(own.pieces)
    return path_motion(traj.lengths, limits, smooth_tol=SMOOTH_TOL_STEPS * problem.grid.h)


#: a smooth piece's spline may leave its points' polyline by at most this many grid steps
SMOOTH_TOL_STEPS = 0.01


def schedule_for(problem, traj, rate: float = 1000.0) -> pd.DataFrame:
    """The executable schedule of a trajectory under the problem's drive limits: rest at every
    sharp corner, TOPP-RA along densely sampled blended curves (``path_schedule``)."""
    return schedule_frame(*schedule_arrays(problem, traj, rate))


def schedule_arrays(problem, traj, rate: float = 1000.0) -> tuple:
    """``schedule_for``'s samples as arrays ``(t, pos, vel, acc, jrk)`` (``assemble_arrays``)."""
    limits = problem.limits
    L = np.asarray(traj.lengths, dtype=float)
    return assemble_arrays(motion_of(problem, traj), L[0], L[-1], check_rate(rate),
                           rest=limits.amax is not None, limits=limits)


def duration_for(problem, traj) -> float:
    """``duration_dynamic`` of a result row: the duration of ``schedule_for``'s motion
    (``polyline_duration`` on a grid path). A written smooth schedule can come out longer by
    its sample-by-sample re-check (``assemble``), by about 1e-6 relative or less."""
    return float(sum(p.duration for p in motion_of(problem, traj)))


# --- the objective -------------------------------------------------------------------------


class DriveObjective(Objective):
    """The duration under the drive limits, in seconds (docs/dynamics.md).

    ``path_cost`` is ``polyline_duration`` (rest at every corner); it is not a sum over
    segments (``additive = False``): ``segment_costs`` is each segment's paper time
    ``max_j |d_j| / vmax`` (eq. 1), the fallback for plug-ins that need additive costs.
    ``bound(problem)`` is ``duration_bound`` of the problem's wavefront bound.
    """

    name = "drives"
    units = "s"
    additive = False

    def __init__(self, limits: DriveLimits) -> None:
        if not isinstance(limits, DriveLimits):
            raise TripodError(f"DriveObjective needs DriveLimits (got {type(limits).__name__})")
        self.limits = limits

    def __repr__(self) -> str:
        return f"DriveObjective({self.limits!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, DriveObjective) and other.limits == self.limits

    def __hash__(self) -> int:
        return hash((self.name, self.limits))

    def segment_costs(self, d: np.ndarray) -> np.ndarray:
        """Eq. 1 per segment: ``max_j |d_j| / vmax`` (seconds)."""
        return np.abs(np.asarray(d, dtype=float)).max(axis=-1) / self.limits.vmax

    def path_cost(self, lengths: np.ndarray) -> float:
        return polyline_duration(lengths, self.limits)

    def grid_path_cost(self, idx: np.ndarray, h: float) -> float:
        """``path_cost`` of a grid path: its runs and travels from the integer steps."""
        return polyline_duration(np.asarray(idx, dtype=np.int64) * float(h), self.limits)

    def bound(self, s_min: float, chord: float) -> float:
        """Theorems 1-2: the shortest rest-to-rest duration of any path at least ``s_min`` long."""
        return duration_bound(s_min, self.limits)

    def describe(self) -> dict:
        return {"objective": self.name, "objective_units": self.units, **self.limits.describe()}
