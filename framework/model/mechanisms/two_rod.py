"""A point positioned by two rods from two fixed pivots: a real mechanism with m = 2.

Pivots at ``(-d/2, 0)`` and ``(d/2, 0)``; the pose is the point ``(x, y)``. Forward
kinematics is the intersection of two circles (two solutions, mirror images in the pivot
line); the aspect picks one side. Used for the paper's two-link illustrations when a
workpiece in the plane is wanted.
"""

from __future__ import annotations

import numpy as np

from framework.base.errors import TripodError
from framework.model.mechanisms.base import Mechanism


class TwoRod(Mechanism):
    """Two drives of lengths in ``[lmin, lmax]`` from pivots ``d`` apart.

    ``J = l1 l2 det(d(l1, l2)/d(x, y)) = d y``: singular on the pivot line; the aspect
    (+1: y > 0, -1: y < 0) with margin ``aspect * J >= jmin``.
    """

    kind = "two_rod"
    m = 2
    pose_names = ("x", "y")

    def __init__(self, d: float = 1.0, lmin: float = 0.2, lmax: float = 1.5, jmin: float = 0.05, aspect: int = 1) -> None:
        if d <= 0:
            raise TripodError(f"mechanism.d: must be positive (got {d})")
        if not 0 <= lmin < lmax:
            raise TripodError(f"mechanism: need 0 <= lmin < lmax (got lmin={lmin}, lmax={lmax})")
        if aspect not in (1, -1):
            raise TripodError(f"mechanism.aspect: must be 1 or -1 (got {aspect})")
        if jmin < 0:
            raise TripodError(f"mechanism.jmin: must be >= 0 (got {jmin})")
        self.d, self.lmin, self.lmax, self.jmin, self.aspect = float(d), float(lmin), float(lmax), float(jmin), int(aspect)

    def params(self) -> dict:
        return {"d": self.d, "lmin": self.lmin, "lmax": self.lmax, "jmin": self.jmin, "aspect": self.aspect}

    def pivots(self) -> np.ndarray:
        return np.array([[-self.d / 2, 0.0], [self.d / 2, 0.0]])

    def ik(self, poses: np.ndarray) -> np.ndarray:
        poses = np.asarray(poses, dtype=float)
        diff = poses[..., None, :2] - self.pivots()
        return np.hypot(diff[..., 0], diff[..., 1])

    def fk_all(self, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Circle intersection: x = (l1^2 - l2^2) / (2d), y = +-sqrt(l1^2 - (x + d/2)^2)."""
        lengths = np.asarray(lengths, dtype=float).reshape(-1, 2)
        l1, l2 = lengths[:, 0], lengths[:, 1]
        x = (l1 * l1 - l2 * l2) / (2 * self.d)
        h2 = l1 * l1 - (x + self.d / 2) ** 2
        ok = h2 >= 0
        y = np.sqrt(np.maximum(h2, 0.0))
        poses = np.stack([np.stack([x, y], 1), np.stack([x, -y], 1)], axis=1)
        valid = np.stack([ok, ok], axis=1)
        poses[~valid] = np.nan
        return poses, valid

    def jacobian(self, poses: np.ndarray) -> np.ndarray:
        return self.d * np.asarray(poses, dtype=float)[..., 1]

    def ik_sym(self, q):
        import casadi as ca

        d2 = self.d / 2
        return ca.vertcat(ca.sqrt((q[0] + d2) ** 2 + q[1] ** 2), ca.sqrt((q[0] - d2) ** 2 + q[1] ** 2))

    def jacobian_sym(self, q):
        return self.d * q[1]

    def in_aspect(self, poses: np.ndarray) -> np.ndarray:
        return self.aspect * self.jacobian(poses) > 0

    def workspace_violations(self, poses: np.ndarray) -> dict[str, np.ndarray]:
        lengths = self.ik(poses)
        tol = 1e-9 * (self.lmax - self.lmin)
        return {
            "rod length below lmin": (np.max(self.lmin - lengths, axis=-1) - tol).clip(0),
            "rod length above lmax": (np.max(lengths - self.lmax, axis=-1) - tol).clip(0),
            "aspect margin aspect*J >= jmin": (self.jmin - self.aspect * self.jacobian(poses)).clip(0),
        }
