"""Trajectories from moving-average (FIR) filters of a raw velocity schedule (docs/dynamics.md,
"FIR-filtered motion").

A polyline ``q_0 .. q_n`` is first run *raw*: segment ``k`` at Chebyshev speed ``sigma_k``
(its leading drive at ``sigma_k``), so every drive's raw velocity ``w_j(t)`` is piecewise
constant and jumps at the vertices. Each drive's velocity is then passed through the same
cascade of moving averages (boxes) of widths ``b_1 = v_c / amax`` and, with a jerk limit,
``b_2`` (``amax / jmax`` or twice that):

- the filtered velocity is an average of raw velocities, so ``|v_j| <= max sigma <= v_c <= vmax``;
- the filtered acceleration of one box is ``(w_j(t) - w_j(t - b_1)) / b_1``, and a second box
  averages it: ``|a_j| <= amax`` whenever ``|w_j(t) - w_j(t - b_1)| <= v_c`` for all ``t``
  (``reversal_speeds`` lowers the speeds of the segments where a drive would reverse too fast);
- with two boxes the jerk is piecewise constant and is checked exactly at its breakpoints;
- the motion starts at ``q_0`` and ends at ``q_n`` at rest, ``sum(b)`` after the raw schedule
  ends: a straight path run at ``sigma = vmax`` takes ``S / vmax + vmax / amax (+ amax / jmax)``,
  the time-optimal rest-to-rest profile (the filtered profile *is* the trapezoid / double-S).

The filtered position at ``t`` is a weighted average (non-negative weights) of the raw
positions over ``[t - sum(b), t]``: it stays in their convex hull, close to the polyline, and
closer the lower the speeds there. Everything is in closed form (truncated powers).
"""

from __future__ import annotations

import math

import numpy as np

from framework.model.drives import DriveLimits


def _tpow(x: np.ndarray, p: int) -> np.ndarray:
    """The truncated power ``max(x, 0)^p / p!`` (``p = 0``: the unit step, 1 at ``x >= 0``)."""
    if p == 0:
        return (x >= 0).astype(float)
    return np.maximum(x, 0.0) ** p / math.factorial(p)


def box_response(s: np.ndarray, boxes: tuple[float, ...], order: int) -> np.ndarray:
    """``order``-th integral of the cascade's impulse response at ``s`` (0 <= s <= sum(boxes)):
    order ``r + 1`` (``r`` boxes) is the position response to a unit velocity step, ``r`` the
    velocity, ``r - 1`` the acceleration, ``r - 2`` the jerk:
    ``sum over subsets S of (-1)^|S| (s - b_S)_+^order / order! / prod(b)``."""
    r = len(boxes)
    out = np.zeros_like(s, dtype=float)
    for mask in range(1 << r):
        shift = sum(b for i, b in enumerate(boxes) if mask >> i & 1)
        sign = -1.0 if bin(mask).count("1") % 2 else 1.0
        out += sign * _tpow(s - shift, order)
    return out / math.prod(boxes)


