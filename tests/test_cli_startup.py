"""Start-up: ``tripod --help`` imports no command group and ``plan`` / ``check`` leave out the
heavy optional libraries; ``COMMANDS`` says what the groups register; the start-up benchmark
writes its table."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest
import yaml

from framework.cli import COMMANDS, GROUPS, build_parser

from .conftest import ROOT, TWO_LINK

#: never on the plan / check path (scipy is: the certified verdict's distance transform and
#: the clearance's k-d tree)
HEAVY = ("pandas", "matplotlib", "seaborn", "plotly", "toppra", "casadi", "pydrake", "dask", "ompl")


def _modules_after(code: str, tmp_path) -> set[str]:
    """The top-level modules a child process holds after running ``code``."""
    probe = code + "\nimport json, sys\nprint(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))\n"
    env = dict(os.environ, PYTHONPATH=str(ROOT), TRIPOD_CACHE=str(tmp_path / "cache"))
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    return set(json.loads(r.stdout.strip().splitlines()[-1]))


def test_help_imports_no_group(tmp_path):
    mods = _modules_after("from framework.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass",
                          tmp_path)
    assert "framework" in mods
    heavy = {"numpy", "scipy", "pydantic", "yaml", "numba", *HEAVY}
    assert not mods & heavy, mods & heavy


def test_plan_and_check_leave_heavy_libraries_out(tmp_path):
    scene = tmp_path / "s.yaml"
    data = yaml.safe_load(TWO_LINK.read_text())
    data["grid"] = {"L": 12}
    scene.write_text(yaml.safe_dump(data))
    code = (f"from framework.cli import main\n"
            f"assert main(['plan', {str(scene)!r}, '--seeder', 'wave', '--out', 'w.csv']) == 0\n"
            f"assert main(['check', {str(scene)!r}, 'w.csv']) == 0")
    mods = _modules_after(code, tmp_path)
    assert not mods & set(HEAVY), mods & set(HEAVY)
    assert (tmp_path / "w_schedule.csv").exists() and (tmp_path / "w.meta.json").exists()


def test_commands_table_matches_the_groups():
    full = build_parser()  # every group imported
    (sub,) = [a for a in full._actions if a.__class__.__name__ == "_SubParsersAction"]
    registered = {a.dest: a.help for a in sub._choices_actions}
    assert registered == {c: h for c, (m, h) in COMMANDS.items() if m in GROUPS}
    for cmd, (mod, _) in COMMANDS.items():  # each in its own group
        if mod in GROUPS:
            assert sub.choices[cmd].get_default("func").__module__ == mod
    lazy = build_parser(["check"])  # only check's group: the others are stubs with no function
    (sub,) = [a for a in lazy._actions if a.__class__.__name__ == "_SubParsersAction"]
    assert sub.choices["check"].get_default("func") is not None
    assert sub.choices["plan"].get_default("func") is None


def test_bench_startup_writes_its_table(tmp_path):
    out = tmp_path / "startup.md"
    r = subprocess.run([sys.executable, str(ROOT / "tests" / "bench_startup.py"), "--repeat", "1", "--L", "8",
                        "--modes", "grid", "--out", str(out)], capture_output=True, text=True, timeout=1800)
    assert r.returncode == 0, r.stderr
    text = out.read_text()
    assert re.search(r"\d+ cores, python 3\.\d+", text)
    rows = {ln.split("|")[1].strip(): ln.split("|")[2:-1] for ln in text.splitlines()
            if ln.startswith("| ") and not ln.startswith("| case")}
    assert set(rows) == {"bare interpreter", "warm: help", "first run: plan (grid)", "warm: plan (grid)",
                         "warm: check (grid)"}
    for case, cells in rows.items():
        seconds, cpu = float(cells[2]), float(cells[3])
        assert 0 < seconds < 600 and 0 < cpu < 600, (case, seconds, cpu)
    first, warm = float(rows["first run: plan (grid)"][2]), float(rows["warm: plan (grid)"][2])
    assert float(rows["first run: plan (grid)"][4]) == pytest.approx(max(0.0, first - warm), abs=2e-3)


@pytest.mark.parametrize("seed", range(6))
def test_clearance_without_a_tree_is_exact(seed):
    """``Workpiece.clearance`` (boundary pixels and the point's own pixel) against the least
    distance to every forbidden pixel, on random matrices, points inside, outside and
    beyond the extent, and through the k-d tree path too."""
    import numpy as np

    from framework.model import workpiece as wp

    rng = np.random.default_rng(seed)
    shape = tuple(int(v) for v in rng.integers(2, 60, size=2))
    A = rng.random(shape) < rng.uniform(0.05, 0.9)
    if seed % 3 == 0:  # blobs: many interior pixels
        A[shape[0] // 4 : 3 * shape[0] // 4, shape[1] // 4 :] = True
    x0, y0 = rng.uniform(-2, 2, size=2)
    extent = (x0, x0 + rng.uniform(0.1, 3), y0, y0 + rng.uniform(0.1, 3))
    w = wp.Workpiece(A, extent)
    pts = np.column_stack([rng.uniform(extent[0] - 0.5, extent[1] + 0.5, 400),
                           rng.uniform(extent[2] - 0.5, extent[3] + 0.5, 400)])
    pts[:50] = np.column_stack(w.pixel_xy(rng.integers(0, shape[0], 50), rng.integers(0, shape[1], 50)))
    F = w.forbidden_points
    want = np.sqrt(((pts[:, None, :] - F[None]) ** 2).sum(-1)).min(axis=1) if len(F) else np.full(len(pts), np.inf)
    assert np.allclose(w.clearance(pts), want, rtol=0, atol=1e-12)
    assert len(w.boundary_points) <= len(F)
    old = wp._BRUTE_PAIRS
    try:
        wp._BRUTE_PAIRS = 0  # the k-d tree over the boundary pixels
        assert np.allclose(wp.Workpiece(A, extent).clearance(pts.reshape(20, 20, 2)), want.reshape(20, 20),
                           rtol=0, atol=1e-12)
    finally:
        wp._BRUTE_PAIRS = old
