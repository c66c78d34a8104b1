"""What the duration refiners share: the duration they compare (the input checks are the
``Refiner`` base's ``precheck``, framework/planning/refiner.py)."""

from __future__ import annotations

from framework.motion.dynamics import duration_for
from framework.motion.trajectory import Trajectory
from framework.planning.refiner import input_problem
from framework.problem import Problem


def duration(problem: Problem, trajectory: Trajectory) -> float:
    """The duration a result row reports (``duration_dynamic``): rest at sharp corners,
    TOPP-RA along blended curves (``framework.motion.dynamics.duration_for``)."""
    return duration_for(problem, trajectory)


__all__ = ["duration", "input_problem"]