class FirPiece:
    """The filtered motion of a raw schedule: ``duration`` and ``at(t) -> (pos, vel, acc)``.

    ``points (n + 1, m)`` are the polyline's vertices, ``times (n + 1,)`` the raw schedule's
    times at them (increasing, from 0) and ``boxes`` the filter widths (seconds).
    """

    def __init__(self, points: np.ndarray, times: np.ndarray, boxes: tuple[float, ...]) -> None:
        self.points = np.asarray(points, dtype=float)
        self.times = np.asarray(times, dtype=float)
        self.boxes = tuple(float(b) for b in boxes)
        self.span = float(sum(self.boxes))
        self.duration = float(self.times[-1]) + self.span
        w = np.diff(self.points, axis=0) / np.diff(self.times)[:, None]  # raw velocities
        m = self.points.shape[1]
        self.w = np.vstack([np.zeros((1, m)), w, np.zeros((1, m))])  # w[k] on (t_{k-1}, t_k)
        self.jumps = np.diff(self.w, axis=0)  # jump k at times[k]
        self._G = self._table()

    def _table(self) -> np.ndarray:
        """``G (n + 2, m, r + 2)`` per vertex (and one row for after the end): the ``k``-th
        integral from 0 of the raw position minus ``points[0]`` at the vertex time in column
        ``k = 0 .. r`` (``r`` boxes; column 0 the position) and in column ``r + 1`` the raw
        velocity of the segment that starts there. On segment ``i`` each integral is the
        polynomial whose Taylor coefficients at ``t_i`` are the lower integrals and the
        velocity."""
        r = len(self.boxes)
        dt = np.diff(self.times)[:, None]
        w = self.w[1:-1]
        cols = [self.points - self.points[0]]
        for k in range(1, r + 1):
            inc = w * dt ** (k + 1) / math.factorial(k + 1)
            for j in range(1, k + 1):
                inc = inc + cols[k - j][:-1] * dt**j / math.factorial(j)
            cols.append(np.vstack([np.zeros((1, inc.shape[1])), np.cumsum(inc, axis=0)]))
        G = np.stack(cols + [self.w[1:]], axis=2)  # w[n + 1] = 0: at rest after the end
        return np.concatenate([G, G[-1:]], axis=0)

    def _integral(self, x: np.ndarray, orders: tuple[int, ...]) -> list[np.ndarray]:
        """The raw motion's ``k``-th integrals ``(len(x), m)`` at raw times ``x`` for each
        ``k`` of ``orders`` (``-1``: the raw velocity, right-continuous; all 0 at rest before
        the start)."""
        r = len(self.boxes)
        xc = np.maximum(x, 0.0)  # before the start: the integrals are 0 at t = 0
        i = np.clip(np.searchsorted(self.times, xc, side="right") - 1, 0, len(self.times) - 1)
        d = (xc - self.times[i])[:, None]
        G = np.take(self._G, i, axis=0)  # (n, m, r + 2)
        D = [np.ones_like(d)]
        for j in range(1, r + 2):
            D.append(D[-1] * d / j)  # d^j / j!
        out = []
        for k in orders:
            if k < 0:
                out.append(np.where((x < 0)[:, None], 0.0, G[:, :, r + 1]))
                continue
            val = G[:, :, r + 1] * D[k + 1]
            for j in range(k + 1):
                val += G[:, :, k - j] * D[j]
            out.append(val)
        return out

    def at(self, t: np.ndarray, jerk: bool = False):
        """Positions, speeds and accelerations ``(n, m)`` at times ``t`` (and jerks when
        ``jerk``; two boxes only), in closed form: the filtered position is
        ``sum over subsets S of (-1)^|S| I_r(t - b_S) / prod(b)`` with ``I_r`` the ``r``-th
        integral of the raw position (``r`` boxes), and each derivative takes one integral
        less (the raw velocity after the position)."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        r = len(self.boxes)
        orders = (r, r - 1, r - 2) + ((r - 3,) if jerk and r >= 2 else ())
        total = [np.zeros((len(t), self.points.shape[1])) for _ in orders]
        for mask in range(1 << r):
            shift = sum(b for i, b in enumerate(self.boxes) if mask >> i & 1)
            odd = bin(mask).count("1") % 2
            for acc_k, v in zip(total, self._integral(t - shift, orders), strict=True):
                if odd:
                    acc_k -= v
                else:
                    acc_k += v
        scale = math.prod(self.boxes)
        pos, vel, acc = total[0] / scale + self.points[0], total[1] / scale, total[2] / scale
        if jerk:
            return pos, vel, acc, (total[3] / scale if len(orders) > 3 else np.zeros_like(pos))
        return pos, vel, acc

    def breakpoints(self) -> np.ndarray:
        """Times where the acceleration (two boxes) or the jerk changes slope or value: every
        raw vertex time shifted by every subset sum of the boxes."""
        shifts = [sum(b for i, b in enumerate(self.boxes) if mask >> i & 1) for mask in range(1 << len(self.boxes))]
        return np.unique(np.clip((self.times[:, None] + np.array(shifts)[None]).ravel(), 0.0, self.duration))

    def peaks(self) -> dict:
        """Largest ``|v|``, ``|a|`` and (two boxes) ``|jerk|`` over the whole motion, exact: the
        speed and acceleration are piecewise polynomial between ``breakpoints`` (linear or
        constant acceleration), so their extremes are at breakpoints; the jerk and one box's
        acceleration are constant between breakpoints, read at the midpoints; with two boxes the
        speed's inner extremes are where the (linear) acceleration crosses zero."""
        bp = self.breakpoints()
        mid = 0.5 * (bp[:-1] + bp[1:])
        pts = [bp, mid]
        if len(self.boxes) >= 2:  # the speed is quadratic between breakpoints: add where a = 0
            a = self.at(bp)[2]
            k, j = np.nonzero(a[:-1] * a[1:] < 0)
            pts.append(bp[k] - a[k, j] * (bp[k + 1] - bp[k]) / (a[k + 1, j] - a[k, j]))
        pts = np.concatenate(pts)
        _, v, a, jk = self.at(pts, jerk=True)
        n = len(bp)
        out = {"v": float(np.abs(v).max()), "a": float(np.abs(a[n : 2 * n - 1] if len(self.boxes) == 1 else a).max())}
        out["j"] = float(np.abs(jk[n : 2 * n - 1]).max()) if len(self.boxes) >= 2 else math.inf
        return out


