"""tripod: time-optimal positioning trajectories of parallel robots.

Importing this package is cheap: OMPL and CasADi are imported only by the seeders and
refiners that use them; ``framework.plan`` and ``framework.load_problem`` are loaded on
first use.
"""

from framework.base.errors import TripodError

__all__ = ["TripodError", "PlanResult", "load_problem", "plan", "refine_trajectory"]
__version__ = "0.1.0"

_LAZY = {"plan": "framework.planning.pipeline", "PlanResult": "framework.planning.pipeline",
         "refine_trajectory": "framework.planning.pipeline", "load_problem": "framework.problem"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'framework' has no attribute {name!r}")
