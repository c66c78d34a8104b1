"""joint_space scenes in certified mode: the forbidden shapes against whole voxels."""

from __future__ import annotations

import numpy as np

from framework.base.errors import TripodError

EPS = 1e-12


def _boxes(grid) -> tuple[np.ndarray, np.ndarray]:
    """Every cell's closed voxel, clipped to the grid box: ``(lo, hi)``, each ``(cells, m)``."""
    c = grid.all_lengths()
    return np.maximum(c - grid.h / 2, grid.lmin), np.minimum(c + grid.h / 2, grid.lmax)


def _segment_hits_boxes(p: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Slab test: does the segment p -> q meet each closed box?"""
    t0 = np.zeros(len(lo))
    t1 = np.ones(len(lo))
    for d in range(len(p)):
        delta = q[d] - p[d]
        if abs(delta) < 1e-300:
            outside = (p[d] < lo[:, d] - EPS) | (p[d] > hi[:, d] + EPS)
            t1 = np.where(outside, -1.0, t1)
            continue
        a = (lo[:, d] - EPS - p[d]) / delta
        b = (hi[:, d] + EPS - p[d]) / delta
        t0 = np.maximum(t0, np.minimum(a, b))
        t1 = np.minimum(t1, np.maximum(a, b))
    return t0 <= t1


def voxels_hit(shapes: list[dict], grid) -> np.ndarray:
    """Cells whose closed voxel meets a forbidden shape (boundary included), shaped like B."""
    lo, hi = _boxes(grid)
    hit = np.zeros(len(lo), dtype=bool)
    for i, shape in enumerate(shapes):
        (kind, v), = shape.items()
        v = np.asarray(v, dtype=float)
        if kind == "rect":
            slo, shi = v[0::2], v[1::2]
            hit |= np.all((hi >= slo - EPS) & (lo <= shi + EPS), axis=1)
        elif kind == "disc":
            nearest = np.clip(v[:-1], lo, hi)
            hit |= np.sum((nearest - v[:-1]) ** 2, axis=1) <= v[-1] ** 2 * (1 + 1e-12) + EPS
        elif kind == "polygon" and grid.m == 2:
            from matplotlib.path import Path as MplPath

            poly = np.asarray(v, dtype=float)
            for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
                hit |= _segment_hits_boxes(a, b, lo, hi)
            hit |= MplPath(poly).contains_points(0.5 * (lo + hi))
        else:
            raise TripodError(f"forbidden.shapes[{i}]: no certified voxel test for {shape!r}")
    return hit.reshape(grid.shape)
