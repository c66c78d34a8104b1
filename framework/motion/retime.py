"""Optimal re-timing of a motion's curve under the drive limits (docs/dynamics.md, section 4c).

A motion (a piece with ``duration`` and ``at(t) -> (pos, vel, acc)``, e.g. the FIR-filtered
``FirPiece``) also defines its curve exactly: the positions ``q(tau)`` with the derivatives
``q'(tau)`` and ``q''(tau)`` that are its own speeds and accelerations. TOPP-RA then finds the
fastest rest-to-rest law ``tau(t)`` along that very curve under ``vmax`` and ``amax``
(``retime_curve``): no spline is fitted through samples, so the curve cannot overshoot them.
Under ``jmax`` the re-timed motion is passed through one more moving average of width
``b = amax / jmax`` (``JerkFiltered``): speeds and accelerations are averages, so they stay
within the limits, and the jerk is ``(a(t) - a(t - b)) / b``; where that breaks ``jmax``
the width is doubled, which bounds it by ``2 amax / b = jmax``.

TOPP-RA holds the limits at its grid points; between them the motion is measured on a dense
sampling: where an interval exceeds them the path speed is capped there and TOPP-RA runs
again, and what is left is a uniform slow-down (``slow_down``). Callers check the sampled
schedule and safety again (optimisers/fir/), and keep the input's motion when anything
fails.
"""

from __future__ import annotations

import numpy as np

from framework.base.errors import TripodError
from framework.model.drives import DriveLimits
from framework.motion.fir_filter import FirPiece
from framework.motion.reachability import parameterize, toppra_speeds
from framework.motion.sampling import assemble_arrays
from framework.motion.topp import CHECK_PER_INTERVAL, SmoothPiece

#: even TOPP-RA grid steps besides the curve's own breakpoints
N_GRID = 3000
#: a curve breakpoint enters TOPP-RA's grid twice, this far apart (relative to the duration),
#: so the constraints hold on both sides of a jump of ``q''``
SIDE = 1e-5
#: grid intervals over a limit by more than this get their path speeds capped (``retime_curve``)
CAP_TOL = 1e-3
CAP_ROUNDS = 3
#: offsets (relative to the duration) of the grid points beside a point where the curve rests
REST_STEPS = np.geomspace(1e-2, 1e-7, 11)
#: samples per second of the schedule on which the limits are checked (rows and `tripod plan`)
SCHEDULE_RATE = 1000.0
#: points per TOPP-RA interval where the jerk of ``amax / jmax``'s window is read
JERK_PER_INTERVAL = 4
#: points per TOPP-RA interval where ``_excess`` measures the limits, and in the intervals much
#: shorter than the median (beside a point where the curve rests) ``CHECK_PER_INTERVAL``; the
#: schedule's own check, ``limits_ratio`` at ``SCHEDULE_RATE``, has the last word
EXCESS_PER_INTERVAL = 4
SHORT_INTERVAL = 0.1
#: time step (seconds) of the quadrature behind ``JerkFiltered``'s positions
QUAD_DT = 2.5e-4


class CurvePath:
    """A piece's curve as a TOPP-RA geometric path: ``q(tau)``, ``q'(tau)``, ``q''(tau)``
    for ``tau`` in ``[0, duration]`` (toppra's path interface, by duck typing)."""

    def __init__(self, piece) -> None:
        self.piece = piece
        self.dof = int(np.asarray(piece.at(np.zeros(1))[0]).shape[1])
        self.path_interval = np.array([0.0, float(piece.duration)])
        self.waypoints = None

    def __call__(self, s, order: int = 0) -> np.ndarray:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if order > 2:
            raise TripodError(f"curve path: derivative of order {order} is not available")
        return np.asarray(self.piece.at(s)[order])


