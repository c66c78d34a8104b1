"""Planning the positioning moves of a tour with a seeder and refiners (docs/program.md).

Each move is one ``Problem`` on the job's space: C0 and CK the cells of the exit and entry
approach poses, ``start_request``/``goal_request`` their exact lengths, the wavefront of the
entry target reused from the bounds (``Costs.fields``, never computed twice). It is planned by
``framework.planning.pipeline.plan``; its exact ends come from ``framework.program.ends`` and its
duration is the last ``t`` of its ``schedule_for`` schedule (framework/motion/dynamics.py).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from framework.motion.dynamics import schedule_for
from framework.motion.trajectory import Trajectory
from framework.planning.pipeline import plan, require_trajectory
from framework.problem.build import objective_of_scene
from framework.problem.definition import Problem
from framework.program.costs import Costs
from framework.program.ends import exact_ends
from framework.program.spec import Job, Target


@dataclass
class Move:
    """One planned move: its ends, trajectory (exact ends), schedule (``schedule_for`` at the
    planner's rate), duration (the schedule's last ``t``) and bound (seconds)."""

    a: Target
    b: Target
    traj: Trajectory
    frame: pd.DataFrame
    duration: float
    bound: float
    seconds: float
    problem: Problem

    @property
    def gap(self) -> float:
        if self.bound > 0:
            return self.duration / self.bound - 1.0
        return 0.0 if self.duration == 0 else math.inf


def move_problem(job: Job, costs: Costs, a: Target, b: Target) -> Problem:
    """The single-move ``Problem`` from ``a`` to ``b``, with ``b``'s wavefront attached."""
    prob = Problem(name=f"{job.name}: {a.name} -> {b.name}", space=job.space, start=a.cell,
                   goal=b.cell, objective=objective_of_scene(job.spec), vmax=job.spec.vmax,
                   start_request=a.lengths, goal_request=b.lengths, spec=job.spec)
    prob.__dict__["_wavefront"] = (costs.fields[b.cell], 0.0)  # the cached_property's slot
    return prob


class Planner:
    """Plans moves with one seeder and refiners (``n`` trajectories per move, the fastest ok
    one kept); the same pair of targets is planned once."""

    def __init__(self, job: Job, costs: Costs, seeder, refiners, seed: int = 0,
                 rate: float = 1000.0, n: int = 1) -> None:
        self.job, self.costs, self.seeder, self.refiners, self.seed = job, costs, seeder, refiners, seed
        self.rate, self.n = rate, int(n)
        self.cache: dict[tuple[str, str], Move] = {}
        self.plans = 0

    def move(self, a: Target, b: Target) -> Move:
        k = (a.name, b.name)
        if k not in self.cache:
            self.cache[k] = self._plan(a, b)
        return self.cache[k]

    def _plan(self, a: Target, b: Target) -> Move:
        t0 = time.perf_counter()
        prob = move_problem(self.job, self.costs, a, b)
        if a.cell == b.cell:  # no grid path to plan: the exact ends through the common cell
            traj = Trajectory.from_indices(np.array(a.cell)[None], self.job.space.grid)
        else:
            self.plans += 1
            res = plan(prob, self.seeder, self.refiners, self.n, self.seed, continuous=False)
            best = res.best()  # the fastest ok row of the n trajectories
            traj = best[1] if best is not None else require_trajectory(res, f"{a.name} -> {b.name}: the seeder")
        bound = self.costs.of(a, b)
        traj, _ = exact_ends(prob, traj, bound)
        frame = schedule_for(prob, traj, self.rate)
        T = float(frame["t"].iloc[-1])
        return Move(a, b, traj, frame, T, bound, time.perf_counter() - t0, prob)


__all__ = ["Move", "Planner", "move_problem"]
