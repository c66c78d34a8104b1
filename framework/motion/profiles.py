"""Rest-to-rest profiles of one drive and the certified duration bound (docs/dynamics.md).

Without ``amax`` the paper's constant speed (eq. 1); with ``amax`` the trapezoid (triangle);
with ``jmax`` too the symmetric double-S profile in closed form (Biagiotti & Melchiorri).
"""

from __future__ import annotations

import math

import numpy as np

from framework.base.errors import TripodError
from framework.model.drives import DriveLimits


def _travel(s) -> np.ndarray:
    s = np.asarray(s, dtype=float)
    if not np.all(np.isfinite(s)) or np.any(s < 0):
        raise TripodError(f"travel must be finite and >= 0 (got {s.ravel()[:3].tolist()})")
    return s


def double_s_phases(s, limits: DriveLimits) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Tj, Ta, Tv)`` of the symmetric rest-to-rest double-S profile over travel ``s``.

    Biagiotti & Melchiorri, Trajectory Planning for Automatic Machines and Robots (2008),
    section 3.4 with v0 = v1 = 0: ``Tj`` jerk phase, ``Ta`` acceleration phase (the
    deceleration is its mirror), ``Tv`` constant speed; the duration is ``2 Ta + Tv``.
    """
    s = _travel(s)
    v, a, j = limits.vmax, limits.amax, limits.jmax
    if v * j >= a * a:  # vmax reached with amax reached
        tj_v, ta_v = a / j, a / j + v / a
    else:  # vmax reached before amax
        tj_v = math.sqrt(v / j)
        ta_v = 2 * tj_v
    tv = s / v - ta_v
    cruise = tv >= 0
    # vmax not reached: with amax (case 2a) or without (pure jerk, case 2b)
    tj_a = a / j
    ta_a = tj_a / 2 + np.sqrt(tj_a * tj_a / 4 + s / a)
    with_a = ta_a >= 2 * tj_a
    tj_b = np.cbrt(s / (2 * j))
    Tj = np.where(cruise, tj_v, np.where(with_a, tj_a, tj_b))
    Ta = np.where(cruise, ta_v, np.where(with_a, ta_a, 2 * tj_b))
    Tv = np.where(cruise, tv, 0.0)
    return Tj, Ta, Tv


def rest_to_rest_time(s, limits: DriveLimits):
    """Least time to move one drive by ``s`` from rest to rest under ``limits`` (docs/dynamics.md).

    Paper eq. 1 without ``amax`` (``s / v``); with ``amax`` the trapezoid ``s/v + v/a`` when
    ``s >= v^2/a``, else the triangle ``2 sqrt(s/a)``; with ``jmax`` the double-S profile.
    Scalar in, float out; array in, array out.
    """
    s_arr = _travel(s)
    v, a = limits.vmax, limits.amax
    if a is None:
        t = s_arr / v
    elif limits.jmax is None:
        t = np.where(s_arr >= v * v / a, s_arr / v + v / a, 2 * np.sqrt(s_arr / a))
    else:
        _, Ta, Tv = double_s_phases(s_arr, limits)
        t = np.where(s_arr > 0, 2 * Ta + Tv, 0.0)
    return float(t) if np.ndim(s) == 0 else t


def _jerk_bound_time(s: float, v: float, a: float, j: float) -> float:
    """Inverse of ``F(T) = int_0^T min(v, g(t), g(T - t)) dt`` with ``g(t) = int_0^t min(a, j u) du``."""
    tau = a / j
    t_v = math.sqrt(2 * v / j) if v <= a * tau / 2 else v / a + tau / 2

    def G(t: float) -> float:  # int_0^t g
        return j * t**3 / 6 if t <= tau else a * (t * t - tau * t + tau * tau / 3) / 2

    s_star = 2 * G(t_v)
    if s >= s_star:
        return 2 * t_v + (s - s_star) / v
    if s / 2 <= j * tau**3 / 6:
        return 2 * math.cbrt(3 * s / j)
    return 2 * (tau / 2 + math.sqrt(s / a - tau * tau / 12))


def duration_bound(s_min: float, limits: DriveLimits) -> float:
    """Certified lower bound on the duration of any trajectory that starts and ends at rest and
    whose Chebyshev length is at least ``s_min`` (proofs in docs/dynamics.md).

    ``s_min / v`` (eq. 1) without ``amax``; ``s_min/v + v/a`` if ``s_min >= v^2/a`` else
    ``2 sqrt(s_min/a)`` with ``amax``; with ``jmax`` the tighter inverse of the jerk-limited
    speed envelope. NaN in, NaN out (an unreachable goal).
    """
    s = float(s_min)
    if math.isnan(s):
        return math.nan
    s = float(_travel(s))
    v, a, j = limits.vmax, limits.amax, limits.jmax
    if s == 0:
        return 0.0
    if a is None:
        return s / v
    if j is None:
        return s / v + v / a if s >= v * v / a else 2 * math.sqrt(s / a)
    return _jerk_bound_time(s, v, a, j)


def trapezoid_at(t: np.ndarray, s: float, limits: DriveLimits) -> tuple[np.ndarray, ...]:
    """Travel, speed, acceleration of the rest-to-rest trapezoid (triangle) at times ``t``."""
    v, a = limits.vmax, limits.amax
    ta = v / a if s >= v * v / a else math.sqrt(s / a)
    vl = a * ta
    T = float(rest_to_rest_time(s, limits))
    t = np.clip(t, 0.0, T)
    td = np.clip(T - t, 0.0, None)
    p = np.where(t <= ta, a * t * t / 2, np.where(td <= ta, s - a * td * td / 2, vl * (t - ta / 2)))
    sp = np.minimum(np.minimum(a * t, a * td), vl)
    acc = np.where(t < ta, a, np.where(td < ta, -a, 0.0))
    return p, sp, acc
