"""The configuration space of a scene: mechanism, joint grid, B and the safety tests.

A ``Space`` is what OMPL calls the SpaceInformation: it answers "is this safe?" (point and
segment tests on B, the continuous check through forward kinematics) and knows nothing of
endpoints or cost. A ``Problem`` (``framework.problem``) adds C0, CK and the objective.
Safety is defined in docs/method.md (section "safety"), B in section "grid B".
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Hashable
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from framework.model.mechanisms import Mechanism
from framework.model.workpiece import Workpiece
from framework.space.grid import GridResult, JointGrid
from framework.space.safety import path_safety


@dataclass(frozen=True, eq=False)
class Space:
    """Mechanism, joint grid and allowed cells ``free`` (B == 0), with the workpiece and
    clearance that B was built from (``grid_result``: how it was built, for reports)."""

    mechanism: Mechanism
    grid: JointGrid
    free: np.ndarray
    workpiece: Workpiece | None = None
    clearance: float = 0.0
    grid_result: GridResult | None = None

    @property
    def m(self) -> int:
        return self.grid.m

    @cached_property
    def cache(self) -> dict[Hashable, Any]:
        """Values computed from this space once, by key (a refiner's smooth distance field of
        B): they live as long as the space (docs/architecture.md, state); ``with_free`` gives a
        space with an empty one, and a pickle leaves it behind."""
        return {}

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k != "cache"}

    def with_free(self, free: np.ndarray) -> Space:
        """The same space with other allowed cells (e.g. a region closed off)."""
        free = np.asarray(free, dtype=bool)
        if free.shape != self.free.shape:
            raise ValueError(f"free has shape {free.shape}, the grid is {self.free.shape}")
        return dataclasses.replace(self, free=free, grid_result=None)

    # --- safety on the grid ------------------------------------------------------------------

    def path_safety(self, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Point- and segment-safety of a path in (fractional) index units."""
        return path_safety(self.free, idx)

    # --- through forward kinematics -----------------------------------------------------------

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

    def sample_margins(self, samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per point of ``samples (K, m)``: the smallest workpiece clearance and ``aspect * J``
        over its poses of the aspect (``inf`` clearance without a workpiece, ``-inf`` J for a
        point with no pose of the aspect). Needs FK."""
        poses, mask = self.poses_along(np.asarray(samples, dtype=float))
        J = self.mechanism.aspect * self.mechanism.jacobian(np.nan_to_num(poses))
        jac = np.where(mask, J, np.inf).min(axis=1)
        jac[~mask.any(axis=1)] = -math.inf
        if self.workpiece is not None and self.workpiece.A.any():
            d = self.workpiece.clearance(self.mechanism.tool_xy(np.nan_to_num(poses)))
            clr = np.where(mask, d, np.inf).min(axis=1)
        else:
            clr = np.full(len(samples), math.inf)
        return clr, jac

    def continuous_check(self, lengths: np.ndarray, per_cell: int = 4) -> dict:
        """Smallest clearance and aspect*J along the whole path, from dense samples of every
        segment through FK (every aspect pose counts, as in B). NaN without FK."""
        if not self.mechanism.has_fk:
            return {"min_clearance": math.nan, "min_jacobian": math.nan}
        L = np.asarray(lengths, dtype=float)
        pts = [L[:1]]
        for a, b in zip(L[:-1], L[1:], strict=True):
            steps = max(1, int(math.ceil(np.abs(b - a).max() / self.grid.h * per_cell)))
            s = np.arange(1, steps + 1)[:, None] / steps
            pts.append(a + s * (b - a))
        clr, jac = self.sample_margins(np.concatenate(pts))
        return {"min_clearance": float(clr.min()), "min_jacobian": float(jac.min())}


__all__ = ["Space"]
