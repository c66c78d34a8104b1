"""Compiled kernels (numba) of the certified B: interval box tests and the grid driver.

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
grid mode found a violation). A single cell's voxel that fails is bisected up to ``depth`` times along every axis,
and the cell is kept only if every piece passes. Only cells allowed in grid mode are tested:
a certified cell's own grid point is one of the vectors of its voxel. (One module, so
numba's on-disk cache never serves a driver compiled against older box tests.)
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

SQRT3 = math.sqrt(3.0)
_A = np.deg2rad(np.array([210.0, 330.0, 90.0]))
UX = np.cos(_A)
UY = np.sin(_A)

#: outward rounding: one ulp relative plus a floor below the normal range
_U = 2.0**-52
_TINY = 1e-300
#: a label's phi must clear its range edge by this much in cos phi to be decided
EDGE = 1e-12


@njit(cache=True, inline="always")
def _dn(v):
    return v - abs(v) * _U - _TINY


@njit(cache=True, inline="always")
def _up(v):
    return v + abs(v) * _U + _TINY


@njit(cache=True, inline="always")
def _mul(a, b, c, d):
    p1, p2, p3, p4 = a * c, a * d, b * c, b * d
    return _dn(min(min(p1, p2), min(p3, p4))), _up(max(max(p1, p2), max(p3, p4)))


@njit(cache=True, inline="always")
def _sqr(a, b):
    if a >= 0.0:
        return _dn(a * a), _up(b * b)
    if b <= 0.0:
        return _dn(b * b), _up(a * a)
    return 0.0, _up(max(a * a, b * b))


@njit(cache=True, inline="always")
def _sqrt(a, b):
    return (_dn(math.sqrt(a)) if a > 0.0 else 0.0), _up(math.sqrt(max(b, 0.0)))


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


@njit(cache=True, _nrt=False, inline="always")
def box_clearance(x0, x1, y0, y1, A, ex, D, pad, cap, scan):
    """A lower bound on the distance from the box [x0, x1] x [y0, y1] to the forbidden pixels.

    Exact (up to rounding, taken off) when it is below ``cap`` and ``scan`` is set; always
    ``<=`` the true distance. First ``D``, the exact distance to the forbidden pixels on a
    lattice ``F`` times finer than A's, padded by ``pad`` lattice points
    (``framework.certified.build.fine_distance``), at the lattice point nearest the box
    centre, less its distance to the centre and the box's half diagonal; then, if that does
    not clear ``cap``, the exact box-to-pixel distance over the window within ``cap``.
    ``A`` holds the forbidden pixels as two index tables (``forbidden_tables``): ``A[0, m, n]``
    the last forbidden pixel of row m at or before n (-1: none), ``A[1, m, n]`` the first at
    or after n (N + 1: none). ``ex`` is the extent and the spacings, ``extent_args``.
    """
    M = A.shape[1] - 1
    N = A.shape[2] - 1
    ex0, ex1, ey0, ey1 = ex[0], ex[1], ex[2], ex[3]
    # the pixel and lattice spacings, computed once per workpiece (``extent_args``)
    dxp, dyp, dxf, dyf = ex[4], ex[5], ex[6], ex[7]
    # outside the extent widened by cap: nothing within cap
    gx = max(ex0 - x1, x0 - ex1, 0.0)
    gy = max(ey0 - y1, y0 - ey1, 0.0)
    if (gx > 0.0 or gy > 0.0) and math.hypot(gx, gy) * (1.0 - 1e-12) > cap:
        return cap
    xc = 0.5 * (x0 + x1)
    yc = 0.5 * (y0 + y1)
    half = 0.5 * math.hypot(x1 - x0, y1 - y0) * (1.0 + 1e-12)
    iu = int(math.floor((xc - ex0) / dxf + 0.5)) + pad
    iv = int(math.floor((yc - ey0) / dyf + 0.5)) + pad
    lb = -1.0
    if iu >= 0 and iv >= 0 and iu < D.shape[0] and iv < D.shape[1]:
        # the lattice point nearest the centre, and its distance to the centre
        off = math.hypot(xc - (ex0 + (iu - pad) * dxf), yc - (ey0 + (iv - pad) * dyf))
        lb = D[iu, iv] * (1.0 - 1e-12) - (off * (1.0 + 1e-12) + 1e-12) - half
        if lb >= cap or not scan:
            return lb
    mlo = max(int(math.floor((x0 - cap - ex0) / dxp)) - 1, 0)
    mhi = min(int(math.ceil((x1 + cap - ex0) / dxp)) + 1, M)
    nlo = max(int(math.floor((y0 - cap - ey0) / dyp)) - 1, 0)
    nhi = min(int(math.ceil((y1 + cap - ey0) / dyp)) + 1, N)
    best2 = cap * cap
    found = False
    ncf = (yc - ey0) / dyp
    for m in range(mlo, mhi + 1):
        px = ex0 + m * dxp
        ex = max(x0 - px, px - x1, 0.0)
        ex2 = ex * ex
        if ex2 >= best2:
            continue
        # along the row the distance in y, max(y0 - py, py - y1, 0), falls and then rises
        # with n (py grows with n), so its least value over the row's forbidden pixels is
        # found by walking from the box centre's column to the forbidden pixels on either
        # side, each walk stopping where the distance rises (or is 0): the same minimum as
        # visiting every pixel of the window, in a few steps
        nc = min(max(int(math.floor(ncf)), nlo), nhi)
        n = A[0, m, nc]
        last = np.inf
        while n >= nlo:
            py = ey0 + n * dyp
            ey = max(y0 - py, py - y1, 0.0)
            if ey > last:
                break
            last = ey
            d2 = ex2 + ey * ey
            if d2 < best2:
                best2 = d2
                found = True
            if ey == 0.0 or n == 0:
                break
            n = A[0, m, n - 1]
        n = A[1, m, nc + 1] if nc < N else N + 1
        last = np.inf
        while n <= nhi:
            py = ey0 + n * dyp
            ey = max(y0 - py, py - y1, 0.0)
            if ey > last:
                break
            last = ey
            d2 = ex2 + ey * ey
            if d2 < best2:
                best2 = d2
                found = True
            if ey == 0.0 or n == N:
                break
            n = A[1, m, n + 1]
    # a handful of correctly rounded operations on coordinates of at most ``big``: the pixel
    # point (eq. 11, here as ex0 + m dxp) and the distance are each off by a few ulps of it
    big = max(abs(ex0), abs(ex1), abs(ey0), abs(ey1), abs(x0), abs(x1), abs(y0), abs(y1))
    return math.sqrt(best2) * (1.0 - 16.0 * _U) - 32.0 * _U * big if found else cap


@njit(cache=True, inline="always")
def _add(a, b, c, d):
    return _dn(a + c), _up(b + d)


@njit(cache=True, inline="always")
def _sub(a, b, c, d):
    return _dn(a - d), _up(b - c)


@njit(cache=True, inline="always")
def _scl(k, a, b):
    p, q = k * a, k * b
    return _dn(min(p, q)), _up(max(p, q))


@njit(cache=True, inline="always")
def _mag(a, b):
    return max(abs(a), abs(b))


@njit(cache=True, inline="always")
def _fk_box(a0, a1, a2, b0, b1, b2):
    """S, q = (1/3) sum s_i u_i, disc = P f1 f2 f3 / 12 and sqrt(disc) over a box of lengths."""
    S0, S1 = 0.0, 0.0
    qx0, qx1, qy0, qy1 = 0.0, 0.0, 0.0, 0.0
    for i in range(3):
        lo = a0 if i == 0 else (a1 if i == 1 else a2)
        hi = b0 if i == 0 else (b1 if i == 1 else b2)
        s0, s1 = _sqr(lo, hi)
        S0 += s0
        S1 += s1
        cx, cy = UX[i] / 3.0, UY[i] / 3.0
        qx0 += min(cx * s0, cx * s1)
        qx1 += max(cx * s0, cx * s1)
        qy0 += min(cy * s0, cy * s1)
        qy1 += max(cy * s0, cy * s1)
    S0, S1 = _dn(_dn(S0)), _up(_up(S1))
    e = 8.0 * _U * S1 + _TINY  # the sums' rounding, far less than this
    qx0, qx1, qy0, qy1 = qx0 - e, qx1 + e, qy0 - e, qy1 + e
    P0 = _dn(_dn(a0 + a1) + a2)
    P1 = _up(_up(b0 + b1) + b2)
    d0, d1 = _dn(P0 / 12.0), _up(P1 / 12.0)
    d0, d1 = _mul(d0, d1, _dn(_dn(P0 - b0) - b0), _up(_up(P1 - a0) - a0))
    d0, d1 = _mul(d0, d1, _dn(_dn(P0 - b1) - b1), _up(_up(P1 - a1) - a1))
    d0, d1 = _mul(d0, d1, _dn(_dn(P0 - b2) - b2), _up(_up(P1 - a2) - a2))
    rho0, rho1 = _sqrt(d0, d1)
    return S0, S1, qx0, qx1, qy0, qy1, d0, d1, rho0, rho1


@njit(cache=True, inline="always")
def _m2(S0, S1, rho0, rho1, k):
    """|m|^2 = S/6 + rho (k = 0) or S/6 - rho (k = 1)."""
    if k == 0:
        return _dn(_dn(S0 / 6.0) + rho0), _up(_up(S1 / 6.0) + rho1)
    return _dn(_dn(S0 / 6.0) - rho1), _up(_up(S1 / 6.0) - rho0)


@njit(cache=True, inline="always")
def _drho(i, s00, s01, s10, s11, s20, s21, ir0, ir1):
    """d sqrt(disc) / ds_i over the box (rho > 0): (S - 2 s_i) / (12 rho); ir = 1 / (12 rho);
    ``s_j`` in ``[s_j0, s_j1]`` (the squares of the box's lengths)."""
    g0, g1 = 0.0, 0.0
    for j in range(3):
        s0 = s00 if j == 0 else (s10 if j == 1 else s20)
        s1 = s01 if j == 0 else (s11 if j == 1 else s21)
        if j == i:
            g0, g1 = _sub(g0, g1, s0, s1)
        else:
            g0, g1 = _add(g0, g1, s0, s1)
    return _mul(g0, g1, ir0, ir1)


@njit(cache=True, inline="always")
def _dm2(g0, g1, k):
    """d|m|^2 / ds_i over the box from d rho / ds_i in [g0, g1]: 1/6 +- d rho / ds_i."""
    if k == 1:
        g0, g1 = -g1, -g0
    return _add(g0, g1, 1.0 / 6.0 - _U, 1.0 / 6.0 + _U)


@njit(cache=True, inline="always")
def _reach(a, b):
    mid = 0.5 * (a + b)
    return _up(_up(max(mid - a, b - mid)) * _up(2.0 * b))


@njit(cache=True, _nrt=False)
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
    S0, S1, qx0, qx1, qy0, qy1, d0, d1, rho0, rho1 = _fk_box(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2])
    if d1 < 0.0:
        return False, 0, -np.inf, -np.inf
    K2 = 2.0 * 12.0 * SQRT3 * theta * r
    th2r2 = theta * theta + r * r
    tr2 = 2.0 * theta * r
    lo_m2 = (theta - r) * (theta - r)
    hi_m2 = (theta + r) * (theta + r)
    in_mask = 0
    aj_lo = np.inf
    cl_lo = np.inf
    # the centre's values, half-width reaches and d rho / ds_i over the box (for the
    # mean-value forms, where disc > 0 throughout) are computed on first use: a root whose
    # labels plain interval arithmetic already puts out needs none of them (the mean-value
    # form only narrows cos phi, so it would put them out too)
    ready = False
    smooth = False
    ce = (0.0, 0.0, 0.0)
    mS0, mS1, mqx0, mqx1, mqy0, mqy1, md0, md1, mr0, mr1 = (0.0,) * 10
    gr = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for k in range(2):
        m0, m1 = _m2(S0, S1, rho0, rho1, k)
        if m1 < lo_m2 or m0 > hi_m2:
            continue  # no real phi anywhere in the box: both labels absent
        c0 = _dn(_dn(th2r2 - m1) / tr2)
        c1 = _up(_up(th2r2 - m0) / tr2)
        live = False
        for j in range(2):
            sgn = 1 if k == j else -1
            if sgn * aspect < 0 or on[j] == 0:
                continue
            if not (c1 < cmin[j] - EDGE or c0 > cmax[j] + EDGE or c0 > 1.0 or c1 < -1.0):
                live = True
        if not live:
            continue
        if not ready and d0 > 0.0:
            ready = True
            # half-width times max |ds_i/dl_i| = 2 l_i: the reach of the mean-value form in s_i
            ce = (_reach(lo[0], hi[0]), _reach(lo[1], hi[1]), _reach(lo[2], hi[2]))
            mS0, mS1, mqx0, mqx1, mqy0, mqy1, md0, md1, mr0, mr1 = _fk_box(
                0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2]),
                0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2]))
            smooth = md0 > 0.0
            if smooth:
                ir0, ir1 = _dn(1.0 / _up(12.0 * rho1)), _up(1.0 / _dn(12.0 * rho0))
                s00, s01 = _sqr(lo[0], hi[0])
                s10, s11 = _sqr(lo[1], hi[1])
                s20, s21 = _sqr(lo[2], hi[2])
                a0, a1 = _drho(0, s00, s01, s10, s11, s20, s21, ir0, ir1)
                b0, b1 = _drho(1, s00, s01, s10, s11, s20, s21, ir0, ir1)
                e0, e1 = _drho(2, s00, s01, s10, s11, s20, s21, ir0, ir1)
                gr = (a0, a1, b0, b1, e0, e1)
        if smooth:
            # mean-value form of cos phi = (theta^2 + r^2 - |m|^2) / (2 theta r)
            mm0, mm1 = _m2(mS0, mS1, mr0, mr1, k)
            acc = 0.0
            for i in range(3):
                g0, g1 = _dm2(gr[2 * i], gr[2 * i + 1], k)
                acc = _up(acc + _up(_mag(g0, g1) * ce[i]))
            acc = _up(acc / tr2)
            c0 = max(c0, _dn(_dn(_dn(th2r2 - mm1) / tr2) - acc))
            c1 = min(c1, _up(_up(_up(th2r2 - mm0) / tr2) + acc))
            m0 = max(m0, _dn(th2r2 - _up(tr2 * c1)))
            m1 = min(m1, _up(th2r2 - _dn(tr2 * c0)))
        for j in range(2):
            sgn = 1 if k == j else -1  # the sign of J on this label
            if sgn * aspect < 0 or on[j] == 0:
                continue  # the other aspect, or a phi sign the range never holds
            if c1 < cmin[j] - EDGE or c0 > cmax[j] + EDGE or c0 > 1.0 or c1 < -1.0:
                continue  # phi outside the range, or no real phi, throughout
            # from here the label must be a pose of the robot throughout, and safe
            inside = (smooth and m0 > lo_m2 and m1 < hi_m2 and m0 > 0.0
                      and c0 >= cmin[j] + EDGE and c1 <= cmax[j] - EDGE)
            if not inside:
                return False, 0, -np.inf, -np.inf
            ok, a, cl = _label_safe(k, j, ce, theta, r, jmin, (qx0, qx1, qy0, qy1), rho0, rho1, gr,
                                    c0, c1, m0, m1, (mS0, mS1, mqx0, mqx1, mqy0, mqy1, mr0, mr1), K2,
                                    A, ex, D, pad, R, scan)
            aj_lo = min(aj_lo, a)
            cl_lo = min(cl_lo, cl)
            if not ok:
                return False, 0, aj_lo, cl_lo
            in_mask |= 1 << (2 * k + j)
    return in_mask != 0, in_mask, aj_lo, cl_lo


