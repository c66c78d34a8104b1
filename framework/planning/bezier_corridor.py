"""Time-optimal Bezier curves in a box corridor under velocity and acceleration limits.

Drake's ``AddNonlinearDerivativeBounds`` bounds d^N r(s)/ds^N / h^N: that is non-convex in
the time scaling h, and Drake adds it to the restriction as a nonlinear constraint (a
nonlinear solver, local answers) and only a surrogate (h0^(N-1) h with h0 = 1) to the
relaxation. With the time ``h_i`` of every piece fixed, the same constraints are linear in
the control points, so this module solves that linear programme (HiGHS through scipy) and
searches the times outside it (docs/gcs.md):

- piece ``i`` is an order-n Bezier curve with control points ``P_i0..P_in`` in box ``seq[i]``
  (shrunk by a margin), its join point in the join region of its two boxes;
- the curve starts and ends at rest, is C1 across pieces (the velocity is continuous);
- velocity: n (P_i,k+1 - P_ik) in [-v h_i, v h_i]; acceleration: n (n - 1) (P_i,k+2 - 2 P_i,k+1
  + P_ik) in [-a h_i^2, a h_i^2] per drive. A Bezier curve lies in the convex hull of its
  control points and so do its derivatives (of their own control points), so the bounds hold
  along the whole curve and the curve stays in its box: the duration sum(h_i) is exact and
  the trajectory is safe by construction;
- times: a bisection on a common scale of the pieces' times (feasibility is monotone in it:
  a slower copy of a feasible curve is feasible), then coordinate descent on single pieces'
  times (each step one linear programme; a local search, not a certificate of optimality).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import sparse
from scipy.optimize import Bounds, LinearConstraint, milp

from framework.planning.gcs_programs import join_region
from framework.space.boxes import Boxes


@dataclass
class Corridor:
    """Pieces along the box sequence ``seq`` (a box may hold several consecutive pieces)."""

    boxes: Boxes
    seq: list[int]
    start: np.ndarray
    goal: np.ndarray
    order: int = 3
    margin: float = 1e-6
    #: joins between boxes that only touch (``corridor_cross.crossings``: piece, direction,
    #: sign), crossed at ``cross_speed`` (index units per second) or more along each direction
    cross: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=np.int64))
    cross_speed: float = 0.0

    @property
    def m(self) -> int:
        return self.boxes.lo.shape[1]

    def var(self, i, k, d=None):
        """Index of coordinate ``d`` (all when None) of control point ``k`` of piece ``i``."""
        base = (np.asarray(i) * (self.order + 1) + np.asarray(k)) * self.m
        return base[..., None] + np.arange(self.m) if d is None else base + d

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        n, m, N = self.order, self.m, len(self.seq)
        lo = np.empty((N, n + 1, m))
        hi = np.empty((N, n + 1, m))
        for i, b in enumerate(self.seq):
            lo[i], hi[i] = self.boxes.region(b, self.margin)
        for i in range(N - 1):  # on the planes of boxes that only touch, in both shrunk regions else
            if self.seq[i] != self.seq[i + 1]:
                lo[i, n], hi[i, n] = join_region(self.boxes, self.seq[i], self.seq[i + 1], self.margin)
            lo[i + 1, 0], hi[i + 1, 0] = lo[i, n], hi[i, n]
        for i, k, p in ((0, 0, self.start), (0, 1, self.start), (N - 1, n, self.goal), (N - 1, n - 1, self.goal)):
            lo[i, k] = hi[i, k] = p
        return lo.ravel(), hi.ravel()


@dataclass
class LPResult:
    ctrl: np.ndarray | None
    h: np.ndarray
    solves: int = 0
    info: dict = field(default_factory=dict)


def _rows(pairs: list[tuple[np.ndarray, float]], n_rows: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """COO triplets of rows that are sums of ``coef * x[col]``; ``cols`` arrays are (n_rows,)."""
    r = np.concatenate([np.arange(n_rows)] * len(pairs))
    c = np.concatenate([np.asarray(col).ravel() for col, _ in pairs])
    v = np.concatenate([np.full(n_rows, coef) for _, coef in pairs])
    return r, c, v


def difference_rows(cor: Corridor, k_order: int) -> sparse.csr_matrix:
    """Rows of the k-th forward differences of every piece's control points, per drive."""
    n, m, N = cor.order, cor.m, len(cor.seq)
    coefs = {1: (-1.0, 1.0), 2: (1.0, -2.0, 1.0)}[k_order]
    i, k, d = np.meshgrid(np.arange(N), np.arange(n + 1 - k_order), np.arange(m), indexing="ij")
    rows = i.size
    pairs = [(cor.var(i, k + s, d), c) for s, c in enumerate(coefs)]
    r, c, v = _rows(pairs, rows)
    return sparse.csr_matrix((v, (r, c)), shape=(rows, N * (n + 1) * m))


