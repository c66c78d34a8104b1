"""A third-party seeder registered through the ``tripod.seeders`` entry point (an installed
distribution on ``sys.path``) is listed, checked and planned with like a built-in one."""

from __future__ import annotations

import sys
import textwrap

import numpy as np
import pytest

from framework.base.errors import TripodError
from framework.base.registry import Registry
from framework.planning.pipeline import plan

PLUGIN = '''
from framework.planning.seeder import Seeder, SeederSpecs, SeedResult
from seeders.wave import descend


class OneDescent(Seeder):
    """One random descent of the wavefront per trajectory."""

    name = "one_descent"
    specs = SeederSpecs(on_grid=True, deterministic=True, anytime=False)

    def __init__(self, repeat: int = 1) -> None:
        self.repeat = repeat

    def seed(self, problem, n, rng):
        return SeedResult([problem.trajectory(descend(problem, rng)) for _ in range(n)])
'''


@pytest.fixture
def installed(tmp_path, monkeypatch):
    (tmp_path / "tripod_plugin_example.py").write_text(textwrap.dedent(PLUGIN))
    info = tmp_path / "tripod_plugin_example-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tripod-plugin-example\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[tripod.seeders]\none_descent = tripod_plugin_example:OneDescent\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    yield
    sys.modules.pop("tripod_plugin_example", None)


def test_entry_point_seeder_is_registered_and_runs(installed, two_link_problem):
    reg = Registry("seeder", "tripod.seeders", {"wave": "seeders.wave:WaveSeeder"})
    assert reg.names() == ["one_descent", "wave"]
    assert reg.parameters("one_descent") == {"repeat": 1}
    with pytest.raises(TripodError, match=r"params\.repeat: expected int"):
        reg.make("one_descent", repeat="two")
    res = plan(two_link_problem, reg.make("one_descent"), [], n=2, rng=np.random.default_rng(0))
    assert [r["status"] for r in res.rows] == ["ok", "ok"]
    assert all(r["gap"] == 0 for r in res.rows)  # a descent is Chebyshev-optimal
