"""Off-grid paths to grid paths: rasterising, the nearest allowed cells, and snapping a polyline to a safe grid path (docs/method.md, seeders)."""

from __future__ import annotations

import math

import numpy as np

from framework.planning.paths import connect, dedupe, erase_loops, shortcut, unit_line
from framework.problem import Problem, nearest_free_cell
from framework.space.safety import TOL, path_safety, segments_safe


def reach_mask(problem: Problem) -> np.ndarray:
    """Allowed cells connected to the goal (``Problem.reach``, cached on the problem)."""
    return problem.reach


def rasterise(fidx: np.ndarray, L: int) -> np.ndarray:
    """A chain of unit steps through the cells of fractional index points ``(K, m)``
    (clipped to the grid): consecutive cells are joined by ``unit_line``."""
    cells = np.clip(np.floor(np.asarray(fidx, dtype=float) + 0.5), 0, L).astype(np.int64)
    cells = dedupe(cells)
    parts = [cells[:1]]
    for p, q in zip(cells[:-1], cells[1:], strict=True):
        parts.append(unit_line(p, q)[1:])
    return np.concatenate(parts)


def nearest_cells(problem: Problem, pts: np.ndarray) -> np.ndarray:
    """Round points to cells and move every cell outside the goal's component to the
    nearest cell inside it (Euclidean, index units)."""
    reach = reach_mask(problem)
    fidx = np.asarray(pts, dtype=float).reshape(-1, problem.m)
    cells = np.clip(np.floor(fidx + 0.5), 0, problem.grid.L).astype(np.int64)
    bad = ~reach[tuple(cells.T)]
    for i in np.flatnonzero(bad):
        cells[i] = nearest_free_cell(reach, fidx[i])
    return cells


def segment_cells(a: np.ndarray, b: np.ndarray, tol: float = TOL) -> np.ndarray:
    """The cells whose voxels the segment ``a -> b`` (index units) passes through, in order.

    As in the core's traversal: crossings of half-integers, merged when closer than ``tol``
    (a diagonal step crosses several at once), and the cell at the midpoint of every interval.
    Consecutive cells are neighbours (one of the 3^m - 1 unit steps)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    d = b - a
    ts = [0.0, 1.0]
    for j in range(a.size):
        if abs(d[j]) < 1e-15:
            continue
        lo, hi = sorted((a[j], b[j]))
        ks = np.arange(math.ceil(lo - 0.5), math.floor(hi - 0.5) + 1) + 0.5
        t = (ks - a[j]) / d[j]
        ts.extend(t[(t > 0) & (t < 1)].tolist())
    ts = np.sort(np.array(ts))
    keep = np.concatenate([[True], np.diff(ts) > tol])
    ts = ts[keep]
    if ts[-1] < 1.0:
        ts = np.append(ts, 1.0)
    mids = 0.5 * (ts[:-1] + ts[1:])
    cells = np.floor(a + mids[:, None] * d + 0.5).astype(np.int64)
    return dedupe(cells)


def snap_to_grid(problem: Problem, pts: np.ndarray, rng: np.random.Generator | None = None) -> tuple[np.ndarray | None, dict]:
    """An off-grid path (index units) -> a point- and segment-safe grid path from C0 to CK.

    Each point goes to its cell (a cell outside the goal's component moves to the nearest
    one inside). A segment between two cells that is safe is kept as it is; otherwise the
    cells the original segment passes through are used (a unit-step chain; safe when the
    original segment was) and any forbidden run in them is reconnected through a local
    wavefront of B (``connect``). Each replaced piece is then shortcut with
    the exact segment check. Returns ``(cells or None, counts)``; deterministic without ``rng``.
    """
    free = problem.free
    pts = np.asarray(pts, dtype=float)
    cells = nearest_cells(problem, pts)
    cells[0] = problem.start
    cells[-1] = problem.goal
    ok = segments_safe(free, cells[:-1], cells[1:])
    counts = {"segments": int(len(ok)), "kept": int(ok.sum()), "rasterised": 0, "repaired": 0}
    parts = [cells[:1]]
    for i in range(len(ok)):
        p, q = cells[i], cells[i + 1]
        if ok[i]:
            parts.append(q[None])
            continue
        chain = segment_cells(pts[i], pts[i + 1])
        chain = np.vstack([p[None], chain, q[None]])
        chain = dedupe(chain)
        # the end cells of the chain are p and q when pts lie in their voxels; bridge if not
        good = free[tuple(chain.T)]
        steps_ok = np.all(np.abs(np.diff(chain, axis=0)) <= 1)
        if good.all() and steps_ok:
            counts["rasterised"] += 1
            piece = chain
        else:
            counts["repaired"] += 1
            piece = _repair_chain(problem, chain, good, rng)
            if piece is None:
                return None, counts
        parts.append(shortcut(free, piece)[1:])
    path = erase_loops(dedupe(np.concatenate(parts)))
    pt, seg = path_safety(free, path)
    if not (pt.all() and seg.all()):  # cannot happen: every piece is safe; keep the contract
        return None, counts
    return path, counts


def _repair_chain(problem: Problem, chain: np.ndarray, good: np.ndarray, rng) -> np.ndarray | None:
    """Keep the allowed cells of a chain and reconnect every gap (a forbidden run, or a jump
    longer than one step) by a shortest unit-step path of a local wavefront."""
    keep = chain[good]
    if not len(keep) or tuple(keep[0]) != tuple(chain[0]) or tuple(keep[-1]) != tuple(chain[-1]):
        return None
    out = [keep[:1]]
    for a, b in zip(keep[:-1], keep[1:], strict=True):
        if np.abs(b - a).max() <= 1:
            out.append(b[None])
            continue
        det = connect(problem, a, b, rng)
        if det is None:
            return None
        out.append(det[1:])
    return np.concatenate(out)
