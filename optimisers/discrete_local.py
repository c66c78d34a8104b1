"""The paper's discrete local optimiser (Fig. 8, eqs. 12-16), vectorised over candidate boxes.

The algorithm, its modes and why the vectorised scan equals the published loop:
docs/method.md#the-discrete-local-optimiser.

At step ``n`` of a pass, the inner point ``C_{n+1}`` of the section ``C_n -> C_{n+1} ->
C_{n+2}`` may move to any allowed grid point ``C1`` of the index box
``[min(C_n, C_{n+1}, C_{n+2}), max(...)]`` (eq. 14, fixed at the start of the step). With the
local objective (eq. 12)

    M = max_j|L_n - L_{n+1}| + max_j|L_{n+2} - L_{n+1}|
        + alpha (||L_n - L_{n+1}|| + ||L_{n+2} - L_{n+1}||),

every candidate is tried in turn; if its ``M1 < M``, ``C_{n+1}`` moves to it and ``M = M1``
(ties keep the current point). A pass that changes nothing ends the algorithm (eq. 16);
repeated consecutive points are dropped at the end.

Why the vectorised scan equals the published loop: ``M1`` depends only on ``C_n``, ``C_{n+2}``
and ``C1`` (not on where ``C_{n+1}`` currently is), and the loop moves whenever ``M1 < M`` and
then lowers ``M`` to ``M1``. So once the box has been scanned, ``C_{n+1}`` sits on the first
candidate (in the loop's scan order, C order over the box) of smallest ``M1`` among the
acceptable ones if that ``M1`` is below the starting ``M``, and stays put otherwise. The
vectorised scan computes exactly that with one stable sort; ``refine_reference`` keeps the
plain loop as the reference of the tests.

``M`` is the problem's objective of the two segments (``Objective.local_costs``; for eq. 3
``M / h``: integer Chebyshev steps plus ``alpha`` times the square roots of integer sums of
squares), computed per candidate, so both versions compare bit-identical numbers.
Each accepted move lowers ``M`` and ``M`` is exactly the part of the objective (eq. 3) that
depends on ``C_{n+1}``, so the objective never increases.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Callable
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from framework.base.params import Params
from framework.base.status import Status
from framework.motion.objective import Objective
from framework.motion.trajectory import Trajectory
from framework.planning.refiner import Refiner, RefineResult
from framework.planning.snap import snap_to_grid
from framework.problem import Problem
from framework.space.safety import segments_safe

Mode = Literal["safe", "faithful"]
MODES = ("safe", "faithful")
NO_SNAP = "input off the grid and no segment-safe grid path follows it"
#: the local objective of one step, ``cost(a, c, b)`` for candidates ``c``
Cost = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def local_objective(objective: Objective, h: float, a: np.ndarray, c: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Eq. 12 for candidates ``c (..., m)`` between ``a`` and ``b``: the cost of the two
    segments ``a -> c -> b`` (``Objective.local_costs``, computed per candidate, so the value
    of one candidate does not depend on how many others are computed with it).
    """
    c = np.asarray(c, dtype=np.int64)
    return objective.local_costs(c - np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64) - c, h)