@njit(cache=True, inline="always")
def _pose(r, theta, c0, c1, sn0, sn1, qx0, qx1, qy0, qy1, m0, m1):
    """p = M q / |m|^2 with M = r R(phi) - theta I (plain interval arithmetic)."""
    mc0, mc1 = _dn(r * c0 - theta), _up(r * c1 - theta)
    rs0, rs1 = _scl(r, sn0, sn1)
    t0, t1 = _mul(mc0, mc1, qx0, qx1)
    u0, u1 = _mul(rs0, rs1, qy0, qy1)
    im0, im1 = _dn(1.0 / m1), _up(1.0 / m0)
    x0, x1 = _mul(_dn(t0 - u1), _up(t1 - u0), im0, im1)
    t0, t1 = _mul(rs0, rs1, qx0, qx1)
    u0, u1 = _mul(mc0, mc1, qy0, qy1)
    y0, y1 = _mul(_dn(t0 + u0), _up(t1 + u1), im0, im1)
    return x0, x1, y0, y1


@njit(cache=True, inline="always")
def _sin_of(c0, c1, j):
    """sin phi for cos phi in [c0, c1] on label j (phi >= 0 for j = 0), |c| < 1."""
    cc0, cc1 = _sqr(c0, c1)
    s0, s1 = _sqrt(_dn(1.0 - cc1), _up(1.0 - cc0))
    return (s0, s1) if j == 0 else (-s1, -s0)