class RetimedPiece(SmoothPiece):
    """The curve of ``path`` run with TOPP-RA's law: path speeds ``sd`` at ``grid``, constant
    path acceleration between grid points, slowed by ``k >= 1``. A ``SmoothPiece``: the
    schedule's sample-by-sample re-check (``framework.motion.sampling.assemble``) may slow
    it further."""

    def __init__(self, path: CurvePath, grid: np.ndarray, sd: np.ndarray, limits: DriveLimits) -> None:  # noqa: D107
        self.limits, self.path, self.grid = limits, path, np.asarray(grid, float)
        self.sd = np.maximum(np.asarray(sd, float), 0.0)
        ds = np.diff(self.grid)
        self.u = (self.sd[1:] ** 2 - self.sd[:-1] ** 2) / (2 * ds)
        self.t_grid = np.concatenate([[0.0], np.cumsum(2 * ds / (self.sd[:-1] + self.sd[1:]))])
        self.first, self.last = path(self.grid[:1])[0], path(self.grid[-1:])[0]
        self.traj, self.T0, self.k = self, float(self.t_grid[-1]), 1.0
        self.duration = self.T0

    def law(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Curve parameter ``s``, path speed and path acceleration at TOPP-RA times ``tau``."""
        tau = np.clip(np.asarray(tau, float), 0.0, self.T0)
        i = np.clip(np.searchsorted(self.t_grid, tau, side="right") - 1, 0, len(self.u) - 1)
        d = tau - self.t_grid[i]
        sd = np.maximum(self.sd[i] + self.u[i] * d, 0.0)
        s = np.minimum(self.grid[i] + self.sd[i] * d + 0.5 * self.u[i] * d * d, self.grid[i + 1])
        return s, sd, self.u[i]

    def param(self, t: np.ndarray) -> np.ndarray:
        """The curve parameter at the motion's times ``t``."""
        return self.law(np.asarray(t, float) / self.k)[0]

    def time_of(self, s: np.ndarray) -> np.ndarray:
        """The motion's times at curve parameters ``s`` (the law inverted on a dense table)."""
        t = self.dense_times()
        return np.interp(np.asarray(s, float), self.param(t), t)

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, sd, u = self.law(np.asarray(t, float) / self.k)
        q, d1, d2 = self.path.piece.at(s)[:3]
        k = self.k
        return q, d1 * (sd / k)[:, None], (d1 * u[:, None] + d2 * (sd * sd)[:, None]) / (k * k)

    def excess_times(self) -> np.ndarray:
        """``dense_times`` with ``EXCESS_PER_INTERVAL`` times per interval, and
        ``CHECK_PER_INTERVAL`` in the intervals shorter than ``SHORT_INTERVAL`` times the
        median (where the curve comes to rest)."""
        dt = np.diff(self.t_grid)
        count = np.where(dt < SHORT_INTERVAL * np.median(dt), CHECK_PER_INTERVAL, EXCESS_PER_INTERVAL)
        eps = 1e-9 * max(self.T0, 1e-300)
        t = np.concatenate([_spread(self.t_grid, count), self.t_grid[1:] - eps, self.t_grid[-1:]])
        return np.unique(np.clip(t, 0, self.T0)) * self.k

    def dense_times(self, per_interval: int = CHECK_PER_INTERVAL) -> np.ndarray:
        """``per_interval`` times in every TOPP-RA interval and just inside both of its ends."""
        w = np.linspace(0.0, 1.0, per_interval + 1)[None, :]
        t = self.t_grid[:-1, None] + w * np.diff(self.t_grid)[:, None]
        eps = 1e-9 * max(self.T0, 1e-300)
        return np.unique(np.clip(np.concatenate([t.ravel(), self.t_grid[1:] - eps]), 0, self.T0)) * self.k


def _spread(t_grid: np.ndarray, count: np.ndarray) -> np.ndarray:
    """``count[i]`` even times in each interval ``[t_i, t_{i+1})`` of ``t_grid``."""
    dt = np.diff(t_grid)
    i = np.repeat(np.arange(len(dt)), count)
    start = np.repeat(np.cumsum(count) - count, count)
    return t_grid[i] + (np.arange(len(i)) - start) / np.repeat(count, count) * dt[i]


def _grid(piece, n_grid: int) -> np.ndarray:
    """TOPP-RA's grid along ``[0, duration]``: ``n_grid`` even steps and each breakpoint of
    the curve (``piece.breakpoints()`` when it has them) on both of its sides; around an
    inner breakpoint where the curve is at rest (a corner it stops at), ``REST_STEPS`` more
    on either side, geometrically closer, so that the path speed TOPP-RA allows there
    (unbounded by ``vmax`` where ``q' = 0``) is bounded by the grid points beside it."""
    T = float(piece.duration)
    g = [np.linspace(0.0, T, max(int(n_grid), 2) + 1)]
    if hasattr(piece, "breakpoints"):
        bp = np.asarray(piece.breakpoints(), float)
        g += [bp - SIDE * T, bp]
        inner = bp[(bp > 0) & (bp < T)]
        rest = inner[np.abs(piece.at(inner)[1]).max(axis=1) <= 1e-12 * max(T, 1.0)] if len(inner) else inner
        g += [rest[:, None] + sign * T * REST_STEPS[None, :] for sign in (-1.0, 1.0)]
    grid = np.unique(np.clip(np.concatenate([x.ravel() for x in g]), 0.0, T))
    return grid[np.concatenate([[True], np.diff(grid) > 0.5 * SIDE * T * 1e-3])]


def _solve(path: CurvePath, grid: np.ndarray, limits: DriveLimits, xmax: np.ndarray | None = None,
           toppra: bool = False) -> RetimedPiece:
    """TOPP-RA's fastest law on ``grid`` (path speeds at the grid points), with the squared
    path speed at most ``xmax`` per grid point when given: solved in closed form
    (``framework.motion.reachability``), or by the toppra library when ``toppra``."""
    if toppra:
        return RetimedPiece(path, grid, toppra_speeds(path, grid, limits.vmax, limits.amax, xmax), limits)
    _, d1, d2 = path.piece.at(grid)[:3]
    return RetimedPiece(path, grid, parameterize(d1, d2, grid, limits.vmax, limits.amax, xmax), limits)


def _excess(piece: RetimedPiece) -> tuple[float, np.ndarray]:
    """The slow-down factor (``>= 1``) that brings the dense sampling within the limits, and
    per grid interval the largest factor its samples need."""
    t = piece.excess_times()
    _, v, a = piece.at(t)
    lim = piece.limits
    over = np.maximum(np.abs(v).max(axis=1) / lim.vmax, np.sqrt(np.abs(a).max(axis=1) / lim.amax))
    i = np.clip(np.searchsorted(piece.t_grid, t / piece.k, side="right") - 1, 0, len(piece.u) - 1)
    per = np.ones(len(piece.u))
    np.maximum.at(per, i, over)
    return max(1.0, float(over.max())), per


def retime_curve(piece, limits: DriveLimits, n_grid: int = N_GRID, rounds: int = CAP_ROUNDS) -> RetimedPiece:
    """The time-optimal rest-to-rest motion under ``vmax`` and ``amax`` along the curve of
    ``piece`` (TOPP-RA on ``CurvePath``). Where the dense samples of a grid interval exceed a
    limit by more than ``CAP_TOL``, the squared path speed at both its grid points is capped
    below what it was, by the square of the excess, and TOPP-RA runs again (at most
    ``rounds`` times; this matters beside a point where the curve rests, where ``vmax`` does
    not bound the path speed); then the motion is slowed down uniformly by what is left."""
    if limits.amax is None:
        raise TripodError("re-timing a curve needs drives.amax (without it the paper's model applies)")
    path, grid = CurvePath(piece), _grid(piece, n_grid)
    out, xmax = _solve(path, grid, limits), None
    for _ in range(rounds):
        k, per = _excess(out)
        if k <= 1 + CAP_TOL:
            break
        need = np.ones(len(grid))
        np.maximum.at(need, np.arange(len(per)), per)
        np.maximum.at(need, np.arange(1, len(per) + 1), per)
        x = np.where(need > 1 + CAP_TOL, out.sd ** 2 / need ** 2, np.inf)
        xmax = x if xmax is None else np.minimum(xmax, x)
        out = _solve(path, grid, limits, xmax)
    out.slow_down(_excess(out)[0])
    return out


class JerkFiltered:
    """``inner`` (at rest before 0 and after its end) averaged over a moving window of ``b``
    seconds: duration ``inner.duration + b``; speed, acceleration and jerk are differences of
    the inner position, speed and acceleration across the window, divided by ``b``; the
    position is the window's mean, by Hermite quadrature of the inner motion (``QUAD_DT``)."""

    def __init__(self, inner, b: float, like: JerkFiltered | None = None) -> None:
        self.inner, self.b = inner, float(b)
        self.duration = float(inner.duration) + self.b
        if like is not None and like.inner is inner and float(like.tq[-1]) == float(inner.duration):
            self.tq, self.q, self.v, self.cum = like.tq, like.q, like.v, like.cum  # the same quadrature
            self.first, self.last = self.q[0], self.q[-1]
            return
        T = float(inner.duration)
        self.tq = np.linspace(0.0, T, max(2, int(np.ceil(T / QUAD_DT)) + 1))
        self.q, self.v = inner.at(self.tq)[:2]
        h = np.diff(self.tq)[:, None]
        part = h * (self.q[:-1] + self.q[1:]) / 2 + h * h * (self.v[:-1] - self.v[1:]) / 12  # exact for cubics
        self.cum = np.vstack([np.zeros((1, self.q.shape[1])), np.cumsum(part, axis=0)])
        self.first, self.last = self.q[0], self.q[-1]

    def _inner(self, x: np.ndarray) -> tuple[np.ndarray, ...]:
        """Inner position, speed, acceleration at ``x`` (at rest outside ``[0, T]``) and the
        integral of the inner position from 0 to ``x``."""
        T = float(self.inner.duration)
        xc = np.clip(x, 0.0, T)
        q, v, a = self.inner.at(xc)[:3]
        out = ((x < 0) | (x > T))[:, None]
        v, a = np.where(out, 0.0, v), np.where(out, 0.0, a)
        i = np.clip(np.searchsorted(self.tq, xc, side="right") - 1, 0, len(self.tq) - 2)
        h = (xc - self.tq[i])[:, None]
        integral = self.cum[i] + h * (self.q[i] + q) / 2 + h * h * (self.v[i] - v) / 12
        integral += np.minimum(x, 0.0)[:, None] * self.first + np.maximum(x - T, 0.0)[:, None] * self.last
        return q, v, a, integral

    def at(self, t: np.ndarray, jerk: bool = False):
        t = np.clip(np.asarray(t, float), 0.0, self.duration)
        n, b = len(t), self.b
        q, v, a, integral = (x[:n] - x[n:] for x in self._inner(np.concatenate([t, t - b])))
        pos, vel, acc, jrk = integral / b, q / b, v / b, a / b
        return (pos, vel, acc, jrk) if jerk else (pos, vel, acc)

    def slow_down(self, factor: float) -> None:
        """Run ``factor`` times slower: the inner motion and the window both stretched."""
        self.inner.slow_down(factor)
        self.__init__(self.inner, self.b * float(factor))


def _jerk_peak(piece: JerkFiltered) -> float:
    """Largest ``|jerk|`` on the inner motion's dense times and those shifted by the window."""
    t = piece.inner.dense_times(JERK_PER_INTERVAL)
    return float(np.abs(piece.at(np.concatenate([t, t + piece.b]), jerk=True)[3]).max())


def retimed_motion(piece, limits: DriveLimits, n_grid: int = N_GRID):
    """The re-timed motion of ``piece``'s curve: ``retime_curve`` without ``jmax``; with it,
    the curve of the first box alone (a ``FirPiece`` of two boxes) re-timed and then
    averaged over ``amax / jmax``, or twice that where the jerk breaks ``jmax``."""
    if limits.jmax is None:
        return retime_curve(piece, limits, n_grid)
    boxes = tuple(getattr(piece, "boxes", ()))
    inner = FirPiece(piece.points, piece.times, boxes[:1]) if len(boxes) > 1 else piece
    rp = retime_curve(inner, limits, n_grid)
    out = JerkFiltered(rp, limits.amax / limits.jmax)
    if _jerk_peak(out) > limits.jmax:
        out = JerkFiltered(rp, 2 * limits.amax / limits.jmax * (1 + 1e-12), like=out)
    return out


def limits_ratio(piece, first: np.ndarray, last: np.ndarray, limits: DriveLimits,
                 rate: float = SCHEDULE_RATE, tries: int = 4) -> dict:
    """Largest ``|v| / vmax``, ``|a| / amax`` (and ``|j| / jmax``) on the schedule of
    ``piece`` alone at ``rate`` Hz, after slowing it down (``slow_down``) by the excess,
    at most ``tries`` times: what `schedule_for` will write for a motion of this one piece."""
    out: dict = {}
    for _ in range(tries):
        _, _, vel, acc, jrk = assemble_arrays([piece], first, last, rate, True, limits)
        out = {"v": float(np.abs(vel).max()) / limits.vmax, "a": float(np.abs(acc).max()) / limits.amax}
        if jrk is not None:
            out["j"] = float(np.abs(jrk).max()) / limits.jmax
        over = max(out["v"], np.sqrt(out["a"]), np.cbrt(out.get("j", 0.0)))
        if over <= 1.0:
            break
        piece.slow_down(over * (1 + 1e-10))
    return out
