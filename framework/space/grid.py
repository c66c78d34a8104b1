"""The joint grid and the hypersurface of constraints B (paper eqs. 13-15, Fig. 7).

``B`` has shape ``(L+1)^m``; the paper stores 1 for forbidden, 0 for allowed (eq. 15).
In memory we keep ``free = (B == 0)`` as a bool array.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass, field

import numpy as np

from framework.base.cache import cache_dir
from framework.base.errors import TripodError
from framework.model.mechanisms import JointSpace, Mechanism, Planar3RPR
from framework.model.workpiece import Workpiece
from framework.space.faithful import _faithful_cells, faithful_free

__all__ = ["BUILDER_VERSION", "MAX_CELLS", "GridResult", "JointGrid", "build_cells", "build_free",
           "build_grid", "cache_dir", "clearance_blocked", "faithful_free", "grid_key", "warm_up"]

#: bump when the builder's output could change, so no stale cache is ever served
#: the wavefront queue holds int32 cell indices
MAX_CELLS = 2**31 - 1

BUILDER_VERSION = 5


@dataclass(frozen=True)
class JointGrid:
    """Indices ``0..L`` per drive: ``L_j = Lmin + idx/L (Lmax - Lmin)`` (eq. 13)."""

    m: int
    lmin: float
    lmax: float
    L: int

    def __post_init__(self) -> None:
        if int(self.L) != self.L or self.L < 2:
            raise TripodError(f"grid.L: must be an integer >= 2 (got {self.L})")
        if not self.lmin < self.lmax:
            raise TripodError(f"grid: lmin must be < lmax (got {self.lmin}, {self.lmax})")
        if (self.L + 1) ** self.m > MAX_CELLS:
            raise TripodError(
                f"grid.L: {self.L} gives (L+1)^{self.m} = {(self.L + 1) ** self.m:,} cells, more than the "
                f"{MAX_CELLS:,} the wavefront's int32 indices allow; use a smaller L"
            )

    @property
    def h(self) -> float:
        """Grid step in length units."""
        return (self.lmax - self.lmin) / self.L

    @property
    def shape(self) -> tuple[int, ...]:
        return (self.L + 1,) * self.m

    def lengths(self, idx: np.ndarray) -> np.ndarray:
        """Eq. 13 (works for fractional indices too)."""
        return self.lmin + np.asarray(idx, dtype=float) / self.L * (self.lmax - self.lmin)

    def index(self, lengths: np.ndarray) -> np.ndarray:
        """Fractional index of lengths (inverse of eq. 13)."""
        return (np.asarray(lengths, dtype=float) - self.lmin) / (self.lmax - self.lmin) * self.L

    def all_lengths(self) -> np.ndarray:
        """Lengths of every cell, ``((L+1)^m, m)`` in C order."""
        g = self.lengths(np.arange(self.L + 1))
        return np.stack(np.meshgrid(*([g] * self.m), indexing="ij"), axis=-1).reshape(-1, self.m)


@dataclass
class GridResult:
    """B with the statistics of its build."""

    free: np.ndarray  # bool (L+1)^m, True = allowed
    grid: JointGrid
    #: cells with 0, 1 and 2+ FK poses in the aspect (None when the mechanism has no FK)
    pose_counts: tuple[int, int, int] | None
    build_seconds: float
    cached: bool = False
    key: str = ""
    meta: dict = field(default_factory=dict)
    #: "grid" (the paper's B) or "certified" (docs/certified.md)
    safety: str = "grid"

    @property
    def B(self) -> np.ndarray:
        """The paper's convention: 1 forbidden, 0 allowed (eq. 15)."""
        return (~self.free).astype(np.uint8)

    def stats(self) -> dict:
        out = {
            "cells": int(self.free.size),
            "allowed": int(self.free.sum()),
            "allowed_fraction": float(self.free.mean()),
            "build_seconds": 0.0 if self.cached else float(self.build_seconds),
            "cached": bool(self.cached),
            "L": self.grid.L,
            "m": self.grid.m,
            "h": self.grid.h,
            "key": self.key,
            "safety": self.safety,
        }
        for k in ("grid_allowed", "grid_seconds", "certify_seconds"):
            if k in self.meta:
                out[k] = self.meta[k]
        if "warmup_seconds" in self.meta and not self.cached:
            out["warmup_seconds"] = float(self.meta["warmup_seconds"])
        if self.pose_counts is not None:
            out["poses_0"], out["poses_1"], out["poses_2plus"] = (int(c) for c in self.pose_counts)
        return out


