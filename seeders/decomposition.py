"""Decomposition of linear and angular coordinates (docs/method.md#seeders, the paper's ref. [10]).

The motion from the start pose to the goal pose is split into linear phases (x, y move on
a straight line at fixed phi) and angular phases (phi turns at fixed x, y), in random
order (linear or angular first) and with random intermediate levels (intermediate phi
values and intermediate (x, y) points off the straight line). Each phase is mapped to joint
space by the inverse kinematics (paper eq. 6), sampled densely and rasterised onto the
joint grid as a chain of unit steps (an m-D Bresenham between consecutive cells, so every
step goes to one of the 3^m - 1 neighbours). Where a phase runs through forbidden cells of
B (the workpiece, the workspace border, the singularity margin) the blocked run is replaced
by a detour: a random shortest path of the wavefront restricted to a box around the run's
two free ends, grown until it succeeds (so a reachable goal is always reached).

Start and goal poses are the forward kinematics of the start and goal cells (the first
pose of the chosen aspect), so the rasterised chain starts at C0 and ends at CK exactly.

Mechanisms without an angular pose coordinate (a scene given in joint space, the two-rod
point) have no linear/angular split; there the seeder falls back to a per-drive decomposition: one drive
moves at a time, in random order and with random intermediate levels, and says so in
``SeedResult.info["mode"]``.
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
from pydantic import Field

from framework.base.params import Params
from framework.planning.seeder import Seeder, SeederSpecs, SeedResult
from framework.problem import Problem
from seeders.waypoints import (
    Pool,
    connect,
    erase_loops,
    merge_collinear,
    rasterise,
    reach_mask,
    shortfall_reason,
    to_trajectories,
    unit_line,
)

POSE = "linear/angular"
PER_DRIVE = "per-drive"


class DecompositionSeeder(Seeder):
    """Linear/angular decomposition in pose space (per-drive in joint-space scenes).

    Parameters
    ----------
    max_levels: each trajectory has 1..max_levels (linear, angular) phase pairs (per drive:
        1..max_levels moves of each drive).
    phi_spread_deg: intermediate phi levels are drawn from the start-goal phi interval
        widened by this much on each side (clipped to the mechanism's phi range).
    xy_spread: intermediate (x, y) points are offset from the start-goal line by a normal
        deviate of this fraction of its length (perpendicular and along).
    drive_spread: per-drive mode: intermediate levels widen the start-goal interval of a
        drive by this fraction of L.
    samples_per_cell: IK samples per cell of Chebyshev index length of a phase.
    margin: initial half-width (cells) of the detour search box around a blocked run.
    max_attempts_factor: plans tried per trajectory asked for, to find distinct ones.
    """

    name = "decomposition"
    specs = SeederSpecs(on_grid=True, deterministic=True, anytime=False)

    class Params(Params):
        max_levels: Annotated[int, Field(ge=1)] = 2
        phi_spread_deg: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 10.0
        xy_spread: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.3
        drive_spread: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.1
        samples_per_cell: Annotated[float, Field(ge=1, allow_inf_nan=False)] = 3.0
        margin: Annotated[int, Field(ge=0)] = 3
        max_attempts_factor: Annotated[int, Field(ge=1)] = 20

    def setup(self) -> None:
        self.phi_spread = math.radians(self.phi_spread_deg)


    # --- plans: lists of phases, each a (K, m) array of fractional grid indices ----------------

    def _phase(self, problem: Problem, pose_a: np.ndarray, pose_b: np.ndarray) -> np.ndarray:
        """A straight pose-space phase ``a -> b`` through IK, sampled densely in index units."""
        mech, grid = problem.mechanism, problem.grid
        t = np.linspace(0.0, 1.0, 33)[:, None]
        coarse = grid.index(mech.ik(pose_a + t * (pose_b - pose_a)))
        cells = float(np.abs(np.diff(coarse, axis=0)).max(axis=1).sum())
        k = max(2, int(math.ceil(cells * self.samples_per_cell)) + 1)
        t = np.linspace(0.0, 1.0, k)[:, None]
        return grid.index(mech.ik(pose_a + t * (pose_b - pose_a)))

    def _pose_plan(self, problem: Problem, p0: np.ndarray, pk: np.ndarray, rng: np.random.Generator) -> tuple[list[np.ndarray], dict]:
        k = int(rng.integers(1, self.max_levels + 1))
        linear_first = bool(rng.random() < 0.5)
        lo_phi, hi_phi = getattr(problem.mechanism, "phi_bounds_rad", (-math.pi, math.pi))
        a_phi, b_phi = sorted((float(p0[2]), float(pk[2])))
        phis = rng.uniform(max(a_phi - self.phi_spread, lo_phi), min(b_phi + self.phi_spread, hi_phi), size=k - 1)
        phis = np.append(phis, pk[2])
        d = pk[:2] - p0[:2]
        perp = np.array([-d[1], d[0]])
        ts = np.sort(rng.random(k - 1))
        xys = [p0[:2] + t * d + rng.normal(0.0, self.xy_spread) * perp + rng.normal(0.0, 0.3 * self.xy_spread) * d
               for t in ts]
        xys.append(pk[:2])
        cur = p0.astype(float).copy()
        phases = []
        for xy, phi in zip(xys, phis, strict=True):
            for kind in (("linear", "angular") if linear_first else ("angular", "linear")):
                nxt = cur.copy()
                if kind == "linear":
                    nxt[:2] = xy
                else:
                    nxt[2] = phi
                if not np.array_equal(nxt, cur):
                    phases.append(self._phase(problem, cur, nxt))
                cur = nxt
        return phases, {"pairs": k, "first": "linear" if linear_first else "angular"}

    def _drive_plan(self, problem: Problem, rng: np.random.Generator) -> tuple[list[np.ndarray], dict]:
        m, L = problem.m, problem.grid.L
        s, g = np.array(problem.start), np.array(problem.goal)
        pad = self.drive_spread * L
        moves: list[list[int]] = []
        for j in range(m):
            kj = int(rng.integers(1, self.max_levels + 1))
            lo, hi = max(min(s[j], g[j]) - pad, 0), min(max(s[j], g[j]) + pad, L)
            levels = [int(v) for v in np.floor(rng.uniform(lo, hi, size=kj - 1) + 0.5)] + [int(g[j])]
            moves.append(levels)
        order = rng.permutation(np.repeat(np.arange(m), [len(mv) for mv in moves]))
        cur = s.copy()
        nxt_level = [0] * m
        phases = []
        for j in order:
            nxt = cur.copy()
            nxt[j] = moves[j][nxt_level[j]]
            nxt_level[j] += 1
            if not np.array_equal(nxt, cur):
                phases.append(unit_line(cur, nxt).astype(float))
            cur = nxt
        return phases, {"order": [int(j) for j in order]}

    # --- rasterise and detour ----------------------------------------------------------------

    def _realise(self, problem: Problem, phases: list[np.ndarray], rng: np.random.Generator) -> tuple[np.ndarray, int]:
        """Rasterised chain of unit steps with every blocked run replaced by a detour."""
        s, g = np.array(problem.start), np.array(problem.goal)
        chain = rasterise(np.concatenate([s[None].astype(float), *phases, g[None].astype(float)]), problem.grid.L)
        reach = reach_mask(problem)
        ok = reach[tuple(chain.T)]
        if ok.all():
            return chain, 0
        parts: list[np.ndarray] = []
        detours = 0
        i = 0
        N = len(chain)
        while i < N:
            if ok[i]:
                j = i
                while j + 1 < N and ok[j + 1]:
                    j += 1
                parts.append(chain[i:j + 1])
                i = j + 1
                continue
            j = i
            while not ok[j]:
                j += 1  # ok[-1] holds (CK is allowed), so this stops
            det = connect(problem, chain[i - 1], chain[j], rng, self.margin)
            if det is None:  # cannot happen: both ends lie in the goal's component
                raise RuntimeError("detour ends are not connected")
            parts.append(det[1:-1])
            detours += 1
            i = j
        return np.concatenate(parts), detours

    def seed(self, problem: Problem, n: int, rng: np.random.Generator) -> SeedResult:
        """Random decompositions until ``n`` distinct safe trajectories (or attempts run out)."""
        if not problem.reachable:
            return SeedResult([], reason=problem.unreachable_reason())
        mech = problem.mechanism
        mode = PER_DRIVE
        p0 = pk = None
        if mech.has_fk and tuple(mech.pose_names) == ("x", "y", "phi"):
            poses, mask = problem.poses_along(np.vstack([problem.start_lengths, problem.goal_lengths]))
            if mask.any(axis=1).all():
                p0 = poses[0][np.argmax(mask[0])]
                pk = poses[1][np.argmax(mask[1])]
                mode = POSE
        info: dict = {"mode": mode}
        if mode == PER_DRIVE:
            info["note"] = (
                f"mechanism '{mech.kind}' has no angular pose coordinate (poses {list(mech.pose_names)}): per-drive "
                "decomposition (one drive moves at a time, random order and intermediate levels)"
            )
        pool = Pool(problem)
        attempts = detours = 0
        while len(pool) < n and attempts < self.max_attempts_factor * max(n, 1):
            attempts += 1
            if mode == POSE:
                phases, _ = self._pose_plan(problem, p0, pk, rng)
            else:
                phases, _ = self._drive_plan(problem, rng)
            chain, nd = self._realise(problem, phases, rng)
            detours += nd
            pool.add(merge_collinear(erase_loops(chain)))
        paths = pool.first(n)
        info.update(detours=detours)
        return SeedResult(
            to_trajectories(problem, paths),
            attempts=attempts,
            failures=attempts - len(paths),
            reason=shortfall_reason(self.name, len(paths), n, f"{attempts} random decompositions tried"),
            info=info,
        )
