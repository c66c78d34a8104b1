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


#: relative tolerance of the certified decisions in ``build_3rpr``: about 900 units in the
#: last place, far above the few ulps by which two IEEE evaluations of the same formulas
#: (numba here, numpy's matmul / arccos in the reference) can differ
TOL = 1e-13


@njit(cache=True, inline="always")
def _scan_window(x, y, A, x0, x1, y0, y1, R, mR):
    """Exact eq. 9-11 scan with a rounding band: 0 clear, 1 blocked, 2 too close to call.

    Blocked needs a forbidden pixel at distance < R - mR; a pixel within R +- mR (and none
    below) leaves the cell to the reference.
    """
    M = A.shape[0] - 1
    N = A.shape[1] - 1
    dx = (x1 - x0) / M
    dy = (y1 - y0) / N
    Rw = R + mR
    mlo = max(int(math.floor((x - Rw - x0) / dx)) - 1, 0)
    mhi = min(int(math.ceil((x + Rw - x0) / dx)) + 1, M)
    nlo = max(int(math.floor((y - Rw - y0) / dy)) - 1, 0)
    nhi = min(int(math.ceil((y + Rw - y0) / dy)) + 1, N)
    lo2 = (R - mR) * (R - mR) if R > mR else -1.0
    hi2 = Rw * Rw
    res = 0
    for m in range(mlo, mhi + 1):
        ex = x - (x0 + m / M * (x1 - x0))
        ex2 = ex * ex
        if ex2 >= hi2:
            continue
        for n in range(nlo, nhi + 1):
            if A[m, n]:
                ey = y - (y0 + n / N * (y1 - y0))
                d2 = ex2 + ey * ey
                if d2 < lo2:
                    return 1
                if d2 < hi2:
                    res = 2
    return res


