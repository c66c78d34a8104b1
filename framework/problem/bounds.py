"""The exact-ends bound: lower bounds on every safe motion between two exact length vectors
(docs/method.md, section "The exact-ends bound"; the end-set term in docs/dynamics.md,
Theorem 3).

The wavefront gives ``S_min = d h``, a lower bound on the Chebyshev length of every safe path
between the snapped cells C0 and CK (docs/method.md#the-lower-bound). A motion that starts at
the exact lengths ``r_s`` and ends at ``r_g`` becomes such a path once the straight connectors
``C0 -> r_s`` and ``r_g -> CK`` are added, so its own Chebyshev length is at least
``S_min - |r_s - C0|_inf - |r_g - CK|_inf``; every path is also at least as long as the straight
line, ``|r_g - r_s|_inf``. The end-set term (``end_set_term``, Theorem 3) looks at which
allowed cells lie near each exact end, so an end offset away from the other end no longer
shortens the bound. The duration version feeds the length bound to Theorems 1-2 of
docs/dynamics.md (``framework.motion.profiles.duration_bound``). One function for any ``m`` and
any mechanism; arrays of ends broadcast.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from framework.model.drives import DriveLimits
from framework.motion.profiles import duration_bound

#: Chebyshev radius (cells) around an exact end within which the end sets are formed.
REACH = 2.5
#: Distances (cells) closer than this are one level, so rounding never splits a tie.
_TIE = 1e-9


@dataclass(frozen=True)
class EndCells:
    """The allowed cells within ``REACH`` of an exact end ``x`` (index units), nearest first,
    and the nested end sets of Theorem 3 (docs/dynamics.md): set ``i`` is
    ``cells[:counts[i]]``, every allowed cell whose distance to ``x`` is below
    ``thresholds[i]``."""

    cells: np.ndarray
    counts: np.ndarray
    thresholds: np.ndarray

    def alone(self, cell) -> float:
        """The threshold of the set ``{cell}`` (NaN when the first set is not that one cell)."""
        if self.counts.size == 0 or self.counts[0] != 1 or tuple(self.cells[0]) != tuple(cell):
            return math.nan
        return float(self.thresholds[0])


def end_cells(free: np.ndarray, x, reach: float = REACH) -> EndCells:
    """The end sets of the exact end ``x`` (fractional index coordinates) on the allowed cells
    ``free`` (docs/dynamics.md, Theorem 3). Only sets whose threshold exceeds 1/2 are kept."""
    x = np.asarray(x, dtype=float)
    shape = np.array(free.shape)
    none = EndCells(np.zeros((0, x.size), dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0))
    if not np.all(np.isfinite(x)):
        return none
    lo = np.maximum(np.ceil(x - reach), 0).astype(np.int64)
    hi = np.minimum(np.floor(x + reach), shape - 1).astype(np.int64)
    if np.any(lo > hi):
        return none
    axes = np.meshgrid(*[np.arange(a, b + 1) for a, b in zip(lo, hi, strict=True)], indexing="ij")
    cells = np.stack([a.ravel() for a in axes], axis=1)
    dist = np.abs(cells - x).max(axis=1)
    keep = (dist < reach - _TIE) & free[tuple(cells.T)]
    cells, dist = cells[keep], dist[keep]
    order = np.argsort(dist, kind="stable")
    cells, dist = cells[order], dist[order]
    if dist.size == 0:
        return none
    # a new level starts where the distance jumps by more than _TIE; a set's threshold is the
    # next level's distance less _TIE, so every cell truly nearer than it is in the set
    starts = np.flatnonzero(np.diff(dist) > _TIE) + 1
    counts = np.append(starts, dist.size)
    thresholds = np.append(dist[starts], reach) - _TIE
    ok = thresholds > 0.5
    return EndCells(cells, counts[ok], thresholds[ok])


@dataclass(frozen=True)
class EndStack:
    """Several ends' ``EndCells`` padded to one shape, for ``end_set_terms``: ``cells``
    ``(Q, K, m)`` with ``valid`` ``(Q, K)``, and ``counts``/``thresholds`` ``(Q, J)``, padded
    with a count of 1 and a threshold of ``-inf``."""

    cells: np.ndarray
    valid: np.ndarray
    counts: np.ndarray
    thresholds: np.ndarray


def stack_ends(ends: list[EndCells]) -> EndStack:
    """``ends`` padded into one ``EndStack``."""
    q = len(ends)
    k = max([len(e.cells) for e in ends] + [1])
    j = max([len(e.counts) for e in ends] + [1])
    m = ends[0].cells.shape[1] if ends else 1
    cells, valid = np.zeros((q, k, m), dtype=np.int64), np.zeros((q, k), dtype=bool)
    counts, thresholds = np.ones((q, j), dtype=np.int64), np.full((q, j), -math.inf)
    for i, e in enumerate(ends):
        cells[i, :len(e.cells)], valid[i, :len(e.cells)] = e.cells, True
        counts[i, :len(e.counts)], thresholds[i, :len(e.counts)] = e.counts, e.thresholds
    return EndStack(cells, valid, counts, thresholds)


def end_set_terms(near: EndCells, cell, far: EndStack, field: np.ndarray) -> np.ndarray:
    """Theorem 3 (docs/dynamics.md) with the near end's set ``{cell}``, for each far end of the
    stack: the largest ``D_j + t_near + t_j - 2`` over that end's sets ``A_j`` (thresholds
    ``t_j``), where ``D_j >= 1`` is the least of ``field`` (the wavefront distance from
    ``cell``) over ``A_j``. A lower bound, in cells, on the Chebyshev length of every safe curve
    between the two exact ends; ``-inf`` where the theorem gives nothing."""
    t_near = near.alone(cell)
    if math.isnan(t_near) or far.cells.size == 0:
        return np.full(len(far.cells), -math.inf)
    f = field[tuple(np.moveaxis(far.cells, -1, 0))].astype(float)
    f[(f < 0) | ~far.valid] = math.inf  # a cell the wavefront does not reach is on no walk
    D = np.take_along_axis(np.minimum.accumulate(f, axis=1), far.counts - 1, axis=1)
    return np.where(np.isfinite(D) & (D >= 1), D + far.thresholds, -math.inf).max(axis=1) + t_near - 2


def end_set_term(free: np.ndarray, h: float, x_s, c0, field_c0, x_g, ck, field_ck) -> float:
    """Theorem 3 (docs/dynamics.md) in length units, both ways round: the exact ends ``x_s`` and
    ``x_g`` in index units, their cells ``c0`` and ``ck`` and the wavefront fields from them."""
    s, g = end_cells(free, x_s), end_cells(free, x_g)
    best = max(end_set_terms(s, c0, stack_ends([g]), field_c0)[0], end_set_terms(g, ck, stack_ends([s]), field_ck)[0])
    return float(best) * float(h)


def exact_ends_length_bound(steps, h: float, r_s, c0, r_g, ck, sets=-math.inf) -> np.ndarray | float:
    """Lower bound on the Chebyshev length of every safe path from ``r_s`` to ``r_g`` (lengths,
    ``(..., m)``) whose snapped cells have the lengths ``c0`` and ``ck``, given the wavefront's
    ``steps`` between the cells (``d``, negative or NaN = unreachable, giving NaN):
    ``max(d h - |r_s - c0|_inf - |r_g - ck|_inf, |r_g - r_s|_inf, sets)``, with ``sets`` the
    end-set term (``end_set_term``, length units) when it was computed."""
    r_s, c0, r_g, ck = (np.asarray(x, dtype=float) for x in (r_s, c0, r_g, ck))
    d = np.asarray(steps, dtype=float)
    conn = np.abs(r_s - c0).max(axis=-1) + np.abs(r_g - ck).max(axis=-1)
    straight = np.abs(r_g - r_s).max(axis=-1)
    out = np.maximum(np.maximum(d * float(h) - conn, straight), np.asarray(sets, dtype=float))
    out = np.where(np.isfinite(d) & (d >= 0), out, np.nan)
    return float(out) if out.ndim == 0 else out


def exact_ends_duration_bound(steps, h: float, r_s, c0, r_g, ck,
                              limits: DriveLimits, sets=-math.inf) -> np.ndarray | float:
    """Lower bound on the duration of every safe rest-to-rest motion from ``r_s`` to ``r_g``:
    ``duration_bound`` (docs/dynamics.md, Theorems 1-2) of ``exact_ends_length_bound``."""
    s = exact_ends_length_bound(steps, h, r_s, c0, r_g, ck, sets)
    if np.ndim(s) == 0:
        return duration_bound(s, limits)
    flat = np.asarray(s, dtype=float).ravel()
    out = np.array([duration_bound(x, limits) if not math.isnan(x) else math.nan for x in flat])
    return out.reshape(np.shape(s))


__all__ = ["REACH", "EndCells", "EndStack", "end_cells", "end_set_term", "end_set_terms",
           "exact_ends_duration_bound", "exact_ends_length_bound", "stack_ends"]
