"""Helpers shared by the refiners: resampling, snapping and repairing grid trajectories."""

from __future__ import annotations

import numpy as np

from framework.problem import Problem
from framework.safety import path_safety
from framework.wavefront import distance_field, neighbour_steps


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


def rasterise(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Grid points of the straight segment ``a -> b`` (integer indices) in unit steps.

    ``k = max_j |b_j - a_j|`` steps; point ``i`` is ``a + (b - a) i / k`` rounded, so each step
    changes every coordinate by at most one (a 3^m - 1 neighbour step) and the Chebyshev
    length is kept.
    """
    a, b = np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64)
    k = int(np.abs(b - a).max())
    if k == 0:
        return a[None].copy()
    i = np.arange(k + 1)[:, None]
    return np.floor(a + (b - a) * i / k + 0.5).astype(np.int64)


def _descend(dist: np.ndarray, start: np.ndarray) -> np.ndarray | None:
    """Steepest descent of a distance field from ``start`` to its source (first neighbour wins)."""
    steps = neighbour_steps(dist.ndim)
    shape = np.array(dist.shape)
    cur = np.asarray(start, dtype=np.int64)
    d = int(dist[tuple(cur)])
    if d < 0:
        return None
    path = [cur]
    for k in range(1, d + 1):
        nb = cur + steps
        nb = nb[np.all((nb >= 0) & (nb < shape), axis=1)]
        nb = nb[dist[tuple(nb.T)] == d - k]
        cur = nb[0]
        path.append(cur)
    return np.array(path)


def reroute(free: np.ndarray, a: np.ndarray, b: np.ndarray, pad: int = 4) -> np.ndarray | None:
    """A shortest (3^m - 1 neighbour) path of allowed cells from ``a`` to ``b``, searched in
    their bounding box grown by ``pad`` cells, then grown until the whole grid; None if none."""
    a, b = np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64)
    shape = np.array(free.shape)
    while True:
        lo = np.maximum(np.minimum(a, b) - pad, 0)
        hi = np.minimum(np.maximum(a, b) + pad, shape - 1)
        sl = tuple(slice(int(x), int(y) + 1) for x, y in zip(lo, hi, strict=True))
        dist = distance_field(free[sl], tuple(b - lo))
        if dist[tuple(a - lo)] >= 0:
            return _descend(dist, a - lo) + lo
        if np.all(lo == 0) and np.all(hi == shape - 1):
            return None
        pad *= 2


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
        ras = rasterise(idx[n], idx[n + 1])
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
            detour = reroute(free, out[-1], ras[j])
            if detour is None:
                return None, repaired, dropped
            out.extend(detour[1:])
            i = j + 1
        pieces.append(np.array(out[1:]).reshape(-1, idx.shape[1]))
    return np.concatenate(pieces), repaired, dropped


def shortcut(problem: Problem, idx: np.ndarray, window: int = 32) -> np.ndarray:
    """The best sub-sequence of a segment-safe grid trajectory (objective eq. 3, exact DP).

    A chord ``i -> j`` (``j - i <= window``) may replace the points between them when it is
    segment-safe; dynamic programming picks the chords of least ``S_inf + alpha S_2``. Every
    consecutive step is a candidate, so the result is never worse than the input; rounding
    jitter of a snapped continuous solution (steps of 0 and 2 cells that no longer line up)
    is what this removes. All chords are checked in one batched traversal.
    """
    idx = np.asarray(idx, dtype=np.int64)
    n = len(idx)
    if n < 3:
        return idx.copy()
    ii, jj = [], []
    for d in range(1, min(window, n - 1) + 1):
        i = np.arange(n - d)
        ii.append(i)
        jj.append(i + d)
    ii, jj = np.concatenate(ii), np.concatenate(jj)
    from framework.safety import segments_safe

    ok = segments_safe(problem.free, idx[ii], idx[jj])
    ok[jj - ii == 1] = True  # consecutive steps of a safe input
    ii, jj = ii[ok], jj[ok]
    dv = idx[jj] - idx[ii]
    cost = np.abs(dv).max(axis=1) + problem.alpha * np.sqrt((dv * dv).sum(axis=1).astype(float))
    order = np.lexsort((ii, jj))  # by target, then source
    ii, jj, cost = ii[order], jj[order], cost[order]
    best = np.full(n, np.inf)
    prev = np.full(n, -1)
    best[0] = 0.0
    starts = np.searchsorted(jj, np.arange(n))
    ends = np.searchsorted(jj, np.arange(n), side="right")
    for j in range(1, n):
        a, b = starts[j], ends[j]
        if a == b:
            continue
        tot = best[ii[a:b]] + cost[a:b]
        k = int(np.argmin(tot))
        best[j], prev[j] = tot[k], ii[a + k]
    path = [n - 1]
    while path[-1] != 0:
        path.append(int(prev[path[-1]]))
    return idx[path[::-1]]


def guided_descent(problem: Problem, guide: np.ndarray) -> np.ndarray | None:
    """A Chebyshev-optimal grid path that follows a guide polyline (index units).

    Descends the wavefront distance field from C0 (every step lowers it by one, so the path
    has the bound's length ``d`` exactly), choosing at each step the neighbour nearest to the
    guide. Snapping a continuous solution this way keeps its shape without the cell that
    rounding each point separately costs; ``shortcut`` then straightens the staircase.
    """
    dist = problem.dist
    cur = np.asarray(problem.start, dtype=np.int64)
    d = int(dist[tuple(cur)])
    if d < 0:
        return None
    guide = np.asarray(guide, dtype=float)
    a, ab = guide[:-1], np.diff(guide, axis=0)
    ab2 = np.maximum((ab * ab).sum(axis=1), 1e-300)
    steps = neighbour_steps(problem.m)
    shape = np.array(dist.shape)
    path = np.empty((d + 1, problem.m), dtype=np.int64)
    path[0] = cur
    for k in range(1, d + 1):
        nb = cur + steps
        nb = nb[np.all((nb >= 0) & (nb < shape), axis=1)]
        nb = nb[dist[tuple(nb.T)] == d - k]
        # squared distance of each candidate to every guide segment
        rel = nb[:, None, :] - a[None]
        t = np.clip((rel * ab[None]).sum(axis=2) / ab2, 0.0, 1.0)
        gap = rel - t[..., None] * ab[None]
        cur = nb[int(np.argmin((gap * gap).sum(axis=2).min(axis=1)))]
        path[k] = cur
    return path