@njit(parallel=True, cache=True)
def build_3rpr(L, lmin, lmax, theta, r, jmin, aspect, philo, phihi, A, x0, x1, y0, y1, R, D, pad):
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
    n = L + 1
    state = np.empty((n, n, n), dtype=np.uint8)
    lg = np.empty(n)
    for t in range(n):
        lg[t] = lmin + t / L * (lmax - lmin)
    sq = lg * lg
    # q = (1/3) sum l_i^2 u_i by parts (the bounds below cover the changed rounding)
    t0x = sq * (UX[0] / 3.0)
    t0y = sq * (UY[0] / 3.0)
    t1x = sq * (UX[1] / 3.0)
    t1y = sq * (UY[1] / 3.0)
    t2x = sq * (UX[2] / 3.0)
    t2y = sq * (UY[2] / 3.0)
    th2r2 = theta * theta + r * r
    tr2 = 2.0 * theta * r
    inv2tr = 1.0 / tr2
    K = 12.0 * SQRT3 * theta * r
    rod_tol = 1e-9 * (lmax - lmin) - 4e-16 * lmax
    m2min = 1e-6 * th2r2
    has_wp = R > 0.0
    dxp = (x1 - x0) / (A.shape[0] - 1)
    dyp = (y1 - y0) / (A.shape[1] - 1)
    # |p - nearest pixel| <= half the pixel diagonal (a little more for rounding)
    slack = 0.5 * math.hypot(dxp, dyp) * (1.0 + 1e-9) + 1e-12
    nu = D.shape[0]
    nv = D.shape[1]
    # phi range per branch (+phi, -phi) as tests on c = cos phi: phi = acos c in [0, pi]
    # lies in [lo, hi] iff c <= cos(lo) (when lo > 0) and c >= cos(hi) (when hi < pi)
    blo = np.array([philo, -phihi])
    bhi = np.array([phihi, -philo])
    clo_on = np.zeros(2, dtype=np.bool_)
    chi_on = np.zeros(2, dtype=np.bool_)
    never = np.zeros(2, dtype=np.bool_)
    clo = np.zeros(2)
    chi = np.zeros(2)
    for b in range(2):
        if blo[b] > math.pi or bhi[b] < 0.0 or blo[b] > bhi[b]:
            never[b] = True
        if blo[b] > 0.0:
            clo_on[b] = True
            clo[b] = math.cos(blo[b])
        if bhi[b] < math.pi:
            chi_on[b] = True
            chi[b] = math.cos(bhi[b])
    n0 = 0
    n1 = 0
    n2 = 0
    nflag = 0
    for ij in prange(n * n):
        i = ij // n
        j = ij - i * n
        s12 = sq[i] + sq[j]
        qx12 = t0x[i] + t1x[j]
        qy12 = t0y[i] + t1y[j]
        for k in range(n):
            s = s12 + sq[k]
            qx = qx12 + t2x[k]
            qy = qy12 + t2y[k]
            S6 = s * (1.0 / 6.0)
            Sq = S6 * S6
            qq = qx * qx + qy * qy
            disc = Sq - qq
            e_disc = TOL * (Sq + qq)
            if disc < -e_disc:
                state[i, j, k] = 0
                n0 += 1
                continue
            if disc <= e_disc:
                state[i, j, k] = 2
                nflag += 1
                continue
            root = math.sqrt(disc)
            e_root = e_disc / root + TOL * root
            e_m2 = TOL * S6 + e_root
            e_q = TOL * s
            qa = abs(qx) + abs(qy)
            flag = False
            nasp = 0
            ok = True
            for sg in range(2):
                m2 = S6 + root if sg == 0 else S6 - root
                c = (th2r2 - m2) * inv2tr
                e_c = (TOL * (th2r2 + abs(m2)) + e_m2) * inv2tr + TOL
                ac = abs(c)
                if ac - 1.0 > e_c:
                    continue  # no real phi
                if 1.0 - ac <= 4.0 * e_c or m2 <= m2min:
                    flag = True
                    break
                mc = e_c + TOL
                sinphi = math.sqrt(1.0 - c * c)
                inv_sin = 1.0 / sinphi
                for ps in range(2):
                    if never[ps]:
                        continue
                    if clo_on[ps]:
                        if c >= clo[ps] + mc:
                            continue
                        if c > clo[ps] - mc:
                            flag = True
                            break
                    if chi_on[ps]:
                        if c <= chi[ps] - mc:
                            continue
                        if c < chi[ps] + mc:
                            flag = True
                            break
                    sp = sinphi if ps == 0 else -sinphi
                    m00 = r * c - theta
                    m01 = -r * sp
                    inv_m2 = 1.0 / m2
                    x = (m00 * qx + m01 * qy) * inv_m2
                    y = (-m01 * qx + m00 * qy) * inv_m2
                    e_s = 2.0 * e_c * inv_sin + TOL
                    axy = abs(x) + abs(y)
                    e_xy = (
                        qa * (r * (e_c + e_s) + TOL * (2.0 * r + theta))
                        + 2.0 * (abs(m00) + r * sinphi) * e_q
                        + 2.0 * TOL * (abs(m00) + r) * qa
                    ) * inv_m2 + axy * (e_m2 * inv_m2 + TOL)
                    pp = x * x + y * y
                    G = theta * theta - tr2 * c + r * r - pp
                    e_G = tr2 * (e_c + TOL) + 2.0 * axy * e_xy + 2.0 * e_xy * e_xy + 2.0 * TOL * (th2r2 + tr2 + pp)
                    J = K * sp * G
                    e_J = K * ((e_s + TOL) * abs(G) + sinphi * e_G) + TOL * abs(J)
                    aJ = aspect * J
                    if aJ < -e_J:
                        continue  # the other aspect
                    if aJ <= e_J:
                        flag = True
                        break
                    nasp += 1
                    if not ok:
                        continue
                    if aJ - jmin < -e_J:
                        ok = False
                        continue
                    if aJ - jmin <= e_J:
                        flag = True
                        break
                    # rod lengths by IK of this pose stay within the reference's tolerance
                    e_pose = 2.0 * e_xy + r * (2.0 * e_c * inv_sin + TOL)
                    if 2.0 * e_pose + 10.0 * TOL * (1.0 + theta + r) >= rod_tol:
                        flag = True
                        break
                    if has_wp:
                        mR = 2.0 * e_xy + TOL * (R + 1.0)
                        iu = int(math.floor((x - x0) / dxp + 0.5)) + pad
                        iv = int(math.floor((y - y0) / dyp + 0.5)) + pad
                        if iu < 0 or iv < 0 or iu >= nu or iv >= nv:
                            continue  # far outside the workpiece's extent
                        d0 = D[iu, iv]
                        if d0 - slack > R + mR:
                            continue
                        if d0 + slack < R - mR:
                            ok = False
                            continue
                        res = _scan_window(x, y, A, x0, x1, y0, y1, R, mR)
                        if res == 1:
                            ok = False
                        elif res == 2:
                            flag = True
                            break
                if flag:
                    break
            if flag:
                state[i, j, k] = 2
                nflag += 1
                continue
            if nasp == 0:
                n0 += 1
            elif nasp == 1:
                n1 += 1
            else:
                n2 += 1
            state[i, j, k] = 1 if (nasp > 0 and ok) else 0
    return state, np.array([n0, n1, n2, nflag], dtype=np.int64)


