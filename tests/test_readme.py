"""The README's Python examples run as they are, in order, in one namespace."""

from __future__ import annotations

import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def python_blocks(text: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def test_readme_python_examples_run(capsys):
    blocks = python_blocks((ROOT / "README.md").read_text())
    assert len(blocks) >= 2 and any("framework.plan(" in b for b in blocks)
    from framework.base.registry import SEEDERS

    here = os.getcwd()
    os.chdir(ROOT)
    try:
        ns: dict = {"__name__": "readme"}
        for code in blocks:
            exec(compile(code, "README.md", "exec"), ns)  # noqa: S102 - the documentation's own code
    finally:
        os.chdir(here)
        SEEDERS._entries.pop("descents", None)
    out = capsys.readouterr().out
    assert "seeding" in out and "objective" in out
    assert ns["row"]["status"] == "ok"
