"""Certified B (scene key ``safety: certified``): a cell is allowed only if every joint vector
of its closed voxel is safe. The argument is in ``docs/certified.md``."""

from __future__ import annotations

import math
import os

import numpy as np

from framework.base.errors import TripodError
from framework.model.mechanisms import JointSpace, Mechanism, Planar3RPR, TwoRod
from framework.model.workpiece import Workpiece, distance_transform

#: sub-voxel pieces are bisected until they are at most this fraction of the drive range wide
#: (so the bisection depth is 3 at L = 64, 2 at L = 128) ...
PIECE = 1.0 / 512.0
#: ... on grids coarser than this; from this L on the voxel itself is tested (at L = 256
#: bisecting once more would keep 0.24 % more cells of the default scene, for 1.5x the time)
SUBDIVIDE_BELOW = 256
#: tiles of this many cells per axis are tried as one box first (a power of two)
TILE = 8


#: bump when the certified builder's output could change (it is part of B's cache key)
CERTIFY_VERSION = 2


def certify_key(L: int) -> dict:
    """Everything the certified B depends on beyond the grid-mode B's inputs."""
    return {"version": CERTIFY_VERSION, "depth": default_depth(L), "piece": PIECE, "tile": TILE,
            "fine": FINE}


def default_depth(L: int) -> int:
    """Bisections of a voxel: enough to bring a piece down to ``PIECE`` of the range."""
    if L >= SUBDIVIDE_BELOW:
        return 0
    return max(0, math.ceil(math.log2(1.0 / (L * PIECE)) - 1e-9))


def mechanism_args(mech: Mechanism):
    """``(kind, fp, cmin, cmax, on)`` for the box kernels (``framework/space/certified/box_kernels.py``)."""
    from framework.space.certified.box_kernels import KIND_3RPR, KIND_TWO_ROD

    if isinstance(mech, Planar3RPR):
        fp = np.array([mech.theta, mech.r, mech.jmin, float(mech.aspect)])
        lo, hi = mech.phi_bounds_rad
        cmin, cmax, on = np.zeros(2), np.zeros(2), np.zeros(2, dtype=np.int64)
        # label j = 0 has phi = acos(c) in [0, pi], j = 1 has phi = -acos(c): the range as
        # an interval [u0, u1] of acos(c), i.e. c in [cos u1, cos u0]
        for j, (u0, u1) in enumerate(((max(lo, 0.0), min(hi, math.pi)), (max(-hi, 0.0), min(-lo, math.pi)))):
            if u0 <= u1:
                on[j] = 1
                cmin[j] = -2.0 if u1 >= math.pi else math.cos(u1)
                cmax[j] = 2.0 if u0 <= 0.0 else math.cos(u0)
        return KIND_3RPR, fp, cmin, cmax, on
    if isinstance(mech, TwoRod):
        fp = np.array([mech.d, 0.0, mech.jmin, float(mech.aspect)])
        return KIND_TWO_ROD, fp, np.zeros(2), np.zeros(2), np.zeros(2, dtype=np.int64)
    raise TripodError(f"safety: certified: mechanism '{mech.kind}' has no certified voxel test")


#: the clearance prefilter's lattice is this many times finer than the workpiece's pixels
FINE = 4


def fine_distance(workpiece: Workpiece, R: float, F: int = FINE) -> tuple[np.ndarray, int]:
    """Exact distance from every point of a lattice ``F`` times finer than A's pixels to the
    nearest forbidden pixel point, padded by ``pad`` lattice points (beyond them nothing is
    within R). Computed once per workpiece and R, kept in ``workpiece.cache``."""
    key, store = ("fine_distance", float(R), F), workpiece.cache
    if key not in store:
        dx, dy = workpiece.spacing
        pad = int(math.ceil(R / (min(dx, dy) / F))) + 2 * F
        store[key] = (_cached_lattice(workpiece, pad, F), pad)
    return store[key]


def _cached_lattice(workpiece: Workpiece, pad: int, F: int) -> np.ndarray:
    """The distance lattice of ``fine_distance``, kept on disk beside the cached Bs
    (``cache_dir()/fine_distance``, keyed by the workpiece's digest, ``pad`` and ``F``): a
    later process loads it instead of computing it (a warm ``tripod plan`` or ``check``)."""
    from framework.base.cache import cache_dir

    path = cache_dir() / "fine_distance" / f"{workpiece.digest()}_{pad}_{F}.npy"
    try:
        D = np.load(path, allow_pickle=False)
        M, N = workpiece.A.shape
        if D.shape == ((M - 1) * F + 1 + 2 * pad, (N - 1) * F + 1 + 2 * pad) and D.dtype == np.float64:
            return D
    except (OSError, ValueError):
        pass
    dx, dy = workpiece.spacing
    M, N = workpiece.A.shape
    feat = np.ones(((M - 1) * F + 1 + 2 * pad, (N - 1) * F + 1 + 2 * pad), dtype=bool)
    feat[pad : pad + (M - 1) * F + 1 : F, pad : pad + (N - 1) * F + 1 : F] = ~workpiece.A
    D = distance_transform(feat, (dx / F, dy / F))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp.npy")
        np.save(tmp, D)
        os.replace(tmp, path)
    except OSError:
        pass  # a read-only cache is not an error
    return D


