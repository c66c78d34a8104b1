"""Knot times of ``casadi_time``'s warm start fitted to the corridor (docs/duration_refiners.md,
"casadi_time", warm start).

Equal intervals over the input's motion put knots where the motion happens to be, so in a
slot of small boxes many warm-start intervals straddle two boxes: the NLP starts infeasible
and can end slower than its input. Here the motion is sampled densely and cut into *runs*,
each held inside one box of the corridor (shrunk regions), the boxes in their chain order,
each knot in the middle of the first stretch of samples inside both of its boxes. The ``N`` intervals
are then shared out among the runs by their durations (at least one each) and are equal
within a run, so the warm start satisfies the NLP's ``per_box`` equal-length rows and puts
every knot inside both of its boxes.
"""

from __future__ import annotations

import numpy as np

#: samples of the input's motion per cell of Chebyshev travel (at least ``MIN_SAMPLES``)
PER_CELL = 8
MIN_SAMPLES = 600


def sample_times(T: float, travel_cells: float) -> np.ndarray:
    """Dense sample times over ``[0, T]`` for a motion of ``travel_cells`` Chebyshev travel."""
    return np.linspace(0.0, T, int(max(MIN_SAMPLES, PER_CELL * travel_cells)) + 1)


def _reach(inside: np.ndarray) -> np.ndarray:
    """``(M, nb)``: the last sample ``e >= j`` with samples ``j..e`` all inside box ``b``
    (``-1`` where sample ``j`` is outside it)."""
    M, nb = inside.shape
    reach = np.full((M, nb), -1, dtype=np.int64)
    reach[-1] = np.where(inside[-1], M - 1, -1)
    for j in range(M - 2, -1, -1):
        reach[j] = np.where(inside[j], np.where(inside[j + 1], reach[j + 1], j), -1)
    return reach


def _meet(lo: np.ndarray, hi: np.ndarray, a: int, b, planes: tuple | None = None) -> np.ndarray:
    """Whether the region ``a`` and each region ``b`` meet (a common point), or, given the
    unshrunk boxes ``planes = (ulo, uhi)``, meet or touch: along every direction where the
    regions do not meet, one box ends on the plane where the other starts
    (``corridor.touch_knots`` then puts the knot on that plane)."""
    ok = np.maximum(lo[a], lo[b]) <= np.minimum(hi[a], hi[b])
    if planes is not None:
        ulo, uhi = planes
        ok |= (uhi[a] == ulo[b]) | (ulo[a] == uhi[b])
    return np.all(ok, axis=-1)


def run_cover(P: np.ndarray, lo: np.ndarray, hi: np.ndarray,
              planes: tuple | None = None) -> list[tuple[int, int, int]] | None:
    """Runs ``(first sample, last sample, box)`` covering the samples ``P (M, m)`` (index units)
    with the chain of regions ``lo, hi (nb, m)``, every box in its chain order (a skipped box
    is room the NLP cannot use), consecutive runs sharing their end sample: the middle of the
    first stretch of samples inside both boxes, so the knot starts deep in their overlap.
    Where the motion passes from one box to another between two samples (at an edge or a
    corner of their overlap, as a segment-safe path on certified B may), the knot is the last
    sample of the first box and the next box one that meets or touches it (``planes``).
    None when some box cannot be entered this way or the last one does not reach the end."""
    inside = np.all((P[:, None] >= lo[None]) & (P[:, None] <= hi[None]), axis=2)
    reach = _reach(inside)
    M, nb = inside.shape
    first = np.flatnonzero(inside[0])
    if not len(first):
        return None
    runs, s, b = [], 0, int(first[0])
    # a knot placed between two samples (``s`` just outside box ``b``): the run holds from s + 1
    while (e := reach[s if inside[s, b] else s + 1, b]) < M - 1:
        span = inside[s + 1 : e + 1]
        later = np.flatnonzero(span[:, b + 1 :].any(axis=0)) + b + 1
        nxt = int(later[0]) if len(later) else -1  # the next box of the chain the run enters
        if nxt < 0 and len(span):  # the motion turns back along the chain: the box reaching furthest
            far = np.where(span, reach[s + 1 : e + 1], -1).max(axis=0)
            far[b] = -1
            nxt = int(np.argmax(far)) if far.max() > e else -1
        if nxt < 0:  # the boxes meet only between two samples: the knot at ``e``
            ok = _meet(lo, hi, b, np.arange(nb), planes)
            ok[b] = False
            nxt = int(np.argmax(np.where(ok, reach[e + 1], -1)))
            if not ok[nxt] or reach[e + 1, nxt] < 0:
                return None
            if e > s:
                runs.append((s, e, b))
            elif runs:  # the last knot was already the last sample of ``b``: ``b`` is skipped
                runs[-1] = (runs[-1][0], e, runs[-1][2])
                if not _meet(lo, hi, runs[-1][2], nxt, planes):
                    return None
            else:
                return None
            s, b = e, nxt
            continue
        both = np.flatnonzero(span[:, nxt]) + s + 1
        stop = np.flatnonzero(np.diff(both) > 1)
        block = both[: stop[0] + 1] if len(stop) else both
        j = int(block[len(block) // 2])
        runs.append((s, j, b))
        s, b = j, nxt
    runs.append((s, M - 1, b))
    return runs


def share(durations: np.ndarray, N: int) -> np.ndarray | None:
    """Intervals per run: at least one each, the rest by duration (largest remainders), ``N``
    in all; None when there are more runs than intervals."""
    n = len(durations)
    if n > N:
        return None
    d = np.maximum(np.asarray(durations, dtype=float), 0.0)
    extra = (N - n) * d / max(d.sum(), 1e-300)
    k = np.floor(extra).astype(np.int64)
    rest = N - n - int(k.sum())
    k[np.argsort(-(extra - k), kind="stable")[:rest]] += 1
    return k + 1


def fitted_knots(t: np.ndarray, P: np.ndarray, lo: np.ndarray, hi: np.ndarray, N: int,
                 planes: tuple | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``(knot times (N + 1,), box per interval (N,), run per interval (N,))`` of the motion
    sampled at times ``t`` (positions ``P``, index units) in the regions ``lo, hi``, or None
    when the runs do not fit (``run_cover``, ``share``)."""
    runs = run_cover(P, lo, hi, planes)
    if runs is None:
        return None
    starts = np.array([t[a] for a, _, _ in runs])
    ends = np.array([t[b] for _, b, _ in runs])
    k = share(ends - starts, N)
    if k is None:
        return None
    times = [np.linspace(a, b, n + 1)[:-1] for a, b, n in zip(starts, ends, k, strict=True)]
    knots = np.append(np.concatenate(times), t[-1])
    box = np.repeat([b for _, _, b in runs], k)
    run = np.repeat(np.arange(len(runs)), k)
    return knots, box.astype(np.int64), run.astype(np.int64)
