"""``fir``: the input path timed by moving-average filters of the drive velocities.

The refiner times the path it is given (docs/duration_refiners.md, "`clear` + `fir`"). What
depends on the drive limits is applied to the input's polyline: chords across the corners
where a drive reverses too fast for the filter (``chamfer``), corners slid along a side where
no chord fits (``_slides``), the raw run and the filter, and the repair of the chords that
fail. That polyline, cut into pieces of at most ``piece_cells`` grid steps, is run raw at the
cruise speed and each drive's velocity is passed through the same moving averages
(``framework.motion.fir_filter``): the motion is within ``vmax``, ``amax`` (and ``jmax``) by construction,
rests at both ends and, on a path as long as the wavefront's bound, takes the certified lower
bound itself (docs/dynamics.md, section 4b). Paths made for it, away from the walls and
without grid jitter, come from the seeder ``clear`` (seeders/clear.py).

The filtered curve cuts corners by up to ``vmax^2 / (8 amax)`` per unit of turn. It is sampled
densely in time (``samples_per_cell`` samples per grid step at the cruise speed); every chord
between samples passes the exact segment test against B and every sample the
forward-kinematics check (clearance ``>= R``, ``aspect * J >= jmin``; or the chamfered
input's own smallest values where those are lower). Where a chord fails, the raw vertices
near it are first moved by local deconvolution (``compensate`` rounds), then the raw speeds
that shape it are multiplied by ``shrink`` (by the square of the speed the curve follows
the polyline more closely), at most ``rounds`` builds; if none is safe and faster, again with
rests at the corners shaping failing chords; then re-timed (``framework.motion.retime``).
Rows and schedules use the exact motion attached to the samples."""

from __future__ import annotations

import time
from typing import Annotated

import numpy as np
from pydantic import Field

from framework.base.errors import TripodError
from framework.base.params import Params
from framework.base.status import Status
from framework.motion.dynamics import Motion
from framework.motion.fir_filter import FirPiece, cruise_speed, fir_motion
from framework.motion.retime import SCHEDULE_RATE, limits_ratio, retimed_motion
from framework.motion.trajectory import Trajectory
from framework.planning.duration_common import duration
from framework.planning.refiner import Refiner, RefineResult
from framework.problem import Problem
from framework.problem.evaluate import ends_duration_bound
from framework.space.safety import segments_safe
from optimisers.fir.checks import margins_ok, path_floor


def subdivide(points: np.ndarray, piece: float) -> np.ndarray:
    """The polyline with each segment cut into equal parts of Chebyshev length ``<= piece``
    (repeated points dropped)."""
    P = np.asarray(points, dtype=float)
    d = np.diff(P, axis=0)
    cheb = np.abs(d).max(axis=1)
    keep = cheb > 0
    P = np.vstack([P[:1], P[1:][keep]])
    d, cheb = d[keep], cheb[keep]
    n = np.maximum(1, np.ceil(cheb / piece - 1e-9)).astype(int)
    parts = [P[:1]]
    for a, dk, nk in zip(P[:-1], d, n, strict=True):
        parts.append(a + (np.arange(1, nk + 1) / nk)[:, None] * dk)
    out = np.vstack(parts)
    out[-1] = P[-1]
    return out


#: chord ratios ``b / a`` and reaches ``a`` (multiples of the chord length) tried by ``chamfer``
RATIOS = np.geomspace(1e-2, 1e2, 81)
REACHES = np.geomspace(0.25, 8.0, 31)
#: grid steps by which ``chamfer`` slides a corner that has no chord
SLIDES = (1, 2, 3, 4, 6, 8)
_RR, _AA = np.meshgrid(RATIOS, REACHES)
_REACH_A, _REACH_B = _AA.ravel(), (_AA * _RR).ravel()  # (a, b) per unit of chord length


def _at_arc(V: np.ndarray, s: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points at Chebyshev arc lengths ``x`` along the polyline ``V`` (vertex arcs ``s``) and
    the Chebyshev-unit direction of the segment each lies on."""
    k = np.clip(np.searchsorted(s, x, side="right") - 1, 0, len(V) - 2)
    d = V[k + 1] - V[k]
    n = np.abs(d).max(axis=1)
    return V[k] + ((x - s[k]) / n)[:, None] * d, d / n[:, None]


def _fast_reversal(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per row: a drive changes sign between Chebyshev-unit directions ``a`` and ``b`` by more
    than the filter absorbs at full speed (``a_j b_j < 0`` and ``|a_j| + |b_j| > 1``)."""
    return np.any((a * b < 0) & (np.abs(a) + np.abs(b) > 1 + 1e-9), axis=-1)


def _arcs(V: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.abs(np.diff(V, axis=0)).max(axis=1))])


