"""Seeders: every trajectory starts at C0, ends at CK and is
point- and segment-safe by the core's checker; same seed -> same family; different seeds ->
different families; an unreachable goal -> an empty result with its reason; the directed
wave is Chebyshev-optimal (its length is the certified lower bound).

``prm`` (and the other OMPL planners) have their own tests; extend ``SEEDERS_UNDER_TEST``
to put a new seeder through the same checks.
"""

from __future__ import annotations

import random

import numpy as np
import pytest

from framework.base.registry import SEEDERS
from framework.problem import build_problem
from framework.problem.scene import parse_scene
from framework.space.safety import path_safety

SEEDERS_UNDER_TEST = ["wave", "genetic", "swarm", "decomposition"]
#: the search seeders must not lean on their wave-guided start (a narrow passage still works)
UNGUIDED = {"genetic": {"guided_fraction": 0.0}, "swarm": {"guided_fraction": 0.0}}
N = 8


def _joint_scene(name: str, m: int, L: int, shapes: list[dict], start: list[float], goal: list[float]):
    spec = parse_scene({
        "name": name,
        "mechanism": {"kind": "joint_space", "m": m, "lmin": 0.0, "lmax": float(L)},
        "forbidden": {"shapes": shapes},
        "grid": {"L": L},
        "start": {"lengths": start},
        "goal": {"lengths": goal},
        "alpha": 0.001,
        "vmax": 1.0,
    }, name)
    return build_problem(spec, ".", name=name)


@pytest.fixture(scope="module")
def narrow_2d():
    """A thick wall across the grid with a one-cell gap far from the straight line."""
    return _joint_scene("narrow_2d", 2, 40, [{"rect": [18, 22, -1, 33.5]}, {"rect": [18, 22, 34.5, 41]}],
                        [4, 6], [36, 8])


@pytest.fixture(scope="module")
def narrow_3d():
    """A wall x in [9, 11] across the 3-D cube with a single hole at (y, z) = (3, 16)."""
    wall = [{"rect": [9, 11, -1, 2.5, -1, 21]}, {"rect": [9, 11, 3.5, 21, -1, 21]},
            {"rect": [9, 11, 2.5, 3.5, -1, 15.5]}, {"rect": [9, 11, 2.5, 3.5, 16.5, 21]}]
    return _joint_scene("narrow_3d", 3, 20, wall, [2, 12, 5], [18, 12, 6])


@pytest.fixture(scope="module")
def unreachable_2d():
    return _joint_scene("wall_2d", 2, 30, [{"rect": [14, 16, -1, 31]}], [3, 5], [27, 25])


@pytest.fixture(scope="module")
def unreachable_3d():
    return _joint_scene("wall_3d", 3, 16, [{"rect": [-1, 17, 7, 9, -1, 17]}], [3, 2, 3], [12, 14, 12])


@pytest.fixture(scope="module")
def two_rod_48():
    from framework.problem import load_problem

    from .conftest import SCENES as SCENE_DIR

    return load_problem(SCENE_DIR / "two_rod.yaml", L=48)


SCENES = ["default_problem_24", "default_problem_32", "two_link_problem", "two_rod_48", "narrow_2d", "narrow_3d"]


def _run(name: str, problem, n: int = N, seed: int = 0, **params):
    seeder = SEEDERS.make(name, **params)
    return seeder(problem, n, np.random.default_rng(seed))


def _keys(res) -> list[bytes]:
    return [t.idx.tobytes() for t in res.trajectories]


def test_under_test_are_registered():
    for name in SEEDERS_UNDER_TEST:
        assert name in SEEDERS.names()


@pytest.mark.parametrize("scene", SCENES)
@pytest.mark.parametrize("name", SEEDERS_UNDER_TEST)
def test_trajectories_are_safe_and_join_the_endpoints(name, scene, request):
    problem = request.getfixturevalue(scene)
    assert problem.reachable
    res = _run(name, problem)
    assert len(res.trajectories) == N or res.reason, "fewer than asked needs a reason"
    assert len(res.trajectories) >= 1, f"{name} found nothing where a path exists: {res.reason}"
    for traj in res.trajectories:
        assert traj.on_grid
        assert tuple(traj.idx[0]) == problem.start and tuple(traj.idx[-1]) == problem.goal
        ev = problem.evaluate(traj, continuous=False)
        assert ev["endpoints_match"] and ev["point_safe"] and ev["segment_safe"], ev
        pt, seg = path_safety(problem.free, traj.idx)
        assert pt.all() and seg.all()
        assert ev["chebyshev_length"] >= problem.lower_bound - 1e-12  # the bound is certified
    assert len(set(_keys(res))) == len(res.trajectories), "trajectories must be distinct"


