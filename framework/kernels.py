"""The grid-mode kernels: B construction (Fig. 7), clearance (eqs. 9-11), wavefront and
segment traversal, in C (``framework/native/grid.c``) behind typed wrappers.

All grids are passed flattened in C order with their shape; functions work for any m. Every
wrapper converts its inputs to the dtype and C-contiguous layout the C function reads (a
copy only when needed) and rejects a wrong shape with a ``ValueError``: no input reaches the
C code in a layout it would misread. Arrays the kernels write in place (``bfs_padded``'s
field) are not converted but must already be right.
"""

from __future__ import annotations

import ctypes
from functools import cache

import numpy as np
from numpy.typing import ArrayLike

from framework import native
from framework.native import F64, I32, I64, PTR, VOID

# unit vectors u_i at 210°, 330°, 90° (same values as planar_3rpr.U)
_A = np.deg2rad(np.array([210.0, 330.0, 90.0]))
UX = np.cos(_A)
UY = np.sin(_A)

#: relative tolerance of the certified decisions in ``build_3rpr``: about 900 units in the
#: last place, far above the few ulps by which two IEEE evaluations of the same formulas
#: (C here, numpy's matmul / arccos in the reference) can differ (also in grid.c)
TOL = 1e-13

_SIGS: dict[str, tuple] = {
    "tp_build_3rpr": (I32, I64, *[F64] * 8, PTR, I64, I64, *[F64] * 5, PTR, I64, I64, I64,
                      PTR, PTR, PTR, PTR, I32),
    "tp_cells_with": (I64, PTR, I64, ctypes.c_uint8, I64, PTR),
    "tp_blocked_points": (VOID, PTR, I64, PTR, I64, I64, *[F64] * 5, PTR, I64, I64, I64, PTR),
    "tp_blocked_points_exact": (VOID, PTR, I64, PTR, I64, I64, *[F64] * 5, PTR),
    "tp_pad_state": (I32, PTR, I64, I64, PTR, I64, PTR, I32),
    "tp_bfs_padded": (I64, PTR, PTR, I64, I64, I64),
    "tp_unpad_state": (VOID, PTR, PTR, I64, I64, PTR, I32),
    "tp_points_free": (I32, PTR, PTR, PTR, I64, PTR, I64, F64, PTR),
    "tp_segments_free": (I32, PTR, PTR, PTR, I64, PTR, PTR, I64, F64, PTR),
}


@cache
def _fn(name: str) -> ctypes._CFuncPtr:
    restype, *argtypes = _SIGS[name]
    return native.fn(name, restype, *argtypes)


def load() -> None:
    """Load the library and bind every grid-mode function (the whole warm-up: no compiling)."""
    for name in _SIGS:
        _fn(name)


def _arr(a: ArrayLike, dtype: type, name: str, ndim: int | None = None) -> np.ndarray:
    """``a`` as a C-contiguous array of ``dtype`` (copied only when needed)."""
    out = np.ascontiguousarray(a, dtype=dtype)
    if ndim is not None and out.ndim != ndim:
        raise ValueError(f"{name}: expected a {ndim}-d array, got shape {out.shape}")
    return out


def _check(rc: int, what: str) -> None:
    if rc == -1:
        raise MemoryError(f"{what}: out of memory in the native kernel")
    if rc < 0:
        raise ValueError(f"{what}: inconsistent arguments (native kernel returned {rc})")


