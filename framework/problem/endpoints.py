"""Exact endpoints: a grid trajectory extended to the joint lengths the scene asked for.

The scene's start and goal (a pose through IK, or lengths) are snapped to grid cells for
planning; the executed trajectory starts and ends at the requested lengths. The connecting
segments, from the request to the snapped cell, pass the same exact segment test as every
other segment (framework/space/safety.py); an unsafe one is an error (docs/dynamics.md).
"""

from __future__ import annotations

import numpy as np

from framework.base.errors import TripodError
from framework.motion.trajectory import Trajectory
from framework.space.safety import segments_safe


def requested_lengths(problem) -> tuple[np.ndarray, np.ndarray]:
    """``(start, goal)`` joint lengths the scene asked for; a cell's own lengths for an
    endpoint given by grid index."""
    out = []
    for req, cell in ((problem.start_request, problem.start), (problem.goal_request, problem.goal)):
        out.append(np.asarray(req, dtype=float) if req is not None else problem.grid.lengths(np.array(cell)))
    return out[0], out[1]


def _fmt(v: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.6g}" for x in v) + "]"


def _joins(problem, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether the straight segment between lengths ``a`` and ``b`` is segment-safe."""
    grid = problem.grid
    return bool(segments_safe(problem.free, grid.index(a)[None], grid.index(b)[None])[0])


def require_connected_ends(problem) -> None:
    """One ``TripodError`` line when a requested end cannot be joined to its snapped cell by a
    segment-safe straight segment (the requested lengths lie in a forbidden cell of B, and the
    nearest allowed cell is beyond a forbidden one): every trajectory from C0 to CK would
    then fail ``attach_endpoints``."""
    rs, rg = requested_lengths(problem)
    grid = problem.grid
    for end, req, cell in (("start", rs, problem.start), ("goal", rg, problem.goal)):
        if not _joins(problem, req, grid.lengths(np.array(cell))):
            moved = float(np.abs(grid.index(req) - np.array(cell)).max())
            raise TripodError(
                f"{end}: the requested lengths {_fmt(req)} lie in a forbidden cell of B, and the "
                f"segment to the nearest allowed cell {list(cell)} ({moved:.2g} cells away) is not "
                f"segment-safe: move the {end} (safety: {problem.spec.safety})")


def attach_endpoints(problem, traj: Trajectory) -> Trajectory:
    """``traj`` with the requested start prepended and the requested goal appended (where they
    differ from its first and last points); the result is off the grid (``idx`` None).

    Raises ``TripodError`` when a connecting segment is not segment-safe. When the requested
    start is the requested goal, the move is that one point (duration 0, gap 0).
    """
    L = np.asarray(traj.lengths, dtype=float)
    rs, rg = requested_lengths(problem)
    grid = problem.grid
    tol = 1e-9 * grid.h
    if np.abs(rs - rg).max() <= tol:
        on_grid = np.abs(grid.lengths(np.array(problem.start)) - rs).max() <= tol
        return Trajectory(rs[None], np.array(problem.start)[None] if on_grid else None)
    pts = [L]
    for end, req, near in (("start", rs, L[0]), ("goal", rg, L[-1])):
        if np.abs(req - near).max() <= tol:
            continue
        if not _joins(problem, req, near):
            raise TripodError(
                f"{end}: the segment from the requested lengths {_fmt(req)} to the trajectory's "
                f"{'first' if end == 'start' else 'last'} point {_fmt(near)} passes through a "
                f"forbidden cell of B (not segment-safe)"
            )
        pts.insert(0 if end == "start" else len(pts), req[None])
    if len(pts) == 1:
        return traj
    return Trajectory(np.vstack(pts), None, motion=_extended_motion(traj.motion, pts))


#: the bend onto an exact end is spread over this many cells of the path's Chebyshev length
RAMP_CELLS = 6.0


def bent(P: np.ndarray, rs: np.ndarray, rg: np.ndarray, ramp: float) -> np.ndarray:
    """``P`` with its first point moved to ``rs`` and its last to ``rg``, the offsets fading
    out with ``(1 + cos(pi s / ramp)) / 2`` of the arc length ``s`` from each end."""
    s = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(P, axis=0)).max(axis=1))])
    ramp = max(min(ramp, s[-1] / 2), 1e-300)
    w0 = np.where(s < ramp, (1 + np.cos(np.pi * s / ramp)) / 2, 0.0)
    w1 = np.where(s[-1] - s < ramp, (1 + np.cos(np.pi * (s[-1] - s) / ramp)) / 2, 0.0)
    out = P + w0[:, None] * (rs - P[0]) + w1[:, None] * (rg - P[-1])
    out[0], out[-1] = rs, rg
    return out


def exact_path(problem, traj: Trajectory) -> Trajectory:
    """The path a duration refiner times (docs/dynamics.md, "Exact endpoints"): ``traj``
    *bent* onto the requested lengths (``bent`` over ``RAMP_CELLS`` cells at each end) when
    that is segment-safe and no slower than ``attach_endpoints``' path (rest-to-rest
    connectors), else the connectors' path. Either way the first and last points are the
    requested lengths and the refiner's "never slower than the input" holds against the
    input as a result row measures it."""
    from framework.motion.dynamics import Motion, duration_for, motion_of

    att = attach_endpoints(problem, traj)
    rs, rg = requested_lengths(problem)
    P = np.asarray(traj.lengths, dtype=float)
    if len(att.lengths) == len(P) or len(P) < 2:  # nothing attached, or the one-point move
        return att
    B = bent(P, rs, rg, RAMP_CELLS * problem.grid.h)
    pt_ok, seg_ok = problem.space.path_safety(problem.grid.index(B))
    if not (pt_ok.all() and seg_ok.all()):
        return att
    out, att = (Trajectory(T.lengths, T.idx, motion=Motion(tuple(motion_of(problem, T)), problem.limits))
                for T in (Trajectory(B, None), att))  # timed once: the refiner reads the motion
    return out if duration_for(problem, out) <= duration_for(problem, att) else att


def _extended_motion(motion, pts: list[np.ndarray]):
    """A trajectory's own ``Motion`` with a rest-to-rest run on each connecting segment."""
    from framework.motion.dynamics import Motion
    from framework.motion.sampling import RunPiece

    if not isinstance(motion, Motion):
        return None
    pieces = list(motion.pieces)
    if len(pts[0]) == 1:  # a requested start was prepended
        pieces.insert(0, RunPiece(pts[0][0], pts[1][0], motion.limits))
    if len(pts[-1]) == 1:
        pieces.append(RunPiece(pts[-2][-1], pts[-1][0], motion.limits))
    return Motion(tuple(pieces), motion.limits)
