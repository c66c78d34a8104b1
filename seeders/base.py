"""Re-export of ``framework.planning.seeder`` (documented public path)."""

from framework.planning.seeder import *  # noqa: F401,F403
