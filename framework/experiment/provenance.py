"""Where a table came from: the git commit (with a dirty flag), package versions, host, CPU.

``collect()`` is recorded in ``sweep.json`` (key ``provenance``) and its ``git_commit`` in
every row, so a table can be traced back to the code that produced it.
"""

from __future__ import annotations

import functools
import platform
import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

#: the packages whose versions are recorded (distribution names)
PACKAGES = ("numpy", "ompl", "casadi", "scipy", "pandas", "pydantic")

ROOT = Path(__file__).resolve().parents[2]


def _git(*args: str) -> str | None:
    try:
        p = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return p.stdout.strip() if p.returncode == 0 else None


def git_state() -> tuple[str, bool | None]:
    """``(commit, dirty)`` of the repository holding this code; ``("unknown", None)`` outside one."""
    commit = _git("rev-parse", "HEAD")
    if not commit:
        return "unknown", None
    status = _git("status", "--porcelain", "--untracked-files=no")
    return commit, (bool(status) if status is not None else None)


def _version(name: str) -> str | None:
    try:
        return version(name)
    except PackageNotFoundError:
        return None


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


@functools.lru_cache(maxsize=1)
def collect() -> dict:
    """The provenance of this process's runs (computed once)."""
    import os

    commit, dirty = git_state()
    return {
        "git_commit": commit + ("-dirty" if dirty else ""),
        "git_dirty": dirty,
        "versions": {"python": platform.python_version(), **{p: _version(p) for p in PACKAGES}},
        "host": platform.node(),
        "cpu": cpu_name(),
        "cpu_count": os.cpu_count(),
        "platform": platform.platform(),
    }


__all__ = ["collect", "git_state"]
