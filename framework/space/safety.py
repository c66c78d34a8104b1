"""Point and segment safety against B (docs/method.md#safety), in index units.

A cell's voxel is the open unit cube around its grid point. A point is safe when the cell
whose voxel holds it is allowed (on a face, every touching cell must be); a straight segment
is safe when every cell whose voxel it passes through is allowed. The traversal is exact:
the crossings of half-integers are collected and the cell of each interval between them is
tested; crossings closer than ``tol`` are merged so float rounding never turns a diagonal
corner into a detour through a neighbour cell.
"""

from __future__ import annotations

import numpy as np

from framework.space import grid_kernels as kernels

TOL = 1e-7


def _flat(free: np.ndarray):
    free = np.ascontiguousarray(free, dtype=bool)
    shape = np.array(free.shape, dtype=np.int64)
    strides = np.array(free.strides, dtype=np.int64) // free.itemsize
    return free.ravel().view(np.uint8), shape, strides


def points_safe(free: np.ndarray, pts: np.ndarray, tol: float = TOL) -> np.ndarray:
    """Per point ``(K, m)`` (index units, float or int): is it safe?"""
    f, shape, strides = _flat(free)
    pts = np.ascontiguousarray(np.asarray(pts, dtype=float).reshape(-1, free.ndim))
    return kernels.points_free(f, shape, strides, pts, float(tol))


def segments_safe(free: np.ndarray, a: np.ndarray, b: np.ndarray, tol: float = TOL) -> np.ndarray:
    """Per segment ``a[t] -> b[t]`` (index units): does it pass only through allowed cells?"""
    f, shape, strides = _flat(free)
    a = np.ascontiguousarray(np.asarray(a, dtype=float).reshape(-1, free.ndim))
    b = np.ascontiguousarray(np.asarray(b, dtype=float).reshape(-1, free.ndim))
    return kernels.segments_free(f, shape, strides, a, b, float(tol))


def path_safety(free: np.ndarray, idx: np.ndarray, tol: float = TOL) -> tuple[np.ndarray, np.ndarray]:
    """(point_ok (K+1,), segment_ok (K,)) for a trajectory given in index units."""
    idx = np.asarray(idx, dtype=float)
    return points_safe(free, idx, tol), segments_safe(free, idx[:-1], idx[1:], tol)