@njit(cache=True)
def cells_with(state, value, count):
    """Flat indices of the first ``count`` cells equal to ``value``."""
    flat = state.ravel()
    out = np.empty(count, dtype=np.int64)
    t = 0
    for f in range(flat.shape[0]):
        if flat[f] == value:
            if t < count:
                out[t] = f
            t += 1
    return out[: min(t, count)]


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


@njit(parallel=True, cache=True)
def pad_state(free2, row_base, size):
    """The padded int32 field for ``bfs_padded``: -1 free, -2 forbidden (and the border).

    ``free2`` is the grid as (rows, last axis); row ``t`` starts at ``row_base[t]`` in the
    padded flat array, so no padded copy of the mask is ever made. Every padded row is
    written once: interior rows from the mask, the others as border.
    """
    dist = np.empty(size, dtype=np.int32)
    nlast = free2.shape[1]
    w = nlast + 2
    nrows = size // w
    inner = np.full(nrows, -1, dtype=np.int64)
    for t in range(free2.shape[0]):
        inner[(row_base[t] - 1) // w] = t
    for pr in prange(nrows):
        b = pr * w
        t = inner[pr]
        if t < 0:
            for u in range(w):
                dist[b + u] = -2
        else:
            dist[b] = -2
            dist[b + w - 1] = -2
            for u in range(nlast):
                dist[b + 1 + u] = np.int32(free2[t, u]) - 2
    return dist


@njit(cache=True)
def bfs_padded(dist, offsets, source, nfree):
    """Queue BFS in place: ``dist`` holds -1 (free, unvisited), -2 (forbidden), and gets the
    step count from ``source`` in every reachable cell. Each neighbour costs one load."""
    if dist[source] != -1:
        return 0
    queue = np.empty(max(nfree, 1), dtype=np.int32)
    queue[0] = source
    dist[source] = 0
    head = 0
    tail = 1
    no = offsets.shape[0]
    while head < tail:
        c = queue[head]
        head += 1
        dc = dist[c] + 1
        for t in range(no):
            nb = c + offsets[t]
            if dist[nb] == -1:
                dist[nb] = dc
                queue[tail] = nb
                tail += 1
    return tail


@njit(parallel=True, cache=True)
def unpad_state(dist, row_base, rows, nlast):
    """The inner cells of the padded field as (rows, nlast) int32, -1 where unreachable."""
    out = np.empty((rows, nlast), dtype=np.int32)
    for t in prange(rows):
        b = row_base[t]
        for u in range(nlast):
            v = dist[b + u]
            out[t, u] = v if v >= 0 else -1
    return out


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
    """docs/method.md, section "safety": every cell whose open voxel the segment a -> b passes through is allowed.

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
