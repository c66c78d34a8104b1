"""``casadi_time`` (optimisers/casadi_time/): the exact motion of its solution, and the refiner
on random scenes of its own (mechanism, obstacle, clearance, drive limits, with and without
jmax): safe by the exact test, within the limits to 1e-9, never slower than the input, never
below the certified bound, deterministic; schedules with jerk columns under jmax."""

from __future__ import annotations

import numpy as np
import pytest

from framework.base.errors import TripodError
from framework.base.registry import REFINERS
from framework.base.status import Status
from framework.model.drives import DriveLimits
from framework.motion.dynamics import polyline_schedule, schedule_for
from framework.motion.sampling import schedule_limits_ratio
from framework.motion.trajectory import Trajectory
from framework.problem import Problem, build_problem
from framework.problem.endpoints import requested_lengths
from framework.problem.evaluate import ends_duration_bound
from framework.problem.scene import parse_scene
from framework.space.safety import path_safety
from optimisers.casadi_time import motion as mo
from seeders.wave import descend

pytest.importorskip("casadi")


def _scene(seed: int, L: int = 16, jmax: float | None = None, amax: float | None = None) -> Problem:
    """A 3-RPR scene drawn from ``seed``: mechanism, one rectangular obstacle, clearance,
    end poses and drive limits (the first draw whose ends are connected)."""
    rng = np.random.default_rng(seed)
    for _ in range(20):
        x0, w = rng.uniform(-0.12, 0.12), rng.uniform(0.03, 0.1)
        y0, height = rng.uniform(-0.3, 0.1), rng.uniform(0.15, 0.4)
        drives = {"vmax": float(rng.uniform(0.04, 0.08)),
                  "amax": float(amax if amax is not None else rng.choice([0.1, 0.3, 0.5]))}
        if jmax is not None:
            drives["jmax"] = float(jmax)
        spec = parse_scene({
            "name": f"random{seed}",
            "mechanism": {"kind": "planar_3rpr", "theta": float(rng.uniform(0.9, 1.1)),
                          "r": float(rng.uniform(0.36, 0.44)), "lmin": 0.3, "lmax": 1.3, "jmin": 0.5,
                          "aspect": 1, "phi_range": [0, 90]},
            "workpiece": {"extent": [-0.65, 0.65, -0.65, 0.65], "size": [128, 128],
                          "shapes": [{"rect": [float(x0 - w), float(x0 + w), float(y0), float(y0 + height)]}]},
            "clearance": float(rng.uniform(0.02, 0.04)), "grid": {"L": L},
            "start": {"pose": [-0.35, float(rng.uniform(-0.1, 0.1)), 40]},
            "goal": {"pose": [0.35, float(rng.uniform(-0.1, 0.1)), 50]},
            "alpha": 0.001, "drives": drives,
        })
        try:
            p = build_problem(spec, ".", L=L, use_cache=False)
        except TripodError:
            continue
        if p.reachable:
            return p
    raise AssertionError(f"no connected scene from seed {seed}")


def _wave(p: Problem) -> Trajectory:
    return p.trajectory(descend(p, np.random.default_rng(1)))


# --- the exact motion ----------------------------------------------------------------------


@pytest.mark.parametrize("order", [2, 3])
def test_exact_ends_and_exact_peaks(order):
    """Random controls corrected by ``exact_ends`` end at the goal at rest; the exact peaks
    bound a dense sampling and are reached by it; after ``within_limits`` they hold with no
    tolerance; positions are unchanged by the time scaling."""
    rng = np.random.default_rng(order)
    lim = DriveLimits(0.05, 0.2, 1.0 if order == 3 else None)
    for _ in range(10):
        N, m = int(rng.integers(10, 60)), 3
        start, goal = rng.uniform(0.4, 1.2, m), rng.uniform(0.4, 1.2, m)
        U = rng.uniform(-1, 1, (N, m)) * (0.3 if order == 2 else 2.0)
        dt = float(rng.uniform(0.05, 0.3))
        U = mo.exact_ends(start, goal, U, dt, order)
        piece = mo.PolyPiece(start, U, dt, order)
        end = piece.S[-1]
        assert np.allclose(end[0], goal, atol=1e-10) and np.abs(end[1:]).max() < 1e-10
        t = np.linspace(0, piece.duration, 20001)
        pos, vel, acc, jrk = piece.at(t, jerk=True)
        pk = piece.peaks()
        assert np.abs(vel).max() <= pk["v"] * (1 + 1e-12) and np.abs(vel).max() >= pk["v"] * (1 - 1e-3)
        assert np.abs(acc).max() <= pk["a"] * (1 + 1e-12)
        # speeds are the derivative of the positions
        assert np.allclose(np.gradient(pos, t, axis=0)[1:-1], vel[1:-1], atol=1e-3 * pk["v"] + 1e-12)
        slow = mo.within_limits(piece, lim)
        spk = slow.peaks()
        assert spk["v"] <= lim.vmax and spk["a"] <= lim.amax
        if order == 3:
            assert spk["j"] <= lim.jmax
        assert slow.duration >= piece.duration
        assert np.allclose(slow.at(t * slow.duration / piece.duration)[0], pos, atol=1e-12)


