"""Helpers of the refiners (grid-path operations live in ``framework.planning.paths``)."""

from __future__ import annotations

import numpy as np


def resample(points: np.ndarray, n: int) -> np.ndarray:
    """``n`` points equally spaced by Euclidean arc length along the polyline ``points (K, m)``.

    Both ends are kept; every new point lies on one of the original segments.
    """
    points = np.asarray(points, dtype=float)
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if n >= len(points) or s[-1] == 0:
        return points.copy()
    t = np.linspace(0.0, s[-1], n)
    out = np.column_stack([np.interp(t, s, points[:, j]) for j in range(points.shape[1])])
    out[0], out[-1] = points[0], points[-1]
    return out
