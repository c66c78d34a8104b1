"""The minimum-time NLP of ``casadi_time`` (docs/duration_refiners.md, "casadi_time").

Multiple shooting over ``N`` intervals, each with its own length variable ``T_k`` (in units
of ``T0 / N``, ``T0`` the input's duration, a parameter); linear rows ``T_k - T_{k+1}`` are
held at zero between intervals that share a length (``times``: all of them, those in one
box, or none) and free otherwise, so the solver's structure depends on ``(N, m, order)``
only and one compiled solver serves every call of that shape.
Per drive the state at the knots is ``(x, v)`` (double integrator, a constant acceleration
``u`` per interval) or ``(x, v, a)`` (triple integrator under ``jmax``, a constant jerk).
Everything is scaled to order one: positions in grid index units, speeds by ``vmax``,
accelerations by ``amax``, jerks by ``jmax``. The limits are simple bounds at the knots
(exact for the double integrator, whose speed is linear between knots); under a constant
jerk the speed's middle Bezier point ``v_k + a_k dt / 2`` is bounded too, so the quadratic
speed stays within ``vmax`` on the whole interval (checked and scaled afterwards, ``motion``).

Safety ``boxes``: interval ``k`` stays inside one box ``b(k)`` of a corridor of allowed cells
along the input (framework/space/boxes.py): the Bezier control points of its polynomial (convex
hull property: the whole curve is inside) are bounded by the box. The knot between two
intervals lies in the intersection of their boxes (simple bounds; on their common plane for
boxes that only touch, crossed at ``CROSS_SPEED`` or more), the inner control points are
linear constraints. Safety ``clearance``: the knots and the interval midpoints keep the
smooth signed distance of B (``optimisers.casadi_relaxation``'s ``sd_B >= sqrt(m) / 2``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from framework.model.drives import DriveLimits

#: least scaled speed (of ``vmax``) at which a knot crosses the plane between touching boxes
CROSS_SPEED = 0.05


@dataclass
class Scaled:
    """The problem data in scaled units: ``h`` (grid step), ``lmin``, the limits, ``T0``."""

    N: int
    m: int
    order: int
    h: float
    lmin: float
    limits: DriveLimits
    T0: float
    #: per interval, the index of its time variable (all zero: one ``T``, equal intervals)
    seg: np.ndarray | None = None

    @property
    def umax(self) -> float:
        return self.limits.amax if self.order == 2 else self.limits.jmax

    @property
    def segments(self) -> np.ndarray:
        return np.zeros(self.N, dtype=np.int64) if self.seg is None else self.seg

    def same(self) -> np.ndarray:
        """``(N - 1,)``: intervals ``k`` and ``k + 1`` share one length (the same segment)."""
        seg = self.segments
        return seg[1:] == seg[:-1]

    def interval_times(self, Tn: np.ndarray) -> np.ndarray:
        """Physical interval lengths ``(N,)`` from the scaled ones (``T0 / N`` is one)."""
        return (self.T0 / self.N) * np.asarray(Tn, dtype=float)

    def scaled_times(self, dt: np.ndarray) -> np.ndarray:
        """Scaled interval lengths from physical ones ``dt (N,)``."""
        return np.asarray(dt, dtype=float) * (self.N / self.T0)


def _unpack(w, sc: Scaled):
    """Views of the decision vector: ``X, V, (A), U`` as ``m x (N + 1)`` / ``m x N`` matrices and ``T``."""
    import casadi as ca

    N, m = sc.N, sc.m
    n1 = m * (N + 1)
    parts, o = [], 0
    for size, cols in [(n1, N + 1)] * sc.order + [(m * N, N)]:
        parts.append(ca.reshape(w[o : o + size], m, cols))
        o += size
    return parts, w[o:]


def _dt(T, T0, sc: Scaled):
    """``m x N``: every interval's length (a row repeated per drive) from the time variables
    and the unit ``T0`` (the input's duration, a parameter of the solver)."""
    import casadi as ca

    return ca.repmat((T0 / sc.N) * T.T, sc.m, 1)


def _dynamics(parts, dt, sc: Scaled):
    """Equality residuals (scaled) of the exact integration of each interval (``dt``: the
    ``m x N`` interval lengths)."""
    import casadi as ca

    lim = sc.limits
    if sc.order == 2:
        X, V, U = parts
        cx = dt * lim.vmax / sc.h
        rx = X[:, 1:] - X[:, :-1] - cx * V[:, :-1] - (dt * dt * (lim.amax / (2 * sc.h))) * U
        rv = V[:, 1:] - V[:, :-1] - (dt * lim.amax / lim.vmax) * U
        return ca.vertcat(ca.vec(rx), ca.vec(rv))
    X, V, A, U = parts
    j = lim.jmax
    rx = (X[:, 1:] - X[:, :-1] - (dt * (lim.vmax / sc.h)) * V[:, :-1]
          - (dt * dt * (lim.amax / (2 * sc.h))) * A[:, :-1] - (dt * dt * dt * (j / (6 * sc.h))) * U)
    rv = V[:, 1:] - V[:, :-1] - (dt * (lim.amax / lim.vmax)) * A[:, :-1] - (dt * dt * (j / (2 * lim.vmax))) * U
    ra = A[:, 1:] - A[:, :-1] - (dt * j / lim.amax) * U
    return ca.vertcat(ca.vec(rx), ca.vec(rv), ca.vec(ra))


def control_points(parts, dt, sc: Scaled) -> list:
    """The inner Bezier control points of every interval (index units, ``m x N`` each):
    ``x_k + v_k dt / 2`` (quadratic) or ``x_k + v_k dt / 3`` and ``x_{k+1} - v_{k+1} dt / 3``
    (cubic); with the knots they span a convex hull that holds the interval's curve."""
    X, V = parts[0], parts[1]
    c = dt * (sc.limits.vmax / sc.h)
    if sc.order == 2:
        return [X[:, :-1] + (c / 2) * V[:, :-1]]
    return [X[:, :-1] + (c / 3) * V[:, :-1], X[:, 1:] - (c / 3) * V[:, 1:]]


def speed_points(parts, dt, sc: Scaled):
    """The middle Bezier control point of every interval's quadratic speed under a constant
    jerk (scaled by ``vmax``, ``m x N``): ``v_k + a_k dt / 2``; with the knot speeds it
    bounds the speed over the whole interval."""
    V, A = parts[1], parts[2]
    return V[:, :-1] + (dt * (sc.limits.amax / (2 * sc.limits.vmax))) * A[:, :-1]


def midpoints(parts, dt, sc: Scaled):
    """Positions at the middle of every interval (index units, ``m x N``)."""
    X, V, U = parts[0], parts[1], parts[-1]
    lim = sc.limits
    half = dt / 2
    out = X[:, :-1] + (half * (lim.vmax / sc.h)) * V[:, :-1]
    if sc.order == 2:
        return out + (half * half * (lim.amax / (2 * sc.h))) * U
    A = parts[2]
    return (out + (half * half * (lim.amax / (2 * sc.h))) * A[:, :-1]
            + (half * half * half * (lim.jmax / (6 * sc.h))) * U)


@dataclass
class Solution:
    U: np.ndarray | None  # (N, m) controls in physical units
    dt: np.ndarray | float  # (N,) interval lengths
    info: dict

    @property
    def T(self) -> float:
        return float(np.sum(self.dt))


def _solver(sc: Scaled, safety: dict, ipopt: dict):
    """The IPOPT solver of the NLP. Its structure depends on ``(N, m, order)`` only: the
    boxes enter as bounds, and which neighbouring intervals share one length as the bounds
    of the rows ``T_k - T_{k+1}`` (zero or free), so one solver serves every round and
    every call of the same shape."""
    import casadi as ca

    N, m, order = sc.N, sc.m, sc.order
    nv = m * (N + 1) * order + m * N + N
    sym = ca.SX if "boxes" in safety else ca.MX  # B's bspline field is MX only
    w = sym.sym("w", nv)
    parts, T = _unpack(w, sc)
    T0 = sym.sym("T0")
    dt = _dt(T, T0, sc)
    g = [_dynamics(parts, dt, sc)]
    if "boxes" in safety:
        g.extend(ca.vec(P) for P in control_points(parts, dt, sc))
    else:
        sdf = safety["clearance"][0]
        pts = ca.horzcat(parts[0][:, 1:-1], midpoints(parts, dt, sc))
        g.append(sdf.map(pts.shape[1])(pts).T)
    if order == 3:  # the speed's middle Bezier point: the quadratic speed stays within vmax
        g.append(ca.vec(speed_points(parts, dt, sc)))
    g.append(T[:-1] - T[1:])
    opts = {"ipopt": dict(ipopt), "print_time": False}
    if sym is ca.MX:  # second derivatives of the bspline field are costly: quasi-Newton
        opts["expand"] = False
        opts["ipopt"]["hessian_approximation"] = "limited-memory"
    return ca.nlpsol("casadi_time", "ipopt", {"x": w, "p": T0, "f": ca.sum1(T) / N, "g": ca.vertcat(*g)}, opts)


def _bounds(sc: Scaled, start_idx: np.ndarray, goal_idx: np.ndarray, safety: dict):
    """``lbx, ubx, lbg, ubg`` of the NLP: knots in the boxes of both adjacent intervals (or
    in the grid), ends fixed at rest, scaled limits ``|.| <= 1``, inner control points in
    their boxes (or the clearance ``>= need``)."""
    N, m, order = sc.N, sc.m, sc.order
    lbx, ubx = [], []
    cross = np.zeros((N + 1, m))
    if "boxes" in safety:
        lo, hi = safety["boxes"]
        klo, khi, cross = (x.copy() for x in safety["knots"])
    else:
        klo, khi = np.zeros((N + 1, m)), np.tile(safety["clearance"][2], (N + 1, 1))
    klo[0] = khi[0] = start_idx
    klo[-1] = khi[-1] = goal_idx
    lbx.append(klo.ravel()), ubx.append(khi.ravel())
    for r in range(order - 1):  # scaled speed (and acceleration): |.| <= 1, rest at the ends
        b = np.ones((N + 1, m))
        b[0] = b[-1] = 0.0
        vlo, vhi = -b, b.copy()
        if r == 0:  # a knot on a plane between touching boxes crosses it at some speed
            vlo[cross > 0], vhi[cross < 0] = CROSS_SPEED, -CROSS_SPEED
        lbx.append(vlo.ravel()), ubx.append(vhi.ravel())
    lbx.append(-np.ones(m * N)), ubx.append(np.ones(m * N))
    # interval lengths in T0 / N: the whole up to twice the input's, so a warm start whose
    # boxes leave too little time stays feasible (the next round chooses the boxes again); the
    # refiner keeps only faster motions
    lbx.append(np.full(N, 1e-6)), ubx.append(np.full(N, 2.0 * N))
    ndyn = m * N * order
    lbg, ubg = [np.zeros(ndyn)], [np.zeros(ndyn)]
    if "boxes" in safety:
        for _ in range(order - 1):
            lbg.append(lo.ravel()), ubg.append(hi.ravel())
    else:
        n = 2 * N - 1
        lbg.append(np.full(n, safety["clearance"][1])), ubg.append(np.full(n, np.inf))
    if order == 3:
        lbg.append(-np.ones(m * N)), ubg.append(np.ones(m * N))
    free = np.where(sc.same(), 0.0, np.inf)  # equal lengths within a segment
    lbg.append(-free), ubg.append(free)
    return tuple(np.concatenate(x) for x in (lbx, ubx, lbg, ubg))


def solve(sc: Scaled, start_idx: np.ndarray, goal_idx: np.ndarray, warm: dict, safety: dict,
          ipopt: dict, cache: dict | None = None) -> Solution:
    """Solve the NLP. ``warm``: ``X, V, (A), U`` scaled arrays ``(N + 1 | N, m)`` and ``T``;
    ``safety``: ``{"boxes": (lo, hi)}`` per-interval regions, or ``{"clearance": (sdf, need,
    upper)}``; ``ipopt``: IPOPT options; ``cache``: keeps the solver between calls."""
    N, m, order = sc.N, sc.m, sc.order
    t0 = time.perf_counter()
    cache = {} if cache is None else cache
    field = id(safety["clearance"][0]) if "clearance" in safety else None
    lim = sc.limits
    key = ("solver", N, m, order, sc.h, lim.vmax, lim.amax, lim.jmax, field, repr(sorted(ipopt.items())))
    if key not in cache:
        for old in [k for k in cache if isinstance(k, tuple)][:-3]:  # a few solvers at most
            del cache[old]
        cache[key] = _solver(sc, safety, ipopt)
    solver = cache[key]
    build = time.perf_counter() - t0
    lbx, ubx, lbg, ubg = _bounds(sc, start_idx, goal_idx, safety)
    keys = ("X", "V", "U") if order == 2 else ("X", "V", "A", "U")
    x0 = np.concatenate([np.asarray(warm[k], dtype=float).ravel() for k in keys]
                        + [sc.scaled_times(warm["dt"])])
    res = solver(x0=x0, p=sc.T0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    stats = solver.stats()
    info = {"build_seconds": build, "solve_seconds": time.perf_counter() - t0 - build,
            "solver_status": stats.get("return_status", "unknown"),
            "solver_success": bool(stats.get("success", False)),
            "solver_iterations": int(stats.get("iter_count", -1))}
    wv = np.asarray(res["x"]).ravel()
    Un = wv[m * (N + 1) * order : -N].reshape(N, m)  # vec of an m x N matrix: interval-major
    Tn = wv[-N:]
    if not np.all(np.isfinite(Tn)):
        return Solution(None, math.nan, info)
    return Solution(Un * sc.umax, sc.interval_times(Tn), info)
