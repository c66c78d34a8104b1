"""A scene given directly in joint coordinates: no forward kinematics, any m."""

from __future__ import annotations

from framework.base.errors import TripodError
from framework.model.mechanisms.base import Mechanism


class JointSpace(Mechanism):
    """``m`` drives of lengths in ``[lmin, lmax]``; forbidden cells come from the scene."""

    kind = "joint_space"

    def __init__(self, m: int = 2, lmin: float = 0.0, lmax: float = 100.0) -> None:
        if int(m) != m or m < 1:
            raise TripodError(f"mechanism.m: must be a positive integer (got {m})")
        if not lmin < lmax:
            raise TripodError(f"mechanism: lmin must be < lmax (got lmin={lmin}, lmax={lmax})")
        self.m, self.lmin, self.lmax = int(m), float(lmin), float(lmax)

    def params(self) -> dict:
        return {"m": self.m, "lmin": self.lmin, "lmax": self.lmax}