@njit(cache=True, _nrt=False, inline="always")
def _label_safe(k, j, ce, theta, r, jmin, q, rho0, rho1, gr, c0, c1, m0, m1, mid, K2, A, ex, D, pad, R, scan):
    """Label (k, j), a pose of the robot throughout the box: aspect*J >= jmin and clearance.

    Returns ``(ok, aj_lo, clear_lo)``. aspect*J = K2 rho |sin phi| and the pose are each
    enclosed by the mean-value form (derivatives in s_i = l_i^2 by the chain rule through
    |m|^2, cos phi and sin phi) intersected with plain interval arithmetic. ``q`` is the box's
    ``(qx0, qx1, qy0, qy1)``, ``mid`` the centre's ``(S0, S1, qx0, qx1, qy0, qy1, rho0, rho1)``
    (fewer than 30 arguments, so numba can inline the call).
    """
    qx0, qx1, qy0, qy1 = q
    mS0, mS1, mqx0, mqx1, mqy0, mqy1, mr0, mr1 = mid
    sn0, sn1 = _sin_of(c0, c1, j)
    as0, as1 = (sn0, sn1) if j == 0 else (-sn1, -sn0)  # |sin phi|, > 0
    x0, x1, y0, y1 = _pose(r, theta, c0, c1, sn0, sn1, qx0, qx1, qy0, qy1, m0, m1)
    # plain interval arithmetic decides most boxes away from the constraints' boundaries;
    # the mean-value forms are computed only for what it leaves open
    a = _dn(K2 * _dn(rho0 * as0))
    cl = np.inf
    if R > 0.0:
        cl = box_clearance(x0, x1, y0, y1, A, ex, D, pad, R, False)
    need_a = a < jmin
    need_p = R > 0.0 and cl < R
    if not need_a and not need_p:
        return True, a, cl
    # the centre's values
    mm0, mm1 = _m2(mS0, mS1, mr0, mr1, k)
    mc0, mc1 = _dn(_dn(theta * theta + r * r - mm1) / (2.0 * theta * r)), _up(
        _up(theta * theta + r * r - mm0) / (2.0 * theta * r))
    ms0, ms1 = _sin_of(mc0, mc1, j)
    ias0, ias1 = _dn(1.0 / as1), _up(1.0 / as0)
    if need_a:
        mas0 = ms0 if j == 0 else -ms1
        aT = 0.0
        for i in range(3):
            dm0, dm1 = _dm2(gr[2 * i], gr[2 * i + 1], k)
            dc0, dc1 = _scl(-1.0 / (2.0 * theta * r), dm0, dm1)
            # d|sin| = -c dc / |sin|; T = rho |sin|, dT = drho |sin| + rho d|sin|
            t0, t1 = _mul(c0, c1, dc0, dc1)
            das0, das1 = _mul(-t1, -t0, ias0, ias1)
            p0, p1 = _mul(gr[2 * i], gr[2 * i + 1], as0, as1)
            q0, q1 = _mul(rho0, rho1, das0, das1)
            p0, p1 = _add(p0, p1, q0, q1)
            aT = _up(aT + _up(_mag(p0, p1) * ce[i]))
        a = max(a, _dn(K2 * _dn(_dn(mr0 * mas0) - aT)))
        if a < jmin:
            return False, a, -np.inf
    if not need_p:
        return True, a, cl
    mx0, mx1, my0, my1 = _pose(r, theta, mc0, mc1, ms0, ms1, mqx0, mqx1, mqy0, mqy1, mm0, mm1)
    ax, ay = _pose_reach(k, j, ce, gr, theta, r, qx0, qx1, qy0, qy1, c0, c1, sn0, sn1, ias0, ias1,
                         m0, m1, x0, x1, y0, y1)
    x0, x1 = max(x0, _dn(mx0 - ax)), min(x1, _up(mx1 + ax))
    y0, y1 = max(y0, _dn(my0 - ay)), min(y1, _up(my1 + ay))
    cl = box_clearance(x0, x1, y0, y1, A, ex, D, pad, R, scan)
    return cl >= R, a, cl


