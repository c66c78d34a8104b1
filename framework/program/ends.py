"""A planned move brought to its exact approach poses (docs/program.md, "exact ends").

``attach_endpoints`` (framework/problem/endpoints.py) adds a rest-to-rest connector at each end, which
under an acceleration limit costs ``2 sqrt(d / amax)`` for a connector of length ``d``, however
short (0.5 s for a quarter of a cell at L = 64, amax = 0.1). Here the candidates are, and the
fastest segment-safe one is kept:

- the straight line between the exact poses, when it is segment-safe;
- the planned path *bent* onto the exact poses: each point moves by the end offsets weighted
  with a cosine ramp over the first and last ``RAMP_CELLS`` cells of arc length (a point at
  most half a cell away, spread smoothly), timed by one TOPP-RA piece over the whole path
  when the spline through its points stays within the smoothing tolerance (no rest where
  consecutive samples turn by more than 10 degrees), else by ``framework.motion.dynamics.path_motion``;
- the planned path with the connectors (``attach_endpoints``), which is always there.
"""

from __future__ import annotations

import numpy as np

from framework.motion.dynamics import SMOOTH_TOL_STEPS, Motion, duration_for, path_motion
from framework.motion.topp import SmoothPiece, spline_deviation
from framework.motion.trajectory import Trajectory
from framework.problem.endpoints import RAMP_CELLS, attach_endpoints, bent


def _safe(problem, lengths: np.ndarray) -> bool:
    pt, seg = problem.space.path_safety(problem.grid.index(lengths))
    return bool(pt.all() and seg.all())


#: TOPP-RA's grid points along a bent path (fewer than its default 1000: the bent paths are
#: short and many; the schedule's sample-by-sample re-check keeps the limits)
N_GRID = 300


def _timed(problem, lengths: np.ndarray) -> list[tuple[Trajectory, float]]:
    """The path with its own ``Motion`` and that motion's duration: one TOPP-RA piece over the
    whole path when the spline through the points stays within the smoothing tolerance of
    them and there is no jerk limit, else ``path_motion`` (rest at sharp corners)."""
    limits = problem.limits
    tol = SMOOTH_TOL_STEPS * problem.grid.h
    if limits.amax is not None and limits.jmax is None and len(lengths) > 2 and spline_deviation(lengths) <= tol:
        options = [(SmoothPiece(lengths, limits, N_GRID),)]
    else:
        options = [tuple(path_motion(lengths, limits, smooth_tol=tol, n_grid=N_GRID))]
    return [(Trajectory(lengths, None, motion=Motion(pcs, limits)), float(sum(p.duration for p in pcs)))
            for pcs in options]


def exact_ends(problem, traj: Trajectory, bound: float = 0.0) -> tuple[Trajectory, float]:
    """The fastest segment-safe motion among the candidates above, and its duration; a
    candidate within 1e-9 of ``bound`` (the move's certified bound) ends the search."""
    rs, rg = np.asarray(problem.start_request, float), np.asarray(problem.goal_request, float)
    att = attach_endpoints(problem, traj)
    best = (att, duration_for(problem, att) if len(att.lengths) > 1 else 0.0)
    if np.array_equal(rs, rg):
        return Trajectory(rs[None], None), 0.0
    cands = [np.vstack([rs, rg])]
    P = np.asarray(traj.lengths, dtype=float)
    if len(P) >= 2:
        cands.append(bent(P, rs, rg, RAMP_CELLS * problem.grid.h))
    for L in cands:
        if best[1] <= bound * (1 + 1e-9):
            break
        if _safe(problem, L):
            best = min([best, *_timed(problem, L)], key=lambda c: c[1])
    return best


__all__ = ["exact_ends"]
