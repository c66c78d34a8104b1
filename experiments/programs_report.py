"""results/programs/programs.md: the example jobs of experiments/programs/ planned in three
orders (the file's, the optimised one, a task-space nearest-neighbour order as a CAM system
would choose), and a 200-stage job for the cost per stage (docs/program.md).

    python experiments/programs_report.py [--quick]

Writes results/programs/<job>/ (what ``tripod program`` writes) and results/programs/programs.md.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np
import yaml

from framework.base.registry import REFINERS, SEEDERS
from framework.program.order import routing
from framework.program.output import write_program
from framework.program.run import nearest_neighbour, plan_tour, solve
from framework.program.spec import load_job

HERE = Path(__file__).parent
OUT = HERE.parent / "results" / "programs"
JOBS = ("drill30", "pocket")
#: schedule rates of the written results (Hz; tripod program defaults to 1000)
RATE, RATE_LARGE = 100.0, 10.0
#: trajectories per move (the CLI's default): clear's three wall weights, the fastest kept
N = 3


def _row(name: str, res, moves, bound_sum: float) -> dict:
    pos = float(sum(m.duration for m in moves))
    pb = res.positioning_bound
    return {"order": name, "positioning_s": pos, "bound_sum_s": bound_sum,
            "order_gap": bound_sum / pb - 1, "motion_gap": pos / bound_sum - 1, "program_bound_s": pb}


def run_job(path: Path, long_seconds: float) -> dict:
    job = load_job(path)
    seeder, refiners = SEEDERS.make("clear"), [REFINERS.make("fir")]
    w0, c0 = time.perf_counter(), time.process_time()
    res = solve(job, seeder, refiners, given=False, n=N)
    data = write_program(res, OUT / job.name, RATE)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    from framework.program.run import file_tour

    given_t = file_tour(res.arcs, job.n)
    nn_t = nearest_neighbour(job, res.arcs, task_space=True)
    rows = [_row("given (file)", res, plan_tour(res.planner, given_t), given_t.cost),
            _row("optimised", res, res.moves, res.tour.cost),
            _row("task-space nearest neighbour", res, plan_tour(res.planner, nn_t), nn_t.cost)]
    out = {"job": job.name, "n": job.n, "order_rule": job.order, "rows": rows, "wall_s": wall,
           "cpu_s": cpu, "seconds": data["seconds"], "schedule_s": data["schedule_seconds"],
           "bound_kind": data["bound_kind"], "checks": data["checks"], "plans": data["plans"],
           "wavefronts": data["wavefronts"], "program_gap": data["program_gap"]}
    if job.order == "free" and job.n > 12:
        long = routing(res.arcs, long_seconds, initial=res.tour)
        out["long_run"] = {"seconds": long_seconds, "bound_sum_s": long.cost,
                           "chosen_over_long": res.tour.cost / long.cost - 1}
    return out


def holes_job(n: int, seed: int = 5) -> dict:
    """``n`` holes (dwells of 1 s) around the default scene's workpiece, free order, home."""
    from framework.base.errors import TripodError
    from framework.problem.scene import EndpointSpec
    from framework.program.spec import resolve_target

    base = yaml.safe_load((HERE / "programs" / "drill30.yaml").read_text())
    job = load_job(HERE / "programs" / "drill30.yaml")
    rng = np.random.default_rng(seed)
    holes: list[list[float]] = []
    while len(holes) < n:
        pose = [round(float(rng.uniform(-0.45, 0.45)), 4), round(float(rng.uniform(-0.5, 0.5)), 4),
                round(float(rng.uniform(25, 65)), 1)]
        if any(abs(pose[0] - h[0]) + abs(pose[1] - h[1]) < 0.02 for h in holes):
            continue
        try:
            resolve_target(job.space, job.spec, EndpointSpec(pose=pose), "hole")
        except TripodError:
            continue
        holes.append(pose)
    base["name"] = f"holes{n}"
    base["program"]["stages"] = [{"start": {"pose": h}, "end": {"pose": h}, "duration": 1.0} for h in holes]
    return base


def run_large(n: int) -> dict:
    path = OUT / f"holes{n}" / "job.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(holes_job(n), default_flow_style=None, sort_keys=False))
    job = load_job(path)
    w0, c0 = time.perf_counter(), time.process_time()
    res = solve(job, SEEDERS.make("clear"), [REFINERS.make("fir")], given=False, n=N)
    data = write_program(res, path.parent, RATE_LARGE)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    return {"job": job.name, "n": n, "wall_s": wall, "cpu_s": cpu, "per_stage_s": wall / n,
            "seconds": data["seconds"], "plans": data["plans"], "wavefronts": data["wavefronts"],
            "program_gap": data["program_gap"], "order_gap": data["order_gap"],
            "motion_gap": data["motion_gap"], "bound_kind": data["bound_kind"], "checks": data["checks"]}


