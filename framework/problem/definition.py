"""The ``Problem``: a space, the endpoints C0 and CK and the objective, built once, frozen.

Plug-ins read ``problem.mechanism, .grid, .free, .start, .goal, .dist, .lower_bound,
.workpiece, .clearance, .objective, .m`` and call ``problem.evaluate(traj)`` and
``problem.trajectory(idx)``. The lower bound is derived in docs/method.md#the-lower-bound.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from framework.base.errors import TripodError
from framework.model.mechanisms import Mechanism
from framework.model.workpiece import Workpiece
from framework.motion.objective import Objective, PaperObjective
from framework.motion.trajectory import Trajectory, metrics
from framework.problem.scene import EndpointSpec, SceneSpec, load_scene
from framework.space.config_space import Space, build_space
from framework.space.grid import GridResult, JointGrid, clearance_blocked
from framework.space.wavefront import distance_field


@dataclass(frozen=True, eq=False)
class Problem:
    """One planning problem: a ``Space``, the endpoint cells C0 and CK, the objective.

    ``start`` and ``goal`` are grid indices of allowed cells; ``start_request`` and
    ``goal_request`` are the joint lengths the scene asked for (from a pose through IK, or
    given as lengths; None for an index endpoint) before snapping to the grid. ``dist`` (the
    wavefront from the goal) is computed on first use.
    """

    name: str
    space: Space
    start: tuple[int, ...]
    goal: tuple[int, ...]
    objective: Objective = field(default_factory=PaperObjective)
    vmax: float = 0.05
    start_request: np.ndarray | None = None
    goal_request: np.ndarray | None = None
    endpoints: dict = field(default_factory=dict)
    spec: SceneSpec | None = None

    def __post_init__(self) -> None:
        for end in ("start", "goal"):
            cell = tuple(int(v) for v in getattr(self, end))
            if len(cell) != self.space.m or not self.space.free[cell]:
                raise TripodError(f"{end} {list(cell)} is not an allowed cell of the grid")
            object.__setattr__(self, end, cell)

    # --- read access of the space ------------------------------------------------------------

    @property
    def mechanism(self) -> Mechanism:
        return self.space.mechanism

    @property
    def grid(self) -> JointGrid:
        return self.space.grid

    @property
    def free(self) -> np.ndarray:
        return self.space.free

    @property
    def workpiece(self) -> Workpiece | None:
        return self.space.workpiece

    @property
    def clearance(self) -> float:
        return self.space.clearance

    @property
    def grid_result(self) -> GridResult | None:
        return self.space.grid_result

    @property
    def m(self) -> int:
        return self.grid.m

    @property
    def alpha(self) -> float:
        """The paper objective's alpha (the scene's, for another objective)."""
        a = getattr(self.objective, "alpha", None)
        return float(a) if a is not None else (self.spec.alpha if self.spec is not None else math.nan)

    @property
    def start_lengths(self) -> np.ndarray:
        return self.grid.lengths(np.array(self.start))

    @property
    def goal_lengths(self) -> np.ndarray:
        return self.grid.lengths(np.array(self.goal))

    def with_free(self, free: np.ndarray) -> Problem:
        """The same problem on other allowed cells (its own wavefront)."""
        return dataclasses.replace(self, space=self.space.with_free(free))

    # --- the wavefront and the bound ----------------------------------------------------------

    @cached_property
    def _wavefront(self) -> tuple[np.ndarray, float]:
        warm_wavefront()
        t0 = time.perf_counter()
        d = distance_field(self.free, self.goal)
        return d, time.perf_counter() - t0

    @property
    def dist(self) -> np.ndarray:
        """Wavefront distance (steps) from the goal over allowed cells; -1 = unreachable."""
        return self._wavefront[0]

    @property
    def dist_seconds(self) -> float:
        """Seconds the wavefront took (NaN until it is computed; compilation excluded)."""
        return self._wavefront[1] if "_wavefront" in self.__dict__ else math.nan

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
        """The objective's certified bound (``Objective.bound``)."""
        return self.objective.bound(self)

    def unreachable_reason(self) -> str:
        comp = int((self.dist >= 0).sum())
        msg = (
            f"the goal {list(self.goal)} cannot be reached from the start {list(self.start)}: they lie in "
            f"different components of the allowed grid (the goal's component has {comp} of "
            f"{int(self.free.sum())} allowed cells)"
        )
        gr = self.grid_result
        if gr is not None and gr.safety == "certified":
            from framework.space.certified.build import unreachable_cause

            msg += unreachable_cause(self)
        return msg

    def require_reachable(self) -> None:
        if not self.reachable:
            raise TripodError(self.unreachable_reason())

    def trajectory(self, idx: np.ndarray) -> Trajectory:
        return Trajectory.from_indices(idx, self.grid)

    # --- evaluation ----------------------------------------------------------------------------

    def poses_along(self, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.space.poses_along(lengths)

    def path_poses(self, lengths: np.ndarray) -> np.ndarray | None:
        return self.space.path_poses(lengths)

    def continuous_check(self, traj: Trajectory, per_cell: int = 4) -> dict:
        return self.space.continuous_check(traj.lengths, per_cell)

    def evaluate(self, traj: Trajectory, continuous: bool = True) -> dict:
        """Metrics, safety, bound and gap of a trajectory (one result row's numbers)."""
        out = metrics(traj.lengths, self.objective, self.vmax, traj.idx, self.grid.h)
        idx = traj.index_coords(self.grid)
        pt_ok, seg_ok = self.space.path_safety(idx)
        lb = self.lower_bound
        ends = self.joins_endpoints(idx)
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
        from framework.motion.dynamics import dynamics_metrics

        out.update(dynamics_metrics(self, traj))
        if self.objective.units == "s":  # the drives' objective is the duration rows report
            out["objective"] = out["duration_dynamic"]
        if continuous:
            from framework.space.certified.verdict import certified_path_verdict

            out.update(self.continuous_check(traj))
            out.update(certified_path_verdict(self, traj.lengths))
        return out

    def joins_endpoints(self, idx: np.ndarray) -> bool:
        """Whether a path (index units) starts at C0 and ends at CK: at the snapped cells or
        at the requested lengths (docs/dynamics.md, exact endpoints)."""
        def at(p: np.ndarray, cell: tuple[int, ...], request: np.ndarray | None) -> bool:
            if np.allclose(p, cell, atol=1e-6):
                return True
            return request is not None and np.allclose(p, self.grid.index(request), atol=1e-6)

        return at(idx[0], self.start, self.start_request) and at(idx[-1], self.goal, self.goal_request)


def write_trajectory(problem: Problem, traj: Trajectory, path: str | Path) -> None:
    """The trajectory CSV: ``l1..lm``, ``i1..im`` on the grid, and the poses where FK exists;
    beside it the sidecar ``TRAJ.meta.json`` (``framework.problem.sidecar``: L, scene, safety)."""
    from framework.motion.trajectory import write_csv
    from framework.problem.sidecar import scene_meta, write_meta

    meta = scene_meta(problem.spec, problem.grid.L) if problem.spec is not None else None
    write_csv(traj, path, problem.path_poses(traj.lengths), problem.mechanism.pose_names)
    if meta is not None:
        write_meta(path, meta)


_WAVEFRONT_WARM: list[bool] = []


def warm_wavefront() -> None:
    """Load the BFS kernels once per process before ``dist`` is timed (numba's kernel load
    takes about 2 s in a fresh process; ``dist_seconds`` is the wavefront alone)."""
    if not _WAVEFRONT_WARM:
        distance_field(np.ones((2, 2, 2), dtype=bool), (0, 0, 0))
        _WAVEFRONT_WARM.append(True)


# --- building ------------------------------------------------------------------------------


def objective_of_scene(spec: SceneSpec) -> Objective:
    """The scene's objective: the real duration under ``drives`` when the scene sets an
    acceleration limit (docs/dynamics.md), else eq. 3 with the scene's alpha and vmax."""
    limits = spec.drive_limits()
    if limits.amax is not None:
        from framework.motion.dynamics import DriveObjective

        return DriveObjective(limits)
    return PaperObjective(spec.alpha, spec.vmax)


def build_problem(spec: SceneSpec, base: Path | str = ".", name: str | None = None, L: int | None = None,
                  use_cache: bool = True, objective: Objective | None = None) -> Problem:
    """Scene spec -> Problem: builds (or loads) B, resolves and snaps the endpoints."""
    space = build_space(spec, base, L, use_cache)
    ends = {end: resolve_endpoint(space, getattr(spec, end), end, spec) for end in ("start", "goal")}
    return Problem(
        name=name or spec.name or "scene", space=space, start=ends["start"][0], goal=ends["goal"][0],
        objective=objective or objective_of_scene(spec), vmax=spec.vmax,
        start_request=ends["start"][2], goal_request=ends["goal"][2],
        endpoints={end: v[1] for end, v in ends.items()}, spec=spec,
    )


def load_problem(path: str | Path, L: int | None = None, use_cache: bool = True, overrides: dict | None = None) -> Problem:
    spec, base = load_scene(path, overrides)
    return build_problem(spec, base, name=spec.name or Path(path).stem, L=L, use_cache=use_cache)


def _fmt(v: float) -> str:
    return f"{v:.4g}"


def resolve_endpoint(space: Space, ep: EndpointSpec, end: str,
                     spec: SceneSpec | None = None) -> tuple[tuple[int, ...], dict, np.ndarray | None]:
    """An endpoint -> ``(cell, info, requested lengths)``; the cell is the allowed cell
    nearest the requested lengths (None for an ``index`` endpoint: the cell itself)."""
    if ep.index is not None:
        return _index_endpoint(space, ep, end), {"given": "index", "moved_cells": 0.0, "moved_length": 0.0}, None
    if ep.pose is not None:
        lengths, given = _pose_endpoint(space, ep, end), "pose"
    else:
        lengths, given = _lengths_endpoint(space, ep, end, spec), "lengths"
    fidx = space.grid.index(lengths)
    cell = nearest_free_cell(space.free, fidx)
    if cell is None:
        raise TripodError(f"{end}: the grid has no allowed cell at all")
    moved = float(np.linalg.norm(np.array(cell) - fidx))
    info = {"given": given, "lengths": lengths.tolist(), "moved_cells": moved, "moved_length": moved * space.grid.h}
    return cell, info, lengths


def _index_endpoint(space: Space, ep: EndpointSpec, end: str) -> tuple[int, ...]:
    idx = np.asarray(ep.index)
    if idx.shape != (space.m,):
        raise TripodError(f"{end}.index: need {space.m} integers (got {ep.index})")
    if np.any(idx < 0) or np.any(idx > space.grid.L):
        raise TripodError(f"{end}.index {ep.index} is outside the grid 0..{space.grid.L}")
    if not space.free[tuple(idx)]:
        raise TripodError(f"{end}.index {ep.index} is a forbidden cell of B")
    return tuple(int(i) for i in idx)


def _pose_endpoint(space: Space, ep: EndpointSpec, end: str) -> np.ndarray:
    mech = space.mechanism
    if not mech.has_fk:
        raise TripodError(f"{end}.pose: mechanism '{mech.kind}' has no poses; use 'lengths' or 'index'")
    if len(ep.pose) != mech.pose_dim:
        raise TripodError(f"{end}.pose: need {mech.pose_dim} numbers {list(mech.pose_names)} (got {ep.pose})")
    pose = np.array(ep.pose, dtype=float)
    pose[2:3] = np.radians(pose[2:3])  # phi is given in degrees
    check_pose(space, pose, f"{end}.pose {ep.pose}")
    return np.asarray(mech.ik(pose), dtype=float)


def _lengths_endpoint(space: Space, ep: EndpointSpec, end: str, spec: SceneSpec | None) -> np.ndarray:
    mech = space.mechanism
    lengths = np.asarray(ep.lengths, dtype=float)
    if lengths.shape != (mech.m,):
        raise TripodError(f"{end}.lengths: need {mech.m} numbers (got {ep.lengths})")
    lo, hi = mech.joint_limits()
    for j in range(mech.m):
        if not lo[j] <= lengths[j] <= hi[j]:
            over = lo[j] - lengths[j] if lengths[j] < lo[j] else lengths[j] - hi[j]
            raise TripodError(
                f"{end}.lengths {ep.lengths}: drive {j + 1} length {_fmt(lengths[j])} is outside "
                f"[{_fmt(lo[j])}, {_fmt(hi[j])}] by {_fmt(over)}"
            )
    forbidden = spec.forbidden if spec is not None else None
    if mech.has_fk:
        poses, mask = space.poses_along(lengths[None])
        if not mask.any():
            raise TripodError(f"{end}.lengths {ep.lengths}: no forward-kinematics pose in the chosen aspect")
        for p in poses[0][mask[0]]:
            check_pose(space, p, f"{end}.lengths {ep.lengths}")
    elif forbidden is not None and forbidden.shapes:
        from framework.model.workpiece import shapes_mask

        if shapes_mask(forbidden.shapes, lengths[None], "forbidden.shapes")[0]:
            raise TripodError(f"{end}.lengths {ep.lengths} lies inside a forbidden shape")
    return lengths


def check_pose(space: Space, pose: np.ndarray, what: str) -> None:
    """A pose must satisfy every constraint itself; say which fails and by how much."""
    mech = space.mechanism
    failed = [f"{cname} fails by {_fmt(float(v))}" for cname, v in mech.workspace_violations(pose).items() if float(v) > 0]
    if failed:
        raise TripodError(f"{what} is outside the workspace: " + "; ".join(failed))
    if space.workpiece is not None and space.clearance > 0:
        xy = mech.tool_xy(pose)
        if clearance_blocked(space.workpiece, space.clearance, xy)[0]:
            d = float(space.workpiece.clearance(xy))
            raise TripodError(
                f"{what} is too close to the workpiece: clearance {_fmt(d)} < required "
                f"{_fmt(space.clearance)} (short by {_fmt(space.clearance - d)})"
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
