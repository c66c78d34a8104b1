"""Drake GCS: box covers, the gcs peer and the gcs_corridor refiner (small grids)."""

from __future__ import annotations

import numpy as np
import pytest

from framework.base.errors import TripodError
from framework.base.registry import REFINERS, SEEDERS
from framework.motion.trajectory import Trajectory
from framework.problem import load_problem
from framework.problem.evaluate import ends_duration_bound
from framework.space.boxes import Boxes, box_cover, box_joins, corridor, face_connect, path_cells
from framework.space.safety import path_safety
from seeders.wave import WaveSeeder

SCENE = "experiments/scenes/default.yaml"


@pytest.fixture(scope="module")
def prob():
    return load_problem(SCENE, L=24)


@pytest.fixture(scope="module")
def wave_path(prob):
    return WaveSeeder()(prob, 1, np.random.default_rng(3)).trajectories[0]


def _painted(boxes: Boxes, shape) -> np.ndarray:
    cov = np.zeros(shape, dtype=int)
    for lo, hi in zip(boxes.lo, boxes.hi, strict=True):
        cov[tuple(slice(a, b + 1) for a, b in zip(lo, hi, strict=True))] += 1
    return cov


def test_disjoint_cover_is_a_partition_of_B(prob):
    boxes = box_cover(prob.free, disjoint=True)
    cov = _painted(boxes, prob.free.shape)
    assert (cov[prob.free] == 1).all() and (cov[~prob.free] == 0).all()
    assert boxes.all_allowed(prob.free)
    # greedy growth stops only at blocked layers: no box can grow by a clear layer of B
    over = box_cover(prob.free, disjoint=False)
    assert over.all_allowed(prob.free) and (_painted(over, prob.free.shape)[prob.free] >= 1).all()


def test_joins_are_faces_or_overlaps_never_edges():
    boxes = Boxes(np.array([[0, 0], [2, 0], [2, 2], [0, 3]]), np.array([[1, 1], [3, 1], [3, 3], [1, 3]]))
    pairs, jlo, jhi = box_joins(boxes)
    got = {tuple(p) for p in pairs}
    assert got == {(0, 1), (1, 2), (2, 3)}  # (0, 2) share only the corner (1.5, 1.5)
    k = [tuple(p) for p in pairs].index((0, 1))
    assert jlo[k].tolist() == [1.5, -0.5] and jhi[k].tolist() == [1.5, 1.5]


def test_all_allowed_detects_a_forbidden_cell():
    free = np.ones((4, 4, 4), dtype=bool)
    free[2, 1, 3] = False
    assert Boxes(np.array([[0, 0, 0]]), np.array([[3, 0, 3]])).all_allowed(free)
    assert not Boxes(np.array([[0, 0, 0]]), np.array([[3, 1, 3]])).all_allowed(free)


def test_path_cells_and_face_connect():
    free = np.ones((3, 3), dtype=bool)
    cells = path_cells(np.array([[0.0, 0.0], [2.0, 2.0]]))
    assert cells.tolist() == [[0, 0], [1, 1], [2, 2]]  # a diagonal passes through corners
    fc = face_connect(free, cells)
    assert len(fc) == 5 and (np.abs(np.diff(fc, axis=0)).sum(axis=1) == 1).all()
    free[0, 1] = free[1, 0] = False
    assert face_connect(free, cells) is None


def test_corridor_boxes_allowed_and_overlapping(prob, wave_path):
    boxes, why = corridor(prob.free, wave_path.idx)
    assert why == "" and boxes.all_allowed(prob.free)
    for i in range(len(boxes) - 1):  # consecutive boxes overlap in volume
        assert np.all(np.minimum(boxes.hi[i], boxes.hi[i + 1]) >= np.maximum(boxes.lo[i], boxes.lo[i + 1]))
    for c in wave_path.idx:
        assert any(boxes.contains(i, c)[0] for i in range(len(boxes)))


def test_corridor_rejects_a_path_through_forbidden_cells(prob):
    bad = np.argwhere(~prob.free)[0]
    boxes, why = corridor(prob.free, np.array([prob.start, bad, prob.goal], float))
    assert boxes is None and "not allowed" in why


# --- with drake ---------------------------------------------------------------------------------


def test_refiner_paper_objective_safe_and_better(prob, wave_path):
    pytest.importorskip("pydrake")
    res = REFINERS.make("gcs_corridor")(prob, wave_path)
    before, after = prob.evaluate(wave_path, continuous=False), prob.evaluate(res.trajectory, continuous=False)
    assert res.status == "ok" and after["segment_safe"] and after["endpoints_match"]
    assert after["objective"] < before["objective"]
    assert after["euclidean_length"] < 0.97 * before["euclidean_length"]
    assert after["gap"] < 1e-6