def _workpiece(A: ArrayLike, D: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    A = _arr(A, np.bool_, "A", 2)
    D = _arr(D, np.float64, "D", 2)
    if A.shape[0] < 2 or A.shape[1] < 2:
        raise ValueError(f"A: needs at least 2 x 2 pixels, got {A.shape}")
    return A, D


def build_3rpr(
    L: int, lmin: float, lmax: float, theta: float, r: float, jmin: float, aspect: float,
    philo: float, phihi: float, A: ArrayLike, x0: float, x1: float, y0: float, y1: float,
    R: float, D: ArrayLike, pad: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Fused per-cell Fig. 7 for the symmetric 3-RPR (closed-form FK, aspect, margin, phi
    range, rod limits, clearance), every decision certified against rounding.

    Each test (discriminant >= 0, |cos phi| <= 1, phi range, sign of J, J >= jmin, the rod
    round trip, distance < R) is made only when the computed value is farther from its
    threshold than a bound on the difference between this evaluation and the reference's
    (``faithful_free``, numpy). Cells where some test is within its bound get state 2 and
    are decided by the reference itself, so the result equals it cell for cell.

    Returns ``(state, counts)``: ``state`` uint8 (L+1)^3 with 0 forbidden, 1 allowed, 2 left
    to the reference; ``counts`` int64 [cells with 0, 1, 2+ aspect poses, cells left].
    """
    L = int(L)
    if L < 1:
        raise ValueError(f"L: must be >= 1 (got {L})")
    A, D = _workpiece(A, D)
    n = L + 1
    state = np.empty((n, n, n), dtype=np.uint8)
    counts = np.zeros(4, dtype=np.int64)
    rc = _fn("tp_build_3rpr")(
        L, *(float(v) for v in (lmin, lmax, theta, r, jmin, aspect, philo, phihi)),
        native.ptr(A), *A.shape, *(float(v) for v in (x0, x1, y0, y1, R)), native.ptr(D), *D.shape,
        int(pad), native.ptr(UX), native.ptr(UY), native.ptr(state), native.ptr(counts),
        native.threads(state.size),
    )
    _check(rc, "build_3rpr")
    return state, counts


def cells_with(state: ArrayLike, value: int, count: int) -> np.ndarray:
    """Flat indices of the first ``count`` cells equal to ``value``."""
    flat = _arr(state, np.uint8, "state").reshape(-1)
    out = np.empty(max(int(count), 0), dtype=np.int64)
    t = _fn("tp_cells_with")(native.ptr(flat), flat.size, int(value), out.size, native.ptr(out))
    return out[: min(int(t), out.size)]


def _points2(xy: ArrayLike) -> np.ndarray:
    xy = _arr(xy, np.float64, "xy", 2)
    if xy.shape[1] != 2:
        raise ValueError(f"xy: expected (K, 2) points, got shape {xy.shape}")
    return xy


def blocked_points(
    xy: ArrayLike, A: ArrayLike, x0: float, x1: float, y0: float, y1: float, R: float,
    D: ArrayLike, pad: int,
) -> np.ndarray:
    """Clearance test for many points (K, 2): True where a forbidden pixel is closer than R,
    decided by the padded distance transform D where conclusive (bulk use)."""
    xy = _points2(xy)
    A, D = _workpiece(A, D)
    out = np.zeros(len(xy), dtype=np.bool_)
    _fn("tp_blocked_points")(native.ptr(xy), len(xy), native.ptr(A), *A.shape,
                             float(x0), float(x1), float(y0), float(y1), float(R),
                             native.ptr(D), *D.shape, int(pad), native.ptr(out))
    return out


def blocked_points_exact(
    xy: ArrayLike, A: ArrayLike, x0: float, x1: float, y0: float, y1: float, R: float
) -> np.ndarray:
    """Eqs. 9-11 for a few points (K, 2) by scanning the eq. 9 window of each: no distance
    transform is needed."""
    xy = _points2(xy)
    A = _arr(A, np.bool_, "A", 2)
    if A.shape[0] < 2 or A.shape[1] < 2:
        raise ValueError(f"A: needs at least 2 x 2 pixels, got {A.shape}")
    out = np.zeros(len(xy), dtype=np.bool_)
    _fn("tp_blocked_points_exact")(native.ptr(xy), len(xy), native.ptr(A), *A.shape,
                                   float(x0), float(x1), float(y0), float(y1), float(R),
                                   native.ptr(out))
    return out


# --- wavefront -------------------------------------------------------------------------


def pad_state(free2: ArrayLike, row_base: ArrayLike, size: int) -> np.ndarray:
    """The padded int32 field for ``bfs_padded``: -1 free, -2 forbidden (and the border).

    ``free2`` is the grid as (rows, last axis); row ``t`` starts at ``row_base[t]`` in the
    padded flat array, so no padded copy of the mask is ever made. Every padded row is
    written once: interior rows from the mask, the others as border.
    """
    free2 = _arr(free2, np.bool_, "free2", 2)
    row_base = _arr(row_base, np.int64, "row_base", 1)
    size, (rows, nlast) = int(size), free2.shape
    w = nlast + 2
    if len(row_base) != rows or size % w:
        raise ValueError(f"pad_state: {len(row_base)} row bases for {rows} rows, size {size} "
                         f"not a multiple of the padded row {w}")
    if rows and (row_base.min() < 1 or row_base.max() + nlast + 1 > size or np.any((row_base - 1) % w)):
        raise ValueError("pad_state: a row base lies outside the padded field or off a row start")
    dist = np.empty(size, dtype=np.int32)
    rc = _fn("tp_pad_state")(native.ptr(free2), rows, nlast, native.ptr(row_base), size,
                             native.ptr(dist), native.threads(size))
    _check(rc, "pad_state")
    return dist


def bfs_padded(dist: np.ndarray, offsets: ArrayLike, source: int, nfree: int) -> int:
    """Queue BFS in place: ``dist`` holds -1 (free, unvisited), -2 (forbidden), and gets the
    step count from ``source`` in every reachable cell; returns the number of cells reached.
    The field's border must be forbidden (``pad_state`` makes it so)."""
    if not (isinstance(dist, np.ndarray) and dist.dtype == np.int32 and dist.ndim == 1
            and dist.flags.c_contiguous and dist.flags.writeable):
        raise ValueError("bfs_padded: dist must be a writeable C-contiguous 1-d int32 array")
    offsets = _arr(offsets, np.int64, "offsets", 1)
    source = int(source)
    if not 0 <= source < dist.size:
        raise ValueError(f"bfs_padded: source {source} outside the field of {dist.size} cells")
    t = _fn("tp_bfs_padded")(native.ptr(dist), native.ptr(offsets), offsets.size, source, int(nfree))
    _check(t, "bfs_padded")
    return t


def unpad_state(dist: ArrayLike, row_base: ArrayLike, rows: int, nlast: int) -> np.ndarray:
    """The inner cells of the padded field as (rows, nlast) int32, -1 where unreachable."""
    dist = _arr(dist, np.int32, "dist", 1)
    row_base = _arr(row_base, np.int64, "row_base", 1)
    rows, nlast = int(rows), int(nlast)
    if len(row_base) != rows or (rows and (row_base.min() < 0 or row_base.max() + nlast > dist.size)):
        raise ValueError("unpad_state: row bases do not fit the padded field")
    out = np.empty((rows, nlast), dtype=np.int32)
    _fn("tp_unpad_state")(native.ptr(dist), native.ptr(row_base), rows, nlast, native.ptr(out),
                          native.threads(dist.size))
    return out


# --- segment traversal -----------------------------------------------------------------


def _grid_args(
    free: ArrayLike, shape: ArrayLike, strides: ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    free = _arr(free, np.uint8, "free").reshape(-1)
    shape = _arr(shape, np.int64, "shape", 1)
    strides = _arr(strides, np.int64, "strides", 1)
    if len(shape) != len(strides) or np.any(shape < 1) or np.any(strides < 0):
        raise ValueError(f"grid: shape {shape.tolist()} and strides {strides.tolist()} do not match")
    if int(np.dot(shape - 1, strides)) >= free.size:
        raise ValueError(f"grid: shape {shape.tolist()} with strides {strides.tolist()} exceeds "
                         f"the {free.size} cells given")
    return free, shape, strides


def _pts(p: ArrayLike, m: int, name: str) -> np.ndarray:
    p = _arr(p, np.float64, name, 2)
    if p.shape[1] != m:
        raise ValueError(f"{name}: expected (K, {m}) points, got shape {p.shape}")
    return p


def points_free(
    free: ArrayLike, shape: ArrayLike, strides: ArrayLike, pts: ArrayLike, tol: float
) -> np.ndarray:
    """Per point (K, m), index units: every cell whose closed voxel holds it is allowed."""
    free, shape, strides = _grid_args(free, shape, strides)
    pts = _pts(pts, len(shape), "pts")
    out = np.empty(len(pts), dtype=np.bool_)
    rc = _fn("tp_points_free")(native.ptr(free), native.ptr(shape), native.ptr(strides), len(shape),
                               native.ptr(pts), len(pts), float(tol), native.ptr(out))
    _check(rc, "points_free")
    return out


def segments_free(
    free: ArrayLike, shape: ArrayLike, strides: ArrayLike, A: ArrayLike, B: ArrayLike, tol: float
) -> np.ndarray:
    """Segment check for many segments A[t] -> B[t] (index units), docs/method.md#safety:
    every cell whose open voxel the segment passes through is allowed; crossings of
    half-integers closer than ``tol`` are merged."""
    free, shape, strides = _grid_args(free, shape, strides)
    A, B = _pts(A, len(shape), "A"), _pts(B, len(shape), "B")
    if A.shape != B.shape:
        raise ValueError(f"segments: {len(A)} starts but {len(B)} ends")
    out = np.empty(len(A), dtype=np.bool_)
    rc = _fn("tp_segments_free")(native.ptr(free), native.ptr(shape), native.ptr(strides), len(shape),
                                 native.ptr(A), native.ptr(B), len(A), float(tol), native.ptr(out))
    _check(rc, "segments_free")
    return out
