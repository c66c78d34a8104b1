"""Temporary private duration helpers (rest-to-rest trapezoid / triangle, certified bound,
TOPP-RA); replaced by ``framework.dynamics`` once it lands."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DriveLimits:
    vmax: float
    amax: float | None = None
    jmax: float | None = None


def rest_to_rest_time(s: float, limits: DriveLimits) -> float:
    v, a = limits.vmax, limits.amax
    if a is None:
        return s / v
    if s >= v * v / a:
        return s / v + v / a
    return 2.0 * math.sqrt(s / a)


def straight_runs(lengths: np.ndarray, tol: float = 1e-9) -> list[tuple[int, int]]:
    L = np.asarray(lengths, dtype=float)
    d = np.diff(L, axis=0)
    n = np.linalg.norm(d, axis=1)
    keep = n > 0
    runs: list[tuple[int, int]] = []
    i0 = 0
    for k in range(1, len(d)):
        if not keep[k] or not keep[k - 1]:
            continue
        c = float(d[k] @ d[k - 1]) / (n[k] * n[k - 1])
        if c < 1 - tol:
            runs.append((i0, k))
            i0 = k
    runs.append((i0, len(L) - 1))
    return runs


def polyline_duration(lengths: np.ndarray, limits: DriveLimits) -> float:
    L = np.asarray(lengths, dtype=float)
    return float(sum(rest_to_rest_time(float(np.abs(L[i1] - L[i0]).max()), limits)
                     for i0, i1 in straight_runs(L)))


def duration_bound(s_min: float, limits: DriveLimits) -> float:
    v, a = limits.vmax, limits.amax
    if a is None:
        return s_min / v
    if s_min >= v * v / a:
        return s_min / v + v / a
    return 2.0 * math.sqrt(s_min / a)


def smooth_duration(samples: np.ndarray, limits: DriveLimits) -> float:
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    P = np.asarray(samples, dtype=float)
    keep = np.ones(len(P), dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(P, axis=0), axis=1) > 1e-12
    P = P[keep]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    path = ta.SplineInterpolator(s, P, bc_type="not-a-knot")
    m = P.shape[1]
    vlim = np.column_stack([-np.full(m, limits.vmax), np.full(m, limits.vmax)])
    alim = np.column_stack([-np.full(m, limits.amax), np.full(m, limits.amax)])
    cons = [constraint.JointVelocityConstraint(vlim),
            constraint.JointAccelerationConstraint(alim, discretization_scheme=constraint.DiscretizationType.Interpolation)]
    inst = algo.TOPPRA(cons, path, gridpoints=s, parametrizer="ParametrizeConstAccel")
    jnt = inst.compute_trajectory(sd_start=0.0, sd_end=0.0)
    if jnt is None:
        return math.inf
    return float(jnt.duration)
