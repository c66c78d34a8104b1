"""The sweep file (``experiments/*.yaml``): schema and whole-file validation.

Everything is checked before anything runs: the keys and values of the file (pydantic, via
``framework.base.validation``), every scene file it names (with every swept value applied), every
seeder and refiner name and each of their parameter names. Each error names the sweep file,
the key path and the bad value, with a close-match suggestion where one exists.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, field_validator, model_validator

from framework.base.errors import TripodError, did_you_mean
from framework.base.registry import REFINERS, SEEDERS, Registry, parse_spec
from framework.base.validation import Strict, load_yaml, validate
from framework.experiment.swept import (
    flat_combination,
    plugin_key,
    swept_columns,
    swept_combinations,
)
from framework.problem.scene import SceneSpec, apply_overrides, parse_scene


class SeederEntry(Strict):
    """One seeder of the sweep: its registered name, how many trajectories, its parameters."""

    name: str
    n: int = Field(5, ge=1, le=10_000)
    params: dict[str, Any] = {}
    label: str | None = None


class RefinerEntry(Strict):
    name: str
    params: dict[str, Any] = {}


class SceneEntry(Strict):
    """A scene file, optionally renamed and with fixed overrides (dotted keys)."""

    file: str
    name: str | None = None
    set: dict[str, Any] = {}


class ExecutorSpec(Strict):
    kind: Literal["serial", "processes", "dask"] = "serial"
    workers: int = Field(2, ge=1, le=256)
    address: str | None = None
    #: dask LocalCluster only: worker processes (True) or threads of this process (False)
    processes: bool = True

    @model_validator(mode="after")
    def _address_only_for_dask(self):
        if self.address is not None and self.kind != "dask":
            raise ValueError(f"'address' is only for kind: dask (kind is '{self.kind}')")
        return self


class PaperSpec(Strict):
    """The paper's figures and Table 1, made beside the sweep's table."""

    scene: str = "scenes/default.yaml"
    table1: str | None = "scenes/table1.yaml"
    L: int = Field(64, ge=4, le=512)
    family: SeederEntry = SeederEntry(name="prm", n=12)
    refiner: RefinerEntry = RefinerEntry(name="discrete_local")
    seed: int = 0
    figures: bool = True


class SweepSpec(Strict):
    name: str
    output: str | None = None
    seeds: list[int] | int = [0]
    # items are checked one by one in ``load_sweep`` (clearer messages than a union's)
    scenes: list[str | dict] = Field(min_length=1)
    seeders: list[str | dict] = Field(min_length=1)
    refiners: list[list[str | dict]] = [[]]
    #: dotted scene keys, or ``seeders.NAME.PARAM`` / ``refiners.NAME.PARAM``, with their values
    sweep: dict[str, list[Any]] = {}
    executor: ExecutorSpec = ExecutorSpec()
    time_limit: float = Field(300.0, gt=0)
    #: seconds a worker may spend loading/compiling a job's kernels before its timer starts
    warmup_limit: float = Field(600.0, gt=0)
    continuous_check: bool = True
    paper: PaperSpec | None = None

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, v):
        if isinstance(v, int):
            if v < 1:
                raise ValueError("a number of seeds must be >= 1")
            return list(range(v))
        if not v:
            raise ValueError("give at least one seed")
        if len(set(v)) != len(v):
            raise ValueError("seeds repeat")
        return v

    @field_validator("sweep")
    @classmethod
    def _sweep_lists(cls, v):
        for key, values in v.items():
            if not values:
                raise ValueError(f"sweep key '{key}' has an empty list of values")
        return v


# --- the resolved sweep --------------------------------------------------------------------


@dataclass(frozen=True)
class Stage:
    """One refiner of a pipeline: name and parameters."""

    name: str
    params: tuple[tuple[str, Any], ...] = ()

    @property
    def label(self) -> str:
        if not self.params:
            return self.name
        return f"{self.name}(" + ",".join(f"{k}={v}" for k, v in self.params) + ")"

    def make(self):
        return REFINERS.make(self.name, **dict(self.params))


def pipeline_label(stages: tuple[Stage, ...]) -> str:
    """``none`` for the seeds as they are, else the stages joined by ``+``."""
    return "+".join(s.label for s in stages) if stages else "none"


@dataclass
class SceneRef:
    """A scene of the sweep: its label, file, base folder and (override-applied) data."""

    label: str
    file: str
    base: Path
    data: dict
    fixed: dict = field(default_factory=dict)


@dataclass
class Sweep:
    """A validated sweep with every path resolved."""

    name: str
    source: Path
    output: Path
    seeds: list[int]
    scenes: list[SceneRef]
    seeders: list[SeederEntry]
    pipelines: list[tuple[Stage, ...]]
    sweep: dict[str, list[Any]]
    executor: ExecutorSpec
    time_limit: float
    continuous_check: bool
    paper: PaperSpec | None
    spec: SweepSpec
    #: set by the runner (``framework.experiment.provenance.collect``)
    provenance: dict = field(default_factory=dict)
    warmup_limit: float = 600.0

    def combinations(self) -> list[dict[str, Any]]:
        """The product of the ``sweep:`` block, in file order (``swept_combinations``)."""
        return swept_combinations(self.sweep)

    def resolve(self, rel: str) -> Path:
        p = Path(rel)
        return p if p.is_absolute() else (self.source.parent / p)

    def describe(self) -> dict:
        """What ``sweep.json`` records (the source relative to the output folder)."""
        import os

        return {
            "name": self.name, "source": os.path.relpath(self.source.resolve(), self.output),
            "seeds": self.seeds, "scenes": [s.label for s in self.scenes],
            "seeders": [s.model_dump() for s in self.seeders],
            "pipelines": [pipeline_label(p) for p in self.pipelines], "sweep": swept_columns(self.sweep),
            "executor": self.executor.model_dump(), "time_limit": self.time_limit,
            "warmup_limit": self.warmup_limit, "paper": self.paper.model_dump() if self.paper else None,
            "provenance": self.provenance,
        }


def _check_name(reg: Registry, name: str, params: dict, where: str, source: str) -> dict:
    """The name is registered and its parameters have the right names, types and values (the
    plug-in is made once, so a constructor's own checks run before anything else)."""
    if name not in reg:
        raise TripodError(
            f"{source}: {where}.name: unknown {reg.kind} '{name}'{did_you_mean(name, reg.names())}; known: {', '.join(reg.names())}"
        )
    try:
        reg.get(name)
    except TripodError as e:
        raise TripodError(f"{source}: {where}.name: {e}") from None
    try:
        reg.check_available(name)
    except TripodError as e:
        raise TripodError(f"{source}: {where}.name: {e}") from None
    checked = reg.check(name, params, f"{source}: {where}.params")
    reg.make(name, where=f"{source}: {where}.params", **checked)
    return checked


def _stage(item: str | dict, where: str, source: str) -> Stage:
    if isinstance(item, str):
        name, params = parse_spec(item)
    else:
        entry = validate(RefinerEntry, item, f"{source}: {where}")
        name, params = entry.name, dict(entry.params)
    _check_name(REFINERS, name, params, where, source)
    return Stage(name, tuple(sorted(params.items())))


def _scene_ref(item: str | dict, where: str, source: Path) -> SceneRef:
    folder = source.parent
    if isinstance(item, dict) and "mechanism" in item:
        # an inline scene: validated like a scene file, relative paths against the sweep file
        spec = _parse_scene(item, f"{source}: {where}")
        label = spec.name or f"scene{where}"
        return SceneRef(label, "(inline)", folder, item)
    entry = SceneEntry(file=item) if isinstance(item, str) else validate(SceneEntry, item, f"{source}: {where}")
    path = Path(entry.file)
    path = path if path.is_absolute() else folder / path
    if not path.exists():
        raise TripodError(f"{source}: {where}: scene file not found: {path} (paths are relative to the sweep file's folder)")
    data = load_yaml(path)
    if not isinstance(data, dict):
        raise TripodError(f"{source}: {where}: scene file {path} must hold a mapping of keys")
    if entry.set:
        data = apply_overrides(data, entry.set, f"{source}: {where}.set")
    spec = _parse_scene(data, f"{path} (from {source}: {where})")
    label = entry.name or spec.name or path.stem
    return SceneRef(label, entry.file, path.parent, data, dict(entry.set))


def _parse_scene(data: dict, source: str) -> SceneSpec:
    return parse_scene(data, source)


def plugin_overrides(combo: dict[str, Any]) -> tuple[dict, dict[str, dict], dict[str, dict]]:
    """A combination of swept values -> (scene keys, {seeder: params}, {refiner: params})."""
    scene: dict = {}
    over: dict[str, dict[str, dict]] = {"seeders": {}, "refiners": {}}
    for key, v in combo.items():
        pk = plugin_key(key)
        if pk is None:
            scene[key] = v
        else:
            over[pk[0]].setdefault(pk[1], {})[pk[2]] = v
    return scene, over["seeders"], over["refiners"]


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a whole sweep file (nothing runs before this succeeds)."""
    path = Path(path)
    src = str(path)
    spec: SweepSpec = validate(SweepSpec, load_yaml(path), src)
    scenes = [_scene_ref(item, f"scenes[{i}]", path) for i, item in enumerate(spec.scenes)]
    labels = [s.label for s in scenes]
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup:
        raise TripodError(f"{src}: scenes: two scenes are named '{dup[0]}'; give one of them a 'name'")
    seeders = _load_seeders(spec, src)
    pipelines = _load_pipelines(spec, src)
    for key, values in spec.sweep.items():
        if plugin_key(key) is not None:
            _check_plugin_key(key, values, seeders, pipelines, src)
    _check_scene_keys({k: v for k, v in spec.sweep.items() if plugin_key(k) is None}, scenes, src)
    if spec.paper is not None:
        _check_paper(spec.paper, path)
    out = Path(spec.output) if spec.output else Path("../results") / spec.name
    out = out if out.is_absolute() else path.parent / out
    return Sweep(
        name=spec.name, source=path, output=out.resolve(), seeds=list(spec.seeds), scenes=scenes,
        seeders=seeders, pipelines=pipelines, sweep=dict(spec.sweep), executor=spec.executor,
        time_limit=spec.time_limit, continuous_check=spec.continuous_check, paper=spec.paper, spec=spec,
        warmup_limit=spec.warmup_limit,
    )


def _load_seeders(spec: SweepSpec, src: str) -> list[SeederEntry]:
    seeders: list[SeederEntry] = []
    for i, item in enumerate(spec.seeders):
        if isinstance(item, str):
            name, params = parse_spec(item)
            item = SeederEntry(name=name, params=params)
        else:
            item = validate(SeederEntry, item, f"{src}: seeders[{i}]")
        _check_name(SEEDERS, item.name, item.params, f"seeders[{i}]", src)
        seeders.append(item)
    slabels = [s.label or s.name + ("" if not s.params else json.dumps(s.params, sort_keys=True)) for s in seeders]
    if len(set(slabels)) != len(slabels):
        raise TripodError(f"{src}: seeders: the same seeder is listed twice; give one a different 'label'")
    return seeders


def _load_pipelines(spec: SweepSpec, src: str) -> list[tuple[Stage, ...]]:
    pipelines = []
    for i, pipe in enumerate(spec.refiners):
        pipelines.append(tuple(_stage(item, f"refiners[{i}][{j}]", src) for j, item in enumerate(pipe)))
    plabels = [pipeline_label(p) for p in pipelines]
    if len(set(plabels)) != len(plabels):
        raise TripodError(f"{src}: refiners: pipeline '{plabels[[plabels.count(x) > 1 for x in plabels].index(True)]}' is listed twice")
    return pipelines


def _scene_error(sc: SceneRef, values: dict[str, Any], src: str) -> str:
    """The scene's parse error with ``values`` applied ("" when it fits)."""
    try:
        parse_scene(apply_overrides(sc.data, flat_combination(values), src), "scene")
    except TripodError as e:
        return str(e).removeprefix("scene: ")
    return ""


def _check_scene_keys(sweep: dict[str, list[Any]], scenes: list[SceneRef], src: str) -> None:
    """Every combination of swept scene values, all applied, gives a valid scene (a swept
    ``drives.jmax`` beside ``drives.amax``); a value wrong on its own is named alone."""
    for combo in swept_combinations(sweep, flat=False):
        for sc in scenes:
            msg = _scene_error(sc, combo, src)
            if not msg:
                continue
            for key, v in combo.items():  # the same reason, whatever the other values
                if _scene_error(sc, {key: v}, src).split(" (got ")[0] == msg.split(" (got ")[0]:
                    raise TripodError(f"{src}: sweep.{key}: value {v!r} does not fit scene '{sc.label}': {msg}")
            both = ", ".join(f"{k}={v!r}" for k, v in combo.items())
            raise TripodError(f"{src}: sweep: the values {both} together do not fit scene '{sc.label}': {msg}")


def _check_plugin_key(key: str, values: list, seeders: list[SeederEntry], pipelines: list[tuple[Stage, ...]],
                      src: str) -> None:
    """``seeders.NAME.PARAM``: NAME is a seeder (name or label) of the sweep, PARAM one of its
    parameters and every value of the right type and range (refiners likewise)."""
    kind, name, param = plugin_key(key)
    if kind == "seeders":
        reg = SEEDERS
        targets = [(s.name, dict(s.params)) for s in seeders if name in (s.name, s.label)]
        known = sorted({s.name for s in seeders} | {s.label for s in seeders if s.label})
    else:
        reg = REFINERS
        stages = {st for p in pipelines for st in p}
        targets = [(st.name, dict(st.params)) for st in stages if st.name == name]
        known = sorted({st.name for st in stages})
    if not targets:
        raise TripodError(f"{src}: sweep.{key}: no {reg.kind} '{name}' in the sweep's {kind}"
                          f"{did_you_mean(name, known)}; known: {', '.join(known) or '(none)'}")
    where = f"{src}: sweep.{kind}.{name}"
    for v in values:
        for target, params in targets:
            checked = reg.check(target, {**params, param: v}, where)
            reg.make(target, where=where, **checked)


def _check_paper(paper: PaperSpec, path: Path) -> None:
    src = str(path)
    for key in ("scene", "table1"):
        rel = getattr(paper, key)
        if rel is None:
            continue
        p = Path(rel) if Path(rel).is_absolute() else path.parent / rel
        if not p.exists():
            raise TripodError(f"{src}: paper.{key}: scene file not found: {p}")
        parse_scene(load_yaml(p), f"{p} (from {src}: paper.{key})")
    _check_name(SEEDERS, paper.family.name, paper.family.params, "paper.family", src)
    _check_name(REFINERS, paper.refiner.name, paper.refiner.params, "paper.refiner", src)
