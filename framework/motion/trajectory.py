"""Trajectories in joint space, their CSV format and their metrics (docs/method.md, "kinematics")."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from framework.base import native
from framework.base.errors import TripodError
from framework.motion.objective import Objective, PaperObjective, grid_sums, sums


@dataclass(eq=False)
class Trajectory:
    """Points C0..CK in joint space, ``lengths (K+1, m)``; ``idx`` when they lie on the grid.

    Straight segments join consecutive points; the drives run at constant speed on each.
    ``motion`` is the trajectory's own time law when the refiner that made it built one (a
    ``framework.motion.dynamics.Motion``: pieces with ``duration`` and ``at(t)`` under given drive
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


#: the columns ``metrics`` computes
METRIC_COLUMNS = ("chebyshev_length", "euclidean_length", "objective", "duration", "n_points", "reversals")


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


def format_table(names: list[str], columns: list[np.ndarray]) -> str:
    """CSV text of equal-length columns, as ``pandas.DataFrame.to_csv(index=False,
    float_format="%.12g")`` writes it: integer columns as integers, floats ``%.12g``, NaN as
    an empty field. The rows are written by the C kernel ``tp_format_csv``
    (framework/base/native/csv.c); tests/test_cli_files.py checks the bytes against pandas."""
    cols = [np.asarray(c) for c in columns]
    head = ",".join(names) + "\n"
    n = len(cols[0]) if cols else 0
    if n == 0:
        return head
    is_int = np.array([np.issubdtype(c.dtype, np.integer) for c in cols], dtype=np.int32)
    table = np.ascontiguousarray(np.column_stack([c.astype(float) for c in cols]))
    buf = np.empty(table.size * 34, dtype=np.uint8)  # room for the longest fields
    size = native.fn("tp_format_csv", native.I64, native.PTR, native.I64, native.I64, native.PTR,
                     native.PTR, native.I64)(native.ptr(table), n, len(cols), native.ptr(is_int),
                                             native.ptr(buf), buf.size)
    return head + buf[:size].tobytes().decode("ascii")


def write_table(path: str | Path, names: list[str], columns: list[np.ndarray]) -> None:
    """Write ``format_table`` to ``path`` (its folder is made)."""
    path = Path(path)
    text = format_table(names, columns)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def trajectory_columns(traj: Trajectory, poses: np.ndarray | None = None,
                       pose_names=("x", "y", "phi")) -> tuple[list[str], list[np.ndarray]]:
    """Columns ``l1..lm``, then ``i1..im`` on the grid, then ``x, y, phi`` (phi in degrees)."""
    names = [f"l{j + 1}" for j in range(traj.m)]
    cols = [traj.lengths[:, j] for j in range(traj.m)]
    if traj.idx is not None:
        names += [f"i{j + 1}" for j in range(traj.m)]
        cols += [traj.idx[:, j] for j in range(traj.m)]
    if poses is not None:
        names += list(pose_names)
        cols += [np.degrees(poses[:, j]) if name == "phi" else poses[:, j] for j, name in enumerate(pose_names)]
    return names, cols


def write_csv(traj: Trajectory, path: str | Path, poses: np.ndarray | None = None, pose_names=("x", "y", "phi")) -> None:
    """Columns ``l1..lm``, then ``i1..im`` on the grid, then ``x, y, phi`` (phi in degrees)."""
    write_table(path, *trajectory_columns(traj, poses, pose_names))


def _read_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    """Header and non-blank rows of a CSV file (one line on any problem)."""
    import csv

    try:
        with path.open(newline="") as f:
            rows = [r for r in csv.reader(f) if any(v.strip() for v in r)]
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise TripodError(f"trajectory: cannot read {path}: {type(e).__name__}: {e}") from None
    if not rows:
        raise TripodError(f"trajectory {path}: empty file (need a header line such as l1,l2,l3)")
    head, body = rows[0], rows[1:]
    for r, row in enumerate(body):
        if len(row) > len(head):
            raise TripodError(f"trajectory {path}: row {r + 1} has {len(row)} fields, the header {len(head)}")
    return head, body


