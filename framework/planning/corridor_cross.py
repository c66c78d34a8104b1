"""Box corridors that cross between cells sharing only an edge or a corner (docs/gcs.md).

``framework.space.boxes.corridor`` needs a face-connected route of allowed cells. In a slot one
cell thick on a diagonal there is none: the segment-safe input passes from cell to cell
through their shared edge or corner (the exact test merges crossings closer than its
tolerance). ``framework.space.boxes.touching_corridor`` then starts a new box from the next
cell alone, so that the two boxes *touch* there instead of overlapping. A Bezier curve crosses such a join at its
join point, which lies on the touching planes (``crossings``: the pieces, directions and signs),
at a least speed across each plane; its inner control points keep off the planes, so the
curve touches the forbidden neighbours at that one point only. The output is sampled just
before and just after it (``cross_times``) rather than on it, so the chord between those two
samples crosses the edge or corner within the exact test's tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from framework.space.boxes import Boxes
from framework.space.boxes import touching_corridor as box_chain

#: index units by which the samples around a crossing keep off its planes (above the exact
#: test's 1e-7, far below a cell)
CROSS_OFFSET = 3e-7


@dataclass(frozen=True)
class GridBoxes(Boxes):
    """Boxes whose regions end at the grid's box ``[0, upper]`` (index units): the outer half
    of a boundary cell's voxel lies beyond the drives' strokes ``[lmin, lmax]``, where no
    motion may go (the certified verdict rejects it)."""

    upper: np.ndarray | None = None

    def region(self, i: int, margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = super().region(i, margin)
        if self.upper is None:
            return lo, hi
        return np.maximum(lo, 0.0), np.minimum(hi, self.upper)


def touching_corridor(free: np.ndarray, idx: np.ndarray) -> tuple[GridBoxes | None, str]:
    """``framework.space.boxes.touching_corridor`` with regions that end at the grid's box."""
    boxes, why = box_chain(free, idx)
    if boxes is None:
        return None, why
    return GridBoxes(boxes.lo, boxes.hi, np.array(np.shape(free), dtype=float) - 1), why


def crossings(boxes: Boxes, seq: list[int]) -> np.ndarray:
    """Rows ``(piece i, direction d, sign)`` ``(K, 3)`` int: the join after piece ``i`` lies
    where box ``seq[i]`` and box ``seq[i + 1]`` only touch along ``d``, crossed upwards
    (``sign`` +1: the next box starts where this one ends) or downwards (-1)."""
    s = np.asarray(seq)
    if len(s) < 2:
        return np.zeros((0, 3), dtype=np.int64)
    i = np.flatnonzero(s[:-1] != s[1:])
    a, b = s[i], s[i + 1]
    up = boxes.hi[a] + 1 == boxes.lo[b]
    down = boxes.hi[b] + 1 == boxes.lo[a]
    rows = [(int(k), int(d), 1 if up[r, d] else -1) for r, k in enumerate(i)
            for d in np.flatnonzero(up[r] | down[r])]
    return np.array(rows, dtype=np.int64).reshape(-1, 3)


def cross_times(t: np.ndarray, h: np.ndarray, vel_at, cross: np.ndarray,
                offset: float = CROSS_OFFSET) -> np.ndarray:
    """Sample times ``t`` with the time of every crossing join replaced by two times just
    before and after it, at which the curve is about ``offset`` (index units) off each plane
    it crosses; ``vel_at(times) -> (len(times), m)`` velocities (index units per second)."""
    if not len(cross):
        return t
    joins = np.cumsum(h)
    pieces = np.unique(cross[:, 0])
    tj = joins[pieces]
    vel = vel_at(tj)
    speed = np.array([np.abs(vel[k, cross[cross[:, 0] == p, 1]]).min() for k, p in enumerate(pieces)])
    d = offset / np.maximum(speed, 1e-300)
    keep = np.abs(t[:, None] - tj[None]).min(axis=1) > 2 * d.max()
    return np.unique(np.concatenate([t[keep], tj - d, tj + d]))
