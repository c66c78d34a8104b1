"""The ``Problem``: a space, the endpoints C0 and CK and the objective, built once, frozen.

Plug-ins read ``problem.mechanism, .grid, .free, .start, .goal, .dist, .lower_bound,
.workpiece, .clearance, .objective, .m`` and call ``problem.evaluate(traj)`` and
``problem.trajectory(idx)``. The lower bound is derived in docs/method.md#the-lower-bound.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from framework.base.errors import TripodError
from framework.model.drives import DriveLimits
from framework.model.mechanisms import Mechanism
from framework.model.workpiece import Workpiece
from framework.motion.objective import Objective, PaperObjective
from framework.motion.trajectory import Trajectory
from framework.problem.scene import SceneSpec
from framework.space.config_space import Space
from framework.space.grid import GridResult, JointGrid
from framework.space.wavefront import distance_field


@dataclass(frozen=True, eq=False)
class Problem:
    """One planning problem: a ``Space``, the endpoint cells C0 and CK, the objective.

    ``start`` and ``goal`` are grid indices of allowed cells; ``start_request`` and
    ``goal_request`` are the joint lengths the scene asked for (from a pose through IK, or
    given as lengths; None for an index endpoint) before snapping to the grid. ``dist`` (the
    wavefront from the goal) is computed on first use.
    """

    name: str
    space: Space
    start: tuple[int, ...]
    goal: tuple[int, ...]
    objective: Objective = field(default_factory=PaperObjective)
    vmax: float = 0.05
    start_request: np.ndarray | None = None
    goal_request: np.ndarray | None = None
    endpoints: dict = field(default_factory=dict)
    spec: SceneSpec | None = None
    #: the drive limits every drive shares (docs/dynamics.md); by default the objective's, else
    #: the scene's, else ``vmax`` alone
    limits: DriveLimits | None = None

    def __post_init__(self) -> None:
        for end in ("start", "goal"):
            cell = tuple(int(v) for v in getattr(self, end))
            if len(cell) != self.space.m or not self.space.free[cell]:
                raise TripodError(f"{end} {list(cell)} is not an allowed cell of the grid")
            object.__setattr__(self, end, cell)
        if self.limits is None:
            own = getattr(self.objective, "limits", None)
            limits = own if isinstance(own, DriveLimits) else (
                self.spec.drive_limits() if self.spec is not None else DriveLimits(self.vmax))
            object.__setattr__(self, "limits", limits)

    # --- read access of the space ------------------------------------------------------------

    @property
    def mechanism(self) -> Mechanism:
        return self.space.mechanism

    @property
    def grid(self) -> JointGrid:
        return self.space.grid

    @property
    def free(self) -> np.ndarray:
        return self.space.free

    @property
    def workpiece(self) -> Workpiece | None:
        return self.space.workpiece

    @property
    def clearance(self) -> float:
        return self.space.clearance

    @property
    def grid_result(self) -> GridResult | None:
        return self.space.grid_result

    @property
    def m(self) -> int:
        return self.grid.m

    @property
    def alpha(self) -> float:
        """The paper objective's alpha (the scene's, for another objective)."""
        a = getattr(self.objective, "alpha", None)
        return float(a) if a is not None else (self.spec.alpha if self.spec is not None else math.nan)

    @property
    def start_lengths(self) -> np.ndarray:
        return self.grid.lengths(np.array(self.start))

    @property
    def goal_lengths(self) -> np.ndarray:
        return self.grid.lengths(np.array(self.goal))

    def with_free(self, free: np.ndarray) -> Problem:
        """The same problem on other allowed cells (its own wavefront)."""
        return dataclasses.replace(self, space=self.space.with_free(free))

    # --- the wavefront and the bound ----------------------------------------------------------

    @cached_property
    def _wavefront(self) -> tuple[np.ndarray, float]:
        warm_wavefront()
        t0 = time.perf_counter()
        d = distance_field(self.free, self.goal)
        return d, time.perf_counter() - t0

    @property
    def dist(self) -> np.ndarray:
        """Wavefront distance (steps) from the goal over allowed cells; -1 = unreachable."""
        return self._wavefront[0]

    @cached_property
    def start_dist(self) -> np.ndarray:
        """Wavefront distance (steps) from the start over allowed cells (the exact-ends bound's
        end-set term, docs/dynamics.md Theorem 3); computed on first use."""
        return distance_field(self.free, self.start)

    @property
    def dist_seconds(self) -> float:
        """Seconds the wavefront took (NaN until it is computed; compilation excluded)."""
        return self._wavefront[1] if "_wavefront" in self.__dict__ else math.nan

    @cached_property
    def reach(self) -> np.ndarray:
        """Allowed cells connected to the goal (``dist >= 0``)."""
        return self.dist >= 0

    @property
    def reachable(self) -> bool:
        return bool(self.dist[self.start] >= 0)

    @property
    def bound_steps(self) -> int | None:
        d = int(self.dist[self.start])
        return d if d >= 0 else None

    @property
    def lower_bound(self) -> float:
        """Certified bound on the Chebyshev length of any segment-safe grid trajectory (NaN if unreachable)."""
        d = self.bound_steps
        return d * self.grid.h if d is not None else math.nan

    @property
    def objective_bound(self) -> float:
        """The objective's certified bound (``Objective.bound``)."""
        chord = float(np.linalg.norm(self.goal_lengths - self.start_lengths))
        return self.objective.bound(self.lower_bound, chord)

    def unreachable_reason(self) -> str:
        comp = int((self.dist >= 0).sum())
        msg = (
            f"the goal {list(self.goal)} cannot be reached from the start {list(self.start)}: they lie in "
            f"different components of the allowed grid (the goal's component has {comp} of "
            f"{int(self.free.sum())} allowed cells)"
        )
        gr = self.grid_result
        if gr is not None and gr.safety == "certified":
            from framework.space.certified.build import unreachable_cause

            msg += unreachable_cause(self)
        return msg

    def require_reachable(self) -> None:
        if not self.reachable:
            raise TripodError(self.unreachable_reason())

    def trajectory(self, idx: np.ndarray) -> Trajectory:
        return Trajectory.from_indices(idx, self.grid)

    # --- evaluation ----------------------------------------------------------------------------

    def poses_along(self, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.space.poses_along(lengths)

    def path_poses(self, lengths: np.ndarray) -> np.ndarray | None:
        return self.space.path_poses(lengths)

    def continuous_check(self, traj: Trajectory, per_cell: int = 4) -> dict:
        return self.space.continuous_check(traj.lengths, per_cell)

    def evaluate(self, traj: Trajectory, continuous: bool = True) -> dict:
        """One result row's numbers (``framework.problem.evaluate``)."""
        from framework.problem.evaluate import evaluate  # a module of its own, above this one

        return evaluate(self, traj, continuous)

    def joins_endpoints(self, idx: np.ndarray) -> bool:
        """Whether a path (index units) starts at C0 and ends at CK: at the snapped cells or
        at the requested lengths (docs/dynamics.md, exact endpoints)."""
        def at(p: np.ndarray, cell: tuple[int, ...], request: np.ndarray | None) -> bool:
            if np.allclose(p, cell, atol=1e-6):
                return True
            return request is not None and np.allclose(p, self.grid.index(request), atol=1e-6)

        return at(idx[0], self.start, self.start_request) and at(idx[-1], self.goal, self.goal_request)


def write_trajectory(problem: Problem, traj: Trajectory, path: str | Path) -> None:
    """The trajectory CSV: ``l1..lm``, ``i1..im`` on the grid, and the poses where FK exists;
    beside it the sidecar ``TRAJ.meta.json`` (``framework.problem.sidecar``: L, scene, safety)."""
    from framework.motion.trajectory import write_csv
    from framework.problem.sidecar import scene_meta, write_meta

    meta = scene_meta(problem.spec, problem.grid.L) if problem.spec is not None else None
    write_csv(traj, path, problem.path_poses(traj.lengths), problem.mechanism.pose_names)
    if meta is not None:
        write_meta(path, meta)


_WAVEFRONT_WARM: list[bool] = []


def warm_wavefront() -> None:
    """Load the kernels' library once per process before ``dist`` is timed (``dist_seconds``
    is the wavefront alone)."""
    if not _WAVEFRONT_WARM:
        distance_field(np.ones((2, 2, 2), dtype=bool), (0, 0, 0))
        _WAVEFRONT_WARM.append(True)
