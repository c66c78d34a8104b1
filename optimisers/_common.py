"""Helpers of the refiners: resampling and repairing snapped grid trajectories."""

from __future__ import annotations

import numpy as np

from framework.paths import connect, unit_line
from framework.problem import Problem
from framework.safety import path_safety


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


def repair(problem: Problem, idx: np.ndarray) -> tuple[np.ndarray | None, int, int]:
    """Make a grid trajectory segment-safe by rerouting only its unsafe pieces.

    Safe segments are kept as they are. Each unsafe segment is rasterised into unit steps
    (which are safe iff both ends are allowed); forbidden inner points are dropped first, and every run of forbidden cells in it is replaced
    by a local wavefront path between the allowed cells on either side. Returns
    ``(indices, segments rerouted, points dropped)``; indices are None when an endpoint is
    forbidden or no detour exists.
    """
    free = problem.free
    idx = np.asarray(idx, dtype=np.int64)
    pt_ok, _ = path_safety(free, idx)
    if not (pt_ok[0] and pt_ok[-1]):
        return None, 0, 0
    dropped = int((~pt_ok).sum())
    idx = idx[pt_ok]  # forbidden inner points go; the segments joining their neighbours are checked
    pt_ok, seg_ok = path_safety(free, idx)
    pieces: list[np.ndarray] = [idx[:1]]
    repaired = 0
    for n in range(len(idx) - 1):
        if seg_ok[n]:
            pieces.append(idx[n + 1 : n + 2])
            continue
        repaired += 1
        ras = unit_line(idx[n], idx[n + 1])
        ok = free[tuple(ras.T)]
        out = [ras[0]]
        i = 1
        while i < len(ras):
            if ok[i]:
                out.append(ras[i])
                i += 1
                continue
            j = i
            while j < len(ras) and not ok[j]:
                j += 1
            detour = connect(problem, out[-1], ras[j])
            if detour is None:
                return None, repaired, dropped
            out.extend(detour[1:])
            i = j + 1
        pieces.append(np.array(out[1:]).reshape(-1, idx.shape[1]))
    return np.concatenate(pieces), repaired, dropped


