"""Genetic algorithm over waypoint sequences (docs/method.md#seeders, the paper's ref. [10]).

An individual is a variable-length sequence of grid waypoints between C0 and CK; the
trajectory joins C0, the waypoints and CK by straight segments. Selection is on the
paper's objective F = S_inf + alpha S_2 (eq. 3) plus a penalty for every segment that is
not segment-safe (docs/method.md#safety). Operators: one-point cut-and-splice crossover, and the
mutations move, insert and delete a waypoint; a repair operator reconnects an unsafe
segment through a wavefront search of B restricted to a box around it (then shortcut).
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import Field

from framework.base.params import Params
from framework.planning.seeder import Seeder, SeederSpecs, SeedResult
from framework.problem import Problem
from seeders.wave import descend
from seeders.waypoints import (
    Pool,
    batch_objective,
    fill,
    full_path,
    index_scale,
    reach_mask,
    repair,
    shortfall_reason,
    snap,
    to_trajectories,
)


class GeneticSeeder(Seeder):
    """GA on waypoint sequences; returns the best ``n`` distinct safe individuals.

    Parameters
    ----------
    population: individuals per generation.
    generations: generations evolved.
    init_waypoints: an initial individual has 1..init_waypoints waypoints.
    max_waypoints: waypoints an individual may hold (longer ones are cut at random).
    guided_fraction: share of the initial population drawn from random directed-wave
        descents (waypoints sampled off a Chebyshev-optimal path, then jittered); the rest
        are uniform random cells of the goal's component near the C0-CK box.
    crossover_rate: probability that a child is a cut-and-splice of two parents.
    move_rate, insert_rate, delete_rate: per-child probabilities of each mutation.
    move_scale: a moved waypoint shifts by up to this fraction of L per coordinate.
    creep_rate: share of the moves that shift by at most one cell instead (fine tuning).
    repair_rate: per generation, probability that an unsafe individual gets its first
        unsafe segment reconnected (Lamarckian repair).
    tournament: tournament size for parent selection.
    elite: best individuals copied unchanged into the next generation.
    penalty: cost of an unsafe segment, in drive ranges (Lmax - Lmin).
    repair_box: the search box of that repair is capped at this fraction of L around the
        segment (a repair that needs more is skipped; the final repair has no cap).
    """

    name = "genetic"
    specs = SeederSpecs(on_grid=True, deterministic=True, anytime=False)

    class Params(Params):
        population: Annotated[int, Field(ge=2)] = 40
        generations: Annotated[int, Field(ge=0)] = 40
        init_waypoints: Annotated[int, Field(ge=1)] = 4
        max_waypoints: Annotated[int, Field(ge=1)] = 16
        guided_fraction: Annotated[float, Field(ge=0, le=1)] = 0.25
        crossover_rate: Annotated[float, Field(ge=0, le=1)] = 0.7
        move_rate: Annotated[float, Field(ge=0, le=1)] = 0.5
        insert_rate: Annotated[float, Field(ge=0, le=1)] = 0.2
        delete_rate: Annotated[float, Field(ge=0, le=1)] = 0.2
        move_scale: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.08
        repair_rate: Annotated[float, Field(ge=0, le=1)] = 0.3
        tournament: Annotated[int, Field(ge=1)] = 3
        elite: Annotated[int, Field(ge=0)] = 4
        penalty: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 1.0
        repair_box: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 0.25
        creep_rate: Annotated[float, Field(ge=0, le=1)] = 0.5

    def setup(self) -> None:
        self.elite = min(self.elite, self.population)


    # --- initial population ---------------------------------------------------------------

    def _guided(self, problem: Problem, rng: np.random.Generator) -> np.ndarray:
        path = descend(problem, rng)
        k = int(rng.integers(1, self.init_waypoints + 1))
        if len(path) <= 2:
            return np.zeros((0, problem.m), dtype=np.int64)
        pick = np.sort(rng.choice(np.arange(1, len(path) - 1), size=min(k, len(path) - 2), replace=False))
        s = index_scale(problem, self.move_scale / 2)
        return snap(problem, path[pick] + rng.integers(-s, s + 1, size=(len(pick), problem.m)))

    def _random(self, problem: Problem, rng: np.random.Generator) -> np.ndarray:
        a, b = np.array(problem.start), np.array(problem.goal)
        pad = index_scale(problem, 0.25)
        lo = np.maximum(np.minimum(a, b) - pad, 0)
        hi = np.minimum(np.maximum(a, b) + pad, problem.grid.L)
        k = int(rng.integers(1, self.init_waypoints + 1))
        pts = rng.integers(lo, hi + 1, size=(k, problem.m))
        # order along C0 -> CK so the first generation is not all zig-zags
        t = (pts - a) @ (b - a) / max(float((b - a) @ (b - a)), 1.0)
        return snap(problem, pts[np.argsort(t, kind="stable")])

    # --- operators --------------------------------------------------------------------------

    def _crossover(self, p1: np.ndarray, p2: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        i = int(rng.integers(0, len(p1) + 1))
        j = int(rng.integers(0, len(p2) + 1))
        return np.vstack([p1[:i], p2[j:]])

    def _mutate(self, problem: Problem, wps: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        m = problem.m
        s = index_scale(problem, self.move_scale)
        if len(wps) and rng.random() < self.move_rate:
            i = int(rng.integers(len(wps)))
            wps = wps.copy()
            # half the moves are creep moves of one cell: fine tuning near the optimum
            step = 1 if rng.random() < self.creep_rate else s
            wps[i] = snap(problem, wps[i] + rng.integers(-step, step + 1, size=m))[0]
        if rng.random() < self.insert_rate and len(wps) < self.max_waypoints:
            full = full_path(problem, wps)
            i = int(rng.integers(len(full) - 1))
            mid = (full[i] + full[i + 1]) / 2 + rng.integers(-s, s + 1, size=m)
            wps = np.vstack([wps[:i], snap(problem, mid), wps[i:]])
        if len(wps) and rng.random() < self.delete_rate:
            i = int(rng.integers(len(wps)))
            wps = np.delete(wps, i, axis=0)
        return wps

    def _clean(self, problem: Problem, wps: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Canonical form: no repeated consecutive waypoints, none equal to C0/CK, capped size."""
        full = full_path(problem, wps)
        keep = np.ones(len(full), dtype=bool)
        keep[1:] = np.any(full[1:] != full[:-1], axis=1)
        full = full[keep]
        if len(full) >= 2 and np.array_equal(full[-1], full[-2]):
            full = full[:-1]
        inner = full[1:-1] if len(full) > 2 else full[:0]
        inner = inner[np.any(inner != np.array(problem.goal), axis=1)]
        if len(inner) > self.max_waypoints:
            keep_i = np.sort(rng.choice(len(inner), size=self.max_waypoints, replace=False))
            inner = inner[keep_i]
        return inner

    # --- one generation, the end -----------------------------------------------------------

    def _generation(self, problem: Problem, pop: list[np.ndarray], F: np.ndarray, bad: np.ndarray,
                    rng: np.random.Generator, evaluate, local: int):
        """Repair some unsafe individuals, then elitism and tournaments; the next population
        with its ``(F, unsafe)`` and the number of repairs tried."""
        P = self.population
        # Lamarckian repair of some unsafe individuals
        fixed = [int(i) for i in np.flatnonzero(bad > 0) if rng.random() < self.repair_rate]
        for i in fixed:
            path = repair(problem, full_path(problem, pop[i]), rng, limit=1, max_margin=local)
            if path is not None:
                pop[i] = self._clean(problem, path[1:-1], rng)
        if fixed:
            F[fixed], bad[fixed] = evaluate([pop[i] for i in fixed])
        order = np.argsort(F, kind="stable")
        nxt = [pop[i] for i in order[: self.elite]]
        while len(nxt) < P:
            t1 = rng.integers(P, size=self.tournament)
            p1 = pop[int(t1[np.argmin(F[t1])])]
            if rng.random() < self.crossover_rate:
                t2 = rng.integers(P, size=self.tournament)
                child = self._crossover(p1, pop[int(t2[np.argmin(F[t2])])], rng)
            else:
                child = p1
            child = self._mutate(problem, child, rng)
            nxt.append(self._clean(problem, child, rng))
        F2, bad2 = evaluate(nxt)
        return nxt, F2, bad2, len(fixed)

    def _finish(self, problem: Problem, pool: Pool, pop: list[np.ndarray], F: np.ndarray, bad: np.ndarray,
                n: int, rng: np.random.Generator) -> tuple[int, int]:
        """The final population, best first, each made fully safe; then new individuals until
        the pool holds ``n`` paths. Returns ``(final repairs, extra attempts)``."""
        final = 0
        for i in np.argsort(F, kind="stable"):
            if len(pool) >= max(n, 1) * 2:
                break
            if bad[i]:
                pool.add(repair(problem, full_path(problem, pop[i]), rng))
                final += 1
        extra = fill(pool, n, lambda: repair(problem, full_path(problem, self._random(problem, rng)), rng),
                     attempts=20 * max(n, 1))
        extra += fill(pool, n, lambda: descend(problem, rng), attempts=20 * max(n, 1))
        return final, extra

    # --- the algorithm ----------------------------------------------------------------------

    def seed(self, problem: Problem, n: int, rng: np.random.Generator) -> SeedResult:
        """Evolve the population; return the ``n`` best distinct safe individuals (by F).

        Safe individuals met during evolution are archived; the final population is fully
        repaired; if that still gives fewer than ``n`` distinct paths, new random
        individuals are repaired until it does (or the attempts run out).
        """
        if not problem.reachable:
            return SeedResult([], reason=problem.unreachable_reason())
        reach_mask(problem)
        P = self.population
        n_guided = int(round(self.guided_fraction * P))
        pop = [self._guided(problem, rng) if i < n_guided else self._random(problem, rng) for i in range(P)]
        pop = [self._clean(problem, w, rng) for w in pop]
        pool = Pool(problem)
        repairs = 0
        local = index_scale(problem, self.repair_box)

        def evaluate(pop: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
            paths = [full_path(problem, w) for w in pop]
            F, bad = batch_objective(problem, paths, self.penalty)
            for f, b, path in zip(F, bad, paths, strict=True):
                if b == 0:
                    pool.add(path, f, checked=True)
            return F, bad

        F, bad = evaluate(pop)
        for _ in range(self.generations):
            pop, F, bad, fixed = self._generation(problem, pop, F, bad, rng, evaluate, local)
            repairs += fixed
        final, extra = self._finish(problem, pool, pop, F, bad, n, rng)
        paths = pool.best(n)
        return SeedResult(
            to_trajectories(problem, paths),
            attempts=P * (self.generations + 1) + final + extra,
            failures=0,
            reason=shortfall_reason(self.name, len(paths), n, "the problem admits few distinct safe paths"),
            info={"archive": len(pool), "repairs": repairs, "extra_attempts": extra,
                  "best_objective": float(F.min()) if len(F) else float("nan")},
        )
