"""``tripod grid`` (build or load B) and ``tripod check`` (evaluate a trajectory CSV)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from framework.base.errors import TripodError
from framework.cli import emit, jsonable


def cmd_grid(args) -> int:
    from framework.problem import load_problem

    prob = load_problem(args.scene, L=args.L, use_cache=not args.no_cache)
    gr = prob.grid_result
    st = gr.stats()
    st.update(scene=prob.name, start=list(prob.start), goal=list(prob.goal), endpoints=prob.endpoints)
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        meta = dict(st)
        meta["mechanism"] = prob.mechanism.params() | {"kind": prob.mechanism.kind}
        meta["lmin"], meta["lmax"] = prob.grid.lmin, prob.grid.lmax
        np.savez_compressed(out, B=gr.B, meta=json.dumps(jsonable(meta)))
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
        f"on the drives: duration {ev['duration_dynamic']:.6g} s, certified bound {ev['duration_bound']:.6g} s, "
        f"gap {100 * ev['gap_dynamic']:.3f} %",
    ] + ([f"certified safe {ev['certified_safe']} (proven: clearance >= {ev['certified_min_clearance']:.6g}, "
          f"aspect*J >= {ev['certified_min_jacobian']:.6g})"] if "certified_safe" in ev else [])


#: the keys ``check`` requires to be true (and ``certified_safe`` in certified mode)
REQUIRED = ("point_safe", "segment_safe", "endpoints_match")


def verdict(prob, ev: dict) -> tuple[list[str], list[str]]:
    """``(failed keys, warnings)`` of a ``check_report``: every ``REQUIRED`` key, and
    ``certified_safe`` under ``safety: certified``, must hold; in grid mode (the paper's B) a
    clearance below R between the grid points is a warning (docs/certified.md)."""
    certified = prob.grid_result is not None and prob.grid_result.safety == "certified"
    keys = REQUIRED + (("certified_safe",) if certified else ())
    failed = [k for k in keys if not ev.get(k, False)]
    warnings = []
    clr = ev.get("min_clearance", float("nan"))
    if not certified and prob.workpiece is not None and clr < prob.clearance:
        warnings.append(f"min clearance {clr:.6g} < R = {prob.clearance:.6g} between the grid points "
                        "(grid mode tests the cells, the paper's B; safety: certified proves the "
                        "segments)")
    return failed, warnings


def cmd_check(args) -> int:
    """Exit 0 when the trajectory passes, 1 when a required key fails, 2 for a file that is
    not a trajectory of this scene (README.md, "Command line")."""
    from framework.motion.trajectory import read_csv
    from framework.problem import load_problem

    prob = load_problem(args.scene, L=args.L)
    traj = read_csv(args.traj, prob.m, prob.grid)
    if traj.n_points < 2 and prob.start != prob.goal:
        raise TripodError(f"trajectory {args.traj}: a single point, but the scene's start and goal "
                          "differ (need at least 2 rows)")
    if not prob.reachable:
        raise TripodError(prob.unreachable_reason())
    ev = check_report(prob, traj)
    line = record_verdict(prob, ev)
    extra = schedule_keys(prob, Path(args.traj), ev)
    emit(ev, args.json, format_report(ev) + extra + [line])
    return 1 if ev["failed"] else 0


def schedule_keys(prob, traj_path: Path, ev: dict) -> list[str]:
    """The executed motion, when ``tripod plan`` wrote its schedule beside the trajectory
    (``TRAJ_schedule.csv``): ``duration_dynamic`` above times the file's points by the drive
    model (the CSV carries no motion), while the schedule's last ``t`` is the refiner's motion.
    ``schedule_summary`` of the file (informational: the verdict is the trajectory's); no
    line and no keys without a readable schedule."""
    sched = traj_path.with_name(traj_path.stem + "_schedule.csv")
    if not sched.is_file():
        return []
    from framework.motion.sampling import schedule_names

    try:  # one read: the header, then the numbers
        lines = sched.read_text().splitlines()
    except (OSError, UnicodeDecodeError):
        return [f"schedule {sched.name}: not readable, left out"]
    head = lines[0].strip().split(",") if lines else []
    want = schedule_names(prob.m)
    if head[: len(want)] != want or len(lines) < 2:
        return [f"schedule {sched.name}: not a schedule of this scene's {prob.m} drives, left out"]
    try:
        data = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
    except ValueError:
        return [f"schedule {sched.name}: not readable, left out"]
    if data.shape[1] != len(head):
        return [f"schedule {sched.name}: not a schedule of this scene's {prob.m} drives, left out"]
    return [schedule_summary(prob, head, data, ev, sched.name)]


def schedule_summary(prob, names: list[str], data: np.ndarray, ev: dict, label: str) -> str:
    """Adds ``schedule_duration`` (the last ``t``), ``schedule_gap_dynamic`` (to
    ``duration_bound``) and the schedule's largest ``|v| / vmax``, ``|a| / amax``, ``|j| / jmax``
    (``schedule_*_ratio``, NaN without that limit) to ``ev``; returns the line to print."""
    lim = prob.limits
    T = float(data[-1, 0])
    ev["schedule_duration"] = T
    ev["schedule_gap_dynamic"] = T / ev["duration_bound"] - 1 if ev["duration_bound"] > 0 else float("nan")
    for key, cap in (("v", lim.vmax), ("a", lim.amax), ("j", lim.jmax)):
        cols = [i for i, n in enumerate(names) if n[:1] == key and n[1:].isdigit()]
        ok = cap is not None and len(cols) == prob.m
        ev[f"schedule_{key}_ratio"] = float(np.abs(data[:, cols]).max() / cap) if ok else float("nan")
    return (f"schedule {label}: duration {T:.6g} s, gap {100 * ev['schedule_gap_dynamic']:.3f} % "
            f"(largest v/vmax {ev['schedule_v_ratio']:.6g}, a/amax {ev['schedule_a_ratio']:.6g}, "
            f"j/jmax {ev['schedule_j_ratio']:.6g})")


def record_verdict(prob, ev: dict) -> str:
    """``verdict`` into ``ev`` (``failed``, ``warnings``), the warnings on stderr; the
    verdict's line (``passed`` or ``failed: KEY, ...``)."""
    failed, warnings = verdict(prob, ev)
    ev["failed"], ev["warnings"] = failed, warnings
    for w in warnings:
        print(f"tripod: warning: {w}", file=sys.stderr)
    return f"failed: {', '.join(failed)}" if failed else "passed"


def add_parser(sub: argparse._SubParsersAction) -> None:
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
