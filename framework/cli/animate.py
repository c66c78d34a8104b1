"""``tripod animate``: one trajectory of a scene (``framework.report.animate``), or a whole
machining job and its ``schedule.csv`` (``framework.report.program_animate``)."""

from __future__ import annotations

import argparse


def cmd_animate(args) -> int:
    from framework.problem import load_problem
    from framework.report.animate import animate, check_trajectory
    from framework.report.program_animate import animate_job, is_job

    if is_job(args.scene):  # a whole job and its schedule.csv (docs/program.md)
        return animate_job(args)

    prob = load_problem(args.scene, L=args.L)
    traj = check_trajectory(prob, args.traj)
    res = animate(prob, traj, args.out, fps=args.fps, strip=args.frames)
    what = "frames" if not res["out"].endswith(".png") else "frames in the strip"
    line = f"wrote {res['out']}: {res['frames']} {what}, motion {res['duration']:.3f} s at {args.fps:g} fps"
    if res["clearance_violated_frames"]:
        line += f"; clearance below R in {res['clearance_violated_frames']} frames (min {res['min_clearance']:.4g})"
    print(line)
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    a = sub.add_parser("animate", help="the mechanism moving along a trajectory (GIF, MP4 or a PNG frame strip)")
    a.add_argument("scene")
    a.add_argument("traj", help="trajectory CSV (l1..lm) from C0 to CK of the scene")
    a.add_argument("--L", type=int, default=None, help="grid resolution (overrides the scene's grid.L)")
    a.add_argument("--fps", type=float, default=10.0, help="frames per second of motion (default 10)")
    a.add_argument("--frames", type=int, default=6, help="frames in a .png strip (default 6)")
    a.add_argument("--out", required=True, help="motion.gif, motion.mp4 (needs ffmpeg) or strip.png")
    a.set_defaults(func=cmd_animate)
