"""The OMPL seeders: prm and the ompl_* peers (each planning job runs in its own process)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from framework.base.registry import SEEDERS
from framework.motion.objective import PaperObjective
from framework.planning.snap import segment_cells, snap_to_grid
from framework.problem import load_problem
from framework.space.grid import JointGrid
from framework.space.safety import segments_safe
from seeders.ompl.jobs import run_jobs
from seeders.ompl.space import Scene

PEERS = ["ompl_rrtstar", "ompl_bitstar", "ompl_aorrtc", "ompl_prmstar"]


@pytest.fixture(scope="module")
def default32():
    return load_problem("experiments/scenes/default.yaml", L=32)


@pytest.fixture(scope="module")
def two_link():
    return load_problem("experiments/scenes/two_link.yaml")


def _check_family(problem, res, n):
    assert len(res.trajectories) == n, res.reason
    keys = set()
    for tr in res.trajectories:
        ev = problem.evaluate(tr, continuous=False)
        assert ev["endpoints_match"] and ev["point_safe"] and ev["segment_safe"], ev
        assert tr.on_grid
        assert ev["chebyshev_length"] >= problem.lower_bound - 1e-9
        keys.add(tr.idx.tobytes())
    assert len(keys) == n  # distinct


def _same(a, b):
    return len(a.trajectories) == len(b.trajectories) and all(
        np.array_equal(x.idx, y.idx) for x, y in zip(a.trajectories, b.trajectories, strict=True))


@pytest.mark.parametrize("scene", ["default32", "two_link"])
def test_prm_family_safe_and_reproducible(scene, request):
    problem = request.getfixturevalue(scene)
    seeder = SEEDERS.make("prm", milestones=200)
    assert seeder.deterministic
    res = seeder(problem, 4, np.random.default_rng(3))
    _check_family(problem, res, 4)
    assert res.deterministic and res.info["runs"][0]["connected"]
    again = seeder(problem, 4, np.random.default_rng(3))
    assert _same(res, again)
    other = seeder(problem, 4, np.random.default_rng(4))
    assert not _same(res, other)


def test_prm_independent_roadmaps(two_link):
    res = SEEDERS.make("prm", mode="independent", milestones=150)(two_link, 2, np.random.default_rng(0))
    _check_family(two_link, res, 2)
    assert len(res.info["runs"]) == 2 and len(set(res.info["ompl_seeds"])) == 2


def test_prm_time_limit_is_flagged_nondeterministic(two_link):
    s = SEEDERS.make("prm", time_limit=30.0)
    assert not s.deterministic


def test_prm_budget_too_small_gives_reason(default32):
    # start and goal only: their straight segment is blocked, so nothing connects
    res = SEEDERS.make("prm", milestones=2, max_milestones=2)(default32, 3, np.random.default_rng(0))
    assert res.trajectories == []
    assert "did not connect" in res.reason


def test_unreachable_goal_gives_empty_result(two_link):
    free = two_link.free.copy()
    g = np.array(two_link.goal)
    lo, hi = np.maximum(g - 1, 0), g + 2
    free[lo[0]:hi[0], lo[1]:hi[1]] = False
    free[tuple(g)] = True  # the goal itself stays allowed but walled in
    walled = two_link.with_free(free)
    assert not walled.reachable
    for name in ["prm", "ompl_rrtstar"]:
        res = SEEDERS.make(name)(walled, 3, np.random.default_rng(0))
        assert res.trajectories == [] and "cannot be reached" in res.reason


@pytest.mark.parametrize("name", PEERS)
def test_peer_solves_two_link(name, two_link):
    # a budget, not a time assertion: generous so that a loaded machine still finds a path
    res = SEEDERS.make(name, time_limit=1.5)(two_link, 1, np.random.default_rng(1))
    assert not res.deterministic
    assert len(res.trajectories) == 1, res.reason
    tr = res.trajectories[0]
    assert not tr.on_grid  # raw planner path, not snapped
    ev = two_link.evaluate(tr, continuous=False)
    assert ev["endpoints_match"]
    # safety is reported, not filtered: info["unsafe"] agrees with the core's check
    assert res.info["unsafe"] == (0 if ev["segment_safe"] else 1)
    prog = res.info["cost_progress"][0]
    assert prog and all(b[1] <= a[1] for a, b in zip(prog[:-1], prog[1:], strict=True))
    assert all(t >= 0 for t, _ in prog)
    assert math.isclose(prog[-1][1], ev["objective"], rel_tol=1e-6)
    assert ev["objective"] >= two_link.objective_bound * (1 - 0.02)  # off-grid can dip a little


def test_peer_snap_gives_safe_grid_path(two_link):
    res = SEEDERS.make("ompl_rrtstar", time_limit=0.3, snap=True)(two_link, 1, np.random.default_rng(2))
    _check_family(two_link, res, 1)


def test_motion_validator_rejects_corner_clip():
    free = np.ones((6, 6), bool)
    free[2, 2] = False  # voxel (1.5, 2.5)^2
    prob = SimpleNamespace(free=free, start=(0, 3), goal=(3, 0), grid=JointGrid(2, 0.0, 5.0, 5),
                           objective=PaperObjective(0.001))
    scene = Scene.of(prob)
    clip = ((0.0, 3.0), (3.2, 0.0))   # cuts a sliver off the corner (1.5, 1.5)
    touch = ((0.0, 3.0), (3.0, 0.0))  # meets the voxel only at its corner point: safe
    segs = [clip, touch, ((0, 3), (0, 0)), ((1, 1), (3, 3))]
    pts = [(2, 2), (1.5, 1.5), (1.4, 1.4), (2.5, 1.0)]
    exact, discrete = run_jobs([
        {"kind": "motions", "scene": scene, "seed": 1, "segments": segs, "points": pts},
        # OMPL's own sampling validator at h/2 (resolution = a fraction of the extent)
        {"kind": "motions", "scene": scene, "seed": 1, "segments": segs, "points": pts,
         "discrete": 0.5 / (5 * math.sqrt(2))},
    ], workers=2)
    assert exact["motions"] == [False, True, True, False]
    assert exact["motions"] == segments_safe(free, np.array([s[0] for s in segs]), np.array([s[1] for s in segs])).tolist()
    assert exact["points"] == [False, False, True, True]
    assert discrete["motions"][0] is True  # the pitfall the exact validator exists for


def test_segment_cells_match_core_check(two_link):
    rng = np.random.default_rng(0)
    free = two_link.free
    a = rng.uniform(0, two_link.grid.L, size=(300, 2))
    b = np.clip(a + rng.normal(0, 6, size=a.shape), 0, two_link.grid.L)
    b[:50] = np.round(b[:50])
    a[:50] = np.round(a[:50])
    a[50:60, 0] = b[50:60, 0]  # axis-parallel
    ok = segments_safe(free, a, b)
    for i in range(len(a)):
        cells = segment_cells(a[i], b[i])
        assert np.all(np.abs(np.diff(cells, axis=0)) <= 1)
        assert bool(free[tuple(cells.T)].all()) == bool(ok[i]), (a[i], b[i])


def test_snap_repairs_a_blocked_path(two_link):
    pts = np.array([two_link.start, two_link.goal], dtype=float)  # straight through the rect
    assert not segments_safe(two_link.free, pts[:1], pts[1:])[0]
    cells, counts = snap_to_grid(two_link, pts, np.random.default_rng(0))
    assert cells is not None and counts["repaired"] == 1
    ev = two_link.evaluate(two_link.trajectory(cells), continuous=False)
    assert ev["segment_safe"] and ev["endpoints_match"]


def test_registry_lists_peers():
    for name in ["prm", *PEERS]:
        assert name in SEEDERS.names()
        SEEDERS.get(name)


@pytest.mark.slow
@pytest.mark.parametrize("name", PEERS)
def test_peer_default_scene(name, default32):
    res = SEEDERS.make(name, time_limit=2.0)(default32, 2, np.random.default_rng(5))
    assert len(res.trajectories) >= 1, res.reason
    for tr in res.trajectories:
        ev = default32.evaluate(tr, continuous=False)
        assert ev["endpoints_match"]
