"""``casadi_time``: a minimum-time optimal control problem on CasADi/IPOPT, warm-started from
the input's motion (docs/duration_refiners.md, "casadi_time").

Per drive a double integrator (constant acceleration per interval), or a triple one (constant
jerk) when the scene sets ``jmax``; ``intervals`` intervals whose lengths are free, equal
within each box of the corridor (``times: per_box``); ``|v| <= vmax``, ``|a| <= amax``, ``|j| <= jmax``; rest at both ends at the input's own end
lengths (the exact requested lengths when the input carries them). Safety ``boxes`` holds
every interval inside one box of a corridor of allowed cells along the input (linear
constraints, ``ocp``), through edge and corner crossings too (``corridor``); ``clearance``
uses the smooth signed distance of B of ``optimisers.casadi_relaxation``. One call takes at
most ``max_iter`` IPOPT iterations per round (deterministic), or about ``seconds`` when a
wall-clock budget is given (IPOPT's wall-time limit and the rounds); the compiled solver is kept
in the Space's cache for every call of the same shape.

After IPOPT the motion is rebuilt from its controls with exact ends and scaled in time until
the limits hold exactly (``motion``); it is sampled (every knot and ``samples`` points per
interval) and must pass the exact segment test, the FK margins (``R`` and ``jmin``, or the
input's own smallest values where those are lower) and, on certified B, the certified
verdict (framework/space/certified/verdict.py). It must also be faster than the input and not
below the certified duration bound; otherwise the input comes back with the reason. The
output carries its exact ``Motion``: rows and schedules use it.
"""

from __future__ import annotations

import functools
import math
import time
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from framework.base.params import Params
from framework.base.status import Status
from framework.motion.dynamics import Motion, motion_of
from framework.motion.trajectory import Trajectory
from framework.planning.refiner import Refiner, RefineResult
from framework.problem import Problem
from framework.problem.evaluate import ends_duration_bound
from framework.space.boxes import touching_corridor
from optimisers.casadi_time import motion as mo
from optimisers.casadi_time import warm as wm
from optimisers.casadi_time.corridor import touch_knots, touch_samples
from optimisers.casadi_time.ocp import Scaled, solve
from optimisers.casadi_time.sequence import box_sequence, excess, regions

#: an input this close to the certified bound (relative) returns at once: nothing to gain
AT_BOUND = 1e-4

#: the share of ``seconds`` one IPOPT solve may take (``max_wall_time``); a further round
#: starts only when the last one fits in what is left
WALL_SHARE = 0.7

#: the worst distance (cells) of the equal-interval warm start outside its boxes above which
#: the knots are fitted to the corridor instead (``knots``)
FIT_EXCESS = 0.5

#: index units by which an interval keeps off the faces of its box
BOX_MARGIN = 1e-3

#: larger margins (index units) for the next round after a motion that broke the FK margins
#: between grid points (grid-mode B certifies the grid points only)
WIDER_MARGINS = (0.03, 0.1)


