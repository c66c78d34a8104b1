"""The refiner interface and pipelines of refiners."""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

from framework.problem import Problem
from framework.trajectory import Trajectory


@dataclass
class RefineResult:
    """Like scipy's ``OptimizeResult``: the new trajectory and how it was obtained.

    ``success`` is False when the refiner gave up; ``trajectory`` is then its input
    unchanged (a refiner never returns an unsafe trajectory as a success).
    """

    trajectory: Trajectory
    success: bool = True
    status: str = "ok"
    iterations: int = 0
    seconds: float = 0.0
    info: dict = field(default_factory=dict)


class Refiner(ABC):
    """One documented method, ``refine``; parameters are constructor arguments."""

    name: str = "abstract"

    @abstractmethod
    def refine(self, problem: Problem, trajectory: Trajectory) -> RefineResult:
        """Improve ``trajectory`` (never worse in the objective, never unsafe)."""

    def __call__(self, problem: Problem, trajectory: Trajectory) -> RefineResult:
        t0 = time.perf_counter()
        res = self.refine(problem, trajectory)
        res.seconds = time.perf_counter() - t0
        return res


def run_pipeline(problem: Problem, trajectory: Trajectory, refiners: list[Refiner]) -> tuple[Trajectory, list[RefineResult]]:
    """Apply refiners in order; each gets the previous one's output."""
    results = []
    for r in refiners:
        res = r(problem, trajectory)
        results.append(res)
        trajectory = res.trajectory
    return trajectory, results
