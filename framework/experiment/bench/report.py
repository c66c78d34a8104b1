"""``tripod bench``: the performance report, measured in one run.

One table: the constraint grid B at L = 64, 128, 256, 512 (best of ``repeats`` builds in a
fresh process each, so the peak RSS is that build's own), the faithful Fig. 7 reference at
L = 24 and the per-cell ratio, the wavefront bound at L = 128, 256, 512, and every
registered seeder (N = 10) and refiner on the scene at L = 128. Loading the compiled kernels
(framework/native, built at ``pip install``; nothing is compiled at run time) is measured on
its own row in a fresh process, never inside a build.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from datetime import UTC, datetime

from framework.base import isolation

DEFAULT_SCENE = "experiments/scenes/default.yaml"

#: the performance goals the report checks
GOAL_BUILD_256 = 0.75
GOAL_RATIO = 1000.0
GOAL_BFS_256 = 0.3
GOAL_PEAK_512_MIB = 4096.0


# --- measurements in a fresh process ------------------------------------------------------


def _rss_mib() -> float:
    """Peak resident set size of this process so far (MiB)."""
    import resource

    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kb / 1024.0 if sys.platform != "darwin" else kb / 2**20


def _best(fn, repeats: int) -> tuple[float, list[float], object]:
    times, out = [], None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), times, out


def _child(scene: str, L: int, repeats: int, what: str) -> dict:
    """One measurement in this (fresh) process; the result is printed as JSON."""
    from framework.problem import load_problem
    from framework.space import grid as G
    from framework.space.wavefront import distance_field

    out: dict = {"L": L, "what": what}
    t0 = time.perf_counter()
    from framework.space import grid_kernels as kernels

    kernels.load()  # the native library, loaded and bound
    out["load_s"] = time.perf_counter() - t0
    small = load_problem(scene, L=8, use_cache=False)  # the EDT of A, a tiny build
    _ = small.dist  # and the wavefront kernels
    out["warmup_s"] = time.perf_counter() - t0
    out["rss_base_mib"] = _rss_mib()
    mech, wp, R = small.mechanism, small.workpiece, small.clearance
    lo, hi = mech.joint_limits()
    grid = G.JointGrid(mech.m, float(lo.min()), float(hi.max()), L)
    if what in ("build", "faithful"):
        best, times, (free, pc, info) = _best(lambda: G.build_cells(mech, grid, wp, R), repeats)
        out.update(build_s=best, build_all=times, cells=int(free.size), allowed_fraction=float(free.mean()),
                   pose_counts=list(pc) if pc else None, ref_cells=int(info["reference_cells"]),
                   rss_build_mib=_rss_mib())
        if what == "faithful":
            t1 = time.perf_counter()
            ref, _ = G.faithful_free(mech, grid, wp, R)
            out["faithful_s"] = time.perf_counter() - t1
            out["identical"] = bool((ref == free).all())
    elif what == "certified":
        from framework.experiment.bench.certified import measure

        out.update(measure(mech, grid, wp, R, repeats))
    elif what == "bfs":
        prob = load_problem(scene, L=L, use_cache=True)
        out["rss_grid_mib"] = _rss_mib()
        best, times, dist = _best(lambda: distance_field(prob.free, prob.goal), repeats)
        d = int(dist[prob.start])
        out.update(bfs_s=best, bfs_all=times, cells=int(prob.free.size), steps=d,
                   bound=d * prob.grid.h if d >= 0 else None, rss_bfs_mib=_rss_mib())
    return out


def _run_child(scene: str, L: int, repeats: int, what: str, timeout: float = 1800.0) -> dict:
    cmd = [sys.executable, "-m", "framework.experiment.bench.report", "--child", what, "--scene", scene,
           "--L", str(L), "--repeats", str(repeats)]
    p = isolation.run(cmd, timeout=timeout)  # the child's group is stopped on any exit
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
    if p.returncode != 0 or not lines:
        tail = (p.stderr.strip().splitlines() or ["no output"])[-1]
        raise RuntimeError(f"exit {p.returncode}: {tail}")
    return json.loads(lines[-1])


# --- seeders and refiners -----------------------------------------------------------------


def _methods(scene: str, L: int, n: int, quick: bool) -> list[dict]:
    """Each registered seeder (n trajectories) and refiner, in this process (``framework.plan``)."""
    from framework.base.registry import SEEDERS
    from framework.problem import load_problem

    prob = load_problem(scene, L=L, use_cache=True)
    _ = prob.dist
    rows: list[dict] = []
    seeded: dict = {}
    for name in SEEDERS.names():
        row = {"stage": f"seeder `{name}` (N={n})", "L": L}
        if quick and name.startswith("ompl_"):
            row["note"] = "skipped in --quick"
        else:
            _seeder_row(prob, name, n, row, seeded)
        rows.append(row)
    # refine a trajectory with room to improve: the first one of a non-optimal seeder
    src = next((k for k in ("decomposition", "prm", "genetic", "swarm", "wave") if k in seeded), None)
    return rows + _refiner_rows(prob, L, seeded.get(src), src)


def _seeder_row(prob, name: str, n: int, row: dict, seeded: dict) -> None:
    from framework.base.registry import SEEDERS
    from framework.planning.pipeline import plan

    try:
        params = {"time_limit": 1.0} if name.startswith("ompl_") else {}
        res = plan(prob, SEEDERS.make(name, **params), [], n, 0, continuous=False)
        row["seconds"] = res.seconds["seeding"]
        trajs = [t for t in res.trajectories if t is not None]
        gaps = [r["gap"] for r in res.rows if r["status"] != "error" and r["gap"] == r["gap"]]
        note = f"{len(trajs)} trajectories" + (", time_limit 1 s per run" if params else "")
        g = f"best gap {100 * min(gaps):.2f} %" if gaps else ""
        reason = res.seeds.reason
        row["note"] = note + (f", {g}" if g else "") + (f"; {reason}" if reason else "")
        if trajs:
            seeded[name] = trajs[0]
    except Exception as e:  # noqa: BLE001 - other developers' modules may be missing
        row["note"] = f"n/a: {type(e).__name__}: {e}"[:200]


def _refiner_rows(prob, L: int, start_traj, src: str | None) -> list[dict]:
    from framework.base.registry import REFINERS
    from framework.planning.pipeline import refine_trajectory

    rows = []
    for name in REFINERS.names():
        row = {"stage": f"refiner `{name}`", "L": L}
        try:
            if start_traj is None:
                raise RuntimeError("no seeded trajectory to refine")
            before = float(prob.evaluate(start_traj, continuous=False)["gap"])
            res = refine_trajectory(prob, start_traj, [REFINERS.make(name)], continuous=False)
            r = res.rows[0]
            row["seconds"] = res.seconds["refining"]
            status = r["refine_status"].partition("=")[2]
            row["note"] = (f"{status}, {r['refine_iterations']} iterations, gap {100 * before:.2f} % -> "
                           f"{100 * r['gap']:.2f} % (input: the first `{src}` trajectory)")
        except Exception as e:  # noqa: BLE001
            row["note"] = f"n/a: {type(e).__name__}: {e}"[:200]
        rows.append(row)
    return rows


# --- the report ---------------------------------------------------------------------------


def _fmt(v, spec: str = ".3f") -> str:
    return "" if v is None else format(v, spec)


def _build_rows(child, Ls, reps: int, by_L: dict) -> list[dict]:
    rows = []
    for L in Ls:
        row = {"stage": "B build (fused C kernel)", "L": L}
        try:
            r = child(L, "build", reps if L < 512 else max(2, reps - 2))
            by_L[L] = r
            row.update(cells=r["cells"], seconds=r["build_s"], ns_cell=1e9 * r["build_s"] / r["cells"],
                       allowed=r["allowed_fraction"], peak=r["rss_build_mib"],
                       note=f"+{r['rss_build_mib'] - r['rss_base_mib']:.0f} MiB over the process; "
                            f"{r['ref_cells']} cells decided by the reference; runs "
                            + ", ".join(f"{t:.3f}" for t in r["build_all"]))
        except Exception as e:  # noqa: BLE001
            row["note"] = f"n/a: {e}"
        rows.append(row)
    return rows


def _faithful_rows(child, by_L: dict, info: dict) -> list[dict]:
    row_f = {"stage": "faithful Fig. 7 reference (plain Python)", "L": 24}
    row_p = {"stage": "B build, same cells", "L": 24}
    try:
        r = child(24, "faithful")
        cells = r["cells"]
        f_ns = 1e9 * r["faithful_s"] / cells
        p_ns = 1e9 * r["build_s"] / cells
        row_f.update(cells=cells, seconds=r["faithful_s"], ns_cell=f_ns, allowed=r["allowed_fraction"],
                     note="identical to the production B" if r["identical"] else "DIFFERS from the production B")
        ratio24 = f_ns / p_ns
        big = by_L.get(256) or (by_L[max(by_L)] if by_L else None)
        note = f"per-cell ratio {ratio24:,.0f}x at L=24 (one thread below 2^20 cells; the EDT of A is computed once per workpiece)"
        if big:
            ratio_big = f_ns / (1e9 * big["build_s"] / big["cells"])
            info["ratio"] = ratio_big
            note += f"; {ratio_big:,.0f}x against the L={big['L']} build's per-cell cost"
        info["ratio24"] = ratio24
        row_p.update(cells=cells, seconds=r["build_s"], ns_cell=p_ns, allowed=r["allowed_fraction"],
                     peak=r["rss_build_mib"], note=note)
    except Exception as e:  # noqa: BLE001
        row_f["note"] = f"n/a: {e}"
    return [row_f, row_p]


def _bfs_rows(child, Ls, reps: int) -> list[dict]:
    rows = []
    for L in Ls:
        row = {"stage": "wavefront distance field + bound", "L": L}
        try:
            r = child(L, "bfs", reps if L < 512 else max(2, reps - 2))
            row.update(cells=r["cells"], seconds=r["bfs_s"], ns_cell=1e9 * r["bfs_s"] / r["cells"],
                       peak=r["rss_bfs_mib"],
                       note=f"bound {r['bound']:.6g} ({r['steps']} steps); +{r['rss_bfs_mib'] - r['rss_grid_mib']:.0f} MiB "
                            "over B; runs " + ", ".join(f"{t:.3f}" for t in r["bfs_all"]))
        except Exception as e:  # noqa: BLE001
            row["note"] = f"n/a: {e}"
        rows.append(row)
    return rows


def run_bench(scene: str = DEFAULT_SCENE, quick: bool = False, repeats: int | None = None,
              methods: bool = True, log=print) -> tuple[list[dict], dict]:
    reps = repeats or (3 if quick else 5)
    build_Ls = (64, 128, 256) if quick else (64, 128, 256, 512)
    bfs_Ls = (128, 256) if quick else (128, 256, 512)
    rows: list[dict] = []
    info: dict = {"load_before": os.getloadavg() if hasattr(os, "getloadavg") else None}
    warm: list[float] = []
    loads: list[float] = []

    def child(L, what, r=reps):
        log(f"  {what} L={L} ...")
        res = _run_child(scene, L, r, what)
        warm.append(res["warmup_s"])
        loads.append(res["load_s"])
        return res

    by_L: dict[int, dict] = {}
    rows += _build_rows(child, build_Ls, reps, by_L)
    from framework.experiment.bench.certified import certified_rows

    rows += certified_rows(child, max(2, reps - 2))
    rows += _faithful_rows(child, by_L, info)
    rows += _bfs_rows(child, bfs_Ls, reps)

    if warm:
        rows.insert(0, {"stage": "warm-up: native library load in a fresh process", "L": 8,
                        "seconds": min(loads),
                        "note": f"loading framework/native's shared library and binding its functions; "
                                f"range {min(loads) * 1e3:.1f}-{max(loads) * 1e3:.1f} ms over {len(loads)} processes; "
                                f"with the first scene (EDT of A, a tiny build and BFS) "
                                f"{min(warm):.2f}-{max(warm):.2f} s; paid once per process, not in any row below"})

    if methods:
        log("  seeders and refiners at L=128 ...")
        try:
            rows += _methods(scene, 128, 10, quick)
        except Exception as e:  # noqa: BLE001
            rows.append({"stage": "seeders and refiners", "L": 128, "note": f"n/a: {e}"})
    info["load_after"] = os.getloadavg() if hasattr(os, "getloadavg") else None
    info["by_L"] = by_L
    return rows, info


def format_table(rows: list[dict]) -> list[str]:
    out = ["| stage | L | cells | seconds | ns / cell | allowed | peak RSS MiB | notes |",
           "|---|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        out.append("| " + " | ".join([
            r["stage"], str(r.get("L", "")), f"{r['cells']:,}" if r.get("cells") else "",
            _fmt(r.get("seconds"), ".4g"), _fmt(r.get("ns_cell"), ",.1f"), _fmt(r.get("allowed"), ".4f"),
            _fmt(r.get("peak"), ".0f"), str(r.get("note", "")).replace("|", "/"),
        ]) + " |")
    return out


def format_goals(rows: list[dict], info: dict) -> list[str]:
    def find(stage, L):
        return next((r for r in rows if r["stage"].startswith(stage) and r.get("L") == L), {})

    b256, b512, w256 = find("B build (fused", 256), find("B build (fused", 512), find("wavefront", 256)
    lines = []
    if b256.get("seconds") is not None:
        ok = b256["seconds"] <= GOAL_BUILD_256
        lines.append(f"- B at L=256 (exact): {b256['seconds']:.3f} s (goal <= {GOAL_BUILD_256} s): {'met' if ok else 'NOT met'}")
    if info.get("ratio"):
        ok = info["ratio"] >= GOAL_RATIO
        lines.append(f"- per cell vs the faithful reference: {info['ratio']:,.0f}x at scale, {info['ratio24']:,.0f}x at L=24 "
                     f"(goal >= {GOAL_RATIO:.0f}x): {'met' if ok else 'NOT met'}")
    if b512.get("peak") is not None:
        ok = b512["peak"] <= GOAL_PEAK_512_MIB
        lines.append(f"- L=512 build peak RSS: {b512['peak']:.0f} MiB (goal <= 4 GiB): {'met' if ok else 'NOT met'}")
    if w256.get("seconds") is not None:
        ok = w256["seconds"] <= GOAL_BFS_256
        lines.append(f"- distance field at L=256: {w256['seconds']:.3f} s (goal <= {GOAL_BFS_256} s): {'met' if ok else 'NOT met'}")
    from framework.experiment.bench.certified import goal_line

    return lines + goal_line(rows)


def format_header(scene: str, quick: bool, info: dict) -> list[str]:
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                timeout=10).stdout.strip()
    except Exception:  # noqa: BLE001
        commit = "?"
    from framework.base import native

    threads = f"native kernels (C, OpenMP), {native.threads(1 << 30)} threads for large grids"
    la, lb = info.get("load_before"), info.get("load_after")
    load = f"load average {la[0]:.2f} before, {lb[0]:.2f} after" if la and lb else ""
    return [
        "# tripod bench",
        "",
        f"`tripod bench{' --quick' if quick else ''}` on `{scene}`, {datetime.now(UTC):%Y-%m-%d %H:%M} UTC, "
        f"commit {commit}; {os.cpu_count()} cores ({platform.processor() or platform.machine()}), "
        f"Python {platform.python_version()}, {threads}; {load}.",
        "Seconds are the best of the repeated runs listed in the notes (the machine is shared); "
        "B builds and wavefronts run in a fresh process each, so peak RSS is that process's own.",
        "",
    ]


def _main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m framework.experiment.bench.report")
    p.add_argument("--child", choices=["build", "faithful", "bfs", "certified"], required=True)
    p.add_argument("--scene", default=DEFAULT_SCENE)
    p.add_argument("--L", type=int, required=True)
    p.add_argument("--repeats", type=int, default=5)
    a = p.parse_args(argv)
    print(json.dumps(_child(a.scene, a.L, a.repeats, a.child)), flush=True)
    sys.stdout.flush()
    os._exit(0)  # no interpreter teardown (OMPL / nanobind leak messages)


if __name__ == "__main__":
    _main()
