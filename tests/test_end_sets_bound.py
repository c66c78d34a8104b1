"""The end-set term of the exact-ends bound (docs/dynamics.md, Theorem 3;
framework/problem/bounds.py): exact by hand, never above the straight line on an open grid,
never above a safe fine-grid path around obstacles, and below random safe paths and the
minimum-time OCP on random 3-RPR scenes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from framework.problem import build_problem
from framework.problem.bounds import (
    end_cells,
    end_set_term,
    exact_ends_duration_bound,
    exact_ends_length_bound,
)
from framework.problem.endpoints import attach_endpoints, requested_lengths
from framework.problem.evaluate import ends_bounds, ends_duration_bound
from framework.problem.scene import parse_scene
from framework.space.wavefront import distance_field
from seeders.wave import descend
from tests.random_scenes import random_scene, with_ends


def _sets(free: np.ndarray, xs, xg) -> tuple[float, float]:
    """(end-set term, basic term d - e_s - e_g), index units, the cells the nearest ones."""
    c0, ck = tuple(np.rint(xs).astype(int)), tuple(np.rint(xg).astype(int))
    f0, fk = distance_field(free, c0), distance_field(free, ck)
    sets = end_set_term(free, 1.0, xs, c0, f0, xg, ck, fk)
    basic = f0[ck] - np.abs(np.subtract(xs, c0)).max() - np.abs(np.subtract(xg, ck)).max()
    return sets, float(basic)


def test_by_hand_an_end_offset_away_from_the_goal():
    """Start 0.4 cells behind its cell, goal on its cell 10 cells ahead, open grid: the basic
    term subtracts the offset (9.6); the end sets recover the true distance 10.4."""
    free = np.ones((21, 11), dtype=bool)
    sets, basic = _sets(free, np.array([4.6, 5.0]), np.array([15.0, 5.0]))
    assert basic == pytest.approx(9.6)
    assert sets == pytest.approx(10.4, abs=1e-8)
    # the nested sets around the start: {C0} below 0.6, then C0 and (4, 5) below 1, ...
    ends = end_cells(free, np.array([4.6, 5.0]))
    assert tuple(ends.cells[0]) == (5, 5) and ends.alone((5, 5)) == pytest.approx(0.6)
    assert list(ends.counts[:3]) == [1, 2, 6]
    np.testing.assert_allclose(ends.thresholds[:3], [0.6, 1.0, 1.4], atol=1e-8)


def test_a_forbidden_neighbour_never_joins_a_set():
    free = np.ones((21, 11), dtype=bool)
    free[4, 5] = False
    ends = end_cells(free, np.array([4.6, 5.0]))
    assert (4, 5) not in {tuple(c) for c in ends.cells}
    assert ends.alone((5, 5)) == pytest.approx(1.0)  # the next allowed cell is 1 away


@pytest.mark.parametrize("m", [2, 3])
def test_open_grid_never_above_the_straight_line(m):
    """On an open grid the shortest safe curve is the straight line; the end-set term never
    exceeds it, and it is often above the basic term."""
    rng = np.random.default_rng(m)
    n = 12 if m == 3 else 24
    free = np.ones((n,) * m, dtype=bool)
    gains = []
    for _ in range(150 if m == 2 else 40):
        xs, xg = rng.uniform(0, n - 1, m), rng.uniform(0, n - 1, m)
        sets, basic = _sets(free, xs, xg)
        assert sets <= np.abs(xg - xs).max() + 1e-9
        gains.append(sets - basic)
    assert np.mean(np.array(gains) > 0.05) > 0.2


def _fine_path_length(free: np.ndarray, xs, xg, k: int) -> float:
    """Chebyshev length of a safe curve from ``xs`` to ``xg`` (index units): straight into the
    fine cell (1/k of a cell) that holds each end, and a shortest 8-neighbour walk between
    them on the k-times finer copy of ``free``. Every fine step lies in the closed voxels of
    allowed cells, so this is above the shortest safe curve."""
    fine = np.kron(free, np.ones((k, k), dtype=bool))

    def cell(x):
        c = np.rint(x).astype(int)
        f = np.floor((x + 0.5) * k).astype(int)
        return np.clip(f, c * k, c * k + k - 1)  # a fine cell of x's own (allowed) cell

    fs, fg = cell(xs), cell(xg)
    d = distance_field(fine, tuple(fg))[tuple(fs)]
    cs, cg = (fs + 0.5) / k - 0.5, (fg + 0.5) / k - 0.5  # the fine cells' centres
    return float(np.abs(xs - cs).max() + d / k + np.abs(xg - cg).max())


def test_never_above_a_safe_fine_grid_path_around_obstacles():
    rng = np.random.default_rng(7)
    checked = beat = 0
    for _ in range(30):
        free = np.ones((18, 18), dtype=bool)
        for _ in range(3):
            x, y, w, h = rng.integers(2, 15), rng.integers(2, 15), rng.integers(1, 4), rng.integers(1, 8)
            free[x:x + w, y:y + h] = False
        cells = np.argwhere(free)
        for _ in range(6):
            c0, ck = cells[rng.integers(len(cells))], cells[rng.integers(len(cells))]
            xs, xg = c0 + rng.uniform(-0.49, 0.49, 2), ck + rng.uniform(-0.49, 0.49, 2)
            if distance_field(free, tuple(ck))[tuple(c0)] < 2:
                continue
            sets, basic = _sets(free, xs, xg)
            assert sets <= _fine_path_length(free, xs, xg, 8) + 1e-9
            checked += 1
            beat += sets > max(basic, np.abs(xg - xs).max()) + 0.05
    assert checked > 100 and beat > 5


def test_exact_ends_length_bound_takes_the_largest_term():
    rs, c0, rg, ck = np.array([0.0, 0.0]), np.array([0.1, 0.0]), np.array([3.0, 0.0]), np.array([3.0, 0.0])
    assert exact_ends_length_bound(10, 0.5, rs, c0, rg, ck) == pytest.approx(4.9)
    assert exact_ends_length_bound(10, 0.5, rs, c0, rg, ck, sets=5.2) == pytest.approx(5.2)
    assert math.isnan(exact_ends_length_bound(-1, 0.5, rs, c0, rg, ck, sets=5.2))


def _safe(p, idx: np.ndarray) -> bool:
    pt, seg = p.space.path_safety(idx)
    return bool(pt.all() and seg.all())


def _random_safe_paths(p, rng, n: int) -> list[np.ndarray]:
    """Random safe paths between the requested lengths (index units): a random shortest grid
    path with the exact ends, then random shortcuts and sideways moves that keep it safe."""
    out = []
    for _ in range(n):
        path = attach_endpoints(p, p.trajectory(descend(p, rng))).lengths
        idx = p.grid.index(path)
        for _ in range(3 * len(idx)):
            i = int(rng.integers(1, len(idx) - 1)) if len(idx) > 2 else None
            if i is None:
                break
            if rng.random() < 0.5:
                trial = np.delete(idx, i, axis=0)
            else:
                trial = idx.copy()
                trial[i] += rng.uniform(-0.45, 0.45, idx.shape[1])
            if _safe(p, trial):
                idx = trial
        out.append(idx)
    return out


@pytest.mark.parametrize("seed", [3, 5])
def test_below_random_safe_paths_on_random_scenes(seed):
    rng = np.random.default_rng(seed)
    scene = None
    while scene is None:
        base = random_scene(rng)
        base["grid"] = {"L": 40}
        scene = with_ends(rng, base)
    p = build_problem(parse_scene(scene), use_cache=False)
    rs, rg = requested_lengths(p)
    bound, _ = ends_bounds(p, np.stack([rs, rg]))
    basic = exact_ends_length_bound(p.bound_steps, p.grid.h, rs, p.start_lengths, rg, p.goal_lengths)
    assert bound >= basic
    for idx in _random_safe_paths(p, rng, 6):
        assert _safe(p, idx)
        L = p.grid.lengths(idx)
        assert np.allclose(L[[0, -1]], [rs, rg])
        assert np.abs(np.diff(L, axis=0)).max(axis=1).sum() >= bound * (1 - 1e-12)
    assert ends_duration_bound(p, np.stack([rs, rg])) > 0


def test_program_move_bounds_take_the_end_sets_pair_by_pair(tmp_path):
    """The programs' vectorised move bounds equal Theorem 3 computed for each pair on its own,
    and are never below the basic exact-ends bound."""
    from framework.program.costs import move_costs
    from framework.program.spec import load_job
    from tests.program_jobs import random_job, write_job

    job = load_job(write_job(random_job(np.random.default_rng(4), 6, L=24), tmp_path / "job.yaml"))
    costs = move_costs(job)
    grid, free = job.space.grid, job.space.free
    raised = 0
    for p, a in enumerate(costs.targets):
        for q, b in enumerate(costs.targets):
            steps = costs.fields[b.cell][a.cell]
            ca, cb = grid.lengths(np.array(a.cell)), grid.lengths(np.array(b.cell))
            sets = -math.inf if a.cell == b.cell else end_set_term(
                free, grid.h, grid.index(a.lengths), a.cell, costs.fields[a.cell],
                grid.index(b.lengths), b.cell, costs.fields[b.cell])
            want = exact_ends_duration_bound(steps, grid.h, a.lengths, ca, b.lengths, cb, job.limits, sets)
            basic = exact_ends_duration_bound(steps, grid.h, a.lengths, ca, b.lengths, cb, job.limits)
            assert costs.bound[p, q] == pytest.approx(want, rel=1e-12, nan_ok=True)
            assert not costs.bound[p, q] < basic
            raised += bool(costs.bound[p, q] > basic * (1 + 1e-6))
    assert raised > 0


def test_an_end_outside_the_grid_or_not_finite_has_no_sets():
    free = np.ones((6, 6), dtype=bool)
    for x in ([np.nan, 2.0], [20.0, 2.0], [-4.0, -4.0]):
        assert end_cells(free, np.array(x)).counts.size == 0
