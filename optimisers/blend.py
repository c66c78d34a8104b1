"""Corner blending: a polyline's corners replaced by quadratic Bezier curves, timed by TOPP-RA.

Under exact path following with an acceleration limit a piecewise-linear joint path stops at
every corner (docs/dynamics.md). A corner ``V`` between unit directions ``u_in`` and ``u_out``
is replaced by the quadratic Bezier from ``V - delta u_in`` through the control point ``V`` to
``V + delta u_out``: tangent to both segments at its ends, so the path is C1 and the drives
keep moving through the turn. The blended path is then parameterised time-optimally along the
path by TOPP-RA with per-drive velocity and acceleration limits.

Safety is checked continuously, never only at waypoints: every blend is sampled densely
(``samples_per_cell`` per grid step along its length), each chord between samples passes the
exact segment test against B (``framework.safety``), and the samples, with further points on
each chord, pass the problem's forward-kinematics check (workpiece clearance ``>= R`` and
``aspect * J >= jmin`` for every pose of the aspect). ``delta`` starts at the largest value
the geometry allows (at most ``delta_max``, half of a segment between two corners) and is
shrunk by ``shrink`` per corner until its blend is safe; a corner with no safe blend down to
``delta_min`` stays sharp and the drives rest there (the path is timed in pieces). The
straight parts between blends are pieces of the input's segments, safe when the input is.
"""

from __future__ import annotations

import math

import numpy as np

from framework.dynamics import polyline_duration, straight_runs
from framework.errors import TripodError
from framework.problem import Problem
from framework.safety import path_safety
from framework.trajectory import Trajectory
from optimisers._drive_time import smooth_duration
from optimisers.base import Refiner, RefineResult
from optimisers.duration_common import drive_limits, input_problem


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


