"""Kernels of the certified B: interval box tests and the grid driver, in C
(``framework/native/certified.c``), with typed wrappers of the same names here.

The argument is in ``docs/certified.md``. Every interval operation rounds outwards (each
endpoint moves by one unit in the last place of its value, more than the half unit a
correctly rounded IEEE operation can err), so the enclosures hold in floating point too.

A box test returns ``(ok, in_mask, aj_lo, clear_lo)``: ``ok`` when every length vector in the
box has at least one pose of the aspect with phi in range and every such pose is safe;
``in_mask`` the FK labels (bits) that are such poses throughout the box; ``aj_lo`` and
``clear_lo`` the proven lower bounds of aspect*J and of the clearance over those poses.

The driver: tiles of ``tile`` cells per axis are tested as one box (the union of their
voxels); a tile that passes certifies every grid-allowed cell in it, one that fails is split
in 2^m, and so is one with a grid-forbidden cell, untested (its box holds a grid point where
grid mode found a violation). A single cell's voxel that fails is bisected up to ``depth``
times along every axis, and the cell is kept only if every piece passes. Only cells allowed
in grid mode are tested: a certified cell's own grid point is one of the vectors of its voxel.

Arguments shared by the wrappers: the mechanism as ``kind, fp, cmin, cmax, on``
(``framework.certified.build.mechanism_args``) and the workpiece as ``A, ex, D, pad, R``
(``framework.certified.build.workpiece_args``).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from framework import native
from framework.native import F64, I32, I64, PTR

SQRT3 = math.sqrt(3.0)
_A = np.deg2rad(np.array([210.0, 330.0, 90.0]))
UX = np.cos(_A)
UY = np.sin(_A)

#: outward rounding: one ulp relative plus a floor below the normal range
_U = 2.0**-52
_TINY = 1e-300
#: a label's phi must clear its range edge by this much in cos phi to be decided
EDGE = 1e-12

KIND_3RPR = 0
KIND_TWO_ROD = 1

#: consecutive tiles per parallel work item of ``certify_grid`` (BLOCK in certified.c)
BLOCK = 16

_MECH = (I64, PTR, PTR, PTR, PTR)
_WP = (PTR, I64, I64, PTR, PTR, I64, I64, I64, F64)


@cache
def _c(name: str):
    sigs = {
        "constants": (None, PTR),
        "box_clearance": (F64, F64, F64, F64, F64, PTR, I64, I64, PTR, PTR, I64, I64, I64, F64, I32),
        "test_box": (I32, PTR, PTR, *_MECH, *_WP, I32, PTR, PTR),
        "voxel_ok": (I32, I64, PTR, PTR, I64, *_MECH, *_WP, PTR, PTR, PTR),
        "certify_grid": (I64, PTR, PTR, I64, I64, F64, F64, *_MECH, *_WP, I64, I64, I32),
        "path_pieces": (I32, PTR, I64, I64, F64, F64, F64, I64, *_MECH, *_WP, PTR, PTR),
    }
    return native.fn(f"tp_cert_{name}", *sigs[name])


def _f64(a, n: int | None = None) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    if n is not None and a.size < n:
        raise ValueError(f"certified kernels: need {n} values, got {a.size}")
    return a


def _mech_args(kind, fp, cmin, cmax, on) -> tuple[list, tuple]:
    """The mechanism's ctypes arguments and the arrays they point into (kept alive)."""
    if int(kind) not in (KIND_3RPR, KIND_TWO_ROD):
        raise ValueError(f"certified kernels: unknown mechanism kind {kind}")
    keep = (_f64(fp, 4), _f64(cmin, 2), _f64(cmax, 2), np.ascontiguousarray(on, dtype=np.int64))
    if keep[3].size < 2:
        raise ValueError("certified kernels: on needs 2 values")
    return [int(kind), *(native.ptr(a) for a in keep)], keep


def _wp_args(A, ex, D, pad, R) -> tuple[list, tuple]:
    """The workpiece's ctypes arguments (``box_clearance``) and the arrays they point into."""
    A = np.ascontiguousarray(A, dtype=np.int64)
    D = np.ascontiguousarray(D, dtype=np.float64)
    if A.ndim != 3 or A.shape[0] != 2 or D.ndim != 2:
        raise ValueError("certified kernels: A must be forbidden_tables (2, M+1, N+1) and D 2-D")
    ex = _f64(ex, 8)
    return ([native.ptr(A), A.shape[1], A.shape[2], native.ptr(ex), native.ptr(D), D.shape[0], D.shape[1],
             int(pad), float(R)], (A, ex, D))


def _box(lo, hi, m: int) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = _f64(lo), _f64(hi)
    if lo.size != m or hi.size != m:
        raise ValueError(f"certified kernels: a box of this mechanism has {m} lengths")
    return lo, hi


