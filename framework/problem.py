"""The ``Problem``: everything a seeder or refiner needs, built once per scene."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from framework.errors import TripodError
from framework.grid import GridResult, JointGrid, build_grid, clearance_blocked
from framework.mechanisms import Mechanism
from framework.safety import path_safety
from framework.scene import (
    EndpointSpec,
    SceneSpec,
    build_workpiece,
    joint_forbidden_mask,
    load_scene,
)
from framework.trajectory import Trajectory, metrics
from framework.wavefront import distance_field
from framework.workpiece import Workpiece


@dataclass(eq=False)
class Problem:
    """One planning problem: mechanism, joint grid and B, endpoints C0 and CK, objective.

    ``start`` and ``goal`` are grid indices of allowed cells. ``dist`` (the wavefront from
    the goal) is computed on first use.
    """

    name: str
    mechanism: Mechanism
    grid: JointGrid
    free: np.ndarray
    start: tuple[int, ...]
    goal: tuple[int, ...]
    alpha: float = 0.001
    vmax: float = 0.05
    workpiece: Workpiece | None = None
    clearance: float = 0.0
    grid_result: GridResult | None = None
    endpoints: dict = field(default_factory=dict)
    spec: SceneSpec | None = None
    #: seconds the wavefront ``dist`` took (NaN until it is computed)
    dist_seconds: float = field(default=math.nan, repr=False)

    @property
    def m(self) -> int:
        return self.grid.m

    @property
    def start_lengths(self) -> np.ndarray:
        return self.grid.lengths(np.array(self.start))

    @property
    def goal_lengths(self) -> np.ndarray:
        return self.grid.lengths(np.array(self.goal))

    @cached_property
    def dist(self) -> np.ndarray:
        """Wavefront distance (steps) from the goal over allowed cells; -1 = unreachable."""
        _warm_wavefront()
        t0 = time.perf_counter()
        d = distance_field(self.free, self.goal)
        self.dist_seconds = time.perf_counter() - t0
        return d

    @property
    def reachable(self) -> bool:
        return bool(self.dist[self.start] >= 0)

    @property
    def bound_steps(self) -> int | None:
        d = int(self.dist[self.start])
        return d if d >= 0 else None

    @property
    def lower_bound(self) -> float:
        """Certified bound on the Chebyshev length of any segment-safe grid trajectory (NaN if unreachable)."""
        d = self.bound_steps
        return d * self.grid.h if d is not None else math.nan

    @property
    def objective_bound(self) -> float:
        return self.lower_bound + self.alpha * float(np.linalg.norm(self.goal_lengths - self.start_lengths))

    def unreachable_reason(self) -> str:
        comp = int((self.dist >= 0).sum())
        return (
            f"the goal {list(self.goal)} cannot be reached from the start {list(self.start)}: they lie in "
            f"different components of the allowed grid (the goal's component has {comp} of "
            f"{int(self.free.sum())} allowed cells)"
        )

    def require_reachable(self) -> None:
        if not self.reachable:
            raise TripodError(self.unreachable_reason())

    def trajectory(self, idx: np.ndarray) -> Trajectory:
        return Trajectory.from_indices(idx, self.grid)

    # --- evaluation ----------------------------------------------------------------------

    def poses_along(self, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """FK poses of the aspect for lengths ``(K, m)``: ``poses (K, S, d)``, ``mask (K, S)``."""
        poses, valid = self.mechanism.fk_all(lengths)
        return poses, valid & self.mechanism.in_aspect(np.nan_to_num(poses))

    def path_poses(self, lengths: np.ndarray) -> np.ndarray | None:
        """One pose per point (the aspect pose nearest the previous one), None without FK."""
        if not self.mechanism.has_fk:
            return None
        poses, mask = self.poses_along(np.asarray(lengths, dtype=float))
        out = np.full((len(poses), self.mechanism.pose_dim), np.nan)
        prev = None
        for k in range(len(poses)):
            cand = poses[k][mask[k]]
            if len(cand) == 0:
                continue
            j = 0 if prev is None else int(np.argmin(np.abs(cand - prev).sum(axis=1)))
            out[k] = prev = cand[j]
        return out

    def write_trajectory(self, traj: Trajectory, path: str | Path) -> None:
        """The trajectory CSV: ``l1..lm``, ``i1..im`` on the grid, and the poses where FK exists."""
        from framework.trajectory import write_csv

        write_csv(traj, path, self.path_poses(traj.lengths), self.mechanism.pose_names)

    def continuous_check(self, traj: Trajectory, per_cell: int = 4) -> dict:
        """Smallest clearance and aspect*J along the whole path, from dense samples of every
        segment through FK (every aspect pose counts, as in B). NaN without FK."""
        if not self.mechanism.has_fk:
            return {"min_clearance": math.nan, "min_jacobian": math.nan}
        L = traj.lengths
        pts = [L[:1]]
        for a, b in zip(L[:-1], L[1:], strict=True):
            steps = max(1, int(math.ceil(np.abs(b - a).max() / self.grid.h * per_cell)))
            s = np.arange(1, steps + 1)[:, None] / steps
            pts.append(a + s * (b - a))
        samples = np.concatenate(pts)
        poses, mask = self.poses_along(samples)
        J = self.mechanism.aspect * self.mechanism.jacobian(np.nan_to_num(poses))
        min_j = float(np.where(mask, J, np.inf).min(axis=1).clip(max=np.inf).min()) if mask.any() else -math.inf
        if not mask.any(axis=1).all():
            min_j = -math.inf  # some sample has no pose of the aspect at all
        if self.workpiece is not None and self.workpiece.A.any():
            d = self.workpiece.clearance(self.mechanism.tool_xy(np.nan_to_num(poses)))
            min_c = float(np.where(mask, d, np.inf).min())
        else:
            min_c = math.inf
        return {"min_clearance": min_c, "min_jacobian": min_j}

    def evaluate(self, traj: Trajectory, continuous: bool = True) -> dict:
        """Metrics, safety, bound and gap of a trajectory (one result row's numbers)."""
        out = metrics(traj.lengths, self.alpha, self.vmax, traj.idx, self.grid.h)
        idx = traj.index_coords(self.grid)
        pt_ok, seg_ok = path_safety(self.free, idx)
        lb = self.lower_bound
        ends = np.allclose(idx[0], self.start, atol=1e-6) and np.allclose(idx[-1], self.goal, atol=1e-6)
        out.update(
            point_safe=bool(pt_ok.all()),
            segment_safe=bool(seg_ok.all() and pt_ok.all()),
            unsafe_segments=int((~seg_ok).sum()),
            endpoints_match=bool(ends),
            lower_bound=lb,
            objective_bound=self.objective_bound,
            gap=out["chebyshev_length"] / lb - 1.0 if lb and lb > 0 else (0.0 if lb == 0 else math.nan),
            on_grid=traj.on_grid,
        )
        if continuous:
            out.update(self.continuous_check(traj))
        return out

    def describe(self) -> dict:
        st = self.grid_result.stats() if self.grid_result else {}
        return {"scene": self.name, "mechanism": self.mechanism.describe(), **st,
                "start": list(self.start), "goal": list(self.goal),
                "lower_bound": self.lower_bound, "endpoints": self.endpoints}


_WAVEFRONT_WARM: list[bool] = []


def _warm_wavefront() -> None:
    """Load the BFS kernels once per process before ``dist`` is timed (numba's kernel load
    takes about 2 s in a fresh process; ``dist_seconds`` is the wavefront alone)."""
    if not _WAVEFRONT_WARM:
        distance_field(np.ones((2, 2, 2), dtype=bool), (0, 0, 0))
        _WAVEFRONT_WARM.append(True)


# --- building ------------------------------------------------------------------------------


def build_problem(spec: SceneSpec, base: Path | str = ".", name: str | None = None, L: int | None = None,
                  use_cache: bool = True) -> Problem:
    """Scene spec -> Problem: builds (or loads) B, resolves and snaps the endpoints."""
    base = Path(base)
    mech = spec.mechanism.build()
    L = int(L or spec.grid.L)
    workpiece = build_workpiece(spec.workpiece, base) if spec.workpiece is not None else None
    forbidden = joint_forbidden_mask(spec.forbidden, mech, L, base) if mech.kind == "joint_space" else None
    gr = build_grid(mech, L, workpiece, spec.clearance, forbidden, use_cache=use_cache)
    prob = Problem(
        name=name or spec.name or "scene", mechanism=mech, grid=gr.grid, free=gr.free,
        start=(0,) * mech.m, goal=(0,) * mech.m, alpha=spec.alpha, vmax=spec.vmax,
        workpiece=workpiece, clearance=spec.clearance, grid_result=gr, spec=spec,
    )
    info = {}
    for end in ("start", "goal"):
        cell, info[end] = _resolve_endpoint(prob, getattr(spec, end), end, forbidden_shapes=spec.forbidden)
        setattr(prob, end, cell)
    prob.endpoints = info
    return prob


def load_problem(path: str | Path, L: int | None = None, use_cache: bool = True, overrides: dict | None = None) -> Problem:
    spec, base = load_scene(path, overrides)
    return build_problem(spec, base, name=spec.name or Path(path).stem, L=L, use_cache=use_cache)


def _fmt(v: float) -> str:
    return f"{v:.4g}"


def _resolve_endpoint(prob: Problem, ep: EndpointSpec, end: str, forbidden_shapes=None) -> tuple[tuple[int, ...], dict]:
    mech, grid = prob.mechanism, prob.grid
    if ep.index is not None:
        idx = np.asarray(ep.index)
        if idx.shape != (mech.m,):
            raise TripodError(f"{end}.index: need {mech.m} integers (got {ep.index})")
        if np.any(idx < 0) or np.any(idx > grid.L):
            raise TripodError(f"{end}.index {ep.index} is outside the grid 0..{grid.L}")
        if not prob.free[tuple(idx)]:
            raise TripodError(f"{end}.index {ep.index} is a forbidden cell of B")
        return tuple(int(i) for i in idx), {"given": "index", "moved_cells": 0.0, "moved_length": 0.0}
    if ep.pose is not None:
        if not mech.has_fk:
            raise TripodError(f"{end}.pose: mechanism '{mech.kind}' has no poses; use 'lengths' or 'index'")
        if len(ep.pose) != mech.pose_dim:
            raise TripodError(f"{end}.pose: need {mech.pose_dim} numbers {list(mech.pose_names)} (got {ep.pose})")
        pose = np.array(ep.pose, dtype=float)
        pose[2:3] = np.radians(pose[2:3])  # phi is given in degrees
        _check_pose(prob, pose, f"{end}.pose {ep.pose}")
        lengths = mech.ik(pose)
        given = "pose"
    else:
        lengths = np.asarray(ep.lengths, dtype=float)
        if lengths.shape != (mech.m,):
            raise TripodError(f"{end}.lengths: need {mech.m} numbers (got {ep.lengths})")
        given = "lengths"
        lo, hi = mech.joint_limits()
        for j in range(mech.m):
            if not lo[j] <= lengths[j] <= hi[j]:
                over = lo[j] - lengths[j] if lengths[j] < lo[j] else lengths[j] - hi[j]
                raise TripodError(
                    f"{end}.lengths {ep.lengths}: drive {j + 1} length {_fmt(lengths[j])} is outside "
                    f"[{_fmt(lo[j])}, {_fmt(hi[j])}] by {_fmt(over)}"
                )
        if mech.has_fk:
            poses, mask = prob.poses_along(lengths[None])
            if not mask.any():
                raise TripodError(f"{end}.lengths {ep.lengths}: no forward-kinematics pose in the chosen aspect")
            for p in poses[0][mask[0]]:
                _check_pose(prob, p, f"{end}.lengths {ep.lengths}")
        elif forbidden_shapes is not None and forbidden_shapes.shapes:
            from framework.workpiece import shapes_mask

            if shapes_mask(forbidden_shapes.shapes, lengths[None], "forbidden.shapes")[0]:
                raise TripodError(f"{end}.lengths {ep.lengths} lies inside a forbidden shape")
    fidx = grid.index(lengths)
    cell = nearest_free_cell(prob.free, fidx)
    if cell is None:
        raise TripodError(f"{end}: the grid has no allowed cell at all")
    moved = float(np.linalg.norm(np.array(cell) - fidx))
    return cell, {"given": given, "lengths": lengths.tolist(), "moved_cells": moved, "moved_length": moved * grid.h}


def _check_pose(prob: Problem, pose: np.ndarray, what: str) -> None:
    """A pose must satisfy every constraint itself; say which fails and by how much."""
    mech = prob.mechanism
    failed = [f"{cname} fails by {_fmt(float(v))}" for cname, v in mech.workspace_violations(pose).items() if float(v) > 0]
    if failed:
        raise TripodError(f"{what} is outside the workspace: " + "; ".join(failed))
    if prob.workpiece is not None and prob.clearance > 0:
        xy = mech.tool_xy(pose)
        if clearance_blocked(prob.workpiece, prob.clearance, xy)[0]:
            d = float(prob.workpiece.clearance(xy))
            raise TripodError(
                f"{what} is too close to the workpiece: clearance {_fmt(d)} < required {_fmt(prob.clearance)} (short by {_fmt(prob.clearance - d)})"
            )


def nearest_free_cell(free: np.ndarray, fidx: np.ndarray) -> tuple[int, ...] | None:
    """The allowed cell nearest (Euclidean, index units) to a fractional index."""
    if not free.any():
        return None
    shape = np.array(free.shape)
    c = np.clip(np.rint(fidx), 0, shape - 1).astype(int)
    r = 0
    best = None
    while True:
        lo, hi = np.maximum(c - r, 0), np.minimum(c + r, shape - 1)
        sl = tuple(slice(a, b + 1) for a, b in zip(lo, hi, strict=True))
        cells = np.argwhere(free[sl]) + lo
        if len(cells):
            d = np.linalg.norm(cells - fidx, axis=1)
            k = int(np.argmin(d))
            # any cell outside this box is at least r + 0.5 - |fidx - c| away
            if best is None or d[k] < best[0]:
                best = (float(d[k]), tuple(int(v) for v in cells[k]))
            if best[0] <= r:
                return best[1]
        if np.all(lo == 0) and np.all(hi == shape - 1):
            return best[1] if best else None
        r = max(2 * r, 1)
