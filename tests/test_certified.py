"""Certified B (safety: certified) and the certified path verdict (docs/certified.md)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from framework.certified.build import mechanism_args, workpiece_args
from framework.certified.kernels import test_box as box_test
from framework.certified.reference import sampled_voxel_free
from framework.errors import TripodError
from framework.problem import load_problem
from framework.scene import load_scene
from framework.wavefront import distance_field
from framework.workpiece import Workpiece
from tests.conftest import DEFAULT, ROOT, SCENES, TWO_LINK

NARROW = SCENES / "narrow.yaml"
TWO_ROD = SCENES / "two_rod.yaml"
CERT = {"safety": "certified"}


def _certified(path, L, **extra):
    return load_problem(path, L=L, overrides={**CERT, **extra})


def _labels(mech, lengths):
    poses, valid = mech.fk_all(lengths)
    safe = np.nan_to_num(poses)
    with np.errstate(invalid="ignore"):
        asp = valid & mech.in_aspect(safe)
    return poses, safe, asp


def violations(problem, lengths: np.ndarray, labels_ref: np.ndarray | None = None) -> np.ndarray:
    """Per length vector: no aspect pose, or one that breaks the workspace or the clearance,
    or (given the reference label sets) a different set of aspect labels."""
    mech = problem.mechanism
    _, safe, asp = _labels(mech, lengths)
    with np.errstate(invalid="ignore"):
        ok = mech.in_workspace(safe)
    if problem.workpiece is not None and problem.clearance > 0:
        d = problem.workpiece.clearance(mech.tool_xy(safe))
        ok &= d >= problem.clearance
    bad = ~asp.any(axis=1) | np.any(asp & ~ok, axis=1)
    if labels_ref is not None:
        bits = (asp * (1 << np.arange(asp.shape[1]))).sum(axis=1)
        bad |= bits != labels_ref
    return bad


def fuzz(problem, n: int, rng: np.random.Generator) -> tuple[int, int]:
    """(violations, vectors) for ``n`` random joint vectors in allowed voxels of ``problem``."""
    cells = np.argwhere(problem.free)
    pick = cells[rng.integers(0, len(cells), n)]
    g = problem.grid
    centre = g.lengths(pick)
    lo, hi = np.maximum(centre - g.h / 2, g.lmin), np.minimum(centre + g.h / 2, g.lmax)
    pts = lo + rng.random((n, g.m)) * (hi - lo)
    _, _, asp_c = _labels(problem.mechanism, centre)
    ref = (asp_c * (1 << np.arange(asp_c.shape[1]))).sum(axis=1)
    return int(violations(problem, pts, ref).sum()), n


def random_workpiece(rng: np.random.Generator) -> Workpiece:
    """A few random rectangles and discs on the default scene's extent."""
    ext = (-0.65, 0.65, -0.65, 0.65)
    X, Y = np.meshgrid(np.linspace(-0.65, 0.65, 128), np.linspace(-0.65, 0.65, 128), indexing="ij")
    A = np.zeros(X.shape, dtype=bool)
    for _ in range(rng.integers(1, 4)):
        cx, cy = rng.uniform(-0.5, 0.5, 2)
        if rng.random() < 0.5:
            w, h = rng.uniform(0.02, 0.3, 2)
            A |= (np.abs(X - cx) <= w) & (np.abs(Y - cy) <= h)
        else:
            A |= np.hypot(X - cx, Y - cy) <= rng.uniform(0.03, 0.2)
    return Workpiece(A, ext)


# --- the closed form the box test rests on ------------------------------------------------------


def test_jacobian_closed_form():
    """Eq. 7 on every FK solution equals (+-root)(+-phi) 2K sqrt(disc) sqrt(1 - cos^2 phi)."""
    mech = load_problem(DEFAULT, L=8).mechanism
    rng = np.random.default_rng(0)
    lengths = rng.uniform(0.3, 1.3, (3000, 3))
    poses, valid = mech.fk_all(lengths)
    J = mech.jacobian(np.nan_to_num(poses))
    l1, l2, l3 = lengths.T
    P = l1 + l2 + l3
    disc = P * (P - 2 * l1) * (P - 2 * l2) * (P - 2 * l3) / 12
    K = 12 * math.sqrt(3) * mech.theta * mech.r
    for k, sk in enumerate((1, -1)):
        m2 = (lengths**2).sum(1) / 6 + sk * np.sqrt(np.maximum(disc, 0))
        c = (mech.theta**2 + mech.r**2 - m2) / (2 * mech.theta * mech.r)
        for j, sj in enumerate((1, -1)):
            v = valid[:, 2 * k + j]
            formula = sk * sj * 2 * K * np.sqrt(disc[v] * (1 - c[v] ** 2))
            assert v.sum() > 0
            np.testing.assert_allclose(formula, J[v, 2 * k + j], atol=1e-12)


