"""The checks ``fir`` (optimisers/fir/) makes of its dense samples, decided exactly but faster.

Every chord between consecutive samples must pass the exact segment test against B, and every
sample the forward-kinematics margins: clearance ``>= floor[0]`` and ``aspect * J >= floor[1]``
over all its poses of the aspect (``Space.sample_margins``). The clearance is the exact
distance to the nearest forbidden pixel; ``Workpiece.clearance`` computes it against every
boundary pixel. Here it is computed only where a cheap bound cannot decide: the distance
``d`` is 1-Lipschitz, so with ``D`` the exact distance of the nearest pixel point ``q``
(the Euclidean distance transform of the free pixels, ``Workpiece.padded_distance``),
``D(q) - |p - q| <= d(p) <= D(q) + |p - q|``. A point whose lower bound reaches the floor
passes, one whose upper bound is below it fails, and only the others are measured exactly;
the decision is the exact test's (docs/dynamics.md, section 4).
"""

from __future__ import annotations

import math

import numpy as np

#: relative margin on the bounds (the transform and the distances round differently)
ROUND = 1e-12


def _distance_table(workpiece, reach: float) -> tuple[np.ndarray, int]:
    """``(D, pad)`` of ``Workpiece.padded_distance`` for a reach of ``reach``, kept in the
    workpiece's cache (one per padding)."""
    dx, dy = workpiece.spacing
    pad = int(math.ceil(reach / min(dx, dy))) + 2
    key = ("padded_distance", pad)
    if key not in workpiece.cache:
        workpiece.cache[key] = workpiece.padded_distance(reach)
    return workpiece.cache[key]


def _bounds(workpiece, xy: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of each point's distance to the nearest forbidden pixel from
    the nearest pixel point's exact distance (``-inf, inf`` outside the padded table), each
    widened by the rounding margin."""
    D, pad = _distance_table(workpiece, r)
    xmin, _, ymin, _ = workpiece.extent
    dx, dy = workpiece.spacing
    with np.errstate(invalid="ignore"):
        m = np.rint((xy[:, 0] - xmin) / dx) + pad
        n = np.rint((xy[:, 1] - ymin) / dy) + pad
    inside = np.isfinite(m) & np.isfinite(n) & (m >= 0) & (n >= 0) & (m < D.shape[0]) & (n < D.shape[1])
    mi, ni = np.where(inside, m, 0).astype(np.int64), np.where(inside, n, 0).astype(np.int64)
    off = np.hypot(xy[:, 0] - (xmin + (mi - pad) * dx), xy[:, 1] - (ymin + (ni - pad) * dy))
    d = D[mi, ni]
    tol = ROUND * (1.0 + abs(r) + d + off)
    return np.where(inside, d - off - tol, -np.inf), np.where(inside, d + off + tol, np.inf)


def clearance_at_least(workpiece, xy: np.ndarray, r: float) -> np.ndarray:
    """Per point of ``xy (K, 2)``: its exact distance to the nearest forbidden pixel is
    ``>= r`` (``Workpiece.clearance``, measured only where the distance transform's bounds
    do not decide)."""
    xy = np.asarray(xy, dtype=float)
    if not workpiece.A.any():
        return np.ones(len(xy), dtype=bool)
    lb, ub = _bounds(workpiece, xy, r)
    ok = lb >= r
    unsure = ~ok & ~(ub < r)
    if unsure.any():
        ok[unsure] = workpiece.clearance(xy[unsure]) >= r
    return ok


def clearance_capped(workpiece, xy: np.ndarray, r: float) -> np.ndarray:
    """Per point of ``xy (K, 2)``: ``min(r, exact distance to the nearest forbidden pixel)``,
    measured only where the distance transform's lower bound is below ``r``."""
    xy = np.asarray(xy, dtype=float)
    out = np.full(len(xy), float(r))
    if not workpiece.A.any():
        return out
    lb, _ = _bounds(workpiece, xy, r)
    low = ~(lb >= r)
    if low.any():
        out[low] = np.minimum(r, workpiece.clearance(xy[low]))
    return out


def margins_ok(space, pts: np.ndarray, floor: tuple[float, float]) -> np.ndarray:
    """Per sample of ``pts (K, m)``: every pose of the aspect has clearance ``>= floor[0]``
    and ``aspect * J >= floor[1]``, and there is one (``Space.sample_margins`` compared with
    the floor, with the clearance measured only where it decides)."""
    mech = space.mechanism
    poses, mask = space.poses_along(np.asarray(pts, dtype=float))
    poses = np.nan_to_num(poses)
    J = mech.aspect * mech.jacobian(poses)
    ok = mask.any(axis=1) & np.where(mask, J >= floor[1], True).all(axis=1)
    wp = space.workpiece
    if wp is not None and wp.A.any():
        sel = mask & ok[:, None]
        fine = np.ones(mask.shape, dtype=bool)
        fine[sel] = clearance_at_least(wp, mech.tool_xy(poses)[sel], floor[0])
        ok &= fine.all(axis=1)
    return ok


def path_floor(space, lengths: np.ndarray, clearance: float, jmin: float, per_cell: int) -> tuple[float, float]:
    """``(min(clearance, c), min(jmin, j))`` with ``c`` and ``j`` the smallest clearance and
    ``aspect * J`` along the polyline ``lengths`` sampled as ``Space.continuous_check`` does
    (``per_cell`` samples per grid step): that check's values where they are below the
    margins, the clearance measured only where the distance transform cannot rule it out."""
    L = np.asarray(lengths, dtype=float)
    d = np.diff(L, axis=0)
    steps = np.maximum(1, np.ceil(np.abs(d).max(axis=1) / space.grid.h * per_cell)).astype(int)
    k = np.repeat(np.arange(len(d)), steps)
    s = (np.arange(len(k)) - np.repeat(np.cumsum(steps) - steps, steps) + 1) / np.repeat(steps, steps)
    pts = np.vstack([L[:1], L[k] + s[:, None] * d[k]])
    mech = space.mechanism
    poses, mask = space.poses_along(pts)
    poses = np.nan_to_num(poses)
    J = mech.aspect * mech.jacobian(poses)
    jac = np.where(mask, J, np.inf).min(axis=1)
    jac[~mask.any(axis=1)] = -math.inf
    clr = float(clearance)
    wp = space.workpiece
    if wp is not None and wp.A.any() and mask.any():
        clr = min(clr, float(clearance_capped(wp, mech.tool_xy(poses)[mask], clearance).min()))
    return clr, min(float(jmin), float(jac.min()))
