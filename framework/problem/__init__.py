"""The planning problem: scene files, the frozen Problem, building one, exact ends."""

from framework.problem.definition import (  # noqa: F401
    Problem,
    build_problem,
    load_problem,
    nearest_free_cell,
    write_trajectory,
)
