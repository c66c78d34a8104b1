"""Operations on grid paths (cells in index units) shared by seeders and refiners.

- ``unit_line``: the cells of a straight segment joined by 3^m - 1 neighbour steps;
- ``connect``: a shortest unit-step path between two cells through a wavefront restricted
  to a box around them, grown until it succeeds (the seeders' repair operator);
- ``shortcut`` (greedy farthest-visible) and ``best_shortcut`` (exact DP on the objective):
  replace runs of points by segment-safe chords; neither ever lengthens a path, since the
  triangle inequality holds for S_inf and S_2;
- ``guided_descent``: a Chebyshev-optimal path that follows a guide polyline;
- ``snap_to_grid``: an off-grid path (index units) -> a segment-safe grid path from C0 to CK;
- ``dedupe``, ``erase_loops``, ``merge_collinear``: clean-ups that keep safety.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import numpy as np

from framework.base import native
from framework.base.native import I64, PTR, ptr
from framework.problem import Problem
from framework.space.safety import path_safety, segments_safe
from framework.space.wavefront import neighbour_steps

#: the C functions: result type, then argument types
_SIGNATURES = {
    "tp_paths_bfs_until": (None, PTR, I64, PTR, I64, I64, I64, PTR, PTR),
    "tp_paths_descend": (I64, PTR, PTR, I64, I64, PTR, PTR),
}


@cache
def _kernel(name: str) -> Callable:
    """The ctypes function ``name`` with its signature, made once per process."""
    return native.fn(name, *_SIGNATURES[name])


def unit_line(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cells ``a .. b`` joined by unit steps along the straight line (a Bresenham in m-D:
    ``k = max |b - a|`` steps, each coordinate rounded half up, so every step is one of the
    3^m - 1 neighbour steps)."""
    a = np.asarray(a, dtype=np.int64)
    b = np.asarray(b, dtype=np.int64)
    k = int(np.abs(b - a).max())
    if k == 0:
        return a[None].copy()
    t = np.arange(k + 1)[:, None] / k
    return np.floor(a + t * (b - a) + 0.5).astype(np.int64)


def dedupe(path: np.ndarray) -> np.ndarray:
    """Drop repeated consecutive points."""
    path = np.asarray(path, dtype=np.int64)
    if len(path) < 2:
        return path
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.any(path[1:] != path[:-1], axis=1)
    return path[keep]


def erase_loops(path: np.ndarray) -> np.ndarray:
    """Cut every cycle: when a point comes back, drop what lies between its two visits."""
    out: list[np.ndarray] = []
    where: dict[bytes, int] = {}
    for p in np.asarray(path, dtype=np.int64):
        k = p.tobytes()
        if k in where:
            cut = where[k]
            for q in out[cut + 1:]:
                where.pop(q.tobytes(), None)
            del out[cut + 1:]
            continue
        where[k] = len(out)
        out.append(p)
    return np.array(out, dtype=np.int64).reshape(-1, np.asarray(path).shape[1])


def merge_collinear(path: np.ndarray) -> np.ndarray:
    """Merge consecutive segments of the same direction: the joined segment passes through
    exactly the cells of the two (their common point lies on it), so safety is unchanged."""
    path = dedupe(path)
    if len(path) <= 2:
        return path
    d = np.diff(path, axis=0)
    g = np.gcd.reduce(np.abs(d), axis=1)[:, None]
    u = d // g
    keep = np.ones(len(path), dtype=bool)
    keep[1:-1] = np.any(u[1:] != u[:-1], axis=1)
    return path[keep]


def _bfs_until(free_pad: np.ndarray, offsets: np.ndarray, source: int, target: int) -> np.ndarray:
    """Breadth-first distance from ``source`` over a padded flat mask, stopped as soon as
    ``target`` is labelled: every layer below the target's is complete by then, which is
    all a descent from the target needs. -1 marks unlabelled cells (C: ``tp_paths_bfs_until``
    in framework/base/native/paths.c)."""
    free_pad = np.ascontiguousarray(free_pad, dtype=np.uint8)
    offsets = np.ascontiguousarray(offsets, dtype=np.int64)
    n = free_pad.shape[0]
    dist = np.empty(n, dtype=np.int32)
    queue = np.empty(n, dtype=np.int64)
    f = _kernel("tp_paths_bfs_until")
    f(ptr(free_pad), n, ptr(offsets), len(offsets), int(source), int(target), ptr(dist), ptr(queue))
    return dist


def _descend(dist: np.ndarray, offsets: np.ndarray, start: int, u: np.ndarray) -> np.ndarray:
    """Steepest descent of ``dist`` from ``start``; step k picks candidate ``floor(u[k] n)``
    among the n neighbours one layer closer (uniform, driven by the caller's generator;
    C: ``tp_paths_descend``)."""
    dist = np.ascontiguousarray(dist, dtype=np.int32)
    offsets = np.ascontiguousarray(offsets, dtype=np.int64)
    d = int(dist[start])
    u = np.ascontiguousarray(u, dtype=np.float64)
    if d < 0 or len(u) < d:
        raise ValueError(f"_descend: start at distance {d} with {len(u)} draws (need d >= 0 draws)")
    path = np.empty(d + 1, dtype=np.int64)
    f = _kernel("tp_paths_descend")
    if f(ptr(dist), ptr(offsets), len(offsets), int(start), ptr(u), ptr(path)) != 0:
        raise ValueError("_descend: a cell has no neighbour one layer closer (not a BFS field)")
    return path


