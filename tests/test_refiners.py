"""Tests of the refiners: discrete_local (paper Fig. 8) and the CasADi relaxation."""

from __future__ import annotations

import numpy as np
import pytest

from framework.base.status import Status
from framework.motion.trajectory import Trajectory
from framework.planning.paths import best_shortcut, unit_line
from framework.planning.refiner import run_pipeline
from framework.planning.snap import snap_to_grid
from framework.problem import Problem, build_problem, load_problem
from framework.problem.scene import parse_scene
from framework.space.wavefront import distance_field
from optimisers.discrete_local import DiscreteLocalRefiner
from seeders.wave import descend

SCENES = "experiments/scenes"


@pytest.fixture(scope="module")
def tripod() -> Problem:
    return load_problem(f"{SCENES}/default.yaml", L=32)


@pytest.fixture(scope="module")
def tripod24() -> Problem:
    return load_problem(f"{SCENES}/default.yaml", L=24)


@pytest.fixture(scope="module")
def two_link() -> Problem:
    return load_problem(f"{SCENES}/two_link.yaml", L=50)


def _block_scene(L: int = 40) -> Problem:
    """A 2-D joint-space scene with one block between C0 and CK, off the diagonal, so that
    going above it and going below it are two different routes."""
    spec = parse_scene({
        "name": "block", "mechanism": {"kind": "joint_space", "m": 2, "lmin": 0.0, "lmax": 100.0},
        "forbidden": {"shapes": [{"rect": [35.0, 60.0, 20.0, 92.0]}]},
        "grid": {"L": L}, "start": {"lengths": [10.0, 45.0]}, "goal": {"lengths": [90.0, 60.0]},
        "alpha": 0.001, "vmax": 1.0,
    })
    return build_problem(spec, ".", L=L, use_cache=False)


@pytest.fixture(scope="module")
def block() -> Problem:
    return _block_scene()


def wave(problem: Problem, seed: int) -> Trajectory:
    return problem.trajectory(descend(problem, np.random.default_rng(seed)))


def via(problem: Problem, point, seed: int = 0) -> Trajectory:
    """A wave path C0 -> point -> CK (a seed forced to one side of an obstacle)."""
    rng = np.random.default_rng(seed)
    first = descend(problem, rng, distance_field(problem.free, tuple(point)))
    second = descend(problem, rng, start=tuple(point))
    return problem.trajectory(np.concatenate([first, second[1:]]))


# --- discrete_local ---------------------------------------------------------------------------


@pytest.mark.parametrize("scene", ["tripod", "two_link", "block"])
def test_discrete_local_safe_and_never_worse(scene, request):
    prob = request.getfixturevalue(scene)
    ref = DiscreteLocalRefiner()
    for seed in range(3):
        t = wave(prob, seed)
        res = ref(prob, t)
        ev, ev0 = prob.evaluate(res.trajectory, continuous=False), prob.evaluate(t, continuous=False)
        assert res.success and res.info["mode"] == "safe"
        assert ev["segment_safe"] and ev["endpoints_match"]
        assert ev["objective"] <= ev0["objective"] + 1e-12
        assert ev["chebyshev_length"] == pytest.approx(prob.lower_bound)  # wave paths are Chebyshev-optimal
        assert np.all(np.any(np.diff(res.trajectory.idx, axis=0) != 0, axis=1))  # no repeated points


def test_discrete_local_fixed_point(tripod, two_link):
    ref = DiscreteLocalRefiner()
    for prob in (tripod, two_link):
        once = ref(prob, wave(prob, 7))
        again = ref(prob, once.trajectory)
        assert np.array_equal(again.trajectory.idx, once.trajectory.idx)
        assert again.info["moves"] == 0 and again.info["passes"] == 1 and again.info["runs"] == 1
        assert once.info["converged"]


@pytest.mark.parametrize("mode", ["safe", "faithful"])
def test_vectorised_equals_plain_loop(mode, tripod24, two_link, block):
    ref = DiscreteLocalRefiner(mode=mode)
    for prob in (tripod24, two_link, block):
        for seed in range(3):
            t = wave(prob, 100 + seed)
            a, b = ref.refine(prob, t), ref.refine_reference(prob, t)
            assert np.array_equal(a.trajectory.idx, b.trajectory.idx)
            assert a.info == b.info and a.status == b.status and a.message == b.message


def test_faithful_mode_can_cut_through_and_says_so(two_link):
    """The published algorithm checks only points (eq. 15): from a wavefront path on the
    two-link scene it ends with a segment through forbidden cells, and the result says so."""
    t = wave(two_link, 0)
    res = DiscreteLocalRefiner(mode="faithful")(two_link, t)
    ev = two_link.evaluate(res.trajectory, continuous=False)
    assert res.info["mode"] == "faithful"
    assert res.status is Status.ok and res.message.startswith("faithful (point check only)")
    assert ev["point_safe"] and not ev["segment_safe"]
    assert res.info["segment_safe"] is False and res.info["unsafe_segments"] == ev["unsafe_segments"] > 0
    assert "cross forbidden cells" in res.message
    # it "beats" the certified bound only by cutting through the obstacle
    assert ev["chebyshev_length"] < two_link.lower_bound
    safe = DiscreteLocalRefiner(mode="safe")(two_link, t)
    assert two_link.evaluate(safe.trajectory, continuous=False)["segment_safe"]


