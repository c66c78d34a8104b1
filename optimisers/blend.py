"""Corner blending: a polyline's corners replaced by quadratic Bezier curves, timed by TOPP-RA.

Under exact path following with an acceleration limit a piecewise-linear joint path stops at
every corner (docs/dynamics.md). A corner ``V`` between unit directions ``u_in`` and ``u_out``
is replaced by the quadratic Bezier from ``V - delta u_in`` through the control point ``V`` to
``V + delta u_out``: tangent to both segments at its ends, so the path is C1 and the drives
keep moving through the turn. The blended path is then parameterised time-optimally along the
path by TOPP-RA with per-drive velocity and acceleration limits.

Safety is checked continuously, never only at waypoints: every blend is sampled densely
(``samples_per_cell`` per grid step along its length), each chord between samples passes the
exact segment test against B (``framework.space.safety``), and the samples, with further points on
each chord, pass the problem's forward-kinematics check (workpiece clearance ``>= R`` and
``aspect * J >= jmin`` for every pose of the aspect). ``delta`` starts at the largest value
the geometry allows (at most ``delta_max``, half of a segment between two corners) and is
shrunk by ``shrink`` per corner until its blend is safe; a corner with no safe blend down to
``delta_min`` stays sharp and the drives rest there (the path is timed in pieces). The
straight parts between blends are pieces of the input's segments, safe when the input is.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from framework.base.params import Params
from framework.base.status import Status
from framework.motion.dynamics import straight_runs
from framework.motion.trajectory import Trajectory
from framework.planning.duration_common import duration
from framework.planning.refiner import Refiner, RefineResult
from framework.problem import Problem
from framework.space.safety import path_safety

#: blend shapes; ``auto`` tries each and keeps the fastest safe path
SHAPES = ("quadratic", "cubic")
#: the most the chords of a blend's samples turn from one to the next (degrees)
MAX_TURN_DEG = 4.0


def corner_vertices(lengths: np.ndarray) -> np.ndarray:
    """The ends of the maximal straight runs of a polyline, ``(R + 1, m)``."""
    runs = straight_runs(lengths)
    L = np.asarray(lengths, dtype=float)
    return np.vstack([L[[i0 for i0, _ in runs]], L[runs[-1][1]][None]])


def delta_caps(V: np.ndarray, delta_max: float) -> np.ndarray:
    """Largest ``delta`` per inner corner: ``delta_max``, 49.9 % of a segment between two
    corners, 90 % of the first and last segments (blends never overlap nor reach an end, and
    a straight piece, however short, is left between two blends)."""
    seg = np.linalg.norm(np.diff(V, axis=0), axis=1)
    frac = np.full(len(seg), 0.499)
    frac[0] = frac[-1] = 0.9
    if len(seg) == 2:
        frac[:] = 0.9
    return np.minimum(delta_max, np.minimum(seg[:-1] * frac[:-1], seg[1:] * frac[1:]))


def bezier(p0: np.ndarray, c: np.ndarray, p2: np.ndarray, n: int, shape: str = "quadratic") -> np.ndarray:
    """``n`` points of the blend from ``p0`` to ``p2`` around the corner ``c``, ends included:
    the quadratic Bezier ``(1-t)^2 p0 + 2 (1-t) t c + t^2 p2``, or (``"cubic"``) the cubic one
    with both inner control points at ``c``, ``(1-t)^3 p0 + 3 (1-t) t c + t^3 p2``, whose
    curvature is zero at both ends (curvature-continuous with the straight segments)."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    if shape == "cubic":
        return (1 - t) ** 3 * p0 + 3 * (1 - t) * t * c + t**3 * p2
    return (1 - t) ** 2 * p0 + 2 * (1 - t) * t * c + t**2 * p2


def blend_points(V: np.ndarray, i: int, delta: float, h: float, per_cell: float,
                 shape: str = "quadratic") -> np.ndarray:
    """Dense samples of the blend of corner ``V[i]``: ``per_cell`` per grid step along it and
    at most ``MAX_TURN_DEG`` of turn between consecutive chords."""
    u_in, u_out = _units(V, i)
    p0, p2 = V[i] - delta * u_in, V[i] + delta * u_out
    # the tangent turns fastest at t = 1/2, by 2 tan(theta / 2) per unit of t: keep every
    # step below MAX_TURN_DEG, so the samples read as one smooth curve, not as corners
    theta = math.acos(float(np.clip(u_in @ u_out, -1.0, 1.0)))
    # (the cubic's tangent turns at most twice as fast)
    turn = 2 * math.tan(min(theta, math.radians(179)) / 2) / math.radians(MAX_TURN_DEG)
    turn *= 2 if shape == "cubic" else 1
    n = max(16, int(math.ceil(turn)) + 1, int(math.ceil(2 * delta / h * per_cell)) + 1)
    return bezier(p0, V[i], p2, n, shape)


