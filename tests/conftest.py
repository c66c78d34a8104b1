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
