"""tripod: time-optimal positioning trajectories of parallel robots.

Importing this package is cheap: OMPL and CasADi are imported only by the seeders and
refiners that use them.
"""

from framework.errors import TripodError

__all__ = ["TripodError"]
__version__ = "0.1.0"
