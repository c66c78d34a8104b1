"""The refiner interface and pipelines of refiners."""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from framework.base.params import Plugin
from framework.base.status import Status
from framework.motion.dynamics import duration_for
from framework.motion.trajectory import Trajectory
from framework.problem import Problem
from framework.problem.endpoints import attach_endpoints, exact_path
from framework.space.safety import path_safety


@dataclass
class RefineResult:
    """Like scipy's ``OptimizeResult``: the new trajectory and how it was obtained.

    ``status`` is a ``Status`` code and ``message`` says what happened in words. Unless the
    status is ``ok``, ``trajectory`` is the input unchanged, or for a refiner with
    ``exact_ends`` the input brought onto the requested ends (``exact_path``, never slower than
    the input with rest-to-rest connectors); a refiner never returns an unsafe trajectory, nor
    one worse than its input, as a success.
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


def input_problem(problem: Problem, trajectory: Trajectory) -> str:
    """Why a trajectory cannot be refined ('' when it can): its lengths must be finite, it must
    join C0 to CK (its ends round to the cells C0 and CK) and be segment-safe (the exact test
    of ``framework.space.safety``)."""
    L = np.asarray(trajectory.lengths, dtype=float)
    if L.ndim != 2 or L.shape[1] != problem.m:
        return f"input has {L.shape[-1]} lengths per point, not {problem.m}"
    bad = int((~np.isfinite(L)).any(axis=1).sum())
    if bad:
        return f"input has {bad} point(s) with non-finite lengths"
    fidx = problem.grid.index(L)
    ends = np.rint(fidx[[0, -1]]).astype(np.int64)
    rounds = tuple(ends[0]) == tuple(problem.start) and tuple(ends[1]) == tuple(problem.goal)
    if len(L) < 2 or not (rounds or problem.joins_endpoints(fidx)):
        return "input does not start at C0 and end at CK"
    pt_ok, seg_ok = path_safety(problem.free, fidx)
    if not (pt_ok.all() and seg_ok.all()):
        return (f"input is not segment-safe ({int((~pt_ok).sum())} unsafe points, "
                f"{int((~seg_ok).sum())} unsafe segments)")
    return ""


class Refiner(Plugin, ABC):
    """One documented method, ``refine``; parameters are declared once in the ``Params`` model
    (the constructor follows from it). A bad parameter is a ``framework.base.errors.TripodError``.

    ``refine`` runs ``precheck`` (the input checks every refiner shares) and then the plug-in's
    ``improve``, which may assume a finite, segment-safe input from C0 to CK. A plug-in
    declares what else it needs: ``needs_amax = True`` (a refiner of durations: without an
    acceleration limit corners cost nothing, so the input comes back ``not_improved``);
    ``exact_ends = True`` (a refiner that times a path: ``improve`` gets the input with the
    requested start and goal lengths as its first and last points (``exact_path``), so the
    motion it builds runs through them with no rest near the ends; docs/dynamics.md,
    "Exact endpoints"). A
    subclass that overrides ``refine`` itself (an older plug-in) has it run as its ``improve``.
    """

    kind = "refiner"
    name: str = "abstract"
    #: without an acceleration limit the input is returned ``not_improved`` before ``improve``
    needs_amax: ClassVar[bool] = False
    #: ``improve`` gets the input brought to the requested lengths (``exact_path``)
    exact_ends: ClassVar[bool] = False

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        abstract = getattr(cls.improve, "__isabstractmethod__", False)
        if abstract and "refine" in cls.__dict__ and "improve" not in cls.__dict__:
            cls.improve = cls.__dict__["refine"]
            cls.refine = Refiner.refine

    def refine(self, problem: Problem, trajectory: Trajectory) -> RefineResult:
        """Improve ``trajectory`` (never worse in the objective, never unsafe): ``precheck``,
        then ``improve``."""
        early = self.precheck(problem, trajectory)
        if early is not None:
            return early
        if not self.times_exact_ends(problem):
            return self._no_worse_at_the_ends(problem, trajectory, self.improve(problem, trajectory))
        return self.improve(problem, exact_path(problem, trajectory))

    @staticmethod
    def _no_worse_at_the_ends(problem: Problem, trajectory: Trajectory, res: RefineResult) -> RefineResult:
        """A grid refiner's result given an input that already runs from the requested start to
        goal: the result with the requested ends attached, unless that is worse in the objective
        than the input (then the input, ``not_improved``): never worse than its input as a row
        measures it."""
        att = attach_endpoints(problem, trajectory)
        if res.status != Status.ok or att is not trajectory or len(trajectory.lengths) < 2:
            return res
        if problem.joins_endpoints(problem.grid.index(trajectory.lengths)) and trajectory.on_grid:
            return res  # the requested ends are the cells C0 and CK
        out = attach_endpoints(problem, res.trajectory)
        a = problem.evaluate(out, continuous=False)["objective"]
        b = problem.evaluate(trajectory, continuous=False)["objective"]
        if a > b:
            return RefineResult(trajectory, Status.not_improved, f"{res.message}; with the requested ends "
                                f"attached its objective {a:.6g} exceeds the input's {b:.6g}: input returned "
                                "unchanged", info=res.info, iterations=res.iterations)
        res.trajectory = out
        return res

    def times_exact_ends(self, problem: Problem) -> bool:
        """Whether ``improve`` gets the input brought onto the requested lengths
        (``exact_ends``; a plug-in whose measure depends on its parameters overrides this)."""
        return self.exact_ends

    def precheck(self, problem: Problem, trajectory: Trajectory) -> RefineResult | None:
        """The result that returns the input before any work (None: go on): ``input_unsafe``
        when ``input_problem`` names a reason; ``not_improved`` without an acceleration limit
        when the plug-in ``needs_amax``."""
        why = input_problem(problem, trajectory)
        if why:
            return RefineResult(trajectory, Status.input_unsafe, f"input returned unchanged: {why}")
        if self.needs_amax and problem.limits.amax is None:
            return RefineResult(trajectory, Status.not_improved, "without an acceleration limit corners "
                                "cost nothing; input returned unchanged",
                                info={"duration_input": duration_for(problem, trajectory)})
        return None

    @abstractmethod
    def improve(self, problem: Problem, trajectory: Trajectory) -> RefineResult:
        """The plug-in's work on a checked input (see ``precheck``)."""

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