def cruise_speed(chebyshev_length: float, limits: DriveLimits) -> float:
    """``v_c``: ``vmax``, or the triangle's peak ``sqrt(S amax)`` for a path too short to reach it."""
    v = limits.vmax
    if limits.amax is not None:
        v = min(v, math.sqrt(chebyshev_length * limits.amax))
    return v * (1 - 1e-12)  # strictly inside the limits after rounding


def raw_times(cheb: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Raw schedule times at the vertices: segment ``k`` takes ``cheb_k / sigma_k``."""
    return np.concatenate([[0.0], np.cumsum(cheb / sigma)])


def reversal_speeds(u: np.ndarray, cheb: np.ndarray, sigma: np.ndarray, b1: float, v_c: float) -> np.ndarray:
    """Speeds ``<= sigma`` such that ``|w_j(t) - w_j(t - b1)| <= v_c`` for every drive and time.

    ``u (n, m)`` are the segments' Chebyshev-unit directions (``max_j |u_kj| = 1``), so
    ``w_j = sigma_k u_kj`` on segment ``k``. Two raw velocities of one sign differ by at most
    ``v_c``; for every pair of segments ``(k, k')`` that are ``b1`` apart at some time and
    where a drive reverses, ``sigma_k |u_kj| + sigma_k' |u_k'j| <= v_c`` is enforced by
    lowering both to ``v_c / (|u_kj| + |u_k'j|)``. Speeds only decrease and take finitely many
    values, so the loop ends."""
    sigma = sigma.copy()
    for _ in range(10 * len(sigma) + 10):
        t = raw_times(cheb, sigma)
        # segment k shifted by b1 overlaps segments first[k] .. last[k]
        first = np.searchsorted(t, t[:-1] + b1, side="right") - 1
        last = np.searchsorted(t, t[1:] + b1, side="left") - 1
        span = int((last - first).max(initial=-1)) + 1
        changed = False
        for o in range(span):
            k = np.flatnonzero(first + o <= np.minimum(last, len(sigma) - 1))
            k2 = first[k] + o
            keep = k2 >= 0
            k, k2 = k[keep], k2[keep]
            a, b = u[k], u[k2]
            rev = (a * b) < 0
            need = np.where(rev, sigma[k, None] * np.abs(a) + sigma[k2, None] * np.abs(b), 0.0).max(axis=1)
            bad = need > v_c * (1 + 1e-12)
            if bad.any():
                cap = v_c / np.where(rev[bad], np.abs(a[bad]) + np.abs(b[bad]), 0.0).max(axis=1)
                np.minimum.at(sigma, k[bad], cap)
                np.minimum.at(sigma, k2[bad], cap)
                changed = True
        if not changed:
            return sigma
    return sigma


def fir_motion(points: np.ndarray, sigma: np.ndarray, limits: DriveLimits) -> FirPiece:
    """The filtered motion along ``points`` with raw Chebyshev speeds ``sigma`` (one per
    segment, at most the cruise speed): speeds lowered where drives reverse
    (``reversal_speeds``), boxes ``v_c / amax`` and, with ``jmax``, ``amax / jmax`` (doubled
    when the exact jerk check fails; a jerk of one box's acceleration changing by at most
    ``2 amax`` over the second box is then at most ``jmax``)."""
    P = np.asarray(points, dtype=float)
    d = np.diff(P, axis=0)
    cheb = np.abs(d).max(axis=1)
    v_c = cruise_speed(float(cheb.sum()), limits)
    b1 = v_c / limits.amax
    sigma = reversal_speeds(d / cheb[:, None], cheb, np.minimum(sigma, v_c), b1, v_c)
    times = raw_times(cheb, sigma)
    if limits.jmax is None:
        return FirPiece(P, times, (b1,))
    b2 = limits.amax / limits.jmax * (1 + 1e-12)
    piece = FirPiece(P, times, (b1, b2))
    if piece.peaks()["j"] > limits.jmax:
        piece = FirPiece(P, times, (b1, 2 * b2 * (1 + 1e-12)))
    return piece
