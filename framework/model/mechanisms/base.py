"""The mechanism interface: what the grid, the seeders and the refiners may ask of a robot."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


class Mechanism(ABC):
    """A parallel mechanism with ``m`` drives of lengths in ``[lmin, lmax]``.

    Poses are arrays ``(..., pose_dim)``; joint lengths are arrays ``(..., m)``.
    Mechanisms without forward kinematics (a scene given directly in joint space) have
    ``pose_dim == 0`` and raise ``NotImplementedError`` from ``ik``/``fk_all``.
    """

    kind: str = "abstract"
    m: int
    lmin: float
    lmax: float
    #: names of the pose coordinates (e.g. ("x", "y", "phi")), empty without FK
    pose_names: tuple[str, ...] = ()
    #: the sign of the Jacobian the robot keeps and the margin ``aspect * J >= jmin``
    aspect: int = 1
    jmin: float = 0.0

    @property
    def pose_dim(self) -> int:
        return len(self.pose_names)

    @property
    def has_fk(self) -> bool:
        return self.pose_dim > 0

    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper drive lengths, one entry per drive."""
        return np.full(self.m, self.lmin), np.full(self.m, self.lmax)

    @abstractmethod
    def params(self) -> dict:
        """Everything that defines the mechanism (used for cache keys and reports)."""

    def ik(self, poses: np.ndarray) -> np.ndarray:
        """Inverse kinematics: poses ``(..., pose_dim)`` -> lengths ``(..., m)``."""
        raise NotImplementedError(f"mechanism '{self.kind}' has no inverse kinematics")

    def fk_all(self, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every real forward-kinematics solution.

        Returns ``poses (N, S, pose_dim)`` and ``valid (N, S)`` for lengths ``(N, m)``:
        solution ``s`` of row ``n`` exists where ``valid[n, s]``.
        """
        raise NotImplementedError(f"mechanism '{self.kind}' has no forward kinematics")

    def jacobian(self, poses: np.ndarray) -> np.ndarray:
        """The Jacobian value used for the aspect and the singularity margin, ``(...)``."""
        raise NotImplementedError(f"mechanism '{self.kind}' has no Jacobian")

    def in_aspect(self, poses: np.ndarray) -> np.ndarray:
        """Poses that belong to the chosen aspect (before the margin), ``(...)`` bool.

        These are the poses the robot can be in; a cell with several of them is allowed
        only if every one is safe.
        """
        return np.ones(np.shape(poses)[:-1], dtype=bool)

    def workspace_violations(self, poses: np.ndarray) -> dict[str, np.ndarray]:
        """Per constraint, by how much each pose violates it (0 where it holds)."""
        return {}

    def in_workspace(self, poses: np.ndarray) -> np.ndarray:
        """Poses inside the workspace (every constraint of ``workspace_violations`` holds)."""
        ok = np.ones(np.shape(poses)[:-1], dtype=bool)
        for v in self.workspace_violations(poses).values():
            ok &= v <= 0
        return ok

    def pose_bounds(self) -> list[tuple[int, float, float]]:
        """Box limits on pose coordinates, as ``(coordinate, lo, hi)`` (e.g. the phi range)."""
        return []

    def ik_sym(self, q):
        """Eq. 6 for a CasADi column vector ``q`` (pose_dim): a CasADi vector of m lengths.

        Optional: a continuous refiner uses it to work in pose space; without it, it works
        on joint lengths with a smooth distance field of B.
        """
        raise NotImplementedError

    def jacobian_sym(self, q):
        """The Jacobian of ``jacobian`` for a CasADi vector ``q`` (optional, with ``ik_sym``)."""
        raise NotImplementedError

    @property
    def has_symbolic(self) -> bool:
        return type(self).ik_sym is not Mechanism.ik_sym and type(self).jacobian_sym is not Mechanism.jacobian_sym

    def tool_xy(self, poses: np.ndarray) -> np.ndarray:
        """The point whose clearance from the workpiece is required, ``(..., 2)``."""
        return np.asarray(poses)[..., :2]

    def describe(self) -> str:
        return f"{self.kind}(" + ", ".join(f"{k}={v}" for k, v in self.params().items()) + ")"
