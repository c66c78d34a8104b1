"""The planning problem: scene files (``scene``), the frozen ``Problem`` (``definition``),
building one from a scene (``build``), exact ends (``endpoints``, ``bounds``)."""

from framework.problem.build import build_problem, load_problem, nearest_free_cell
from framework.problem.definition import Problem, write_trajectory

__all__ = ["Problem", "build_problem", "load_problem", "nearest_free_cell", "write_trajectory"]