def _box(a: np.ndarray, c: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 14: the per-coordinate index box of the three points, ``(lo, hi)`` inclusive."""
    pts = np.stack([a, c, b])
    return pts.min(axis=0), pts.max(axis=0)


def _box_points(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """All grid points of the box in C order (the last coordinate varies fastest), ``(P, m)``."""
    axes = [np.arange(int(lo_j), int(hi_j) + 1) for lo_j, hi_j in zip(lo, hi, strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(lo))


def grid_indices(problem: Problem, trajectory: Trajectory) -> tuple[np.ndarray | None, str]:
    """Grid indices of a trajectory: its own, or (off the grid, e.g. another planner's path)
    a segment-safe grid path through the cells it passes (``framework.planning.paths.snap_to_grid``).

    Returns ``(idx, note)``; ``idx`` is None (with the reason) when no snap is found. The
    input is one the ``Refiner`` base's ``precheck`` passed (joins C0 to CK, segment-safe):
    the optimiser starts from a safe path and never passes off an unsafe input's repair as
    its result.
    """
    if trajectory.idx is not None:
        return trajectory.idx.astype(np.int64), ""
    fidx = problem.grid.index(trajectory.lengths)
    idx, counts = snap_to_grid(problem, fidx)
    if idx is None:
        return None, NO_SNAP
    return idx, (f"input off the grid: snapped to a segment-safe grid path ({counts['kept']} of "
                 f"{counts['segments']} segments kept, {counts['repaired']} repaired)")


class DiscreteLocalRefiner(Refiner):
    """Discrete local optimisation of a grid trajectory (paper Fig. 8, eqs. 12-16).

    Parameters
    ----------
    mode: ``"safe"`` (default) also requires both new segments ``C_n -> C1 -> C_{n+2}`` to be
        segment-safe (docs/method.md#safety); ``"faithful"`` is the published algorithm, which checks
        only the point ``C1`` against B (eq. 15). Faithful results are labelled
        (``info["mode"]``, status ``"faithful (point check only)"``) and their safety is
        measured and reported, never assumed.
    repeat: dropping repeated points at the end can open new moves (a point that sat on its
        neighbour's cell had a degenerate box), so by default the algorithm is run again on
        its own output until a run changes nothing: a true fixed point, a second call changes
        nothing. ``False`` runs the published algorithm once.
    max_passes: a guard; the algorithm ends by itself (each pass that changes something lowers
        the objective, which takes finitely many values on the grid).
    """

    name = "discrete_local"

    class Params(Params):
        mode: Mode = "safe"
        repeat: bool = True
        max_passes: Annotated[int, Field(ge=1)] = 10_000


    # --- one step, two ways ---------------------------------------------------------------

    def _step_vectorised(self, free: np.ndarray, a: np.ndarray, c: np.ndarray, b: np.ndarray, cost: Cost) -> np.ndarray | None:
        """The new ``C_{n+1}`` of one step (eqs. 12-15) or None; all candidates at once."""
        lo, hi = _box(a, c, b)
        cand = _box_points(lo, hi)
        cand = cand[free[tuple(cand.T)]]  # eq. 15
        if len(cand) == 0:
            return None
        m1 = cost(a, cand, b)
        better = m1 < cost(a, c, b)
        if not better.any():
            return None
        cand, m1 = cand[better], m1[better]
        order = np.argsort(m1, kind="stable")  # ties: the loop's scan order
        cand = cand[order]
        if self.mode == "safe":
            n = len(cand)
            ok = segments_safe(free, np.concatenate([np.broadcast_to(a, cand.shape), cand]),
                               np.concatenate([cand, np.broadcast_to(b, cand.shape)]))
            ok = ok[:n] & ok[n:]
            if not ok.any():
                return None
            return cand[int(np.argmax(ok))]
        return cand[0]

    def _step_loop(self, free: np.ndarray, a: np.ndarray, c: np.ndarray, b: np.ndarray, cost: Cost) -> np.ndarray | None:
        """The published loop, one candidate at a time (the tests' reference)."""
        lo, hi = _box(a, c, b)
        M = float(cost(a, c, b))
        best = None
        for p in itertools.product(*(range(int(lo_j), int(hi_j) + 1) for lo_j, hi_j in zip(lo, hi, strict=True))):
            c1 = np.array(p, dtype=np.int64)
            if not free[p]:  # eq. 15
                continue
            m1 = float(cost(a, c1, b))
            if not m1 < M:
                continue
            if self.mode == "safe":
                if not (segments_safe(free, a, c1)[0] and segments_safe(free, c1, b)[0]):
                    continue
            M, best = m1, c1
        return best

    # --- the algorithm --------------------------------------------------------------------

    def _run(self, problem: Problem, trajectory: Trajectory, vectorised: bool) -> RefineResult:
        idx, note = grid_indices(problem, trajectory)
        if idx is None:
            return RefineResult(trajectory, Status.gave_up, f"input returned unchanged: {note}",
                                info={"mode": self.mode})
        C, counts = self._passes(problem, idx, vectorised)
        out = problem.trajectory(C)
        before, after = problem.evaluate(problem.trajectory(idx), continuous=False), problem.evaluate(out, continuous=False)
        info = {
            "mode": self.mode, **counts,
            "objective_before": before["objective"],
            "objective_after": after["objective"],
            "point_safe": after["point_safe"],
            "segment_safe": after["segment_safe"],
            "unsafe_segments": after["unsafe_segments"],
        }
        parts = [] if not note else [note]
        status = Status.ok
        if self.mode == "faithful":
            parts.insert(0, "faithful (point check only)")
            if not after["segment_safe"]:
                parts.append(f"{after['unsafe_segments']} segment(s) cross forbidden cells")
        elif not after["segment_safe"]:  # cannot happen from a safe input; never pass it on as a success
            status = Status.gave_up
            parts.append("result not segment-safe; input returned unchanged")
            out = trajectory
        elif trajectory.idx is None:
            # an off-grid input can be better than any grid path (its snap costs a little):
            # a refiner never returns something worse than what it was given
            given = problem.evaluate(trajectory, continuous=False)["objective"]
            info["objective_input"] = given
            if after["objective"] > given:
                status = Status.not_improved
                parts.append(f"the grid result's objective {after['objective']:.6g} exceeds the off-grid "
                             f"input's {given:.6g}; input returned unchanged")
                out = trajectory
        if not counts["converged"]:
            parts.append(f"stopped at max_passes={self.max_passes} before a pass without changes")
        return RefineResult(out, status, "; ".join(parts), info=info, iterations=counts["passes"])

    def _passes(self, problem: Problem, idx: np.ndarray, vectorised: bool) -> tuple[np.ndarray, dict]:
        """Passes until one changes nothing (eq. 16), then drop repeated points; again while
        that removal lets the points move (``repeat``)."""
        step = self._step_vectorised if vectorised else self._step_loop
        free = problem.free
        cost = functools.partial(local_objective, problem.objective, problem.grid.h)
        C = idx.copy()
        passes = moves = runs = 0
        while True:
            runs += 1
            changed, run_moves = True, 0
            while changed and passes < self.max_passes:  # eq. 16: stop after a pass without changes
                changed = False
                passes += 1
                for n in range(len(C) - 2):
                    new = step(free, C[n], C[n + 1], C[n + 2], cost)
                    if new is not None:
                        C[n + 1] = new
                        run_moves += 1
                        changed = True
            moves += run_moves
            keep = np.ones(len(C), dtype=bool)
            keep[1:] = np.any(np.diff(C, axis=0) != 0, axis=1)  # equal consecutive points go
            C = C[keep]
            if not self.repeat or changed or run_moves == 0 or keep.all():
                break
        return C, {"passes": passes, "runs": runs, "moves": moves, "converged": not changed}

    def improve(self, problem: Problem, trajectory: Trajectory) -> RefineResult:
        """Run passes of the vectorised scan until one changes nothing (Fig. 8)."""
        return self._run(problem, trajectory, vectorised=True)

    def refine_reference(self, problem: Problem, trajectory: Trajectory) -> RefineResult:
        """The same algorithm as the published plain loop over candidates (slow; tests only),
        after the same ``precheck``."""
        early = self.precheck(problem, trajectory)
        return early if early is not None else self._run(problem, trajectory, vectorised=False)


__all__ = ["DiscreteLocalRefiner", "grid_indices", "local_objective"]
