"""``fir``'s checks of its samples decided by the distance transform's bounds
(optimisers/fir/checks.py): the same decisions as the exact clearance against every boundary
pixel (``Space.sample_margins``), and the same floor as ``Space.continuous_check``, on
scenes with other mechanisms, obstacles and resolutions."""

from __future__ import annotations

import numpy as np
import pytest

from framework.base.registry import SEEDERS
from framework.problem import load_problem
from optimisers.fir.checks import clearance_at_least, clearance_capped, margins_ok, path_floor

from .conftest import SCENES


@pytest.mark.parametrize(("scene", "L"), [("narrow.yaml", 32), ("two_rod.yaml", 24), ("default.yaml", 40)])
def test_margins_decide_as_the_exact_clearance(scene, L):
    """Random lengths and lengths near free cells, with the scene's margins and with lower
    ones: ``margins_ok`` is ``sample_margins`` compared with the floor, point by point."""
    p = load_problem(SCENES / scene, L=L)
    if not p.mechanism.has_fk:
        pytest.skip("no forward kinematics")
    rng = np.random.default_rng(L)
    m = p.mechanism
    free = np.argwhere(p.free)
    pts_dim = p.grid.lengths(free[:1]).shape[1]
    pts = np.vstack([rng.uniform(m.lmin, m.lmax, (3000, pts_dim)),
                     p.grid.lengths(free[rng.integers(0, len(free), 3000)]) + rng.normal(0, p.grid.h, (3000, pts_dim))])
    clr, jac = p.space.sample_margins(pts)
    for floor in [(p.clearance, m.jmin), (0.6 * p.clearance, 0.5 * m.jmin), (2.0 * p.clearance, m.jmin)]:
        want = (clr >= floor[0]) & (jac >= floor[1])
        assert np.array_equal(margins_ok(p.space, pts, floor), want)
        assert 0 < want.sum() < len(want)


def test_clearance_bounds_agree_with_the_exact_distance():
    """Points across and beyond a workpiece's extent: ``clearance_at_least`` is the exact
    distance compared with ``r``, and ``clearance_capped`` is ``min(r, distance)``."""
    p = load_problem(SCENES / "default.yaml", L=16)
    wp = p.space.workpiece
    xmin, xmax, ymin, ymax = wp.extent
    rng = np.random.default_rng(2)
    xy = rng.uniform([xmin - 0.3, ymin - 0.3], [xmax + 0.3, ymax + 0.3], (20000, 2))
    d = wp.clearance(xy)
    for r in (0.0, 0.01, 0.03, 0.1):
        assert np.array_equal(clearance_at_least(wp, xy, r), d >= r)
        assert np.allclose(clearance_capped(wp, xy, r), np.minimum(d, r), rtol=0, atol=1e-15)


@pytest.mark.parametrize("scene", ["narrow.yaml", "default.yaml"])
def test_path_floor_is_the_continuous_check(scene):
    """The floor of a seeder's paths equals ``min(margins, continuous_check)``."""
    p = load_problem(SCENES / scene, L=40)
    for s in SEEDERS.make("wave")(p, 3, np.random.default_rng(1)).trajectories:
        cc = p.continuous_check(s, per_cell=4)
        want = (min(p.clearance, cc["min_clearance"]), min(p.mechanism.jmin, cc["min_jacobian"]))
        assert path_floor(p.space, s.lengths, p.clearance, p.mechanism.jmin, 4) == want
