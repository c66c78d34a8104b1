"""The seeder interface: an initial family of trajectories from C0 to CK."""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from framework.base.params import Plugin
from framework.motion.trajectory import Trajectory
from framework.problem import Problem


@dataclass(frozen=True)
class SeederSpecs:
    """What a seeder promises, as OMPL's PlannerSpecs: its trajectories lie on the grid
    (``on_grid``), the same seed gives the same result (``deterministic``), and it keeps
    improving with more time (``anytime``)."""

    on_grid: bool = True
    deterministic: bool = True
    anytime: bool = False


@dataclass
class SeedResult:
    """What a seeder produced and what happened on the way.

    ``trajectories`` are point-safe and segment-safe trajectories from ``problem.start`` to
    ``problem.goal`` (grid trajectories when ``specs.on_grid``); fewer than asked only with a
    ``reason``.
    """

    trajectories: list[Trajectory]
    attempts: int = 0
    failures: int = 0
    seconds: float = 0.0
    reason: str = ""
    deterministic: bool = True
    info: dict = field(default_factory=dict)


class Seeder(Plugin, ABC):
    """One documented method, ``seed``; parameters are constructor arguments, typed by the
    ``Params`` model (made from the constructor's signature unless the class declares one).

    All randomness comes from the ``numpy.random.Generator`` passed in, so a seeder is
    reproducible from its seed (``specs.deterministic = False`` says where it is not). A bad
    parameter is a ``framework.base.errors.TripodError``.
    """

    kind = "seeder"
    name: str = "abstract"
    specs: SeederSpecs = SeederSpecs()

    @property
    def deterministic(self) -> bool:
        return self.specs.deterministic

    @abstractmethod
    def seed(self, problem: Problem, n: int, rng: np.random.Generator) -> SeedResult:
        """Return up to ``n`` distinct safe trajectories from C0 to CK."""

    def __call__(self, problem: Problem, n: int, rng: np.random.Generator) -> SeedResult:
        """``seed`` with timing and the unreachable case handled uniformly."""
        t0 = time.perf_counter()
        if not problem.reachable:
            res = SeedResult([], reason=problem.unreachable_reason(), deterministic=self.deterministic)
        else:
            res = self.seed(problem, n, rng)
        res.seconds = time.perf_counter() - t0
        res.deterministic = res.deterministic and self.deterministic
        return res
