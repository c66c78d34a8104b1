"""The duration under the drive limits: the seeder turn_wavefront and the refiner blend."""

from __future__ import annotations

import heapq
import itertools

import numpy as np
import pytest

from framework.base.errors import TripodError
from framework.base.registry import REFINERS, SEEDERS
from framework.base.status import Status
from framework.motion.dynamics import (
    duration_bound,
    duration_for,
    polyline_duration,
    rest_to_rest_time,
)
from framework.motion.trajectory import Trajectory
from framework.problem import Problem, load_problem
from framework.problem.endpoints import attach_endpoints, exact_path
from framework.problem.evaluate import ends_duration_bound
from framework.space.safety import path_safety
from framework.space.wavefront import neighbour_steps
from optimisers.blend import (
    BlendRefiner,
    blend_points,
    blend_safe,
    choose_deltas,
    corner_floor,
    corner_vertices,
    delta_caps,
)
from seeders.turn_wavefront import TurnWavefrontSeeder, corner_penalty, run_increments
from seeders.wave import descend
from tests.conftest import SCENES, block_problem


def _tripod(L: int, **drives) -> Problem:
    return load_problem(SCENES / "default.yaml", L=L, overrides={f"drives.{k}": v for k, v in drives.items()})


def _wave(problem: Problem, seed: int = 1) -> Trajectory:
    return problem.trajectory(descend(problem, np.random.default_rng(seed)))


def _reference_duration(problem: Problem) -> float:
    """Plain Dijkstra over (cell, direction, exact run length) on the whole grid, charging
    each run its rest-to-rest time: the faithful reference of the turn wavefront."""
    limits, h = problem.limits, problem.grid.h
    ok = {tuple(int(x) for x in c) for c in np.argwhere(problem.free)}
    steps = [tuple(int(x) for x in s) for s in neighbour_steps(problem.m)]
    t = [float(v) for v in rest_to_rest_time(np.arange(problem.grid.L * 4) * h, limits)]
    start, goal = tuple(problem.start), tuple(problem.goal)
    done: set = set()
    heap = [(t[1], tuple(a + b for a, b in zip(start, d, strict=True)), d, 1) for d in steps]
    heap = [e for e in heap if e[1] in ok]
    heapq.heapify(heap)
    while heap:
        g, c, d, k = heapq.heappop(heap)
        if c == goal:
            return g
        if (c, d, k) in done:
            continue
        done.add((c, d, k))
        for d2 in steps:
            c2 = tuple(a + b for a, b in zip(c, d2, strict=True))
            if c2 in ok:
                k2 = k + 1 if d2 == d else 1
                if (c2, d2, k2) not in done:
                    heapq.heappush(heap, (g + (t[k + 1] - t[k] if d2 == d else t[1]), c2, d2, k2))
    return np.inf


# --- turn_wavefront ------------------------------------------------------------------------


def _turn(problem: Problem, seed: int = 0, **params):
    """The seeder's one trajectory and its result."""
    res = TurnWavefrontSeeder(**params)(problem, 1, np.random.default_rng(seed))
    assert len(res.trajectories) == 1, res.reason
    return res.trajectories[0], res


@pytest.mark.parametrize("drives", [{"amax": 0.5}, {"amax": 3.0}, {"amax": 1.0, "jmax": 2.0}])
def test_turn_wavefront_equals_reference(drives):
    p = block_problem(**drives)
    out, res = _turn(p)
    assert res.info["certified"] and res.deterministic
    assert out.on_grid and tuple(out.idx[0]) == p.start and tuple(out.idx[-1]) == p.goal
    ref = _reference_duration(p)
    T = polyline_duration(out.lengths, p.limits)
    assert T == pytest.approx(ref, rel=1e-9)
    assert res.info["duration_search"] == pytest.approx(ref, rel=1e-9)


@pytest.mark.parametrize("amax", [0.1, 0.5])
def test_turn_wavefront_tripod_safe_no_slower_than_wave_reproducible(amax):
    p = _tripod(24, amax=amax)
    out, _ = _turn(p)
    pt, seg = path_safety(p.free, out.idx)
    assert pt.all() and seg.all()
    lim = p.limits
    t_out = polyline_duration(out.lengths, lim)
    assert t_out >= duration_bound(p.lower_bound, lim) - 1e-9
    for seed in range(4):  # every wave path is a grid path of unit steps: never faster
        assert t_out <= polyline_duration(_wave(p, seed).lengths, lim) + 1e-12
    again, _ = _turn(p, seed=5)  # the seed is not used
    assert np.array_equal(again.idx, out.idx)


