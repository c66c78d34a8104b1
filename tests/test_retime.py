"""Optimal re-timing of a curve (framework/motion/retime.py; docs/dynamics.md, section 4c):
TOPP-RA along a motion's own curve, the jerk stage, and ``fir``'s ``retime`` option on random
scenes (never slower, always safe, within the limits on the 1 kHz schedule)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from framework.base.registry import REFINERS
from framework.model.drives import DriveLimits
from framework.motion.dynamics import schedule_for
from framework.motion.fir_filter import fir_motion
from framework.motion.profiles import rest_to_rest_time
from framework.motion.retime import JerkFiltered, limits_ratio, retime_curve, retimed_motion
from framework.motion.sampling import schedule_limits_ratio
from framework.planning.pipeline import plan
from framework.problem import load_problem

from .conftest import SCENES


def _polyline(rng, n=10, m=3):
    return np.cumsum(np.vstack([np.zeros(m), rng.uniform(-0.03, 0.03, (n, m))]), axis=0)


def _peaks(piece, n=20001):
    _, v, a = piece.at(np.linspace(0.0, piece.duration, n))[:3]
    return np.abs(v).max(), np.abs(a).max()


def test_straight_line_keeps_the_time_optimal_trapezoid():
    """Along a straight line the filtered motion is already time-optimal: re-timing it gives
    the same duration (to TOPP-RA's discretisation), never less than the trapezoid."""
    lim = DriveLimits(0.05, 0.2)
    P = np.array([[0.0, 0.0, 0.0], [0.3, -0.1, 0.05]])
    piece = fir_motion(P, np.array([np.inf]), lim)
    rp = retime_curve(piece, lim)
    T = float(rest_to_rest_time(0.3, lim))
    assert T * (1 - 1e-9) <= rp.duration <= T * 1.002


@pytest.mark.parametrize("amax", [0.1, 2.0])
def test_retimed_curve_is_the_same_curve_faster_and_within_limits(amax):
    """Random polylines: the re-timed motion runs along the filtered curve (its positions are
    the curve's at the law's parameter), is no slower, rests at the exact ends and keeps
    vmax and amax on a dense sampling and on its 1 kHz schedule."""
    rng = np.random.default_rng(5)
    lim = DriveLimits(0.05, amax)
    gains = []
    for _ in range(6):
        P = _polyline(rng)
        piece = fir_motion(P, np.full(len(P) - 1, lim.vmax), lim)
        rp = retime_curve(piece, lim)
        ratio = limits_ratio(rp, P[0], P[-1], lim)
        assert max(ratio.values()) <= 1 + 1e-9
        assert rp.duration <= piece.duration * (1 + 1e-6)
        gains.append(1 - rp.duration / piece.duration)
        t = np.linspace(0.0, rp.duration, 3001)
        pos = rp.at(t)[0]
        assert np.allclose(pos, piece.at(rp.param(t))[0], atol=1e-12)
        assert np.allclose(pos[[0, -1]], P[[0, -1]], atol=1e-9)
        v, a = _peaks(rp)
        assert v <= lim.vmax * (1 + 1e-6) and a <= lim.amax * (1 + 1e-4)
    assert max(gains) > 0.01  # corners: the filter's law is not the fastest along its curve


def test_jerk_stage_is_the_moving_average():
    """``JerkFiltered`` is the inner motion averaged over its window (against a numerical
    convolution), its jerk within ``2 amax / b``, at the inner ends at rest."""
    rng = np.random.default_rng(2)
    lim = DriveLimits(0.05, 0.2, 4.0)
    P = _polyline(rng, n=6)
    inner = retime_curve(fir_motion(P, np.full(len(P) - 1, lim.vmax), DriveLimits(0.05, 0.2)), lim)
    b = 2 * lim.amax / lim.jmax
    f = JerkFiltered(inner, b)
    assert f.duration == pytest.approx(inner.duration + b)
    dt = 1e-4
    tt = np.arange(-b, inner.duration + b, dt)
    q = inner.at(np.clip(tt, 0.0, inner.duration))[0]
    t = rng.uniform(0.0, f.duration, 40)
    want = np.array([q[(tt > x - b) & (tt <= x)].mean(axis=0) for x in t])
    pos, vel, acc, jrk = f.at(t, jerk=True)
    assert np.allclose(pos, want, atol=np.abs(np.diff(q, axis=0)).max())  # one sample step
    assert np.allclose(f.at(np.array([0.0, f.duration]))[0], P[[0, -1]], atol=1e-9)
    assert np.abs(jrk).max() <= 2 * lim.amax * (1 + 1e-4) / b + 1e-12
    out = retimed_motion(fir_motion(P, np.full(len(P) - 1, lim.vmax), lim), lim)
    ratio = limits_ratio(out, P[0], P[-1], lim)
    assert set(ratio) == {"v", "a", "j"} and max(ratio.values()) <= 1 + 1e-9


def _random_scene(rng, folder, k: int, safety: str) -> str:
    """The narrow scene's mechanism with random obstacles, ends and speed limit."""
    sc = yaml.safe_load((SCENES / "narrow.yaml").read_text())
    shapes = []
    for _ in range(int(rng.integers(1, 3))):
        x, y = rng.uniform(-0.12, 0.12), rng.uniform(-0.3, 0.3)
        if rng.random() < 0.5:
            shapes.append({"disc": [float(x), float(y), float(rng.uniform(0.04, 0.1))]})
        else:
            w, h = rng.uniform(0.03, 0.08), rng.uniform(0.08, 0.3)
            shapes.append({"rect": [float(x - w), float(x + w), float(y - h), float(y + h)]})
    sc["workpiece"]["shapes"] = shapes
    sc["start"]["pose"] = [float(rng.uniform(-0.4, -0.3)), float(rng.uniform(-0.1, 0.1)), 40]
    sc["goal"]["pose"] = [float(rng.uniform(0.3, 0.4)), float(rng.uniform(-0.1, 0.1)), 50]
    sc.update(name=f"random{k}", vmax=float(rng.uniform(0.04, 0.08)), safety=safety)
    path = folder / f"random{k}.yaml"
    path.write_text(yaml.safe_dump(sc))
    return str(path)


@pytest.mark.parametrize("drives", [{"drives.amax": 0.1}, {"drives.amax": 0.1, "drives.jmax": 5.0},
                                    {"drives.amax": 2.0, "drives.jmax": 1.0}])
def test_fir_retimed_never_slower_safe_and_within_limits(tmp_path, drives):
    """Random scenes (grid and certified B): ``fir`` with re-timing is never slower than
    without, its schedule keeps v, a (and j) within 1e-9 of the limits at 1 kHz, it is
    segment-safe (certified safe on certified B) and never below the bound. At amax 0.1 it
    is faster on some scene (at high amax the filter's own law is close to optimal)."""
    rng = np.random.default_rng(42)
    seen = faster = 0
    for k, safety in enumerate(("grid", "certified", "grid")):
        try:
            p = load_problem(_random_scene(rng, tmp_path, k, safety), L=32, overrides=drives)
            seed = plan(p, "clear", [], n=1, rng=0).seeds.trajectories[0]
        except Exception:  # noqa: BLE001 - a random scene may have an unsafe end or no path
            continue
        off = REFINERS.make("fir", retime=False)(p, seed)
        on = REFINERS.make("fir")(p, seed)
        if off.status != "ok":
            assert on.status == off.status
            continue
        seen += 1
        assert on.status == "ok", on.message
        ev, ev0 = p.evaluate(on.trajectory), p.evaluate(off.trajectory)
        assert ev["duration_dynamic"] <= ev0["duration_dynamic"] * (1 + 1e-12)
        assert ev["duration_dynamic"] >= ev["duration_bound"]
        assert ev["segment_safe"] and ev["endpoints_match"]
        if safety == "certified":
            assert ev["certified_safe"]
        ratio = schedule_limits_ratio(schedule_for(p, on.trajectory, 1000.0), p.limits)
        assert max(ratio.values()) <= 1 + 1e-9, ratio
        faster += bool(on.info["retimed"])
        assert on.info["retime_why"] in ("faster", "no faster", "unsafe samples") or "limit" in on.info["retime_why"]
    assert seen >= 2 and (faster >= 1 or drives["drives.amax"] > 0.1), (seen, faster)
