"""The knots and samples of ``casadi_time`` where its box corridor crosses between cells that
share only an edge or a corner (docs/duration_refiners.md, "casadi_time").

In a slot one cell thick on a diagonal (the narrow scene on certified B at L = 64) the
corridor's consecutive boxes *touch* along that edge (or corner) instead of overlapping
(``framework.space.boxes.touching_corridor``). The OCP then puts the knot between their
intervals exactly on the shared edge, with a speed that crosses it (``touch_knots``), and the
output is sampled just before and just after that knot rather than on it
(``touch_samples``), so that every chord crosses the edge within the exact test's tolerance.
"""

from __future__ import annotations

import numpy as np

from framework.space.safety import path_safety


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