def feasible(cor: Corridor, h: np.ndarray, vmax: float, amax: float) -> np.ndarray | None:
    """Control points ``(N, n + 1, m)`` of a curve with piece times ``h`` within the limits,
    or None when there is none (one linear programme)."""
    n, m, N = cor.order, cor.m, len(cor.seq)
    nv = N * (n + 1) * m
    D1, D2 = difference_rows(cor, 1), difference_rows(cor, 2)
    hv = np.repeat(h, n * m)
    ha = np.repeat(h, (n - 1) * m)
    cons = [LinearConstraint(D1 * n, -vmax * hv, vmax * hv)]
    if n >= 2:
        cons.append(LinearConstraint(D2 * (n * (n - 1)), -amax * ha**2, amax * ha**2))
    if N > 1:  # C1: (P_in - P_i,n-1) / h_i = (P_i+1,1 - P_i+1,0) / h_i+1
        i, d = np.meshgrid(np.arange(N - 1), np.arange(m), indexing="ij")
        hi_, hj = h[i].ravel(), h[i + 1].ravel()
        rows = i.size
        r = np.tile(np.arange(rows), 4)
        c = np.concatenate([cor.var(i, n, d).ravel(), cor.var(i, n - 1, d).ravel(),
                            cor.var(i + 1, 1, d).ravel(), cor.var(i + 1, 0, d).ravel()])
        v = np.concatenate([1 / hi_, -1 / hi_, -1 / hj, 1 / hj])
        cons.append(LinearConstraint(sparse.csr_matrix((v, (r, c)), shape=(rows, nv)), 0.0, 0.0))
        # the join point is one point: P_in = P_i+1,0
        r = np.tile(np.arange(rows), 2)
        c = np.concatenate([cor.var(i, n, d).ravel(), cor.var(i + 1, 0, d).ravel()])
        v = np.concatenate([np.ones(rows), -np.ones(rows)])
        cons.append(LinearConstraint(sparse.csr_matrix((v, (r, c)), shape=(rows, nv)), 0.0, 0.0))
    if len(cor.cross):  # sign * n (P_in - P_i,n-1)_d >= cross_speed * h_i
        i, d, sg = cor.cross.T
        rows = len(i)
        r = np.tile(np.arange(rows), 2)
        c = np.concatenate([cor.var(i, n, d), cor.var(i, n - 1, d)])
        cons.append(LinearConstraint(sparse.csr_matrix((np.concatenate([sg * n, -sg * n]).astype(float), (r, c)),
                                                       shape=(rows, nv)), cor.cross_speed * h[i], np.inf))
    lo, hi = cor.bounds()
    if np.any(lo > hi + 1e-12):
        return None
    res = milp(np.zeros(nv), constraints=cons, bounds=Bounds(lo, np.maximum(hi, lo)))
    if res.status != 0 or res.x is None:
        return None
    return res.x.reshape(N, n + 1, m)


def bisect(cor: Corridor, w: np.ndarray, vmax: float, amax: float, tol: float,
            counter: list[int], hi_scale: float = 1.0) -> tuple[float, np.ndarray | None]:
    """Smallest scale s (relative ``tol``) with times ``s w`` feasible, and its curve."""
    hi, best = hi_scale, None
    for _ in range(40):
        counter[0] += 1
        best = feasible(cor, hi * w, vmax, amax)
        if best is not None:
            break
        hi *= 2.0
    if best is None:
        return np.inf, None
    return _narrow(cor, w, vmax, amax, tol, counter, hi / 2.0 if hi > hi_scale else 0.0, hi, best)


def _narrow(cor: Corridor, w: np.ndarray, vmax: float, amax: float, tol: float, counter: list[int],
            lo: float, hi: float, best: np.ndarray) -> tuple[float, np.ndarray]:
    """Bisection of the scale between an infeasible ``lo`` and a feasible ``hi`` (its curve
    ``best``) down to relative ``tol``: the feasible end and its curve."""
    while hi - lo > tol * hi:
        mid = 0.5 * (lo + hi)
        counter[0] += 1
        c = feasible(cor, mid * w, vmax, amax)
        if c is None:
            lo = mid
        else:
            hi, best = mid, c
    return hi, best


