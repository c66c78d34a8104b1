"""A certified verdict for any trajectory, on or off the grid (docs/certified.md)."""

from __future__ import annotations

import math

import numpy as np

from framework.model.mechanisms import JointSpace

#: extra halvings of a failing piece, on top of the builder's voxel depth
EXTRA_DEPTH = 3


def certified_path_verdict(problem, lengths: np.ndarray) -> dict:
    """The certified box test applied along every segment of the polyline ``lengths`` (K, m).

    Returns ``certified_safe`` (every joint vector on the path has a pose of the aspect with
    phi in range, all of them safe, on the same FK labels throughout) and the worst margins
    it proves: ``certified_min_clearance`` and ``certified_min_jacobian``, lower bounds of
    the clearance and of aspect*J over the whole path (``-inf`` where nothing is proven, NaN
    for a mechanism without FK). For ``joint_space`` the path is certified when it is
    segment-safe on the certified B (the forbidden shapes tested against whole voxels). A
    mechanism without an interval model of its FK gets ``certified_safe = False``.
    """
    from framework.space.certified.build import (
        default_depth,
        mechanism_args,
        warm_up,
        workpiece_args,
    )

    space = getattr(problem, "space", problem)
    mech, grid = space.mechanism, space.grid
    pts = np.ascontiguousarray(np.asarray(lengths, dtype=float).reshape(-1, mech.m))
    if isinstance(mech, JointSpace):
        return {"certified_safe": _joint_verdict(problem, space, pts),
                "certified_min_clearance": math.nan, "certified_min_jacobian": math.nan}
    from framework.model.mechanisms import Planar3RPR, TwoRod
    from framework.space.certified.box_kernels import path_pieces

    if not isinstance(mech, Planar3RPR | TwoRod):
        # no interval model of this mechanism's FK: nothing is proven
        return {"certified_safe": False, "certified_min_clearance": math.nan,
                "certified_min_jacobian": math.nan}
    warm_up()
    kind, fp, cmin, cmax, on = mechanism_args(mech)
    A, ext, D, pad, R = workpiece_args(space.workpiece, space.clearance)
    if len(pts) == 1:
        pts = np.vstack([pts, pts])
    ok, aj, cl, _ = path_pieces(kind, pts, grid.lmin, grid.lmax, grid.h,
                                default_depth(grid.L) + EXTRA_DEPTH, fp, cmin, cmax, on, A, ext, D, pad, R)
    return {"certified_safe": bool(ok) or _safe_on_certified_b(space, pts),
            "certified_min_clearance": float(cl) if R > 0 else math.inf,
            "certified_min_jacobian": float(aj)}


def _safe_on_certified_b(space, pts: np.ndarray) -> bool:
    """A segment-safe path on a certified B is continuously safe: every segment lies in the
    closed voxels it passes through, each of which is proven safe as a whole
    (docs/certified.md). The piecewise test above can fail on such a path where it cuts a
    segment's box across voxels; this is the B's own proof."""
    gr = space.grid_result
    if gr is None or gr.safety != "certified":
        return False
    g = space.grid
    tol = 1e-9 * g.h  # lengths computed from indices may round past the faces
    if np.any(pts < g.lmin - tol) or np.any(pts > g.lmax + tol):  # outside the grid's box
        return False
    pt_ok, seg_ok = space.path_safety(space.grid.index(pts))
    return bool(pt_ok.all() and seg_ok.all())


def _joint_verdict(problem, space, pts: np.ndarray) -> bool:
    from framework.space.certified.build import certified_free
    from framework.space.safety import path_safety

    gr = space.grid_result
    if gr is not None and gr.safety == "certified":
        free = space.free
    else:
        spec = getattr(problem, "spec", None)
        shapes = spec.forbidden.shapes if spec is not None and spec.forbidden is not None else None
        free, _ = certified_free(space.mechanism, space.grid, None, 0.0, space.free, shapes)
    pt_ok, seg_ok = path_safety(free, space.grid.index(pts))
    return bool(pt_ok.all() and seg_ok.all())
