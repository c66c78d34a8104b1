"""TOPP-RA's time-optimal path parameterisation, for per-drive speed and acceleration limits,
with each stage's two-variable linear program solved in closed form (docs/dynamics.md,
section 4c).

Along a curve ``q(s)`` on grid points ``s_0 < .. < s_N`` the unknowns are the squared path
speeds ``x_i = sd(s_i)^2`` and the constant path accelerations ``u_i`` between them, with
``x_{i+1} = x_i + 2 d_i u_i`` (``d_i = s_{i+1} - s_i``). The constraints are toppra's
(``JointVelocityConstraint`` by collocation, ``JointAccelerationConstraint`` by its default
interpolation):

- ``x_i <= vmax^2 / q'_j(s_i)^2`` for every drive ``j`` (and ``x_i <= xmax_i`` when given);
- ``|q'_j(s_i) u_i + q''_j(s_i) x_i| <= amax`` and the same at ``s_{i+1}`` with
  ``x_{i+1} = x_i + 2 d_i u_i``: rows ``|A u + B x| <= amax``, linear in ``(u, x)``.

Each row bounds ``u`` between ``-amax / |A| - (B / A) x`` and ``amax / |A| - (B / A) x`` (a
row with ``A = 0`` bounds ``x`` alone). The backward pass computes the controllable sets
``K_i = [0, h_i]`` from ``K_N = {0}``: ``h_i`` is the largest ``x`` for which some ``u``
satisfies every row and ``x + 2 d_i u <= h_{i+1}``. Two intervals of ``u`` meet when every
lower end is below every upper end; for a pair of rows that is a bound on ``x`` that does
not depend on ``h_{i+1}`` (computed for all stages at once), and for a row's lower end
against ``(h_{i+1} - x) / (2 d_i)`` it is ``x <= alpha h_{i+1} + beta``. The lower ends of
the sets stay 0: ``x = 0, u = 0`` satisfies every row and keeps ``x_{i+1} = 0``. The
forward pass from ``x_0 = 0`` takes the largest ``u`` whose ``x_{i+1}`` is controllable,
as toppra does (with its ``TINY`` margin). Both passes are loops over stages of a few float
operations each; the result is toppra's to its solver's tolerance.
"""

from __future__ import annotations

import numpy as np

from framework.base.errors import TripodError

#: toppra's bound on ``x`` and its margin on each forward step (``toppra.constants``)
MAXX = 1e4
TINY = 1e-8
#: a row whose ``|A|`` is below this (relative to the largest) bounds ``x`` alone
FLAT = 1e-12