@pytest.mark.parametrize("scene", ["default_problem_24", "two_link_problem", "narrow_2d", "narrow_3d"])
@pytest.mark.parametrize("name", sorted(UNGUIDED))
def test_unguided_search_still_succeeds(name, scene, request):
    problem = request.getfixturevalue(scene)
    res = _run(name, problem, **UNGUIDED[name])
    assert len(res.trajectories) == N, res.reason
    assert all(problem.evaluate(t, continuous=False)["segment_safe"] for t in res.trajectories)


@pytest.mark.parametrize("scene", ["default_problem_24", "two_link_problem"])
@pytest.mark.parametrize("name", SEEDERS_UNDER_TEST)
def test_same_seed_same_trajectories(name, scene, request):
    problem = request.getfixturevalue(scene)
    # the global generators must not matter: all randomness comes from the rng passed in
    np.random.seed(1)
    random.seed(1)
    a = _run(name, problem, seed=11)
    np.random.seed(2)
    random.seed(2)
    b = _run(name, problem, seed=11)
    assert len(a.trajectories) == len(b.trajectories) > 0
    for ta, tb in zip(a.trajectories, b.trajectories, strict=True):
        np.testing.assert_array_equal(ta.idx, tb.idx)
        np.testing.assert_array_equal(ta.lengths, tb.lengths)


@pytest.mark.parametrize("scene", ["default_problem_24", "two_link_problem"])
@pytest.mark.parametrize("name", SEEDERS_UNDER_TEST)
def test_different_seeds_different_trajectories(name, scene, request):
    problem = request.getfixturevalue(scene)
    a = _run(name, problem, seed=1)
    b = _run(name, problem, seed=2)
    assert set(_keys(a)) != set(_keys(b))


@pytest.mark.parametrize("scene", ["unreachable_2d", "unreachable_3d"])
@pytest.mark.parametrize("name", SEEDERS_UNDER_TEST)
def test_unreachable_goal_gives_empty_result_with_reason(name, scene, request):
    problem = request.getfixturevalue(scene)
    assert not problem.reachable
    res = _run(name, problem)
    assert res.trajectories == []
    assert "cannot be reached" in res.reason
    if name == "wave":
        return  # wave relies on the base class's guard (Seeder.__call__), as documented
    # calling ``seed`` directly (without the base class's guard) must not raise either
    direct = SEEDERS.make(name).seed(problem, N, np.random.default_rng(0))
    assert direct.trajectories == [] and direct.reason


@pytest.mark.parametrize("scene", SCENES)
def test_wave_is_chebyshev_optimal(scene, request):
    problem = request.getfixturevalue(scene)
    res = _run("wave", problem)
    assert res.trajectories
    for traj in res.trajectories:
        ev = problem.evaluate(traj, continuous=False)
        assert ev["chebyshev_length"] == problem.lower_bound
        assert ev["gap"] == 0.0


@pytest.mark.parametrize("name", SEEDERS_UNDER_TEST)
def test_small_n(name, default_problem_24):
    assert _run(name, default_problem_24, n=0).trajectories == []
    one = _run(name, default_problem_24, n=1)
    assert len(one.trajectories) == 1 and not one.reason


def test_decomposition_modes(default_problem_24, two_link_problem):
    pose = _run("decomposition", default_problem_24)
    assert pose.info["mode"] == "linear/angular"
    drive = _run("decomposition", two_link_problem)
    assert drive.info["mode"] == "per-drive" and "per-drive" in drive.info["note"]


def test_decomposition_single_phase_pair_is_a_pose_decomposition(default_problem_32):
    """With one (linear, angular) pair, the unblocked part of the path follows IK of a
    fixed-phi line or a fixed-(x, y) turn: every chain cell not on a detour lies within a
    cell of such a pose."""
    from seeders.decomposition import DecompositionSeeder

    problem = default_problem_32
    s = DecompositionSeeder(max_levels=1)
    rng = np.random.default_rng(3)
    poses, mask = problem.poses_along(np.vstack([problem.start_lengths, problem.goal_lengths]))
    p0, pk = poses[0][np.argmax(mask[0])], poses[1][np.argmax(mask[1])]
    phases, meta = s._pose_plan(problem, p0, pk, rng)
    assert meta["pairs"] == 1 and len(phases) == 2
    first = phases[0]
    lengths = problem.grid.lengths(first)
    back, valid = problem.mechanism.fk_all(lengths)
    # a linear phase keeps phi, an angular phase keeps (x, y)
    keep = 2 if meta["first"] == "linear" else slice(0, 2)
    ref = p0[keep]
    assert any(np.allclose(back[0, k][keep], ref) for k in range(back.shape[1]) if valid[0, k])
    mid = len(first) // 2
    assert any(np.allclose(back[mid, k][keep], ref, atol=1e-9) for k in range(back.shape[1]) if valid[mid, k])


