"""The faithful reference of B (paper Fig. 7): cell by cell in plain Python, eqs. 9-15 as
written. It is the correctness reference of ``framework.space.grid.build_free`` (small L only),
which also asks it about the few cells too close to a threshold to decide in C.

``grid`` is a ``framework.space.grid.JointGrid`` (any object with ``L``, ``lmin``, ``lmax``
and ``shape``; this module is below the grid module and does not import it).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from framework.model.mechanisms import Mechanism
from framework.model.workpiece import Workpiece


class Lattice(Protocol):
    """The joint grid's indices ``0..L`` per drive between ``lmin`` and ``lmax`` (eq. 13)."""

    L: int
    lmin: float
    lmax: float

    @property
    def shape(self) -> tuple[int, ...]: ...


def faithful_free(
    mech: Mechanism, grid: Lattice, workpiece: Workpiece | None, clearance: float
) -> tuple[np.ndarray, tuple[int, int, int]]:
    """Paper Fig. 7, cell by cell in plain Python: the correctness reference (small L only).

    For every cell: lengths (eq. 13) -> FK -> the poses of the aspect; the cell is forbidden
    (eq. 15) if there is none, or if one of them leaves the workspace, or has a forbidden
    pixel of A closer than R (eqs. 9-11, scanning only the eq. 9 window).
    """
    free = np.zeros(grid.shape, dtype=bool)
    counts = [0, 0, 0]
    for idx in np.ndindex(*grid.shape):
        n_aspect, ok = _faithful_cell(mech, grid, workpiece, clearance, idx)
        counts[min(n_aspect, 2)] += 1
        free[idx] = n_aspect > 0 and ok
    return free, tuple(counts)


def _faithful_cell(
    mech: Mechanism, grid: Lattice, workpiece: Workpiece | None, clearance: float, idx: tuple[int, ...]
) -> tuple[int, bool]:
    """One cell of Fig. 7: (number of aspect poses, all of them safe)."""
    lengths = np.array([[grid.lmin + int(i) / grid.L * (grid.lmax - grid.lmin) for i in idx]])
    poses, valid = mech.fk_all(lengths)
    n_aspect, ok = 0, True
    for s in range(poses.shape[1]):
        if not valid[0, s]:
            continue
        pose = poses[0, s]
        if not mech.in_aspect(pose):
            continue
        n_aspect += 1
        if not mech.in_workspace(pose):
            ok = False
        elif workpiece is not None and clearance > 0 and _faithful_blocked(workpiece, clearance, *mech.tool_xy(pose)):
            ok = False
    return n_aspect, ok


def _faithful_cells(
    mech: Mechanism, grid: Lattice, workpiece: Workpiece | None, clearance: float, cells: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``_faithful_cell`` for many flat cell indices at once, with the same numpy calls.

    numpy evaluates its elementwise loops (and the (n, 3) @ (3, 2) product) the same way for
    one row as for many, so this gives the reference's values bit for bit; the clearance
    scan is the reference's own function, pose by pose.
    """
    idx = np.stack(np.unravel_index(cells, grid.shape), axis=1)
    lengths = grid.lmin + idx / grid.L * (grid.lmax - grid.lmin)
    poses, valid = mech.fk_all(lengths)
    safe = np.where(valid[..., None], poses, 0.0)
    with np.errstate(invalid="ignore"):
        asp = valid & mech.in_aspect(safe)
        ok = ~asp | mech.in_workspace(safe)
    if workpiece is not None and clearance > 0:
        xy = mech.tool_xy(safe)
        for c, s in zip(*np.nonzero(asp & ok), strict=True):
            if _faithful_blocked(workpiece, clearance, *xy[c, s]):
                ok[c, s] = False
    return asp.sum(axis=1), ok.all(axis=1)


def _faithful_blocked(wp: Workpiece, R: float, x: float, y: float) -> bool:
    """Eq. 9 bounds the pixel window, eqs. 10-11 test each pixel in it."""
    xmin, xmax, ymin, ymax = wp.extent
    M, N = wp.A.shape[0] - 1, wp.A.shape[1] - 1
    dx, dy = (xmax - xmin) / M, (ymax - ymin) / N
    mlo, mhi = max(math.floor((x - R - xmin) / dx) - 1, 0), min(math.ceil((x + R - xmin) / dx) + 1, M)
    nlo, nhi = max(math.floor((y - R - ymin) / dy) - 1, 0), min(math.ceil((y + R - ymin) / dy) + 1, N)
    for m in range(mlo, mhi + 1):
        px = xmin + m / M * (xmax - xmin)
        for n in range(nlo, nhi + 1):
            if wp.A[m, n]:
                py = ymin + n / N * (ymax - ymin)
                if math.hypot(x - px, y - py) < R:
                    return True
    return False
