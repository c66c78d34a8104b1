"""Drake's ``GcsTrajectoryOptimization`` over boxes of allowed cells (docs/gcs.md).

Positions are in index units; one straight segment (an order-1 Bezier curve) per box.
``AddVelocityBounds(-v, v)`` with ``v = vmax / h`` per drive makes the shortest time of a
segment its Chebyshev length over ``vmax``, so ``AddTimeCost(vmax)`` is S_inf and
``AddPathLengthCost(alpha h)`` is alpha S_2: the cost is the paper's eq. 3, F = S_inf +
alpha S_2, in the scene's length units.

Each region is the closed box ``[lo - 0.5, hi + 0.5]``. Every edge also keeps its join point
(the last control point of the edge's first box) in the boxes' join region shrunk by
``margin`` along every direction where it has extent (``framework.space.boxes.shrink_join``), so a
join point touches only cells of the two boxes. After the solve, ``clean_polyline`` puts join
points back into those regions exactly (solver tolerance) and pushes a segment that would run
in a face plane of its box inward by ``margin`` at its midpoint: the polyline is then exactly
segment-safe, which the callers check with ``framework.space.safety.path_safety`` all the same.

pydrake is imported inside the functions: the framework works without it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from framework.space.boxes import Boxes, shrink_join

INSTALL_HINT = "pip install -e '.[gcs]'  (or: pip install drake)"
MARGIN = 1e-6  # index units; above the safety check's merging tolerance (1e-7)


@dataclass
class GcsSolution:
    """A polyline (index units) and how it was found; ``points`` is None on failure."""

    points: np.ndarray | None
    sequence: list[int] = field(default_factory=list)
    cost: float = float("nan")
    success: bool = False
    message: str = ""
    solver: str = ""
    seconds: float = 0.0
    info: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Units:
    """Scene units: grid step ``h``, drive speed ``vmax``, Euclidean weight ``alpha``."""

    h: float
    vmax: float
    alpha: float


def join_region(boxes: Boxes, i: int, j: int, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """The closed join region of boxes ``i`` and ``j`` shrunk by ``margin`` (``shrink_join``),
    within the grid's box when the boxes carry it (``upper``)."""
    jlo = np.maximum(boxes.lo[i], boxes.lo[j]) - 0.5
    jhi = np.minimum(boxes.hi[i], boxes.hi[j]) + 0.5
    jlo, jhi = shrink_join(jlo, jhi, margin)
    upper = getattr(boxes, "upper", None)
    return (jlo, jhi) if upper is None else (np.maximum(jlo, 0.0), np.minimum(jhi, upper))


def build_program(boxes: Boxes, edges: list[tuple[int, int]], start: np.ndarray, goal: np.ndarray,
                  units: Units, margin: float = MARGIN):
    """The GCS program: box regions, directed ``edges`` with their join constraints, a source
    and a target point joined to the boxes that hold them. Returns ``(gcs, main, src, tgt)``."""
    from pydrake.geometry.optimization import HPolyhedron, Point
    from pydrake.planning import GcsTrajectoryOptimization
    from pydrake.solvers import Binding, BoundingBoxConstraint, Constraint

    m = boxes.lo.shape[1]
    gcs = GcsTrajectoryOptimization(m)
    regions = [HPolyhedron.MakeBox(*boxes.region(i)) for i in range(len(boxes))]
    h_max = float(np.max(boxes.hi - boxes.lo + 1)) * units.h / units.vmax * 1.5 + 1.0
    main = gcs.AddRegions(regions, [tuple(map(int, e)) for e in edges], order=1, h_min=0.0,
                          h_max=h_max, name="boxes")
    src = gcs.AddRegions([Point(np.asarray(start, float))], order=0, name="source")
    tgt = gcs.AddRegions([Point(np.asarray(goal, float))], order=0, name="target")
    gcs.AddEdges(src, main, edges_between_regions=[(0, int(i)) for i in _holding(boxes, start, margin)])
    gcs.AddEdges(main, tgt, edges_between_regions=[(int(i), 0) for i in _holding(boxes, goal, margin)])
    v = units.vmax / units.h
    main.AddVelocityBounds(-v * np.ones(m), v * np.ones(m))
    gcs.AddTimeCost(units.vmax)
    gcs.AddPathLengthCost(units.alpha * units.h)
    vid = {vx.id(): k for k, vx in enumerate(main.Vertices())}
    for e in main.Edges():
        jlo, jhi = join_region(boxes, vid[e.u().id()], vid[e.v().id()], margin)
        e.AddConstraint(Binding[Constraint](BoundingBoxConstraint(jlo, jhi), e.xu()[m:2 * m]))
    return gcs, main, src, tgt


def _holding(boxes: Boxes, p: np.ndarray, margin: float) -> np.ndarray:
    p = np.asarray(p, float)
    inside = np.all((p >= boxes.lo - 0.5 + margin) & (p <= boxes.hi + 0.5 - margin), axis=1)
    return np.nonzero(inside)[0]


def _points(traj, m: int) -> np.ndarray:
    """The control points of an order-1 composite trajectory, one row per segment end."""
    pts = [traj.segment(0).control_points()[:, 0]]
    for k in range(traj.get_number_of_segments()):
        pts.append(traj.segment(k).control_points()[:, -1])
    return np.array(pts).reshape(-1, m)


