"""Drive limits: the speed, acceleration and jerk bounds every drive shares (docs/dynamics.md).

``DriveLimits(vmax)`` alone is the paper's model (a drive changes speed instantly); with
``amax`` each straight run is a rest-to-rest trapezoid, with ``jmax`` too a double-S profile.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real

from framework.base.errors import TripodError


def _check(name: str, value, optional: bool) -> float | None:
    if value is None:
        if optional:
            return None
        raise TripodError(f"drives.{name} is required (a positive number)")
    if isinstance(value, bool) or not isinstance(value, Real):
        raise TripodError(f"drives.{name} must be a positive number (got {value!r})")
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        raise TripodError(f"drives.{name} must be a positive finite number (got {value!r})")
    return v


@dataclass(frozen=True)
class DriveLimits:
    """``|l_j'| <= vmax``, ``|l_j''| <= amax`` and ``|l_j'''| <= jmax`` for every drive j.

    ``amax`` and ``jmax`` are optional; a jerk limit needs an acceleration limit.
    """

    vmax: float
    amax: float | None = None
    jmax: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "vmax", _check("vmax", self.vmax, optional=False))
        object.__setattr__(self, "amax", _check("amax", self.amax, optional=True))
        object.__setattr__(self, "jmax", _check("jmax", self.jmax, optional=True))
        if self.jmax is not None and self.amax is None:
            raise TripodError("drives.jmax needs drives.amax too (a jerk limit without an acceleration limit)")

    @property
    def model(self) -> str:
        """'velocity' (the paper's), 'trapezoid' (with amax) or 'double_s' (with amax, jmax)."""
        if self.amax is None:
            return "velocity"
        return "trapezoid" if self.jmax is None else "double_s"

    def describe(self) -> dict:
        return {"vmax": self.vmax, "amax": self.amax, "jmax": self.jmax, "model": self.model}


def limits_from_scene(spec) -> DriveLimits:
    """The drive limits of a scene spec: its ``drives`` mapping, else the top-level ``vmax``."""
    d = spec.drives
    if d is None:
        return DriveLimits(spec.vmax)
    return DriveLimits(d.vmax if d.vmax is not None else spec.vmax, d.amax, d.jmax)