def extent_args(extent, A_shape, D_rows: int, pad: int) -> np.ndarray:
    """``[x0, x1, y0, y1, dxp, dyp, dxf, dyf]`` for ``box_clearance``: the extent, the pixel
    spacing and that of the lattice ``F`` times finer (``F`` from the rows of ``D``)."""
    ex0, ex1, ey0, ey1 = (float(v) for v in extent)
    M, N = A_shape[0] - 1, A_shape[1] - 1
    dxp, dyp = (ex1 - ex0) / M, (ey1 - ey0) / N
    F = (D_rows - 1 - 2 * pad) // M
    return np.array([ex0, ex1, ey0, ey1, dxp, dyp, dxp / F, dyp / F])


def forbidden_tables(A: np.ndarray) -> np.ndarray:
    """The index tables of ``box_clearance`` for a boolean pixel array ``A`` (M+1, N+1):
    ``[0, m, n]`` the last forbidden column of row m at or before n (-1 if none), ``[1, m, n]``
    the first at or after n (N + 1 if none)."""
    A = np.asarray(A, dtype=bool)
    rows, cols = A.shape
    idx = np.broadcast_to(np.arange(cols), A.shape)
    prv = np.maximum.accumulate(np.where(A, idx, -1), axis=1)
    nxt = np.minimum.accumulate(np.where(A, idx, cols)[:, ::-1], axis=1)[:, ::-1]
    return np.ascontiguousarray(np.stack([prv, nxt]).astype(np.int64))


def native_constants() -> tuple[np.ndarray, np.ndarray]:
    """``(UX, UY)`` as compiled into the C kernels (they must equal ``UX`` and ``UY`` here)."""
    out = np.zeros(6)
    _c("constants")(native.ptr(out))
    return out[:3], out[3:]


def box_clearance(x0, x1, y0, y1, A, ex, D, pad, cap, scan) -> float:
    """A lower bound on the distance from the box [x0, x1] x [y0, y1] to the forbidden pixels.

    Exact (up to rounding, taken off) when it is below ``cap`` and ``scan`` is set; always
    ``<=`` the true distance. First ``D``, the exact distance to the forbidden pixels on a
    lattice ``F`` times finer than A's, padded by ``pad`` lattice points
    (``framework.certified.build.fine_distance``), at the lattice point nearest the box
    centre, less its distance to the centre and the box's half diagonal; then, if that does
    not clear ``cap``, the exact box-to-pixel distance over the window within ``cap``: along
    each pixel row the walks from the box centre's column to the forbidden pixels on either
    side, which stop where the distance rises. ``A`` holds the forbidden pixels as two index
    tables (``forbidden_tables``), ``ex`` the extent and the spacings (``extent_args``).
    """
    args, _keep = _wp_args(A, ex, D, pad, cap)
    return float(_c("box_clearance")(float(x0), float(x1), float(y0), float(y1), *args[:-1], float(cap),
                                     int(bool(scan))))


def test_box(kind, lo, hi, fp, cmin, cmax, on, A, ex, D, pad, R, scan) -> tuple[bool, int, float, float]:
    """The mechanism's box test (``box_3rpr`` or ``box_two_rod``); ``fp`` holds its parameters
    ``[theta or d, r, jmin, aspect]``. Returns ``(ok, in_mask, aj_lo, clear_lo)``."""
    margs, _km = _mech_args(kind, fp, cmin, cmax, on)
    wargs, _kw = _wp_args(A, ex, D, pad, R)
    lo, hi = _box(lo, hi, 3 if int(kind) == KIND_3RPR else 2)
    mask, bounds = np.zeros(1, dtype=np.int64), np.zeros(2)
    ok = _c("test_box")(native.ptr(lo), native.ptr(hi), *margs, *wargs, int(bool(scan)), native.ptr(mask),
                        native.ptr(bounds))
    return bool(ok), int(mask[0]), float(bounds[0]), float(bounds[1])


def box_3rpr(lo, hi, theta, r, jmin, aspect, cmin, cmax, on, A, ex, D, pad, R, scan):
    """The certified test of one box of lengths for the symmetric planar 3-RPR.

    Closed-form FK (``docs/certified.md``): with l_i in the box, P = l1 + l2 + l3 and the
    triangle factors f_i = P - 2 l_i (each linear in l, so its interval is exact), the
    discriminant is disc = P f_1 f_2 f_3 / 12, |m|^2 = S/6 +- sqrt(disc),
    cos phi = (theta^2 + r^2 - |m|^2) / (2 theta r), and eq. 7 reduces to
    J = (+-root)(+-phi) 2 K sqrt(disc) sin|phi| with K = 12 sqrt(3) theta r. Labels: bit
    2k + j for root sign k (0: +) and phi sign j (0: +), as in ``Planar3RPR.fk_all``.
    cos phi, aspect*J and the pose are enclosed twice, by plain interval arithmetic and by
    the mean-value form around the box centre, and the two enclosures are intersected.
    """
    fp = [theta, r, jmin, float(aspect)]
    return test_box(KIND_3RPR, lo, hi, fp, cmin, cmax, on, A, ex, D, pad, R, scan)