def straight_points(a: np.ndarray, b: np.ndarray, h: float, per_cell: float) -> np.ndarray:
    """Samples of the segment ``a -> b`` (both ends), about ``per_cell`` per grid step.

    The inner samples sit at ``(k + 0.37) / n`` of the way, not at multiples of ``1 / n``: a
    diagonal grid segment passes through voxel corners at half-integer points, where a
    sample would touch forbidden neighbours that the segment itself does not enter."""
    n = max(1, int(math.ceil(np.abs(b - a).max() / h * per_cell)))
    t = np.concatenate([[0.0], (np.arange(n) + 0.37) / n, [1.0]])[:, None]
    return a + t * (b - a)


def blend_safe(problem: Problem, pts: np.ndarray, per_cell: float, floor: tuple[float, float] | None = None) -> bool:
    """Dense samples ``pts`` of a curve: every sample and chord passes the exact test and the
    forward-kinematics check holds on the samples and on ``per_cell`` further points per
    grid step of every chord: clearance and ``aspect * J`` at least ``floor`` (default: the
    problem's ``R`` and ``jmin``)."""
    pt_ok, seg_ok = path_safety(problem.free, problem.grid.index(pts))
    if not (pt_ok.all() and seg_ok.all()):
        return False
    if not problem.mechanism.has_fk:
        return True
    c_min, j_min = floor if floor is not None else (problem.clearance, problem.mechanism.jmin)
    cc = problem.continuous_check(Trajectory(pts), per_cell=max(1, int(per_cell)))
    return bool(cc["min_clearance"] >= c_min and cc["min_jacobian"] >= j_min)


def corner_floor(problem: Problem, V: np.ndarray, i: int, delta: float, per_cell: float) -> tuple[float, float]:
    """What the blend of corner ``V[i]`` must keep: ``R`` and ``jmin``, or the input's own
    smallest clearance and ``aspect * J`` on the two pieces the blend replaces where those
    are lower already (B certifies grid points; between them a straight segment can come a
    little closer). A blend is never less safe than what it replaces."""
    R, jmin = problem.clearance, problem.mechanism.jmin
    if not problem.mechanism.has_fk:
        return R, jmin
    u_in, u_out = _units(V, i)
    piece = np.stack([V[i] - delta * u_in, V[i], V[i] + delta * u_out])
    cc = problem.continuous_check(Trajectory(piece), per_cell=max(1, int(per_cell)))
    return min(R, cc["min_clearance"]), min(jmin, cc["min_jacobian"])


def choose_deltas(problem: Problem, V: np.ndarray, caps: np.ndarray, delta_min: float,
                  shrink: float, per_cell: float, shape: str = "quadratic") -> tuple[np.ndarray, int]:
    """Per inner corner the largest ``caps[i] * shrink^k >= delta_min`` whose blend is safe
    (0 = no safe blend: the corner stays sharp), and the number of blends checked."""
    h = problem.grid.h
    out = np.zeros(len(caps))
    checked = 0
    for i, cap in enumerate(caps):
        d = float(cap)
        while d >= delta_min:
            checked += 1
            floor = corner_floor(problem, V, i + 1, d, per_cell)
            if blend_safe(problem, blend_points(V, i + 1, d, h, per_cell, shape), per_cell, floor):
                out[i] = d
                break
            d *= shrink
    return out, checked


def _units(V: np.ndarray, i: int) -> tuple[np.ndarray, np.ndarray]:
    u_in = (V[i] - V[i - 1]) / np.linalg.norm(V[i] - V[i - 1])
    return u_in, (V[i + 1] - V[i]) / np.linalg.norm(V[i + 1] - V[i])


