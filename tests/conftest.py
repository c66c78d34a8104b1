import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "experiments" / "scenes"
DEFAULT = SCENES / "default.yaml"
TWO_LINK = SCENES / "two_link.yaml"


@pytest.fixture(autouse=True, scope="session")
def _cache_dir(tmp_path_factory):
    # tests never read a developer's cache, and never write into it
    os.environ["TRIPOD_CACHE"] = str(tmp_path_factory.mktemp("tripod-cache"))
    yield


@pytest.fixture(scope="session")
def default_problem_24():
    from framework.problem import load_problem

    return load_problem(DEFAULT, L=24)


@pytest.fixture(scope="session")
def default_problem_32():
    from framework.problem import load_problem

    return load_problem(DEFAULT, L=32)


@pytest.fixture(scope="session")
def two_link_problem():
    from framework.problem import load_problem

    return load_problem(TWO_LINK)


def block_problem(L: int = 16, **drives):
    """2-D joint space, one block between C0 and CK (vmax 1 per unit length)."""
    from framework.problem.build import build_problem
    from framework.problem.scene import parse_scene

    spec = parse_scene({
        "name": "block", "mechanism": {"kind": "joint_space", "m": 2, "lmin": 0.0, "lmax": 16.0},
        "forbidden": {"shapes": [{"rect": [5.0, 9.0, 2.0, 12.0]}]},
        "grid": {"L": L}, "start": {"lengths": [1.0, 7.0]}, "goal": {"lengths": [14.0, 9.0]},
        "alpha": 0.001, "drives": {"vmax": 1.0, **drives},
    })
    return build_problem(spec, ".", L=L, use_cache=False)


TINY_SWEEP = """\
name: tiny
output: {out}
seeds: [0]
scenes:
  - {{file: {scene}, set: {{grid.L: 16}}}}
seeders:
  - {{name: wave, n: 2}}
  - {{name: ompl_rrtstar, n: 1, params: {{time_limit: 0.2}}}}
refiners:
  - []
  - [discrete_local]
executor: {{kind: serial}}
time_limit: 120
"""


def write_tiny_sweep(folder: Path, out: str = "out", scene: Path = DEFAULT) -> Path:
    """The tiny sweep's file in ``folder`` (its scene is the default one at L = 16)."""
    folder.mkdir(parents=True, exist_ok=True)
    src = folder / "tiny.yaml"
    src.write_text(TINY_SWEEP.format(out=out, scene=scene))
    return src


@pytest.fixture(scope="session")
def tiny_results(tmp_path_factory) -> Path:
    """A results folder of a real sweep (one scene at L = 16, seeders wave and ompl_rrtstar,
    one seed, pipelines none and discrete_local) run once per test session: the tests of the
    readers of results folders use it, never the committed ``results/``."""
    from framework.report.sweep_outputs import run_sweep

    src = write_tiny_sweep(tmp_path_factory.mktemp("tiny"))
    rep = run_sweep(src, progress=False, log=lambda m: None)
    return rep.sweep.output
