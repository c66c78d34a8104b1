"""Writing frames: GIF through Pillow, MP4 through ffmpeg where it is found, and the frames of a strip (docs/look.md)."""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from framework.base.errors import TripodError


def find_ffmpeg() -> str | None:
    return shutil.which("ffmpeg")


def write_gif(images: Iterator[np.ndarray], path: Path, fps: float) -> int:
    """Frames through Pillow (each quantised to 128 colours), played at ``fps``, looping."""
    from PIL import Image

    pics = [Image.fromarray(a).quantize(colors=128, method=Image.Quantize.FASTOCTREE) for a in images]
    pics[0].save(path, save_all=True, append_images=pics[1:], duration=max(int(round(1000 / fps)), 20),
                 loop=0, optimize=False, disposal=1)
    return len(pics)


def write_mp4(images: Iterator[np.ndarray], path: Path, fps: float, ffmpeg: str) -> int:
    """Raw RGB frames piped into ffmpeg (H.264, yuv420p)."""
    first = next(images)
    h, w = first.shape[:2]
    cmd = [ffmpeg, "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}",
           "-r", f"{fps:g}", "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p",
           "-c:v", "libx264", str(path)]
    proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
    n = 0
    try:
        for img in _chain(first, images):
            proc.stdin.write(np.ascontiguousarray(img).tobytes())
            n += 1
    finally:
        proc.stdin.close()
        err = proc.stderr.read().decode(errors="replace").strip()
        code = proc.wait()
    if code != 0:
        path.unlink(missing_ok=True)
        raise TripodError(f"ffmpeg failed writing {path}: {err.splitlines()[-1] if err else f'exit {code}'}")
    return n


def _chain(first, rest):
    yield first
    yield from rest


def strip_indices(n_frames: int, count: int) -> np.ndarray:
    """``count`` frames evenly spread from the first to the last."""
    return np.unique(np.linspace(0, n_frames - 1, max(min(count, n_frames), 1)).round().astype(int))