def scale_up(cor: Corridor, w: np.ndarray, vmax: float, amax: float, tol: float,
             counter: list[int]) -> tuple[float, np.ndarray | None]:
    """Like ``bisect`` for times ``w`` that are nearly feasible (a local solver's, within its
    tolerances): scales ``1, 1 + 1e-6, 1 + 1e-5, ...`` up to 2 first, then ``bisect`` within
    the bracket found, so a feasible or nearly feasible ``w`` costs a few linear programmes."""
    lo = 0.0
    for step in (0.0, *(10.0 ** -k for k in range(6, -1, -1))):
        counter[0] += 1
        best = feasible(cor, (1 + step) * w, vmax, amax)
        if best is not None:
            break
        lo = 1 + step
    else:
        return bisect(cor, w, vmax, amax, tol, counter, hi_scale=2.0)
    if lo == 0:  # the times were feasible as they came
        return 1.0, best
    return _narrow(cor, w, vmax, amax, tol, counter, lo, 1 + step, best)


def min_time(cor: Corridor, w0: np.ndarray, vmax: float, amax: float, rounds: int = 4,
             tol: float = 1e-3, max_solves: int = 600) -> LPResult:
    """The shortest total time found: a bisection on a common scale ``s w0``, then coordinate
    descent: each piece in turn (longest first) tries its time times its own factor (0.7 at
    first); a failure moves that factor halfway to 1 in log scale, and a piece is done after
    ``rounds`` failures. A success of a neighbour gives a done piece one more try."""
    counter = [0]
    s, ctrl = bisect(cor, w0, vmax, amax, tol, counter)
    if ctrl is None:
        return LPResult(None, w0, counter[0], {"reason": "no feasible times found"})
    h = s * w0
    history = [float(h.sum())]
    N = len(h)
    factor = np.full(N, 0.7)
    fails = np.zeros(N, dtype=int)
    while counter[0] < max_solves:
        open_ = np.flatnonzero(fails < rounds)
        if not len(open_):
            break
        for i in open_[np.argsort(-h[open_])]:
            if counter[0] >= max_solves:
                break
            trial = h.copy()
            trial[i] *= factor[i]
            counter[0] += 1
            c = feasible(cor, trial, vmax, amax)
            if c is None:
                fails[i] += 1
                factor[i] = np.sqrt(factor[i])
                continue
            h, ctrl = trial, c
            for j in (i - 1, i + 1):
                if 0 <= j < N and fails[j] >= rounds:
                    fails[j] = rounds - 1
        history.append(float(h.sum()))
    return LPResult(ctrl, h, counter[0], {"history": history})