class CasadiTimeRefiner(Refiner):
    """Minimum-time OCP (multiple shooting, free final time) inside a corridor of boxes or
    under the smooth clearance of B; never slower than the input, never unsafe.

    Parameters
    ----------
    intervals: intervals of constant acceleration (jerk with ``jmax``).
    safety: ``boxes`` (each interval inside one corridor box, linear) or ``clearance``
        (the smooth signed distance of B at the knots and interval midpoints).
    max_iter, tol: IPOPT's iteration limit and convergence tolerance.
    samples: samples per interval of the output trajectory (the exact test runs on them).
    rounds: most solves; each next one starts from the best motion so far, with the box of
        every interval chosen again from it, and the rounds stop when one gains under 1e-6
        (or the budget has no room for one more).
    times: ``per_box``: one length per run of intervals held in the same box (equal within
        a run; ``boxes`` only), so the time spent in each box is free; ``one``: all equal
        (``dt = T / N``); ``interval``: every length free.
    seconds: an optional wall-clock budget of one call (IPOPT stops at 0.7 of it, a further
        round starts only when the last one fits); results then depend on the machine's
        load, so the default is none (deterministic: ``max_iter`` bounds the work).
    verbose: show IPOPT's output.
    fit: fit the warm start's knots to the corridor (``knots``) where the equal intervals lie
        more than ``FIT_EXCESS`` cells outside their boxes (``boxes``, not ``times: one``).
    """

    name = "casadi_time"
    needs_amax = True
    exact_ends = True
    requires = ("casadi",)

    class Params(Params):
        intervals: Annotated[int, Field(ge=10, le=5000)] = 120
        safety: Literal["boxes", "clearance"] = "boxes"
        max_iter: Annotated[int, Field(ge=1, le=100000)] = 100
        tol: Annotated[float, Field(gt=0, lt=1, allow_inf_nan=False)] = 1e-8
        samples: Annotated[int, Field(ge=1, le=64)] = 4
        rounds: Annotated[int, Field(ge=1, le=20)] = 1
        times: Literal["one", "per_box", "interval"] = "per_box"
        seconds: Annotated[float, Field(gt=0, le=3600, allow_inf_nan=False)] | None = None
        verbose: bool = False
        fit: bool = True


    def ipopt_options(self) -> dict:
        """IPOPT's options (docs/duration_refiners.md says which ones matter)."""
        return {"max_iter": self.max_iter, "tol": self.tol, "constr_viol_tol": 1e-9,
                "acceptable_tol": 1e-5, "acceptable_iter": 4, "acceptable_constr_viol_tol": 1e-7,
                "acceptable_obj_change_tol": 1e-8, "linear_solver": "mumps", "mu_strategy": "adaptive",
                "bound_relax_factor": 0.0, "warm_start_init_point": "yes", "mu_init": 1e-4,
                "warm_start_bound_push": 1e-8, "warm_start_bound_frac": 1e-8,
                "warm_start_slack_bound_push": 1e-8, "warm_start_slack_bound_frac": 1e-8,
                "print_level": 5 if self.verbose else 0, "sb": "yes"} | (
                    {} if self.seconds is None else {"max_wall_time": WALL_SHARE * self.seconds})

    def improve(self, problem: Problem, trajectory: Trajectory) -> RefineResult:
        self._t0 = time.perf_counter()
        self._margin = BOX_MARGIN
        limits = problem.limits
        pieces = motion_of(problem, trajectory)  # timed once (TOPP-RA for a path of points)
        t_in = float(sum(p.duration for p in pieces))
        bound = ends_duration_bound(problem, trajectory.lengths)
        info: dict = {"duration_input": t_in, "duration_bound": bound, "safety": self.safety}

        def unchanged(status: Status, message: str) -> RefineResult:
            return RefineResult(trajectory, status, f"{message}; input returned unchanged", info=info,
                                iterations=max(0, info.get("solver_iterations", 0)))

        if not t_in > bound * (1 + AT_BOUND):
            return unchanged(Status.not_improved, f"the input ({t_in:.6g} s) is within {AT_BOUND:.0e} of "
                             f"the certified bound ({bound:.6g} s) already")
        order = 3 if limits.jmax is not None else 2
        grid = problem.grid
        sc = Scaled(self.intervals, grid.m, order, grid.h, grid.lmin, limits, t_in)
        floor = functools.cache(lambda: _floor(problem, trajectory))  # only when R or jmin is broken
        info["rounds"] = []
        # the solvers of B's problems outlive the call: one per shape and limits, a few at most
        self._cache = {"solvers": problem.space.cache.setdefault("casadi_time_solvers", {})}
        warm = self._warm(problem, trajectory, pieces, sc)
        best, why, status = self._rounds(problem, trajectory, sc, warm, floor, info)
        # an input timed from its points alone (e.g. resting at its corners): its path too
        if (best is None or not best.duration < t_in) and trajectory.motion is None \
                and self._left() > 0.5 * (self.seconds or math.inf):
            info["warm_path"] = True
            other, why2, status2 = self._rounds(problem, trajectory, sc, wm.from_path(trajectory, sc), floor, info)
            if other is not None and (best is None or other.duration < best.duration):
                best, why, status = other, why2, status2
        info.update({k: v for k, v in info["rounds"][-1].items() if k != "duration"})
        if best is None:
            return unchanged(status, why)
        T = best.duration
        info["duration"] = T
        if not T < t_in:
            return unchanged(Status.not_improved, f"the OCP's motion ({T:.6g} s) is not faster than the "
                             f"input ({t_in:.6g} s)")
        if T < bound * (1 - 1e-9):
            return unchanged(Status.gave_up, f"the OCP's motion ({T:.6g} s) is below the certified "
                             f"duration bound ({bound:.6g} s): its ends are not those the bound covers")
        pts = _samples(best, self.samples, trajectory, problem.grid.h)
        out = Trajectory(pts, motion=Motion((best,), limits))
        return RefineResult(out, Status.ok, f"{T:.6g} s (input {t_in:.6g} s, bound {bound:.6g} s), "
                            f"{len(info['rounds'])} round(s) of IPOPT",
                            info=info, iterations=sum(r.get("solver_iterations", 0) for r in info["rounds"]))

    def _rounds(self, problem: Problem, trajectory: Trajectory, sc: Scaled, warm: dict, floor, info: dict):
        """At most ``rounds`` solves, each from the best motion so far: ``(best piece or None,
        why, status)``; they stop when a round gains under 1e-6. A solve whose motion breaks
        the FK margins is repeated with the boxes shrunk further (``WIDER_MARGINS``; not
        counted as a round)."""
        best, why, status = None, "", Status.gave_up
        last, r = 0.0, 0
        while r < self.rounds:
            if info["rounds"] and self._left() < last:  # the budget has no room for another solve
                info["budget_stop"] = True
                break
            t0 = time.perf_counter()
            piece, why_r, status_r, rinfo = self._round(problem, trajectory, sc, warm, floor, r)
            info["rounds"].append(rinfo)
            last = time.perf_counter() - t0
            gain = piece is not None and (best is None or piece.duration < best.duration * (1 - 1e-6))
            if gain:
                best = piece
                if r + 1 < self.rounds:  # the next round's warm start, only when there is one
                    warm = self._warm(problem, trajectory, [piece], sc)
            elif best is None:
                why, status = why_r, status_r
            wider = [w for w in WIDER_MARGINS if w > self._margin]
            if not gain and rinfo.get("margins_failed") and wider:  # again, further off the faces
                self._margin = wider[0]
                continue
            if not gain:
                break
            r += 1
        return best, why, status

    def _warm(self, problem: Problem, trajectory: Trajectory, pieces: list, sc: Scaled) -> dict:
        """The warm start from the motion ``pieces``: knots fitted to the corridor when there
        is one and the lengths may differ (``warm.fitted_warm``), else equal intervals."""
        if len(pieces) == 1 and isinstance(pieces[0], mo.PolyPiece) and pieces[0].N == sc.N:
            warm = wm.from_piece(problem, pieces[0], sc)
        else:
            warm = wm.from_motion(pieces, trajectory, sc)
        boxes, _ = self._corridor(problem, trajectory) if self.safety == "boxes" else (None, "")
        if boxes is None or self.times == "one" or not self.fit:
            return warm
        upper = np.array(problem.free.shape, dtype=float) - 1
        points = wm.warm_points(warm, sc)
        seq, misses = box_sequence(boxes, points, self._margin, upper)
        if seq is not None and excess(boxes, points, seq, self._margin, upper) <= FIT_EXCESS:
            warm["dp"] = (self._margin, seq, misses)  # ``_safety`` uses this sequence
            return warm
        ends = problem.grid.index(np.asarray(trajectory.lengths, dtype=float)[[0, -1]])
        return wm.fitted_warm(pieces, ends, sc, boxes, self._margin, upper) or warm

    def _corridor(self, problem: Problem, trajectory: Trajectory):
        """The corridor of boxes along the input (once per call): ``(boxes, why)``."""
        if "corridor" not in self._cache:
            self._cache["corridor"] = touching_corridor(problem.free, trajectory.index_coords(problem.grid))
        return self._cache["corridor"]

    def _left(self) -> float:
        """Seconds left of the budget ``seconds`` of this call (inf without one)."""
        if self.seconds is None:
            return math.inf
        return self.seconds - (time.perf_counter() - self._t0)

    def _round(self, problem: Problem, trajectory: Trajectory, sc: Scaled, warm: dict, floor, r: int = 0):
        """One solve from ``warm``: ``(piece, '', ok, info)`` for a safe motion within the
        limits with the input's ends, else ``(None, why, status, info)``."""
        info: dict = {}
        limits = sc.limits
        safety = self._safety(problem, trajectory, sc, warm, info, r)
        if isinstance(safety, str):
            return None, safety, Status.gave_up, info
        L = np.asarray(trajectory.lengths, dtype=float)
        ends = problem.grid.index(L[[0, -1]])
        sol = solve(sc, ends[0], ends[1], warm, safety, self.ipopt_options(), self._cache["solvers"])
        info.update(sol.info)
        failed = Status.gave_up if sol.info["solver_success"] else Status.solver_failed
        if sol.U is None:
            return None, f"IPOPT returned no solution ({sol.info['solver_status']})", Status.solver_failed, info
        U = mo.exact_ends(L[0], L[-1], sol.U, sol.dt, sc.order)
        info["end_correction"] = float(np.abs(U - sol.U).max() / sc.umax)
        piece = mo.within_limits(mo.PolyPiece(L[0], U, sol.dt, sc.order), limits)
        piece.crossings = safety["knots"][2] != 0 if "knots" in safety else None  # (N + 1, m)
        info.update(duration_solver=sol.T, duration=piece.duration, time_scale=piece.duration / sol.T)
        bad = _unsafe(problem, floor, _samples(piece, self.samples, trajectory, problem.grid.h), info)
        info["margins_failed"] = bad.startswith("breaks the FK margins")
        if bad:
            return None, f"the OCP's motion ({piece.duration:.6g} s, IPOPT: {sol.info['solver_status']}) {bad}", failed, info
        return piece, "", Status.ok, info

    def _safety(self, problem: Problem, trajectory: Trajectory, sc: Scaled, warm: dict, info: dict, r: int = 0):
        """The NLP's safety data (``ocp.solve``), or why there is none."""
        if self.safety == "clearance":
            from optimisers.casadi_relaxation import CasadiRefiner

            need = 0.5 * math.sqrt(sc.m)
            upper = np.array(problem.free.shape, dtype=float) - 1
            info["clearance_required_cells"] = need
            if "casadi_grid_field" not in problem.space.cache:  # one field per B (seconds to build)
                problem.space.cache["casadi_grid_field"] = CasadiRefiner._grid_field(problem)
            return {"clearance": (problem.space.cache["casadi_grid_field"], need, upper)}
        boxes, why = self._corridor(problem, trajectory)
        if boxes is None:
            return f"no corridor along the input: {why}"
        upper = np.array(problem.free.shape, dtype=float) - 1
        margin = self._margin
        info["box_margin"] = margin
        if warm.get("margin") == margin:  # knots fitted to the corridor (``knots``)
            seq, misses = warm["box"], 0
        elif warm.get("dp", (None,))[0] == margin:
            seq, misses = warm["dp"][1:]
        else:
            seq, misses = box_sequence(boxes, wm.warm_points(warm, sc), margin, upper)
        if seq is None:
            return "no sequence of overlapping corridor boxes joins the ends"
        info.update(boxes=len(boxes), boxes_used=int(len(np.unique(seq))), warm_outside=misses)
        lo, hi = regions(boxes, margin, upper)
        times = self.times
        info["times"] = times
        sc.seg = None
        if times == "per_box" and warm.get("margin") == margin:
            sc.seg = warm["run"]
        elif times == "per_box":  # one time variable per run of intervals in one box
            sc.seg = np.concatenate([[0], np.cumsum(seq[1:] != seq[:-1])]).astype(np.int64)
        elif times == "interval":  # one time variable per interval
            sc.seg = np.arange(sc.N, dtype=np.int64)
        knots = touch_knots(boxes.lo[seq], boxes.hi[seq], margin, upper)
        info["crossings"] = int(knots[2].any(axis=1).sum())
        return {"boxes": (lo[seq], hi[seq]), "knots": knots}