@pytest.mark.parametrize("scene", [DEFAULT, TWO_ROD])
def test_box_test_encloses_samples(scene):
    """A box that passes: every sample inside has exactly the box's labels, aspect*J and the
    clearance at least the proven bounds."""
    prob = load_problem(scene, L=16)
    mech = prob.mechanism
    kind, fp, cmin, cmax, on = mechanism_args(mech)
    A, ext, D, pad, R = workpiece_args(prob.workpiece, prob.clearance)
    rng = np.random.default_rng(1)
    passed = 0
    for _ in range(300):
        c = rng.uniform(mech.lmin + 0.05, mech.lmax - 0.05, mech.m)
        w = rng.uniform(0.001, 0.04, mech.m)
        lo, hi = c - w, c + w
        ok, mask, aj, cl = box_test(kind, lo, hi, fp, cmin, cmax, on, A, ext, D, pad, R, True)
        if not ok:
            continue
        passed += 1
        pts = lo + rng.random((400, mech.m)) * (hi - lo)
        _, safe, asp = _labels(mech, pts)
        bits = (asp * (1 << np.arange(asp.shape[1]))).sum(axis=1)
        assert np.all(bits == mask)
        J = mech.aspect * mech.jacobian(safe)
        assert J[asp].min() >= aj
        if R > 0:
            assert prob.workpiece.clearance(mech.tool_xy(safe))[asp].min() >= cl
    assert passed > 30


def test_native_constants_are_numpys():
    """The C kernels' cos and sin of the base angles are numpy's, bit for bit."""
    from framework.certified.kernels import UX, UY, native_constants

    ux, uy = native_constants()
    assert ux.tobytes() == UX.tobytes() and uy.tobytes() == UY.tobytes()


def _random_3rpr_case(rng, L: int):
    from framework.grid import JointGrid, build_free
    from framework.mechanisms import Planar3RPR

    lo = rng.uniform(-120, 60)
    mech = Planar3RPR(theta=rng.uniform(0.8, 1.2), r=rng.uniform(0.3, 0.5), jmin=rng.uniform(0.1, 0.6),
                      aspect=int(rng.choice([-1, 1])), phi_range=(lo, lo + rng.uniform(40, 120)))
    wp, cl = random_workpiece(rng), float(rng.uniform(0.01, 0.05))
    grid = JointGrid(3, mech.lmin, mech.lmax, L)
    free, _ = build_free(mech, grid, wp, cl)
    return mech, grid, wp, cl, free


def test_certify_grid_threads_tiles_and_voxel_ok_agree():
    """On random scenes: the driver's B is the same on 1 and 2 threads, and with tile = 1 it
    keeps exactly the grid-allowed cells whose voxel passes ``voxel_ok``."""
    from framework.certified.kernels import certify_grid, voxel_ok

    rng = np.random.default_rng(5)
    for _ in range(2):
        mech, grid, wp, cl, free = _random_3rpr_case(rng, 12)
        kind, fp, cmin, cmax, on = mechanism_args(mech)
        wargs = workpiece_args(wp, cl)
        flat = free.reshape(-1).view(np.uint8)
        args = (flat, 3, grid.L, grid.lmin, grid.lmax, kind, fp, cmin, cmax, on, *wargs)
        one, t1 = certify_grid(*args, 8, 1, threads=1)
        two, t2 = certify_grid(*args, 8, 1, threads=2)
        assert np.array_equal(one, two) and t1 == t2 and one.sum() > 0
        cells, tests = certify_grid(*args, 1, 1)
        assert tests == int(free.sum())  # tile 1: one test per grid-allowed cell
        want = np.zeros_like(cells)
        for f in np.flatnonzero(free):
            c = np.array(np.unravel_index(f, grid.shape), dtype=float)
            at = grid.lmin + c / grid.L * (grid.lmax - grid.lmin)  # the driver's voxel, op by op
            lo = np.maximum(at - 0.5 * grid.h, grid.lmin)
            hi = np.minimum(at + 0.5 * grid.h, grid.lmax)
            want[f] = voxel_ok(kind, lo, hi, 1, fp, cmin, cmax, on, *wargs)
        assert np.array_equal(cells, want)
        assert not np.any(one & ~flat)


