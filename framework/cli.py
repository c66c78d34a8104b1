"""The ``tripod`` command line. Bad input gets one clear line and a non-zero exit."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

from framework.errors import TripodError


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    return obj


def emit(result: dict, as_json: bool, lines: list[str] | None = None) -> None:
    if as_json:
        print(json.dumps(_jsonable(result)))
    else:
        for line in lines if lines is not None else [f"{k}: {v}" for k, v in result.items()]:
            print(line)


def cmd_grid(args) -> int:
    from framework.problem import load_problem

    prob = load_problem(args.scene, L=args.L, use_cache=not args.no_cache)
    gr = prob.grid_result
    st = gr.stats()
    st.update(scene=prob.name, start=list(prob.start), goal=list(prob.goal), endpoints=prob.endpoints)
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        meta = {k: v for k, v in st.items()}
        meta["mechanism"] = prob.mechanism.params() | {"kind": prob.mechanism.kind}
        meta["lmin"], meta["lmax"] = prob.grid.lmin, prob.grid.lmax
        np.savez_compressed(out, B=gr.B, meta=json.dumps(_jsonable(meta)))
        st["out"] = str(out)
    lines = [
        f"scene {prob.name}: {prob.mechanism.describe()}",
        f"B: {st['cells']} cells (L={st['L']}, m={st['m']}), allowed {st['allowed']} ({100 * st['allowed_fraction']:.2f} %)",
    ]
    if "poses_0" in st:
        lines.append(f"FK poses in the aspect per cell: 0: {st['poses_0']}, 1: {st['poses_1']}, 2+: {st['poses_2plus']}")
    lines.append("loaded from cache" if gr.cached else f"built in {gr.build_seconds:.3f} s")
    for end in ("start", "goal"):
        e = prob.endpoints[end]
        lines.append(f"{end}: cell {list(getattr(prob, end))} (snapped {e['moved_cells']:.3f} cells)")
    if args.out:
        lines.append(f"wrote {args.out}")
    emit(st, args.json, lines)
    return 0


def check_report(prob, traj) -> dict:
    ev = prob.evaluate(traj)
    ev["scene"] = prob.name
    ev["L"] = prob.grid.L
    return ev


def cmd_check(args) -> int:
    from framework.problem import load_problem
    from framework.trajectory import read_csv

    prob = load_problem(args.scene, L=args.L)
    traj = read_csv(args.traj, prob.m, prob.grid)
    if not prob.reachable:
        raise TripodError(prob.unreachable_reason())
    ev = check_report(prob, traj)
    emit(ev, args.json, format_report(ev))
    return 0


def format_report(ev: dict) -> list[str]:
    return [
        f"Chebyshev length {ev['chebyshev_length']:.6g}, Euclidean length {ev['euclidean_length']:.6g}, "
        f"objective {ev['objective']:.6g}, duration {ev['duration']:.6g}",
        f"points {ev['n_points']}, reversals {ev['reversals']}",
        f"point-safe {ev['point_safe']}, segment-safe {ev['segment_safe']} ({ev['unsafe_segments']} unsafe segments), "
        f"ends at C0/CK {ev['endpoints_match']}",
        f"lower bound {ev['lower_bound']:.6g}, gap {100 * ev['gap']:.3f} %"
        + (" (off-grid result below the grid bound)" if ev["gap"] < -1e-12 else ""),
        f"min clearance {ev['min_clearance']:.6g}, min aspect*J {ev['min_jacobian']:.6g}",
    ]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="tripod", description="Time-optimal positioning trajectories of parallel robots.")
    sub = p.add_subparsers(dest="command", required=True)

    g = sub.add_parser("grid", help="build (or load) the constraint grid B of a scene")
    g.add_argument("scene")
    g.add_argument("--L", type=int, default=None, help="grid resolution (overrides the scene's grid.L)")
    g.add_argument("--no-cache", action="store_true", help="build B even when it is cached")
    g.add_argument("--out", default=None, help="write B and its metadata to this .npz")
    g.add_argument("--json", action="store_true", help="one JSON object on stdout")
    g.set_defaults(func=cmd_grid)

    c = sub.add_parser("check", help="metrics, safety, bound and gap of a trajectory CSV")
    c.add_argument("scene")
    c.add_argument("traj")
    c.add_argument("--L", type=int, default=None)
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=cmd_check)

    import importlib

    # further commands live next to what they drive: run/plan/refine/figures/list, bench
    for mod in ("framework.cli_more", "framework.bench"):
        try:
            module = importlib.import_module(mod)
        except ModuleNotFoundError as e:
            if e.name != mod:
                raise
            continue
        module.add_commands(sub)
    from framework.viz import add_parsers as add_viz_parsers  # animate, report, export-ompl

    add_viz_parsers(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = int(args.func(args) or 0)
    except TripodError as e:
        print(f"tripod: error: {e}", file=sys.stderr)
        code = 2
    except KeyboardInterrupt:
        print("tripod: interrupted", file=sys.stderr)
        code = 130
    except BrokenPipeError:  # output piped into e.g. `head`, which stopped reading
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 0
    if "ompl" in sys.modules and os.environ.get("TRIPOD_KEEP_EXIT") != "1":
        # nanobind prints leak warnings at interpreter exit once OMPL is loaded: users
        # should not see them, so leave without the interpreter's teardown
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


if __name__ == "__main__":
    sys.exit(main())