def box_two_rod(lo, hi, d, jmin, aspect, A, ex, D, pad, R, scan):
    """The certified test of one box of lengths for the two-rod point.

    The point is the apex of the triangle with base d and sides l1, l2: x = (l1^2 - l2^2)/(2d)
    and, by Heron, |y| = sqrt(P (P - 2 l1)(P - 2 l2)(P - 2d)) / (2d), P = l1 + l2 + d, with
    every factor linear in l. J = d y, so only the label y = aspect |y| is of the aspect.
    """
    z = np.zeros(2)
    return test_box(KIND_TWO_ROD, lo, hi, [d, 0.0, jmin, float(aspect)], z, z, np.zeros(2, dtype=np.int64),
                    A, ex, D, pad, R, scan)


def voxel_ok(kind, lo, hi, depth, fp, cmin, cmax, on, A, ex, D, pad, R, st_lo=None, st_hi=None, st_lv=None,
             blo=None, bhi=None) -> bool:
    """Every piece of the box, bisected up to ``depth`` times, passes (same labels in all).

    The work arrays are allocated here; the trailing ones of the former signature are
    accepted and ignored."""
    m = 3 if int(kind) == KIND_3RPR else 2
    lo, hi = _box(lo, hi, m)
    depth = max(0, int(depth))
    margs, _km = _mech_args(kind, fp, cmin, cmax, on)
    wargs, _kw = _wp_args(A, ex, D, pad, R)
    rows = 1 + depth * (1 << m)
    s_lo, s_hi, s_lv = np.empty((rows, m)), np.empty((rows, m)), np.empty(rows, dtype=np.int64)
    return bool(_c("voxel_ok")(m, native.ptr(lo), native.ptr(hi), depth, *margs, *wargs, native.ptr(s_lo),
                               native.ptr(s_hi), native.ptr(s_lv)))


def certify_grid(free, m, L, lmin, lmax, kind, fp, cmin, cmax, on, A, ex, D, pad, R, tile, depth,
                 threads: int | None = None) -> tuple[np.ndarray, int]:
    """The certified B: ``out[f] = 1`` where cell ``f`` is grid-allowed and its voxel passes.

    ``free`` is the grid-mode B flattened (uint8, m = 2 or 3); ``tile`` a power of two.
    Returns ``(out, tests)`` with the number of tiles and cells tested. Runs of ``BLOCK``
    consecutive tiles (neighbours in the grid, so their poses and the distance lattice they
    read are close: fewer cache misses) are handed to the threads one at a time as each
    becomes free (dynamic scheduling), which balances the load on a shared machine too.
    ``threads`` defaults to ``framework.native.threads`` of the cell count.
    """
    m, L, tile, depth = int(m), int(L), int(tile), max(0, int(depth))
    free = np.ascontiguousarray(free).reshape(-1).view(np.uint8)
    if m != (3 if int(kind) == KIND_3RPR else 2) or free.size != (L + 1) ** m:
        raise ValueError(f"certified kernels: a B of {(L + 1) ** m} cells with m matching the mechanism")
    if tile < 1 or tile & (tile - 1):
        raise ValueError(f"certified kernels: tile must be a power of two (got {tile})")
    margs, _km = _mech_args(kind, fp, cmin, cmax, on)
    wargs, _kw = _wp_args(A, ex, D, pad, R)
    out = np.zeros(free.size, dtype=np.uint8)
    n = native.threads(int(free.size)) if threads is None else max(1, int(threads))
    tests = _c("certify_grid")(native.ptr(free), native.ptr(out), m, L, float(lmin), float(lmax), *margs, *wargs,
                               tile, depth, n)
    return out, int(tests)


def path_pieces(kind, pts, lmin, lmax, piece, depth, fp, cmin, cmax, on, A, ex, D, pad, R):
    """The certified test along a polyline of lengths ``pts`` (K, m).

    Each segment is cut into pieces at most ``piece`` long per axis; the bounding box of a
    piece holds it, and is tested; a piece that fails is halved along the segment up to
    ``depth`` times. Returns ``(ok, aj_lo, clear_lo, pieces)``: ``ok`` when every piece
    passed with the same labels and no point leaves ``[lmin, lmax]``, and the smallest
    proven lower bounds of aspect*J and of the clearance over the pieces.
    """
    pts = _f64(pts)
    m = 3 if int(kind) == KIND_3RPR else 2
    if pts.ndim != 2 or pts.shape[1] != m:
        raise ValueError(f"certified kernels: pts must be (K, {m})")
    if not float(piece) > 0.0:
        raise ValueError(f"certified kernels: piece must be > 0 (got {piece})")
    margs, _km = _mech_args(kind, fp, cmin, cmax, on)
    wargs, _kw = _wp_args(A, ex, D, pad, R)
    bounds, tested = np.zeros(2), np.zeros(1, dtype=np.int64)
    ok = _c("path_pieces")(native.ptr(pts), pts.shape[0], m, float(lmin), float(lmax), float(piece),
                           max(0, int(depth)), *margs, *wargs, native.ptr(bounds), native.ptr(tested))
    return bool(ok), float(bounds[0]), float(bounds[1]), int(tested[0])
