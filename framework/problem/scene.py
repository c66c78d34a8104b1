"""Scene files (YAML) -> a validated ``SceneSpec`` -> a ``Problem``.

See ``experiments/scenes/default.yaml`` for the keys. Relative file paths are resolved
against the scene file's folder.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from framework.base.errors import TripodError, did_you_mean
from framework.base.validation import Strict, load_yaml, validate
from framework.model.mechanisms import JointSpace, Mechanism, Planar3RPR, TwoRod
from framework.model.workpiece import Workpiece, load_matrix, rasterize_shapes, shapes_mask

MECHANISM_KINDS = ("planar_3rpr", "joint_space", "two_rod")
DEFAULT_VMAX = 0.05


class Planar3RPRSpec(Strict):
    kind: Literal["planar_3rpr"]
    theta: float = 1.0
    r: float = 0.4
    lmin: float = 0.30
    lmax: float = 1.30
    jmin: float = Field(0.5, ge=0)
    aspect: Literal[1, -1] = 1
    phi_range: tuple[float, float] | None = (0.0, 90.0)

    def build(self) -> Mechanism:
        return Planar3RPR(self.theta, self.r, self.lmin, self.lmax, self.jmin, self.aspect, self.phi_range)


class JointSpaceSpec(Strict):
    kind: Literal["joint_space"]
    m: int = Field(2, ge=1, le=6)
    lmin: float = 0.0
    lmax: float = 100.0

    def build(self) -> Mechanism:
        return JointSpace(self.m, self.lmin, self.lmax)


class TwoRodSpec(Strict):
    kind: Literal["two_rod"]
    d: float = Field(1.0, gt=0)
    lmin: float = 0.2
    lmax: float = 1.5
    jmin: float = Field(0.05, ge=0)
    aspect: Literal[1, -1] = 1

    def build(self) -> Mechanism:
        return TwoRod(self.d, self.lmin, self.lmax, self.jmin, self.aspect)


class WorkpieceSpec(Strict):
    extent: tuple[float, float, float, float]
    size: tuple[int, int] | None = None
    shapes: list[dict] | None = None
    file: str | None = None
    threshold: float = Field(128.0, ge=0, le=256)

    @model_validator(mode="after")
    def _one_source(self):
        if (self.shapes is None) == (self.file is None):
            raise ValueError("give exactly one of 'shapes' or 'file'")
        if self.shapes is not None and self.size is None:
            raise ValueError("'shapes' need 'size' (pixels along x and y)")
        return self


class ForbiddenSpec(Strict):
    shapes: list[dict] | None = None
    file: str | None = None
    threshold: float = Field(128.0, ge=0, le=256)

    @model_validator(mode="after")
    def _one_source(self):
        if self.shapes is not None and self.file is not None:
            raise ValueError("give 'shapes' or 'file', not both")
        return self


class GridSpec(Strict):
    L: int = Field(128, ge=2)


class EndpointSpec(Strict):
    pose: list[float] | None = None
    lengths: list[float] | None = None
    index: list[int] | None = None

    @model_validator(mode="after")
    def _one(self):
        given = [k for k in ("pose", "lengths", "index") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of 'pose', 'lengths' or 'index'")
        return self


class DrivesSpec(Strict):
    """``drives: {vmax, amax, jmax}``: one set of limits shared by all drives (docs/dynamics.md).

    ``vmax`` may be left out when the scene's top-level ``vmax`` gives it; giving both with
    different values is an error.
    """

    vmax: float | None = Field(None, strict=True)
    amax: float | None = Field(None, strict=True)
    jmax: float | None = Field(None, strict=True)

    @model_validator(mode="after")
    def _limits(self):
        from framework.model.drives import DriveLimits

        try:
            DriveLimits(1.0 if self.vmax is None else self.vmax, self.amax, self.jmax)
        except TripodError as e:
            raise ValueError(str(e).removeprefix("drives.").split(" (got ")[0]) from None
        return self


class SceneSpec(Strict):
    name: str | None = None
    mechanism: Annotated[Planar3RPRSpec | JointSpaceSpec | TwoRodSpec, Field(discriminator="kind")]
    workpiece: WorkpieceSpec | None = None
    forbidden: ForbiddenSpec | None = None
    clearance: float = Field(0.0, ge=0)
    grid: GridSpec = GridSpec()
    #: grid: B tests the grid points (the paper); certified: every joint vector of a cell's voxel
    #: (docs/certified.md)
    safety: Literal["grid", "certified"] = "grid"
    start: EndpointSpec
    goal: EndpointSpec
    alpha: float = Field(0.001, ge=0)
    #: the paper's speed limit; None only while parsing (``drives.vmax`` or 0.05 fill it in)
    vmax: float | None = Field(None, gt=0, allow_inf_nan=False)
    drives: DrivesSpec | None = None

    @field_validator("drives")
    @classmethod
    def _one_vmax(cls, v, info):
        top = info.data.get("vmax")
        if v is not None and v.vmax is not None and top is not None and top != v.vmax:
            raise ValueError(f"vmax {v.vmax} disagrees with the top-level vmax {top}; give one of them")
        return v

    @field_validator("mechanism", mode="before")
    @classmethod
    def _kind(cls, v):
        if isinstance(v, dict):
            kind = v.get("kind")
            if kind is None:
                raise ValueError(f"mechanism needs a 'kind' (one of {', '.join(MECHANISM_KINDS)})")
            if kind not in MECHANISM_KINDS:
                raise ValueError(
                    f"unknown mechanism kind '{kind}'{did_you_mean(kind, MECHANISM_KINDS)}; known: {', '.join(MECHANISM_KINDS)}"
                )
        return v

    @model_validator(mode="after")
    def _consistent(self):
        if self.mechanism.lmin >= self.mechanism.lmax:
            raise ValueError(f"mechanism: lmin must be < lmax (got lmin={self.mechanism.lmin}, lmax={self.mechanism.lmax})")
        if self.mechanism.kind == "joint_space":
            if self.workpiece is not None:
                raise ValueError("a joint_space scene takes 'forbidden', not 'workpiece'")
            for end in ("start", "goal"):
                if getattr(self, end).pose is not None:
                    raise ValueError(f"{end}: a joint_space scene has no poses; use 'lengths' or 'index'")
        elif self.forbidden is not None:
            raise ValueError(f"'forbidden' is for joint_space scenes; a {self.mechanism.kind} scene takes 'workpiece'")
        if self.drives is not None and self.drives.vmax is not None:
            self.vmax = self.drives.vmax
        elif self.vmax is None:
            self.vmax = DEFAULT_VMAX
        return self

    def drive_limits(self):
        """The scene's ``DriveLimits`` (framework/model/drives.py)."""
        from framework.model.drives import limits_from_scene

        return limits_from_scene(self)


