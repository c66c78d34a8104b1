"""Probabilistic roadmap seeder: OMPL's PRM in the joint-space box (docs/method.md#seeders).

The roadmap is OMPL's ``og.PRM`` over ``[0, L]^m`` in index units: states are valid when
point-safe in B, motions are validated exactly against B's cells (a Python
``ob.MotionValidator`` calling ``framework.space.safety.segments_safe``). It is grown in a fresh
subprocess seeded from the Generator passed in, with a budget of milestones (not wall time),
so the same seed gives the same roadmap and the same trajectories.

The query runs here: Dijkstra on the roadmap under the paper's objective (eq. 3), then
alternative routes by the penalty method (the weight of every edge already used grows by
``1 + penalty``). Each roadmap path is snapped to the grid and made segment-safe
(``framework.planning.paths.snap_to_grid``: safe segments between the snapped cells are kept, others are
rasterised into the cells the original segment crosses and repaired through a local
wavefront of B where needed, then shortcut with the exact check).
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from framework.base.params import Params
from framework.planning.seeder import Seeder, SeederSpecs, SeedResult
from framework.planning.snap import snap_to_grid
from framework.problem import Problem
from seeders.ompl.jobs import child_seeds, run_jobs
from seeders.ompl.roadmap import roadmap_paths
from seeders.ompl.space import Scene
from seeders.waypoints import Pool, shortfall_reason, to_trajectories


class PRMSeeder(Seeder):
    """OMPL PRM roadmap, snapped segment-safe grid paths.

    Parameters
    ----------
    milestones: roadmap size before the first query (OMPL milestones, start and goal included).
    max_milestones: if C0 and CK are not connected yet, the budget doubles up to this.
    chunk: milestones per ``growRoadmap`` call (``expandRoadmap`` gets half as many: OMPL's 2:1).
    max_nearest: neighbours PRM tries to connect each new milestone to (OMPL's default 10).
    mode: "alternatives" (one roadmap, n routes by the penalty method) or "independent"
        (n roadmaps from n seeds, each in its own process, the shortest route of each).
    penalty: weight growth of used edges between alternative routes.
    attempts_factor: roadmap routes tried per trajectory asked for.
    time_limit: optional wall-clock cap (seconds) on growing a roadmap; when set, results
        can depend on the machine's speed, so the seeder is flagged non-deterministic.
    workers: processes run at once in "independent" mode (default: up to 2).
    """

    name = "prm"
    specs = SeederSpecs(on_grid=True, deterministic=True, anytime=False)

    class Params(Params):
        milestones: Annotated[int, Field(ge=2)] = 300
        max_milestones: Annotated[int, Field(ge=2)] = 20000
        chunk: Annotated[int, Field(ge=1)] = 50
        max_nearest: Annotated[int, Field(ge=1)] = 10
        mode: Literal["alternatives", "independent"] = "alternatives"
        penalty: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.25
        attempts_factor: Annotated[int, Field(ge=1)] = 4
        time_limit: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
        workers: Annotated[int, Field(ge=1)] | None = None

        @model_validator(mode="after")
        def _budget(self) -> PRMSeeder.Params:
            if self.max_milestones < self.milestones:
                raise ValueError(f"need 2 <= milestones <= max_milestones (got {self.milestones}, "
                                 f"{self.max_milestones})")
            return self

    def setup(self) -> None:
        # a wall-clock cap makes the result depend on the machine's speed
        self.specs = SeederSpecs(on_grid=True, deterministic=self.time_limit is None, anytime=False)


    def _job(self, scene: Scene, seed: int) -> dict:
        return {"kind": "roadmap", "scene": scene, "seed": seed, "milestones": self.milestones,
                "max_milestones": self.max_milestones, "chunk": self.chunk,
                "max_nearest": self.max_nearest, "time_limit": self.time_limit}

    def seed(self, problem: Problem, n: int, rng: np.random.Generator) -> SeedResult:
        scene = Scene.of(problem)
        k = 1 if self.mode == "alternatives" else max(n, 1)
        seeds = child_seeds(rng, k)
        workers = self.workers or min(k, 2)
        results = run_jobs([self._job(scene, s) for s in seeds], workers=workers)
        pool = Pool(problem)
        attempts = failures = 0
        runs, errors = [], []
        snap_counts = {"segments": 0, "kept": 0, "rasterised": 0, "repaired": 0, "failed": 0}
        per_roadmap = self.attempts_factor * max(n, 1) if self.mode == "alternatives" else self.attempts_factor
        for seed, res in zip(seeds, results, strict=True):
            if "error" in res:
                errors.append(res["error"])
                runs.append({"seed": seed, "error": res["error"]})
                continue
            runs.append({"seed": seed, **{key: res[key] for key in (
                "connected", "milestones", "edges", "rounds", "timed_out", "motion_checks",
                "motions_rejected", "seconds")}})
            if not res["connected"]:
                continue
            target = len(pool) + (n - len(pool) if self.mode == "alternatives" else 1)
            routes = roadmap_paths(res["V"], res["E"], res["start"], res["goal"],
                                   problem.grid.h, problem.objective, per_roadmap, self.penalty)
            for pts in routes:
                if len(pool) >= min(target, n):
                    break
                attempts += 1
                cells, counts = snap_to_grid(problem, pts, rng)
                for key, v in counts.items():
                    snap_counts[key] += v
                if cells is None:
                    snap_counts["failed"] += 1
                    failures += 1
                elif not pool.add(cells):
                    failures += 1  # a duplicate once snapped
        paths = pool.first(n)
        reason = ""
        if len(paths) < n:
            if errors:
                detail = errors[0]
            elif not any(r.get("connected") for r in runs):
                lim = f" or {self.time_limit:g} s" if self.time_limit is not None else ""
                detail = (f"the PRM roadmap did not connect C0 and CK within {self.max_milestones} "
                          f"milestones{lim}")
            else:
                detail = f"{attempts} roadmap routes gave {len(paths)} distinct grid paths"
            reason = shortfall_reason(self.name, len(paths), n, detail)
        info = {"mode": self.mode, "ompl_seeds": seeds, "runs": runs, "snap": snap_counts}
        return SeedResult(to_trajectories(problem, paths), attempts=attempts, failures=failures,
                          reason=reason, deterministic=self.deterministic, info=info)