# --- builders ----------------------------------------------------------------------------


def _counts(count: np.ndarray) -> tuple[int, int, int]:
    c = np.bincount(np.minimum(count.ravel(), 2), minlength=3)
    return int(c[0]), int(c[1]), int(c[2])


def build_free(
    mech: Mechanism,
    grid: JointGrid,
    workpiece: Workpiece | None,
    clearance: float,
    joint_forbidden: np.ndarray | None = None,
) -> tuple[np.ndarray, tuple[int, int, int] | None]:
    """The production builder: vectorised / compiled, same cells as ``faithful_free``."""
    free, pc, _ = build_cells(mech, grid, workpiece, clearance, joint_forbidden)
    return free, pc


def build_cells(
    mech: Mechanism,
    grid: JointGrid,
    workpiece: Workpiece | None,
    clearance: float,
    joint_forbidden: np.ndarray | None = None,
) -> tuple[np.ndarray, tuple[int, int, int] | None, dict]:
    """``build_free`` with what the build did: ``(free, pose_counts, info)``, ``info`` naming
    the builder, the cells and the cells the reference decided (``GridResult.meta["build"]``)."""
    if isinstance(mech, JointSpace):
        free = np.ones(grid.shape, dtype=bool)
        if joint_forbidden is not None:
            free &= ~joint_forbidden
        return free, None, {"builder": "joint_space", "cells": int(free.size), "reference_cells": 0}
    if isinstance(mech, Planar3RPR):
        from framework.space import grid_kernels as kernels

        A, ext, R, D, pad = _workpiece_args(workpiece, clearance)
        lo, hi = mech.phi_bounds_rad
        state, counts = kernels.build_3rpr(
            int(grid.L), float(grid.lmin), float(grid.lmax), float(mech.theta), float(mech.r),
            float(mech.jmin), float(mech.aspect), float(lo), float(hi), A, *ext, R, D, pad,
        )
        pc = [int(c) for c in counts[:3]]
        info = {"builder": "build_3rpr", "cells": int(state.size), "reference_cells": int(counts[3])}
        if counts[3]:
            # cells too close to a threshold to certify (e.g. on the surface l_a = l_b + l_c,
            # where the FK discriminant is 0 up to rounding) are decided by the reference
            flat = state.reshape(-1)
            cells = kernels.cells_with(state, 2, int(counts[3]))
            n_aspect, ok = _faithful_cells(mech, grid, workpiece, clearance, cells)
            flat[cells] = n_aspect.astype(bool) & ok
            pc = [c + int(v) for c, v in zip(pc, np.bincount(np.minimum(n_aspect, 2), minlength=3), strict=True)]
        return state.view(bool), (pc[0], pc[1], pc[2]), info
    free, pc = _build_generic(mech, grid, workpiece, clearance)
    return free, pc, {"builder": "generic", "cells": int(free.size), "reference_cells": 0}


def _edt_key(clearance: float) -> tuple[str, float]:
    """The key of the padded distance transform in ``Workpiece.cache``."""
    return ("padded_distance", float(clearance))


