"""Job files: a scene without ``start``/``goal`` plus ``program:`` (docs/program.md).

``load_job(path, L)`` reads and checks everything before anything is planned: the scene, every
stage's keys, every approach pose (a workspace pose outside the clearance R whose own cell is
an allowed cell of B), every working line (rods, aspect margin and phi range along the
straight joint-space line; no clearance there, the tool machines) and every ``duration``
(no shorter than the drives allow for the line). Every error is one line naming ``stage I``
(0-based, file order) and the key or constraint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from framework.base.errors import TripodError
from framework.base.validation import Strict, load_yaml, validate
from framework.model.drives import DriveLimits
from framework.motion.profiles import rest_to_rest_time
from framework.problem.build import build_space, resolve_endpoint
from framework.problem.scene import EndpointSpec, SceneSpec, apply_overrides, parse_scene
from framework.space.config_space import Space
from framework.space.grid import clearance_blocked
from framework.space.safety import segments_safe


class StageSpec(Strict):
    start: EndpointSpec
    end: EndpointSpec
    duration: float = Field(ge=0, allow_inf_nan=False)
    reversible: bool = False


class ProgramSpec(Strict):
    stages: list[dict] = Field(min_length=1)
    home: EndpointSpec | None = None
    order: Literal["fixed", "free"] = "free"


@dataclass(frozen=True)
class Target:
    """An approach pose: its exact lengths and the allowed cell whose voxel holds them."""

    name: str
    lengths: np.ndarray
    cell: tuple[int, ...]


@dataclass(frozen=True)
class Stage:
    """One stage: its approach poses (targets), working ``duration`` and ``reversible``."""

    index: int
    start: Target
    end: Target
    duration: float
    reversible: bool

    @property
    def dwell(self) -> bool:
        return bool(np.array_equal(self.start.lengths, self.end.lengths))

    def entry(self, reversed_: bool) -> Target:
        return self.end if reversed_ else self.start

    def exit(self, reversed_: bool) -> Target:
        return self.start if reversed_ else self.end


@dataclass(frozen=True)
class Job:
    """A validated job: the scene, its space (B), the stages, home and the order rule."""

    name: str
    spec: SceneSpec
    space: Space
    stages: tuple[Stage, ...]
    home: Target | None
    order: str
    limits: DriveLimits

    @property
    def n(self) -> int:
        return len(self.stages)


def _split(data, source: str) -> tuple[dict, dict]:
    if not isinstance(data, dict):
        raise TripodError(f"{source}: expected a mapping of keys at the top level")
    if "program" not in data:
        raise TripodError(f"{source}: a job file needs 'program:' (stages, home, order)")
    for key in ("start", "goal"):
        if key in data:
            raise TripodError(f"{source}: a job file has no '{key}' (the stages give the approach poses)")
    scene = {k: v for k, v in data.items() if k != "program"}
    return scene, data["program"]


def _scene_spec(scene: dict, source: str) -> SceneSpec:
    """The scene part, validated as a scene whose start and goal are the first stage's ends
    (only to reuse the scene schema; they are never planned)."""
    ep = {"index": [0]}
    return parse_scene({**scene, "start": ep, "goal": ep}, source)


def parse_program(data: dict, source: str) -> ProgramSpec:
    return validate(ProgramSpec, data if data is not None else {}, f"{source}: program")


def load_job(path: str | Path, L: int | None = None, overrides: dict | None = None,
             use_cache: bool = True) -> Job:
    """Read, validate and resolve a job file (``TripodError``, one line, on any bad input)."""
    path = Path(path)
    data = load_yaml(path)
    if overrides and isinstance(data, dict):
        data = apply_overrides(data, overrides, str(path))
    scene, prog_data = _split(data, str(path))
    prog = parse_program(prog_data, str(path))
    stage_specs = [validate(StageSpec, s, f"{path}: stage {i}") for i, s in enumerate(prog.stages)]
    spec = _scene_spec(scene, str(path))
    space = build_space(spec, path.parent, L, use_cache)
    limits = spec.drive_limits()
    stages = tuple(_stage(space, spec, limits, i, s) for i, s in enumerate(stage_specs))
    home = resolve_target(space, spec, prog.home, "home") if prog.home is not None else None
    return Job(spec.name or path.stem, spec, space, stages, home, prog.order, limits)


def _stage(space: Space, spec: SceneSpec, limits: DriveLimits, i: int, s: StageSpec) -> Stage:
    where = f"stage {i}"
    a = resolve_target(space, spec, s.start, f"{where}.start")
    b = resolve_target(space, spec, s.end, f"{where}.end")
    check_line(space, a.lengths, b.lengths, where)
    travel = float(np.abs(b.lengths - a.lengths).max())
    need = float(rest_to_rest_time(travel, limits))
    if s.duration < need * (1 - 1e-12):
        raise TripodError(f"{where}.duration: {s.duration:g} s is shorter than the drives allow for the "
                          f"stage's line ({need:.6g} s for a travel of {travel:.6g})")
    return Stage(i, a, b, float(s.duration), bool(s.reversible) and travel > 0)


def resolve_target(space: Space, spec: SceneSpec, ep: EndpointSpec, where: str) -> Target:
    """An approach pose -> its exact lengths and cell; the pose must satisfy every constraint
    (``resolve_endpoint`` names the one it breaks) and its own cell must be allowed."""
    if ep.pose is not None and space.mechanism.kind == "joint_space":
        raise TripodError(f"{where}.pose: a joint_space scene has no poses; use 'lengths' or 'index'")
    _, _, lengths = resolve_endpoint(space, ep, where, spec)
    if lengths is None:  # an index endpoint: the cell itself
        lengths = space.grid.lengths(np.asarray(ep.index))
    fidx = space.grid.index(lengths)
    cell = tuple(int(v) for v in np.clip(np.rint(fidx), 0, np.array(space.free.shape) - 1))
    if not space.free[cell] or not segments_safe(space.free, fidx[None], np.array(cell, float)[None])[0]:
        raise TripodError(f"{where}: the approach pose's cell {list(cell)} is not an allowed cell of B "
                          f"({cell_reason(space, cell)})")
    return Target(where, np.asarray(lengths, dtype=float), cell)


def cell_reason(space: Space, cell: tuple[int, ...]) -> str:
    """Which constraint the grid point of a forbidden cell breaks (or why else it is out)."""
    mech = space.mechanism
    q = space.grid.lengths(np.asarray(cell))
    if not mech.has_fk:
        return "a forbidden cell of the joint space"
    poses, mask = space.poses_along(q[None])
    if not mask.any():
        return "no pose of the chosen aspect at the cell's grid point"
    for p in poses[0][mask[0]]:
        bad = [k for k, v in mech.workspace_violations(p).items() if float(v) > 0]
        if bad:
            return f"at the cell's grid point: {bad[0]}"
        if space.workpiece is not None and space.clearance > 0:
            if clearance_blocked(space.workpiece, space.clearance, mech.tool_xy(p))[0]:
                return f"at the cell's grid point: clearance < R = {space.clearance:g}"
    gr = space.grid_result
    return f"forbidden by {gr.safety if gr is not None else 'the'} safety rule of B near the boundary"


def check_line(space: Space, a: np.ndarray, b: np.ndarray, where: str, per_cell: int = 4) -> None:
    """The straight joint-space line ``a -> b`` against the workspace limits (rods, aspect
    margin, phi range; no clearance: the tool machines there)."""
    mech = space.mechanism
    travel = float(np.abs(b - a).max())
    if travel == 0 or not mech.has_fk:
        return  # rod limits hold at the ends, hence on the line (a box is convex)
    n = max(2, int(math.ceil(travel / space.grid.h * per_cell)) + 1)
    t = np.linspace(0.0, 1.0, n)
    pts = a + t[:, None] * (b - a)
    poses, mask = space.poses_along(pts)
    lost = np.flatnonzero(~mask.any(axis=1))
    if len(lost):
        raise TripodError(f"{where}: the stage's straight line leaves the chosen aspect at "
                          f"{t[lost[0]]:.3g} of the way (no pose there)")
    for c, v in mech.workspace_violations(np.nan_to_num(poses)).items():
        v = np.where(mask, v, 0.0).max(axis=1)
        if v.max() > 0:
            k = int(np.argmax(v > 0))
            raise TripodError(f"{where}: the stage's straight line breaks '{c}' by {v[k]:.4g} "
                              f"at {t[k]:.3g} of the way")


__all__ = ["Job", "ProgramSpec", "Stage", "StageSpec", "Target", "check_line", "load_job",
           "resolve_target"]