def _chord(free: np.ndarray, grid, V: np.ndarray, i: int, done: float, length: float):
    """The chamfer of corner ``V[i]`` (see ``chamfer``): ``(p, kp, q, kq)``, the chord's ends
    and the segments they lie on, or None."""
    s = _arcs(V)
    aa, bb = _REACH_A * length, _REACH_B * length
    ok = (s[i] - aa > done + 1e-12) & (s[i] + bb < s[-1] - 1e-12)
    aa, bb = aa[ok], bb[ok]
    p, dp = _at_arc(V, s, s[i] - aa)
    q, dq = _at_arc(V, s, s[i] + bb)
    c = q - p
    nc = np.abs(c).max(axis=1)
    uc = c / np.maximum(nc, 1e-300)[:, None]
    good = np.flatnonzero((nc >= length) & ~_fast_reversal(dp, uc) & ~_fast_reversal(uc, dq))
    for k in good[np.argsort(np.maximum(aa[good], bb[good]), kind="stable")][:8]:
        if segments_safe(free, grid.index(p[k])[None], grid.index(q[k])[None])[0]:
            kp = int(np.clip(np.searchsorted(s, s[i] - aa[k], side="right") - 1, 0, len(V) - 2))
            kq = int(np.clip(np.searchsorted(s, s[i] + bb[k], side="right") - 1, 0, len(V) - 2))
            return p[k], kp, q[k], kq
    return None


def _slides(free: np.ndarray, grid, V: np.ndarray, i: int, most: float):
    """The corner ``V[i]`` moved along the extension of either side (by ``SLIDES`` grid steps)
    where both new segments are segment-safe and the path grows by at most ``most``: the
    reversal can then happen where there is room for its chord (e.g. past a slot's exit)."""
    A, Bv = V[i] - V[i - 1], V[i + 1] - V[i]
    base = np.abs(A).max() + np.abs(Bv).max()
    for k in SLIDES:
        for X in (V[i] + k * grid.h * A / np.abs(A).max(), V[i] - k * grid.h * Bv / np.abs(Bv).max()):
            grow = np.abs(X - V[i - 1]).max() + np.abs(V[i + 1] - X).max() - base
            if grow > most:
                continue
            ends = grid.index(np.stack([V[i - 1], X, V[i + 1]]))
            if segments_safe(free, ends[:-1], ends[1:]).all():
                yield np.vstack([V[:i], X[None], V[i + 1 :]])


def chamfer(free: np.ndarray, grid, V: np.ndarray, length: float, most: float = 0.0) -> np.ndarray:
    """Corners where a drive reverses too fast for the filter replaced by a chord.

    At a corner at arc length ``s_i`` the chord runs from the point at ``s_i - a`` to the one
    at ``s_i + b`` (it may skip shorter segments); of the ``(a, b)`` tried (``REACHES`` x
    ``RATIOS``) it is the one with the shortest reach ``max(a, b)`` whose Chebyshev length
    is at least ``length`` (the filter's first box at the cruise speed, so the reversing
    drive changes speed by at most ``v_c`` per box) and with no fast reversal at either end.
    By the triangle inequality the chord is no longer than the path it replaces. Where no
    segment-safe chord exists the corner is slid along either side (``_slides``, growing the
    path by at most ``most``) and tried again; corners where nothing works are kept."""
    V = np.asarray(V, dtype=float)
    i, done = 1, 0.0  # arc length reached by the finished part
    while i < len(V) - 1:
        d = np.diff(V[i - 1 : i + 2], axis=0)
        u = d / np.abs(d).max(axis=1)[:, None]
        if not _fast_reversal(u[0], u[1]):
            done, i = _arcs(V)[i], i + 1
            continue
        found = _chord(free, grid, V, i, done, length)
        if found is None:
            for W in _slides(free, grid, V, i, most):
                found = _chord(free, grid, W, i, done, length)
                if found is not None:
                    V = W
                    break
        if found is None:
            done, i = _arcs(V)[i], i + 1
            continue
        p, kp, q, kq = found
        V = np.vstack([V[: kp + 1], p[None], q[None], V[kq + 1 :]])
        done, i = _arcs(V)[kp + 2], kp + 3
    return V


def distinct(points: np.ndarray) -> np.ndarray:
    """The polyline without repeated consecutive points (no direction for ``chamfer``)."""
    P = np.asarray(points, dtype=float)
    return P[np.concatenate([[True], np.abs(np.diff(P, axis=0)).max(axis=1) > 0])]