def _workpiece_args(workpiece: Workpiece | None, clearance: float):
    """The kernels' workpiece arguments: C-contiguous bool ``A``, float64 padded distance
    transform ``D`` (computed once per workpiece and clearance and kept on the workpiece:
    builds at several L reuse it), float extent and clearance, int pad."""
    if workpiece is None or clearance <= 0 or not workpiece.A.any():
        return np.zeros((2, 2), dtype=np.bool_), (0.0, 1.0, 0.0, 1.0), 0.0, np.zeros((1, 1)), 0
    key = _edt_key(clearance)
    if key not in workpiece.cache:
        D, pad = workpiece.padded_distance(clearance)
        workpiece.cache[key] = (np.ascontiguousarray(D, dtype=np.float64), int(pad))
    D, pad = workpiece.cache[key]
    A = np.ascontiguousarray(workpiece.A, dtype=np.bool_)
    return A, tuple(float(v) for v in workpiece.extent), float(clearance), D, pad


#: ``clearance_blocked`` scans each point's eq. 9 window directly while the points times the
#: window's pixels stay below this (about 20 ms), instead of building the workpiece's padded
#: distance transform (then kept in ``Workpiece.cache``)
SCAN_BUDGET = 2e7


def clearance_blocked(workpiece: Workpiece | None, clearance: float, xy: np.ndarray) -> np.ndarray:
    """Eqs. 9-11 for many points: True where a forbidden pixel is closer than the clearance.

    A few points (a scene's endpoints) scan the pixels of their eq. 9 window, exactly as
    eqs. 9-11 say; bulk use goes through the padded distance transform, built once per
    workpiece and clearance, and scans only where it is inconclusive. Both give the same
    answer.
    """
    from framework.space import grid_kernels as kernels

    xy = np.ascontiguousarray(np.asarray(xy, dtype=float).reshape(-1, 2))
    if workpiece is None or clearance <= 0 or not workpiece.A.any():
        return np.zeros(len(xy), dtype=bool)
    dx, dy = workpiece.spacing
    window = (2.0 * clearance / dx + 4.0) * (2.0 * clearance / dy + 4.0)
    if len(xy) * window <= SCAN_BUDGET and _edt_key(clearance) not in workpiece.cache:
        ext = tuple(float(v) for v in workpiece.extent)
        return kernels.blocked_points_exact(xy, workpiece.A, *ext, float(clearance))
    A, ext, R, D, pad = _workpiece_args(workpiece, clearance)
    return kernels.blocked_points(xy, A, *ext, R, D, pad)


def _build_generic(mech, grid, workpiece, clearance, chunk: int = 1 << 18):
    """Any mechanism with ``fk_all``: batched FK, conservative over the aspect's poses."""
    lengths = grid.all_lengths()
    free = np.zeros(len(lengths), dtype=bool)
    count = np.zeros(len(lengths), dtype=np.int64)
    for s in range(0, len(lengths), chunk):
        poses, valid = mech.fk_all(lengths[s : s + chunk])
        safe_p = np.nan_to_num(poses)
        asp = valid & mech.in_aspect(safe_p)
        ok = mech.in_workspace(safe_p)
        if workpiece is not None and clearance > 0:
            ok &= ~clearance_blocked(workpiece, clearance, mech.tool_xy(safe_p)).reshape(ok.shape)
        count[s : s + chunk] = asp.sum(axis=1)
        free[s : s + chunk] = (count[s : s + chunk] > 0) & np.all(~asp | ok, axis=1)
    return free.reshape(grid.shape), _counts(count)


# --- cache ---------------------------------------------------------------------------------


_WARM: set[str] = set()


def warm_up(mech: Mechanism) -> float:
    """Pay the once-per-process costs before a build is timed; returns their seconds.

    That is loading the compiled kernels (framework/native, a few milliseconds; nothing is
    compiled at run time; the distance transform of A is one of them, framework/base/native/edt.c).
    ``build_seconds`` is then the build alone.
    """
    if not isinstance(mech, Planar3RPR) or mech.kind in _WARM:
        return 0.0
    t0 = time.perf_counter()
    from framework.space import grid_kernels as kernels

    kernels.load()
    _WARM.add(mech.kind)
    return time.perf_counter() - t0