def _samples(piece: mo.PolyPiece, per_interval: int, trajectory: Trajectory, h: float) -> np.ndarray:
    """The motion's positions at every knot and ``per_interval - 1`` times inside each
    interval; the first and last exactly the input's ends. A knot on the plane between two
    touching boxes is replaced by two times just before and after it (``touch_samples``)."""
    t = piece.knots(per_interval)
    cross = getattr(piece, "crossings", None)
    if cross is not None and cross.any():
        k = np.flatnonzero(cross.any(axis=1))
        speed = np.where(cross[k], np.abs(piece.S[k, 1]) / h, np.inf).min(axis=1)
        t = touch_samples(t, piece.t0[k], speed)
    pts = piece.at(t)[0]
    L = np.asarray(trajectory.lengths, dtype=float)
    pts[0], pts[-1] = L[0], L[-1]
    return pts


def _floor(problem: Problem, trajectory: Trajectory) -> tuple[float, float] | None:
    """The FK margins the output keeps: ``R`` and ``jmin``, or the input's own smallest values
    along dense samples where those are lower (B certifies grid points; between them a
    segment can come a little closer). None without FK."""
    if not problem.mechanism.has_fk:
        return None
    cc = problem.continuous_check(trajectory)
    return min(problem.clearance, cc["min_clearance"]), min(problem.mechanism.jmin, cc["min_jacobian"])


