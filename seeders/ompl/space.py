"""The planning space OMPL sees: B's joint-space box in index units (docs/method.md#the-grid-b).

- ``Scene``: what a planning child needs of a Problem (B packed to bits, endpoints, L, h, the
  objective).
- ``make_space_information``: an ``ob.RealVectorStateSpace(m)`` with bounds ``[0, L]`` per
  drive, so a state's coordinates are fractional grid indices and B's voxels are the open unit
  cubes around integer points; a validity checker and the exact motion validator.
- ``make_validity_checker``: a state is valid iff it is point-safe (the cell whose voxel holds
  it is allowed), the semantics of ``framework.space.safety.points_safe`` (docs/method.md#safety).
- ``ExactMotionValidator``: an ``ob.MotionValidator`` subclass that checks a motion exactly
  against B's cells with ``framework.space.safety.segments_safe``. OMPL's discrete checker samples
  at a resolution that is a fraction of the space's extent and, even at h/2, lets a segment
  clip a forbidden cell's corner.
- ``make_objective``: the problem's ``Objective`` (eq. 3 by default) in its units as an
  ``ob.OptimizationObjective``, with the straight-line cost as ``motionCostHeuristic``
  (admissible: the straight segment is the cheapest path between two points for any norm).
- ``set_endpoints``: C0 and CK as the problem definition's start and goal states.

OMPL is imported inside these functions only, so importing this module (in the parent) does
not load OMPL.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from framework.motion.objective import Objective
from framework.space.safety import TOL, points_safe, segments_safe

# --- the payload sent to a child ---------------------------------------------------------


@dataclass
class Scene:
    """What a planning child needs of a Problem (a Problem may not pickle cheaply)."""

    free_bits: np.ndarray
    shape: tuple[int, ...]
    start: tuple[int, ...]
    goal: tuple[int, ...]
    L: int
    h: float
    objective: Objective

    @classmethod
    def of(cls, problem) -> Scene:
        free = np.ascontiguousarray(problem.free, dtype=bool)
        return cls(np.packbits(free.ravel()), free.shape, tuple(map(int, problem.start)),
                   tuple(map(int, problem.goal)), int(problem.grid.L), float(problem.grid.h),
                   problem.objective)

    def free(self) -> np.ndarray:
        n = int(np.prod(self.shape))
        return np.unpackbits(self.free_bits, count=n).astype(bool).reshape(self.shape)

    @property
    def m(self) -> int:
        return len(self.shape)


def objective_np(pts: np.ndarray, h: float, objective: Objective) -> float:
    """The objective of points in index units (``Objective.path_cost`` of their lengths)."""
    return objective.path_cost(np.asarray(pts, dtype=float) * h)


# --- OMPL setup (imported only inside a child) -----------------------------------------------


def make_space_information(scene: Scene, free: np.ndarray, exact: bool = True, resolution: float | None = None):
    """Space (index units, bounds [0, L]), validity checker and exact motion validator.

    ``exact=False`` keeps OMPL's default sampling validator (``DiscreteMotionValidator``, not
    bound in Python) at ``resolution`` (a fraction of the space's maximum extent): for
    diagnostics only."""
    from ompl import base as ob

    m = scene.m
    # load the compiled safety kernels now, not inside the first (timed) check
    points_safe(free, np.zeros((1, m)))
    segments_safe(free, np.zeros((1, m)), np.ones((1, m)))
    space = ob.RealVectorStateSpace(m)
    bounds = ob.RealVectorBounds(m)
    bounds.setLow(0.0)
    bounds.setHigh(float(scene.L))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(make_validity_checker(free))
    mv = None
    if exact:
        mv = ExactMotionValidator.create(si, free)
        si.setMotionValidator(mv)
    elif resolution is not None:
        si.setStateValidityCheckingResolution(float(resolution))
    si.setup()
    return space, si, mv


def state_array(state, m: int) -> np.ndarray:
    return np.array([state[j] for j in range(m)], dtype=float)


def make_validity_checker(free: np.ndarray):
    """A state is valid iff its point is safe (``points_safe`` semantics, exact on faces)."""
    m = free.ndim
    hi = np.array(free.shape) - 1

    def valid(state) -> bool:
        p = [state[j] for j in range(m)]
        r = [math.floor(v + 0.5) for v in p]
        # off a voxel face the nearest cell decides; on a face every touching cell must be allowed
        if all(abs(abs(v - c) - 0.5) > TOL for v, c in zip(p, r, strict=True)):
            if any(c < 0 or c > hi[j] for j, c in enumerate(r)):
                return False
            return bool(free[tuple(r)])
        return bool(points_safe(free, np.array(p)[None])[0])

    return valid


def _exact_motion_validator_class():
    from ompl import base as ob

    class _ExactMotionValidator(ob.MotionValidator):
        """``checkMotion(s1, s2)`` = the segment passes only through allowed cells (exact)."""

        def __init__(self, si, free: np.ndarray) -> None:
            super().__init__(si)
            self.free = np.ascontiguousarray(free, dtype=bool)
            self.m = free.ndim
            self.calls = 0
            self.rejected = 0

        def checkMotion(self, s1, s2) -> bool:  # noqa: N802 (OMPL's name)
            self.calls += 1
            a = np.array([[s1[j] for j in range(self.m)]])
            b = np.array([[s2[j] for j in range(self.m)]])
            ok = bool(segments_safe(self.free, a, b)[0])
            if not ok:
                self.rejected += 1
            return ok

    return _ExactMotionValidator


class ExactMotionValidator:
    """Factory for the Python ``ob.MotionValidator`` subclass (OMPL is imported lazily)."""

    _cls = None

    @classmethod
    def create(cls, si, free: np.ndarray):
        if cls._cls is None:
            cls._cls = _exact_motion_validator_class()
        return cls._cls(si, free)


def make_objective(si, scene: Scene):
    """The paper's objective as a Python ``ob.OptimizationObjective`` (length units)."""
    from ompl import base as ob

    m, h, objective = scene.m, scene.h, scene.objective

    class ChebyshevObjective(ob.OptimizationObjective):
        """Cost of a motion = the objective's cost of the segment ``h d``, d in index units."""

        def __init__(self, si) -> None:
            super().__init__(si)

        def stateCost(self, s):  # noqa: N802
            return ob.Cost(0.0)

        def motionCost(self, s1, s2):  # noqa: N802
            return ob.Cost(objective.segment_cost([h * (s1[j] - s2[j]) for j in range(m)]))

        def motionCostHeuristic(self, s1, s2):  # noqa: N802
            return self.motionCost(s1, s2)

    return ChebyshevObjective(si)


def set_endpoints(space, pdef, scene: Scene) -> None:
    s = space.allocState()
    g = space.allocState()
    for j in range(scene.m):
        s[j] = float(scene.start[j])
        g[j] = float(scene.goal[j])
    pdef.setStartAndGoalStates(s, g)
