"""``tripod bench``: the performance report (``framework.experiment.bench.report``)."""

from __future__ import annotations

import argparse
from pathlib import Path


def cmd_bench(args) -> int:
    from framework.experiment.bench.report import (
        format_goals,
        format_header,
        format_table,
        run_bench,
    )

    print(f"tripod bench on {args.scene}{' (quick)' if args.quick else ''}", flush=True)
    rows, info = run_bench(args.scene, quick=args.quick, repeats=args.repeats, methods=not args.no_methods,
                           log=lambda s: print(s, flush=True))
    lines = format_header(args.scene, args.quick, info) + format_table(rows) + [""] + format_goals(rows, info)
    print("\n".join(lines))
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text("\n".join(lines) + "\n")
        print(f"wrote {out}")
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    from framework.experiment.bench.report import DEFAULT_SCENE

    b = sub.add_parser("bench", help="the performance report: B, faithful reference, wavefront, seeders, refiners")
    b.add_argument("--quick", action="store_true", help="L <= 256, 3 repeats, no OMPL peers")
    b.add_argument("--out", default="results/bench/bench.md", help="write the table as Markdown here")
    b.add_argument("--scene", default=DEFAULT_SCENE)
    b.add_argument("--repeats", type=int, default=None, help="runs per measurement (best is reported)")
    b.add_argument("--no-methods", action="store_true", help="skip the seeders and refiners")
    b.set_defaults(func=cmd_bench)