@njit(cache=True, inline="always")
def _pose_reach(k, j, ce, gr, theta, r, qx0, qx1, qy0, qy1, c0, c1, sn0, sn1, ias0, ias1,
                m0, m1, x0, x1, y0, y1):
    """Bounds of sum_i |dx/ds_i| reach_i and of the same for y (the pose's mean-value form)."""
    ax, ay = 0.0, 0.0
    im0, im1 = _dn(1.0 / m1), _up(1.0 / m0)
    rc0, rc1 = _dn(r * c0 - theta), _up(r * c1 - theta)
    for i in range(3):
        dm0, dm1 = _dm2(gr[2 * i], gr[2 * i + 1], k)
        dc0, dc1 = _scl(-1.0 / (2.0 * theta * r), dm0, dm1)
        t0, t1 = _mul(c0, c1, dc0, dc1)
        das0, das1 = _mul(-t1, -t0, ias0, ias1)
        dsn0, dsn1 = (das0, das1) if j == 0 else (-das1, -das0)
        ux, uy = UX[i] / 3.0, UY[i] / 3.0
        rdc0, rdc1 = _scl(r, dc0, dc1)
        rds0, rds1 = _scl(r, dsn0, dsn1)
        # dNx = r dc qx + (r c - theta) ux - r dsn qy - r sn uy - x d|m|^2
        n0, n1 = _mul(rdc0, rdc1, qx0, qx1)
        t0, t1 = _scl(ux, rc0, rc1)
        n0, n1 = _add(n0, n1, t0, t1)
        t0, t1 = _mul(rds0, rds1, qy0, qy1)
        n0, n1 = _sub(n0, n1, t0, t1)
        t0, t1 = _scl(r * uy, sn0, sn1)
        n0, n1 = _sub(n0, n1, t0, t1)
        t0, t1 = _mul(x0, x1, dm0, dm1)
        n0, n1 = _sub(n0, n1, t0, t1)
        t0, t1 = _mul(n0, n1, im0, im1)
        ax = _up(ax + _up(_mag(t0, t1) * ce[i]))
        # dNy = r dsn qx + r sn ux + r dc qy + (r c - theta) uy - y d|m|^2
        n0, n1 = _mul(rds0, rds1, qx0, qx1)
        t0, t1 = _scl(r * ux, sn0, sn1)
        n0, n1 = _add(n0, n1, t0, t1)
        t0, t1 = _mul(rdc0, rdc1, qy0, qy1)
        n0, n1 = _add(n0, n1, t0, t1)
        t0, t1 = _scl(uy, rc0, rc1)
        n0, n1 = _add(n0, n1, t0, t1)
        t0, t1 = _mul(y0, y1, dm0, dm1)
        n0, n1 = _sub(n0, n1, t0, t1)
        t0, t1 = _mul(n0, n1, im0, im1)
        ay = _up(ay + _up(_mag(t0, t1) * ce[i]))
    return ax, ay