def evaluate(ctrl: np.ndarray, h: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, velocities and accelerations ``(len(t), m)`` of the curve at times ``t``
    (the pieces' Bernstein forms and their exact derivatives)."""
    from scipy.special import comb

    n = ctrl.shape[1] - 1
    ends = np.cumsum(h)
    i = np.minimum(np.searchsorted(ends, t, side="right"), len(h) - 1)
    s = np.clip((t - (ends[i] - h[i])) / h[i], 0.0, 1.0)

    def bern(P: np.ndarray, k: int) -> np.ndarray:  # P (len(t), k + 1, m) at s
        j = np.arange(k + 1)
        B = comb(k, j) * s[:, None] ** j * (1 - s[:, None]) ** (k - j)
        return np.einsum("tj,tjd->td", B, P)

    P = ctrl[i]
    pos = bern(P, n)
    vel = bern(n * np.diff(P, axis=1), n - 1) / h[i][:, None]
    acc = bern(n * (n - 1) * np.diff(P, n=2, axis=1), n - 2) / h[i][:, None] ** 2
    return pos, vel, acc


def sample(ctrl: np.ndarray, h: np.ndarray, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Samples ``(t, points)`` of the curve, evenly spaced in time at ``rate`` Hz plus every
    join point (regular samples closer than a third of a step to a join are dropped), so each
    chord between samples lies in one piece's box."""
    joins = np.concatenate([[0.0], np.cumsum(h)])
    regular = np.arange(0.0, joins[-1], 1.0 / rate)
    near = np.abs(regular[:, None] - joins[None]).min(axis=1) < 1.0 / (3 * rate)
    t = np.unique(np.concatenate([regular[~near], joins]))
    # the piece of a join time is the next one; its end is the same point up to the solver
    return t, evaluate(ctrl, h, t)[0]


def polish(ctrl: np.ndarray, h: np.ndarray, start: np.ndarray, goal: np.ndarray, vmax: float,
           amax: float) -> tuple[np.ndarray, np.ndarray]:
    """The linear programme's curve made exact: one point per join (the mean of the two
    ends), one velocity per join (the mean), at rest at both ends; then slowed down
    uniformly in time by ``k = max(1, v / vmax, sqrt(a / amax))`` of its control-point hulls,
    so its speeds and accelerations are within the limits to rounding."""
    c = np.array(ctrl, dtype=float)
    h = np.array(h, dtype=float)
    n = c.shape[1] - 1
    p = 0.5 * (c[:-1, n] + c[1:, 0])
    u = 0.5 * ((c[:-1, n] - c[:-1, n - 1]) / h[:-1, None] + (c[1:, 1] - c[1:, 0]) / h[1:, None])
    c[:-1, n], c[1:, 0] = p, p
    c[:-1, n - 1], c[1:, 1] = p - u * h[:-1, None], p + u * h[1:, None]
    c[0, :2], c[-1, n - 1:] = start, goal
    v = (n * np.abs(np.diff(c, axis=1)).max(axis=(1, 2)) / h).max()
    a = (n * (n - 1) * np.abs(np.diff(c, n=2, axis=1)).max(axis=(1, 2)) / h**2).max()
    k = max(1.0, v / vmax, math.sqrt(a / amax))
    return c, h * k


def polyline_control(joins: np.ndarray, pieces: int, order: int) -> np.ndarray:
    """Control points ``(K pieces, order + 1, m)`` of the polyline through ``joins (K + 1, m)``
    with every segment cut into ``pieces`` straight pieces (a start for a local solver: it
    is not C1 at the joins)."""
    J = np.asarray(joins, dtype=float)
    f = np.linspace(0.0, 1.0, pieces + 1)[:-1, None]
    ends = np.concatenate([*(J[k] + f * (J[k + 1] - J[k]) for k in range(len(J) - 1)), J[-1:]])
    u = np.linspace(0.0, 1.0, order + 1)[None, :, None]
    return ends[:-1, None] + u * (ends[1:] - ends[:-1])[:, None]


def split_pieces(ctrl: np.ndarray) -> np.ndarray:
    """Every piece ``(N, n + 1, m)`` split at its middle (de Casteljau): ``(2 N, n + 1, m)``
    control points of the same curve, each half taking half its piece's time."""
    c = np.array(ctrl, dtype=float)
    n = c.shape[1] - 1
    left, right = [c[:, 0]], [c[:, n]]
    level = c
    for _ in range(n):
        level = 0.5 * (level[:, :-1] + level[:, 1:])
        left.append(level[:, 0])
        right.append(level[:, -1])
    halves = np.stack([np.stack(left, axis=1), np.stack(right[::-1], axis=1)], axis=1)
    return halves.reshape(-1, n + 1, c.shape[2])


@dataclass
class BezierPiece:
    """The curve as one motion piece (``framework.motion.dynamics.Motion``): control points in length
    units, piece times ``h``; rest to rest, within the limits by the hull property."""

    ctrl: np.ndarray
    h: np.ndarray

    @property
    def duration(self) -> float:
        return float(np.sum(self.h))

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        return evaluate(self.ctrl, np.asarray(self.h, float), t)


def schedule(ctrl: np.ndarray, h: np.ndarray, rate: float = 1000.0) -> pd.DataFrame:
    """The curve's executable schedule at ``rate`` Hz: columns t, l1..lm, v1..vm, a1..am
    (control points in length units). Within the limits by construction (the hull property)."""
    T = float(np.sum(h))
    t = np.append(np.arange(0.0, T, 1.0 / rate), T)
    pos, vel, acc = evaluate(ctrl, np.asarray(h, float), t)
    cols = {"t": t}
    for name, arr in (("l", pos), ("v", vel), ("a", acc)):
        for d in range(arr.shape[1]):
            cols[f"{name}{d + 1}"] = arr[:, d]
    return pd.DataFrame(cols)
