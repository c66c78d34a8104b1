"""Start-up and first-run benchmark of the command line, timing whole processes.

    python tests/bench_startup.py [--out results/bench/startup.md] [--repeat 5] [--L 64]

Rows: the bare interpreter (the floor every command pays); warm ``tripod --help``, ``tripod
plan SCENE --seeder wave --L N`` and ``tripod check`` (median of ``--repeat`` runs after one
warm-up run); the fresh-cache first run of that plan (``NUMBA_CACHE_DIR`` and ``TRIPOD_CACHE``
set to new empty folders), in grid mode and with ``safety: certified`` (a temporary copy of
the scene). ``seconds_warmup`` is what a first run costs above the warm run of the same
command (compiling, building B); ``cpu_seconds`` is the process's user + system time, which on
a shared machine stands for the wall time on an idle one. The commands run as ``sys.executable -m framework.cli`` with
this checkout first on ``PYTHONPATH`` (a pyenv shim in front of ``tripod`` adds its own start-up),
and without ``PYTHONDONTWRITEBYTECODE``: a user's warm process loads its modules' cached bytecode
(with the variable set, every process compiles about 50 of them again, ~0.1 s).
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "experiments" / "scenes" / "default.yaml"
#: the start-up goals (seconds, warm, whole process)
GOALS = {"help": 0.15, "plan": 0.5, "check": 0.6}


def _env(numba_cache: str | None = None, tripod_cache: str | None = None) -> dict:
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # warm = the bytecode cached too, as for a user
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    if numba_cache:
        env["NUMBA_CACHE_DIR"] = numba_cache
    if tripod_cache:
        env["TRIPOD_CACHE"] = tripod_cache
    return env


def timed(argv: list[str], env: dict) -> tuple[float, float]:
    """Wall and CPU (user + system) seconds of one whole process; on a shared machine the CPU
    seconds are what the wall time would be on an idle one. A failing command stops it."""
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(argv, env=env, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode not in (0, 1):  # check exits 1 on a failed key: still a timed run
        raise SystemExit(f"bench_startup: {' '.join(argv)} exited {r.returncode}: {r.stderr.strip()[-300:]}")
    return dt, (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)


def median_of(argv: list[str], env: dict, repeat: int) -> tuple[float, float]:
    runs = [timed(argv, env) for _ in range(repeat)]
    return statistics.median(w for w, _ in runs), statistics.median(c for _, c in runs)


def certified_copy(scene: Path, folder: Path) -> Path:
    """The scene with ``safety: certified``, in ``folder`` (its files made absolute)."""
    import yaml

    data = yaml.safe_load(scene.read_text())
    data["safety"] = "certified"
    for key in ("workpiece", "forbidden"):
        node = data.get(key)
        if isinstance(node, dict) and node.get("file"):
            node["file"] = str((scene.parent / node["file"]).resolve())
    out = folder / f"{scene.stem}_certified.yaml"
    out.write_text(yaml.safe_dump(data))
    return out


def mode_rows(scene: Path, L: int, repeat: int, tmp: Path, label: str) -> tuple[list[dict], dict]:
    """First run of ``plan`` on fresh caches, then the warm ``plan`` and ``check``."""
    cli = [sys.executable, "-m", "framework.cli"]
    env = _env(tempfile.mkdtemp(dir=tmp), tempfile.mkdtemp(dir=tmp))
    traj = tmp / f"{label}.csv"
    plan = [*cli, "plan", str(scene), "--seeder", "wave", "--L", str(L), "--out", str(traj)]
    check = [*cli, "check", str(scene), str(traj), "--L", str(L)]
    first = timed(plan, env)
    warm_plan = median_of(plan, env, repeat)
    timed(check, env)  # its own warm-up (the certified verdict's kernels)
    warm_check = median_of(check, env, repeat)
    rows = [{"case": f"first run: plan ({label})", "command": f"tripod plan SCENE --seeder wave --L {L}",
             "runs": 1, "seconds": first[0], "cpu_seconds": first[1],
             "seconds_warmup": max(0.0, first[0] - warm_plan[0]), "goal": ""}]
    return rows, {"plan": warm_plan, "check": warm_check}


def run(scene: Path, L: int, repeat: int, modes: list[str]) -> list[dict]:
    cli = [sys.executable, "-m", "framework.cli"]
    bare = median_of([sys.executable, "-c", "pass"], _env(), repeat)
    rows = [{"case": "bare interpreter", "command": "python -c pass", "runs": repeat, "seconds": bare[0],
             "cpu_seconds": bare[1], "seconds_warmup": None, "goal": ""}]
    timed([*cli, "--help"], _env())
    helped = median_of([*cli, "--help"], _env(), repeat)
    rows.append({"case": "warm: help", "command": "tripod --help", "runs": repeat, "seconds": helped[0],
                 "cpu_seconds": helped[1], "seconds_warmup": None, "goal": f"<= {GOALS['help']}"})
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for mode in modes:
            sc = scene if mode == "grid" else certified_copy(scene, tmp)
            first, warm = mode_rows(sc, L, repeat, tmp, mode)
            rows += first
            for cmd in ("plan", "check"):
                what = f"tripod {cmd} SCENE" + (" --seeder wave" if cmd == "plan" else " TRAJ.csv") + f" --L {L}"
                rows.append({"case": f"warm: {cmd} ({mode})", "command": what, "runs": repeat,
                             "seconds": warm[cmd][0], "cpu_seconds": warm[cmd][1], "seconds_warmup": None,
                             "goal": f"<= {GOALS[cmd]}" if mode == "grid" else ""})
    return rows


def _fmt(v) -> str:
    return "" if v is None else f"{v:.3f}" if isinstance(v, float) else str(v)


def table(rows: list[dict], scene: Path, L: int) -> list[str]:
    try:
        load = "load average " + ", ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        load = "load average unknown"
    out = [
        "# Start-up and first run of the command line",
        "",
        f"{datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')}; machine: {os.cpu_count()} cores, "
        f"python {platform.python_version()} ({platform.machine()}, {platform.system()}), {load}; "
        f"scene {scene.name}, L={L}; whole processes (`{Path(sys.executable).name} -m framework.cli`), "
        "warm rows are the median of `runs`; `cpu_seconds` is the process's user + system time "
        "(what the wall time is on an idle machine).",
        "",
        "| case | command | runs | seconds | cpu_seconds | seconds_warmup | goal |",
        "|---|---|---:|---:|---:|---:|---|",
    ]
    cols = ("case", "command", "runs", "seconds", "cpu_seconds", "seconds_warmup", "goal")
    out += ["| " + " | ".join(_fmt(r[c]) for c in cols) + " |" for r in rows]
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(ROOT / "results" / "bench" / "startup.md"))
    p.add_argument("--repeat", type=int, default=5, help="warm runs per command (the median is reported)")
    p.add_argument("--L", type=int, default=64)
    p.add_argument("--scene", default=str(SCENE))
    p.add_argument("--modes", default="grid,certified", help="grid, certified or both")
    a = p.parse_args(argv)
    modes = [m for m in a.modes.split(",") if m]
    if a.repeat < 1 or a.L < 2 or not set(modes) <= {"grid", "certified"}:
        p.error("--repeat >= 1, --L >= 2, --modes of grid,certified")
    scene = Path(a.scene).resolve()
    rows = run(scene, a.L, a.repeat, modes)
    lines = table(rows, scene, a.L)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
