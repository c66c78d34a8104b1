"""The planar 3-RPR parallel robot ("tripod") of the paper, with exact kinematics.

Base triangle A1A2A3 (circumradius ``theta``) and moving platform B1B2B3 (circumradius
``r``) are equilateral, with vertices at the angles a = (210°, 330°, 90°). Poses are
``(x, y, phi)`` with ``phi`` in radians (scene files give degrees).
"""

from __future__ import annotations

import math

import numpy as np

from framework.base.errors import TripodError
from framework.model.mechanisms.base import Mechanism

ANGLES = np.deg2rad([210.0, 330.0, 90.0])
U = np.stack([np.cos(ANGLES), np.sin(ANGLES)], axis=1)  # unit vectors u_i, (3, 2)


class Planar3RPR(Mechanism):
    """Planar 3-RPR with rod limits, an aspect (sign of J) with margin, and a phi range.

    Parameters
    ----------
    theta, r: circumradii of the base and of the platform.
    lmin, lmax: drive length limits.
    jmin: singularity margin, ``aspect * J >= jmin``.
    aspect: +1 or -1, the sign of J the robot keeps.
    phi_range: optional ``(phi_min, phi_max)`` in degrees, within [-180, 180].
    """

    kind = "planar_3rpr"
    m = 3
    pose_names = ("x", "y", "phi")

    def __init__(
        self,
        theta: float = 1.0,
        r: float = 0.4,
        lmin: float = 0.3,
        lmax: float = 1.3,
        jmin: float = 0.5,
        aspect: int = 1,
        phi_range: tuple[float, float] | None = (0.0, 90.0),
    ) -> None:
        if theta <= 0 or r <= 0:
            raise TripodError(f"mechanism: theta and r must be positive (got theta={theta}, r={r})")
        if not lmin < lmax:
            raise TripodError(f"mechanism: lmin must be < lmax (got lmin={lmin}, lmax={lmax})")
        if lmin < 0:
            raise TripodError(f"mechanism: lmin must be >= 0 (got {lmin})")
        if aspect not in (1, -1):
            raise TripodError(f"mechanism.aspect: must be 1 or -1 (got {aspect})")
        if jmin < 0:
            raise TripodError(f"mechanism.jmin: must be >= 0 (got {jmin})")
        if phi_range is not None:
            lo, hi = (float(v) for v in phi_range)
            if not (-180.0 <= lo < hi <= 180.0):
                raise TripodError(
                    f"mechanism.phi_range: need -180 <= min < max <= 180 degrees (got {list(phi_range)})"
                )
            phi_range = (lo, hi)
        self.theta, self.r = float(theta), float(r)
        self.lmin, self.lmax = float(lmin), float(lmax)
        self.jmin, self.aspect = float(jmin), int(aspect)
        self.phi_range = phi_range

    def params(self) -> dict:
        return {
            "theta": self.theta,
            "r": self.r,
            "lmin": self.lmin,
            "lmax": self.lmax,
            "jmin": self.jmin,
            "aspect": self.aspect,
            "phi_range": list(self.phi_range) if self.phi_range else None,
        }

    @property
    def phi_bounds_rad(self) -> tuple[float, float]:
        lo, hi = self.phi_range if self.phi_range else (-180.0, 180.0)
        return math.radians(lo), math.radians(hi)

    # --- kinematics -------------------------------------------------------------------

    def base_points(self) -> np.ndarray:
        """A1, A2, A3 as rows."""
        return self.theta * U

    def platform_points(self, poses: np.ndarray) -> np.ndarray:
        """B1, B2, B3 for each pose, ``(..., 3, 2)``."""
        poses = np.asarray(poses, dtype=float)
        ang = ANGLES + poses[..., 2:3]
        return poses[..., None, :2] + self.r * np.stack([np.cos(ang), np.sin(ang)], axis=-1)

    def ik(self, poses: np.ndarray) -> np.ndarray:
        """Paper eq. 6: l_i = |B_i - A_i|."""
        d = self.platform_points(poses) - self.base_points()
        return np.hypot(d[..., 0], d[..., 1])

    def fk_all(self, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """All real FK solutions by the closed form of docs/method.md#kinematics (up to 4).

        q = (1/3) sum l_i^2 u_i; |m|^2 = S/6 +- sqrt(S^2/36 - |q|^2);
        cos phi = (theta^2 + r^2 - |m|^2) / (2 theta r); p = M q / |m|^2.
        Solution order: (root +, phi +), (root +, phi -), (root -, phi +), (root -, phi -).
        """
        lengths = np.asarray(lengths, dtype=float).reshape(-1, 3)
        # written out term by term, in the same order as the compiled B kernel, so both
        # round identically near the branch points (disc = 0, |cos phi| = 1)
        s1, s2, s3 = lengths[:, 0] * lengths[:, 0], lengths[:, 1] * lengths[:, 1], lengths[:, 2] * lengths[:, 2]
        s = s1 + s2 + s3
        q = np.stack([(s1 * U[0, 0] + s2 * U[1, 0] + s3 * U[2, 0]) / 3.0,
                      (s1 * U[0, 1] + s2 * U[1, 1] + s3 * U[2, 1]) / 3.0], axis=1)
        disc = s * s / 36.0 - (q[:, 0] * q[:, 0] + q[:, 1] * q[:, 1])
        root = np.sqrt(np.maximum(disc, 0.0))
        th, r = self.theta, self.r
        poses = np.zeros((len(lengths), 4, 3))
        valid = np.zeros((len(lengths), 4), dtype=bool)
        for k, sign in enumerate((1.0, -1.0)):
            m2 = s / 6.0 + sign * root
            c = (th * th + r * r - m2) / (2.0 * th * r)
            ok = (disc >= 0) & (m2 > 0) & (np.abs(c) <= 1.0)
            c = np.clip(c, -1.0, 1.0)
            base_phi = np.arccos(c)
            base_sin = np.sqrt(1.0 - c * c)  # sin(arccos c), without the trig round trip
            for j, ps in enumerate((1.0, -1.0)):
                phi = ps * base_phi
                cp, sp = c, ps * base_sin
                # M = r R(phi) - theta I
                m00, m01, m10, m11 = r * cp - th, -r * sp, r * sp, r * cp - th
                with np.errstate(divide="ignore", invalid="ignore"):
                    x = (m00 * q[:, 0] + m01 * q[:, 1]) / m2
                    y = (m10 * q[:, 0] + m11 * q[:, 1]) / m2
                col = 2 * k + j
                poses[:, col] = np.stack([x, y, phi], axis=1)
                valid[:, col] = ok
        poses[~valid] = np.nan
        return poses, valid

    def jacobian(self, poses: np.ndarray) -> np.ndarray:
        """Paper eq. 7: J = 12 sqrt(3) theta r sin(phi) (theta^2 - 2 theta r cos(phi) + r^2 - x^2 - y^2).

        Equals 8 l1 l2 l3 det(d(l1, l2, l3)/d(x, y, phi)).
        """
        poses = np.asarray(poses, dtype=float)
        x, y, phi = poses[..., 0], poses[..., 1], poses[..., 2]
        th, r = self.theta, self.r
        return (
            12.0
            * math.sqrt(3.0)
            * th
            * r
            * np.sin(phi)
            * (th**2 - 2 * th * r * np.cos(phi) + r**2 - x**2 - y**2)
        )

    def pose_bounds(self) -> list[tuple[int, float, float]]:
        lo, hi = self.phi_bounds_rad
        return [(2, lo, hi)] if self.phi_range else []

    def ik_sym(self, q):
        """Eq. 6 in CasADi: l_i = |(x, y) + r (cos, sin)(a_i + phi) - theta u_i|."""
        import casadi as ca

        legs = []
        for a, u in zip(ANGLES, U, strict=True):
            bx = q[0] + self.r * ca.cos(a + q[2]) - self.theta * u[0]
            by = q[1] + self.r * ca.sin(a + q[2]) - self.theta * u[1]
            legs.append(ca.sqrt(bx**2 + by**2))
        return ca.vertcat(*legs)

    def jacobian_sym(self, q):
        """Eq. 7 in CasADi."""
        import casadi as ca

        th, r = self.theta, self.r
        return 12 * math.sqrt(3) * th * r * ca.sin(q[2]) * (th**2 - 2 * th * r * ca.cos(q[2]) + r**2 - q[0] ** 2 - q[1] ** 2)

    def in_aspect(self, poses: np.ndarray) -> np.ndarray:
        """Poses the robot can be in: the sign of J is the aspect's and phi is in range."""
        poses = np.asarray(poses, dtype=float)
        lo, hi = self.phi_bounds_rad
        phi = poses[..., 2]
        return (self.aspect * self.jacobian(poses) > 0) & (phi >= lo) & (phi <= hi)

    def workspace_violations(self, poses: np.ndarray) -> dict[str, np.ndarray]:
        poses = np.asarray(poses, dtype=float)
        lengths = self.ik(poses)
        tol = 1e-9 * (self.lmax - self.lmin)  # FK -> IK round trips of grid lengths at the limits
        lo, hi = self.phi_bounds_rad
        phi = poses[..., 2]
        return {
            "rod length below lmin": (np.max(self.lmin - lengths, axis=-1) - tol).clip(0),
            "rod length above lmax": (np.max(lengths - self.lmax, axis=-1) - tol).clip(0),
            "aspect margin aspect*J >= jmin": (self.jmin - self.aspect * self.jacobian(poses)).clip(0),
            "phi below phi_range": np.degrees(lo - phi).clip(0),
            "phi above phi_range": np.degrees(phi - hi).clip(0),
        }
