"""Axis-aligned boxes of allowed cells: covers of B and corridors along a path (docs/gcs.md).

A box is a pair of inclusive cell-index corners ``lo <= hi`` (index units). Its cells are all
allowed, so it covers the closed region ``[lo - 0.5, hi + 0.5]`` (voxels are open unit
cubes around grid points): a point strictly inside that region touches only the box's cells,
and a straight segment strictly inside it passes only through them. Two boxes *join* when
their closed regions meet in a set of positive measure in m dims (an overlap) or in m - 1
dims (a shared face); boxes that touch only along an edge or at a corner do not join.

- ``grow_box``: greedy growth of a box, one layer per face in turn, until no face can move
  without taking a blocked cell (a C kernel over the flat array, any m);
- ``box_cover``: a cover of B by such boxes, seeds taken in decreasing chessboard distance
  to the nearest forbidden cell (big boxes first); ``disjoint=True`` grows each box over
  cells not yet covered (a partition of B, joined through faces), otherwise over every
  allowed cell (maximal boxes of B, which may overlap);
- ``box_joins``: the joins between boxes and the closed join region of each;
- ``path_cells`` / ``face_connect`` / ``corridor``: the cells a segment-safe path passes
  through, made face-connected, and a chain of maximal boxes grown around them in which
  consecutive boxes overlap in volume.
"""

from __future__ import annotations

import ctypes
import itertools
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np
from scipy import ndimage

from framework.base import native
from framework.base.native import I64, PTR, ptr
from framework.space.safety import TOL, path_safety

# --- kernels ---------------------------------------------------------------------------------


# The C kernels live in framework/base/native/boxes.c; these wrappers take the flat arrays of
# ``_flat`` (uint8 cells, int64 shape and strides in cells) and int64 corners.

#: the C functions: result type, then argument types
_SIGNATURES = {
    "tp_boxes_layer_clear": (I64, PTR, PTR, I64, PTR, PTR, I64, I64),
    "tp_boxes_grow": (None, PTR, PTR, PTR, I64, PTR, PTR),
    "tp_boxes_mark": (None, PTR, PTR, I64, PTR, PTR, ctypes.c_uint8),
    "tp_boxes_cover": (I64, PTR, PTR, PTR, PTR, PTR, I64, PTR, I64, I64, PTR, PTR),
    "tp_boxes_joins": (I64, PTR, PTR, I64, I64, PTR, I64),
}


@cache
def _kernel(name: str) -> Callable:
    """The ctypes function ``name`` with its signature, made once per process."""
    return native.fn(name, *_SIGNATURES[name])


def _i64(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.int64)


def _u8(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.uint8)


def _dims(m: int) -> int:
    """``m``, checked against the kernels' limit of 64 dimensions."""
    if m > 64:
        raise ValueError(f"box kernels: {m} dimensions, at most 64 supported")
    return m


def _layer_clear(blocked: np.ndarray, strides: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                 d: int, k: int) -> bool:
    """Are all cells of the box ``lo..hi`` with coordinate ``d`` fixed at ``k`` unblocked?"""
    blocked, strides, lo, hi = _u8(blocked), _i64(strides), _i64(lo), _i64(hi)
    f = _kernel("tp_boxes_layer_clear")
    return bool(f(ptr(blocked), ptr(strides), _dims(len(lo)), ptr(lo), ptr(hi), int(d), int(k)))


def _grow(blocked: np.ndarray, shape: np.ndarray, strides: np.ndarray, lo: np.ndarray,
          hi: np.ndarray) -> None:
    """Grow ``lo..hi`` (in place) one layer per face in turn while the new layer is clear."""
    blocked, shape, strides = _u8(blocked), _i64(shape), _i64(strides)
    lo64, hi64 = _i64(lo), _i64(hi)
    f = _kernel("tp_boxes_grow")
    f(ptr(blocked), ptr(shape), ptr(strides), _dims(len(lo64)), ptr(lo64), ptr(hi64))
    if lo64 is not lo:
        lo[...] = lo64
    if hi64 is not hi:
        hi[...] = hi64


