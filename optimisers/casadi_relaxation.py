"""Continuous relaxation: a CasADi NLP solved with IPOPT, warm-started from a trajectory
(docs/method.md#the-continuous-relaxation).

Objective (eq. 3): ``sum_n t_n + alpha sum_n sqrt(||L_{n+1} - L_n||^2 + eps^2)`` with epigraph
variables ``t_n >= +-(L_{n+1,j} - L_{n,j})`` for the Chebyshev term (handing ``max`` to IPOPT
fails) and a smoothed Euclidean term. C0 and CK are fixed.

3-RPR scenes: the inner points are poses ``(x, y, phi)``; their joint lengths come from the
exact IK (eq. 6) written symbolically. Constraints on every pose: rod limits (eq. 6), the aspect
margin ``aspect * J >= jmin + jacobian_margin`` (eq. 7), the phi range and the workpiece
clearance ``sd(x, y) >= R + margin``, where ``sd`` is a ``casadi.interpolant('bspline')`` of the
signed distance transform of A on its pixel grid (eqs. 9-11).

``joint_space`` scenes: the inner points are joint lengths, and the constraint is
``sd_B(idx) >= 0.5 sqrt(m) + margin`` with ``sd_B`` a bspline interpolant of the signed
distance transform of B (index units, distances between cell centres): at ``0.5 sqrt(m)`` a
point is outside every forbidden voxel.

Two measured necessities (docs/method.md#the-continuous-relaxation): the constraints are also imposed at interior
points of every segment (``interior`` per segment; for poses tied by
``IK(q) = L_n + s (L_{n+1} - L_n)``), and each step has a trust region (Chebyshev step
``<= trust * `` the warm start's step). With constraints at the points only, the solver jumps one
long segment straight across the workpiece.

The solution is reported twice: the continuous one (metrics + a continuous check of dense
samples: FK, clearance, J) and its snap to the grid (grid check). The returned trajectory is
the snapped one when it is segment-safe (after repairing small unsafe pieces) and its objective
does not exceed the input's; otherwise the input is returned unchanged with the reason.
"""

from __future__ import annotations

import math
import time
from typing import Annotated

import numpy as np
from pydantic import Field

from framework.base.params import Params
from framework.base.status import Status
from framework.motion.trajectory import Trajectory
from framework.planning.paths import best_shortcut, guided_descent
from framework.planning.polyline import resample
from framework.planning.refiner import Refiner, RefineResult
from framework.planning.snap import snap_to_grid
from framework.problem import Problem


def _aspect_pose_near(problem: Problem, lengths: np.ndarray, prev: np.ndarray | None) -> np.ndarray | None:
    """The FK pose of the aspect nearest to ``prev`` (continuity of the branch), or None."""
    poses, mask = problem.poses_along(lengths[None])
    cand = poses[0][mask[0]]
    if len(cand) == 0:
        return None
    if prev is None:
        return cand[0]
    return cand[int(np.argmin(np.linalg.norm(cand - prev, axis=1)))]


def _warm_poses(problem: Problem, L0: np.ndarray) -> np.ndarray:
    """FK along the warm start, keeping one branch of the aspect (``(K+1, pose_dim)``)."""
    poses0 = np.zeros((len(L0), problem.mechanism.pose_dim))
    prev = None
    for n in range(len(L0)):
        p = _aspect_pose_near(problem, L0[n], prev)
        poses0[n] = p if p is not None else prev
        prev = poses0[n]
    return poses0


