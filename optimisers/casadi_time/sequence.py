"""Which corridor box holds each interval of ``casadi_time`` (docs/duration_refiners.md).

The corridor is a chain of maximal boxes of allowed cells grown around the input path
(``framework.space.boxes.corridor``; consecutive boxes overlap in volume). With equal intervals the
box sequence fixes how much of the time is spent in each box, so it is chosen from the warm
start: a monotone sequence ``b(0) <= ... <= b(N-1)`` in which consecutive boxes overlap (the
knot between two intervals must lie in both), the first box holds the start, the last the
goal, and as few intervals as possible have warm-start control points outside their box
(dynamic programming over intervals x boxes).
"""

from __future__ import annotations

import numpy as np

from framework.space.boxes import Boxes

#: weight of the depth tie-break: below one miss over any number of intervals
TIE = 1e-6


def regions(boxes: Boxes, margin: float, upper: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The boxes' closed regions in index units shrunk by ``margin``, ``(nb, m)`` each, and
    clipped to the grid's box ``[0, upper]`` (no length beyond ``lmin..lmax``)."""
    lo, hi = boxes.lo - 0.5 + margin, boxes.hi + 0.5 - margin
    if upper is None:
        return lo, hi
    return np.maximum(lo, 0.0), np.minimum(hi, upper)


def _inside(P: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``(n, nb)``: point ``P[i]`` lies in region ``j``."""
    return np.all((P[:, None] >= lo[None]) & (P[:, None] <= hi[None]), axis=2)


def box_sequence(boxes: Boxes, points: list[np.ndarray], margin: float,
                 upper: np.ndarray | None = None) -> tuple[np.ndarray | None, int]:
    """``(b, misses)``: a box per interval and how many intervals' warm-start points lie
    outside their box, or ``(None, -1)`` when no monotone sequence of overlapping boxes joins
    a box holding the start to one holding the goal. ``points``: ``(N, m)`` arrays, the
    control points of every interval (knots included; index units); ``upper``: the grid's
    largest index per drive."""
    lo, hi = regions(boxes, margin, upper)
    nb, N = len(lo), len(points[0])
    miss = np.zeros((N, nb), dtype=bool)
    depth = np.full((N, nb), np.inf)
    for P in points:
        miss |= ~_inside(P, lo, hi)
        depth = np.minimum(depth, np.minimum(P[:, None] - lo[None], hi[None] - P[:, None]).min(axis=2))
    # an interval outside its box costs one and how far outside it is (cells): a sequence far
    # from the warm start starts the NLP far from feasible; ties between sequences with as few
    # misses are broken towards boxes the warm start is deep inside (more room for the solver)
    miss = miss + np.maximum(-depth, 0.0) + TIE / (1.0 + np.maximum(depth, 0.0))
    olo, ohi = np.maximum(lo[:, None], lo[None]), np.minimum(hi[:, None], hi[None])
    order = np.arange(nb)
    joins = np.all(ohi > olo, axis=2) & (order[:, None] <= order[None])  # joins[b', b]: b' -> b
    # the next box of the chain may only touch this one (an edge or corner crossing of the
    # input, ``framework.space.boxes.touching_corridor``): the knot then lies on their common plane
    ulo, uhi = boxes.lo - 0.5, boxes.hi + 0.5
    touch = np.all(np.minimum(uhi[:-1], uhi[1:]) >= np.maximum(ulo[:-1], ulo[1:]), axis=1)
    joins[order[:-1], order[1:]] |= touch
    big = np.inf
    first = _inside(points[0][:1], boxes.lo - 0.5, boxes.hi + 0.5)[0]
    cost = np.where(first, miss[0], big)
    back = np.zeros((N, nb), dtype=np.int64)
    for k in range(1, N):
        cand = np.where(joins, cost[:, None], big)
        back[k] = np.argmin(cand, axis=0)
        cost = cand[back[k], order] + miss[k]
    last = _inside(points[-1][-1:], boxes.lo - 0.5, boxes.hi + 0.5)[0]
    cost = np.where(last, cost, big)
    b = int(np.argmin(cost))
    if not np.isfinite(cost[b]):
        return None, -1
    seq = np.zeros(N, dtype=np.int64)
    seq[-1] = b
    for k in range(N - 1, 0, -1):
        seq[k - 1] = back[k, seq[k]]
    return seq, int(np.count_nonzero(depth[np.arange(N), seq] < 0))


def excess(boxes: Boxes, points: list[np.ndarray], seq: np.ndarray, margin: float,
           upper: np.ndarray | None = None) -> float:
    """How far (index units, Chebyshev) the warm-start ``points`` lie outside the regions of
    their boxes ``seq`` at worst (0 when all are inside)."""
    lo, hi = regions(boxes, margin, upper)
    out = 0.0
    for P in points:
        out = max(out, float(np.maximum(lo[seq] - P, P - hi[seq]).max(initial=0.0)))
    return max(out, 0.0)
