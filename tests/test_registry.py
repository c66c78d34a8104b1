"""Registries: lazy imports, close-match errors, parameters, third-party entry points."""

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from framework.base.errors import TripodError
from framework.base.registry import REFINERS, SEEDERS, Registry, parse_spec


def test_importing_the_framework_imports_neither_ompl_nor_casadi():
    code = textwrap.dedent(
        """
        import sys
        import framework, framework.cli, framework.problem, framework.base.registry
        from framework.base.registry import SEEDERS, REFINERS
        SEEDERS.names(); REFINERS.names()
        SEEDERS.get("wave"); REFINERS.get("discrete_local")
        bad = [m for m in ("ompl", "casadi") if m in sys.modules]
        print(",".join(bad))
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_unknown_names_and_parameters():
    with pytest.raises(TripodError, match=r"unknown seeder 'wavee' \(did you mean 'wave'\?\); known: .*genetic"):
        SEEDERS.get("wavee")
    with pytest.raises(TripodError, match="unknown refiner 'discrete'.*did you mean 'discrete_local'"):
        REFINERS.get("discrete")
    with pytest.raises(TripodError, match="unknown parameter 'mod'.*did you mean 'mode'"):
        REFINERS.make("discrete_local", mod="safe")
    assert "mode" in REFINERS.parameters("discrete_local")


def test_parse_spec():
    assert parse_spec("prm:time_limit=2:mode=independent") == ("prm", {"time_limit": 2, "mode": "independent"})
    assert parse_spec("wave") == ("wave", {})
    with pytest.raises(TripodError, match="key=value"):
        parse_spec("prm:oops")


def test_third_party_entry_points(tmp_path, monkeypatch):
    """A package adds a seeder through the entry-point group ``tripod.seeders``."""
    (tmp_path / "mypkg").mkdir()
    (tmp_path / "mypkg" / "__init__.py").write_text(
        textwrap.dedent(
            """
            from framework.planning.seeder import Seeder, SeedResult
            from seeders.wave import descend

            class Straightish(Seeder):
                name = "straightish"

                def __init__(self, k: int = 1):
                    self.k = k

                def seed(self, problem, n, rng):
                    return SeedResult([problem.trajectory(descend(problem, rng)) for _ in range(n)])
            """
        )
    )
    dist = tmp_path / "mypkg-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: mypkg\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[tripod.seeders]\nstraightish = mypkg:Straightish\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    reg = Registry("seeder", "tripod.seeders", {"wave": "seeders.wave:WaveSeeder"})
    assert "straightish" in reg.names()
    seeder = reg.make("straightish", k=2)
    from framework.problem import load_problem
    from tests.conftest import TWO_LINK

    p = load_problem(TWO_LINK)
    res = seeder(p, 2, np.random.default_rng(0))
    assert len(res.trajectories) == 2 and p.evaluate(res.trajectories[0])["segment_safe"]
