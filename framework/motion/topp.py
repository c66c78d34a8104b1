"""Time-optimal motion along a smooth joint curve by TOPP-RA (``toppra``), docs/dynamics.md.

The curve is given as dense samples ``(K, m)``; it is parameterised by chord length (close
to arc length for dense samples) with a cubic spline through the samples, and TOPP-RA finds
the fastest rest-to-rest motion along it under per-drive speed and acceleration limits.

Corners must be blended first: a spline through the corners of a polyline leaves the
polyline (a global spline through unevenly spaced waypoints overshoots far), and TOPP-RA
on the polyline itself does not see its corners and passes them at speed. The samples must
be evenly dense along the curve, so the spline follows their polyline closely.

TOPP-RA's discretisation lets the sampled motion overshoot the limits slightly; the motion is
then slowed down uniformly in time by the factor ``k`` measured on a dense sampling (speeds
scale by 1/k, accelerations by 1/k^2), so the written schedules stay within the limits.
"""

from __future__ import annotations

import numpy as np

from framework.base.errors import TripodError
from framework.model.drives import DriveLimits
from framework.motion.reachability import speeds

#: points per TOPP-RA grid interval where the overshoot factor ``k`` is measured
CHECK_PER_INTERVAL = 16
#: TOPP-RA grid intervals per spline interval (besides ``n_grid`` even steps)
SUBDIVIDE = 2


#: at most this many points after densifying a curve's long segments
MAX_POINTS = 20000
#: segments longer than this many typical (median) segments are split into typical ones
LONG_SEGMENT = 3.0


def _clean(samples) -> np.ndarray:
    """Finite samples without repeated points; segments much longer than the typical one are
    split evenly (points on the same line), so the spline does not overshoot beside them."""
    q = np.asarray(samples, dtype=float)
    if q.ndim != 2 or len(q) < 1 or not np.all(np.isfinite(q)):
        raise TripodError(f"smooth path: need finite samples of shape (K, m) (got shape {q.shape})")
    if len(q) < 2:
        return q
    d = np.linalg.norm(np.diff(q, axis=0), axis=1)
    keep = np.concatenate([[True], d > 1e-12 * max(float(d.max()), np.finfo(float).tiny)])
    q, d = q[keep], d[keep[1:]]
    if len(d) == 0:
        return q
    step = max(float(np.median(d)), float(d.sum()) / MAX_POINTS)
    parts = np.where(d > LONG_SEGMENT * step, np.ceil(d / step - 1e-9), 1).astype(int)
    if parts.max() == 1:
        return q
    w = [np.arange(p) / p for p in parts]
    pts = [q[i] + w[i][:, None] * (q[i + 1] - q[i]) for i in range(len(d))]
    return np.vstack([*pts, q[-1:]])


class SmoothPiece:
    """The time-optimal rest-to-rest motion along the curve through ``samples``.

    ``duration`` is TOPP-RA's times the slow-down factor ``k >= 1``; ``at(t)`` gives
    positions, speeds and accelerations ``(n, m)``. ``jmax`` is not modelled (TOPP-RA limits
    speed and acceleration only). TOPP-RA's grid holds every sample (spline knot) and
    ``n_grid`` even steps.
    """

    def __init__(self, samples: np.ndarray, limits: DriveLimits, n_grid: int = 1000) -> None:
        self.limits = limits
        q = _clean(samples)
        self.first, self.last = q[0], q[-1]
        self.traj, self.T0, self.k, self.duration = None, 0.0, 1.0, 0.0
        if len(q) < 2:
            return
        self.traj, ratio_v, ratio_a = _toppra(q, limits, int(n_grid))
        self.T0 = float(self.traj.duration)
        self.slow_down(max(1.0, ratio_v, np.sqrt(ratio_a)))

    def slow_down(self, factor: float) -> None:
        """Run the motion ``factor`` times slower (speeds / factor, accelerations / factor^2)."""
        self.k *= float(factor)
        self.duration = self.k * self.T0

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float)
        m = len(self.first)
        if self.traj is None:
            return np.tile(self.first, (len(t), 1)), np.zeros((len(t), m)), np.zeros((len(t), m))
        tau = np.clip(t / self.k, 0.0, self.T0)
        k = self.k
        return self.traj(tau), self.traj(tau, 1) / k, self.traj(tau, 2) / (k * k)


def _toppra(q: np.ndarray, limits: DriveLimits, n_grid: int):
    """TOPP-RA's motion and its largest speed and acceleration ratios to the limits, measured
    on ``CHECK_PER_INTERVAL`` points of every grid interval (with the interval's own constant
    path acceleration, so the jumps at grid points count from both sides)."""
    import logging  # here: the plan path does not import logging

    import toppra
    from toppra.parametrizer import ParametrizeConstAccel

    logging.getLogger("toppra").setLevel(logging.WARNING)
    ss = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))])
    path = toppra.SplineInterpolator(ss, q)
    w = np.arange(SUBDIVIDE)[None, :] / SUBDIVIDE
    knots = np.append((ss[:-1, None] + w * np.diff(ss)[:, None]).ravel(), ss[-1])
    grid = np.union1d(knots, np.linspace(0.0, ss[-1], max(int(n_grid), 2) + 1))
    grid = grid[np.concatenate([[True], np.diff(grid) > 1e-9 * ss[-1]])]
    grid[-1] = ss[-1]
    try:  # TOPP-RA's stages in closed form (framework.motion.reachability): toppra's law
        sd = speeds(path, grid, limits.vmax, limits.amax)
    except TripodError:
        raise TripodError("TOPP-RA found no feasible motion along the smooth path (limits cannot be met)") from None
    x = sd * sd
    u = 0.5 * np.diff(x) / np.diff(grid)
    w = np.linspace(0.0, 1.0, CHECK_PER_INTERVAL + 1)[None, :]
    s = grid[:-1, None] + w * np.diff(grid)[:, None]
    xs = np.maximum(x[:-1, None] + 2 * u[:, None] * (s - grid[:-1, None]), 0.0)
    d1, d2 = path(s.ravel(), 1), path(s.ravel(), 2)
    vel = d1 * np.sqrt(xs.ravel())[:, None]
    acc = d1 * np.repeat(u, w.shape[1])[:, None] + d2 * xs.ravel()[:, None]
    ratio_a = float(np.abs(acc).max() / limits.amax) if limits.amax is not None else 0.0
    return ParametrizeConstAccel(path, grid, sd), float(np.abs(vel).max() / limits.vmax), ratio_a


def spline_deviation(samples: np.ndarray, per_segment: int = 8) -> float:
    """Largest distance between the chord-length spline through ``samples`` and their polyline
    (sampled ``per_segment`` times on each segment): how far a smooth schedule leaves it."""
    from scipy.interpolate import CubicSpline

    q = _clean(samples)
    if len(q) < 3:
        return 0.0
    ss = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))])
    w = (np.arange(1, per_segment) / per_segment)[None, :]
    s = (ss[:-1, None] + w * np.diff(ss)[:, None]).ravel()
    lin = (q[:-1, None, :] + w[..., None] * np.diff(q, axis=0)[:, None, :]).reshape(-1, q.shape[1])
    return float(np.linalg.norm(CubicSpline(ss, q)(s) - lin, axis=1).max())
