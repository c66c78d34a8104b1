"""Evaluating a trajectory into one result row: its metrics, safety, the exact-ends bounds and
gaps, the drive dynamics and the certified verdict (docs/method.md, "What gap measures").

Each group of columns is declared beside the function that computes it; ``METRICS`` is their
union, in row order. The bounds are those of the trajectory's own ends
(``framework.problem.bounds``): the requested lengths when they are attached (as ``tripod plan``
writes), the snapped cells C0 and CK otherwise (as sweep rows are), where they are ``d h``.
"""

from __future__ import annotations

import math

import numpy as np

from framework.motion.dynamics import duration_for
from framework.motion.profiles import duration_bound
from framework.motion.trajectory import METRIC_COLUMNS, metrics
from framework.problem.bounds import end_set_term, exact_ends_length_bound

#: the safety columns (``safety_columns``)
SAFETY_COLUMNS = ("point_safe", "segment_safe", "unsafe_segments", "endpoints_match", "on_grid")
#: the bound and gap columns (``bound_columns``)
BOUND_COLUMNS = ("lower_bound", "objective_bound", "gap", "gap_grid")
#: the drive columns (``dynamics_columns``)
DYNAMICS_COLUMNS = ("duration_dynamic", "duration_bound", "gap_dynamic")
#: the continuous check's and the certified verdict's columns
CONTINUOUS_COLUMNS = ("min_clearance", "min_jacobian", "certified_safe", "certified_min_clearance",
                      "certified_min_jacobian")
#: the executed schedule's largest ratios to the limits (``limit_columns``)
LIMIT_COLUMNS = ("schedule_v_ratio", "schedule_a_ratio", "schedule_j_ratio")
#: every metric column of a row, NaN where there is no trajectory
METRICS = list(METRIC_COLUMNS + SAFETY_COLUMNS + BOUND_COLUMNS + CONTINUOUS_COLUMNS[:2]
               + DYNAMICS_COLUMNS + CONTINUOUS_COLUMNS[2:] + LIMIT_COLUMNS)


def evaluate(problem, traj, continuous: bool = True) -> dict:
    """Metrics, safety, bounds and gaps of a trajectory (one result row's numbers); with
    ``continuous``, the dense FK check and the certified verdict too."""
    out = metrics(traj.lengths, problem.objective, problem.vmax, traj.idx, problem.grid.h)
    out.update(safety_columns(problem, traj))
    out.update(bound_columns(problem, traj, out["chebyshev_length"]))
    out.update(dynamics_columns(problem, traj, out["lower_bound"]))
    if problem.objective.units == "s":  # the drives' objective is the duration rows report
        out["objective"] = out["duration_dynamic"]
    if continuous:
        from framework.space.certified.verdict import certified_path_verdict

        out.update(problem.continuous_check(traj))
        out.update(certified_path_verdict(problem, traj.lengths))
        out.update(limit_columns(problem, traj))
    return out


def limit_columns(problem, traj, rate: float = 1000.0) -> dict:
    """The largest ``|v| / vmax``, ``|a| / amax`` and ``|j| / jmax`` over every drive of the
    executed schedule at ``rate`` Hz (``framework.motion.dynamics.schedule_arrays``, what
    ``tripod plan`` writes): at most 1 + 1e-9 for every motion (docs/dynamics.md, section 6).
    NaN without an acceleration limit (no schedule is executed), ``j`` NaN without ``jmax``."""
    lim = problem.limits
    out = dict.fromkeys(LIMIT_COLUMNS, math.nan)
    if lim.amax is None or len(traj.lengths) < 2:
        return out
    from framework.motion.dynamics import schedule_arrays

    _, _, vel, acc, jrk = schedule_arrays(problem, traj, rate)
    out["schedule_v_ratio"] = float(np.abs(vel).max() / lim.vmax)
    out["schedule_a_ratio"] = float(np.abs(acc).max() / lim.amax)
    if lim.jmax is not None and jrk is not None:
        out["schedule_j_ratio"] = float(np.abs(jrk).max() / lim.jmax)
    return out


def safety_columns(problem, traj) -> dict:
    """Point and segment safety against B (exact traversal), and whether the ends are C0/CK."""
    idx = traj.index_coords(problem.grid)
    pt_ok, seg_ok = problem.space.path_safety(idx)
    return {"point_safe": bool(pt_ok.all()), "segment_safe": bool(seg_ok.all() and pt_ok.all()),
            "unsafe_segments": int((~seg_ok).sum()), "endpoints_match": bool(problem.joins_endpoints(idx)),
            "on_grid": traj.on_grid}


def ends_bounds(problem, lengths: np.ndarray) -> tuple[float, float]:
    """``(bound, grid)`` for a path between the first and last of ``lengths``: the exact-ends
    bound on its Chebyshev length (``exact_ends_length_bound`` with the end-set term of
    docs/dynamics.md, Theorem 3) and the Chebyshev length of the
    best grid path between the same ends, ``|r_s - C0|_inf + d h + |CK - r_g|_inf``."""
    lengths = np.asarray(lengths, dtype=float)
    r_s, r_g = lengths[0], lengths[-1]
    c0, ck = problem.grid.lengths(np.array(problem.start)), problem.grid.lengths(np.array(problem.goal))
    d = problem.bound_steps
    steps = math.nan if d is None else float(d)
    sets = -math.inf
    x_s, x_g = problem.grid.index(r_s), problem.grid.index(r_g)
    if d is not None and not (np.array_equal(x_s, problem.start) and np.array_equal(x_g, problem.goal)):
        sets = end_set_term(problem.free, problem.grid.h, x_s, problem.start, problem.start_dist,
                               x_g, problem.goal, problem.dist)
    bound = exact_ends_length_bound(steps, problem.grid.h, r_s, c0, r_g, ck, sets)
    grid = float(np.abs(r_s - c0).max() + steps * problem.grid.h + np.abs(ck - r_g).max())
    return float(bound), grid


def ends_duration_bound(problem, lengths: np.ndarray) -> float:
    """The certified duration bound of every safe rest-to-rest motion between the first and
    last of ``lengths``: Theorems 1-2 (docs/dynamics.md) of the exact-ends length bound."""
    return duration_bound(ends_bounds(problem, lengths)[0], problem.limits)


def _gap(value: float, bound: float) -> float:
    if math.isnan(bound) or math.isnan(value):
        return math.nan
    return value / bound - 1.0 if bound > 0 else (0.0 if value == 0 else math.inf)


def bound_columns(problem, traj, chebyshev: float) -> dict:
    """``lower_bound`` (the exact-ends bound), ``objective_bound`` (``Objective.bound`` of it),
    ``gap`` against it and ``gap_grid`` against the best grid path between the same ends."""
    bound, grid = ends_bounds(problem, traj.lengths)
    chord = float(np.linalg.norm(traj.lengths[-1] - traj.lengths[0]))
    return {"lower_bound": bound, "objective_bound": problem.objective.bound(bound, chord),
            "gap": _gap(chebyshev, bound), "gap_grid": _gap(chebyshev, grid)}


def dynamics_columns(problem, traj, bound: float) -> dict:
    """``duration_dynamic`` (``duration_for``), ``duration_bound`` (Theorems 1-2 of the
    exact-ends bound) and ``gap_dynamic`` between them."""
    T = duration_for(problem, traj)
    B = duration_bound(bound, problem.limits)
    return {"duration_dynamic": T, "duration_bound": B, "gap_dynamic": _gap(T, B)}


__all__ = ["METRICS", "bound_columns", "dynamics_columns", "ends_bounds", "ends_duration_bound", "evaluate", "limit_columns", "safety_columns"]