@njit(cache=True, _nrt=False)
def box_two_rod(lo, hi, d, jmin, aspect, A, ex, D, pad, R, scan):
    """The certified test of one box of lengths for the two-rod point.

    The point is the apex of the triangle with base d and sides l1, l2: x = (l1^2 - l2^2)/(2d)
    and, by Heron, |y| = sqrt(P (P - 2 l1)(P - 2 l2)(P - 2d)) / (2d), P = l1 + l2 + d, with
    every factor linear in l. J = d y, so only the label y = aspect |y| is of the aspect.
    """
    P0 = _dn(_dn(lo[0] + lo[1]) + d)
    P1 = _up(_up(hi[0] + hi[1]) + d)
    h0, h1 = P0, P1
    f0, f1 = _dn(_dn(P0 - hi[0]) - hi[0]), _up(_up(P1 - lo[0]) - lo[0])
    h0, h1 = _mul(h0, h1, f0, f1)
    f0, f1 = _dn(_dn(P0 - hi[1]) - hi[1]), _up(_up(P1 - lo[1]) - lo[1])
    h0, h1 = _mul(h0, h1, f0, f1)
    f0, f1 = _dn(P0 - 2.0 * d), _up(P1 - 2.0 * d)
    if f0 <= 0.0 or h0 <= 0.0:
        return False, 0, -np.inf, -np.inf  # the rods may not meet, or meet on the pivot line
    h0, h1 = _mul(h0, h1, f0, f1)
    y0, y1 = _sqrt(h0, h1)
    y0, y1 = _dn(y0 / (2.0 * d)), _up(y1 / (2.0 * d))
    a = _dn(d * y0)
    if a < jmin or a <= 0.0:
        return False, 0, a, -np.inf
    a2, b2 = _sqr(lo[0], hi[0])
    c2, e2 = _sqr(lo[1], hi[1])
    x0, x1 = _dn(_dn(a2 - e2) / (2.0 * d)), _up(_up(b2 - c2) / (2.0 * d))
    if aspect < 0:
        y0, y1 = -y1, -y0
    cl = np.inf
    if R > 0.0:
        cl = box_clearance(x0, x1, y0, y1, A, ex, D, pad, R, scan)
        if cl < R:
            return False, 0, a, cl
    return True, 1 if aspect > 0 else 2, a, cl