@pytest.mark.parametrize("name", ["genetic", "swarm"])
def test_search_seeders_rank_by_objective(name, default_problem_32):
    """The best individuals come first and are not far from the bound on an easy scene."""
    problem = default_problem_32
    res = _run(name, problem, n=5)
    F = [problem.evaluate(t, continuous=False)["objective"] for t in res.trajectories]
    assert F == sorted(F)
    assert F[0] <= 1.2 * problem.objective_bound


def test_common_helpers(narrow_2d):
    from seeders.waypoints import connect, erase_loops, merge_collinear, rasterise, unit_line

    p = narrow_2d
    rng = np.random.default_rng(0)
    path = connect(p, np.array(p.start), np.array(p.goal), rng, margin=1)
    assert len(path) == p.bound_steps + 1
    steps = np.abs(np.diff(path, axis=0))
    assert steps.max() == 1
    pt, seg = path_safety(p.free, merge_collinear(path))
    assert pt.all() and seg.all()
    line = unit_line(np.array([0, 0, 0]), np.array([5, -3, 2]))
    assert len(line) == 6 and np.abs(np.diff(line, axis=0)).max() == 1
    chain = rasterise(np.array([[0.2, 0.0], [7.6, 3.1]]), 10)
    assert tuple(chain[0]) == (0, 0) and tuple(chain[-1]) == (8, 3)
    assert np.abs(np.diff(chain, axis=0)).max() == 1
    loop = np.array([[0, 0], [1, 0], [1, 1], [0, 0], [2, 2]])
    np.testing.assert_array_equal(erase_loops(loop), [[0, 0], [2, 2]])


def _random_joint_scene(seed: int, m: int, L: int):
    """Random discs in a joint-space box; start and goal in opposite corners."""
    r = np.random.default_rng(seed)
    k = int(r.integers(3, 9))
    shapes = [{"disc": [*r.uniform(0.15 * L, 0.85 * L, size=m).round(2).tolist(), float(r.uniform(0.08, 0.3) * L)]}
              for _ in range(k)]
    return _joint_scene(f"random_{m}d_{seed}", m, L, shapes, [1.0] * m, [L - 1.0] * m)


@pytest.mark.parametrize("m, L, seeds", [(2, 24, range(10)), (3, 12, range(5))])
def test_random_maps_never_fail_where_a_path_exists(m, L, seeds):
    """A seeder that finds nothing where a path exists is a defect: on random obstacle
    fields every seeder returns safe trajectories when the goal is reachable and an empty
    result with its reason when it is not."""
    for seed in seeds:
        try:
            problem = _random_joint_scene(seed, m, L)
        except Exception:  # an endpoint landed in an obstacle: not this test's business
            continue
        for name in SEEDERS_UNDER_TEST:
            res = _run(name, problem, n=4, seed=seed)
            if not problem.reachable:
                assert res.trajectories == [] and res.reason
                continue
            assert res.trajectories, f"{name} on {problem.name}: {res.reason}"
            assert len(res.trajectories) == 4 or res.reason
            for t in res.trajectories:
                ev = problem.evaluate(t, continuous=False)
                assert ev["segment_safe"] and ev["endpoints_match"], (name, problem.name)


@pytest.mark.slow
@pytest.mark.parametrize("name", SEEDERS_UNDER_TEST)
def test_default_scene_at_L64(name):
    """The benchmark's setting (``tests/bench_seeders.py``): N = 10 at L = 64, all safe."""
    from framework.problem import load_problem

    from .conftest import DEFAULT

    problem = load_problem(DEFAULT, L=64)
    res = _run(name, problem, n=10)
    assert len(res.trajectories) == 10, res.reason
    assert all(problem.evaluate(t, continuous=False)["segment_safe"] for t in res.trajectories)
