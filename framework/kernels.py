"""Compiled kernels (numba) for the hot loops: B construction, wavefront, segment traversal.

All grids are passed flattened in C order with their shape; functions work for any m.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

SQRT3 = math.sqrt(3.0)
# unit vectors u_i at 210°, 330°, 90° (same values as planar_3rpr.U)
_A = np.deg2rad(np.array([210.0, 330.0, 90.0]))
UX = np.cos(_A)
UY = np.sin(_A)


@njit(cache=True, inline="always")
def _blocked_exact(x, y, A, x0, x1, y0, y1, R):
    """Eqs. 9-11: some forbidden pixel lies at distance < R from (x, y)."""
    M = A.shape[0] - 1
    N = A.shape[1] - 1
    dx = (x1 - x0) / M
    dy = (y1 - y0) / N
    mlo = max(int(math.floor((x - R - x0) / dx)) - 1, 0)
    mhi = min(int(math.ceil((x + R - x0) / dx)) + 1, M)
    nlo = max(int(math.floor((y - R - y0) / dy)) - 1, 0)
    nhi = min(int(math.ceil((y + R - y0) / dy)) + 1, N)
    for m in range(mlo, mhi + 1):
        px = x0 + m / M * (x1 - x0)
        for n in range(nlo, nhi + 1):
            if A[m, n]:
                py = y0 + n / N * (y1 - y0)
                if math.hypot(x - px, y - py) < R:
                    return True
    return False


@njit(cache=True, inline="always")
def _blocked(x, y, A, x0, x1, y0, y1, R, D, pad, slack):
    """Clearance test, decided by the padded distance transform D where it is conclusive."""
    if R <= 0.0:
        return False
    M = A.shape[0] - 1
    N = A.shape[1] - 1
    dx = (x1 - x0) / M
    dy = (y1 - y0) / N
    iu = int(math.floor((x - x0) / dx + 0.5)) + pad
    iv = int(math.floor((y - y0) / dy + 0.5)) + pad
    if iu < 0 or iv < 0 or iu >= D.shape[0] or iv >= D.shape[1]:
        return False
    d0 = D[iu, iv]
    if d0 - slack > R:
        return False
    if d0 + slack < R:
        return True
    return _blocked_exact(x, y, A, x0, x1, y0, y1, R)


@njit(parallel=True, cache=True)
def build_3rpr(L, lmin, lmax, theta, r, jmin, aspect, philo, phihi, A, x0, x1, y0, y1, R, D, pad):
    """Fused per-cell Fig. 7 for the symmetric 3-RPR: closed-form FK, aspect, margin,
    phi range and clearance. Returns (free, n_aspect_poses) as uint8 grids (L+1)^3."""
    n = L + 1
    free = np.zeros((n, n, n), dtype=np.uint8)
    count = np.zeros((n, n, n), dtype=np.uint8)
    dxp = (x1 - x0) / (A.shape[0] - 1)
    dyp = (y1 - y0) / (A.shape[1] - 1)
    # |q - nearest pixel| <= half the pixel diagonal; a little more for rounding
    slack = 0.5 * math.hypot(dxp, dyp) * (1.0 + 1e-9) + 1e-12
    has_wp = R > 0.0
    th2r2 = theta * theta + r * r
    for i in prange(n):
        l1 = lmin + i / L * (lmax - lmin)
        for j in range(n):
            l2 = lmin + j / L * (lmax - lmin)
            for k in range(n):
                l3 = lmin + k / L * (lmax - lmin)
                s1, s2, s3 = l1 * l1, l2 * l2, l3 * l3
                s = s1 + s2 + s3
                qx = (s1 * UX[0] + s2 * UX[1] + s3 * UX[2]) / 3.0
                qy = (s1 * UY[0] + s2 * UY[1] + s3 * UY[2]) / 3.0
                disc = s * s / 36.0 - (qx * qx + qy * qy)
                if disc < 0.0:
                    continue
                root = math.sqrt(disc)
                c_all = 0
                ok_all = True
                for sg in range(2):
                    m2 = s / 6.0 + root if sg == 0 else s / 6.0 - root
                    if m2 <= 0.0:
                        continue
                    c = (th2r2 - m2) / (2.0 * theta * r)
                    if abs(c) > 1.0:
                        continue
                    bphi = math.acos(c)
                    bsin = math.sqrt(1.0 - c * c)
                    for ps in range(2):
                        phi = bphi if ps == 0 else -bphi
                        if phi < philo or phi > phihi:
                            continue
                        cp = c
                        sp = bsin if ps == 0 else -bsin
                        x = ((r * cp - theta) * qx + (-r * sp) * qy) / m2
                        y = ((r * sp) * qx + (r * cp - theta) * qy) / m2
                        J = 12.0 * SQRT3 * theta * r * sp * (
                            theta * theta - 2.0 * theta * r * cp + r * r - x * x - y * y
                        )
                        if not aspect * J > 0.0:
                            continue
                        c_all += 1
                        if ok_all:
                            if aspect * J < jmin:
                                ok_all = False
                            elif has_wp and _blocked(x, y, A, x0, x1, y0, y1, R, D, pad, slack):
                                ok_all = False
                count[i, j, k] = min(c_all, 255)
                if c_all > 0 and ok_all:
                    free[i, j, k] = 1
    return free, count


@njit(cache=True)
def blocked_points(xy, A, x0, x1, y0, y1, R, D, pad):
    """Clearance test for many points (K, 2): True where a forbidden pixel is closer than R."""
    dxp = (x1 - x0) / (A.shape[0] - 1)
    dyp = (y1 - y0) / (A.shape[1] - 1)
    slack = 0.5 * math.hypot(dxp, dyp) * (1.0 + 1e-9) + 1e-12
    out = np.zeros(xy.shape[0], dtype=np.bool_)
    for t in range(xy.shape[0]):
        out[t] = _blocked(xy[t, 0], xy[t, 1], A, x0, x1, y0, y1, R, D, pad, slack)
    return out


# --- wavefront -------------------------------------------------------------------------


@njit(cache=True)
def bfs_distance(free_pad, shape_pad, offsets, source):
    """Breadth-first distance (3^m - 1 neighbours) over a padded, flattened free mask.

    The padding (one forbidden cell on every side) lets neighbour offsets be constants.
    Returns int32 distances, -1 where unreachable.
    """
    size = free_pad.shape[0]
    dist = np.full(size, -1, dtype=np.int32)
    if not free_pad[source]:
        return dist
    queue = np.empty(size, dtype=np.int64)
    head = 0
    tail = 0
    queue[tail] = source
    tail += 1
    dist[source] = 0
    while head < tail:
        c = queue[head]
        head += 1
        dc = dist[c] + 1
        for o in offsets:
            nb = c + o
            if free_pad[nb] and dist[nb] < 0:
                dist[nb] = dc
                queue[tail] = nb
                tail += 1
    return dist


# --- segment traversal -----------------------------------------------------------------


@njit(cache=True, inline="always")
def _cell_free(free, shape, strides, cell):
    flat = 0
    for d in range(cell.shape[0]):
        c = cell[d]
        if c < 0 or c >= shape[d]:
            return False
        flat += c * strides[d]
    return free[flat] != 0


@njit(cache=True)
def _point_free(free, shape, strides, p, tol):
    """Cells whose closed voxel holds p: all of them must be allowed (conservative on faces)."""
    m = p.shape[0]
    lo = np.empty(m, dtype=np.int64)
    hi = np.empty(m, dtype=np.int64)
    for d in range(m):
        f = math.floor(p[d] + 0.5)
        lo[d] = f
        hi[d] = f
        # on a face (half-integer), both neighbours touch the point
        if abs(p[d] + 0.5 - f) < tol:
            lo[d] = f - 1
    cell = lo.copy()
    while True:
        if not _cell_free(free, shape, strides, cell):
            return False
        d = 0
        while d < m:
            if cell[d] < hi[d]:
                cell[d] += 1
                break
            cell[d] = lo[d]
            d += 1
        if d == m:
            return True


@njit(cache=True)
def points_free(free, shape, strides, pts, tol):
    out = np.empty(pts.shape[0], dtype=np.bool_)
    for t in range(pts.shape[0]):
        out[t] = _point_free(free, shape, strides, pts[t], tol)
    return out


@njit(cache=True)
def _segment_free(free, shape, strides, a, b, tol):
    """SPEC section 3: every cell whose open voxel the segment a -> b passes through is allowed.

    Crossing parameters of half-integers within ``tol`` are merged, so a diagonal step does
    not turn into a detour through a neighbour cell.
    """
    m = a.shape[0]
    if not _point_free(free, shape, strides, a, tol) or not _point_free(free, shape, strides, b, tol):
        return False
    # gather crossings
    total = 0
    for d in range(m):
        total += int(abs(b[d] - a[d])) + 2
    ts = np.empty(total + 2, dtype=np.float64)
    nt = 0
    ts[nt] = 0.0
    nt += 1
    for d in range(m):
        delta = b[d] - a[d]
        if abs(delta) < 1e-15:
            continue
        lo = min(a[d], b[d])
        hi = max(a[d], b[d])
        k = math.ceil(lo - 0.5)
        while k + 0.5 <= hi:
            t = (k + 0.5 - a[d]) / delta
            if t > 0.0 and t < 1.0:
                ts[nt] = t
                nt += 1
            k += 1
    ts[nt] = 1.0
    nt += 1
    ts_s = np.sort(ts[:nt])
    cell = np.empty(m, dtype=np.int64)
    prev = ts_s[0]
    length = 0.0
    for d in range(m):
        length = max(length, abs(b[d] - a[d]))
    # crossings closer than tol in index units along the segment are one crossing
    ttol = tol / max(length, 1e-300)
    for s in range(1, nt):
        t = ts_s[s]
        if t - prev <= ttol:
            continue
        tm = 0.5 * (prev + t)
        for d in range(m):
            cell[d] = int(math.floor(a[d] + tm * (b[d] - a[d]) + 0.5))
        if not _cell_free(free, shape, strides, cell):
            return False
        prev = t
    return True


@njit(cache=True)
def segments_free(free, shape, strides, A, B, tol):
    """Segment check for many segments A[t] -> B[t] (index units)."""
    out = np.empty(A.shape[0], dtype=np.bool_)
    for t in range(A.shape[0]):
        out[t] = _segment_free(free, shape, strides, A[t], B[t], tol)
    return out