KIND_3RPR = 0
KIND_TWO_ROD = 1


@njit(cache=True, _nrt=False)
def test_box(kind, lo, hi, fp, cmin, cmax, on, A, ex, D, pad, R, scan):
    """Dispatch to the mechanism's box test; ``fp`` holds its parameters."""
    if kind == KIND_3RPR:
        return box_3rpr(lo, hi, fp[0], fp[1], fp[2], fp[3], cmin, cmax, on, A, ex, D, pad, R, scan)
    return box_two_rod(lo, hi, fp[0], fp[2], fp[3], A, ex, D, pad, R, scan)


@njit(cache=True, _nrt=False, inline="always")
def voxel_ok(kind, lo, hi, depth, fp, cmin, cmax, on, A, ex, D, pad, R, st_lo, st_hi, st_lv, blo, bhi):
    """Every piece of the box, bisected up to ``depth`` times, passes (same labels in all).

    ``st_*``, ``blo`` and ``bhi`` are work arrays (``1 + depth 2^m`` rows, and ``m``).
    """
    m = lo.shape[0]
    nchild = 1 << m
    for d in range(m):  # element loops: slice copies would need numba's runtime
        st_lo[0, d] = lo[d]
        st_hi[0, d] = hi[d]
    st_lv[0] = 0
    top = 1
    mask = -1
    while top > 0:
        top -= 1
        for d in range(m):
            blo[d] = st_lo[top, d]
            bhi[d] = st_hi[top, d]
        lv = st_lv[top]
        ok, in_mask, _, _ = test_box(kind, blo, bhi, fp, cmin, cmax, on, A, ex, D, pad, R, True)
        if ok:
            if mask >= 0 and in_mask != mask:
                return False
            mask = in_mask
            continue
        if lv >= depth:
            return False
        for c in range(nchild):
            for d in range(m):
                mid = 0.5 * (blo[d] + bhi[d])
                if (c >> d) & 1:
                    st_lo[top, d], st_hi[top, d] = mid, bhi[d]
                else:
                    st_lo[top, d], st_hi[top, d] = blo[d], mid
            st_lv[top] = lv + 1
            top += 1
    return True


@njit(cache=True, inline="always")
def _tile_box(idx0, size, n, lmin, lmax, L, lo, hi):
    h = (lmax - lmin) / L
    for d in range(idx0.shape[0]):
        a = idx0[d]
        b = min(idx0[d] + size - 1, n - 1)
        lo[d] = max(lmin + a / L * (lmax - lmin) - 0.5 * h, lmin)
        hi[d] = min(lmin + b / L * (lmax - lmin) + 0.5 * h, lmax)


