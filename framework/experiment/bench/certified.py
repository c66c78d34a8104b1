"""Cost of certification (``tripod bench`` rows): the grid-mode build and the certified one
(the grid-mode build followed by the voxel certification), timed in one run."""

from __future__ import annotations

import time

#: the certified build at L = 256 takes at most this many times the grid-mode build
GOAL_RATIO_256 = 2.0


def measure(mech, grid, workpiece, clearance: float, repeats: int) -> dict:
    """Best-of-``repeats`` seconds of the grid-mode build and of the certification pass, the
    runs interleaved so both see the same load."""
    from framework.space import grid as G
    from framework.space.certified.build import certified_free, warm_up

    warm_up()
    t_grid, t_cert = [], []
    free = cert = info = None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        free, _ = G.build_free(mech, grid, workpiece, clearance)
        t_grid.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        cert, info = certified_free(mech, grid, workpiece, clearance, free)
        t_cert.append(time.perf_counter() - t0)
    g, c = min(t_grid), min(t_cert)
    return {"grid_s": g, "certify_s": c, "certified_s": g + c, "ratio": (g + c) / g,
            "grid_all": t_grid, "certify_all": t_cert, "cells": int(free.size),
            "grid_allowed": float(free.mean()), "certified_allowed": float(cert.mean()),
            "depth": info["depth"], "tests": info["tests"]}


def bench_row(L: int, r: dict) -> dict:
    return {"stage": "B build, safety: certified (grid build + voxel certification)", "L": L,
            "cells": r["cells"], "seconds": r["certified_s"], "ns_cell": 1e9 * r["certified_s"] / r["cells"],
            "allowed": r["certified_allowed"],
            "note": f"grid {r['grid_s']:.3f} s + certification {r['certify_s']:.3f} s = {r['ratio']:.2f}x "
                    f"the grid-mode build (allowed {r['grid_allowed']:.4f} in grid mode); bisection depth "
                    f"{r['depth']}, {r['tests']:,} tile/cell tests; certification runs "
                    + ", ".join(f"{t:.3f}" for t in r["certify_all"])}


def certified_rows(child, repeats: int, Ls=(64, 128, 256)) -> list[dict]:
    """The certified build rows of ``tripod bench``, each measured in a fresh process."""
    rows = []
    for L in Ls:
        try:
            rows.append(bench_row(L, child(L, "certified", repeats)))
        except Exception as e:  # noqa: BLE001
            rows.append({"stage": "B build, safety: certified", "L": L, "note": f"n/a: {e}"})
    return rows


def goal_line(rows: list[dict]) -> list[str]:
    row = next((r for r in rows if r["stage"].startswith("B build, safety: certified") and r.get("L") == 256
                and r.get("seconds") is not None), None)
    if row is None:
        return []
    ratio = float(row["note"].split(" = ")[1].split("x")[0])
    ok = ratio <= GOAL_RATIO_256
    return [f"- certified B at L=256: {ratio:.2f}x the grid-mode build, in one run "
            f"(goal <= {GOAL_RATIO_256:.0f}x): {'met' if ok else 'NOT met'}"]