def test_turn_wavefront_small_budget_still_exact_within_band():
    p = _tripod(24, amax=0.1)
    full, _ = _turn(p)
    nd_k = 26 * (len(run_increments(p.limits, p.grid.h)) - 1)
    small, res = _turn(p, max_states=nd_k * int((p.dist >= 0).sum() // 20))
    lim = p.limits
    t_small = polyline_duration(small.lengths, lim)
    assert t_small >= polyline_duration(full.lengths, lim) - 1e-9
    assert t_small <= polyline_duration(_wave(p).lengths, lim)  # the shortest paths' band holds wave's
    tiny = TurnWavefrontSeeder(max_states=1)(p, 1, np.random.default_rng(0))
    assert tiny.trajectories == [] and "max_states=1" in tiny.reason


def test_turn_wavefront_paper_model_is_chebyshev_optimal():
    p = _tripod(24)  # no amax: corners cost nothing, every shortest grid path is optimal
    out, res = _turn(p)
    assert res.info["duration_search"] == pytest.approx(p.lower_bound / p.vmax)
    assert p.evaluate(out)["gap"] == pytest.approx(0.0, abs=1e-12)


def test_run_increments_and_corner_penalty():
    from framework.model.drives import DriveLimits

    lim = DriveLimits(0.05, 0.1)
    inc = run_increments(lim, 1 / 128)
    t = rest_to_rest_time(np.arange(12) / 128, lim)
    assert len(inc) == 5  # v^2/a = 0.025 = 3.2 steps: runs of 4 steps reach vmax
    assert np.allclose(np.cumsum(inc)[:4], t[1:5]) and inc[-1] == pytest.approx((1 / 128) / 0.05)
    pen = max(t[a] + t[b] - t[a + b] for a, b in itertools.product(range(1, 6), repeat=2))
    assert corner_penalty(inc) == pytest.approx(pen) and pen == pytest.approx(0.05 / 0.1)


def test_turn_wavefront_one_optimum_with_a_reason():
    p = block_problem(amax=0.5)
    res = SEEDERS.make("turn_wavefront")(p, 3, np.random.default_rng(0))
    assert len(res.trajectories) == 1 and "one optimum" in res.reason
    assert SEEDERS.make("turn_wavefront")(p, 0, np.random.default_rng(0)).trajectories == []


# --- blend ---------------------------------------------------------------------------------


def _continuous(p: Problem, traj: Trajectory) -> dict:
    return p.continuous_check(traj, per_cell=4)


@pytest.mark.parametrize("amax", [0.1, 0.5])
def test_blend_safe_and_faster(amax):
    p = _tripod(32, amax=amax)
    src = _turn(p)[0]
    res = BlendRefiner()(p, src)
    out = res.trajectory
    assert res.status == Status.ok and not out.on_grid and res.info["blended"] >= 1
    assert res.info["duration_output"] < duration_for(p, attach_endpoints(p, src))  # the row's input
    src = exact_path(p, src)  # what blend timed: the input on the requested ends
    assert res.info["duration_output"] >= 0.98 * ends_duration_bound(p, out.lengths)
    ev = p.evaluate(out)
    assert ev["segment_safe"] and ev["endpoints_match"]
    # the straight parts are pieces of the input's segments (sampled elsewhere: 1 % slack)
    cin = _continuous(p, src)
    assert ev["min_clearance"] >= 0.99 * min(p.clearance, cin["min_clearance"])
    assert ev["min_jacobian"] >= 0.99 * min(p.mechanism.jmin, cin["min_jacobian"])
    # every blend on its own passes the exact test and keeps R and jmin, or what the two
    # input pieces it replaces keep where that is less (never below the input)
    V = corner_vertices(src.lengths)
    for i, d in enumerate(res.info["deltas"]):
        if d > 0:
            pts = blend_points(V, i + 1, d, p.grid.h, 4.0)
            floor = corner_floor(p, V, i + 1, d, 4.0)
            assert floor[0] >= 0.99 * min(p.clearance, cin["min_clearance"])
            assert blend_safe(p, pts, 4.0, floor)
            assert p.evaluate(Trajectory(pts))["segment_safe"]
    again = BlendRefiner()(p, src)
    assert np.array_equal(again.trajectory.lengths, out.lengths)


def test_blend_shrinks_delta_around_an_obstacle():
    p = block_problem(amax=0.5)
    # around the block's corner (5, 12)-(9, 12): C0 -> (4, 13) -> (10, 13) -> CK
    idx = np.array([p.start, (4, 7), (4, 13), (10, 13), (10, 9), p.goal])
    src = p.trajectory(idx)
    assert path_safety(p.free, idx)[1].all()
    V = corner_vertices(src.lengths)
    caps = delta_caps(V, 10.0)
    deltas, _ = choose_deltas(p, V, caps, 0.01, 0.7, 4.0)
    assert (deltas < caps).any()  # the largest blend would cut into the block
    res = BlendRefiner(delta_max=10.0)(p, src)
    assert p.evaluate(res.trajectory)["segment_safe"]
    assert res.info["duration_output"] < polyline_duration(src.lengths, p.limits)


def test_blend_without_amax_returns_input():
    p = _tripod(24)
    src = _wave(p)
    res = BlendRefiner()(p, src)
    assert res.trajectory is src and res.status == Status.not_improved


def test_blend_unsafe_input_unchanged():
    p = block_problem(amax=0.5)
    bad = p.trajectory(np.array([p.start, p.goal]))
    res = BlendRefiner()(p, bad)
    assert res.status == Status.input_unsafe and res.trajectory is bad


@pytest.mark.parametrize("params", [{"max_states": 0}, {"max_states": "many"}, {"max_states": 2**31},
                                    {"budget": 3}])
def test_turn_wavefront_bad_params(params):
    with pytest.raises(TripodError):
        SEEDERS.make("turn_wavefront", **params)


@pytest.mark.parametrize("name, params", [
    ("blend", {"delta_max": -0.01}),
    ("blend", {"delta_max": float("nan")}),
    ("blend", {"delta_min": 0}),
    ("blend", {"shrink": 1.0}),
    ("blend", {"samples_per_cell": 0.5}),
    ("blend", {"radius": 1}),
    ("blend", {"shape": "spline"}),
])
def test_bad_params(name, params):
    with pytest.raises(TripodError):
        REFINERS.make(name, **params)
