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
    return _problem(job, costs.fields[b.cell], a, b)


def _problem(job: Job, field: np.ndarray, a: Target, b: Target) -> Problem:
    prob = Problem(name=f"{job.name}: {a.name} -> {b.name}", space=job.space, start=a.cell,
                   goal=b.cell, objective=objective_of_scene(job.spec), vmax=job.spec.vmax,
                   start_request=a.lengths, goal_request=b.lengths, spec=job.spec)
    prob.__dict__["_wavefront"] = (field, 0.0)  # the cached_property's slot
    return prob


@dataclass
class Setup:
    """What planning a move needs besides its ends: sent once to each worker process."""

    job: Job
    seeder: object
    refiners: object
    seed: int
    rate: float
    n: int


def plan_move(setup: Setup, field: np.ndarray, a: Target, b: Target, bound: float) -> tuple:
    """One move planned from ``a`` to ``b`` (``field`` is ``b``'s wavefront): its trajectory with
    exact ends, schedule, duration, seconds and whether a grid path was planned. Every move
    gets the job's seed, so the result does not depend on which process plans it, or when."""
    t0 = time.perf_counter()
    prob = _problem(setup.job, field, a, b)
    planned = a.cell != b.cell
    if not planned:  # no grid path to plan: the exact ends through the common cell
        traj = Trajectory.from_indices(np.array(a.cell)[None], setup.job.space.grid)
    else:
        res = plan(prob, setup.seeder, setup.refiners, setup.n, setup.seed, continuous=False)
        best = res.best()  # the fastest ok row of the n trajectories
        traj = best[1] if best is not None else require_trajectory(res, f"{a.name} -> {b.name}: the seeder")
    traj, _ = exact_ends(prob, traj, bound)
    frame = schedule_for(prob, traj, setup.rate)
    return traj, frame, float(frame["t"].iloc[-1]), time.perf_counter() - t0, planned


class Planner:
    """Plans moves with one seeder and refiners (``n`` trajectories per move, the fastest ok
    one kept); the same pair of targets is planned once, here (``move``) or on an executor
    (``plan_all``, framework/program/parallel.py)."""

    def __init__(self, job: Job, costs: Costs, seeder, refiners, seed: int = 0,
                 rate: float = 1000.0, n: int = 1) -> None:
        self.job, self.costs = job, costs
        self.setup = Setup(job, seeder, refiners, seed, rate, int(n))
        self.cache: dict[tuple[str, str], Move] = {}
        self.plans = 0

    def move(self, a: Target, b: Target) -> Move:
        k = (a.name, b.name)
        if k not in self.cache:
            self.adopt(a, b, plan_move(self.setup, self.costs.fields[b.cell], a, b, self.costs.of(a, b)))
        return self.cache[k]

    def adopt(self, a: Target, b: Target, out: tuple) -> Move:
        """The ``Move`` of ``plan_move``'s result, cached under its pair."""
        traj, frame, T, secs, planned = out
        self.plans += int(planned)
        mv = Move(a, b, traj, frame, T, self.costs.of(a, b), secs, move_problem(self.job, self.costs, a, b))
        self.cache[(a.name, b.name)] = mv
        return mv


__all__ = ["Move", "Planner", "Setup", "move_problem", "plan_move"]
