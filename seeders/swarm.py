"""Particle swarm optimisation over waypoint coordinates (docs/method.md#seeders, ref. [10]).

A particle is ``K`` waypoints between C0 and CK, continuous in index space; it is snapped
to the grid (rounded) before it is scored. The score is the paper's objective
F = S_inf + alpha S_2 (eq. 3) of the snapped trajectory plus a penalty for every segment
that is not segment-safe (docs/method.md#safety) and for every waypoint outside the goal's
component. Velocities follow the standard inertia-weight update
``v <- w v + c1 r1 (pbest - x) + c2 r2 (lbest - x)`` with a ring (local-best) topology by
default, which keeps the swarm diverse enough to yield several distinct trajectories.
A memetic step repairs a few unsafe personal bests each iteration (unsafe segments
reconnected through a local wavefront search of B, resampled back to K waypoints) so the
swarm finds the safe region even without the wave-guided start. The best distinct snapped
solutions are made safe (unsafe segments reconnected through a
box-restricted wavefront search of B, see ``seeders.waypoints.repair``), so only safe
trajectories are returned.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from framework.base.params import Params
from framework.planning.seeder import Seeder, SeederSpecs, SeedResult
from framework.problem import Problem
from seeders.wave import descend
from seeders.waypoints import (
    Pool,
    batch_objective,
    dedupe,
    fill,
    full_path,
    index_scale,
    reach_mask,
    repair,
    shortfall_reason,
    snap,
    to_trajectories,
)


class SwarmSeeder(Seeder):
    """PSO on ``waypoints`` continuous waypoints; returns the best ``n`` distinct safe ones.

    Parameters
    ----------
    particles: swarm size.
    iterations: velocity/position updates.
    waypoints: inner points per particle (K).
    inertia, cognitive, social: w, c1, c2 of the velocity update.
    vmax_frac: velocity clamp, as a fraction of L per coordinate.
    spread: initial scatter of the waypoints around the C0-CK line, fraction of L.
    guided_fraction: share of particles started around a random directed-wave path
        (its points at K evenly spaced fractions); the rest start around the straight line.
    topology: "ring" (each particle follows the best of itself and its two neighbours)
        or "global".
    penalty: cost of an unsafe segment (or a waypoint outside the goal's component), in
        drive ranges (Lmax - Lmin).
    repair_rate: per iteration, probability that an unsafe personal best is repaired
        (unsafe segments reconnected through B) and resampled to K waypoints; it replaces the
        personal best when it scores better (a memetic step; 0 gives plain PSO).
    repair_box: the search box of that repair is capped at this fraction of L around the
        segment (a repair that needs more is skipped; the final repair has no cap).
    """

    name = "swarm"
    specs = SeederSpecs(on_grid=True, deterministic=True, anytime=False)

    class Params(Params):
        particles: Annotated[int, Field(ge=1)] = 30
        iterations: Annotated[int, Field(ge=0)] = 60
        waypoints: Annotated[int, Field(ge=1)] = 4
        inertia: Annotated[float, Field(allow_inf_nan=False)] = 0.7
        cognitive: Annotated[float, Field(allow_inf_nan=False)] = 1.5
        social: Annotated[float, Field(allow_inf_nan=False)] = 1.5
        vmax_frac: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 0.15
        spread: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.2
        guided_fraction: Annotated[float, Field(ge=0, le=1)] = 0.3
        topology: Literal["ring", "global"] = "ring"
        penalty: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 1.0
        repair_rate: Annotated[float, Field(ge=0, le=1)] = 0.1
        repair_box: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 0.25


    def _score(self, problem: Problem, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Snapped cells ``(P, K, m)``, penalised F and the number of violations per particle."""
        L = problem.grid.L
        cells = np.clip(np.floor(x + 0.5), 0, L).astype(np.int64)
        reach = reach_mask(problem)
        off = (~reach[tuple(cells.reshape(-1, problem.m).T)]).reshape(cells.shape[:2]).sum(axis=1)
        paths = [full_path(problem, c) for c in cells]
        F, bad = batch_objective(problem, paths, self.penalty)
        F = F + self.penalty * L * problem.grid.h * off
        return cells, F, bad + off

    def _init(self, problem: Problem, rng: np.random.Generator) -> np.ndarray:
        P, K, m, L = self.particles, self.waypoints, problem.m, problem.grid.L
        a, b = np.array(problem.start, float), np.array(problem.goal, float)
        t = (np.arange(1, K + 1) / (K + 1))[:, None]
        x = np.empty((P, K, m))
        n_guided = int(round(self.guided_fraction * P))
        for i in range(P):
            if i < n_guided:
                path = descend(problem, rng)
                centre = path[np.round(t[:, 0] * (len(path) - 1)).astype(int)].astype(float)
                x[i] = centre + rng.normal(0.0, 0.25 * self.spread * L, size=(K, m))
            else:
                x[i] = a + t * (b - a) + rng.normal(0.0, self.spread * L, size=(K, m))
        return np.clip(x, 0, L)

    def _resample(self, path: np.ndarray) -> np.ndarray:
        """K inner vertices of a cell path, picked at even fractions of its Chebyshev length."""
        K = self.waypoints
        inner = np.arange(1, len(path) - 1)
        if len(inner) <= K:
            pick = np.concatenate([inner, np.full(K - len(inner), len(path) - 1)]).astype(int)
            return path[np.sort(pick)] if len(inner) else np.repeat(path[-1:], K, axis=0)
        cum = np.concatenate([[0], np.cumsum(np.abs(np.diff(path, axis=0)).max(axis=1))])
        target = cum[-1] * np.arange(1, K + 1) / (K + 1)
        pick = np.clip(np.searchsorted(cum, target), 1, len(path) - 2)
        for i in range(1, K):  # strictly increasing, inside the path
            pick[i] = max(pick[i], pick[i - 1] + 1)
        pick = np.minimum(pick, len(path) - 2)
        return path[pick]

    def _memetic(self, problem: Problem, pbest: np.ndarray, pF: np.ndarray, pbad: np.ndarray,
                 rng: np.random.Generator, score, local: int) -> int:
        """Some unsafe personal bests are repaired and resampled to K points (in place);
        returns the number of repairs tried."""
        fix = [i for i in np.flatnonzero(pbad > 0) if rng.random() < self.repair_rate]
        tried = len(fix)
        if fix:
            fixed = [repair(problem, full_path(problem, snap(problem, pbest[i])), rng, max_margin=local)
                     for i in fix]
            fix = [i for i, f in zip(fix, fixed, strict=True) if f is not None]
            fixed = [f for f in fixed if f is not None]
        if fix:
            cand = np.stack([self._resample(f) for f in fixed]).astype(float)
            cF, cbad = score(cand)
            for j, i in enumerate(fix):
                if cF[j] < pF[i]:
                    pbest[i], pF[i], pbad[i] = cand[j], cF[j], cbad[j]
        return tried

    def _finish(self, problem: Problem, pool: Pool, pbest: np.ndarray, pF: np.ndarray, x: np.ndarray,
                F: np.ndarray, n: int, rng: np.random.Generator) -> int:
        """Repair personal bests, then final positions, then fresh particles, then descents,
        until the pool holds ``n`` paths; returns the attempts."""
        L = problem.grid.L
        tries = 0
        for xs in (pbest[np.argsort(pF, kind="stable")], x[np.argsort(F, kind="stable")]):
            for xi in xs:
                if len(pool) >= n:
                    break
                tries += 1
                pool.add(repair(problem, full_path(problem, snap(problem, xi)), rng))

        def fresh() -> np.ndarray:
            a, b = np.array(problem.start, float), np.array(problem.goal, float)
            t = (np.arange(1, self.waypoints + 1) / (self.waypoints + 1))[:, None]
            xi = a + t * (b - a) + rng.normal(0.0, self.spread * L, size=(self.waypoints, problem.m))
            return repair(problem, full_path(problem, snap(problem, xi)), rng)

        tries += fill(pool, n, fresh, attempts=20 * max(n, 1))
        tries += fill(pool, n, lambda: descend(problem, rng), attempts=20 * max(n, 1))
        return tries

    def seed(self, problem: Problem, n: int, rng: np.random.Generator) -> SeedResult:
        """Run the swarm; archive every safe snapped particle met; return the best ``n``.

        If the archive holds fewer than ``n`` distinct paths, the personal bests and then
        the final positions are repaired (made safe) and added, then fresh random
        particles, then directed-wave descents.
        """
        if not problem.reachable:
            return SeedResult([], reason=problem.unreachable_reason())
        P, L = self.particles, problem.grid.L
        pool = Pool(problem)
        x = self._init(problem, rng)
        v = rng.normal(0.0, 0.05 * L, size=x.shape)
        vmax = max(self.vmax_frac * L, 1.0)

        def score(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            cells, F, bad = self._score(problem, x)
            for c, f, b in zip(cells, F, bad, strict=True):
                if b == 0:
                    pool.add(dedupe(full_path(problem, c)), f, checked=True)
            return F, bad

        F, bad = score(x)
        pbest, pF, pbad = x.copy(), F.copy(), bad.copy()
        repairs = 0
        local = index_scale(problem, self.repair_box)
        ring = np.stack([np.roll(np.arange(P), 1), np.arange(P), np.roll(np.arange(P), -1)], axis=1)
        for _ in range(self.iterations):
            if self.topology == "ring":
                leader = ring[np.arange(P), np.argmin(pF[ring], axis=1)]
                lbest = pbest[leader]
            else:
                lbest = np.broadcast_to(pbest[int(np.argmin(pF))], x.shape)
            r1, r2 = rng.random(x.shape), rng.random(x.shape)
            v = self.inertia * v + self.cognitive * r1 * (pbest - x) + self.social * r2 * (lbest - x)
            v = np.clip(v, -vmax, vmax)
            x = np.clip(x + v, 0, L)
            F, bad = score(x)
            better = F < pF
            pbest[better], pF[better], pbad[better] = x[better], F[better], bad[better]
            repairs += self._memetic(problem, pbest, pF, pbad, rng, score, local)
        tries = self._finish(problem, pool, pbest, pF, x, F, n, rng)
        paths = pool.best(n)
        return SeedResult(
            to_trajectories(problem, paths),
            attempts=P * (self.iterations + 1) + tries,
            failures=0,
            reason=shortfall_reason(self.name, len(paths), n, "the problem admits few distinct safe paths"),
            info={"archive": len(pool), "repairs": repairs, "final_repairs": tries,
                  "best_objective": float(pF.min())},
        )