def test_off_grid_input_is_snapped_or_returned(two_link):
    t = wave(two_link, 3)
    # off the grid but on the same segments (a point a quarter along each): as safe as the grid path
    mid = 0.75 * t.lengths[:-1] + 0.25 * t.lengths[1:]
    pts = np.empty((2 * len(t.lengths) - 1, 2))
    pts[0::2], pts[1::2] = t.lengths, mid
    res = DiscreteLocalRefiner()(two_link, Trajectory(pts))
    assert res.status is Status.ok and "snapped" in res.message
    assert two_link.evaluate(res.trajectory, continuous=False)["segment_safe"]
    # a straight line through the obstacle cannot be snapped safely: returned unchanged
    bad = Trajectory(np.array([two_link.start_lengths, two_link.goal_lengths]))
    res = DiscreteLocalRefiner()(two_link, bad)
    assert res.status is Status.input_unsafe and res.trajectory is bad and "not segment-safe" in res.message
    # shifted by 0.1 cell across a diagonal step by a forbidden corner: unsafe, so unchanged
    shifted = Trajectory(t.lengths + 0.1 * two_link.grid.h)
    if not two_link.evaluate(shifted, continuous=False)["segment_safe"]:
        res = DiscreteLocalRefiner()(two_link, shifted)
        assert res.status is Status.input_unsafe and res.trajectory is shifted


