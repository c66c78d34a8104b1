"""Typed plug-in parameters, YAML 1.2 numbers, sweeps over plug-in parameters, provenance."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import pytest

from framework.base.errors import TripodError
from framework.base.registry import REFINERS, SEEDERS, parse_spec
from framework.base.validation import parse_scalar, yaml_load
from framework.cli import main as cli
from framework.experiment import load_sweep
from framework.experiment.jobs import expand
from framework.report.sweep_outputs import run_sweep

from .conftest import TWO_LINK


def _sweep(tmp_path: Path, body: str) -> Path:
    head = f"""
    name: t
    output: out
    seeds: [0]
    scenes: [{TWO_LINK}]
    seeders: [{{name: wave, n: 1}}]
    refiners: [[]]
    """
    p = tmp_path / "sweep.yaml"
    p.write_text(textwrap.dedent(head) + textwrap.dedent(body))
    return p


def test_yaml_12_numbers():
    assert yaml_load("margin: 1e-3") == {"margin": 0.001}
    assert yaml_load("[1E5, .5, +2.0e+1, -1e3, 3, 1.0e-3]") == [1e5, 0.5, 20.0, -1000.0, 3, 0.001]
    assert isinstance(yaml_load("3"), int) and yaml_load("abc") == "abc"
    assert yaml_load("[012, 0o17, 0x1f, 1:30]") == [12, 15, 31, "1:30"]  # no YAML 1.1 octal or base 60
    assert parse_scalar("1e-3") == 0.001 and parse_spec("casadi:margin=1e-3:repair=false") == (
        "casadi", {"margin": 0.001, "repair": False})


def test_params_are_typed_and_checked():
    assert REFINERS.make("casadi", margin=1e-3).margin == 0.001
    assert REFINERS.make("casadi", margin=1).margin == 1.0  # an int is a float
    with pytest.raises(TripodError, match=r"params\.population: expected int \(got 'abc'\)"):
        SEEDERS.make("genetic", population="abc")
    with pytest.raises(TripodError, match=r"params\.margin: expected float or None \(got '1e-3'\)"):
        REFINERS.make("casadi", margin="1e-3")
    with pytest.raises(TripodError, match=r"params\.population: must be >= 2 \(got 1\)"):
        SEEDERS.make("genetic", population=1)  # a seeder answers a bad value with TripodError
    with pytest.raises(TripodError, match="expected one of 'safe', 'faithful'"):
        REFINERS.make("discrete_local", mode="fast")
    assert SEEDERS.get("wave").Params.model_fields["max_attempts_factor"].default == 20
    assert SEEDERS.get("ompl_rrtstar").specs.anytime and not SEEDERS.get("ompl_rrtstar").specs.on_grid
    assert SEEDERS.get("wave").specs.deterministic and SEEDERS.get("wave").specs.on_grid


def test_margin_1e_3_in_a_sweep_runs(tmp_path):
    """The 1e-3 of a sweep file is a float: the rows run (YAML 1.1 read it as a string)."""
    p = _sweep(tmp_path, "refiners: [[{name: casadi, params: {margin: 1e-3, max_iter: 30}}]]\n")
    sw = load_sweep(p)
    assert dict(sw.pipelines[0][0].params)["margin"] == 0.001
    rep = run_sweep(sw, progress=False, figures=False)
    row = rep.table.iloc[0]
    assert len(rep.table) == 1 and row["status"] == "ok", row["error"]
    assert row["refine_status"] == "casadi=ok"


BAD = [
    ("refiners: [[{name: casadi, params: {margin: abc}}]]\n", "refiners[0][0].params.margin: expected float or None (got 'abc')"),
    ("seeders: [{name: genetic, params: {population: 2.5}}]\n", "seeders[0].params.population: expected int (got 2.5)"),
    ("seeders: [{name: genetic, params: {population: 1}}]\n", "seeders[0].params.population: must be >= 2 (got 1)"),
    ("sweep: {seeders.wave.max_attempts_factor: [2, x]}\n", "sweep.seeders.wave.max_attempts_factor: expected int (got 'x')"),
    ("sweep: {seeders.wave.max_attempts: [2]}\n", "unknown parameter 'max_attempts' (did you mean 'max_attempts_factor'?)"),
    ("sweep: {seeders.wavy.max_attempts_factor: [2]}\n", "sweep.seeders.wavy.max_attempts_factor: no seeder 'wavy'"),
    ("sweep: {refiners.casadi.margin: [0.1]}\n", "no refiner 'casadi' in the sweep's refiners"),
    ("refiners: [[casadi]]\nsweep: {refiners.casadi.margin: [-1.0]}\n", "casadi.margin: must be >= 0"),
]


@pytest.mark.parametrize(("body", "expected"), BAD, ids=[str(i) for i in range(len(BAD))])
def test_bad_plugin_parameters_are_named_before_anything_runs(tmp_path, body, expected, capsys):
    p = _sweep(tmp_path, body)
    with pytest.raises(TripodError) as e:
        load_sweep(p)
    msg = str(e.value)
    assert msg.startswith(str(p)) and expected in msg and "\n" not in msg, msg
    assert cli(["run", str(p), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and expected in err
    assert not (tmp_path / "out").exists()  # nothing written


def test_sweep_over_plugin_parameters(tmp_path):
    p = _sweep(tmp_path, """
    seeders: [{name: genetic, n: 1, params: {generations: 2}}]
    refiners: [[], [{name: casadi, params: {max_iter: 20}}]]
    sweep: {seeders.genetic.population: [4, 6], refiners.casadi.margin: [0.5, 1e-3]}
    """)
    sw = load_sweep(p)
    jobs = expand(sw)
    assert len(jobs) == 4 and len({j.job_id for j in jobs}) == 4
    assert sorted(j.seeder_params["population"] for j in jobs) == [4, 4, 6, 6]
    assert all(j.seeder_params["generations"] == 2 for j in jobs)
    margins = sorted(dict(j.pipelines[1][0].params)["margin"] for j in jobs)
    assert margins == [0.001, 0.001, 0.5, 0.5]
    assert len({j.problem_key for j in jobs}) == 1  # one B for all: plug-in keys are not scene keys
    rep = run_sweep(sw, progress=False, figures=False)
    df = rep.table
    assert len(df) == 4 * 2
    assert sorted(set(df["seeders.genetic.population"])) == [4, 6]
    assert sorted(set(df["refiners.casadi.margin"])) == [0.001, 0.5]
    assert set(df["pipeline"]) == {"none", "casadi(max_iter=20)"}  # the file's labels
    for _, r in df.iterrows():
        assert json.loads(r["seeder_params"])["population"] == r["seeders.genetic.population"]


def test_provenance_in_sweep_json_and_rows(tmp_path):
    rep = run_sweep(load_sweep(_sweep(tmp_path, "")), progress=False, figures=False)
    meta = json.loads((rep.sweep.output / "sweep.json").read_text())
    prov = meta["provenance"]
    assert len(prov["git_commit"].removesuffix("-dirty")) == 40 and prov["git_dirty"] in (True, False)
    assert prov["git_commit"].endswith("-dirty") == prov["git_dirty"]
    for k in ("python", "numpy", "ompl", "casadi"):
        assert prov["versions"][k], k
    assert prov["host"] and prov["cpu"]
    assert (rep.table["git_commit"] == prov["git_commit"]).all()


def test_scene_numbers_are_yaml_12(tmp_path):
    from framework.problem.scene import load_scene

    text = Path(TWO_LINK).read_text()
    assert "alpha: 0.001" in text
    p = tmp_path / "scene.yaml"
    text = text.replace("alpha: 0.001", "alpha: 1e-3")
    p.write_text(text)
    spec, _ = load_scene(p)
    assert spec.alpha == 0.001
