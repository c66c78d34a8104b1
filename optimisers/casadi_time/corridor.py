"""The box corridor of ``casadi_time`` when the input crosses between cells that share only an
edge or a corner (docs/duration_refiners.md, "casadi_time").

``framework.space.boxes.corridor`` needs a face-connected route of allowed cells; in a slot
one cell thick on a diagonal (the narrow scene on certified B at L = 64) there is none: the
segment-safe input passes from cell to cell through their shared edge (the exact test merges
crossings closer than its tolerance). Here such a step starts a new box grown from the next
cell alone, so the two boxes *touch* along that edge (or corner) instead of overlapping. The
OCP then puts the knot between their intervals exactly on the shared edge, with a speed that
crosses it (``touch_knots``), and the output is sampled just before and just after that knot
rather than on it, so that every chord crosses the edge within the exact test's tolerance.
"""

from __future__ import annotations

import numpy as np

from framework.space.boxes import Boxes, corridor, face_route, grow_box, path_cells
from framework.space.safety import path_safety


def touching_corridor(free: np.ndarray, idx: np.ndarray) -> tuple[Boxes | None, str]:
    """``framework.space.boxes.corridor``, or, where it finds none, a chain of maximal boxes in
    which consecutive boxes overlap in volume or touch where the path crosses an edge or a
    corner between two allowed cells."""
    boxes, why = corridor(free, idx)
    if boxes is not None or "edge or a corner" not in why:
        return boxes, why
    free = np.asarray(free, dtype=bool)
    cells = path_cells(np.asarray(idx, dtype=float))
    if np.any(np.abs(np.diff(cells, axis=0)) > 1):
        return None, why
    los, his = [], []
    lo, hi = grow_box(free, cells[0])
    los.append(lo), his.append(hi)
    for prev, nxt in zip(cells[:-1], cells[1:], strict=True):
        route = face_route(free, prev, nxt)
        for a, c in zip([prev] + (route or [nxt])[:-1], route or [nxt], strict=True):
            if np.all((c >= lo) & (c <= hi)):
                continue
            if route is None:  # an edge or corner crossing: a new box from the next cell alone
                lo, hi = grow_box(free, c)
            else:
                lo, hi = grow_box(free, np.minimum(a, c), np.maximum(a, c))
            los.append(lo), his.append(hi)
    return Boxes(np.array(los), np.array(his)), ""


def touch_knots(lo: np.ndarray, hi: np.ndarray, margin: float,
                upper: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Knot bounds of a box sequence ``lo, hi (N, m)`` (cell corners of every interval's box):
    ``(klo, khi, cross)`` ``(N + 1, m)``. A knot lies in the closed regions of both adjacent
    boxes shrunk by ``margin``; where those do not meet along a direction (two boxes that only
    touch), on their common face plane. ``cross`` is the sign (+1, -1, 0) in which the motion
    must cross that plane. Everything is clipped to the grid's box ``[0, upper]``."""
    rlo, rhi = np.maximum(lo - 0.5 + margin, 0.0), np.minimum(hi + 0.5 - margin, upper)
    ulo, uhi = lo - 0.5, hi + 0.5
    klo = np.vstack([rlo[:1], np.maximum(rlo[:-1], rlo[1:]), rlo[-1:]])
    khi = np.vstack([rhi[:1], np.minimum(rhi[:-1], rhi[1:]), rhi[-1:]])
    cross = np.zeros_like(klo)
    flat = klo[1:-1] > khi[1:-1]
    plane_up = uhi[:-1] == ulo[1:]  # the next box starts where this one ends
    plane_dn = ulo[:-1] == uhi[1:]
    inner_lo, inner_hi = klo[1:-1], khi[1:-1]
    inner_lo[flat & plane_up] = inner_hi[flat & plane_up] = uhi[:-1][flat & plane_up]
    inner_lo[flat & plane_dn] = inner_hi[flat & plane_dn] = ulo[:-1][flat & plane_dn]
    cross[1:-1][flat & plane_up] = 1.0
    cross[1:-1][flat & plane_dn] = -1.0
    return klo, khi, cross


def touch_samples(t: np.ndarray, knots_t: np.ndarray, speed: np.ndarray, tol: float = 2e-6) -> np.ndarray:
    """Sample times with every crossing knot (times ``knots_t``, smallest crossing speed
    ``speed`` in index units per second) replaced by two times just before and after it, at
    which the motion is ``tol`` index units off the plane it crosses."""
    if not len(knots_t):
        return t
    keep = ~np.isin(t, knots_t)
    d = tol / np.maximum(speed, 1e-300)
    return np.unique(np.concatenate([t[keep], knots_t - d, knots_t + d]))


def segment_safe(free: np.ndarray, idx: np.ndarray) -> bool:
    pt, seg = path_safety(free, idx)
    return bool(pt.all() and seg.all())