def assemble(V: np.ndarray, deltas: np.ndarray, h: float, per_cell: float,
             shape: str = "quadratic") -> tuple[np.ndarray, list[int]]:
    """The blended path's samples and the sample indices where it rests (its ends and the
    corners left sharp)."""
    parts, rests = [V[:1]], [0]
    cur = V[0]
    n = 1
    for i in range(1, len(V)):
        d = deltas[i - 1] if i < len(V) - 1 else 0.0
        if d > 0:
            b = blend_points(V, i, d, h, per_cell, shape)
            s = straight_points(cur, b[0], h, per_cell)[1:]
            parts += [s, b[1:]]
            n += len(s) + len(b) - 1
            cur = b[-1]
        else:
            s = straight_points(cur, V[i], h, per_cell)[1:]
            parts.append(s)
            n += len(s)
            cur = V[i]
            rests.append(n - 1)
    return np.vstack(parts), rests


class BlendRefiner(Refiner):
    """Corner blending by quadratic Bezier curves, timed by TOPP-RA; never slower than the
    input under the drive limits, every blend checked continuously.

    Parameters
    ----------
    delta_max: largest distance (joint length units) from a corner to where its blend starts.
    delta_min: smallest one tried before a corner is left sharp (default: an eighth of a grid step).
    shrink: factor applied to a corner's ``delta`` while its blend is not safe.
    samples_per_cell: samples per grid step along blends and straight parts.
    shape: ``quadratic`` or ``cubic`` blends (see ``bezier``), or ``auto``: both, and the
        faster safe path under the drive limits is kept.
    """

    name = "blend"
    needs_amax = True
    exact_ends = True

    class Params(Params):
        delta_max: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 0.1
        delta_min: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
        shrink: Annotated[float, Field(gt=0, lt=1)] = 0.7
        samples_per_cell: Annotated[float, Field(ge=1, le=64)] = 4.0
        shape: Literal["quadratic", "cubic", "auto"] = "auto"

    def setup(self) -> None:
        self.per_cell = self.samples_per_cell


    def improve(self, problem: Problem, trajectory: Trajectory) -> RefineResult:
        t_in, limits = duration(problem, trajectory), problem.limits
        info: dict = {"duration_input": t_in}
        if limits.jmax is not None:
            return RefineResult(trajectory, Status.gave_up, "TOPP-RA, which times the blends, does not "
                                "limit jerk; input returned unchanged", info=info)
        V = corner_vertices(trajectory.lengths)
        if len(V) < 3:
            return RefineResult(trajectory, Status.not_improved, "the input has no corner", info=info)
        shapes = SHAPES if self.shape == "auto" else (self.shape,)
        cands = [self._candidate(problem, V, shape) for shape in shapes]
        info["candidates"] = {c["shape"]: c["duration"] for c in cands}
        best = min(cands, key=lambda c: c["duration"])
        out = best.pop("trajectory")
        info.update(best, corners=len(V) - 2, duration_output=best["duration"])
        if out is None:  # the blends and the input are safe: not expected
            return RefineResult(trajectory, Status.gave_up, "no blended path is segment-safe; input returned "
                                "unchanged", info=info)
        if not best["duration"] < t_in:
            return RefineResult(trajectory, Status.not_improved, f"the blended path ({best['duration']:.6g} s) is "
                                f"not faster than the input ({t_in:.6g} s)", info=info)
        return RefineResult(out, Status.ok, f"{best['blended']} of {len(V) - 2} corners blended ({best['shape']}), "
                            f"{best['duration']:.6g} s (input {t_in:.6g} s)", info=info, iterations=best["blends_checked"])

    def _candidate(self, problem: Problem, V: np.ndarray, shape: str) -> dict:
        """Every corner blended with ``shape`` at its largest safe ``delta``, checked whole, timed."""
        h = problem.grid.h
        dmin = h / 8 if self.delta_min is None else self.delta_min
        deltas, checked = choose_deltas(problem, V, delta_caps(V, self.delta_max), dmin, self.shrink,
                                        self.per_cell, shape)
        samples, rests = assemble(V, deltas, h, self.per_cell, shape)
        pt_ok, seg_ok = path_safety(problem.free, problem.grid.index(samples))
        safe = bool(pt_ok.all() and seg_ok.all())
        out = Trajectory(samples) if safe else None
        return {"shape": shape, "trajectory": out, "duration": duration(problem, out) if safe else np.inf,
                "blended": int((deltas > 0).sum()), "sharp": int((deltas == 0).sum()),
                "deltas": [float(d) for d in deltas], "blends_checked": checked, "samples": len(samples),
                "rests": rests}
