"""``tripod program JOB.yaml --out DIR``: every positioning move of a machining job, in the
best order, as one executable schedule with a certified program bound (docs/program.md)."""

from __future__ import annotations

import argparse

from framework.cli import emit


def cmd_program(args) -> int:
    from framework.base.registry import SEEDERS, parse_spec
    from framework.cli.plan import _make_refiners
    from framework.motion.sampling import check_rate
    from framework.program.output import write_program
    from framework.program.parallel import default_workers
    from framework.program.run import solve
    from framework.program.spec import load_job

    check_rate(args.rate)
    name, params = parse_spec(args.seeder)
    seeder = SEEDERS.make(name, **params)
    refiners = _make_refiners(args.refine)
    job = load_job(args.job, L=args.L)
    workers = default_workers() if args.workers is None else args.workers
    res = solve(job, seeder, refiners, seed=args.seed, rate=args.rate, n=args.n,
                workers=workers, kind=args.executor)
    data = write_program(res, args.out, args.rate)
    s = data["seconds"]
    lines = [
        f"{job.name}: {job.n} stages, order {job.order}, {data['wavefronts']} wavefronts, {data['plans']} plans",
        f"positioning {data['positioning_seconds']:.4f} s (bound {data['positioning_bound']:.4f} s, "
        f"{data['bound_kind']}), working {data['working_seconds']:.4f} s, total {data['total_seconds']:.4f} s",
        f"program_gap {100 * data['program_gap']:.2f} %, order_gap {100 * data['order_gap']:.2f} %, "
        f"motion_gap {100 * data['motion_gap']:.2f} %; given order {data['given_order_seconds']:.4f} s",
        f"seconds: bounds {s['bounds']:.3f}, order {s['order']:.3f}, planning {s['planning']:.3f}, "
        f"schedule {data['schedule_seconds']:.3f} ({data['seconds_per_stage']:.3f} per stage); "
        f"the given order's own moves {data['given_planning_seconds']:.3f}",
        f"wrote {args.out}/program.json, schedule.csv, order.png and {len(data['moves'])} moves",
    ]
    emit(data, args.json, lines)
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("program", help="a machining job: the best order of its stages, every move planned")
    p.add_argument("job", help="job file: a scene without start/goal, with program: {stages, home, order}")
    p.add_argument("--seeder", default="clear", help="NAME[:key=value...] (default clear)")
    p.add_argument("--refine", default="fir", help="NAME[:key=value...][,NAME...] (default fir)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--n", type=int, default=3,
                   help="trajectories per move, the fastest kept (default 3: clear's three wall weights)")
    p.add_argument("--L", type=int, default=None, help="grid resolution (overrides the job's grid.L)")
    p.add_argument("--rate", type=float, default=1000.0, help="schedule sample rate in Hz (default 1000)")
    p.add_argument("--workers", type=int, default=None,
                   help="processes planning the moves and wavefronts (default: the number of cores)")
    p.add_argument("--executor", choices=["serial", "processes", "dask"], default=None,
                   help="where the moves are planned (default processes when --workers > 1)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--json", action="store_true", help="print program.json's keys as one JSON object")
    p.set_defaults(func=cmd_program)