def test_refiner_never_worse_on_its_own_output(prob, wave_path):
    pytest.importorskip("pydrake")
    ref = REFINERS.make("gcs_corridor")
    once = ref(prob, wave_path).trajectory
    twice = ref(prob, once)
    f1 = prob.evaluate(once, continuous=False)["objective"]
    f2 = prob.evaluate(twice.trajectory, continuous=False)["objective"]
    assert f2 <= f1 + 1e-12
    assert prob.evaluate(twice.trajectory, continuous=False)["segment_safe"]


def test_refiner_unsafe_input_returned_with_reason(prob):
    pytest.importorskip("pydrake")
    bad = np.argwhere(~prob.free)[0]
    traj = prob.trajectory(np.array([prob.start, bad, prob.goal]))
    res = REFINERS.make("gcs_corridor")(prob, traj)
    assert res.status == "input_unsafe" and res.trajectory is traj
    assert "not segment-safe (" in res.message and "unsafe segments" in res.message


def test_refiner_on_an_edge_passage():
    pytest.importorskip("pydrake")
    base = load_problem(SCENE, L=16)
    free = np.ones_like(base.free)
    s, g = np.array(base.start), np.array(base.goal)
    free[s[0] + 1, s[1], :] = free[s[0], s[1] + 1, :] = False  # C0 -> C0 + (1, 1, 0) only through an edge
    path = np.array([s, s + [1, 1, 0], g])  # from C0 to CK, as every refiner's input
    pt_ok, seg_ok = path_safety(free, path)
    assert pt_ok.all() and seg_ok.all()  # touching at an edge does not count
    prob = base.with_free(free)
    traj = prob.trajectory(path)
    res = REFINERS.make("gcs_corridor")(prob, traj)  # the paper's F: order-1 segments
    assert res.status == "gave_up" and res.trajectory is traj
    assert "edge or a corner" in res.message
    # under drive limits the curve crosses the edge (docs/gcs.md, "Edge and corner crossings")
    res = REFINERS.make("gcs_corridor", amax=0.1)(prob, traj)
    assert res.status == "ok", res.message
    pt_ok, seg_ok = path_safety(free, res.trajectory.index_coords(prob.grid))
    assert pt_ok.all() and seg_ok.all()
    assert res.info["duration_bound"] <= res.info["duration_dynamic"]


@pytest.mark.parametrize("search", ["descent", "snopt"])
def test_refiner_drive_limits_duration(prob, wave_path, search):
    pytest.importorskip("pydrake")
    from framework.model.drives import DriveLimits
    from framework.motion.dynamics import polyline_duration

    res = REFINERS.make("gcs_corridor", amax=0.1, rounds=1, max_lps=80, time_search=search)(prob, wave_path)
    lim = DriveLimits(prob.vmax, 0.1)
    assert res.status == "ok", res.message
    pts = prob.grid.index(res.trajectory.lengths)
    pt_ok, seg_ok = path_safety(prob.free, pts)
    assert pt_ok.all() and seg_ok.all()
    T = res.info["duration_dynamic"]
    assert ends_duration_bound(prob, res.trajectory.lengths) <= T < polyline_duration(wave_path.lengths, lim)
    # the samples keep the speed limit: chord speed between samples never exceeds vmax
    t = res.info["times"]
    v = np.abs(np.diff(res.trajectory.lengths, axis=0)) / np.diff(t)[:, None]
    assert v.max() <= prob.vmax * (1 + 1e-6)
    assert np.isclose(t[-1], T)
    # the exact schedule of the curve: within vmax and amax, at rest at both ends, and its
    # positions are the samples' curve (start and goal included)
    from framework.planning.bezier_corridor import schedule

    curve = res.info["curve"]
    df = schedule(curve["control_points"], curve["piece_times"], rate=200.0)
    vel, acc = df.filter(regex=r"^v\d").to_numpy(), df.filter(regex=r"^a\d").to_numpy()
    assert np.abs(vel).max() <= prob.vmax * (1 + 1e-9) and np.abs(acc).max() <= 0.1 * (1 + 1e-9)
    assert np.abs(vel[[0, -1]]).max() < 1e-9
    pos = df.filter(regex=r"^l\d").to_numpy()
    assert np.allclose(pos[[0, -1]], res.trajectory.lengths[[0, -1]], atol=1e-12)
    assert np.isclose(df["t"].iloc[-1], T)
    # finite differences of the positions agree with the speeds
    fd = np.diff(pos, axis=0) / np.diff(df["t"].to_numpy())[:, None]
    assert np.abs(fd - 0.5 * (vel[1:] + vel[:-1])).max() < 0.02 * prob.vmax


