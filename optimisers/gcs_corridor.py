"""``gcs_corridor``: smooth or shortest paths inside a corridor of boxes along the input.

The corridor is a chain of maximal boxes of allowed cells grown around the cells the input
passes through (``framework.space.boxes.corridor``; where the input crosses between cells
that share only an edge or a corner, boxes that touch there,
``framework.planning.corridor_cross``), within the grid's box. Inside it:

- without an acceleration limit, Drake's convex restriction of GCS over the box sequence
  with one straight segment per box minimises the paper's eq. 3, F = S_inf + alpha S_2
  (``framework.planning.gcs_programs.solve_restriction``);
- with one (``amax``), order >= 3 Bezier pieces within the velocity and acceleration limits
  minimise the real duration (``framework.planning.bezier_corridor``; the pieces' times from
  IPOPT by default, ``framework.planning.bezier_nlp``). The result is the curve sampled evenly
  in time (every join point included, or two samples just around a crossing), an off-grid
  trajectory whose chords each lie in one box (or cross the edge between two); ``info`` holds the sample times, the duration, the certified bound and the
  curve itself (``info["curve"]``: control points in length units and piece times, for
  ``framework.planning.bezier_corridor.schedule``, the exact executable schedule).

Both are safe by construction; the output is checked with the exact segment test all the
same. The input comes back unchanged, with the reason, when the corridor cannot be built
(e.g. a path through cells that are not allowed), when the solver fails, and when the result
is not better than the input (F, or the duration under the limits).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from framework.base.params import Params
from framework.base.status import Status
from framework.model.drives import DriveLimits
from framework.motion.dynamics import SMOOTH_TOL_STEPS, Motion, path_duration, path_pieces
from framework.motion.objective import PaperObjective
from framework.motion.profiles import rest_to_rest_time
from framework.motion.trajectory import Trajectory
from framework.planning import bezier_corridor as bz
from framework.planning.bezier_nlp import ipopt_times
from framework.planning.corridor_cross import cross_times, crossings, touching_corridor
from framework.planning.drake_times import snopt_times
from framework.planning.gcs_programs import INSTALL_HINT, MARGIN, Units, solve_restriction
from framework.planning.refiner import Refiner, RefineResult
from framework.problem import Problem
from framework.problem.evaluate import ends_duration_bound
from framework.space.boxes import Boxes
from framework.space.safety import path_safety

#: relative tolerance of the bisection that gives the local solver its feasible start
START_TOL = 3e-2

#: a curve this much (relative) below the input's floor skips timing the input itself
#: (TOPP-RA's own discretisation stays far inside it)
FLOOR_MARGIN = 1e-3

#: least speed (of ``vmax``) across each plane of a join between boxes that only touch
CROSS_SPEED = 0.05


class GcsCorridorRefiner(Refiner):
    """Convex restriction of Drake's GCS in a corridor of maximal boxes along the input.

    Parameters
    ----------
    amax: drive acceleration limit (length units / s^2); None = the problem's
        (``Problem.limits``: its objective's, else ``drives.amax``).
    mode: ``"auto"``: the real duration when there is an acceleration limit, else the
        paper's F (order-1 segments); ``"paper"``: F whatever the limits; ``"duration"``:
        the real duration (an acceleration limit is then required). "Never worse" is in the
        mode's measure. A jerk limit is not imposed (the input comes back with that reason).
    order: Bezier order of the pieces under an acceleration limit (>= 3).
    pieces: pieces per corridor box; None: two (one with SNOPT, whose time grows fast with
        the pieces, docs/gcs.md), or more in a short corridor so that it has at least
        ``min_pieces``.
    min_pieces: the fewest pieces of a corridor when ``pieces`` is None.
    sample_rate: samples per second of the output trajectory (evenly spaced in time, every
        join point included).
    rounds: failures after which a piece's time is final in the coordinate descent.
    max_lps: budget of linear programmes of the time search.
    time_search: ``"ipopt"`` (default): one nonlinear programme over control points and
        times on IPOPT (CasADi; ``framework.planning.bezier_nlp``), started from the curve
        of the bisection, proposes the times; ``"snopt"``: the same from Drake's restriction
        with ``AddNonlinearDerivativeBounds`` (SNOPT, slower); the linear programme checks
        and scales the proposed times (the convex search runs instead when the local solver
        gives nothing shorter); ``"descent"``: the convex search alone (bisection,
        coordinate descent). Without CasADi, ``"ipopt"`` runs as ``"snopt"``.
    ipopt_iterations: IPOPT's iteration limit (its last point is still proposed).
    split_iterations: IPOPT's iteration limit after ``split``.
    snopt_seconds: SNOPT's time limit.
    snopt_iterations: SNOPT's major iteration limit; at the limit its last times are still
        proposed (the linear programme checks and scales them).
    snopt_minor: SNOPT's minor iterations per major one ("Minor iterations limit").
    split: after the local solver, split every piece in two (the same curve) and run it again
        from there; kept when shorter. None: with SNOPT, and with IPOPT through edge or corner
        crossings (one piece per box there, where two from the start converge slowly).
    margin: index units by which join points keep off the edges of their join regions.
    """

    name = "gcs_corridor"
    requires = ("pydrake",)
    install = INSTALL_HINT

    class Params(Params):
        amax: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
        mode: Literal["auto", "paper", "duration"] = "auto"
        order: Annotated[int, Field(ge=3)] = 3
        pieces: Annotated[int, Field(ge=1)] | None = None
        min_pieces: Annotated[int, Field(ge=1)] = 16
        sample_rate: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 30.0
        rounds: Annotated[int, Field(ge=0)] = 4
        max_lps: Annotated[int, Field(ge=1)] = 600
        time_search: Literal["descent", "ipopt", "snopt"] = "ipopt"
        snopt_seconds: Annotated[float, Field(gt=0)] = 60.0
        snopt_iterations: Annotated[int, Field(ge=1)] = 50
        snopt_minor: Annotated[int, Field(ge=1)] = 100
        ipopt_iterations: Annotated[int, Field(ge=1)] = 100
        split_iterations: Annotated[int, Field(ge=1)] = 40
        split: bool | None = None
        margin: Annotated[float, Field(gt=0, lt=0.25)] = MARGIN


    def _limits(self, problem: Problem) -> DriveLimits:
        """The problem's drive limits (its objective's, else its scene's; framework/motion/dynamics.py);
        ``amax`` given here overrides."""
        lim = problem.limits
        if self.amax is not None:
            lim = DriveLimits(lim.vmax, self.amax, lim.jmax)
        return lim

    def times_exact_ends(self, problem: Problem) -> bool:
        """Exact ends in the real-duration mode (the paper's F is a grid path's measure)."""
        return self.mode != "paper" and self._limits(problem).amax is not None

    def improve(self, problem: Problem, trajectory: Trajectory) -> RefineResult:
        idx = trajectory.index_coords(problem.grid)
        boxes, why = touching_corridor(problem.free, idx)
        if boxes is None:
            return _unchanged(trajectory, "gave_up", f"no corridor: {why}")
        limits = self._limits(problem)
        info = {"boxes": len(boxes), "drives": limits.describe()}
        if self.mode == "paper" or (self.mode == "auto" and limits.amax is None):
            return self._paper(problem, trajectory, boxes, idx, info)
        if limits.amax is None:
            return _unchanged(trajectory, "gave_up", "mode 'duration' needs an acceleration limit (amax)", info)
        if limits.jmax is not None:
            return _unchanged(trajectory, "gave_up", "a jerk limit (drives.jmax) is not supported", info)
        return self._drives(problem, trajectory, boxes, idx, limits, info)

    def _paper(self, problem: Problem, traj: Trajectory, boxes: Boxes, idx: np.ndarray, info: dict) -> RefineResult:
        if len(crossings(boxes, list(range(len(boxes))))):
            return _unchanged(traj, "gave_up", "no corridor for order-1 segments: the path passes between cells "
                              "that share only an edge or a corner (the duration mode crosses there)", info)
        units = Units(problem.grid.h, problem.vmax, problem.alpha)
        sol = solve_restriction(boxes, idx[0], idx[-1], units, self.margin)
        info.update(solver=sol.solver, solver_seconds=sol.seconds)
        if not sol.success:
            return _unchanged(traj, "solver_failed", sol.message, info)
        if not _safe(problem, sol.points):
            return _unchanged(traj, "solver_failed", "the solution is not segment-safe", info)
        out = Trajectory(problem.grid.lengths(sol.points))
        paper = PaperObjective(problem.alpha, units.vmax)  # what the restriction minimises
        f_in, f_out = paper.path_cost(traj.lengths), paper.path_cost(out.lengths)
        info.update(objective_in=f_in, objective_out=f_out)
        if not f_out < f_in:
            return _unchanged(traj, "not_improved", f"F {f_out:.9g} is not below the input's {f_in:.9g}", info)
        return RefineResult(out, Status.ok, "", info=info, iterations=1)

    def _drives(self, problem: Problem, traj: Trajectory, boxes: Boxes, idx: np.ndarray,
                limits: DriveLimits, info: dict) -> RefineResult:
        res = self._times(problem, boxes, idx, limits, info)
        bound = ends_duration_bound(problem, traj.lengths)
        info.update(lps=res.solves, duration_bound=bound, **res.info)
        if res.ctrl is None:
            return _unchanged(traj, "solver_failed", res.info.get("reason", "no curve"), info)
        ctrl_idx, piece_times = bz.polish(res.ctrl, res.h, idx[0], idx[-1], limits.vmax / problem.grid.h,
                                          limits.amax / problem.grid.h)
        t, _ = bz.sample(ctrl_idx, piece_times, self.sample_rate)
        # every box holds the same number of pieces
        cross = crossings(boxes, np.repeat(np.arange(len(boxes)), len(piece_times) // len(boxes)).tolist())
        t = cross_times(t, piece_times, lambda tt: bz.evaluate(ctrl_idx, piece_times, tt)[1], cross)
        pts = bz.evaluate(ctrl_idx, piece_times, t)[0]
        if not _safe(problem, pts):
            return _unchanged(traj, "solver_failed", "the sampled curve is not segment-safe", info)
        T = float(piece_times.sum())
        ctrl = problem.grid.lengths(ctrl_idx.reshape(-1, problem.m)).reshape(ctrl_idx.shape)
        info.update(duration_dynamic=T, gap_dynamic=T / bound - 1 if bound > 0 else math.nan,
                    times=t, curve={"control_points": ctrl, "piece_times": piece_times})
        t_in = _input_duration(problem, traj, limits, T, info)
        if not T < t_in:
            return _unchanged(traj, "not_improved", f"duration {T:.6g} s is not below the input's {t_in:.6g} s", info)
        motion = Motion((bz.BezierPiece(ctrl, piece_times),), limits)
        out = Trajectory(problem.grid.lengths(pts), motion=motion)
        return RefineResult(out, Status.ok, "", info=info, iterations=res.solves)

    def _times(self, problem: Problem, boxes: Boxes, idx: np.ndarray, limits: DriveLimits,
               info: dict) -> bz.LPResult:
        """The pieces' times and curve. ``time_search="ipopt"``: IPOPT started from the
        corridor's shortest order-1 path with one trapezoid's times (no linear programme
        first); ``"snopt"``: SNOPT started from the curve of a bisection on a common scale of
        those times. The proposed times are checked and scaled by the linear programme;
        with ``split``, the solver runs again with every piece split in two, started from the
        first curve. The convex search (bisection, coordinate descent) runs for
        ``"descent"``, and when the local solver gives nothing."""
        v, a = limits.vmax / problem.grid.h, limits.amax / problem.grid.h  # index units
        search = self.time_search
        if search == "ipopt" and not _has_casadi():
            search, info["time_search"] = "snopt", "snopt (casadi is not installed)"
        # IPOPT converges with two pieces per box, and with one through edge or corner crossings
        touching = len(crossings(boxes, list(range(len(boxes))))) > 0
        per_box = 1 if search == "snopt" or touching else 2
        pieces = self.pieces or max(per_box, math.ceil(self.min_pieces / len(boxes)))
        seq = np.repeat(np.arange(len(boxes)), pieces).tolist()
        info["pieces"] = len(seq)
        cor = self._corridor(boxes, seq, idx, v)
        joins = _order1_joins(problem, boxes, idx, self.margin)
        w0 = _initial_times(boxes, joins, pieces, v, a)
        res = None
        if search == "ipopt" and joins is not None:
            res = self._local(search, cor, v, a, (bz.polyline_control(joins, pieces, self.order), w0),
                              math.inf, 0, info, search)
        elif search != "descent":  # SNOPT, and IPOPT when the order-1 restriction failed
            start = bz.min_time(cor, w0, v, a, rounds=0, tol=START_TOL)
            if start.ctrl is None:
                return start
            res = self._local(search, cor, v, a, (start.ctrl, start.h), float(start.h.sum()), start.solves,
                              info, search) or start
        split = self.split if self.split is not None else search == "snopt" or touching
        if res is not None and split:
            seq2 = np.repeat(seq, 2).tolist()
            cor2 = self._corridor(boxes, seq2, idx, v)
            res2 = self._local(search, cor2, v, a, (bz.split_pieces(res.ctrl), np.repeat(res.h / 2, 2)),
                               float(res.h.sum()), res.solves, info, f"{search}_split", self.split_iterations)
            if res2 is not None:
                info["pieces"] = len(seq2)
                return res2
        if res is not None and (search != "snopt" or "history" in res.info and len(res.info["history"]) > 1):
            return res
        return bz.min_time(cor, w0, v, a, self.rounds, max_solves=self.max_lps)

    def _corridor(self, boxes: Boxes, seq: list[int], idx: np.ndarray, v: float) -> bz.Corridor:
        return bz.Corridor(boxes, seq, idx[0], idx[-1], self.order, self.margin, crossings(boxes, seq), CROSS_SPEED * v)

    def _local(self, search: str, cor: bz.Corridor, v: float, a: float, init: tuple[np.ndarray, np.ndarray],
               beat: float, solves: int, info: dict, key: str, iterations: int | None = None) -> bz.LPResult | None:
        """The local solver's times started from the curve ``init = (control points, times)``,
        scaled until the linear programme finds their curve; None when that is not shorter
        than ``beat``."""
        if search == "ipopt":
            guess, note = ipopt_times(cor, v, a, init, iterations or self.ipopt_iterations)
        else:
            guess, note = snopt_times(cor.boxes, cor.seq, cor.start, cor.goal, v, a, self.order, self.margin,
                                      init, self.snopt_seconds, self.snopt_iterations,
                                      accept_limit=True, minor_iterations=self.snopt_minor)
        info[key] = note if guess is None else f"{note}: {float(guess.sum()):.6g} s"
        if guess is None:
            return None
        counter = [solves]
        scale, ctrl = bz.scale_up(cor, guess, v, a, 1e-4, counter)
        if ctrl is None or not scale * guess.sum() < beat:
            return None
        return bz.LPResult(ctrl, scale * guess, counter[0], {"history": [beat, float(scale * guess.sum())]})


def _has_casadi() -> bool:
    import importlib.util

    return importlib.util.find_spec("casadi") is not None


def _input_duration(problem: Problem, traj: Trajectory, limits: DriveLimits, T: float, info: dict) -> float:
    """The input's duration as a result row measures it (``path_duration``: rest at sharp
    corners, TOPP-RA along blended curves, so an already smooth input is not judged by its
    corners), or its floor when ``T`` is clearly below that: the drives rest at every sharp
    corner (``path_pieces``), and a rest-to-rest motion takes at least the rest-to-rest time
    of its largest drive displacement (docs/gcs.md), which costs no TOPP-RA."""
    L = np.asarray(traj.lengths, dtype=float)
    floor = float(sum(rest_to_rest_time(float(np.abs(L[j] - L[i]).max()), limits) for i, j in path_pieces(L)))
    if T < floor * (1 - FLOOR_MARGIN):
        info["duration_input_floor"] = floor
        return floor
    t_in = path_duration(L, limits, smooth_tol=SMOOTH_TOL_STEPS * problem.grid.h)
    info["duration_input"] = t_in
    return t_in


def _order1_joins(problem: Problem, boxes: Boxes, idx: np.ndarray, margin: float) -> np.ndarray | None:
    """The join points ``(len(boxes) + 1, m)`` of the corridor's shortest order-1 path (the
    paper's F, Drake's restriction), or None when the restriction fails."""
    sol = solve_restriction(boxes, idx[0], idx[-1], Units(problem.grid.h, problem.vmax, problem.alpha), margin)
    return np.asarray(sol.info["joins"], dtype=float) if sol.success else None


def _initial_times(boxes: Boxes, joins: np.ndarray | None, pieces: int, v: float, a: float) -> np.ndarray:
    """Piece times of one rest-to-rest trapezoid (``v``, ``a``) of the Chebyshev arc length
    along the corridor's shortest order-1 path (``joins``; the boxes' sizes without it), each
    box's share split evenly over its pieces; a floor of the time to cross a cell from rest
    keeps short pieces feasible."""
    if joins is not None:
        cheb = np.abs(np.diff(joins, axis=0)).max(axis=1)
    else:
        cheb = np.maximum(boxes.hi - boxes.lo + 1, 1).max(axis=1).astype(float)
    s = np.concatenate([[0.0], np.cumsum(np.repeat(cheb / pieces, pieces))])
    t = trapezoid_time(s, s[-1], v, a)
    return np.maximum(np.diff(t), 2 * math.sqrt(1.0 / a) / pieces)


def trapezoid_time(s: np.ndarray, total: float, v: float, a: float) -> np.ndarray:
    """When a rest-to-rest trapezoid over ``total`` (limits ``v``, ``a``) reaches ``s``."""
    s = np.asarray(s, dtype=float)
    ramp = min(v * v / (2 * a), total / 2)  # distance of each ramp
    vp = math.sqrt(2 * a * ramp)  # peak speed
    t_ramp = vp / a
    cruise = (total - 2 * ramp) / vp if vp > 0 else 0.0
    up = np.sqrt(2 * np.clip(s, 0, ramp) / a)
    mid = t_ramp + (s - ramp) / vp if vp > 0 else 0 * s
    down = t_ramp + cruise + t_ramp - np.sqrt(2 * np.clip(total - s, 0, ramp) / a)
    return np.where(s <= ramp, up, np.where(s >= total - ramp, down, mid))


def _safe(problem: Problem, pts: np.ndarray) -> bool:
    pt_ok, seg_ok = path_safety(problem.free, pts)
    return bool(pt_ok.all() and seg_ok.all())


def _unchanged(traj: Trajectory, status: str, message: str, info: dict | None = None) -> RefineResult:
    info = dict(info or {})
    info["message"] = message
    return RefineResult(traj, Status(status), f"input returned unchanged: {message}", info=info)