def test_kernels_reject_bad_arguments():
    from framework.certified.kernels import certify_grid, path_pieces

    prob = load_problem(DEFAULT, L=8)
    kind, fp, cmin, cmax, on = mechanism_args(prob.mechanism)
    wargs = workpiece_args(prob.workpiece, prob.clearance)
    flat = prob.free.reshape(-1).view(np.uint8)
    with pytest.raises(ValueError, match="power of two"):
        certify_grid(flat, 3, 8, 0.3, 1.3, kind, fp, cmin, cmax, on, *wargs, 3, 1)
    with pytest.raises(ValueError, match="cells"):
        certify_grid(flat[:-1], 3, 8, 0.3, 1.3, kind, fp, cmin, cmax, on, *wargs, 4, 1)
    with pytest.raises(ValueError, match="piece"):
        path_pieces(kind, np.full((2, 3), 0.8), 0.3, 1.3, 0.0, 1, fp, cmin, cmax, on, *wargs)


# --- certified B ---------------------------------------------------------------------------------


@pytest.mark.parametrize("scene", [DEFAULT, NARROW, TWO_ROD])
def test_certified_within_sampled_within_grid(scene):
    """Certified cells are a subset of the sampled voxel test's, which are a subset of B's."""
    grid_p = load_problem(scene, L=16)
    cert = _certified(scene, 16)
    samp = sampled_voxel_free(grid_p.mechanism, grid_p.grid, grid_p.workpiece, grid_p.clearance, grid_p.free, n=5)
    assert not np.any(cert.free & ~samp)
    assert not np.any(samp & ~grid_p.free)
    assert cert.free.sum() >= 0.8 * samp.sum() > 0


@pytest.mark.parametrize("scene", [DEFAULT, NARROW, TWO_ROD])
def test_fuzz_certified_default(scene):
    rng = np.random.default_rng(7)
    bad, n = fuzz(_certified(scene, 24), 30_000, rng)
    assert n == 30_000 and bad == 0


def test_fuzz_grid_mode_finds_violations():
    """The same fuzz on the paper's B does find vectors that break R or jmin (so it can fail)."""
    bad, _ = fuzz(load_problem(DEFAULT, L=24), 30_000, np.random.default_rng(7))
    assert bad > 0


def _random_scene_problem(rng, L: int):
    from framework.grid import build_grid
    from framework.space import Space

    prob = load_problem(DEFAULT, L=L)
    wp = random_workpiece(rng)
    gr = build_grid(prob.mechanism, L, wp, 0.03, safety="certified", use_cache=False)
    return Space(prob.mechanism, gr.grid, gr.free, wp, 0.03, gr)


def test_fuzz_random_workpieces_default():
    rng = np.random.default_rng(11)
    for _ in range(4):
        sp = _random_scene_problem(rng, 16)
        bad, _ = fuzz(sp, 5_000, rng)
        assert bad == 0


@pytest.mark.slow
def test_fuzz_million():
    """>= 10^6 vectors: default, narrow, two-rod at L = 64 and 20 random workpieces at L = 32."""
    rng = np.random.default_rng(2026)
    total = 0
    for scene in (DEFAULT, NARROW, TWO_ROD):
        bad, n = fuzz(_certified(scene, 64), 200_000, rng)
        assert bad == 0
        total += n
    for _ in range(20):
        bad, n = fuzz(_random_scene_problem(rng, 32), 20_000, rng)
        assert bad == 0
        total += n
    assert total >= 1_000_000


@pytest.mark.slow
@pytest.mark.parametrize("scene", [DEFAULT, NARROW])
def test_tightness_against_sampled_at_64(scene):
    """At L = 64: subset of the 9-per-axis sampled test, >= 97 % of its cells, bound within
    one grid step of its bound."""
    grid_p = load_problem(scene, L=64)
    cert = _certified(scene, 64)
    samp = sampled_voxel_free(grid_p.mechanism, grid_p.grid, grid_p.workpiece, grid_p.clearance, grid_p.free, n=9)
    assert not np.any(cert.free & ~samp)
    assert cert.free.sum() >= 0.97 * samp.sum()
    d_samp = int(distance_field(samp, grid_p.goal)[grid_p.start])
    assert d_samp > 0 and cert.bound_steps is not None
    assert cert.bound_steps <= d_samp + 1