def _mark(arr: np.ndarray, strides: np.ndarray, lo: np.ndarray, hi: np.ndarray, value: int) -> None:
    """Set every cell of ``lo..hi`` of the flat uint8 array ``arr`` (in place) to ``value``."""
    if arr.dtype != np.uint8 or not arr.flags.c_contiguous:
        raise ValueError("_mark: arr must be a C-contiguous uint8 array (it is written in place)")
    strides, lo, hi = _i64(strides), _i64(lo), _i64(hi)
    f = _kernel("tp_boxes_mark")
    f(ptr(arr), ptr(strides), _dims(len(lo)), ptr(lo), ptr(hi), int(value))


def _cover(forbidden: np.ndarray, shape: np.ndarray, strides: np.ndarray, seeds: np.ndarray,
           disjoint: bool) -> tuple[np.ndarray, np.ndarray]:
    """Boxes ``(lo, hi)`` covering every seed; ``disjoint`` grows over uncovered cells only."""
    forbidden, shape, strides, seeds = _u8(forbidden), _i64(shape), _i64(strides), _i64(seeds)
    m = _dims(len(shape))
    covered = np.zeros(forbidden.shape[0], dtype=np.uint8)
    blocked = forbidden.copy()
    los = np.empty((len(seeds), m), dtype=np.int64)
    his = np.empty((len(seeds), m), dtype=np.int64)
    f = _kernel("tp_boxes_cover")
    n = f(ptr(forbidden), ptr(blocked), ptr(covered), ptr(shape), ptr(strides), m, ptr(seeds),
          len(seeds), int(bool(disjoint)), ptr(los), ptr(his))
    return los[:n], his[:n]


