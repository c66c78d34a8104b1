"""Trajectories in joint space, their CSV format and their metrics (docs/method.md, "kinematics")."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from framework.errors import TripodError
from framework.objective import Objective, PaperObjective, grid_sums, sums


@dataclass(eq=False)
class Trajectory:
    """Points C0..CK in joint space, ``lengths (K+1, m)``; ``idx`` when they lie on the grid.

    Straight segments join consecutive points; the drives run at constant speed on each.
    ``motion`` is the trajectory's own time law when the refiner that made it built one (a
    ``framework.dynamics.Motion``: pieces with ``duration`` and ``at(t)`` under given drive
    limits, e.g. Bezier curves); without it the trajectory is timed from its points.
    """

    lengths: np.ndarray
    idx: np.ndarray | None = None
    motion: object | None = None

    def __post_init__(self) -> None:
        self.lengths = np.atleast_2d(np.asarray(self.lengths, dtype=float))
        if self.idx is not None:
            self.idx = np.atleast_2d(np.asarray(self.idx, dtype=np.int64))
            if self.idx.shape != self.lengths.shape:
                raise ValueError("idx and lengths must have the same shape")

    @classmethod
    def from_indices(cls, idx: np.ndarray, grid) -> Trajectory:
        idx = np.atleast_2d(np.asarray(idx, dtype=np.int64))
        return cls(grid.lengths(idx), idx)

    @property
    def m(self) -> int:
        return self.lengths.shape[1]

    @property
    def n_points(self) -> int:
        return self.lengths.shape[0]

    @property
    def on_grid(self) -> bool:
        return self.idx is not None

    def index_coords(self, grid) -> np.ndarray:
        """Points in (fractional) index units of ``grid``."""
        return self.idx.astype(float) if self.idx is not None else grid.index(self.lengths)

    def dedupe(self) -> Trajectory:
        """Drop repeated consecutive points."""
        keep = np.ones(self.n_points, dtype=bool)
        keep[1:] = np.any(np.diff(self.lengths, axis=0) != 0, axis=1)
        return Trajectory(self.lengths[keep], None if self.idx is None else self.idx[keep])

    def __len__(self) -> int:
        return self.n_points


# --- metrics -----------------------------------------------------------------------------


def chebyshev_length(lengths: np.ndarray) -> float:
    """S_inf = sum_n max_j |L_{n+1,j} - L_{n,j}| (the duration times vmax)."""
    return sums(lengths)[0]


def euclidean_length(lengths: np.ndarray) -> float:
    """S_2 = sum_n ||L_{n+1} - L_n||_2."""
    return sums(lengths)[1]


def objective(lengths: np.ndarray, alpha: float) -> float:
    """Paper eq. 3 (``PaperObjective(alpha).path_cost``)."""
    return PaperObjective(alpha).path_cost(lengths)


def duration(lengths: np.ndarray, vmax: float) -> float:
    """Paper eq. 1: t = S_inf / vmax (each step lasts as long as its largest drive change)."""
    return chebyshev_length(lengths) / vmax


def reversals(lengths: np.ndarray, tol: float = 1e-12) -> int:
    """Number of drive direction reversals (a drive that stops and then goes back counts)."""
    d = np.diff(np.asarray(lengths, dtype=float), axis=0)
    total = 0
    for j in range(d.shape[1] if d.ndim == 2 else 0):
        s = np.sign(np.where(np.abs(d[:, j]) > tol, d[:, j], 0.0))
        s = s[s != 0]
        total += int(np.count_nonzero(s[1:] != s[:-1]))
    return total


def metrics(lengths: np.ndarray, objective: Objective | float, vmax: float, idx: np.ndarray | None = None,
            h: float | None = None) -> dict:
    """All trajectory metrics; ``objective`` is an ``Objective`` (a number is the paper's alpha).
    With grid indices ``idx`` and step ``h`` the lengths are computed from the integer steps,
    so a grid path's Chebyshev length is exactly k h."""
    obj = objective if isinstance(objective, Objective) else PaperObjective(float(objective), vmax)
    if idx is not None and h is not None:
        cheb, eucl = grid_sums(idx, h)
        F = obj.grid_path_cost(idx, h)
    else:
        cheb, eucl = chebyshev_length(lengths), euclidean_length(lengths)
        F = obj.path_cost(lengths)
    return {
        "chebyshev_length": cheb,
        "euclidean_length": eucl,
        "objective": F,
        "duration": cheb / vmax,
        "n_points": int(len(lengths)),
        "reversals": reversals(lengths),
    }


def write_csv(traj: Trajectory, path: str | Path, poses: np.ndarray | None = None, pose_names=("x", "y", "phi")) -> None:
    """Columns ``l1..lm``, then ``i1..im`` on the grid, then ``x, y, phi`` (phi in degrees)."""
    df = pd.DataFrame({f"l{j + 1}": traj.lengths[:, j] for j in range(traj.m)})
    if traj.idx is not None:
        for j in range(traj.m):
            df[f"i{j + 1}"] = traj.idx[:, j]
    if poses is not None:
        for j, name in enumerate(pose_names):
            df[name] = np.degrees(poses[:, j]) if name == "phi" else poses[:, j]
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(path, index=False, float_format="%.12g")


def read_csv(path: str | Path, m: int, grid=None) -> Trajectory:
    """Read a trajectory CSV; ``l1..lm`` are required, ``i1..im`` are used when present."""
    path = Path(path)
    if not path.exists():
        raise TripodError(f"trajectory: file not found: {path}")
    try:
        df = pd.read_csv(path)
    except Exception as e:
        raise TripodError(f"trajectory: cannot read {path}: {type(e).__name__}: {e}") from None
    lcols = [f"l{j + 1}" for j in range(m)]
    icols = [f"i{j + 1}" for j in range(m)]
    missing = [c for c in lcols if c not in df.columns]
    has_idx = all(c in df.columns for c in icols)
    if missing and not (has_idx and grid is not None):
        raise TripodError(f"trajectory {path}: missing column(s) {', '.join(missing)} (need {', '.join(lcols)})")
    if len(df) < 1:
        raise TripodError(f"trajectory {path}: no points")
    cols = icols if missing else lcols
    vals = df[cols].apply(pd.to_numeric, errors="coerce").to_numpy(float)
    bad = np.argwhere(~np.isfinite(vals))
    if len(bad):
        r, c = bad[0]
        raise TripodError(f"trajectory {path}: row {r + 1}, column {cols[c]} is NaN or not a number")
    if missing:
        idx = vals.astype(np.int64)
        return Trajectory(grid.lengths(idx), idx)
    lengths = vals
    idx = None
    if has_idx:
        iv = df[icols].apply(pd.to_numeric, errors="coerce").to_numpy(float)
        if np.all(np.isfinite(iv)) and np.all(iv == np.round(iv)):
            idx = iv.astype(np.int64)
            if grid is not None and not np.allclose(grid.lengths(idx), lengths, atol=1e-9 * grid.h + 1e-12):
                idx = None  # indices of another grid: keep the lengths, they are the truth
    elif grid is not None:
        fi = grid.index(lengths)
        if np.allclose(fi, np.round(fi), atol=1e-7):
            idx = np.round(fi).astype(np.int64)
    return Trajectory(lengths, idx)
