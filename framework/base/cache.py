"""Where tripod keeps what it computes once per machine: B (framework/space/grid.py) and the
certified prefilter's distance lattices (framework/space/certified/build.py)."""

from __future__ import annotations

import os
from pathlib import Path


def cache_dir() -> Path:
    """``$TRIPOD_CACHE`` or ``~/.cache/tripod``."""
    return Path(os.environ.get("TRIPOD_CACHE", Path.home() / ".cache" / "tripod"))


__all__ = ["cache_dir"]