class CasadiRefiner(Refiner):
    """CasADi + IPOPT continuous relaxation of a trajectory (see the module docstring).

    Parameters
    ----------
    n_points: at most this many points; a longer input is resampled (equal arc length) first.
        None keeps every point.
    interior: constraint points inside each segment (at ``s = i / (interior + 1)``).
    trust: Chebyshev step cap as a multiple of the warm start's step (at least ``min_step``
        grid cells before multiplying); ~1.5 as measured (docs/method.md#the-continuous-relaxation).
    margin: extra clearance. 3-RPR: a length added to R (None = R / 30: the continuous
        solution then keeps clearance >= R between the interpolant's pixels; R / 3 makes the
        plain snap safe, as measured (docs/method.md#the-continuous-relaxation), but costs ~1.8 % in Chebyshev length,
        more than repair + shortcut do). joint_space: index cells added to ``0.5 sqrt(m)``
        (None = 0; the continuous path then already stays out of every forbidden voxel).
    jacobian_margin: added to jmin in the aspect constraint (None = 0.1 jmin).
    max_iter, tol: IPOPT options. verbose: show IPOPT's output.
    eps: smoothing of the Euclidean term, in grid steps.
    repair: make an unsafe snapped solution segment-safe (``framework.planning.paths.snap_to_grid``).
    shortcut: replace runs of snapped points by segment-safe chords where that lowers the
        objective (exact DP over the snapped points; removes the jitter of rounding).
    """

    name = "casadi"

    class Params(Params):
        n_points: Annotated[int, Field(ge=3)] | None = 120
        interior: Annotated[int, Field(ge=0)] = 2
        trust: Annotated[float, Field(gt=0)] = 1.5
        min_step: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 1.0
        margin: Annotated[float, Field(ge=0, allow_inf_nan=False)] | None = None
        jacobian_margin: Annotated[float, Field(allow_inf_nan=False)] | None = None
        max_iter: Annotated[int, Field(ge=1)] = 500
        tol: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 1e-6
        verbose: bool = False
        eps: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 1e-3
        repair: bool = True
        shortcut: bool = True


    # --- smooth distance fields ------------------------------------------------------------

    @staticmethod
    def _workpiece_field(problem: Problem, cap: float):
        key, store = ("casadi_workpiece_field", round(cap, 12)), problem.workpiece.cache
        if key not in store:  # building a bspline over ~1e5 pixels takes seconds
            store[key] = CasadiRefiner._build_workpiece_field(problem, cap)
        return store[key]

    @staticmethod
    def _build_workpiece_field(problem: Problem, cap: float):
        """bspline interpolant of the signed distance of A, padded so that every point outside
        its grid is at least ``cap`` away from A, values clipped at ``cap``; returns
        ``(f, lo, hi)`` with the box ``lo..hi`` the query must be clamped to."""
        import casadi as ca
        from scipy.ndimage import distance_transform_edt

        wp = problem.workpiece
        dx, dy = wp.spacing
        pad = int(math.ceil(cap / min(dx, dy))) + 2
        A = np.pad(wp.A, pad, constant_values=False)
        out = distance_transform_edt(~A, sampling=(dx, dy))
        ins = distance_transform_edt(A, sampling=(dx, dy))
        sd = np.minimum(np.where(A, -ins, out), cap)
        xmin, _, ymin, _ = wp.extent
        gx = xmin + dx * (np.arange(A.shape[0]) - pad)
        gy = ymin + dy * (np.arange(A.shape[1]) - pad)
        f = ca.interpolant("sdA", "bspline", [gx, gy], sd.ravel(order="F"))
        return f, np.array([gx[0], gy[0]]), np.array([gx[-1], gy[-1]])

    @staticmethod
    def _grid_field(problem: Problem):
        """bspline interpolant of the signed distance transform of B in index units (cell
        centres; outside the grid counts as allowed, the drive limits bound the variables)."""
        import casadi as ca
        from scipy.ndimage import distance_transform_edt

        pad = 3
        free = np.pad(problem.free, pad, constant_values=True)
        if free.all():
            sd = np.full(free.shape, 10.0 * problem.grid.L)
        else:
            sd = np.where(free, distance_transform_edt(free), -distance_transform_edt(~free))
        axes = [np.arange(n, dtype=float) - pad for n in free.shape]
        return ca.interpolant("sdB", "bspline", axes, sd.ravel(order="F"))

    # --- the NLP ---------------------------------------------------------------------------

    def _solve(self, problem: Problem, L0: np.ndarray) -> dict:
        """Build and solve the NLP warm-started at lengths ``L0 (K+1, m)``; returns a dict with
        the solution lengths, the solver's stats and the wall time."""
        import casadi as ca

        mech, grid = problem.mechanism, problem.grid
        K, m, h = len(L0) - 1, grid.m, grid.h
        opti = ca.Opti()
        t = opti.variable(K)
        step0 = np.abs(np.diff(L0, axis=0)).max(axis=1)
        cap = self.trust * np.maximum(step0, self.min_step * h)
        opti.subject_to(opti.bounded(0, t, cap))
        opti.set_initial(t, step0)
        kind = "poses" if mech.has_fk and mech.has_symbolic else "lengths"
        info: dict = {"formulation": kind}
        model = self._pose_model if kind == "poses" else self._length_model
        Lall, dL = model(opti, problem, L0, info)
        T = ca.repmat(t.T, m, 1)
        opti.subject_to(ca.vec(dL - T) <= 0)  # epigraph: t_n >= +-dL_{n,j}
        opti.subject_to(ca.vec(dL + T) >= 0)
        eps = self.eps * h
        eucl = ca.sum2(ca.sqrt(ca.sum1(dL**2) + eps**2))
        opti.minimize(problem.objective.combine(ca.sum1(t), eucl))  # eq. 3, relaxed
        opts = {"expand": False, "print_time": self.verbose}  # expand=True fails with bspline
        ipopt = {"max_iter": self.max_iter, "tol": self.tol, "print_level": 5 if self.verbose else 0, "sb": "yes"}
        opti.solver("ipopt", opts, ipopt)
        t0 = time.perf_counter()
        try:
            sol = opti.solve()
            Lsol = np.array(sol.value(Lall)).T.reshape(K + 1, m)
            stats = sol.stats()
        except RuntimeError:
            stats = opti.stats()
            Lsol = None
        info.update(
            solve_seconds=time.perf_counter() - t0,
            solver_status=stats.get("return_status", "unknown"),
            solver_success=bool(stats.get("success", False)),
            solver_iterations=int(stats.get("iter_count", -1)),
        )
        info["lengths"] = Lsol
        return info

    def _interior(self) -> list[float]:
        return [i / (self.interior + 1) for i in range(1, self.interior + 1)]

    def _pose_model(self, opti, problem: Problem, L0: np.ndarray, info: dict):
        """Inner points as poses (lengths from the exact IK, eq. 6), with the aspect (eq. 7),
        pose bounds and workpiece clearance imposed at them and inside every segment."""
        import casadi as ca

        mech, K = problem.mechanism, len(L0) - 1
        dim = mech.pose_dim
        q = ca.SX.sym("q", dim)  # SX: the per-point kernels are expanded, only the interpolant stays MX
        ik = ca.Function("ik", [q], [mech.ik_sym(q)])  # eq. 6
        jac = ca.Function("aspect_jacobian", [q], [mech.aspect * mech.jacobian_sym(q)])  # eq. 7
        R = problem.clearance
        margin = R / 30 if self.margin is None else float(self.margin)
        jmargin = 0.1 * mech.jmin if self.jacobian_margin is None else float(self.jacobian_margin)
        need = R + margin
        use_wp = problem.workpiece is not None and problem.workpiece.A.any() and R + margin > 0
        if use_wp:
            sdf, lo, hi = self._workpiece_field(problem, cap=2 * need + 0.02)
        poses0 = _warm_poses(problem, L0)
        Q = opti.variable(dim, K - 1)
        opti.set_initial(Q, poses0[1:-1].T)
        Lin = ik.map(K - 1)(Q)
        Lall = ca.horzcat(ca.DM(L0[0]), Lin, ca.DM(L0[-1]))
        opti.subject_to(opti.bounded(mech.lmin, ca.vec(Lin), mech.lmax))
        constrained = [Q]
        dL = Lall[:, 1:] - Lall[:, :-1]
        for s in self._interior():
            Qs = opti.variable(dim, K)
            init = np.zeros((K, dim))
            for n in range(K):
                p = _aspect_pose_near(problem, L0[n] + s * (L0[n + 1] - L0[n]), 0.5 * (poses0[n] + poses0[n + 1]))
                init[n] = p if p is not None else (1 - s) * poses0[n] + s * poses0[n + 1]
            opti.set_initial(Qs, init.T)
            opti.subject_to(ca.vec(ik.map(K)(Qs) - Lall[:, :-1] - s * dL) == 0)
            constrained.append(Qs)
        P = ca.horzcat(*constrained)
        npts = P.shape[1]
        for coord, lo_b, hi_b in mech.pose_bounds():  # e.g. the phi range
            opti.subject_to(opti.bounded(lo_b, P[coord, :].T, hi_b))
        opti.subject_to(jac.map(npts)(P).T >= mech.jmin + jmargin)
        if use_wp:
            xy = ca.fmin(ca.fmax(P[0:2, :], ca.DM(lo)), ca.DM(hi))
            opti.subject_to(sdf.map(npts)(xy).T >= need)
        info.update(margin=margin, jacobian_margin=jmargin, clearance_required=need)
        return Lall, dL

    def _length_model(self, opti, problem: Problem, L0: np.ndarray, info: dict):
        """Inner points as joint lengths, kept away from forbidden cells through a B-spline of
        B's signed distance, at the points and inside every segment."""
        import casadi as ca

        mech, grid, K = problem.mechanism, problem.grid, len(L0) - 1
        m = grid.m
        sdf = self._grid_field(problem)
        margin = 0.0 if self.margin is None else float(self.margin)
        need = 0.5 * math.sqrt(m) + margin
        X = opti.variable(m, K - 1)
        opti.set_initial(X, L0[1:-1].T)
        opti.subject_to(opti.bounded(mech.lmin, ca.vec(X), mech.lmax))
        Lall = ca.horzcat(ca.DM(L0[0]), X, ca.DM(L0[-1]))
        dL = Lall[:, 1:] - Lall[:, :-1]
        pts = [X] + [Lall[:, :-1] + s * dL for s in self._interior()]
        P = (ca.horzcat(*pts) - grid.lmin) / grid.h
        opti.subject_to(sdf.map(P.shape[1])(P).T >= need)
        info.update(margin=margin, clearance_required_cells=need)
        return Lall, dL

    def _snap(self, problem: Problem, Lsol: np.ndarray, info: dict) -> tuple[Trajectory | None, str]:
        """The solution rounded to the grid, repaired where unsafe and shortcut: ``(trajectory,
        how)``, or ``(None, why not)``."""
        grid = problem.grid
        snapped = np.clip(np.rint(grid.index(Lsol)), 0, grid.L).astype(np.int64)
        snapped[0], snapped[-1] = problem.start, problem.goal
        snap_t = problem.trajectory(snapped).dedupe()
        info["snapped"] = problem.evaluate(snap_t, continuous=False)
        out, how = snap_t, "snapped"
        if not info["snapped"]["segment_safe"]:
            fixed, counts = snap_to_grid(problem, grid.index(Lsol)) if self.repair else (None, {})
            info["repair"] = counts
            if fixed is None:
                why = "repair off" if not self.repair else "repair found no detour"
                return None, (f"solved, but the snapped solution has {info['snapped']['unsafe_segments']} "
                              f"unsafe segment(s) ({why}); input returned unchanged")
            out = problem.trajectory(fixed).dedupe()
            how = f"snapped + repaired: {counts['repaired']} of {counts['segments']} segment(s) rerouted"
        if self.shortcut:
            cut = problem.trajectory(best_shortcut(problem, out.idx))
            if len(cut) < len(out):
                out, how = cut, how + f", shortcut to {len(cut)} points"
        return out, how

    # --- refine ----------------------------------------------------------------------------

    def improve(self, problem: Problem, trajectory: Trajectory) -> RefineResult:
        """Solve the relaxation from ``trajectory``; return its snap to the grid if it is safe
        and no worse in the objective (eq. 3), else the input with the reason."""
        grid = problem.grid
        inp = trajectory.dedupe()
        before = problem.evaluate(trajectory, continuous=False)
        info: dict = {"input": before}

        def unchanged(status: Status, message: str) -> RefineResult:
            return RefineResult(trajectory, status, message, info=info, iterations=info.get("solver_iterations", 0))

        if not hasattr(problem.objective, "combine"):
            return unchanged(Status.gave_up, f"the relaxation models eq. 3 only, not the objective "
                                             f"'{problem.objective.name}'; input returned unchanged")
        if inp.n_points < 3:
            return unchanged(Status.not_improved, "nothing to optimise: fewer than 3 distinct points")
        L0 = inp.lengths
        if self.n_points is not None and len(L0) > self.n_points:
            L0 = grid.lengths(resample(grid.index(L0), self.n_points))
            info["resampled"] = f"{inp.n_points} -> {self.n_points} points"
        sol = self._solve(problem, L0)
        Lsol = sol.pop("lengths")
        info.update(sol)
        if Lsol is None or not sol["solver_success"]:
            return unchanged(Status.solver_failed, f"IPOPT did not solve ({sol['solver_status']}); input returned unchanged")
        info["continuous"] = problem.evaluate(Trajectory(Lsol))
        out, how = self._snap(problem, Lsol, info)
        if out is None:
            return unchanged(Status.gave_up, how)
        final = problem.evaluate(out, continuous=False)
        # the same solution snapped by a Chebyshev-optimal descent that follows it
        guided = guided_descent(problem, grid.index(Lsol))
        if guided is not None:
            g = problem.trajectory(best_shortcut(problem, guided) if self.shortcut else guided)
            ev = problem.evaluate(g, continuous=False)
            info["guided"] = ev
            if ev["segment_safe"] and (not final["segment_safe"] or ev["objective"] < final["objective"]):
                out, final, how = g, ev, f"snapped by guided descent, shortcut to {len(g)} points"
        info["returned"] = final
        if not final["segment_safe"]:
            return unchanged(Status.gave_up, "solved, but the repaired solution is still not segment-safe; input returned unchanged")
        if final["objective"] > before["objective"]:
            return unchanged(Status.not_improved,
                             f"solved ({how}); its objective {final['objective']:.6g} exceeds the input's "
                             f"{before['objective']:.6g}: input returned unchanged")
        return RefineResult(out, Status.ok, f"solved ({how})", info=info, iterations=sol["solver_iterations"])