def _rows(d1: np.ndarray, d2: np.ndarray, ds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``A, B (N, 2m)`` of the acceleration rows of every stage: at ``s_i`` and, by
    interpolation, at ``s_{i+1}``."""
    A = np.hstack([d1[:-1], d1[1:] + 2 * ds[:, None] * d2[1:]])
    B = np.hstack([d2[:-1], d2[1:]])
    return A, B


def parameterize(d1: np.ndarray, d2: np.ndarray, grid: np.ndarray, vmax: float, amax: float,
                 xmax: np.ndarray | None = None) -> np.ndarray:
    """The path speeds ``sd (N + 1,)`` at ``grid`` of the time-optimal rest-to-rest law, for
    the curve's derivatives ``d1 = q'`` and ``d2 = q''`` at the grid points ``(N + 1, m)``
    (module docstring); ``xmax`` caps ``sd^2`` per grid point."""
    grid = np.asarray(grid, dtype=float)
    ds = np.diff(grid)
    if len(grid) < 2 or not np.all(ds > 0):
        raise TripodError("re-timing: the grid must have increasing points")
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # a tiny q' caps nothing
        X = np.where(d1 != 0, (vmax / np.abs(d1)) ** 2, np.inf).min(axis=1)
    X = np.minimum(X, MAXX)
    if xmax is not None:
        X = np.minimum(X, np.asarray(xmax, dtype=float))
    A, B = _rows(d1, d2, ds)
    flat = np.abs(A) <= FLAT * max(float(np.abs(A).max()), 1e-300)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        X[:-1] = np.minimum(X[:-1], np.where(flat & (B != 0), amax / np.abs(B), np.inf).min(axis=1))
        half = np.where(flat, np.inf, amax / np.abs(A))  # u in [-half - s x, half - s x]
        slope = np.where(flat, 0.0, -B / A)
        # pairs of rows: -half_p + s_p x <= half_q + s_q x, i.e. (s_p - s_q) x <= half_p + half_q
        c = slope[:, :, None] - slope[:, None, :]
        rhs = half[:, :, None] + half[:, None, :]
        pair = np.where((c > 0) & np.isfinite(rhs), rhs / c, np.inf).min(axis=(1, 2))
        # a row's upper end against the strip's lower end (x + 2 d u >= 0): (-1/(2d) - s) x <= half
        cb = -1.0 / (2 * ds[:, None]) - slope
        strip = np.where((cb > 0) & np.isfinite(half), half / cb, np.inf).min(axis=1)
        # a row's lower end against the strip's upper end: (s + 1/(2d)) x <= h / (2d) + half
        ca = slope + 1.0 / (2 * ds[:, None])
        alpha = np.where((ca > 0) & np.isfinite(half), 1.0 / (2 * ds[:, None] * ca), 0.0)
        beta = np.where((ca > 0) & np.isfinite(half), half / ca, np.inf)
    static = np.minimum(np.minimum(X[:-1], pair), strip)
    h = _backward(static, alpha, beta)
    x = _forward(h, half, slope, ds)
    if not np.all(np.isfinite(x)):
        raise TripodError("re-timing found no feasible law along the curve (limits cannot be met)")
    return np.sqrt(np.maximum(x, 0.0))


#: a line counts as lower than the chosen one by more than this (relative to it and to the
#: largest value): no flip-flop on ties
TIE = 1e-14
#: rounds of choosing the binding line per stage before the passes take every line
ROUNDS = 12


def _choose(a: np.ndarray, b: np.ndarray, y: np.ndarray, pair: tuple | None) -> tuple[tuple, bool]:
    """Per stage two lines ``a_k y + b_k``: the least at ``y`` and the least at 0 (kept from
    ``pair`` where one of those already is the least at ``y``, to ``TIE``), and whether
    ``pair`` already held the least line of every stage."""
    vals = a * y[:, None] + b
    best = vals.argmin(axis=1)
    zero = b.argmin(axis=1)
    if pair is None:
        return (best, zero), False
    rows = np.arange(len(y))
    low = vals[rows, best]
    cur = np.minimum(vals[rows, pair[0]], vals[rows, pair[1]])
    fin = np.abs(cur[np.isfinite(cur)])
    bad = low < cur - TIE * (np.abs(cur) + (fin.max() if len(fin) else 0.0))
    return (np.where(bad, best, pair[0]), np.where(bad, pair[0], pair[1])), not bad.any()


def _pass(a: np.ndarray, b: np.ndarray, guess: np.ndarray, run) -> np.ndarray | None:
    """``run(A1, B1, A2, B2)`` (a pass with two lines per stage) until every stage's least
    line at the values it produced is one of its two; None after ``ROUNDS``."""
    rows, pair, out = np.arange(len(guess)), None, None
    for _ in range(ROUNDS):
        pair, done = _choose(a, b, guess, pair)
        if done:
            return out
        out = run(*(m[rows, k].tolist() for k in pair for m in (a, b)))
        guess = out[1:] if run.backward else out[:-1]
    return None


def _backward(static: np.ndarray, alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Upper ends ``h (N + 1,)`` of the controllable sets: ``h_N = 0``, ``h_i = max(0,
    min(static_i, min_p alpha_ip h_{i+1} + beta_ip))``. The pass runs with two lines per
    stage (``_choose``, at first at ``h_{i+1} = static_{i+1}``) until every stage's least
    line at the ``h`` it produced is one of them: that ``h`` solves the recurrence (else,
    after ``ROUNDS``, the pass takes every line)."""
    n = len(static)

    def run(A1, B1, A2, B2):
        out = [0.0] * (n + 1)
        nxt = 0.0
        for i in range(n - 1, -1, -1):
            v = A1[i] * nxt + B1[i]
            w = A2[i] * nxt + B2[i]
            if w < v:
                v = w
            nxt = out[i] = v if v > 0.0 else 0.0
        return np.array(out)

    run.backward = True
    a, b = np.column_stack([np.zeros(n), alpha]), np.column_stack([static, beta])
    h = _pass(a, b, np.append(static[1:], 0.0), run)
    return h if h is not None else _backward_all(static, alpha, beta)


def _forward(h: np.ndarray, half: np.ndarray, slope: np.ndarray, ds: np.ndarray) -> np.ndarray:
    """Squared path speeds from ``x_0 = 0``: each step the largest ``u`` of the rows' upper
    ends (``half_q + slope_q x``) and of ``(h_{i+1} - x) / (2 d_i)``, with toppra's margin,
    ``x_{i+1}`` within ``[0, h_{i+1}]``; two lines per stage as in ``_backward``."""
    n = len(ds)
    hs, dd = h.tolist(), (2 * ds).tolist()

    def run(A1, B1, A2, B2):
        out = [0.0] * (n + 1)
        cur = 0.0
        for i in range(n):
            u = A1[i] * cur + B1[i]
            w = A2[i] * cur + B2[i]
            if w < u:
                u = w
            nxt = cur + dd[i] * u
            low = 0.9999 * nxt
            nxt -= TINY
            if nxt < low:
                nxt = low
            if nxt < 0.0:
                nxt = 0.0
            elif nxt > hs[i + 1]:
                nxt = hs[i + 1]
            cur = out[i + 1] = nxt
        return np.array(out)

    run.backward = False
    a = np.column_stack([-1.0 / (2 * ds), slope])
    b = np.column_stack([h[1:] / (2 * ds), half])
    x = _pass(a, b, h[:-1], run)
    return x if x is not None else _forward_all(h, half, slope, ds)


def _backward_all(static: np.ndarray, alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """``_backward`` over every line of every stage."""
    n = len(static)
    h = [0.0] * (n + 1)
    st, al, be = static.tolist(), alpha.tolist(), beta.tolist()
    nxt = 0.0
    for i in range(n - 1, -1, -1):
        v = st[i]
        for a, b in zip(al[i], be[i], strict=True):
            w = a * nxt + b
            if w < v:
                v = w
        nxt = h[i] = v if v > 0.0 else 0.0
    return np.array(h)


def _forward_all(h: np.ndarray, half: np.ndarray, slope: np.ndarray, ds: np.ndarray) -> np.ndarray:
    """``_forward`` over every line of every stage."""
    n = len(ds)
    hs, hf, sl, dd = h.tolist(), half.tolist(), slope.tolist(), ds.tolist()
    x = [0.0] * (n + 1)
    cur = 0.0
    for i in range(n):
        u = (hs[i + 1] - cur) / (2 * dd[i])
        for a, b in zip(hf[i], sl[i], strict=True):
            w = a + b * cur
            if w < u:
                u = w
        nxt = cur + 2 * dd[i] * u
        nxt = max(nxt - TINY, 0.9999 * nxt)
        cur = x[i + 1] = min(hs[i + 1], max(0.0, nxt))
    return np.array(x)


def toppra_speeds(path, grid: np.ndarray, vmax: float, amax: float | None,
                  xmax: np.ndarray | None = None) -> np.ndarray:
    """The same law by the toppra library itself (``path`` a toppra geometric path; without
    ``amax`` the speed limit alone): the reference ``parameterize`` is tested against."""
    import logging  # start-up cost: logging and toppra only where they are asked for

    import toppra.algorithm as algo
    import toppra.constraint as constraint

    logging.getLogger("toppra").setLevel(logging.WARNING)
    m = int(np.asarray(path(np.asarray(grid[:1], dtype=float))).shape[1])
    cons = [constraint.JointVelocityConstraint(np.tile([-vmax, vmax], (m, 1)))]
    if amax is not None:
        cons.append(constraint.JointAccelerationConstraint(np.tile([-amax, amax], (m, 1))))
    if xmax is not None:
        cap = constraint.LinearConstraint()  # a bound on x = sd^2 alone, per grid point
        bound = np.column_stack([np.zeros(len(grid)), xmax])
        cap.compute_constraint_params = lambda *_a, **_k: (None, None, None, None, None, None, bound)
        cons.append(cap)
    inst = algo.TOPPRA(cons, path, gridpoints=grid, parametrizer="ParametrizeConstAccel")
    sd = inst.compute_parameterization(0.0, 0.0)[1]
    if sd is None or not np.all(np.isfinite(sd)):
        raise TripodError("TOPP-RA found no feasible law along the curve (limits cannot be met)")
    return np.maximum(sd, 0.0)


def speeds(path, grid: np.ndarray, vmax: float, amax: float | None, xmax: np.ndarray | None = None) -> np.ndarray:
    """``parameterize`` on a path callable as ``path(s, order)`` (toppra's interface), or
    ``toppra_speeds`` without ``amax``."""
    if amax is None:
        return toppra_speeds(path, grid, vmax, amax, xmax)
    grid = np.asarray(grid, dtype=float)
    return parameterize(np.asarray(path(grid, 1)), np.asarray(path(grid, 2)), grid, vmax, amax, xmax)