def test_modes_have_different_cache_keys_and_grid_is_unchanged():
    g1 = load_problem(DEFAULT, L=16)
    c1 = _certified(DEFAULT, 16)
    assert g1.grid_result.key != c1.grid_result.key
    assert g1.grid_result.safety == "grid" and c1.grid_result.safety == "certified"
    assert c1.grid_result.stats()["grid_allowed"] == int(g1.free.sum())
    c2 = _certified(DEFAULT, 16)  # from the cache
    assert c2.grid_result.cached and np.array_equal(c1.free, c2.free)
    assert c2.grid_result.stats()["grid_allowed"] == int(g1.free.sum())


def test_joint_space_shapes_against_voxels():
    """A cell is kept only if no point of its voxel lies in a forbidden shape."""
    grid_p = load_problem(TWO_LINK, L=40)
    cert = _certified(TWO_LINK, 40)
    assert not np.any(cert.free & ~grid_p.free)
    from framework.workpiece import shapes_mask

    shapes = grid_p.spec.forbidden.shapes
    cells = np.argwhere(cert.free)
    g = grid_p.grid
    t = np.linspace(-0.5, 0.5, 7)
    off = np.stack(np.meshgrid(t, t, indexing="ij"), -1).reshape(-1, 2) * g.h
    pts = np.clip(g.lengths(cells)[:, None, :] + off, g.lmin, g.lmax).reshape(-1, 2)
    assert not shapes_mask(shapes, pts, "forbidden.shapes").any()
    # and the cells it drops touch a shape
    dropped = np.argwhere(grid_p.free & ~cert.free)
    assert len(dropped) > 0
    pts = np.clip(g.lengths(dropped)[:, None, :] + off, g.lmin, g.lmax)
    touch = shapes_mask(shapes, pts.reshape(-1, 2), "x").reshape(len(dropped), -1).any(axis=1)
    assert touch.mean() > 0.5


# --- bad input and unreachable ------------------------------------------------------------------


