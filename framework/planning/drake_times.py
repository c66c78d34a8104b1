"""Piece times from Drake's restriction with nonlinear derivative bounds (docs/gcs.md).

``GcsTrajectoryOptimization.SolveConvexRestriction`` over the corridor's pieces with
``AddNonlinearDerivativeBounds`` (acceleration, d^2 r/ds^2 / h^2 within the limits) and
``AddContinuityConstraints(1)`` (continuous velocity) is a non-convex programme in the
times h; Drake hands it to a nonlinear solver (SNOPT in the PyPI wheel), which answers
locally: started from nothing it often stops at a poor local optimum, started from the
convex search's curve (``framework.planning.bezier_corridor``) it improves on it within a second.
Only its times are used: the linear programme then finds the curve for those times (and
scales them until it is feasible), so the result keeps the linear programme's guarantees
whatever the nonlinear solver's tolerances.
"""

from __future__ import annotations

import numpy as np

from framework.space.boxes import Boxes


def snopt_times(boxes: Boxes, seq: list[int], start: np.ndarray, goal: np.ndarray, v: float,
                a: float, order: int, margin: float, init: tuple[np.ndarray, np.ndarray],
                seconds: float = 60.0, major_iterations: int = 10_000,
                accept_limit: bool = False, minor_iterations: int = 500) -> tuple[np.ndarray | None, str]:
    """Times ``(len(seq),)`` of a rest-to-rest curve through the pieces (index units, limits
    ``v``, ``a``), SNOPT started from the curve ``init = (control points (N, order + 1, m),
    times (N,))``; or ``(None, reason)`` when SNOPT finds none within ``seconds``. With
    ``accept_limit``, the last times of a run stopped by ``major_iterations`` are proposed
    too (the caller's linear programme checks and scales them). ``minor_iterations`` bounds
    the minor iterations of each major one (SNOPT's "Minor iterations limit", 500 by
    default): 100 made it converge in fewer seconds on the corridors measured (docs/gcs.md)."""
    from pydrake.geometry.optimization import GraphOfConvexSetsOptions
    from pydrake.solvers import SolutionResult

    gcs, verts = _program(boxes, seq, start, goal, v, a, order, margin)
    graph = gcs.graph_of_convex_sets()
    by_ends = {(e.u().id(), e.v().id()): e for e in graph.Edges()}
    edges = [by_ends[(u.id(), w.id())] for u, w in zip(verts[:-1], verts[1:], strict=True)]
    opts = GraphOfConvexSetsOptions()
    try:
        # a first call of one iteration gives a result over the restriction's variables,
        # which then carries the initial guess
        opts.restriction_solver_options = _snopt_options(1, seconds, 1)
        guess = graph.SolveConvexRestriction(edges, opts)
        ctrl, h = init
        values = [np.asarray(start, float), *(np.append(c.ravel(), t) for c, t in zip(ctrl, h, strict=True)),
                  np.asarray(goal, float)]
        for vx, val in zip(verts, values, strict=True):
            for var, x in zip(vx.x()[: len(val)], val, strict=True):  # an end point's own
                guess.SetSolution(var, float(x))  # time variable keeps its value
        opts.restriction_solver_options = _snopt_options(major_iterations, seconds, 100 * major_iterations,
                                                         minor_iterations)
        res = graph.SolveConvexRestriction(edges, opts, guess)
    except RuntimeError as e:
        return None, f"drake: {e}"
    solver = res.get_solver_id().name() if res.get_solver_id() is not None else "?"
    if not res.is_success() and not (accept_limit and res.get_solution_result() == SolutionResult.kIterationLimit):
        return None, f"{solver} ended with {res.get_solution_result()}"
    h = np.array([res.GetSolution(vx.x())[-1] for vx in verts[1:-1]])
    if not res.is_success():
        solver = f"{solver} (iteration limit)"
    if not np.all(h > 0):
        return None, f"{solver}: a piece of non-positive time"
    return h, solver


def _snopt_options(major: int, seconds: float, minor: int, minor_per_major: int = 500):
    from pydrake.solvers import SnoptSolver, SolverOptions

    so = SolverOptions()
    sid = SnoptSolver().solver_id()
    so.SetOption(sid, "Major iterations limit", int(major))
    so.SetOption(sid, "Iterations limit", int(minor))
    so.SetOption(sid, "Time limit", float(seconds))
    so.SetOption(sid, "Minor iterations limit", int(minor_per_major))
    return so


def _program(boxes: Boxes, seq: list[int], start: np.ndarray, goal: np.ndarray, v: float,
             a: float, order: int, margin: float):
    """The GCS program over the pieces; returns it and the path's vertices (source, pieces,
    target)."""
    from pydrake.geometry.optimization import HPolyhedron, Point
    from pydrake.planning import GcsTrajectoryOptimization

    m = len(start)
    gcs = GcsTrajectoryOptimization(m)
    regions = [HPolyhedron.MakeBox(*boxes.region(b, margin)) for b in seq]
    n = len(regions)
    main = gcs.AddRegions(regions, [(i, i + 1) for i in range(n - 1)], order=order, h_min=1e-4,
                          h_max=float(np.max(boxes.hi - boxes.lo + 1)) / v * 4 + 10 / np.sqrt(a))
    src = gcs.AddRegions([Point(np.asarray(start, float))], order=0)
    tgt = gcs.AddRegions([Point(np.asarray(goal, float))], order=0)
    gcs.AddEdges(src, main, edges_between_regions=[(0, 0)]).AddZeroDerivativeConstraints(1)
    gcs.AddEdges(main, tgt, edges_between_regions=[(n - 1, 0)]).AddZeroDerivativeConstraints(1)
    gcs.AddTimeCost(1.0)
    main.AddVelocityBounds(-v * np.ones(m), v * np.ones(m))
    main.AddNonlinearDerivativeBounds(-a * np.ones(m), a * np.ones(m), 2)
    main.AddContinuityConstraints(1)
    return gcs, [src.Vertices()[0], *main.Vertices(), tgt.Vertices()[0]]
