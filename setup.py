"""The compiled kernels: one C extension, ``framework.base.native._lib``, built at ``pip install``
(docs/native.md says why C and not numba). Metadata lives in pyproject.toml."""

import hashlib
from pathlib import Path

from setuptools import Extension, setup

HERE = Path(__file__).parent
SOURCES = sorted((HERE / "framework" / "base" / "native").glob("*.c"))
HEADERS = sorted((HERE / "framework" / "base" / "native").glob("*.h"))


def source_hash() -> str:
    """The same digest as ``framework.base.native.source_hash``: a stale build is detected."""
    h = hashlib.sha256()
    for p in SOURCES + HEADERS:
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    return h.hexdigest()[:16]


setup(
    ext_modules=[
        Extension(
            "framework.base.native._lib",
            sources=[str(p.relative_to(HERE)) for p in SOURCES],
            depends=[str(p.relative_to(HERE)) for p in HEADERS],
            define_macros=[("TP_SOURCE_HASH", f'"{source_hash()}"')],
            # no FMA contraction and no fast-math: IEEE results identical to the references
            extra_compile_args=["-O3", "-std=c11", "-ffp-contract=off", "-fno-fast-math", "-fopenmp"],
            extra_link_args=["-fopenmp"],
        )
    ]
)