def _joins(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Pairs ``i < j`` whose closed regions meet in an overlap or a shared face, ``(k, 2)``."""
    lo, hi = _i64(lo), _i64(hi)
    n, m = lo.shape
    f = _kernel("tp_boxes_joins")
    cap = 8 * n + 16  # a cover's boxes have a few neighbours each; retried when short
    while True:
        out = np.empty((cap, 2), dtype=np.int64)
        count = f(ptr(lo), ptr(hi), n, m, ptr(out), cap)
        if count <= cap:
            return out[:count].copy()
        cap = count


# --- boxes -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Boxes:
    """Boxes of cells ``lo[i]..hi[i]`` (inclusive, ``(n, m)`` int64)."""

    lo: np.ndarray
    hi: np.ndarray

    def __len__(self) -> int:
        return len(self.lo)

    def region(self, i: int, margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """The closed region of box ``i`` in index units, shrunk by ``margin`` on every side."""
        return self.lo[i] - 0.5 + margin, self.hi[i] + 0.5 - margin

    def contains(self, i: int, cells: np.ndarray) -> np.ndarray:
        cells = np.atleast_2d(cells)
        return np.all((cells >= self.lo[i]) & (cells <= self.hi[i]), axis=1)

    def all_allowed(self, free: np.ndarray) -> bool:
        """Are all cells of every box allowed (a summed-volume table, no per-cell loop)?"""
        f = np.pad((~free).astype(np.int64), [(1, 0)] * free.ndim)
        for d in range(free.ndim):
            f = f.cumsum(axis=d)
        m = free.ndim
        total = np.zeros(len(self), dtype=np.int64)
        for corner in itertools.product((0, 1), repeat=m):
            c = np.where(np.array(corner, dtype=bool), self.hi + 1, self.lo)
            sign = (-1) ** (m - sum(corner))
            total += sign * f[tuple(c.T)]
        return bool((total == 0).all())


def _flat(arr: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    arr = np.ascontiguousarray(arr, dtype=np.uint8)
    shape = np.array(arr.shape, dtype=np.int64)
    strides = np.array(arr.strides, dtype=np.int64) // arr.itemsize
    return arr.ravel(), shape, strides


def grow_box(free: np.ndarray, lo: np.ndarray, hi: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A maximal box of allowed cells grown greedily from the box ``lo..hi`` (allowed itself)."""
    blocked, shape, strides = _flat(~np.asarray(free, dtype=bool))
    lo = np.array(lo, dtype=np.int64)
    hi = lo.copy() if hi is None else np.array(hi, dtype=np.int64)
    _grow(blocked, shape, strides, lo, hi)
    return lo, hi


def box_cover(free: np.ndarray, disjoint: bool = True) -> Boxes:
    """A cover of every allowed cell of B by greedy boxes, the biggest first."""
    free = np.asarray(free, dtype=bool)
    if not free.any():
        return Boxes(np.zeros((0, free.ndim), np.int64), np.zeros((0, free.ndim), np.int64))
    dist = ndimage.distance_transform_cdt(np.pad(free, 1), metric="chessboard")
    dist = dist[(slice(1, -1),) * free.ndim]
    cells = np.argwhere(free)
    seeds = cells[np.argsort(-dist[tuple(cells.T)], kind="stable")].astype(np.int64)
    forbidden, shape, strides = _flat(~free)
    lo, hi = _cover(forbidden, shape, strides, np.ascontiguousarray(seeds), disjoint)
    return Boxes(lo, hi)


def box_joins(boxes: Boxes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pairs ``(i, j)`` (i < j) of boxes that join, and their closed join regions ``(lo, hi)``
    in index units (``lo == hi`` in the normal direction of a shared face)."""
    if len(boxes) < 2:
        z = np.zeros((0, boxes.lo.shape[1]))
        return np.zeros((0, 2), np.int64), z, z
    pairs = _joins(boxes.lo, boxes.hi)
    i, j = pairs[:, 0], pairs[:, 1]
    jlo = np.maximum(boxes.lo[i], boxes.lo[j]) - 0.5
    jhi = np.minimum(boxes.hi[i], boxes.hi[j]) + 0.5
    return pairs, jlo, jhi


def shrink_join(jlo: np.ndarray, jhi: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """A join region shrunk by ``margin`` along every direction where it has extent: a point
    of it touches only cells of the two boxes (a face's plane stays where it is)."""
    flat = jhi - jlo <= 0
    return np.where(flat, jlo, jlo + margin), np.where(flat, jhi, jhi - margin)


# --- corridors along a path --------------------------------------------------------------------


def path_cells(idx: np.ndarray, tol: float = TOL) -> np.ndarray:
    """The cells whose open voxels a polyline (index units) passes through, in order (the
    traversal of ``framework.space.safety``: crossings closer than ``tol`` are one crossing)."""
    idx = np.asarray(idx, dtype=float)
    out = [np.floor(idx[0] + 0.5)]
    for a, b in zip(idx[:-1], idx[1:], strict=True):
        delta = b - a
        ts = [0.0, 1.0]
        for d in np.nonzero(np.abs(delta) > 1e-15)[0]:
            lo, hi = min(a[d], b[d]), max(a[d], b[d])
            ks = np.arange(np.ceil(lo - 0.5), np.floor(hi - 0.5) + 1) + 0.5
            t = (ks - a[d]) / delta[d]
            ts.extend(t[(t > 0) & (t < 1)].tolist())
        ts = np.unique(ts)
        length = max(float(np.abs(delta).max()), 1e-300)
        keep = np.concatenate([[True], np.diff(ts) > tol / length])
        ts = ts[keep]
        if len(ts) > 1 and ts[-1] != 1.0:
            ts[-1] = 1.0
        mids = 0.5 * (ts[:-1] + ts[1:])
        out.extend(np.floor(a + mids[:, None] * delta + 0.5))
        out.append(np.floor(b + 0.5))
    cells = np.array(out, dtype=np.int64)
    keep = np.ones(len(cells), dtype=bool)
    keep[1:] = np.any(cells[1:] != cells[:-1], axis=1)
    return cells[keep]


def face_route(free: np.ndarray, a: np.ndarray, b: np.ndarray) -> list[np.ndarray] | None:
    """Unit moves from the cell ``a`` to its neighbour ``b`` through allowed cells (``[b]`` for
    a face step; the first order of the differing coordinates that works), or None when every
    route passes a forbidden cell (``a`` and ``b`` share only an edge or a corner there)."""
    dims = np.nonzero(a != b)[0]
    if len(dims) <= 1:
        return [b]
    for order in itertools.permutations(dims.tolist()):
        cur, route = a.copy(), []
        for d in order[:-1]:
            cur = cur.copy()
            cur[d] = b[d]
            route.append(cur)
        if all(free[tuple(c)] for c in route):
            return route + [b]
    return None


def face_connect(free: np.ndarray, cells: np.ndarray) -> np.ndarray | None:
    """Cells made face-connected: between two cells that differ in k > 1 coordinates, the
    first order of unit moves whose intermediate cells are allowed (``face_route``). None when
    there is none (the path passes between cells that share only an edge or a corner)."""
    out = [cells[0]]
    for a, b in zip(cells[:-1], cells[1:], strict=True):
        route = None if np.any(np.abs(b - a) > 1) else face_route(free, a, b)
        if route is None:
            return None
        out.extend(route)
    return np.array(out, dtype=np.int64)


def corridor(free: np.ndarray, idx: np.ndarray) -> tuple[Boxes | None, str]:
    """A chain of maximal boxes of allowed cells around the cells a path passes through.

    The path's first cell seeds the first box; the first cell outside the current box seeds
    the next one together with the cell before it, so consecutive boxes overlap in volume.
    Returns ``(boxes, "")`` or ``(None, reason)`` when no corridor follows the path.
    """
    free = np.asarray(free, dtype=bool)
    idx = np.asarray(idx, dtype=float)
    if np.any(idx < -0.5) or np.any(idx > np.array(free.shape) - 0.5):
        return None, "the path leaves the joint grid"
    pt_ok, seg_ok = path_safety(free, idx)
    if not (pt_ok.all() and seg_ok.all()):
        return None, (f"the path is not segment-safe ({int((~pt_ok).sum())} unsafe points, "
                      f"{int((~seg_ok).sum())} unsafe segments): it passes through cells that are "
                      "not allowed")
    cells = face_connect(free, path_cells(idx))
    if cells is None:
        return None, ("the path passes between cells that share only an edge or a corner, and no "
                      "face-connected route through allowed cells joins them")
    los, his = [], []
    lo, hi = grow_box(free, cells[0])
    los.append(lo)
    his.append(hi)
    for prev, c in zip(cells[:-1], cells[1:], strict=True):
        if np.all((c >= lo) & (c <= hi)):
            continue
        lo, hi = grow_box(free, np.minimum(prev, c), np.maximum(prev, c))
        los.append(lo)
        his.append(hi)
    return Boxes(np.array(los), np.array(his)), ""


def touching_corridor(free: np.ndarray, idx: np.ndarray) -> tuple[Boxes | None, str]:
    """``corridor``, or, where it finds none because the path passes between cells that share
    only an edge or a corner (a slot one cell thick on a diagonal), a chain of maximal boxes in
    which consecutive boxes overlap in volume or *touch* at such a crossing: the step starts a
    new box grown from the next cell alone. The curve then crosses the touching planes at one
    point (docs/gcs.md, docs/duration_refiners.md "casadi_time")."""
    boxes, why = corridor(free, idx)
    if boxes is not None or "edge or a corner" not in why:
        return boxes, why
    free = np.asarray(free, dtype=bool)
    cells = path_cells(np.asarray(idx, dtype=float))
    if np.any(np.abs(np.diff(cells, axis=0)) > 1):
        return None, why
    lo, hi = grow_box(free, cells[0])
    los, his = [lo], [hi]
    for prev, nxt in zip(cells[:-1], cells[1:], strict=True):
        route = face_route(free, prev, nxt)
        for a, c in zip([prev] + (route or [nxt])[:-1], route or [nxt], strict=True):
            if np.all((c >= lo) & (c <= hi)):
                continue
            # an edge or corner crossing starts a box from the next cell alone
            lo, hi = grow_box(free, c) if route is None else grow_box(free, np.minimum(a, c), np.maximum(a, c))
            los.append(lo)
            his.append(hi)
    return Boxes(np.array(los), np.array(his)), ""
