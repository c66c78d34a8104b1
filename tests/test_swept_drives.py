"""Swept drive limits: jmax beside amax, swept lists of ``drives`` mappings, and the one-line
errors of combinations that do not fit (framework/experiment/swept.py, README "Sweeps")."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import pytest

from framework.base.errors import TripodError
from framework.experiment import load_sweep
from framework.experiment.jobs import expand
from framework.experiment.swept import flat_combination, swept_columns

from .conftest import DEFAULT, TWO_LINK


def _sweep(tmp_path: Path, body: str, scene: str | Path = DEFAULT, name: str = "sweep.yaml") -> Path:
    head = f"""
    name: t
    output: out
    seeds: [0]
    scenes: [{scene}]
    seeders: [{{name: wave, n: 1}}]
    refiners: [[]]
    """
    p = tmp_path / name
    p.write_text(textwrap.dedent(head) + textwrap.dedent(body))
    return p


def _limits(job) -> tuple:
    lim = job.build_problem().limits
    return lim.vmax, lim.amax, lim.jmax


def test_jmax_swept_beside_amax(tmp_path):
    sw = load_sweep(_sweep(tmp_path, "sweep: {drives.amax: [0.1, 0.5], drives.jmax: [1.0, 5.0]}\n", scene=TWO_LINK))
    combos = sw.combinations()
    assert combos == [{"drives.amax": a, "drives.jmax": j} for a in (0.1, 0.5) for j in (1.0, 5.0)]
    jobs = expand(sw)
    assert len(jobs) == 4
    assert sorted(_limits(j)[1:] for j in jobs) == [(0.1, 1.0), (0.1, 5.0), (0.5, 1.0), (0.5, 5.0)]
    assert all(j.scene_swept == j.swept for j in jobs)


def test_a_swept_list_of_drives_mappings(tmp_path):
    body = """
    sweep:
      drives: [{amax: 0.1}, {amax: 2.0}, {amax: 0.1, jmax: 1.0}, {amax: 0.5, jmax: 5.0}]
    """
    sw = load_sweep(_sweep(tmp_path, body, scene=TWO_LINK))
    assert sw.combinations() == [{"drives.amax": 0.1}, {"drives.amax": 2.0},
                                 {"drives.amax": 0.1, "drives.jmax": 1.0}, {"drives.amax": 0.5, "drives.jmax": 5.0}]
    got = [_limits(j) for j in expand(sw)]
    vmax = got[0][0]
    # keys a mapping leaves out keep the scene's value (the scene's vmax, no jerk limit)
    assert got == [(vmax, 0.1, None), (vmax, 2.0, None), (vmax, 0.1, 1.0), (vmax, 0.5, 5.0)]
    # the record of the sweep names the row columns the values fill
    assert swept_columns(sw.sweep) == {"drives.amax": [0.1, 2.0, 0.5], "drives.jmax": [1.0, 5.0]}
    assert json.loads(json.dumps(sw.describe()["sweep"])) == {"drives.amax": [0.1, 2.0, 0.5], "drives.jmax": [1.0, 5.0]}
    # plug-in parameters are never split, even when their value is a mapping
    assert flat_combination({"refiners.x.opts": {"a": 1}}) == {"refiners.x.opts": {"a": 1}}


def test_swept_mappings_and_scene_keys_together(tmp_path):
    body = """
    sweep:
      grid.L: [8, 12]
      drives: [{amax: 0.3}, {amax: 0.3, jmax: 2.0}]
    """
    sw = load_sweep(_sweep(tmp_path, body, scene=TWO_LINK))
    jobs = expand(sw)
    assert [(j.build_problem().grid.L, *_limits(j)[1:]) for j in jobs] == [
        (8, 0.3, None), (8, 0.3, 2.0), (12, 0.3, None), (12, 0.3, 2.0)]


@pytest.mark.parametrize(("body", "scene_set", "needles"), [
    # jmax alone where nothing gives an acceleration limit: the value is named alone
    ("sweep: {drives.jmax: [1.0]}\n", None, ["sweep.drives.jmax: value 1.0", "jmax needs drives.amax"]),
    ("sweep: {drives: [{amax: 0.1}, {jmax: 1.0}]}\n", None, ["sweep.drives: value {'jmax': 1.0}", "jmax needs drives.amax"]),
    ("sweep: {drives.jmax: [1.0, -2.0], drives.amax: [0.1]}\n", None,
     ["sweep.drives.jmax: value -2.0", "positive"]),
    # each value fits the scene on its own (its amax 0.1), the combination does not
    ("sweep: {drives.amax: [null], drives.jmax: [1.0]}\n", {"drives.amax": 0.1},
     ["sweep: the values drives.amax=None, drives.jmax=1.0 together do not fit scene", "jmax needs drives.amax"]),
    # an unknown key inside a swept mapping gets the scene schema's suggestion
    ("sweep: {drives: [{amx: 0.1}]}\n", None, ["sweep.drives: value {'amx': 0.1}", "amx", "did you mean 'amax'"]),
])
def test_bad_combinations_are_one_clear_line(tmp_path, body, scene_set, needles):
    scene: str = str(DEFAULT)
    if scene_set:
        scene = json.dumps({"file": str(DEFAULT), "set": scene_set})
    with pytest.raises(TripodError) as e:
        load_sweep(_sweep(tmp_path, body, scene=scene))
    msg = str(e.value)
    assert "\n" not in msg and "sweep.yaml" in msg
    for n in needles:
        assert n in msg, msg
