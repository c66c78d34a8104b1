"""Re-export of ``framework.planning.refiner`` (documented public path)."""

from framework.planning.refiner import *  # noqa: F401,F403
