"""The compiled kernels' library (docs/native.md): loaded once, checked against its C sources;
a stale or missing build is one clear line naming the fix."""

from __future__ import annotations

import pytest

from framework.base import native
from framework.base.errors import TripodError


def test_library_matches_its_sources():
    native.lib.cache_clear()
    so = native.lib()
    assert so.tp_source_hash().decode() == native.source_hash()


def test_stale_build_is_one_clear_line(monkeypatch):
    native.lib.cache_clear()
    monkeypatch.setattr(native, "source_hash", lambda: "0" * 16)
    try:
        with pytest.raises(TripodError) as err:
            native.lib()
        msg = str(err.value)
        assert "older than their C sources" in msg and "pip install -e ." in msg and "\n" not in msg
    finally:
        monkeypatch.undo()
        native.lib.cache_clear()
    native.lib()


def test_missing_build_is_one_clear_line(monkeypatch):
    import importlib.util

    native.lib.cache_clear()
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name.endswith("._lib") else real(name, *a))
    try:
        with pytest.raises(TripodError, match="not built: reinstall"):
            native.lib()
    finally:
        monkeypatch.undo()
        native.lib.cache_clear()
    native.lib()