def test_peer_returns_a_safe_path_or_says_why():
    pytest.importorskip("pydrake")
    p = load_problem(SCENE, L=8)
    res = SEEDERS.make("gcs", time_limit=60)(p, 1, np.random.default_rng(0))
    if not res.trajectories:
        assert "no answer" in res.reason or "gcs" in res.reason
        return
    ev = p.evaluate(res.trajectories[0], continuous=False)
    assert ev["segment_safe"] and ev["endpoints_match"]
    assert ev["objective"] >= p.lower_bound * (1 - 1e-6)


def test_peer_time_limit_kills_the_child():
    pytest.importorskip("pydrake")
    p = load_problem(SCENE, L=16)
    res = SEEDERS.make("gcs", time_limit=0.5)(p, 1, np.random.default_rng(0))
    assert not res.trajectories and "no answer within the time limit" in res.reason


def test_missing_module_is_rejected_with_install_hint(monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "pydrake" else real(name, *a))
    with pytest.raises(TripodError, match=r"pip install -e '\.\[gcs\]'"):
        REFINERS.make("gcs_corridor")
    missing, hint = SEEDERS.missing("gcs")
    assert missing == ["pydrake"] and "gcs" in hint
    assert SEEDERS.missing("wave") == ([], "")


def test_sweep_naming_gcs_without_drake_is_rejected(monkeypatch, tmp_path):
    import importlib.util

    from framework.experiment.schema import load_sweep

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "pydrake" else real(name, *a))
    sweep = tmp_path / "s.yaml"
    scene = (__import__("pathlib").Path(SCENE)).resolve()
    sweep.write_text(f"name: s\noutput: out\nseeds: [0]\nscenes:\n  - {{file: {scene}}}\n"
                     "seeders:\n  - {name: wave, n: 1}\nrefiners:\n  - [gcs_corridor]\n")
    with pytest.raises(TripodError, match="pydrake"):
        load_sweep(sweep)
    assert not (tmp_path / "out").exists()


def test_modes(prob, wave_path):
    pytest.importorskip("pydrake")
    paper = REFINERS.make("gcs_corridor", amax=0.1, mode="paper")(prob, wave_path)
    assert paper.status == "ok" and "duration_dynamic" not in paper.info
    res = REFINERS.make("gcs_corridor", mode="duration")(prob, wave_path)
    assert res.status == "gave_up" and "acceleration limit" in res.message and res.trajectory is wave_path
    with pytest.raises(TripodError, match="mode"):
        REFINERS.make("gcs_corridor", mode="fast")


def test_trajectory_off_grid_kept(prob, wave_path):
    pytest.importorskip("pydrake")
    res = REFINERS.make("gcs_corridor")(prob, wave_path)
    assert isinstance(res.trajectory, Trajectory) and res.trajectory.idx is None


def test_rows_time_the_curve_itself_under_scene_drives():
    """With ``drives`` in the scene, the result row's duration is the curve's own (its
    ``Motion``), not a re-timing of its samples, and the written schedule (exact endpoints
    included) stays within the limits."""
    pytest.importorskip("pydrake")
    from framework.motion.dynamics import schedule_for
    from framework.motion.sampling import schedule_limits_ratio
    from framework.planning.pipeline import plan
    from framework.problem.endpoints import attach_endpoints

    p = load_problem(SCENE, L=24, overrides={"drives": {"vmax": 0.05, "amax": 0.1}})
    res = plan(p, "wave", [("gcs_corridor", {"rounds": 1, "max_lps": 80, "time_search": "descent"})], 1, 3)
    row, traj = res.rows[0], res.trajectories[0]
    assert row["status"] == "ok" and row["refine_status"] == "gcs_corridor=ok"
    assert row["duration_dynamic"] == pytest.approx(traj.motion.duration, rel=1e-12)
    assert row["duration_bound"] <= row["duration_dynamic"] < 1.03 * row["duration_bound"] + 1.0
    full = attach_endpoints(p, traj)
    df = schedule_for(p, full, 200.0)
    ratio = schedule_limits_ratio(df, p.objective.limits)
    assert ratio["v"] <= 1 + 1e-9 and ratio["a"] <= 1 + 1e-9
    assert np.allclose(df.filter(regex=r"^l\d").to_numpy()[[0, -1]], full.lengths[[0, -1]], atol=1e-12)
    assert df["t"].iloc[-1] >= traj.motion.duration


