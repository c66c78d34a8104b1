"""Durations and schedules under drive limits, exact path following (docs/dynamics.md).

A piecewise-linear joint path is split into maximal straight runs; the drives come to rest
at every corner, and each run is a rest-to-rest profile of its leading drive (the drive
with the largest travel; the others are scaled so all drives stay on the line): the paper's
constant speed without ``amax``, a trapezoid with ``amax``, a double-S profile with ``jmax``.
``duration_bound`` is a certified lower bound on the duration of any rest-to-rest trajectory
whose Chebyshev length is at least ``s_min``. Smooth paths (blended corners) are timed by
TOPP-RA in framework/smooth_dynamics.py.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from framework.drives import DriveLimits
from framework.errors import TripodError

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


def polyline_duration(lengths: np.ndarray, limits: DriveLimits) -> float:
    """Duration of a piecewise-linear path followed exactly, at rest at every corner.

    Without ``amax`` this is the paper's ``S_inf / vmax`` (eq. 1).
    """
    L = np.asarray(lengths, dtype=float)
    if limits.amax is None:
        d = np.abs(np.diff(L, axis=0))
        return float(d.max(axis=1).sum()) / limits.vmax if len(d) else 0.0
    return float(np.sum(rest_to_rest_time(run_travels(L), limits)))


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


# --- schedules -----------------------------------------------------------------------------


def sample_times(T: float, rate: float) -> np.ndarray:
    """``0, 1/rate, 2/rate, ...`` up to ``T``; the last sample is exactly ``T``."""
    rate = check_rate(rate)
    n = int(math.floor(T * rate + 1e-9))
    t = np.arange(n + 1) / rate
    if T - t[-1] > 1e-9 / rate:
        t = np.append(t, T)
    else:
        t[-1] = T
    return t


def check_rate(rate) -> float:
    if isinstance(rate, bool) or not isinstance(rate, int | float) or not math.isfinite(rate) or rate <= 0:
        raise TripodError(f"--rate must be a positive number of samples per second (got {rate!r})")
    return float(rate)


def _trapezoid_eval(t: np.ndarray, s: float, limits: DriveLimits) -> tuple[np.ndarray, ...]:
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


def _ruckig_eval(t: np.ndarray, p0: np.ndarray, p1: np.ndarray, limits: DriveLimits):
    """Positions, speeds, accelerations of ruckig's rest-to-rest profile (phase-synchronised,
    so every drive is the leading drive's profile scaled and the path stays on the line)."""
    from ruckig import InputParameter, Result, Ruckig, Synchronization, Trajectory

    m = len(p0)
    inp = InputParameter(m)
    inp.current_position, inp.target_position = list(p0), list(p1)
    inp.max_velocity = [limits.vmax] * m
    inp.max_acceleration = [limits.amax] * m
    inp.max_jerk = [limits.jmax] * m
    inp.synchronization = Synchronization.Phase
    traj = Trajectory(m)
    res = Ruckig(m).calculate(inp, traj)
    if res not in (Result.Working, Result.Finished):
        raise TripodError(f"ruckig could not plan a straight run ({res})")
    out = np.array([np.concatenate(traj.at_time(float(x))) for x in t]).reshape(len(t), 3 * m)
    return traj.duration, out[:, :m], out[:, m : 2 * m], out[:, 2 * m :]


def _schedule_frame(t, pos, vel, acc) -> pd.DataFrame:
    m = pos.shape[1]
    cols = {"t": t}
    for name, arr in (("l", pos), ("v", vel), ("a", acc)):
        cols.update({f"{name}{j + 1}": arr[:, j] for j in range(m)})
    return pd.DataFrame(cols)


def run_durations(lengths: np.ndarray, limits: DriveLimits, runs=None) -> np.ndarray:
    """Duration of each straight run (rest to rest; constant speed without ``amax``)."""
    return np.atleast_1d(rest_to_rest_time(run_travels(lengths, runs), limits))


def polyline_schedule(lengths: np.ndarray, limits: DriveLimits, rate: float = 1000.0) -> pd.DataFrame:
    """Positions, speeds, accelerations of every drive at ``rate`` Hz along the path, at rest at
    every corner: columns ``t, l1..lm, v1..vm, a1..am``; first and last rows are the path's
    exact end points, the last at ``t = T``. Trapezoids in closed form, double-S by ruckig."""
    L = np.asarray(lengths, dtype=float)
    rate = check_rate(rate)
    runs = straight_runs(L)
    m = L.shape[1]
    if not runs:
        z = np.zeros((1, m))
        return _schedule_frame(np.zeros(1), L[:1], z, z)
    if limits.jmax is None:
        durs = run_durations(L, limits, runs)
    else:  # ruckig's own durations, so each run's profile ends exactly where the next starts
        durs = np.array([_ruckig_eval(np.zeros(1), L[i0], L[i1], limits)[0] for i0, i1 in runs])
    t0 = np.concatenate([[0.0], np.cumsum(durs)])
    t = sample_times(float(t0[-1]), rate)
    k = np.clip(np.searchsorted(t0, t, side="right") - 1, 0, len(runs) - 1)
    pos, vel, acc = np.empty((len(t), m)), np.zeros((len(t), m)), np.zeros((len(t), m))
    for r, (i0, i1) in enumerate(runs):
        sel = np.flatnonzero(k == r)
        if len(sel) == 0:
            continue
        tr = t[sel] - t0[r]
        delta = L[i1] - L[i0]
        s = float(np.abs(delta).max())
        if limits.jmax is not None:
            _, pos[sel], vel[sel], acc[sel] = _ruckig_eval(tr, L[i0], L[i1], limits)
            continue
        if limits.amax is None:
            p, sp, ac = np.minimum(limits.vmax * tr, s), np.full(len(tr), limits.vmax), np.zeros(len(tr))
        else:
            p, sp, ac = _trapezoid_eval(tr, s, limits)
        u = delta / s
        pos[sel], vel[sel], acc[sel] = L[i0] + p[:, None] * u, sp[:, None] * u, ac[:, None] * u
    pos[0], pos[-1] = L[0], L[-1]
    if limits.amax is not None:
        vel[[0, -1]] = 0.0
    return _schedule_frame(t, pos, vel, acc)


def schedule_limits_ratio(df: pd.DataFrame, limits: DriveLimits) -> dict:
    """Largest ``|v_j| / vmax`` and ``|a_j| / amax`` of a schedule (1.0 = at the limit)."""
    v = df.filter(regex=r"^v\d+$").to_numpy()
    a = df.filter(regex=r"^a\d+$").to_numpy()
    out = {"v": float(np.abs(v).max() / limits.vmax) if v.size else 0.0}
    out["a"] = float(np.abs(a).max() / limits.amax) if limits.amax is not None and a.size else 0.0
    return out


# --- the objective -------------------------------------------------------------------------


class DriveObjective:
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

    def bound(self, problem) -> float:
        return duration_bound(problem.lower_bound, self.limits)

    def describe(self) -> dict:
        return {"objective": self.name, "objective_units": self.units, **self.limits.describe()}