#: no workpiece: empty forbidden-pixel tables (``forbidden_tables`` of a 2 x 2 free A)
NO_PIXELS = np.stack([np.full((2, 2), -1), np.full((2, 2), 2)]).astype(np.int64)


def workpiece_args(workpiece: Workpiece | None, clearance: float):
    """``(A, extent, D, pad, R)``: A's forbidden pixels as index tables
    (``framework.space.certified.box_kernels.forbidden_tables``, kept in ``workpiece.cache``), its
    extent and the fine distance lattice (R = 0: none)."""
    if workpiece is None or clearance <= 0 or not workpiece.A.any():
        return (NO_PIXELS, np.array([0.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]), np.zeros((1, 1)), 0, 0.0)
    from framework.space.certified.box_kernels import extent_args, forbidden_tables

    D, pad = fine_distance(workpiece, clearance)
    if "forbidden_tables" not in workpiece.cache:
        workpiece.cache["forbidden_tables"] = forbidden_tables(workpiece.A)
    ext = extent_args(workpiece.extent, workpiece.A.shape, D.shape[0], int(pad))
    return workpiece.cache["forbidden_tables"], ext, D, int(pad), float(clearance)


def certified_free(
    mech: Mechanism,
    grid,
    workpiece: Workpiece | None,
    clearance: float,
    grid_free: np.ndarray,
    joint_shapes: list[dict] | None = None,
    depth: int | None = None,
) -> tuple[np.ndarray, dict]:
    """The certified B from the grid-mode B ``grid_free``: ``(free, info)``.

    ``info`` has the number of box tests and the bisection depth. For ``joint_space`` the
    forbidden shapes are tested against whole voxels; a forbidden file defines cells, so
    it is kept as it is.
    """
    if isinstance(mech, JointSpace):
        from framework.space.certified.joint import voxels_hit

        free = grid_free.copy()
        if joint_shapes:
            free &= ~voxels_hit(joint_shapes, grid)
        return free, {"tests": int(free.size), "depth": 0}
    from framework.base.native import threads
    from framework.space.certified.box_kernels import certify_grid

    kind, fp, cmin, cmax, on = mechanism_args(mech)
    A, ext, D, pad, R = workpiece_args(workpiece, clearance)
    depth = default_depth(grid.L) if depth is None else int(depth)
    flat = np.ascontiguousarray(grid_free, dtype=bool).reshape(-1).view(np.uint8)
    out, tests = certify_grid(flat, grid.m, grid.L, grid.lmin, grid.lmax, kind, fp, cmin, cmax, on,
                              A, ext, D, pad, R, TILE, depth, threads=threads(int(flat.size)))
    return out.view(bool).reshape(grid.shape), {"tests": int(tests), "depth": depth}


_WARM: list[float] = []


def warm_up() -> float:
    """Load the compiled kernels once per process and run each once, before a build is
    timed; its seconds (about a millisecond: nothing is compiled at run time)."""
    if _WARM:
        return 0.0
    import time

    from framework.space.certified.box_kernels import certify_grid, path_pieces

    t0 = time.perf_counter()
    for kind, fp in ((0, np.array([1.0, 0.4, 0.5, 1.0])), (1, np.array([1.0, 0.0, 0.05, 1.0]))):
        m = 3 if kind == 0 else 2
        args = (fp, np.array([0.0, 1.0]), np.array([2.0, 1.0]), np.array([1, 1], dtype=np.int64),
                NO_PIXELS, np.array([0.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]), np.zeros((1, 1)), 0, 0.0)
        certify_grid(np.ones(3**m, dtype=np.uint8), m, 2, 0.3, 1.3, kind, *args, TILE, 1)
        pts = np.full((2, m), 0.8)
        path_pieces(kind, pts, 0.3, 1.3, 0.1, 1, *args)
    _WARM.append(time.perf_counter() - t0)
    return _WARM[0]


def unreachable_cause(problem) -> str:
    """The clause that names certification when a certified B leaves C0 and CK apart."""
    gr = problem.grid_result
    n_grid = gr.meta.get("grid_allowed")
    kept = f" keeps {int(problem.free.sum())} of the {n_grid} cells allowed in grid mode" if n_grid else ""
    return (f"; the cause is certification: safety: certified{kept}, only those whose whole voxel "
            f"is safe, and that removes every connection (try a larger grid.L, or safety: grid)")
