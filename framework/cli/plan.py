"""``tripod plan`` (seed, refine, evaluate one trajectory) and ``tripod refine`` (refine a
trajectory CSV from anywhere); both through ``framework.plan`` and with ``seconds``."""

from __future__ import annotations

import argparse
from pathlib import Path

from framework.base.errors import TripodError
from framework.cli import emit
from framework.cli.grid import format_report


def _refine_specs(text: str | None) -> list[tuple[str, dict]]:
    """``NAME[:k=v...][,NAME...]`` -> [(name, params)]."""
    from framework.base.registry import parse_spec

    if not text:
        return []
    return [parse_spec(part) for part in text.split(",") if part.strip()]


def _make_refiners(text: str | None) -> list:
    from framework.base.registry import REFINERS

    return [REFINERS.make(name, **params) for name, params in _refine_specs(text)]


def _write(prob, traj, out: str, rate: float) -> tuple[Path, Path, tuple[list[str], list]]:
    """The trajectory CSV (with its sidecar ``.meta.json``) and its executable schedule
    (``t, l1..lm, v1..vm, a1..am`` at ``rate`` Hz under the scene's drive limits), both
    computed before either is written; a path that cannot be written is one line."""
    from framework.motion.dynamics import schedule_arrays
    from framework.motion.sampling import schedule_columns
    from framework.motion.trajectory import write_table
    from framework.problem import write_trajectory

    sched_cols = schedule_columns(*schedule_arrays(prob, traj, rate))
    path = Path(out)
    sched = path.with_name(path.stem + "_schedule.csv")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_trajectory(prob, traj, path)
        write_table(sched, *sched_cols)
    except OSError as e:
        raise TripodError(f"--out {out}: cannot write: {e.strerror or e}") from None
    return path, sched, sched_cols


def _stage_lines(stages: list[dict]) -> list[str]:
    """One line per refiner: its status, its seconds and its message (the reason)."""
    out = []
    for st in stages:
        line = f"{st['name']}: {st['status']} ({st['seconds']:.3f} s)"
        out.append(line + (f": {st['message']}" if st.get("message") else ""))
    return out


def cmd_plan(args) -> int:
    from framework.base.registry import SEEDERS, parse_spec
    from framework.motion.sampling import check_rate
    from framework.planning.pipeline import plan, require_trajectory
    from framework.problem import load_problem
    from framework.problem.endpoints import require_connected_ends

    check_rate(args.rate)
    name, params = parse_spec(args.seeder)
    seeder = SEEDERS.make(name, **params)
    refiners = _make_refiners(args.refine)
    prob = load_problem(args.scene, L=args.L)
    prob.require_reachable()
    require_connected_ends(prob)
    res = plan(prob, seeder, refiners, 1, args.seed)
    out = require_trajectory(res, f"seeder '{name}'")
    header = f"{name}: 1 trajectory in {res.seconds['seeding']:.3f} s (seed {args.seed})"
    return _report(prob, out, res, args, header)


def cmd_refine(args) -> int:
    from framework.motion.sampling import check_rate
    from framework.motion.trajectory import read_csv
    from framework.planning.pipeline import refine_trajectory
    from framework.problem import load_problem

    check_rate(args.rate)
    refiners = _make_refiners(args.refine)
    if not refiners:
        raise TripodError("--refine: give at least one refiner, e.g. --refine discrete_local")
    prob = load_problem(args.scene, L=args.L)
    traj = read_csv(args.traj, prob.m, prob.grid)
    if traj.m != prob.m:
        raise TripodError(f"trajectory {args.traj}: {traj.m} drives, the scene has {prob.m}")
    before = prob.evaluate(traj, continuous=False)
    header = (f"input: objective {before['objective']:.6g}, Chebyshev {before['chebyshev_length']:.6g}, "
              f"segment-safe {before['segment_safe']}")
    res = refine_trajectory(prob, traj, refiners)
    out = res.trajectories[0] if res.trajectories[0] is not None else traj
    return _report(prob, out, res, args, header)


def _report(prob, traj, res, args, header: str) -> int:
    """Write the trajectory, from the requested start to the requested goal (exact
    endpoints), and its schedule; print what ``check`` prints, and the seconds."""
    import numpy as np

    from framework.cli.grid import check_report, record_verdict, schedule_summary
    from framework.problem.endpoints import attach_endpoints
    from framework.problem.evaluate import METRICS

    exact = attach_endpoints(prob, traj)
    path, sched, (names, cols) = _write(prob, exact, args.out, args.rate)
    if res.trajectories and res.trajectories[0] is traj is exact:  # the row measured it already
        ev = {k: res.rows[0][k] for k in METRICS} | {"scene": prob.name, "L": prob.grid.L}
    else:
        ev = check_report(prob, exact)
    verdict_line = record_verdict(prob, ev)
    sched_line = schedule_summary(prob, names, np.column_stack(cols), ev, sched.name)  # what check reads back
    ev["seconds"] = dict(res.seconds)
    s = res.seconds
    stages = res.stages[0] if res.stages else []
    ev["refiners"] = [{k: st[k] for k in ("name", "status", "message", "seconds")} for st in stages]
    lines = [header, *_stage_lines(stages)] + format_report(ev) + [sched_line, verdict_line]
    lines += [f"seconds: seeding {s['seeding']:.3f}, refining {s['refining']:.3f}, wavefront {s['wavefront']:.3f}",
              f"wrote {path} and {sched}"]
    emit(ev, args.json, lines)
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="one trajectory of a scene: seeder, then refiners")
    p.add_argument("scene")
    p.add_argument("--seeder", required=True, help="NAME[:key=value...], e.g. prm:time_limit=2")
    p.add_argument("--refine", default=None, help="NAME[:key=value...][,NAME...], e.g. discrete_local,casadi")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--L", type=int, default=None, help="grid resolution (overrides the scene's grid.L)")
    p.add_argument("--json", action="store_true",
                   help="one JSON object: the keys of tripod check --json, 'seconds' (seeding, refining, "
                        "wavefront) and 'refiners' (name, status, message, seconds of each)")
    p.add_argument("--out", required=True, help="trajectory CSV; the drive schedule goes beside it (*_schedule.csv)")
    p.add_argument("--rate", type=float, default=1000.0, help="schedule sample rate in Hz (default 1000)")
    p.set_defaults(func=cmd_plan)

    f = sub.add_parser("refine", help="refine a trajectory CSV that came from anywhere")
    f.add_argument("scene")
    f.add_argument("traj")
    f.add_argument("--refine", required=True, help="NAME[:key=value...][,NAME...]")
    f.add_argument("--L", type=int, default=None)
    f.add_argument("--json", action="store_true", help="as plan --json")
    f.add_argument("--out", required=True)
    f.add_argument("--rate", type=float, default=1000.0, help="schedule sample rate in Hz (default 1000)")
    f.set_defaults(func=cmd_refine)