def grid_key(
    mech: Mechanism,
    grid: JointGrid,
    workpiece: Workpiece | None,
    clearance: float,
    joint_forbidden: np.ndarray | None,
    safety: str = "grid",
    joint_shapes: list | None = None,
) -> str:
    """A hash of everything B depends on, including the builder's version and the safety mode."""
    h = hashlib.sha256()
    h.update(json.dumps({"kind": mech.kind, "params": mech.params(), "L": grid.L,
                         "clearance": float(clearance), "builder": BUILDER_VERSION, "safety": safety,
                         "shapes": joint_shapes if safety == "certified" else None,
                         "certify": _certify_key(grid.L) if safety == "certified" else None},
                        sort_keys=True, default=str).encode())
    if workpiece is not None:
        h.update(workpiece.digest().encode())
    if joint_forbidden is not None:
        h.update(np.packbits(joint_forbidden).tobytes())
    return h.hexdigest()[:20]


def _certify_key(L: int) -> dict:
    from framework.space.certified.build import certify_key

    return certify_key(L)


def build_grid(
    mech: Mechanism,
    L: int,
    workpiece: Workpiece | None = None,
    clearance: float = 0.0,
    joint_forbidden: np.ndarray | None = None,
    use_cache: bool = True,
    safety: str = "grid",
    joint_shapes: list | None = None,
) -> GridResult:
    """B for a scene, loaded from the on-disk cache when it was built before.

    ``safety="certified"`` keeps only the cells whose whole voxel is safe
    (``framework.space.certified``, docs/certified.md); ``joint_shapes`` are a joint_space scene's
    forbidden shapes, tested against whole voxels there.
    """
    lo, hi = mech.joint_limits()
    grid = JointGrid(mech.m, float(lo.min()), float(hi.max()), int(L))
    key = grid_key(mech, grid, workpiece, clearance, joint_forbidden, safety, joint_shapes)
    path = cache_dir() / f"B-{key}.npz"
    if use_cache and path.exists():
        try:
            with np.load(path) as z:
                free = np.unpackbits(z["packed"], count=int(np.prod(grid.shape))).reshape(grid.shape).astype(bool)
                pc = tuple(int(c) for c in z["pose_counts"]) if z["pose_counts"].size else None
                secs = float(z["build_seconds"])
                meta = json.loads(str(z["meta"])) if "meta" in z else {}
            return GridResult(free, grid, pc, secs, cached=True, key=key, meta=meta, safety=safety)
        except Exception:
            pass  # a damaged cache entry is rebuilt
    warm = warm_up(mech)
    meta: dict = {}
    if safety == "certified":
        from framework.space.certified.build import warm_up as warm_certified

        warm += warm_certified()
    t0 = time.perf_counter()
    free, pc, meta["build"] = build_cells(mech, grid, workpiece, clearance, joint_forbidden)
    secs = time.perf_counter() - t0
    if safety == "certified":
        from framework.space.certified.build import certified_free

        t1 = time.perf_counter()
        meta.update(grid_allowed=int(free.sum()), grid_seconds=secs)
        free, info = certified_free(mech, grid, workpiece, clearance, free, joint_shapes)
        meta["certify_seconds"] = time.perf_counter() - t1
        meta["certify_depth"] = info["depth"]
        secs += meta["certify_seconds"]
    if use_cache:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
            np.savez_compressed(tmp, packed=np.packbits(free), build_seconds=secs, meta=json.dumps(meta),
                                pose_counts=np.array(pc if pc else [], dtype=np.int64))
            os.replace(tmp, path)
        except OSError:
            pass  # a read-only cache is not an error
    return GridResult(free, grid, pc, secs, cached=False, key=key, meta={"warmup_seconds": warm, **meta},
                      safety=safety)
