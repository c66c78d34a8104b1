"""The refiner interface and pipelines of refiners."""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

from framework.base.params import Plugin
from framework.base.status import Status
from framework.motion.trajectory import Trajectory
from framework.problem import Problem


@dataclass
class RefineResult:
    """Like scipy's ``OptimizeResult``: the new trajectory and how it was obtained.

    ``status`` is a ``Status`` code and ``message`` says what happened in words. Unless the
    status is ``ok``, ``trajectory`` is the input unchanged (a refiner never returns an unsafe
    trajectory, nor one worse than its input, as a success).
    """

    trajectory: Trajectory
    status: Status = Status.ok
    message: str = ""
    info: dict = field(default_factory=dict)
    iterations: int = 0
    seconds: float = 0.0

    def __post_init__(self) -> None:
        self.status = Status(self.status)

    @property
    def success(self) -> bool:
        """True for ``ok`` and ``not_improved`` (the refiner ran and its answer stands)."""
        return self.status.success


class Refiner(Plugin, ABC):
    """One documented method, ``refine``; parameters are constructor arguments, typed by the
    ``Params`` model. A bad parameter is a ``framework.base.errors.TripodError``."""

    kind = "refiner"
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