@njit(cache=True, _nrt=False, inline="always")
def _tile_cells(free, out, idx0, size, n, mark):
    """With ``mark``, certify the grid-allowed cells of a tile (m = 2 or 3) and return 2;
    without, return 0 if none of its cells is grid-allowed, 2 if all are, else 1 (stopping
    as soon as it has seen both kinds)."""
    m = idx0.shape[0]
    e0 = min(size, n - idx0[0])
    e1 = min(size, n - idx0[1])
    e2 = min(size, n - idx0[2]) if m == 3 else 1
    s0 = n if m == 2 else n * n
    s1 = 1 if m == 2 else n
    base = idx0[0] * s0 + idx0[1] * s1 + (idx0[2] if m == 3 else 0)
    seen_free = False
    seen_forbidden = False
    for a in range(e0):
        for b in range(e1):
            f0 = base + a * s0 + b * s1
            if mark:
                for c in range(e2):  # out is 0 here: copying free sets exactly its cells
                    out[f0 + c] = free[f0 + c]
            else:
                for c in range(e2):
                    if free[f0 + c]:
                        seen_free = True
                    else:
                        seen_forbidden = True
                if seen_free and seen_forbidden:
                    return 1
    if mark:
        return 2
    return 2 if seen_free and not seen_forbidden else 0  # (a tile past the grid's end: none)


@njit(cache=True, _nrt=False)
def _tile_origin(ti, nt, tile, out):
    rem = ti
    for d in range(out.shape[0] - 1, -1, -1):
        out[d] = (rem % nt) * tile
        rem //= nt


@njit(cache=True, _nrt=False)
def _certify_tile(ti, free, out, n, nt, m, L, lmin, lmax, kind, fp, cmin, cmax, on, A, ex, D, pad, R,
                  tile, depth, st, sz, lo, hi, idx0, st_lo, st_hi, st_lv, blo, bhi):
    """One tile, split down to cells (and their voxels' pieces); returns the tests made."""
    nchild = 1 << m
    _tile_origin(ti, nt, tile, st[0])
    sz[0] = tile
    top = 1
    tests = 0
    while top > 0:
        top -= 1
        for d in range(m):
            idx0[d] = st[top, d]
        size = sz[top]
        cells = _tile_cells(free, out, idx0, size, n, False)
        if cells == 0:
            continue
        if size == 1 or cells == 2:
            _tile_box(idx0, size, n, lmin, lmax, L, lo, hi)
            tests += 1
        if size == 1:
            if voxel_ok(kind, lo, hi, depth, fp, cmin, cmax, on, A, ex, D, pad, R, st_lo, st_hi, st_lv, blo, bhi):
                _tile_cells(free, out, idx0, size, n, True)
            continue
        # a tile with a grid-forbidden cell is split untested: its box holds that cell's grid
        # point, where grid mode found a violation, so the test cannot prove it safe (unless
        # grid mode's floating-point FK erred there, within a few ulps of a threshold)
        if cells == 2:
            ok, _, _, _ = test_box(kind, lo, hi, fp, cmin, cmax, on, A, ex, D, pad, R, False)
            if ok:
                _tile_cells(free, out, idx0, size, n, True)
                continue
        half = size // 2
        for c in range(nchild):
            for d in range(m):
                st[top, d] = idx0[d] + (half if (c >> d) & 1 else 0)
            sz[top] = half
            top += 1
    return tests


#: consecutive tiles per parallel work item of ``certify_grid``
BLOCK = 16