def bezier(p0: np.ndarray, c: np.ndarray, p2: np.ndarray, n: int) -> np.ndarray:
    """``n`` points of the quadratic Bezier ``(1-t)^2 p0 + 2 (1-t) t c + t^2 p2``, ends included."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    return (1 - t) ** 2 * p0 + 2 * (1 - t) * t * c + t**2 * p2


def blend_points(V: np.ndarray, i: int, delta: float, h: float, per_cell: float) -> np.ndarray:
    """Dense samples of the blend of corner ``V[i]`` (its length over ``h``, ``per_cell`` each)."""
    u_in = (V[i] - V[i - 1]) / np.linalg.norm(V[i] - V[i - 1])
    u_out = (V[i + 1] - V[i]) / np.linalg.norm(V[i + 1] - V[i])
    p0, p2 = V[i] - delta * u_in, V[i] + delta * u_out
    n = max(16, int(math.ceil(2 * delta / h * per_cell)) + 1)
    return bezier(p0, V[i], p2, n)


def straight_points(a: np.ndarray, b: np.ndarray, h: float, per_cell: float) -> np.ndarray:
    """Samples of the segment ``a -> b`` (both ends), about ``per_cell`` per grid step.

    The inner samples sit at ``(k + 0.37) / n`` of the way, not at multiples of ``1 / n``: a
    diagonal grid segment passes through voxel corners at half-integer points, where a
    sample would touch forbidden neighbours that the segment itself does not enter."""
    n = max(1, int(math.ceil(np.abs(b - a).max() / h * per_cell)))
    t = np.concatenate([[0.0], (np.arange(n) + 0.37) / n, [1.0]])[:, None]
    return a + t * (b - a)


def blend_safe(problem: Problem, pts: np.ndarray, per_cell: float) -> bool:
    """Dense samples ``pts`` of a curve: every sample and chord passes the exact test and the
    forward-kinematics check (clearance ``>= R``, ``aspect * J >= jmin``) holds on the
    samples and on ``per_cell`` further points per grid step of every chord."""
    pt_ok, seg_ok = path_safety(problem.free, problem.grid.index(pts))
    if not (pt_ok.all() and seg_ok.all()):
        return False
    if not problem.mechanism.has_fk:
        return True
    cc = problem.continuous_check(Trajectory(pts), per_cell=max(1, int(per_cell)))
    return bool(cc["min_clearance"] >= problem.clearance and cc["min_jacobian"] >= problem.mechanism.jmin)


def choose_deltas(problem: Problem, V: np.ndarray, caps: np.ndarray, delta_min: float,
                  shrink: float, per_cell: float) -> tuple[np.ndarray, int]:
    """Per inner corner the largest ``caps[i] * shrink^k >= delta_min`` whose blend is safe
    (0 = no safe blend: the corner stays sharp), and the number of blends checked."""
    h = problem.grid.h
    out = np.zeros(len(caps))
    checked = 0
    for i, cap in enumerate(caps):
        d = float(cap)
        while d >= delta_min:
            checked += 1
            if blend_safe(problem, blend_points(V, i + 1, d, h, per_cell), per_cell):
                out[i] = d
                break
            d *= shrink
    return out, checked


def assemble(V: np.ndarray, deltas: np.ndarray, h: float, per_cell: float) -> tuple[np.ndarray, list[int], list[bool]]:
    """The blended path's samples, the sample indices where it rests (ends and sharp corners)
    and, per piece between rests, whether it holds a blend."""
    parts, rests, has_blend = [V[:1]], [0], [False]
    cur = V[0]
    n = 1
    for i in range(1, len(V)):
        d = deltas[i - 1] if i < len(V) - 1 else 0.0
        if d > 0:
            b = blend_points(V, i, d, h, per_cell)
            s = straight_points(cur, b[0], h, per_cell)[1:]
            parts += [s, b[1:]]
            n += len(s) + len(b) - 1
            cur = b[-1]
            has_blend[-1] = True
        else:
            s = straight_points(cur, V[i], h, per_cell)[1:]
            parts.append(s)
            n += len(s)
            cur = V[i]
            rests.append(n - 1)
            has_blend.append(False)
    return np.vstack(parts), rests, has_blend[:-1]


def blended_duration(samples: np.ndarray, rests: list[int], has_blend: list[bool], limits) -> float:
    """Sum over the pieces between rests: TOPP-RA where a piece holds a blend, the exact
    rest-to-rest time where it is one straight segment."""
    total = 0.0
    for k in range(len(rests) - 1):
        piece = samples[rests[k]: rests[k + 1] + 1]
        total += smooth_duration(piece, limits) if has_blend[k] else polyline_duration(piece[[0, -1]], limits)
    return total


class BlendRefiner(Refiner):
    """Corner blending by quadratic Bezier curves, timed by TOPP-RA; never slower than the
    input under the drive limits, every blend checked continuously.

    Parameters
    ----------
    delta_max: largest distance (joint length units) from a corner to where its blend starts.
    delta_min: smallest one tried before a corner is left sharp (default: an eighth of a grid step).
    shrink: factor applied to a corner's ``delta`` while its blend is not safe (0 < shrink < 1).
    samples_per_cell: samples per grid step along blends and straight parts (>= 1).
    """

    name = "blend"

    def __init__(self, delta_max: float = 0.1, delta_min: float | None = None, shrink: float = 0.7,
                 samples_per_cell: float = 4.0) -> None:
        for key, v in (("delta_max", delta_max), ("samples_per_cell", samples_per_cell)):
            if not _positive(v):
                raise TripodError(f"blend.{key}: must be a positive number (got {v!r})")
        if delta_min is not None and not _positive(delta_min):
            raise TripodError(f"blend.delta_min: must be a positive number (got {delta_min!r})")
        if not (_positive(shrink) and shrink < 1):
            raise TripodError(f"blend.shrink: must lie in (0, 1) (got {shrink!r})")
        if samples_per_cell < 1:
            raise TripodError(f"blend.samples_per_cell: must be >= 1 (got {samples_per_cell!r})")
        self.delta_max, self.delta_min = float(delta_max), delta_min
        self.shrink, self.per_cell = float(shrink), float(samples_per_cell)

    def refine(self, problem: Problem, trajectory: Trajectory) -> RefineResult:
        why = input_problem(problem, trajectory)
        if why:
            return RefineResult(trajectory, success=False, status=f"input returned unchanged: {why}")
        limits = drive_limits(problem)
        t_in = polyline_duration(trajectory.lengths, limits)
        info: dict = {"duration_input": t_in}
        if limits.amax is None:
            return RefineResult(trajectory, status="not_improved: without an acceleration limit "
                                "corners cost nothing", info=info)
        V = corner_vertices(trajectory.lengths)
        if len(V) < 3:
            return RefineResult(trajectory, status="not_improved: the input has no corner", info=info)
        h = problem.grid.h
        dmin = h / 8 if self.delta_min is None else float(self.delta_min)
        deltas, checked = choose_deltas(problem, V, delta_caps(V, self.delta_max), dmin, self.shrink, self.per_cell)
        samples, rests, has_blend = assemble(V, deltas, h, self.per_cell)
        pt_ok, seg_ok = path_safety(problem.free, problem.grid.index(samples))
        if not (pt_ok.all() and seg_ok.all()):  # the blends and the input are safe: not expected
            return RefineResult(trajectory, success=False, status=f"result not segment-safe ({int((~pt_ok).sum())} "
                                f"points, {int((~seg_ok).sum())} chords); input returned unchanged", info=info)
        t_out = blended_duration(samples, rests, has_blend, limits)
        info.update(corners=len(V) - 2, blended=int((deltas > 0).sum()), sharp=int((deltas == 0).sum()),
                    deltas=[float(d) for d in deltas], blends_checked=checked, samples=len(samples),
                    rests=rests, duration_output=t_out)
        if not t_out < t_in:
            return RefineResult(trajectory, status="not_improved: the blended path is not faster", info=info)
        return RefineResult(Trajectory(samples), info=info, iterations=checked)


def _positive(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v > 0
