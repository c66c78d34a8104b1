"""The seeder ``clear`` (seeders/clear.py) and the refiner ``fir`` on the paths it is given
(optimisers/fir/): one path per wall weight, deterministic; fir follows its input, is
never slower than it and stays safe, on random 2-D scenes and the tripod."""

from __future__ import annotations

import heapq

import numpy as np
import pytest

from framework.base.errors import TripodError
from framework.base.registry import REFINERS, SEEDERS
from framework.motion.dynamics import duration_for, schedule_for
from framework.motion.sampling import schedule_limits_ratio
from framework.motion.trajectory import Trajectory
from framework.planning.pipeline import plan
from framework.problem import Problem, build_problem, load_problem
from framework.problem.scene import parse_scene
from framework.space.wavefront import neighbour_steps
from seeders.clear import clear_lengths, clear_path, wall_margin
from seeders.wave import descend

from .conftest import DEFAULT


def _scene(seed: int) -> Problem:
    """A random 2-D joint space (side 16): 2-4 rectangular blocks, random L and drive limits."""
    rng = np.random.default_rng(seed)
    while True:
        rects = []
        for _ in range(int(rng.integers(2, 5))):
            x, y = rng.uniform(3.0, 11.0, 2)
            w, h = rng.uniform(1.0, 4.0, 2)
            rects.append({"rect": [float(x), float(x + w), float(y), float(y + h)]})
        L = int(rng.integers(24, 41))
        spec = parse_scene({
            "name": f"random{seed}", "mechanism": {"kind": "joint_space", "m": 2, "lmin": 0.0, "lmax": 16.0},
            "forbidden": {"shapes": rects}, "grid": {"L": L}, "start": {"lengths": [1.0, 1.5]},
            "goal": {"lengths": [15.0, 14.5]}, "alpha": 0.001,
            "drives": {"vmax": 1.0, "amax": float(rng.uniform(0.5, 4.0))},
        })
        p = build_problem(spec, ".", L=L, use_cache=False)
        if p.reachable:
            return p


def _rows(p: Problem, seeder, n: int = 1, rng: int = 0) -> list[dict]:
    return plan(p, seeder, [[], ["fir"]], n=n, rng=rng, continuous=False).rows


def _reference_cost(p: Problem, weight: float, depth: int) -> float:
    """Plain Dijkstra over the cells with the penalised step cost of ``clear_path``."""
    pen = weight * np.maximum(0.0, depth - wall_margin(p.free)[1:-1, 1:-1].astype(float)) ** 2
    steps = [tuple(int(x) for x in s) for s in neighbour_steps(p.m)]
    best = {tuple(p.start): 0.0}
    heap = [(0.0, tuple(p.start))]
    while heap:
        g, c = heapq.heappop(heap)
        if c == tuple(p.goal):
            return g
        if g > best[c]:
            continue
        for s in steps:
            n = (c[0] + s[0], c[1] + s[1])
            if 0 <= n[0] < p.free.shape[0] and 0 <= n[1] < p.free.shape[1] and p.free[n]:
                g2 = g + 1.0 + pen[n]
                if g2 < best.get(n, np.inf):
                    best[n] = g2
                    heapq.heappush(heap, (g2, n))
    return np.inf


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_clear_path_is_the_penalised_shortest_path(seed):
    p = _scene(seed)
    pen = np.maximum(0.0, 3 - wall_margin(p.free)[1:-1, 1:-1].astype(float)) ** 2
    for w in (0.0, 0.05, 0.25, 2.0):
        path = clear_path(p, w, 3)
        assert tuple(path[0]) == p.start and tuple(path[-1]) == p.goal
        assert np.abs(np.diff(path, axis=0)).max() == 1 and p.free[tuple(path.T)].all()
        cost = len(path) - 1 + w * pen[tuple(path[1:].T)].sum()
        assert cost == pytest.approx(_reference_cost(p, w, 3), rel=1e-9)
    assert len(clear_path(p, 0.0, 3)) - 1 == p.bound_steps


@pytest.mark.parametrize("seed", [3, 4])
def test_clear_one_safe_path_per_weight_deterministic(seed):
    p = _scene(seed)
    weights = (0.0, 0.05, 0.25, 1.0)
    seeder = SEEDERS.make("clear", wall_weights=list(weights))
    res = seeder(p, 4, np.random.default_rng(0))
    assert len(res.trajectories) == 4 and not res.reason and res.info["wall_weights"] == list(weights)
    for w, t in zip(weights, res.trajectories, strict=True):
        ev = p.evaluate(t, continuous=False)
        assert ev["segment_safe"] and ev["endpoints_match"] and not t.on_grid
        assert np.array_equal(t.lengths, clear_lengths(p, w, 3))
    other = seeder(p, 4, np.random.default_rng(99))  # the seed is not used
    assert all(np.array_equal(a.lengths, b.lengths) for a, b in zip(res.trajectories, other.trajectories, strict=True))
    two = seeder(p, 2, np.random.default_rng(0))
    assert [t.lengths.tobytes() for t in two.trajectories] == [t.lengths.tobytes() for t in res.trajectories[:2]]
    more = seeder(p, 6, np.random.default_rng(0))
    assert len(more.trajectories) == 4 and "4 weights for 6" in more.reason