def test_two_local_optima_table1(block):
    """Paper Table 1: seeds on opposite sides of an obstacle end in different local optima."""
    free = block.free
    cols = np.nonzero(~free.all(axis=1))[0]  # grid rows (drive 1) touching the block
    top = np.nonzero(~free[cols[len(cols) // 2]])[0].max() + 2
    bottom = np.nonzero(~free[cols[len(cols) // 2]])[0].min() - 2
    mid = cols[len(cols) // 2]
    ref = DiscreteLocalRefiner()
    rows = {}
    for side, point in (("above", (mid, top)), ("below", (mid, bottom))):
        t = via(block, point)
        res = ref(block, t)
        again = ref(block, res.trajectory)
        assert again.info["moves"] == 0  # a local optimum of Fig. 8
        ev = block.evaluate(res.trajectory, continuous=False)
        assert ev["segment_safe"]
        col = res.trajectory.idx[res.trajectory.idx[:, 0] == mid][:, 1]
        assert (col > top - 3).all() if side == "above" else (col < bottom + 3).all()
        rows[side] = ev
    a, b = rows["above"], rows["below"]
    print({k: (round(a[k], 3), round(b[k], 3)) for k in ("chebyshev_length", "euclidean_length", "objective")})
    assert a["objective"] != pytest.approx(b["objective"], rel=1e-3)
    worse, better = (a, b) if a["objective"] > b["objective"] else (b, a)
    assert better["chebyshev_length"] == pytest.approx(block.lower_bound)  # the global route
    assert worse["chebyshev_length"] > better["chebyshev_length"]  # the other route takes longer


# --- helpers ----------------------------------------------------------------------------------


def test_unit_line_repair_best_shortcut(two_link):
    ras = unit_line(np.array([0, 0]), np.array([7, -3]))
    assert len(ras) == 8 and np.abs(np.diff(ras, axis=0)).max() == 1 and tuple(ras[-1]) == (7, -3)
    straight = np.array([two_link.start, two_link.goal])
    fixed, counts = snap_to_grid(two_link, straight.astype(float))
    ev = two_link.evaluate(two_link.trajectory(fixed), continuous=False)
    assert counts["repaired"] == 1 and counts["segments"] == 1 and ev["segment_safe"]
    assert ev["chebyshev_length"] >= two_link.lower_bound  # a local detour, not the optimum
    cut = best_shortcut(two_link, fixed)
    ev2 = two_link.evaluate(two_link.trajectory(cut), continuous=False)
    assert ev2["segment_safe"] and ev2["objective"] <= ev["objective"] and len(cut) <= len(fixed)


# --- casadi -----------------------------------------------------------------------------------


casadi = pytest.importorskip("casadi")
from optimisers.casadi_relaxation import CasadiRefiner  # noqa: E402


@pytest.mark.parametrize("scene", ["tripod", "two_link"])
def test_casadi_solves_smooths_and_is_safe(scene, request):
    prob = request.getfixturevalue(scene)
    t = wave(prob, 1)
    res = CasadiRefiner()(prob, t)
    info = res.info
    assert info["solver_success"], info["solver_status"]
    assert res.success
    ev0, cont = info["input"], info["continuous"]
    # the relaxation's value is smoothness: Euclidean length down, Chebyshev within 1 %
    assert cont["euclidean_length"] < 0.95 * ev0["euclidean_length"]
    assert abs(cont["chebyshev_length"] / ev0["chebyshev_length"] - 1) < 0.01
    ev = prob.evaluate(res.trajectory, continuous=False)
    assert ev["segment_safe"] and ev["endpoints_match"] and res.trajectory.on_grid
    assert ev["objective"] <= ev0["objective"] + 1e-12
    assert "snapped" in info and "returned" in info


def test_casadi_does_not_jump_across_the_workpiece(tripod):
    """With the trust region and the interior constraint points, the
    continuous solution stays around the block (every dense sample keeps its clearance);
    without them it jumps straight across (the blocked straight line, below the bound)."""
    prob = tripod
    t = wave(prob, 0)
    R = prob.clearance
    res = CasadiRefiner()(prob, t)
    cont = res.info["continuous"]
    assert res.info["solver_success"]
    assert cont["min_clearance"] >= R - 0.1 * R
    assert cont["min_jacobian"] >= prob.mechanism.jmin
    assert cont["chebyshev_length"] >= 0.99 * prob.lower_bound
    assert prob.evaluate(res.trajectory)["segment_safe"]
    poses, mask = prob.poses_along(res.trajectory.lengths)
    assert (prob.workpiece.clearance(np.nan_to_num(poses[..., :2]))[mask] >= R).all()
    # the failure the safeguards prevent, for the record
    cheat = CasadiRefiner(interior=0, trust=1e3)(prob, t).info["continuous"]
    assert cheat["chebyshev_length"] < 0.95 * prob.lower_bound and cheat["min_clearance"] < 0.5 * R


def test_casadi_returns_unsafe_input_unchanged(two_link):
    bad = Trajectory(np.vstack([two_link.start_lengths, 0.5 * (two_link.start_lengths + two_link.goal_lengths), two_link.goal_lengths]))
    res = CasadiRefiner()(two_link, bad)
    assert res.status is Status.input_unsafe and not res.success and res.trajectory is bad
    assert "not segment-safe" in res.message


def test_casadi_never_worse_than_input(two_link):
    """On a path already at the optimum's Chebyshev length the refiner may not return a
    longer one: the input comes back with a status saying why, or something no worse."""
    t = DiscreteLocalRefiner()(two_link, wave(two_link, 1)).trajectory
    res = CasadiRefiner(margin=1.0)(two_link, t)
    ev0 = two_link.evaluate(t, continuous=False)
    ev = two_link.evaluate(res.trajectory, continuous=False)
    assert ev["segment_safe"] and ev["objective"] <= ev0["objective"] + 1e-12
    if res.trajectory is t:
        assert res.status is Status.not_improved and "input returned unchanged" in res.message


def test_pipeline_discrete_then_casadi(two_link):
    t = wave(two_link, 5)
    out, results = run_pipeline(two_link, t, [DiscreteLocalRefiner(), CasadiRefiner(verbose=False, max_iter=200)])
    ev = two_link.evaluate(out, continuous=False)
    assert ev["segment_safe"] and ev["objective"] <= two_link.evaluate(t, continuous=False)["objective"]
    assert [r.seconds > 0 for r in results] == [True, True]


def test_casadi_rejects_bad_parameters():
    from framework.base.errors import TripodError

    with pytest.raises(TripodError, match="n_points"):
        CasadiRefiner(n_points=2)
    with pytest.raises(TripodError, match="mode"):
        DiscreteLocalRefiner(mode="fast")


def test_casadi_works_in_pose_space_of_any_symbolic_mechanism():
    """The relaxation asks the mechanism for its symbolic IK/J (here the two-rod), not the 3-RPR."""
    from framework.base.registry import REFINERS
    from framework.problem import load_problem
    from tests.conftest import SCENES

    p = load_problem(SCENES / "two_rod.yaml", L=32)
    seed = p.trajectory(descend(p, np.random.default_rng(0)))
    res = REFINERS.make("casadi")(p, seed)
    before, after = p.evaluate(seed), p.evaluate(res.trajectory)
    assert res.success and res.info["formulation"] == "poses"
    assert after["segment_safe"] and after["objective"] <= before["objective"] + 1e-12
    assert res.info["continuous"]["min_clearance"] >= p.clearance - 1e-3


def test_off_grid_input_better_than_any_grid_path_is_kept(two_link):
    """A refiner never returns something worse than its input, off the grid too."""
    t = wave(two_link, 1)
    # a safe off-grid path: the wave path's chords, nudged slightly inside each step
    res0 = DiscreteLocalRefiner()(two_link, t)
    pts = res0.trajectory.lengths.copy()
    off = Trajectory(pts + np.r_[0.0, 1e-3].reshape(1, 2) * np.r_[0, *np.ones(len(pts) - 2), 0][:, None])
    before = two_link.evaluate(off, continuous=False)
    res = DiscreteLocalRefiner()(two_link, off)
    after = two_link.evaluate(res.trajectory, continuous=False)
    assert after["segment_safe"] or not before["segment_safe"]
    assert after["objective"] <= before["objective"] + 1e-12