def test_polyline_schedule_has_jerk_columns_under_jmax():
    """A double-S polyline schedule gains ``j1..jm`` within jmax, matching the finite
    differences of its accelerations; without jmax the columns are unchanged."""
    L = np.array([[0.5, 0.6, 0.7], [0.8, 0.5, 0.9], [0.6, 0.9, 1.0]])
    lim = DriveLimits(0.05, 0.2, 1.5)
    df = polyline_schedule(L, lim, rate=1000.0)
    assert [c for c in df.columns if c.startswith("j")] == ["j1", "j2", "j3"]
    r = schedule_limits_ratio(df, lim)
    assert r["j"] <= 1 + 1e-9 and r["j"] > 0.99
    a, j, t = df[["a1", "a2", "a3"]].to_numpy(), df[["j1", "j2", "j3"]].to_numpy(), df.t.to_numpy()
    fd = np.diff(a, axis=0) / np.diff(t)[:, None]
    agree = np.abs(fd - j[:-1]) <= 1e-6 + 1e-3 * lim.jmax
    assert agree.mean() > 0.98  # all but the samples across a phase change
    plain = polyline_schedule(L, DriveLimits(0.05, 0.2), rate=1000.0)
    assert list(plain.columns) == ["t", "l1", "l2", "l3", "v1", "v2", "v3", "a1", "a2", "a3"]


# --- the refiner ---------------------------------------------------------------------------


def _check_output(p: Problem, inp: Trajectory, res) -> None:
    lim = p.limits
    out = res.trajectory
    bound = ends_duration_bound(p, out.lengths)
    T = out.motion.duration
    assert T < res.info["duration_input"] and T >= bound * (1 - 1e-9)
    pt_ok, seg_ok = path_safety(p.free, p.grid.index(out.lengths))
    assert pt_ok.all() and seg_ok.all()
    assert np.allclose(out.lengths[[0, -1]], np.stack(requested_lengths(p)), atol=1e-12)  # exact ends
    df = schedule_for(p, out)
    r = schedule_limits_ratio(df, lim)
    assert r["v"] <= 1 + 1e-9 and r["a"] <= 1 + 1e-9
    if lim.jmax is not None:
        assert r["j"] <= 1 + 1e-9
    v = df.filter(regex=r"^v\d+$").to_numpy()
    assert np.abs(v[[0, -1]]).max() < 1e-9
    assert np.abs(v[1:-1]).max(axis=1).min() > 0  # rest only at the ends
    ev = p.evaluate(out, continuous=False)
    assert ev["segment_safe"] and ev["endpoints_match"]
    floor = min(p.clearance, p.continuous_check(inp)["min_clearance"])
    assert p.space.sample_margins(out.lengths)[0].min() >= floor


@pytest.mark.parametrize("seed,jmax", [(0, None), (4, None), (2, 2.0), (3, 1.0)])
def test_random_scenes_safe_within_limits_faster(seed, jmax):
    """From the wave seed (rest at every corner) on random scenes: a safe motion within the
    limits, faster than the input and not below the bound."""
    p = _scene(seed, L=16, jmax=jmax)
    inp = _wave(p)
    res = REFINERS.make("casadi_time", intervals=80)(p, inp)
    assert res.status == Status.ok, res.message
    _check_output(p, inp, res)


