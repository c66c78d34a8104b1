"""The ``tripod`` command line. Bad input gets one clear line and exit code 2.

One module per command group, each with ``add_parser(sub)``:

- ``framework.cli.grid``: ``grid``, ``check``;
- ``framework.cli.plan``: ``plan``, ``refine``;
- ``framework.cli.run``: ``run``, ``figures``, ``list``;
- ``framework.cli.bench``: ``bench``;
- ``framework.viz.animate``, ``framework.viz.report``, ``framework.viz.export_ompl``:
  ``animate``, ``report``, ``export-ompl``.

A new command group is a module with ``add_parser(sub)``, listed in ``GROUPS``.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import sys

import numpy as np

from framework.errors import TripodError

#: the modules whose ``add_parser(sub)`` add the commands, in help order
GROUPS = ("framework.cli.grid", "framework.cli.plan", "framework.cli.run", "framework.cli.bench",
          "framework.viz.animate", "framework.viz.report", "framework.viz.export_ompl", "framework.cli.program")


def jsonable(obj):
    """Numbers, arrays and non-finite floats as JSON (NaN and inf become null)."""
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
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
        print(json.dumps(jsonable(result)))
    else:
        for line in lines if lines is not None else [f"{k}: {v}" for k, v in result.items()]:
            print(line)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="tripod", description="Time-optimal positioning trajectories of parallel robots.")
    sub = p.add_subparsers(dest="command", required=True)
    for mod in GROUPS:
        importlib.import_module(mod).add_parser(sub)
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
    if argv is None and "ompl" in sys.modules:
        # nanobind prints leak warnings at interpreter exit once OMPL is loaded: users of the
        # console script should not see them, so it leaves without the interpreter's
        # teardown (a caller that passes argv, such as a test, gets the code back)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


__all__ = ["GROUPS", "build_parser", "emit", "jsonable", "main"]