def parse_scene(data: dict, source: str = "scene") -> SceneSpec:
    return validate(SceneSpec, data, source)


def load_scene(path: str | Path, overrides: dict | None = None) -> tuple[SceneSpec, Path]:
    """Read and validate a scene file; ``overrides`` are dotted keys (``{"grid.L": 64}``)."""
    path = Path(path)
    data = load_yaml(path)
    if overrides:
        data = apply_overrides(data if isinstance(data, dict) else {}, overrides, str(path))
    return parse_scene(data, str(path)), path.parent


def apply_overrides(data: dict, overrides: dict, source: str) -> dict:
    """Set dotted keys (``grid.L``) in a copy of a scene mapping."""
    data = copy.deepcopy(data)
    for key, value in overrides.items():
        node = data
        parts = key.split(".")
        for p in parts[:-1]:
            if not isinstance(node.get(p, {}), dict):
                raise TripodError(f"{source}: cannot set '{key}': '{p}' is not a mapping")
            node = node.setdefault(p, {})
        node[parts[-1]] = value
    return data


def build_workpiece(spec: WorkpieceSpec, base: Path) -> Workpiece:
    ext = spec.extent
    if spec.shapes is not None:
        A = rasterize_shapes(spec.shapes, ext, spec.size)
    else:
        A = load_matrix(base / spec.file, "workpiece.file", spec.threshold)
        if A.ndim != 2 or min(A.shape) < 2:
            raise TripodError(f"workpiece.file: {base / spec.file} must hold a 2-D matrix of at least 2x2 (got shape {A.shape})")
        if spec.size is not None and tuple(A.shape) != tuple(spec.size):
            raise TripodError(
                f"workpiece.file: {base / spec.file} has {A.shape[0]}x{A.shape[1]} pixels but workpiece.size says {spec.size[0]}x{spec.size[1]}"
            )
    return Workpiece(A, ext)


def joint_forbidden_mask(spec: ForbiddenSpec | None, mech: Mechanism, L: int, base: Path) -> np.ndarray | None:
    """Forbidden cells of a joint_space scene: grid points inside a shape, or a file over the grid."""
    if spec is None:
        return None
    from framework.space.grid import JointGrid

    grid = JointGrid(mech.m, mech.lmin, mech.lmax, L)
    if spec.shapes is not None:
        return shapes_mask(spec.shapes, grid.all_lengths(), where="forbidden.shapes").reshape(grid.shape)
    if spec.file is not None:
        arr = load_matrix(base / spec.file, "forbidden.file", spec.threshold)
        if arr.shape != grid.shape:
            raise TripodError(
                f"forbidden.file: {base / spec.file} has shape {arr.shape}, but the joint grid at L={L} is {grid.shape}"
            )
        return arr
    return None
