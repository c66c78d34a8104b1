"""Re-export of ``framework.base.registry`` (documented public path)."""

from framework.base.registry import *  # noqa: F401,F403