def connect(
    problem: Problem,
    a: np.ndarray,
    b: np.ndarray,
    rng: np.random.Generator | None = None,
    margin: int = 3,
    extra: np.ndarray | None = None,
    max_margin: int | None = None,
) -> np.ndarray | None:
    """A random shortest unit-step path ``a -> b`` over allowed cells (both ends included).

    The wavefront is run from ``b`` inside the bounding box of ``a``, ``b`` (and the cells
    ``extra``) widened by ``margin`` and stopped when it reaches ``a``; the margin doubles
    until the box holds a path, up to the whole grid (or up to ``max_margin``, a cap that
    keeps a repair local and cheap). The descent from ``a`` picks uniformly at random among
    the neighbours one step closer (the first of them without ``rng``). ``None`` if ``a`` and ``b`` are in different components
    (or not joined within the cap).
    """
    a = np.asarray(a, dtype=np.int64)
    b = np.asarray(b, dtype=np.int64)
    if np.array_equal(a, b):
        return a[None].copy()
    m = a.size
    pts = np.vstack([a, b] if extra is None else [a[None], b[None], np.asarray(extra, dtype=np.int64).reshape(-1, m)])
    shape = np.array(problem.free.shape)
    lo0, hi0 = pts.min(axis=0), pts.max(axis=0)
    steps = neighbour_steps(m)
    r = max(int(margin), 1)
    while True:
        lo = np.maximum(lo0 - r, 0)
        hi = np.minimum(hi0 + r, shape - 1)
        whole = bool(np.all(lo == 0) and np.all(hi == shape - 1))
        sl = tuple(slice(int(x), int(y) + 1) for x, y in zip(lo, hi, strict=True))
        pad = np.pad(problem.free[sl], 1, constant_values=False)
        strides = np.array(pad.strides, dtype=np.int64) // pad.itemsize
        offsets = steps @ strides
        src = int((b - lo + 1) @ strides)
        tgt = int((a - lo + 1) @ strides)
        dist = _bfs_until(pad.ravel().view(np.uint8), offsets, src, tgt)
        if dist[tgt] >= 0:
            u = rng.random(int(dist[tgt])) if rng is not None else np.zeros(int(dist[tgt]))
            flat = _descend(dist, offsets, tgt, u)
            return np.stack(np.unravel_index(flat, pad.shape), axis=1).astype(np.int64) - 1 + lo
        if whole or (max_margin is not None and r >= max_margin):
            return None
        r = 2 * r if max_margin is None else min(2 * r, max_margin)


_WARM: list[bool] = []


def warm_up() -> None:
    """Load the compiled kernels of the path operations and of the safety tests once per
    process, so that no seeder's or refiner's reported time holds their loading. The
    kernels take flat arrays of fixed dtypes, so one small call covers every grid."""
    if _WARM:
        return
    from types import SimpleNamespace

    free = np.ones((3, 3), dtype=bool)
    path = connect(SimpleNamespace(free=free), np.array([0, 0]), np.array([2, 1]), np.random.default_rng(0))
    path_safety(free, path)
    _WARM.append(True)


def shortcut(free: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Greedy farthest-visible simplification: from each kept point jump to the farthest
    later point joined to it by a safe segment (exact check, one batched call per point)."""
    path = np.asarray(path, dtype=np.int64)
    if len(path) <= 2:
        return path
    out = [0]
    i = 0
    last = len(path) - 1
    while i < last:
        cand = np.arange(i + 1, last + 1)
        ok = segments_safe(free, np.repeat(path[i][None], len(cand), axis=0), path[cand])
        good = cand[ok]
        # the next point is a unit step (or a safe segment) of a safe path, so good is never empty
        i = int(good.max()) if len(good) else i + 1
        out.append(i)
    return path[out]


def best_shortcut(problem: Problem, idx: np.ndarray, window: int = 32) -> np.ndarray:
    """The best sub-sequence of a segment-safe grid trajectory (exact DP on the objective).

    A chord ``i -> j`` (``j - i <= window``) may replace the points between them when it is
    segment-safe; dynamic programming picks the chords of least total cost
    (``problem.objective``, additive). Every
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
    ok = segments_safe(problem.free, idx[ii], idx[jj])
    ok[jj - ii == 1] = True  # consecutive steps of a safe input
    ii, jj = ii[ok], jj[ok]
    obj = problem.objective
    # only compared: in index units when the objective allows (exact ties of integer steps)
    cost = obj.grid_segment_costs(idx[jj] - idx[ii], 1.0 if obj.homogeneous else problem.grid.h)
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