def clean_polyline(boxes: Boxes, seq: list[int], pts: np.ndarray, margin: float = MARGIN) -> np.ndarray:
    """``pts[k] -> pts[k + 1]`` lies in box ``seq[k]``. Join points go exactly into their join
    regions, segments in a face plane of their box bend inward by ``margin``, repeated points
    go."""
    pts = np.array(pts, dtype=float)
    for k in range(1, len(seq)):
        jlo, jhi = join_region(boxes, seq[k - 1], seq[k], margin)
        pts[k] = np.clip(pts[k], jlo, jhi)
    out = [pts[0]]
    for k, b in enumerate(seq):
        p, q = pts[k], pts[k + 1]
        lo, hi = boxes.region(b)
        on = (p == q) & ((p == lo) | (p == hi))
        if on.any():
            mid = 0.5 * (p + q)
            mid[on] = np.where(p[on] == lo[on], lo[on] + margin, hi[on] - margin)
            out.append(mid)
        out.append(q)
    out = np.array(out)
    keep = np.ones(len(out), dtype=bool)
    keep[1:] = np.any(out[1:] != out[:-1], axis=1)
    return out[keep]


def solve_restriction(boxes: Boxes, start: np.ndarray, goal: np.ndarray, units: Units,
                      margin: float = MARGIN) -> GcsSolution:
    """Drake's convex restriction over the box sequence ``0, 1, ..., n - 1`` (consecutive
    boxes must join) from ``start`` (in box 0) to ``goal`` (in the last box)."""
    from pydrake.geometry.optimization import GraphOfConvexSetsOptions

    t0 = time.perf_counter()
    n = len(boxes)
    if not len(_holding(Boxes(boxes.lo[:1], boxes.hi[:1]), start, margin)) or not len(
            _holding(Boxes(boxes.lo[-1:], boxes.hi[-1:]), goal, margin)):
        return GcsSolution(None, message="the start or the goal is not inside the end boxes of the corridor")
    gcs, main, src, tgt = build_program(boxes, [(i, i + 1) for i in range(n - 1)], start, goal,
                                        units, margin)
    active = [src.Vertices()[0], *main.Vertices(), tgt.Vertices()[0]]
    try:
        traj, res = gcs.SolveConvexRestriction(active, GraphOfConvexSetsOptions())
    except RuntimeError as e:
        return GcsSolution(None, message=f"drake: {e}", seconds=time.perf_counter() - t0)
    return _solution(res, traj, boxes, list(range(n)), margin, t0)


def _solution(res, traj, boxes: Boxes, seq: list[int], margin: float, t0: float) -> GcsSolution:
    solver = res.get_solver_id().name() if res.get_solver_id() is not None else ""
    if not res.is_success():
        return GcsSolution(None, seq, message=f"drake: {solver} ended with {res.get_solution_result()}",
                           solver=solver, seconds=time.perf_counter() - t0)
    raw = _points(traj, boxes.lo.shape[1])
    # the composite trajectory has one (possibly zero-length) segment per active vertex:
    # the source point, the boxes, the target point
    pts = np.concatenate([raw[1:2], raw[2:-1]]) if len(raw) == len(seq) + 3 else raw
    if len(pts) != len(seq) + 1:
        return GcsSolution(None, seq, message=f"drake: unexpected trajectory ({len(raw)} points for "
                           f"{len(seq)} boxes)", solver=solver, seconds=time.perf_counter() - t0)
    clean = clean_polyline(boxes, seq, pts, margin)
    return GcsSolution(clean, seq, cost=float(res.get_optimal_cost()), success=True, solver=solver,
                       seconds=time.perf_counter() - t0, info={"joins": pts})


def solve_full(boxes: Boxes, pairs: np.ndarray, start: np.ndarray, goal: np.ndarray, units: Units,
               margin: float = MARGIN, max_rounded_paths: int = 10, rounding_seed: int = 0,
               preprocessing: bool = True,
               on_setup=None) -> GcsSolution:
    """Full GCS (convex relaxation and rounding, Drake's ``SolvePath``) over every box and
    both directions of every join ``pairs``. ``on_setup()`` is called when the solve starts."""
    from pydrake.geometry.optimization import GraphOfConvexSetsOptions

    t0 = time.perf_counter()
    edges = [(int(i), int(j)) for i, j in pairs] + [(int(j), int(i)) for i, j in pairs]
    gcs, main, src, tgt = build_program(boxes, edges, start, goal, units, margin)
    setup = time.perf_counter() - t0
    opts = GraphOfConvexSetsOptions()
    opts.convex_relaxation = True
    opts.preprocessing = bool(preprocessing)
    opts.max_rounded_paths = int(max_rounded_paths)
    opts.rounding_seed = int(rounding_seed)
    if on_setup is not None:
        on_setup()
    t1 = time.perf_counter()
    try:
        traj, res = gcs.SolvePath(src, tgt, opts)
    except RuntimeError as e:
        return GcsSolution(None, message=f"drake: {e}", seconds=time.perf_counter() - t0)
    solve = time.perf_counter() - t1
    info = {"boxes": len(boxes), "edges": len(edges), "setup_seconds": setup, "solve_seconds": solve}
    if not res.is_success():
        return GcsSolution(None, message=f"drake: SolvePath ended with {res.get_solution_result()}",
                           seconds=time.perf_counter() - t0, info=info)
    vid = {vx.id(): k for k, vx in enumerate(main.Vertices())}
    path = gcs.graph_of_convex_sets().GetSolutionPath(src.Vertices()[0], tgt.Vertices()[0], res)
    seq = [vid[e.v().id()] for e in path if e.v().id() in vid]
    sol = _solution(res, traj, boxes, seq, margin, t0)
    sol.info.update(info)
    return sol
