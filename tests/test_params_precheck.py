"""Parameters declared once (each plug-in's ``Params`` model: type, range, default) and the one
input check of the ``Refiner`` base (framework/base/params.py, framework/planning/refiner.py;
docs/architecture.md, plug-ins)."""

from __future__ import annotations

import inspect
import math
import types
import typing

import annotated_types as at
import numpy as np
import pytest

from framework.base.errors import TripodError
from framework.base.registry import REFINERS, SEEDERS
from framework.base.status import Status
from framework.motion.trajectory import Trajectory
from framework.planning.refiner import Refiner, RefineResult, input_problem
from framework.problem import Problem
from seeders.wave import descend
from tests.conftest import block_problem

PLUGINS = [(SEEDERS, n) for n in SEEDERS.names()] + [(REFINERS, n) for n in REFINERS.names()]
IDS = [n for _, n in PLUGINS]


def _bounds(annotation: typing.Any) -> list:
    """The range constraints (``Gt``, ``Ge``, ``Lt``, ``Le``) of a value annotated
    ``Annotated[...]`` or ``Annotated[...] | None`` (not those of a list's items)."""
    out = []
    for meta in getattr(annotation, "__metadata__", ()):
        out += [m for m in getattr(meta, "metadata", [meta]) if isinstance(m, at.Gt | at.Ge | at.Lt | at.Le)]
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        for arg in typing.get_args(annotation):
            out += _bounds(arg)
    return out


def _field_bounds(field) -> list:
    return [m for m in field.metadata if isinstance(m, at.Gt | at.Ge | at.Lt | at.Le)] + _bounds(field.annotation)


def _outside(bound) -> tuple[float, str]:
    """A value just outside ``bound`` and the words the message must use."""
    for kind, key, op, step in ((at.Gt, "gt", ">", 0), (at.Ge, "ge", ">=", -1), (at.Lt, "lt", "<", 0),
                                (at.Le, "le", "<=", 1)):
        if isinstance(bound, kind):
            v = getattr(bound, key)
            return v + step, f"must be {op} {v}"
    raise AssertionError(bound)


@pytest.mark.parametrize(("reg", "name"), PLUGINS, ids=IDS)
def test_every_plugin_constructs_from_its_declared_defaults(reg, name):
    cls = reg.get(name)
    fields = cls.Params.model_fields
    obj = cls()
    for key, f in fields.items():
        got = getattr(obj, key)
        if f.default is None:  # a derived default (e.g. gcs's setup_timeout) or None
            continue
        assert (list(got) if isinstance(got, tuple) else got) == f.default, (name, key)
    # the constructor's signature, ``tripod list`` and the sweep schema read the same model
    sig = inspect.signature(cls)
    assert {k: p.default for k, p in sig.parameters.items()} == reg.parameters(name)
    assert all(p.kind is p.KEYWORD_ONLY for p in sig.parameters.values())


@pytest.mark.parametrize(("reg", "name"), PLUGINS, ids=IDS)
def test_out_of_range_values_say_must_be(reg, name):
    cls = reg.get(name)
    checked = 0
    for key, f in cls.Params.model_fields.items():
        for bound in _field_bounds(f):
            bad, words = _outside(bound)
            with pytest.raises(TripodError) as e:
                cls(**{key: bad})
            assert str(e.value) == f"{name}.{key}: {words} (got {bad!r})"
            with pytest.raises(TripodError, match=rf"^{reg.kind} '{name}': params\.{key}: {words} "):
                reg.make(name, **{key: bad})
            checked += 1
    assert checked >= 1, name  # every plug-in declares at least one range


def test_messages_name_the_range_the_type_and_cross_checks():
    with pytest.raises(TripodError, match=r"^blend\.shrink: must be < 1 \(got 2\)$"):
        REFINERS.get("blend")(shrink=2)
    with pytest.raises(TripodError, match=r"^blend\.shrink: expected float \(got 'x'\)$"):
        REFINERS.get("blend")(shrink="x")
    with pytest.raises(TripodError, match=r"^blend\.delta_max: must be a finite number \(got inf\)$"):
        REFINERS.get("blend")(delta_max=math.inf)
    with pytest.raises(TripodError, match=r"^clear\.wall_weights: must have at least 1 item\(s\)"):
        SEEDERS.get("clear")(wall_weights=[])
    with pytest.raises(TripodError, match=r"^prm: need 2 <= milestones <= max_milestones \(got 500, 400\)$"):
        SEEDERS.get("prm")(milestones=500, max_milestones=400)
    with pytest.raises(TripodError, match=r"^swarm\.topology: expected one of 'ring', 'global' \(got 'star'\)$"):
        SEEDERS.get("swarm")(topology="star")
    with pytest.raises(TripodError, match=r"^genetic: unknown parameter 'populaton' \(did you mean 'population'\?\)"):
        SEEDERS.get("genetic")(populaton=10)
    with pytest.raises(TypeError):
        REFINERS.get("blend")(0.2)  # parameters are keywords
    # values are typed and derived attributes follow from them
    assert SEEDERS.get("clear")(wall_weights=(0.0, 0.5)).wall_weights == (0.0, 0.5)
    assert SEEDERS.get("decomposition")(phi_spread_deg=90).phi_spread == pytest.approx(math.pi / 2)
    assert SEEDERS.get("genetic")(population=3, elite=10).elite == 3
    assert SEEDERS.get("gcs")(time_limit=2.0).setup_timeout == 126.0
    assert not SEEDERS.get("prm")(time_limit=1.0).deterministic and SEEDERS.get("prm")().deterministic
    assert REFINERS.get("fir")(samples_per_cell=8).per_cell == 8