def _unsafe(problem: Problem, floor, pts: np.ndarray, info: dict) -> str:
    """Why the sampled motion ``pts`` is not safe ('' when it is): the exact segment test, the
    FK margins (``R`` and ``jmin``, or where those are broken the input's own, ``floor()``:
    computed only then), the certified verdict on certified B."""
    pt_ok, seg_ok = problem.space.path_safety(problem.grid.index(pts))
    if not (pt_ok.all() and seg_ok.all()):
        return f"is not segment-safe ({int((~pt_ok).sum())} points, {int((~seg_ok).sum())} chords)"
    if problem.mechanism.has_fk:
        clr, jac = problem.space.sample_margins(pts)
        info.update(min_clearance=float(clr.min()), min_jacobian=float(jac.min()))
        low = clr.min() < problem.clearance or jac.min() < problem.mechanism.jmin
        if low and (clr.min() < floor()[0] or jac.min() < floor()[1]):
            return (f"breaks the FK margins (clearance {clr.min():.6g} < {floor()[0]:.6g} or aspect*J "
                    f"{jac.min():.6g} < {floor()[1]:.6g})")
    gr = problem.space.grid_result
    if gr is not None and gr.safety == "certified":
        from framework.space.certified.verdict import certified_path_verdict

        if not certified_path_verdict(problem, pts)["certified_safe"]:
            return "is not certified on the certified B"
    return ""
