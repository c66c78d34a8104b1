"""tripod's compiled kernels: C functions in ``framework/native/*.c``, built into one shared
library at ``pip install`` and called through ctypes (docs/native.md).

Loading costs about a millisecond and nothing is compiled at run time. A missing or stale
build (sources changed since ``pip install``) is one clear error naming the fix.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib.util
import os
from functools import cache
from pathlib import Path

import numpy as np

from framework.errors import TripodError

HERE = Path(__file__).parent
REBUILD = "reinstall to rebuild them: pip install -e . (from the repository root)"

#: ctypes argument types, by short name
F64, I64, I32, VOID = ctypes.c_double, ctypes.c_int64, ctypes.c_int32, None
PTR = ctypes.c_void_p


def source_hash() -> str | None:
    """Digest of the C sources beside this file (as setup.py computes it), None when the
    sources are not installed (a wheel)."""
    files = sorted(HERE.glob("*.c")) + sorted(HERE.glob("*.h"))
    if not files:
        return None
    h = hashlib.sha256()
    for p in files:
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    return h.hexdigest()[:16]


@cache
def lib() -> ctypes.CDLL:
    """The shared library, loaded once per process and checked against its sources."""
    spec = importlib.util.find_spec("framework.native._lib")
    if spec is None or spec.origin is None:
        raise TripodError(f"tripod's compiled kernels (framework/native/_lib) are not built: {REBUILD}")
    try:
        so = ctypes.CDLL(spec.origin)
    except OSError as exc:
        raise TripodError(f"tripod's compiled kernels ({spec.origin}) do not load ({exc}): {REBUILD}") from None
    so.tp_source_hash.restype = ctypes.c_char_p
    built, now = so.tp_source_hash().decode(), source_hash()
    if now is not None and built != now:
        raise TripodError(f"tripod's compiled kernels ({spec.origin}) are older than their C sources: {REBUILD}")
    return so


def fn(name: str, restype, *argtypes):
    """The C function ``name`` with its ctypes signature."""
    f = getattr(lib(), name)
    f.restype, f.argtypes = restype, list(argtypes)
    return f


def ptr(a: np.ndarray) -> int:
    """Address of a C-contiguous array's data (the caller keeps the array alive)."""
    if not a.flags.c_contiguous:
        raise ValueError("native kernels need C-contiguous arrays")
    try:  # through the buffer protocol: several times cheaper than a.ctypes.data
        return ctypes.addressof(ctypes.c_char.from_buffer(a))
    except (TypeError, ValueError):  # read-only or empty
        return a.ctypes.data


def threads(cells: int) -> int:
    """Threads for a kernel over ``cells`` cells: small grids run on one (waking the others
    costs more than it saves); ``TRIPOD_THREADS`` caps the count (default: every core)."""
    if cells < (1 << 20):
        return 1
    cap = os.environ.get("TRIPOD_THREADS")
    n = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, min(n, int(cap))) if cap else n