def curve_times(piece: FirPiece, dt: float) -> np.ndarray:
    """Times ``0 .. duration`` at most ``dt`` apart and each raw vertex time plus the lag."""
    n = max(2, int(np.ceil(piece.duration / dt)) + 1)
    t = np.concatenate([np.linspace(0.0, piece.duration, n), piece.times + piece.span / 2])
    return np.unique(np.clip(t, 0.0, piece.duration))


def _corners(P: np.ndarray) -> np.ndarray:
    """Per vertex: the direction changes there (the ends count as no corner)."""
    u = np.diff(P, axis=0)
    u /= np.maximum(np.linalg.norm(u, axis=1), 1e-300)[:, None]
    return np.concatenate([[False], np.linalg.norm(u[1:] - u[:-1], axis=1) > 1e-9, [False]])


def _nearest(raw: FirPiece, t: np.ndarray, bad: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Per vertex: the corner whose lagged raw time is nearest each failing chord (raw clock)."""
    c, out = np.flatnonzero(corners), np.zeros(len(corners), dtype=bool)
    mid = 0.5 * (t[:-1][bad] + t[1:][bad]) - raw.span / 2
    if len(c):
        out[c[np.abs(raw.times[c][None, :] - mid[:, None]).argmin(axis=1)]] = True
    return out


def with_dwells(raw: FirPiece, dwell: np.ndarray, jmax: float | None = None) -> FirPiece:
    """The raw schedule resting at the vertices where ``dwell`` for the filter's whole span
    (a little more): the filtered curve then runs along both sides of such a corner and
    through the corner itself, at rest there at the departure times ``times[k + j + 1]``
    (``k`` the ``j``-th resting vertex; docs/dynamics.md, section 4c). Where the exact jerk
    exceeds ``jmax``, the second box is doubled (``fir_motion``'s rule)."""
    k = np.flatnonzero(dwell)
    rest = raw.span * (1 + 1e-6)
    arrive = raw.times + rest * np.concatenate([[0], np.cumsum(dwell)[:-1]])
    times = np.insert(arrive + rest * dwell, k, arrive[k])
    out = FirPiece(np.insert(raw.points, k, raw.points[k], axis=0), times, raw.boxes) if len(k) else raw
    if len(k) and jmax is not None and len(raw.boxes) > 1 and out.peaks()["j"] > jmax:
        return with_dwells(FirPiece(raw.points, raw.times, (raw.boxes[0], 2 * raw.boxes[1])), dwell)
    return out


def raw_clock(piece: FirPiece, raw: FirPiece, dwell: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Times ``t`` of ``with_dwells(raw, dwell)`` on the clock of ``raw`` (rests removed)."""
    if not dwell.any():
        return t
    k = np.flatnonzero(dwell)
    return np.interp(t - raw.span, piece.times, np.insert(raw.times, k, raw.times[k])) + raw.span


class FirRefiner(Refiner):
    """The input path timed by moving-average filters of the drive velocities: within the
    drive limits by construction, every chord and sample checked, never slower than the input.

    What depends on the drive limits is applied to the input's polyline (its repeated points
    dropped): chords at corners where a drive reverses too fast for the filter, with corners
    slid along a side where no chord fits (``chamfer``); the raw run at the cruise speed and
    the filter (``framework.motion.fir_filter``); and the repair of failing chords, first by local
    deconvolution (``compensate`` rounds), then by lower raw speeds (``shrink``), at most
    ``rounds`` builds. The path itself is the input's: a staircase stays a staircase (the
    seeder ``clear`` plans paths made for this refiner).

    Parameters
    ----------
    piece_cells: longest raw segment, in grid steps (the resolution of the speed changes).
    samples_per_cell: samples per grid step at the cruise speed along the output curve.
    shrink: factor on the raw speeds that shape an unsafe chord.
    rounds: most rebuilds before the input is returned unchanged.
    slide_growth: most grid steps by which sliding a corner may lengthen the path.
    compensate: rounds of local deconvolution before speeds are lowered.
    dwell: when lowering speeds gives no safe motion faster than the input, build again with
        rests at the corners that shape failing chords (the curve then runs through them).
    retime: re-time the final curve (``framework.motion.retime``), kept when faster and safe.
    """

    name = "fir"
    needs_amax = True
    exact_ends = True

    class Params(Params):
        piece_cells: Annotated[float, Field(gt=0, le=64, allow_inf_nan=False)] = 1.0
        samples_per_cell: Annotated[float, Field(ge=1, le=64)] = 4.0
        shrink: Annotated[float, Field(gt=0, lt=1)] = 0.7
        rounds: Annotated[int, Field(ge=1, le=1000)] = 60
        slide_growth: Annotated[float, Field(ge=0, le=64, allow_inf_nan=False)] = 1.0
        compensate: Annotated[int, Field(ge=0, le=100)] = 3
        retime: bool = True
        dwell: bool = True

    def setup(self) -> None:
        self.per_cell = self.samples_per_cell
        if self.retime:
            import toppra.algorithm  # noqa: F401 - start-up cost: loaded with the plug-in, once

    def improve(self, problem: Problem, trajectory: Trajectory) -> RefineResult:
        t_in, limits = duration(problem, trajectory), problem.limits
        info: dict = {"duration_input": t_in}
        best = self._timed(problem, limits, distinct(trajectory.lengths), t_in)
        if best["piece"] is None and self.dwell:  # rests at the failing corners, slowing after
            best = self._timed(problem, limits, distinct(trajectory.lengths), t_in, rests=True)
        piece = best.pop("piece")
        info.update(best, duration_bound=ends_duration_bound(problem, trajectory.lengths))
        if piece is None:
            why = best.get("why", f"the filtered curve still leaves B or the FK margins after {self.rounds} builds")
            return RefineResult(trajectory, Status.not_improved if "no faster" in why else Status.gave_up,
                                f"{why}; input returned unchanged", info=info)
        T = piece.duration
        if not T < t_in:
            return RefineResult(trajectory, Status.not_improved, f"the filtered motion ({T:.6g} s) is not faster "
                                f"than the input ({t_in:.6g} s)", info=info)
        points, times = info.pop("points"), info.pop("times")
        if self.retime:
            piece, points = self._retimed(problem, piece, points, times, best["floor"], info)
            T = piece.duration
        out = Trajectory(points, motion=Motion((piece,), limits))
        return RefineResult(out, Status.ok, f"{T:.6g} s (input {t_in:.6g} s), {best['rounds']} build(s), "
                            f"{best['slowed']:.1%} of the raw segments slowed", info=info, iterations=best["rounds"])

    def _timed(self, problem: Problem, limits, path: np.ndarray, t_max: float, rests: bool = False) -> dict:
        """The filtered motion along ``path``: chamfered, built and slowed (after ``rests`` at the
        corners nearest them, if asked) where chords fail, ``rounds`` times at most, or None."""
        h = problem.grid.h
        v_c = cruise_speed(float(np.abs(np.diff(path, axis=0)).max(axis=1).sum()), limits)
        base = chamfer(problem.free, problem.grid, path, v_c * v_c / limits.amax * (1 + 1e-9), self.slide_growth * h)
        floor = self._floor(problem, Trajectory(base))  # the filtered curve tends to it when slowed
        P = subdivide(base, self.piece_cells * h)
        cheb = np.abs(np.diff(P, axis=0)).max(axis=1)
        sigma = np.full(len(cheb), v_c)
        out: dict = {"raw_segments": len(cheb), "chamfered_points": len(base), "piece": None,
                     "duration": np.inf, "floor": floor}
        P0, comp, dwell = P.copy(), 0, np.zeros(len(P), dtype=bool)
        for rnd in range(1, self.rounds + 1):
            raw = fir_motion(P, sigma, limits)
            piece = with_dwells(raw, dwell, limits.jmax)
            if piece.duration >= t_max:
                out["why"] = f"slowed down to {piece.duration:.6g} s, no faster than the input"
                return out
            sigma = cheb / np.diff(raw.times)  # with the reversal caps
            at_rest = piece.times[np.flatnonzero(dwell) + np.arange(int(dwell.sum())) + 1]
            t = np.union1d(curve_times(piece, h / (v_c * self.per_cell)), at_rest)
            pts = piece.at(t)[0]
            bad = self._unsafe_chords(problem, pts, floor)
            out.update(rounds=rnd, slowed=float(np.mean(sigma < v_c * (1 - 1e-9))), unsafe_chords=int(bad.sum()),
                       dwells=int(dwell.sum()))
            if not bad.any():
                out.update(piece=piece, duration=piece.duration, points=pts, times=t, boxes=list(piece.boxes))
                return out
            if comp < self.compensate and not dwell.any():  # move the raw vertices near the failing chords
                comp += 1
                P = self._compensate(piece, P, P0, t, bad)
                cheb = np.abs(np.diff(P, axis=0)).max(axis=1)
                continue
            t = raw_clock(piece, raw, dwell, t)
            more = rests and _nearest(raw, t, bad, _corners(P0) & ~dwell)
            if np.any(more):  # rest at the corners that shape the failing chords (on P0 itself)
                dwell |= more
                P, cheb = P0.copy(), np.abs(np.diff(P0, axis=0)).max(axis=1)
                continue
            sigma = self._slowed(raw, sigma, t, bad)
        return out

    def _retimed(self, problem: Problem, piece: FirPiece, points, times, floor, info: dict) -> tuple:
        """``(piece, points)``: the re-timed motion of the filtered curve and its dense samples
        when it is faster than ``piece``, within the limits on the 1 kHz schedule and its
        samples (even in time, and where it passes the curve points at ``times`` of the input's
        samples) pass the exact segment test and the FK margins (``floor``); else the input's
        (``info``: ``duration_fir``, ``retimed``, ``retime_seconds``, ``retime_why``)."""
        t0 = time.perf_counter()
        info.update(duration_fir=piece.duration, retimed=False)
        try:
            cand = retimed_motion(piece, problem.limits)
        except TripodError as e:
            cand, info["retime_why"] = None, str(e)
        if cand is not None:
            ratio = limits_ratio(cand, points[0], points[-1], problem.limits, SCHEDULE_RATE)
            dt = problem.grid.h / (problem.limits.vmax * self.per_cell)
            tc = np.linspace(0.0, cand.duration, max(2, int(np.ceil(cand.duration / dt)) + 1))
            if hasattr(cand, "time_of"):  # the same curve: its checked points too (corners it rests at)
                tc = np.union1d(tc, cand.time_of(times))
            pts = cand.at(tc)[0]
            pts[[0, -1]] = points[[0, -1]]
            why = ("no faster" if not cand.duration < piece.duration else
                   f"over a limit ({ratio})" if max(ratio.values()) > 1 + 1e-9 else
                   "unsafe samples" if self._unsafe_chords(problem, pts, floor).any() else "")
            if not why:
                piece, points = cand, pts
            info.update(retimed=not why, retime_why=why or "faster", duration_retimed=cand.duration)
        info["retime_seconds"] = time.perf_counter() - t0
        return piece, points

    def _slowed(self, piece: FirPiece, sigma: np.ndarray, t: np.ndarray, bad: np.ndarray) -> np.ndarray:
        """The raw speeds times ``shrink`` on the segments active in ``[t_i - span, t_{i+1}]``
        of a failing chord ``i`` (the segments that shape it)."""
        lo = np.searchsorted(piece.times, t[:-1][bad] - piece.span, side="right") - 1
        hi = np.searchsorted(piece.times, t[1:][bad], side="left")
        slow = np.zeros(len(sigma) + 1, dtype=int)
        np.add.at(slow, np.clip(lo, 0, len(sigma)), 1)
        np.add.at(slow, np.clip(hi, 0, len(sigma)), -1)
        return np.where(np.cumsum(slow)[:-1] > 0, sigma * self.shrink, sigma)

    @staticmethod
    def _compensate(piece: FirPiece, P: np.ndarray, P0: np.ndarray, t: np.ndarray, bad: np.ndarray) -> np.ndarray:
        """One step of Van Cittert deconvolution near the failing chords: each inner raw vertex
        whose lagged time (``times + span / 2``, when the curve passes it) lies within half a
        span of a failing chord moves by what the curve misses of its place on the path
        ``P0``, so the next filtered curve passes closer to ``P0`` there."""
        lag = piece.times + piece.span / 2
        lo, hi = t[:-1][bad] - piece.span / 2, t[1:][bad] + piece.span / 2
        near = ((lag[:, None] >= lo[None]) & (lag[:, None] <= hi[None])).any(axis=1)
        near[[0, -1]] = False
        out = P.copy()
        out[near] += P0[near] - piece.at(lag[near])[0]
        return out

    def _floor(self, problem: Problem, path: Trajectory) -> tuple[float, float] | None:
        """The FK margins the output keeps: ``R`` and ``jmin``, or the grid path's own smallest
        values along dense samples where those are lower (None without FK)."""
        if not problem.mechanism.has_fk:
            return None
        return path_floor(problem.space, path.lengths, problem.clearance, problem.mechanism.jmin,
                          max(1, int(self.per_cell)))

    @staticmethod
    def _unsafe_chords(problem: Problem, pts: np.ndarray, floor: tuple[float, float] | None) -> np.ndarray:
        """Per chord between consecutive samples: not segment-safe, or an end below ``floor``."""
        pt_ok, seg_ok = problem.space.path_safety(problem.grid.index(pts))
        ok = pt_ok[:-1] & pt_ok[1:] & seg_ok
        if floor is not None:
            fine = margins_ok(problem.space, pts, floor)
            ok &= fine[:-1] & fine[1:]
        return ~ok