def test_unknown_safety_value(tmp_path):
    text = DEFAULT.read_text().replace("clearance: 0.03", "clearance: 0.03\nsafety: certifed")
    scene = tmp_path / "bad.yaml"
    scene.write_text(text)
    with pytest.raises(TripodError, match="did you mean 'certified'"):
        load_scene(scene)
    out = tmp_path / "B.npz"
    res = subprocess.run([sys.executable, "-m", "framework.cli", "grid", str(scene), "--out", str(out)],
                         capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 2 and "did you mean 'certified'" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and not out.exists()


def test_certified_disconnection_names_the_cause():
    grid_p = load_problem(NARROW, L=32)
    assert grid_p.reachable
    cert = _certified(NARROW, 32)
    assert not cert.reachable
    msg = cert.unreachable_reason()
    assert "cannot be reached" in msg and "certification" in msg and "safety: certified" in msg
    with pytest.raises(TripodError, match="certification"):
        cert.require_reachable()


# --- the path verdict ----------------------------------------------------------------------------


def test_verdict_bounds_the_dense_samples():
    """On grid-mode paths: the proven margins are below the measured ones, and a path the
    verdict certifies has no violation at 1/20 cell."""
    from framework.certified.verdict import certified_path_verdict
    from seeders.wave import descend

    prob = load_problem(DEFAULT, L=32)
    rng = np.random.default_rng(3)
    for _ in range(5):
        idx = descend(prob, rng)
        traj = prob.trajectory(idx)
        v = certified_path_verdict(prob, traj.lengths)
        dense = prob.space.continuous_check(traj.lengths, per_cell=20)
        assert v["certified_min_jacobian"] <= dense["min_jacobian"]
        assert v["certified_min_clearance"] <= dense["min_clearance"]
        if v["certified_safe"]:
            assert dense["min_clearance"] >= prob.clearance and dense["min_jacobian"] >= prob.mechanism.jmin


def test_verdict_rejects_a_path_through_the_workpiece_and_off_grid_paths():
    from framework.certified.verdict import certified_path_verdict

    prob = load_problem(DEFAULT, L=32)
    straight = np.stack([prob.start_lengths, prob.goal_lengths])
    v = certified_path_verdict(prob, straight)
    assert not v["certified_safe"] and v["certified_min_clearance"] < prob.clearance
    cert = _certified(DEFAULT, 32)
    idx = cert.trajectory(np.array([cert.start]))  # one point
    assert certified_path_verdict(cert, idx.lengths)["certified_safe"]


SEEDERS = ["wave", "genetic:population=12:generations=8", "swarm:particles=8:iterations=8", "decomposition"]


@pytest.mark.parametrize("seeder", SEEDERS)
def test_certified_mode_trajectories_have_no_violation(seeder):
    """Every trajectory seeders and refiners return in certified mode: 0 violations in dense
    samples at 1/20 of a cell, and the verdict certifies it."""
    from framework.pipeline import plan

    prob = _certified(DEFAULT, 24)
    res = plan(prob, seeder, ["discrete_local"], 3, np.random.default_rng(0))
    done = [t for t, r in zip(res.trajectories, res.rows, strict=True) if t is not None and r["status"] == "ok"]
    assert done
    for traj in done:
        dense = prob.space.continuous_check(traj.lengths, per_cell=20)
        assert dense["min_clearance"] >= prob.clearance
        assert dense["min_jacobian"] >= prob.mechanism.jmin
        assert prob.evaluate(traj)["certified_safe"]


def test_summary_counts_segment_safe_rows_not_certified():
    import pandas as pd

    from framework.experiment.summary import summarise

    df = pd.DataFrame({
        "seeder": ["a"] * 4, "pipeline": ["p"] * 4, "status": ["ok"] * 3 + ["unsafe"],
        "objective": [1.0] * 4, "gap": [0.0] * 4, "euclidean_length": [1.0] * 4, "reversals": [0] * 4,
        "segment_safe": [True, True, True, False], "certified_safe": [True, False, False, False],
    })
    assert int(summarise(df)["segment_safe_not_certified"].iloc[0]) == 2


def test_verdict_on_the_grid_faces():
    """Cells on the faces l = lmin / lmax: the rod limits hold (the path's ends are inside),
    so a certified cell's point is certified there too."""
    from framework.certified.verdict import certified_path_verdict

    cert = _certified(DEFAULT, 24)
    cells = np.argwhere(cert.free)
    face = cells[(cells == cert.grid.L).any(axis=1) | (cells == 0).any(axis=1)]
    assert len(face) > 0
    for c in face[:: max(1, len(face) // 10)]:
        pts = cert.grid.lengths(np.stack([c, c]))
        assert certified_path_verdict(cert, pts)["certified_safe"]
    outside = cert.grid.lengths(np.stack([face[0], face[0]])) + np.array([1e-3, 0.0, 0.0])[: cert.m]
    outside[:, 0] = cert.grid.lmax + 1e-3
    assert not certified_path_verdict(cert, outside)["certified_safe"]


def test_segment_safe_on_certified_b_is_certified():
    """A blended path on the narrow scene's certified B: every segment lies in certified
    voxels, so B's own proof makes it certified_safe (docs/certified.md), whatever the
    piecewise box test can prove; outside the grid's box that rule proves nothing."""
    from framework.certified.verdict import _safe_on_certified_b, certified_path_verdict
    from framework.pipeline import plan

    p = load_problem(ROOT / "experiments/scenes/narrow.yaml", L=64,
                     overrides={"safety": "certified", "drives": {"vmax": 0.05, "amax": 0.1}})
    res = plan(p, "wave", [["blend"]], n=1, rng=0)
    traj = res.trajectories[0]
    assert res.rows[0]["refine_status"] == "blend=ok" and res.rows[0]["segment_safe"]
    assert _safe_on_certified_b(p.space, traj.lengths)
    assert certified_path_verdict(p, traj.lengths)["certified_safe"] and res.rows[0]["certified_safe"]
    assert res.rows[0]["min_clearance"] >= p.clearance  # and the dense samples agree
    shifted = traj.lengths.copy()
    shifted[:, 0] = p.grid.lmax + 1e-3
    assert not _safe_on_certified_b(p.space, shifted)
    grid_mode = load_problem(ROOT / "experiments/scenes/narrow.yaml", L=64)
    assert not _safe_on_certified_b(grid_mode.space, traj.lengths)  # only a certified B proves it
