"""Temporary private TOPP-RA timing of a smooth path; replaced by the dynamics module's
``smooth_duration`` once it lands."""

from __future__ import annotations

import math

import numpy as np

from framework.drives import DriveLimits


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