def test_refines_fir_and_is_deterministic():
    """From ``fir``'s motion: never slower than it, safe; two runs give the same motion."""
    p = _scene(5, L=16, amax=0.1)
    fir = REFINERS.make("fir")(p, _wave(p)).trajectory
    a = REFINERS.make("casadi_time", intervals=80)(p, fir)
    b = REFINERS.make("casadi_time", intervals=80)(p, fir)
    assert a.status == b.status
    if a.status == Status.ok:
        _check_output(p, fir, a)
        assert np.array_equal(a.trajectory.lengths, b.trajectory.lengths)
        assert a.trajectory.motion.duration == b.trajectory.motion.duration
    else:  # fir already at the bound, or no faster motion in its corridor
        assert a.trajectory is fir and a.status in (Status.not_improved, Status.solver_failed)


def test_unsafe_input_and_no_amax_return_the_input():
    p = _scene(0, L=16)
    inp = _wave(p)
    wall = np.argwhere(~p.free)[0]  # a path through a forbidden cell
    bad = p.trajectory(np.vstack([inp.idx[:1], wall[None], inp.idx[-1:]]))
    res = REFINERS.make("casadi_time", intervals=40)(p, bad)
    assert res.status == Status.input_unsafe and res.trajectory is bad
    spec = p.spec.model_copy(update={"drives": None})
    p2 = build_problem(spec, ".", L=16, use_cache=False)
    res2 = REFINERS.make("casadi_time", intervals=40)(p2, _wave(p2))
    assert res2.status == Status.not_improved


@pytest.mark.parametrize("params", [{"intervals": 3}, {"safety": "corridor"}, {"tol": 0.0},
                                    {"max_iter": 0}, {"rounds": 1.5}])
def test_bad_params(params):
    with pytest.raises(TripodError, match="casadi_time"):
        REFINERS.make("casadi_time", **params)


@pytest.mark.slow
def test_clearance_safety():
    """``safety: clearance`` (the smooth distance of B): safe and faster, or the input back."""
    p = _scene(1, L=16)
    inp = _wave(p)
    res = REFINERS.make("casadi_time", intervals=60, safety="clearance", rounds=1)(p, inp)
    if res.status == Status.ok:
        _check_output(p, inp, res)
    else:
        assert res.trajectory is inp


def test_per_box_times_safe_within_limits_faster():
    """``times: per_box`` (one time variable per run of intervals in one box): the intervals
    differ in length, and the output passes the same checks."""
    p = _scene(2, L=16)
    inp = _wave(p)
    res = REFINERS.make("casadi_time", intervals=60, times="per_box", max_iter=100)(p, inp)
    assert res.status == Status.ok, res.message
    _check_output(p, inp, res)
    dt = res.trajectory.motion.pieces[0].dt
    assert dt.max() > dt.min() * (1 + 1e-6)


# --- corridors through edge and corner crossings, certified B, solver reuse, the budget -----


def test_touching_corridor_follows_a_diagonal_staircase():
    """A slot of cells that share only edges: no face-connected corridor exists, the touching
    one has a box per step, consecutive boxes touch, and the knot bounds put the crossing
    knots on the common plane with the crossing sign."""
    from framework.space.boxes import corridor, touching_corridor
    from optimisers.casadi_time.corridor import touch_knots

    rng = np.random.default_rng(3)
    for _ in range(5):
        n, depth = int(rng.integers(4, 9)), int(rng.integers(1, 4))
        free = np.zeros((n, n, depth), dtype=bool)
        for i in range(n):
            free[i, i, :] = True
        z = float(rng.uniform(0, depth - 1))
        idx = np.array([[0.0, 0.0, z], [n - 1.0, n - 1.0, z]])
        assert corridor(free, idx)[0] is None
        boxes, why = touching_corridor(free, idx)
        assert boxes is not None, why
        assert len(boxes) == n and boxes.all_allowed(free)
        seq = np.repeat(np.arange(n), 3)  # three intervals per box
        upper = np.array(free.shape, float) - 1
        klo, khi, cross = touch_knots(boxes.lo[seq], boxes.hi[seq], 1e-3, upper)
        k = np.flatnonzero(cross.any(axis=1))
        assert len(k) == n - 1 and np.array_equal(k, 3 * np.arange(1, n))
        assert np.all(cross[k][:, :2] == 1) and np.all(cross[k][:, 2] == 0)
        assert np.allclose(klo[k][:, :2], khi[k][:, :2]) and np.allclose(klo[k][:, 0] % 1, 0.5)
        assert np.all(klo >= 0) and np.all(khi <= upper) and np.all(klo <= khi)