def certify_grid(free, m, L, lmin, lmax, kind, fp, cmin, cmax, on, A, ex, D, pad, R, tile, depth):
    """The certified B: ``out[f] = 1`` where cell ``f`` is grid-allowed and its voxel passes.

    ``free`` is the grid-mode B flattened (uint8, m = 2 or 3); ``tile`` a power of two.
    Returns ``(out, tests)`` with the number of tiles and cells tested. Runs of ``BLOCK``
    consecutive tiles (neighbours in the grid, so their poses and the distance lattice they
    read are close: fewer cache misses) are handed to the threads one at a time as each
    becomes free (dynamic scheduling), which balances the load on a shared machine too.
    """
    import numba

    nt = (L + tile) // tile
    out = np.zeros(free.shape[0], dtype=np.uint8)
    tests = np.zeros((nt**m + BLOCK - 1) // BLOCK, dtype=np.int64)
    before = numba.set_parallel_chunksize(1)  # (inside the kernel it would not be cached)
    try:
        _certify_blocks(free, out, tests, m, L, lmin, lmax, kind, fp, cmin, cmax, on, A, ex, D, pad, R,
                        tile, depth)
    finally:
        numba.set_parallel_chunksize(before)
    return out, int(tests.sum())


@njit(parallel=True, cache=True)
def _certify_blocks(free, out, tests, m, L, lmin, lmax, kind, fp, cmin, cmax, on, A, ex, D, pad, R, tile,
                    depth):
    """``certify_grid``'s parallel loop: block ``bi`` of tiles, its tests in ``tests[bi]``."""
    n = L + 1
    nt = (n + tile - 1) // tile
    ntiles = nt**m
    nchild = 1 << m
    levels = 1
    w = tile
    while w > 1:
        w = w // 2
        levels += 1
    cap = 1 + levels * nchild
    ncap = 1 + depth * nchild
    for bi in prange(tests.shape[0]):
        st = np.empty((cap, m), dtype=np.int64)
        sz = np.empty(cap, dtype=np.int64)
        lo = np.empty(m)
        hi = np.empty(m)
        idx0 = np.empty(m, dtype=np.int64)
        st_lo = np.empty((ncap, m))
        st_hi = np.empty((ncap, m))
        st_lv = np.empty(ncap, dtype=np.int64)
        blo = np.empty(m)
        bhi = np.empty(m)
        for ti in range(bi * BLOCK, min((bi + 1) * BLOCK, ntiles)):
            tests[bi] += _certify_tile(ti, free, out, n, nt, m, L, lmin, lmax, kind, fp, cmin, cmax, on,
                                       A, ex, D, pad, R, tile, depth, st, sz, lo, hi, idx0, st_lo,
                                       st_hi, st_lv, blo, bhi)


@njit(cache=True)
def path_pieces(kind, pts, lmin, lmax, piece, depth, fp, cmin, cmax, on, A, ex, D, pad, R):
    """The certified test along a polyline of lengths ``pts`` (K, m).

    Each segment is cut into pieces at most ``piece`` long per axis; the bounding box of a
    piece holds it, and is tested; a piece that fails is halved along the segment up to
    ``depth`` times. Returns ``(ok, aj_lo, clear_lo, pieces)``: ``ok`` when every piece
    passed with the same labels and no point leaves ``[lmin, lmax]``, and the smallest
    proven lower bounds of aspect*J and of the clearance over the pieces.
    """
    m = pts.shape[1]
    ok_all = True
    mask = -1
    aj = np.inf
    cl = np.inf
    tested = 0
    cap = 2 * depth + 2
    st_t = np.empty((cap, 2))
    st_lv = np.empty(cap, dtype=np.int64)
    lo = np.empty(m)
    hi = np.empty(m)
    for s in range(pts.shape[0] - 1):
        span = 0.0
        for d in range(m):
            span = max(span, abs(pts[s + 1, d] - pts[s, d]))
        n = max(1, int(math.ceil(span / piece)))
        for p in range(n):
            st_t[0, 0] = p / n
            st_t[0, 1] = (p + 1) / n
            st_lv[0] = 0
            top = 1
            while top > 0:
                top -= 1
                t0, t1, lv = st_t[top, 0], st_t[top, 1], st_lv[top]
                inside = True
                for d in range(m):
                    a = pts[s, d] + t0 * (pts[s + 1, d] - pts[s, d])
                    b = pts[s, d] + t1 * (pts[s + 1, d] - pts[s, d])
                    # the computed ends round; widen by their rounding
                    lo[d] = _dn(_dn(min(a, b)))
                    hi[d] = _up(_up(max(a, b)))
                    if t0 == 0.0:
                        lo[d] = min(lo[d], pts[s, d])
                        hi[d] = max(hi[d], pts[s, d])
                    if t1 == 1.0:
                        lo[d] = min(lo[d], pts[s + 1, d])
                        hi[d] = max(hi[d], pts[s + 1, d])
                    # the segment lies in the rod limits iff its ends do (convexity)
                    if min(pts[s, d], pts[s + 1, d]) < lmin or max(pts[s, d], pts[s + 1, d]) > lmax:
                        inside = False
                    lo[d] = max(lo[d], lmin)
                    hi[d] = min(hi[d], lmax)
                tested += 1
                ok, in_mask, a_lo, c_lo = test_box(kind, lo, hi, fp, cmin, cmax, on, A, ex, D, pad, R, True)
                if ok and inside and (mask < 0 or in_mask == mask):
                    mask = in_mask
                    aj = min(aj, a_lo)
                    cl = min(cl, c_lo)
                    continue
                if lv >= depth or not inside:
                    ok_all = False
                    aj = min(aj, a_lo)
                    cl = min(cl, c_lo)
                    continue
                tm = 0.5 * (t0 + t1)
                st_t[top, 0], st_t[top, 1], st_lv[top] = t0, tm, lv + 1
                st_t[top + 1, 0], st_t[top + 1, 1], st_lv[top + 1] = tm, t1, lv + 1
                top += 2
    return ok_all, aj, cl, tested
