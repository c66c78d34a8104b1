"""The sampled voxel test: a reference for tests and benchmarks, not a certificate.

A cell is kept when its grid point is allowed and, at ``n`` points per axis over its closed
voxel (clipped to the grid box), every sample has the same set of FK labels that are poses
of the aspect with phi in range, at least one, and all of them safe (workspace and
clearance). Sampling only ever keeps too much, so any exact test keeps a subset of it.
"""

from __future__ import annotations

import numpy as np

from framework.model.mechanisms import Mechanism
from framework.model.workpiece import Workpiece
from framework.space.grid import clearance_blocked


def _labels(mech: Mechanism, workpiece: Workpiece | None, clearance: float, lengths: np.ndarray):
    """(aspect labels as a bit mask, all of them safe) per length vector."""
    poses, valid = mech.fk_all(lengths)
    safe_p = np.nan_to_num(poses)
    with np.errstate(invalid="ignore"):
        asp = valid & mech.in_aspect(safe_p)
        ok = mech.in_workspace(safe_p)
    if workpiece is not None and clearance > 0:
        ok &= ~clearance_blocked(workpiece, clearance, mech.tool_xy(safe_p)).reshape(ok.shape)
    bits = (asp * (1 << np.arange(asp.shape[1]))).sum(axis=1)
    return bits, np.all(~asp | ok, axis=1)


def sampled_voxel_free(
    mech: Mechanism,
    grid,
    workpiece: Workpiece | None,
    clearance: float,
    grid_free: np.ndarray,
    n: int = 9,
    chunk: int = 1 << 17,
) -> np.ndarray:
    """B of the sampled voxel test with ``n`` points per axis (``n**m`` per voxel)."""
    cells = np.flatnonzero(grid_free)
    idx = np.stack(np.unravel_index(cells, grid.shape), axis=1).astype(float)
    centre = grid.lengths(idx)
    lo = np.maximum(centre - grid.h / 2, grid.lmin)
    hi = np.minimum(centre + grid.h / 2, grid.lmax)
    t = np.linspace(0.0, 1.0, n)
    offsets = np.stack(np.meshgrid(*([t] * grid.m), indexing="ij"), axis=-1).reshape(-1, grid.m)
    # the centre first: its labels are the ones every other sample must reproduce
    alive = np.ones(len(cells), dtype=bool)
    ref, ok = _labels(mech, workpiece, clearance, centre)
    alive &= ok & (ref > 0)
    for off in offsets:
        live = np.flatnonzero(alive)
        for s in range(0, len(live), chunk):
            part = live[s : s + chunk]
            pts = lo[part] + off * (hi[part] - lo[part])
            bits, ok = _labels(mech, workpiece, clearance, pts)
            alive[part] = ok & (bits == ref[part])
    out = np.zeros(grid_free.size, dtype=bool)
    out[cells[alive]] = True
    return out.reshape(grid.shape)
