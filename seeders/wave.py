"""The directed wave: wavefront from CK, random descent from C0 (docs/method.md#seeders,
docs/method.md#the-lower-bound)."""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import Field

from framework.base.params import Params
from framework.motion.trajectory import Trajectory
from framework.planning.seeder import Seeder, SeederSpecs, SeedResult
from framework.problem import Problem
from framework.space.wavefront import neighbour_steps


def descend(problem: Problem, rng: np.random.Generator, dist: np.ndarray | None = None,
            start: tuple[int, ...] | None = None) -> np.ndarray:
    """One random steepest descent of the distance field from C0 to CK, ``(d + 1, m)`` indices.

    ``dist`` (default: the wavefront from CK) and ``start`` (default: C0) give a random
    shortest path from any cell to the source of any distance field.

    At each step one neighbour whose distance is one less is chosen uniformly at random,
    so the path has exactly ``d`` unit steps: Chebyshev-optimal on the grid.
    """
    dist = problem.dist if dist is None else dist
    steps = neighbour_steps(problem.m)
    shape = np.array(dist.shape)
    cur = np.array(problem.start if start is None else start, dtype=np.int64)
    d = int(dist[tuple(cur)])
    path = np.empty((d + 1, problem.m), dtype=np.int64)
    path[0] = cur
    for k in range(1, d + 1):
        nb = cur + steps
        inside = np.all((nb >= 0) & (nb < shape), axis=1)
        nb = nb[inside]
        cand = nb[dist[tuple(nb.T)] == d - k]
        cur = cand[rng.integers(len(cand))]
        path[k] = cur
    return path


class WaveSeeder(Seeder):
    """Directed wave. Every path is Chebyshev-optimal: its length is the lower bound.

    Parameters
    ----------
    max_attempts_factor: descents tried per trajectory asked for, to find distinct ones.
    """

    name = "wave"
    specs = SeederSpecs(on_grid=True, deterministic=True, anytime=False)

    class Params(Params):
        max_attempts_factor: Annotated[int, Field(ge=1)] = 20

    def seed(self, problem: Problem, n: int, rng: np.random.Generator) -> SeedResult:
        if not problem.reachable:
            return SeedResult([], reason=problem.unreachable_reason())
        seen: set[bytes] = set()
        out: list[Trajectory] = []
        attempts = 0
        while len(out) < n and attempts < self.max_attempts_factor * max(n, 1):
            attempts += 1
            path = descend(problem, rng)
            key = path.tobytes()
            if key in seen:
                continue
            seen.add(key)
            out.append(problem.trajectory(path))
        reason = ""
        if len(out) < n:
            reason = f"only {len(out)} distinct Chebyshev-optimal paths found in {attempts} descents"
        return SeedResult(out, attempts=attempts, failures=attempts - len(out), reason=reason)
