"""gcs_corridor under drive limits: the IPOPT time search, the input's floor, the grid's box and
crossings between cells that share only an edge or a corner (docs/gcs.md)."""

from __future__ import annotations

import numpy as np
import pytest

from framework.base.registry import REFINERS, SEEDERS
from framework.motion.dynamics import SMOOTH_TOL_STEPS, path_duration
from framework.planning import bezier_corridor as bz
from framework.planning.corridor_cross import (
    CROSS_OFFSET,
    GridBoxes,
    cross_times,
    crossings,
    touching_corridor,
)
from framework.planning.pipeline import plan
from framework.problem import load_problem
from framework.problem.evaluate import ends_duration_bound
from framework.space.boxes import corridor
from framework.space.safety import path_safety

pytest.importorskip("pydrake")
pytest.importorskip("casadi")


def _two_blocks(n: int = 6) -> np.ndarray:
    """Two square blocks of allowed cells that meet only at the corner (n/2 - 0.5, n/2 - 0.5)."""
    free = np.zeros((n, n), dtype=bool)
    k = n // 2
    free[:k, :k] = free[k:, k:] = True
    return free


def test_touching_corridor_and_a_curve_through_a_corner():
    free = _two_blocks()
    path = np.array([[1.0, 0.5], [2.0, 2.0], [4.0, 4.0], [4.5, 3.0]])  # (2, 2) -> (4, 4) passes the corner
    pt_ok, seg_ok = path_safety(free, path)
    assert pt_ok.all() and seg_ok.all()
    assert corridor(free, path)[0] is None
    boxes, why = touching_corridor(free, path)
    assert why == "" and isinstance(boxes, GridBoxes) and len(boxes) == 2
    seq = [0, 0, 1, 1]
    cross = crossings(boxes, seq)
    assert sorted(cross.tolist()) == [[1, 0, 1], [1, 1, 1]]  # after piece 1, up in both directions
    v, a = 2.0, 4.0
    cor = bz.Corridor(boxes, seq, path[0], path[-1], 3, 1e-6, cross, 0.05 * v)
    from framework.planning.bezier_nlp import ipopt_times

    scale, start = bz.bisect(cor, np.full(4, 1.0), v, a, 1e-3, [0])
    assert start is not None
    guess, note = ipopt_times(cor, v, a, (start, scale * np.full(4, 1.0)))
    assert guess is not None and guess.sum() < 4 * scale, note
    s, ctrl = bz.scale_up(cor, guess, v, a, 1e-4, [0])
    ctrl, h = bz.polish(ctrl, s * guess, path[0], path[-1], v, a)
    assert np.allclose(ctrl[1, -1], [2.5, 2.5]) and np.allclose(ctrl[2, 0], [2.5, 2.5])
    t, _ = bz.sample(ctrl, h, 20.0)
    t = cross_times(t, h, lambda tt: bz.evaluate(ctrl, h, tt)[1], cross)
    pos, vel, acc = bz.evaluate(ctrl, h, t)
    pt_ok, seg_ok = path_safety(free, pos)
    assert pt_ok.all() and seg_ok.all()
    # the two samples around the corner keep off both planes, by about the offset
    off = np.abs(pos - 2.5).min(axis=1)
    assert off.min() > 1e-7 and np.sort(off)[:2].max() < 10 * CROSS_OFFSET
    assert np.abs(vel).max() <= v * (1 + 1e-9) and np.abs(acc).max() <= a * (1 + 1e-9)
    # regions end at the grid's box: no control point beyond the first or last cell's centre
    assert ctrl.min() >= 0.0 and ctrl.max() <= 5.0


@pytest.fixture(scope="module")
def narrow_cert():
    return load_problem("experiments/scenes/narrow.yaml", L=64, overrides={"safety": "certified", "drives.amax": 0.5})


def test_narrow_slot_on_certified_B_is_crossed_and_certified(narrow_cert):
    """The certified narrow slot at L = 64 passes between cells that share only an edge: the
    refiner used to give up there; now the row is ok, certified, within the limits, faster
    than the seed path and not below the bound, and the drives rest only at the ends."""
    p = narrow_cert
    for seed in (0, 1):
        res = plan(p, "wave", [["gcs_corridor"]], 1, seed, continuous=True)
        row = res.rows[0]
        assert row["status"] == "ok" and row["refine_status"] == "gcs_corridor=ok", row["refine_status"]
        assert row["certified_safe"] and row["segment_safe"]
        assert row["schedule_v_ratio"] <= 1 + 1e-9 and row["schedule_a_ratio"] <= 1 + 1e-9
        assert row["duration_bound"] <= row["duration_dynamic"] < row["seed_objective"]
        traj = res.trajectories[0]
        (piece,) = traj.motion.pieces
        t = np.linspace(0.0, piece.duration, 4001)[1:-1]
        speed = np.abs(piece.at(t)[1]).max(axis=1)
        assert speed.min() > 0  # no stop inside the motion
        lmin, lmax = p.grid.lmin, p.grid.lmax
        assert traj.lengths.min() >= lmin - 1e-12 and traj.lengths.max() <= lmax + 1e-12


def test_input_floor_is_below_the_input_duration():
    """The floor that spares timing the input (rest at every sharp corner, each rest-to-rest
    piece at least its largest drive's rest-to-rest time) is below ``path_duration`` on
    grid paths and on smooth ones, on varied scenes and limits."""
    from optimisers.gcs_corridor import _input_duration

    for scene, L, amax in (("default", 24, 0.1), ("narrow", 32, 0.5), ("two_rod", 32, 2.0)):
        p = load_problem(f"experiments/scenes/{scene}.yaml", L=L, overrides={"drives.amax": amax})
        for seed in range(2):
            tr = SEEDERS.make("wave")(p, 1, np.random.default_rng(seed)).trajectories[0]
            smooth = REFINERS.make("blend")(p, tr).trajectory
            for traj in (tr, smooth):
                floor = _input_duration(p, traj, p.limits, 0.0, {})
                full = path_duration(traj.lengths, p.limits, smooth_tol=SMOOTH_TOL_STEPS * p.grid.h)
                assert 0 < floor <= full * (1 + 1e-9)
                assert _input_duration(p, traj, p.limits, np.inf, {}) == full


@pytest.mark.parametrize("scene,L,amax", [("default", 24, 0.1), ("two_rod", 32, 0.5)])
def test_ipopt_search_is_no_worse_than_the_convex_one(scene, L, amax):
    """IPOPT's times (default) against the convex search's, on the same corridor: both within
    the limits, above the bound and below the input; IPOPT's at most as long."""
    p = load_problem(f"experiments/scenes/{scene}.yaml", L=L, overrides={"drives.amax": amax})
    tr = SEEDERS.make("wave")(p, 1, np.random.default_rng(1)).trajectories[0]
    out = {}
    for search in ("ipopt", "descent"):
        res = REFINERS.make("gcs_corridor", time_search=search)(p, tr)
        assert res.status == "ok", res.message
        curve = res.info["curve"]
        df = bz.schedule(curve["control_points"], curve["piece_times"], rate=200.0)
        assert np.abs(df.filter(regex=r"^v\d").to_numpy()).max() <= p.limits.vmax * (1 + 1e-9)
        assert np.abs(df.filter(regex=r"^a\d").to_numpy()).max() <= amax * (1 + 1e-9)
        T = res.info["duration_dynamic"]
        assert ends_duration_bound(p, res.trajectory.lengths) <= T
        out[search] = T
    assert out["ipopt"] <= out["descent"] * (1 + 1e-6)
