"""The ``tripod`` command line. Bad input gets one clear line and exit code 2.

One module per command group, each with ``add_parser(sub)``:

- ``framework.cli.grid``: ``grid``, ``check``;
- ``framework.cli.plan``: ``plan``, ``refine``;
- ``framework.cli.run``: ``run``, ``figures``, ``list``;
- ``framework.cli.bench``: ``bench``;
- ``framework.report.animate``, ``framework.report.html_report``, ``framework.report.export_ompl``:
  ``animate``, ``report``, ``export-ompl``.

A new command group is a module with ``add_parser(sub)``, listed in ``GROUPS``. Only the
group of the command being run is imported (start-up cost: the groups import numpy, pandas,
pydantic...); the others appear in ``tripod --help`` through ``COMMANDS``, their names and
help lines. A group missing from ``COMMANDS`` is imported for every command.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys

from framework.base.errors import TripodError
from framework.base.jsonable import jsonable  # noqa: F401  (re-exported for the commands)

#: the modules whose ``add_parser(sub)`` add the commands, in help order
GROUPS = ("framework.cli.grid", "framework.cli.plan", "framework.cli.run", "framework.cli.bench",
          "framework.cli.animate", "framework.report.html_report", "framework.report.export_ompl",
          "framework.cli.program")

#: command -> (its group, its help line): ``tripod --help`` without importing the groups
#: (tests/test_cli_startup.py checks these against what the groups in ``GROUPS`` register)
COMMANDS = {
    "grid": ("framework.cli.grid", "build (or load) the constraint grid B of a scene"),
    "check": ("framework.cli.grid", "metrics, safety, bound and gap of a trajectory CSV"),
    "plan": ("framework.cli.plan", "one trajectory of a scene: seeder, then refiners"),
    "refine": ("framework.cli.plan", "refine a trajectory CSV that came from anywhere"),
    "run": ("framework.cli.run", "run a YAML sweep (resumes: finished jobs are skipped)"),
    "figures": ("framework.cli.run", "redraw the figures of a results folder"),
    "list": ("framework.cli.run", "registered seeders and refiners with their parameters"),
    "program": ("framework.cli.program", "a machining job: the best order of its stages, every move planned"),
    "bench": ("framework.cli.bench",
              "the performance report: B, faithful reference, wavefront, seeders, refiners"),
    "animate": ("framework.cli.animate",
                "the mechanism moving along a trajectory (GIF, MP4 or a PNG frame strip)"),
    "report": ("framework.report.html_report", "one self-contained interactive HTML page of a results folder"),
    "export-ompl": ("framework.report.export_ompl",
                    "a sweep as an OMPL benchmark log and database (Planner Arena)"),
}


def emit(result: dict, as_json: bool, lines: list[str] | None = None) -> None:
    if as_json:
        print(json.dumps(jsonable(result)))
    else:
        for line in lines if lines is not None else [f"{k}: {v}" for k, v in result.items()]:
            print(line)


def _command_of(argv: list[str]) -> str | None:
    """The command word of ``argv`` (the top-level parser has no option but ``-h``)."""
    return next((a for a in argv if not a.startswith("-")), None)


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser; with ``argv``, only the group of its command is imported (the others get
    stubs that carry their help line), without, every group."""
    p = argparse.ArgumentParser(prog="tripod",
                                description="Time-optimal positioning trajectories of parallel robots.")
    sub = p.add_subparsers(dest="command", required=True)
    wanted = _command_of(argv) if argv is not None else None
    for mod in GROUPS:
        names = [c for c, (m, _) in COMMANDS.items() if m == mod]
        if argv is not None and names and wanted not in names:
            for c in names:
                sub.add_parser(c, help=COMMANDS[c][1], add_help=False)
        else:
            importlib.import_module(mod).add_parser(sub)
    return p


def sidecar_warnings(args) -> list[str]:
    """A command run on a trajectory CSV (``scene`` and ``traj`` arguments: check, refine,
    animate) on another L, scene or safety than its sidecar records (``framework.problem.sidecar``)."""
    scene, traj = getattr(args, "scene", None), getattr(args, "traj", None)
    if not scene or not traj:
        return []
    from framework.problem.sidecar import mismatches, read_meta, scene_meta

    if read_meta(traj) is None:  # no sidecar: no warning, and no scene to read here
        return []
    from framework.problem.scene import load_scene

    try:
        spec, _ = load_scene(scene)
        L = spec.grid.L if getattr(args, "L", None) is None else args.L
        return mismatches(traj, scene_meta(spec, L))
    except TripodError:  # the command itself says what is wrong with the scene
        return []


def main(argv: list[str] | None = None) -> int:
    parser = build_parser(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    try:
        warnings = sidecar_warnings(args)
        code = int(args.func(args) or 0)
        for w in warnings:  # after the command's own output; the exit code is its own
            print(f"tripod: warning: {w}", file=sys.stderr)
    except TripodError as e:
        print(f"tripod: error: {e}", file=sys.stderr)
        code = 2
    except KeyboardInterrupt:
        print("tripod: interrupted", file=sys.stderr)
        code = 130
    except BrokenPipeError:  # output piped into e.g. `head`, which stopped reading
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 0
    if argv is None and "ompl" in sys.modules:
        # nanobind prints leak warnings at interpreter exit once OMPL is loaded: users of the
        # console script should not see them, so it leaves without the interpreter's
        # teardown (a caller that passes argv, such as a test, gets the code back)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


__all__ = ["COMMANDS", "GROUPS", "build_parser", "emit", "jsonable", "main", "sidecar_warnings"]