@pytest.mark.parametrize("seed,jmax", [(0, None), (6, None), (7, 2.0)])
def test_random_certified_scenes(seed, jmax):
    """On certified B (random scenes): safe by the exact test, certified by the verdict,
    within the limits, faster than the input, not below the bound."""
    from framework.space.certified.verdict import certified_path_verdict

    base = _scene(seed, L=16, jmax=jmax)
    p = build_problem(base.spec.model_copy(update={"safety": "certified"}), ".", L=16, use_cache=False)
    if not p.reachable:
        pytest.skip("the certified B of this draw does not join the ends")
    assert p.space.grid_result.safety == "certified"
    inp = _wave(p)
    res = REFINERS.make("casadi_time", intervals=80, seconds=10.0)(p, inp)
    assert res.status == Status.ok, res.message
    _check_output(p, inp, res)
    assert certified_path_verdict(p, res.trajectory.lengths)["certified_safe"]


def test_narrow_slot_certified_through_edge_crossings():
    """The narrow scene on certified B at L = 64: its slot is crossed from cell to cell through
    shared edges (no face-connected corridor), and `casadi_time` comes within 5 % of the
    bound from the seed itself, certified, and below `fir`'s motion of the same seed."""
    from pathlib import Path

    from framework.problem import load_problem
    from framework.space.boxes import corridor
    from framework.space.certified.verdict import certified_path_verdict

    scene = Path(__file__).resolve().parents[1] / "experiments" / "scenes" / "narrow.yaml"
    p = load_problem(scene, L=64, overrides={"safety": "certified", "drives.amax": 0.1})
    from framework.base.registry import SEEDERS
    from framework.problem.endpoints import exact_path

    inp = SEEDERS.make("clear")(p, 1, np.random.default_rng(0)).trajectories[0]
    assert corridor(p.free, exact_path(p, inp).index_coords(p.grid))[0] is None
    fir = REFINERS.make("fir")(p, inp)
    res = REFINERS.make("casadi_time", seconds=20.0)(p, inp)
    assert res.status == Status.ok, res.message
    assert res.info["crossings"] > 0
    _check_output(p, inp, res)
    assert certified_path_verdict(p, res.trajectory.lengths)["certified_safe"]
    assert res.trajectory.motion.duration <= 1.05 * res.info["duration_bound"]
    assert res.trajectory.motion.duration < fir.trajectory.motion.duration  # fir rests in the slot


def test_jerk_limited_speed_does_not_overshoot_between_knots():
    """Under jmax the speed's Bezier bound keeps every round's motion within vmax before the
    time scaling (the scale stays at one up to IPOPT's tolerance)."""
    p = _scene(2, L=16, jmax=2.0)
    res = REFINERS.make("casadi_time", intervals=80, seconds=10.0)(p, _wave(p))
    assert res.status == Status.ok, res.message
    scales = [r["time_scale"] for r in res.info["rounds"] if "time_scale" in r]
    assert scales and max(scales) <= 1 + 1e-6


def test_one_refiner_many_inputs_equals_fresh_refiners():
    """The solver kept between calls (per shape and limits) gives the same motion as a new
    refiner: nothing of one input's data is baked into it."""
    p = _scene(4, L=16, amax=0.1)
    seeds = [p.trajectory(descend(p, np.random.default_rng(k))) for k in (1, 2)]
    shared = REFINERS.make("casadi_time", intervals=60, seconds=10.0)
    for inp in seeds:
        a = shared(p, inp)
        p.space.cache.pop("casadi_time_solvers", None)
        b = REFINERS.make("casadi_time", intervals=60, seconds=10.0)(p, inp)
        assert a.status == b.status == Status.ok, (a.message, b.message)
        assert np.array_equal(a.trajectory.lengths, b.trajectory.lengths)


def test_tiny_budget_returns_a_checked_motion_or_the_input():
    """A budget far below one solve: the result is still checked (safe, within the limits,
    not slower, not below the bound) or it is the input."""
    p = _scene(0, L=16)
    inp = _wave(p)
    res = REFINERS.make("casadi_time", seconds=0.01)(p, inp)
    if res.status == Status.ok:
        _check_output(p, inp, res)
    else:  # the input, on the requested ends as every exact-ends refiner gets it
        from framework.problem.endpoints import exact_path

        assert res.trajectory is inp or np.array_equal(res.trajectory.lengths, exact_path(p, inp).lengths)
    with pytest.raises(TripodError, match="seconds"):
        REFINERS.make("casadi_time", seconds=0)