def test_clear_bad_params():
    for bad in ({"wall_weights": []}, {"wall_weights": [-1.0]}, {"wall_depth": -1}, {"relax_passes": "x"}):
        with pytest.raises(TripodError):
            SEEDERS.make("clear", **bad)


def _around(p: Problem, y: float) -> Trajectory:
    """C0 -> over (or under) the block at height ``y`` -> CK, in lengths."""
    V = np.array([p.grid.lengths(np.array(p.start)), [4.5, y], [11.5, y], p.grid.lengths(np.array(p.goal))])
    return Trajectory(V)


def test_fir_follows_its_input_around_either_side():
    """One block between C0 and CK: the input passing over it and the one passing under it
    give two outputs, each on its input's side, never slower than it, safe."""
    spec = parse_scene({
        "name": "one_block", "mechanism": {"kind": "joint_space", "m": 2, "lmin": 0.0, "lmax": 16.0},
        "forbidden": {"shapes": [{"rect": [6.0, 10.0, 4.0, 12.0]}]}, "grid": {"L": 32},
        "start": {"lengths": [1.0, 8.0]}, "goal": {"lengths": [15.0, 8.0]}, "alpha": 0.001,
        "drives": {"vmax": 1.0, "amax": 1.5},
    })
    p = build_problem(spec, ".", L=32, use_cache=False)
    fir = REFINERS.make("fir")
    mids = []
    for y, side in ((14.0, 1), (2.0, -1)):
        src = _around(p, y)
        assert p.evaluate(src, continuous=False)["segment_safe"]
        res = fir(p, src)
        assert res.status == "ok", res.message
        ev = p.evaluate(res.trajectory, continuous=False)
        assert ev["segment_safe"] and ev["endpoints_match"]
        assert ev["duration_dynamic"] < duration_for(p, src)
        pts = res.trajectory.lengths
        mid = pts[(pts[:, 0] >= 6.0) & (pts[:, 0] <= 10.0)]
        assert len(mid) and (side * (mid[:, 1] - 8.0) > 4.0).all()  # past the block on its side
        mids.append(ev["duration_dynamic"])
    assert mids[0] == pytest.approx(mids[1], rel=1e-9)  # mirror images: the same duration


@pytest.mark.parametrize("seed", [5, 6, 7])
def test_fir_never_slower_than_its_input_and_safe(seed):
    p = _scene(seed)
    lim = p.limits
    outs = []
    for seeder in ("wave", "clear"):
        rows = _rows(p, seeder, n=2, rng=seed)
        raw, fir = rows[0::2], rows[1::2]  # per trajectory: none, fir
        res = plan(p, seeder, ["fir"], n=2, rng=seed, continuous=False)
        for r0, r1, traj in zip(raw, fir, res.trajectories, strict=True):
            assert r1["segment_safe"] and r1["endpoints_match"]
            assert r1["duration_dynamic"] <= r0["duration_dynamic"] * (1 + 1e-12)
            assert r1["duration_dynamic"] >= r1["duration_bound"] * (1 - 1e-9)
            if traj.motion is not None:
                ratio = schedule_limits_ratio(schedule_for(p, traj, 200.0), lim)
                assert ratio["v"] <= 1 + 1e-9 and ratio["a"] <= 1 + 1e-9
            outs.append(traj.lengths.tobytes())
    assert len(set(outs)) > 1  # different inputs, different motions (even where both reach the bound)


@pytest.fixture(scope="module")
def tripod() -> Problem:
    return load_problem(DEFAULT, L=32, overrides={"drives.amax": 0.5})


def test_wave_and_clear_inputs_give_their_own_fir_durations(tripod):
    """The tripod: fir after two wave descents and after the clear paths times each input;
    the durations differ between inputs, and the best clear row is the fastest of its rows."""
    wave = plan(tripod, "wave", [["fir"]], n=2, rng=1, continuous=False)
    clear = plan(tripod, "clear", [["fir"]], n=3, rng=1, continuous=False)
    dw = [r["duration_dynamic"] for r in wave.rows]
    dc = [r["duration_dynamic"] for r in clear.rows]
    assert all(r["status"] == "ok" for r in wave.rows + clear.rows)
    assert not np.array_equal(wave.trajectories[0].lengths, wave.trajectories[1].lengths)
    assert len(set(np.round(dw + dc, 9))) >= 3
    assert clear.best()[0]["duration_dynamic"] == min(dc)
    assert all(r["duration_dynamic"] >= r["duration_bound"] * (1 - 1e-9) for r in clear.rows)


def test_fir_of_a_wave_staircase_stays_near_it(tripod):
    """The output samples stay within a few cells of the input polyline (it is the input's
    path that is timed, not another one)."""
    src = tripod.trajectory(descend(tripod, np.random.default_rng(2)))
    res = REFINERS.make("fir")(tripod, src)
    assert res.status == "ok", res.message
    fine = np.vstack([a + np.linspace(0, 1, 9)[:, None] * (b - a) for a, b in zip(src.lengths[:-1], src.lengths[1:],
                                                                                    strict=True)])
    d = np.abs(res.trajectory.lengths[:, None, :] - fine[None]).max(axis=2).min(axis=1)
    lim = tripod.limits
    assert d.max() <= lim.vmax**2 / lim.amax + 2 * tripod.grid.h
