"""Building a ``Problem`` from a scene: B (built or loaded), the endpoints resolved, checked
and snapped to allowed cells, and the objective (docs/method.md, "endpoints")."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from framework.base.errors import TripodError
from framework.motion.objective import Objective, PaperObjective
from framework.problem.definition import Problem
from framework.problem.scene import (
    EndpointSpec,
    SceneSpec,
    build_workpiece,
    joint_forbidden_mask,
    load_scene,
)
from framework.space.config_space import Space
from framework.space.grid import build_grid, clearance_blocked


def build_space(spec: SceneSpec, base: Path | str = ".", L: int | None = None, use_cache: bool = True) -> Space:
    """Scene spec -> Space: the mechanism, the workpiece and B (built or loaded from the cache)."""
    base = Path(base)
    mech = spec.mechanism.build()
    L = int(spec.grid.L if L is None else L)  # --L 0 is an error, not "the scene's L"
    workpiece = build_workpiece(spec.workpiece, base) if spec.workpiece is not None else None
    forbidden = joint_forbidden_mask(spec.forbidden, mech, L, base) if mech.kind == "joint_space" else None
    shapes = spec.forbidden.shapes if spec.forbidden is not None else None
    gr = build_grid(mech, L, workpiece, spec.clearance, forbidden, use_cache=use_cache, safety=spec.safety,
                    joint_shapes=shapes)
    return Space(mech, gr.grid, gr.free, workpiece, spec.clearance, gr)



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