def _bad_inputs(p: Problem) -> dict[str, Trajectory]:
    L = p.trajectory(descend(p, np.random.default_rng(1))).lengths
    return {"unsafe": Trajectory(np.array([p.start_lengths, p.goal_lengths])),
            "non_finite": Trajectory(np.vstack([L[:2], [[np.nan] * p.m], L[2:]])),
            "wrong_ends": Trajectory(L[:-3]), "reversed": Trajectory(L[::-1])}


@pytest.fixture(scope="module")
def scenes() -> dict[str, Problem]:
    return {"block_amax": block_problem(amax=2.0), "block": block_problem(), "block_fine_amax": block_problem(L=24, amax=0.5)}


@pytest.mark.parametrize("name", REFINERS.names())
def test_precheck_rejects_bad_input_for_every_refiner(name, scenes):
    r = REFINERS.make(name)
    for scene, p in scenes.items():
        for case, t in _bad_inputs(p).items():
            res = r(p, t)
            assert res.status is Status.input_unsafe, (scene, case, res.message)
            assert res.trajectory is t and res.message.startswith("input returned unchanged: input ")
            assert res.message.removeprefix("input returned unchanged: ") == input_problem(p, t)


def test_reasons_name_what_is_wrong(scenes):
    p = scenes["block"]
    bad = _bad_inputs(p)
    assert input_problem(p, bad["non_finite"]) == "input has 1 point(s) with non-finite lengths"
    assert input_problem(p, bad["wrong_ends"]) == "input does not start at C0 and end at CK"
    assert input_problem(p, bad["unsafe"]).startswith("input is not segment-safe (0 unsafe points, 1 unsafe")
    assert input_problem(p, Trajectory(np.zeros((3, 3)))) == "input has 3 lengths per point, not 2"
    assert input_problem(p, p.trajectory(descend(p, np.random.default_rng(4)))) == ""


@pytest.mark.parametrize("name", REFINERS.names())
def test_needs_amax_returns_the_input_without_an_acceleration_limit(name, scenes):
    r = REFINERS.make(name)
    p = scenes["block"]
    t = p.trajectory(descend(p, np.random.default_rng(2)))
    early = r.precheck(p, t)
    if not r.needs_amax:
        assert early is None
        return
    assert early.status is Status.not_improved and early.trajectory is t
    assert early.message == "without an acceleration limit corners cost nothing; input returned unchanged"
    assert early.info["duration_input"] > 0
    assert r.precheck(scenes["block_amax"], scenes["block_amax"].trajectory(
        descend(scenes["block_amax"], np.random.default_rng(2)))) is None


def test_an_old_style_refiner_gets_the_precheck_too(scenes):
    class Reverser(Refiner):
        """Overrides ``refine`` itself, as plug-ins written before ``improve`` did."""

        name = "reverser"

        def __init__(self, keep: bool = True) -> None:
            self.keep = keep

        def refine(self, problem: Problem, trajectory: Trajectory) -> RefineResult:
            return RefineResult(trajectory, Status.ok, f"kept {len(trajectory)} points")

    r = Reverser()
    assert list(Reverser.Params.model_fields) == ["keep"]
    p = scenes["block_amax"]
    good = p.trajectory(descend(p, np.random.default_rng(3)))
    assert r(p, good).status is Status.ok and r(p, good).message == f"kept {len(good)} points"
    for t in _bad_inputs(p).values():
        assert r(p, t).status is Status.input_unsafe


def test_a_subclass_that_wraps_refine_is_left_alone(scenes):
    class Noted(REFINERS.get("discrete_local")):
        """Wraps a new-style refiner's ``refine`` (calls the base's, then adds a note)."""

        def refine(self, problem: Problem, trajectory: Trajectory) -> RefineResult:
            res = super().refine(problem, trajectory)
            res.info["noted"] = True
            return res

    p = scenes["block"]
    good = p.trajectory(descend(p, np.random.default_rng(5)))
    res = Noted(max_passes=5)(p, good)
    assert res.info["noted"] and res.status is Status.ok and res.info["passes"] <= 5
    assert Noted()(p, _bad_inputs(p)["unsafe"]).status is Status.input_unsafe