def test_split_pieces_is_the_same_curve_in_the_same_hulls():
    """Splitting every piece at its middle keeps the curve and its velocity (each half has
    half the time), and each half's control points stay in the convex hull of its piece's."""
    from framework.planning.bezier_corridor import evaluate, split_pieces

    rng = np.random.default_rng(5)
    for order, m in ((3, 2), (4, 3), (5, 3)):
        ctrl = rng.normal(size=(4, order + 1, m))
        h = rng.uniform(0.2, 2.0, size=4)
        half = split_pieces(ctrl)
        assert half.shape == (8, order + 1, m)
        t = np.linspace(0.0, h.sum(), 501)
        a, b = evaluate(ctrl, h, t), evaluate(half, np.repeat(h / 2, 2), t)
        assert np.abs(a[0] - b[0]).max() < 1e-12 and np.abs(a[1] - b[1]).max() < 1e-10
        for i in range(4):  # the box of each piece's control points holds both halves'
            lo, hi = ctrl[i].min(axis=0), ctrl[i].max(axis=0)
            assert (half[2 * i: 2 * i + 2] >= lo - 1e-12).all() and (half[2 * i: 2 * i + 2] <= hi + 1e-12).all()


def test_scale_up_matches_the_bisection_with_fewer_programmes(prob, wave_path):
    """Times a little too short (SNOPT's, within its tolerances) scale up to the bisection's
    answer (relative 1e-4) in fewer linear programmes; feasible times stay as they are."""
    from framework.planning import bezier_corridor as bz
    from optimisers.gcs_corridor import _initial_times, _order1_joins

    idx = wave_path.index_coords(prob.grid)
    boxes, _ = corridor(prob.free, idx)
    v, a = prob.vmax / prob.grid.h, 0.1 / prob.grid.h
    cor = bz.Corridor(boxes, list(range(len(boxes))), idx[0], idx[-1])
    w = _initial_times(boxes, _order1_joins(prob, boxes, idx, 1e-6), 1, v, a)
    c1 = [0]
    s, ctrl = bz.bisect(cor, w, v, a, 1e-4, c1)
    assert ctrl is not None
    for shrink in (1.0, 1 - 3e-4, 0.99):
        c2 = [0]
        s2, ctrl2 = bz.scale_up(cor, s * w * shrink, v, a, 1e-4, c2)
        assert ctrl2 is not None and (c2[0] < c1[0] or shrink < 0.999)
        assert s2 * shrink == pytest.approx(1.0, abs=2e-4)
    assert bz.scale_up(cor, s * w, v, a, 1e-4, [0])[0] == 1.0


def test_snopt_pieces_split_and_iteration_limit(prob, wave_path):
    """``time_search: snopt``: one piece per box (at least ``min_pieces`` in all), then SNOPT again with
    every piece split in two, kept only when shorter; SNOPT stopped by its iteration limit
    still proposes its times, and every result keeps the limits (the linear programme's)."""
    pytest.importorskip("pydrake")
    from framework.planning.bezier_corridor import schedule

    idx = wave_path.index_coords(prob.grid)
    n_boxes = len(corridor(prob.free, idx)[0])
    runs = {}
    for name, params in {"split": {}, "one": {"split": False}, "short": {"snopt_iterations": 2, "split": False},
                         "four": {"min_pieces": 4 * n_boxes, "split": False}}.items():
        res = REFINERS.make("gcs_corridor", amax=0.1, time_search="snopt", **params)(prob, wave_path)
        assert res.status == "ok", (name, res.message)
        runs[name] = res
        curve = res.info["curve"]
        df = schedule(curve["control_points"], curve["piece_times"], rate=100.0)
        assert np.abs(df.filter(regex=r"^v\d").to_numpy()).max() <= prob.vmax * (1 + 1e-9)
        assert np.abs(df.filter(regex=r"^a\d").to_numpy()).max() <= 0.1 * (1 + 1e-9)
        assert res.info["duration_dynamic"] >= res.info["duration_bound"]
    assert runs["one"].info["pieces"] == max(n_boxes, 16 if n_boxes < 16 else n_boxes)
    assert runs["four"].info["pieces"] == 4 * n_boxes
    assert runs["split"].info["duration_dynamic"] <= runs["one"].info["duration_dynamic"] + 1e-9
    assert "iteration limit" in runs["short"].info["snopt"] or "SNOPT" in runs["short"].info["snopt"]
    assert runs["short"].info["duration_dynamic"] >= runs["one"].info["duration_dynamic"] - 1e-6