def _pct(x: float) -> str:
    return f"{100 * x:.2f} %"


def markdown(jobs: list[dict], large: dict | None) -> str:
    lines = ["# Machining programs", "",
             "Regenerated by `python experiments/programs_report.py` (docs/program.md). Each job is "
             "planned by `tripod program` with the seeder `clear` (3 paths per move, the fastest kept) and the refiner `fir`, grid-mode B at "
             "L = 128, drives vmax 0.05, amax 0.1. `order_gap` = the order's sum of move bounds over "
             "the program bound, minus 1; `motion_gap` = planned positioning time over that sum, minus 1.",
             f"Machine: {platform.machine()}, 2 cores shared with other jobs (wall seconds include waiting "
             "for the CPU; cpu seconds are this process's).", ""]
    for j in jobs:
        lines += [f"## {j['job']} ({j['n']} stages, order {j['order_rule']})", "",
                  f"Program bound: {j['rows'][0]['program_bound_s']:.3f} s ({j['bound_kind']}).", "",
                  "| order | positioning s | sum of move bounds s | order_gap | motion_gap | program bound s |",
                  "|---|---|---|---|---|---|"]
        for r in j["rows"]:
            lines.append(f"| {r['order']} | {r['positioning_s']:.3f} | {r['bound_sum_s']:.3f} | "
                         f"{_pct(r['order_gap'])} | {_pct(r['motion_gap'])} | {r['program_bound_s']:.3f} |")
        opt = j["rows"][1]["positioning_s"]
        lines += ["", f"Optimised vs given: {_pct(1 - opt / j['rows'][0]['positioning_s'])} less positioning "
                  f"time; vs task-space nearest neighbour: {_pct(1 - opt / j['rows'][2]['positioning_s'])} less.",
                  f"End to end (bounds, order, planning, schedule, writing): {j['wall_s']:.1f} s wall, "
                  f"{j['cpu_s']:.1f} s cpu; parts: " + ", ".join(f"{k} {v:.2f} s" for k, v in j["seconds"].items())
                  + f", schedule {j['schedule_s']:.2f} s; {j['wavefronts']} wavefronts, {j['plans']} plans."]
        if "long_run" in j:
            lr = j["long_run"]
            lines.append(f"A {lr['seconds']:g} s run of the routing solver from the chosen order: bound sum "
                         f"{lr['bound_sum_s']:.3f} s; the chosen order is {_pct(lr['chosen_over_long'])} above it.")
        c = j["checks"]
        lines += [f"Schedule checks: v/vmax {c['v_ratio']:.12f}, a/amax {c['a_ratio']:.12f}, rest at every "
                  f"stage start {c['rest_at_stage_starts']}, stage endpoint errors {c['stage_start_error']:g} / "
                  f"{c['stage_end_error']:g}, moves segment-safe {c['moves_segment_safe']}, smallest clearance "
                  f"along the moves {c.get('min_clearance', float('nan')):.4f} (R = 0.03).", ""]
    if large is not None:
        s = large["seconds"]
        lines += [f"## {large['job']} ({large['n']} holes, free order)", "",
                  f"{large['wall_s']:.1f} s wall ({large['cpu_s']:.1f} s cpu), {large['per_stage_s']:.3f} s per stage; "
                  + ", ".join(f"{k} {v:.2f} s" for k, v in s.items())
                  + f"; {large['wavefronts']} wavefronts, {large['plans']} plans. Program bound: "
                  f"{large['bound_kind']}; program_gap {_pct(large['program_gap'])} (order_gap "
                  f"{_pct(large['order_gap'])}, motion_gap {_pct(large['motion_gap'])}).", ""]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="no 200-stage job, a 5 s long run")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    jobs = [run_job(HERE / "programs" / f"{name}.yaml", 5.0 if args.quick else 60.0) for name in JOBS]
    large = None if args.quick else run_large(200)
    (OUT / "programs.json").write_text(json.dumps({"jobs": jobs, "large": large}, indent=1, default=float))
    (OUT / "programs.md").write_text(markdown(jobs, large))
    print(f"wrote {OUT / 'programs.md'}")


if __name__ == "__main__":
    main()
