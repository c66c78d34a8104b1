"""The turn-penalised wavefront: the fastest grid path under rest-at-corners drives.

Under exact path following with an acceleration limit every drive comes to rest at each
corner of a piecewise-linear joint path, so a path's duration is the sum over its maximal
straight runs of the rest-to-rest time of the run's leading-drive travel (docs/dynamics.md).
For grid paths made of unit steps that is a shortest-path problem over states
(cell, incoming direction, length of the current run): a run of ``k`` steps costs
``t(k h)``, charged step by step as increments ``t((k+1) h) - t(k h)``. Once the run is long
enough for the drive to reach ``vmax`` the increment is ``h / vmax``, so run lengths are
tracked only up to that ``K`` and the search is exact.

The search is A* (heuristic: wavefront distance to the goal times the cheapest step, which
is consistent) restricted to a band of cells with ``d_start + d_goal <= n``. Any path
through a cell outside the band has at least ``n + 1`` steps, so it takes at least
``duration_bound((n + 1) h)`` (the certified bound); with ``n`` the largest step count whose
bound does not exceed a known duration, the band holds every path that is at least as fast,
and the result is the optimum over all grid paths of unit steps (``info["certified"]``).
When that band does not fit ``max_states``, the widest band that fits is searched (exact
within it) and the result says so.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import Field

from framework.base.errors import TripodError
from framework.base.params import Params
from framework.motion.dynamics import duration_bound, polyline_duration, rest_to_rest_time
from framework.planning.paths import merge_collinear
from framework.planning.seeder import Seeder, SeederSpecs, SeedResult
from framework.problem import Problem
from framework.space.safety import path_safety
from framework.space.turn_astar import turn_astar
from framework.space.wavefront import distance_field, neighbour_steps, padded_layout


def run_increments(limits, h: float, kmax: int = 1 << 16) -> np.ndarray:
    """``inc[0] = t(h)``, ``inc[k] = t((k+1) h) - t(k h)`` for ``k = 1..K``: the cost of a
    run's first step and of each further step, with ``inc[k] = inc[K]`` for every ``k > K``.

    ``t`` is the rest-to-rest time of the drives (``framework.motion.dynamics.rest_to_rest_time``);
    ``K`` is found by doubling the horizon until its second half has constant increments.
    """
    n = 64
    while n <= kmax:
        t = rest_to_rest_time(np.arange(n + 1) * h, limits)
        d = np.diff(t)  # d[k] = t((k+1) h) - t(k h)
        last = d[-1]
        off = np.flatnonzero(np.abs(d - last) > 1e-9 * last)
        K = int(off[-1]) + 1 if len(off) else 1
        if K <= n // 2:
            out = d[: K + 1].copy()
            out[K] = h / limits.vmax if abs(last - h / limits.vmax) <= 1e-9 * last else last
            return out
        n *= 2
    raise TripodError(f"turn_wavefront: runs need more than {kmax} steps to reach vmax; grid too fine")


def corner_penalty(inc: np.ndarray) -> float:
    """The most a corner costs, ``max over a, b >= 1`` of ``t(a h) + t(b h) - t((a + b) h)``.

    With increments constant from ``K`` on, ``a`` or ``b`` beyond ``K + 1`` changes nothing."""
    K = len(inc) - 1
    n = 2 * K + 4
    d = np.concatenate([inc, np.full(n, inc[-1])])
    t = np.concatenate([[0.0], np.cumsum(d)])
    a = np.arange(1, K + 2)
    return float((t[a][:, None] + t[a][None, :] - t[a[:, None] + a[None, :]]).max())


def step_limit(limits, h: float, t_ref: float, lo: int, hi: int) -> int:
    """The largest step count ``n`` in ``[lo, hi]`` with ``duration_bound(n h) <= t_ref``
    (``lo - 1`` when there is none): paths with more steps are slower than ``t_ref``."""
    n = lo - 1
    while n < hi and duration_bound((n + 1) * h, limits) <= t_ref * (1 + 1e-12):
        n += 1
    return n


class _Band:
    """Cells with ``d_start + d_goal <= n`` as compact ids over the padded flat grid."""

    def __init__(self, problem: Problem, total: np.ndarray, n: int) -> None:
        free = problem.free
        pshape = np.array(free.shape) + 2
        self.pshape = pshape
        mask = np.zeros(tuple(pshape), dtype=bool)
        mask[tuple(slice(1, -1) for _ in free.shape)] = (total >= 0) & (total <= n)
        self.cells = np.flatnonzero(mask).astype(np.int64)
        self.band_id = np.full(mask.size, -1, dtype=np.int32)
        self.band_id[self.cells] = np.arange(len(self.cells))
        self.strides, self.offsets = padded_layout(free.shape)

    def id_of(self, cell) -> int:
        return int(self.band_id[int(np.dot(np.asarray(cell) + 1, self.strides))])

    def cell_of(self, ids: np.ndarray) -> np.ndarray:
        return np.stack(np.unravel_index(self.cells[ids], tuple(self.pshape)), axis=1) - 1


def turn_search(problem: Problem, limits, total: np.ndarray, n: int, upper: float = np.inf) -> dict:
    """A* over (cell, direction, run length) inside the band ``d_start + d_goal <= n``."""
    h = problem.grid.h
    inc = run_increments(limits, h)
    K = len(inc) - 1
    band = _Band(problem, total, n)
    hcost = problem.dist.reshape(-1)[_unpadded(band, problem)] * float(inc.min())
    s, cost, parent, pops, pushes = turn_astar(band.band_id, band.cells, band.offsets, hcost.astype(float),
                                       inc, K, band.id_of(problem.start), band.id_of(problem.goal),
                                       corner_penalty(inc) * (1 + 1e-12) + 1e-12, upper * (1 + 1e-12))
    out = {"band_cells": len(band.cells), "states": len(band.cells) * len(band.offsets) * K,
           "pops": int(pops), "pushes": int(pushes), "run_states": K}
    if s < 0:
        return {**out, "path": None, "cost": np.inf}
    ids = []
    while s >= 0:
        ids.append(s // (K * len(band.offsets)))
        s = int(parent[s])
    cells = band.cell_of(np.array(ids[::-1], dtype=np.int64))
    path = np.vstack([np.array(problem.start, dtype=np.int64)[None], cells])
    return {**out, "path": path, "cost": float(cost)}


def _unpadded(band: _Band, problem: Problem) -> np.ndarray:
    """Flat unpadded indices of the band's cells (to read fields of the grid's shape)."""
    coords = band.cell_of(np.arange(len(band.cells)))
    return np.ravel_multi_index(tuple(coords.T), problem.free.shape)


class TurnWavefrontSeeder(Seeder):
    """The fastest grid path of unit steps under rest-at-corners drives (one trajectory).

    A planner, not a refiner: no input path changes its result (docs/duration_refiners.md,
    "`turn_wavefront` is a seeder"). Deterministic; the seed is not used. More than one
    trajectory asked for gives the one optimum with a reason.

    Parameters
    ----------
    max_states: memory guard: at most this many (cell, direction, run length) states
        (12 bytes each, plus the heap). The band is widened until it holds every path at
        least as fast as the best one found, or until it would exceed this.
    """

    name = "turn_wavefront"
    specs = SeederSpecs(on_grid=True, deterministic=True, anytime=False)

    class Params(Params):
        max_states: Annotated[int, Field(gt=0, lt=2**31)] = 16_000_000


    def seed(self, problem: Problem, n: int, rng: np.random.Generator) -> SeedResult:
        if n < 1:
            return SeedResult([])
        limits = problem.limits
        best, info = self.search(problem, limits)
        if best is None:
            return SeedResult([], attempts=info["searches"], info=info, reason=(
                f"turn_wavefront: even the band of shortest paths exceeds max_states={self.max_states}"))
        idx = merge_collinear(best["path"])
        pt_ok, seg_ok = path_safety(problem.free, idx)
        if not (pt_ok.all() and seg_ok.all()):  # cannot happen: unit steps between allowed cells
            raise TripodError("turn_wavefront: result not segment-safe")
        out = problem.trajectory(idx)
        info.update(duration_search=best["cost"], duration_output=polyline_duration(out.lengths, limits),
                    runs=len(idx) - 1)
        reason = f"turn_wavefront: one optimum, {n} trajectories asked" if n > 1 else ""
        return SeedResult([out], attempts=info["searches"], info=info, reason=reason)

    def search(self, problem: Problem, limits) -> tuple[dict | None, dict]:
        """The bands' searches: the shortest paths' band first (its optimum is a tight bound
        that prunes the wider bands), then the band of every path at least as fast as the
        best so far, until it holds them all (``certified``) or would exceed ``max_states``."""
        h, D = problem.grid.h, problem.bound_steps
        info: dict = {"searches": 0}
        d_s = distance_field(problem.free, problem.start)
        total = np.where((d_s >= 0) & (problem.dist >= 0), d_s + problem.dist, -1)
        nd_k = len(neighbour_steps(problem.m)) * (len(run_increments(limits, h)) - 1)
        counts = np.cumsum(np.bincount(total[total >= 0]))  # cells with total <= n
        fits = int(np.searchsorted(counts, self.max_states // nd_k, side="right")) - 1
        if fits < D:
            return None, info
        best, n, upper = None, D, np.inf
        while True:
            res = turn_search(problem, limits, total, n, upper)
            info["searches"] += 1
            info.update(band_steps=n, **{k: res[k] for k in ("band_cells", "states", "pops", "pushes", "run_states")})
            if res["path"] is not None and (best is None or res["cost"] < best["cost"]):
                best, upper = res, res["cost"]
            n_need = step_limit(limits, h, upper, D, len(counts) - 1)
            if n_need <= n or n >= fits:
                break
            n = min(n_need, fits)
        info["certified"] = best is not None and n_need <= info["band_steps"]
        return best, info
