"""What a picture of a mechanism draws: base joints, the rods' moving ends, the platform."""

from __future__ import annotations

import numpy as np

from framework.base.errors import TripodError


def linkage(mech, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Base joints ``(m, 2)``, the rods' moving ends ``(m, 2)`` and the platform polygon."""
    if mech.kind == "planar_3rpr":
        plat = mech.platform_points(pose)
        return mech.base_points(), plat, plat
    if mech.kind == "two_rod":
        return mech.pivots(), np.repeat(np.asarray(pose)[None, :2], 2, axis=0), None
    raise TripodError(f"no drawing for mechanism '{mech.kind}'")