def _numbers(body: list[list[str]], k: int) -> np.ndarray:
    """Column ``k`` as floats; missing and unreadable fields are NaN."""
    out = np.full(len(body), np.nan)
    for r, row in enumerate(body):
        if k < len(row):
            try:
                out[r] = float(row[k])
            except ValueError:
                pass
    return out


def _columns(head: list[str], body: list[list[str]], names: list[str]) -> np.ndarray:
    return np.column_stack([_numbers(body, head.index(c)) for c in names]) if names else np.zeros((len(body), 0))


def read_csv(path: str | Path, m: int, grid=None) -> Trajectory:
    """Read a trajectory CSV; ``l1..lm`` are required, ``i1..im`` are used when present.
    With ``grid``, every length must lie in ``[lmin, lmax]``."""
    path = Path(path)
    if not path.exists():
        raise TripodError(f"trajectory: file not found: {path}")
    head, body = _read_rows(path)
    lcols = [f"l{j + 1}" for j in range(m)]
    icols = [f"i{j + 1}" for j in range(m)]
    missing = [c for c in lcols if c not in head]
    has_idx = all(c in head for c in icols)
    if missing and not (has_idx and grid is not None):
        raise TripodError(f"trajectory {path}: missing column(s) {', '.join(missing)} (need {', '.join(lcols)})")
    if len(body) < 1:
        raise TripodError(f"trajectory {path}: no points")
    cols = icols if missing else lcols
    vals = _columns(head, body, cols)
    bad = np.argwhere(~np.isfinite(vals))
    if len(bad):
        r, c = bad[0]
        raise TripodError(f"trajectory {path}: row {r + 1}, column {cols[c]} is NaN or not a number")
    if missing:
        idx = vals.astype(np.int64)
        out = np.argwhere((idx < 0) | (idx > grid.L) | (vals != idx))
        if len(out):
            r, c = out[0]
            raise TripodError(f"trajectory {path}: row {r + 1}, column {icols[c]} = {vals[r, c]:.6g} is not "
                              f"a grid index 0..{grid.L}")
        return Trajectory(grid.lengths(idx), idx)
    if grid is not None:
        _check_range(path, vals, grid, lcols)
    return Trajectory(vals, _grid_indices(head, body, vals, icols, has_idx, grid))


def _grid_indices(head, body, lengths: np.ndarray, icols: list[str], has_idx: bool, grid) -> np.ndarray | None:
    """The rows' grid indices: the ``i`` columns when they agree with the lengths, else the
    lengths' own when they lie on the grid, else None."""
    if has_idx:
        iv = _columns(head, body, icols)
        if np.all(np.isfinite(iv)) and np.all(iv == np.round(iv)):
            idx = iv.astype(np.int64)
            if grid is not None and not np.allclose(grid.lengths(idx), lengths, atol=1e-9 * grid.h + 1e-12):
                return None  # indices of another grid: keep the lengths, they are the truth
            return idx
        return None
    if grid is not None:
        fi = grid.index(lengths)
        if np.allclose(fi, np.round(fi), atol=1e-7):
            return np.round(fi).astype(np.int64)
    return None


def _check_range(path: Path, lengths: np.ndarray, grid, cols: list[str]) -> None:
    """Every length in the grid's ``[lmin, lmax]`` (up to rounding), else one line."""
    tol = 1e-9 * (grid.lmax - grid.lmin)
    out = np.argwhere((lengths < grid.lmin - tol) | (lengths > grid.lmax + tol))
    if len(out):
        r, c = out[0]
        raise TripodError(
            f"trajectory {path}: row {r + 1}, column {cols[c]} = {lengths[r, c]:.6g} is outside the "
            f"drive limits [{grid.lmin:.6g}, {grid.lmax:.6g}] ({len(out)} value(s) outside)"
        )
