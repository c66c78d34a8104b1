"""Typed plug-in parameters: each seeder and refiner has a pydantic ``Params`` model.

A plug-in class declares ``class Params(framework.base.params.Params)``: each parameter once,
with its type, range (``Field(gt=..., lt=...)``) and default. The constructor, ``tripod list``
and the sweep schema all read that model. A third-party class that writes its own constructor
instead gets a model made from its signature. ``check_params`` validates a mapping against the
model and answers a bad key, a wrong type or a value out of range with one ``TripodError``
line naming where the value came from, the key path and what was expected (``must be < 1``).
"""

from __future__ import annotations

import inspect
import typing
from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError, create_model

from framework.base.errors import TripodError, did_you_mean


class Params(BaseModel):
    """Base of the plug-in parameter models: unknown keys are errors, types are strict
    (an int is accepted for a float, nothing is parsed from a string)."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, arbitrary_types_allowed=True)


def params_model(cls: type) -> type[Params]:
    """A ``Params`` model from ``cls.__init__``'s annotated keyword parameters."""
    init = cls.__init__
    try:
        hints = typing.get_type_hints(init)
    except Exception:  # noqa: BLE001 - unresolvable annotations: accept any value
        hints = {}
    fields: dict[str, Any] = {}
    for p in inspect.signature(init).parameters.values():
        if p.name == "self" or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            continue
        default = ... if p.default is inspect.Parameter.empty else p.default
        fields[p.name] = (hints.get(p.name, Any), default)
    return create_model(f"{cls.__name__}Params", __base__=Params, __module__=cls.__module__, **fields)


def type_name(annotation: Any) -> str:
    """``int``, ``float or None``, ``one of 'a', 'b'``: an annotation for a message."""
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:  # a type with its range: the type
        return type_name(typing.get_args(annotation)[0])
    if origin in (list, tuple):
        return f"{origin.__name__} of " + " or ".join(type_name(a) for a in typing.get_args(annotation)
                                                     if a is not Ellipsis)
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(annotation))
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        return " or ".join(type_name(a) for a in typing.get_args(annotation))
    if annotation is type(None):
        return "None"
    return getattr(annotation, "__name__", str(annotation).replace("typing.", ""))


def validate_params(model: type[Params], params: dict, where: str) -> Params:
    """``params`` checked against ``model``: the model instance (defaults filled in), or one
    ``TripodError`` line: ``where.key: must be < 1 (got 2)``, ``where.key: expected int (got
    'abc')``, an unknown key with the nearest known one."""
    known = list(model.model_fields)
    for key in params:
        if key not in known:
            raise TripodError(f"{where}: unknown parameter '{key}'{did_you_mean(key, known)}; "
                              f"known: {', '.join(known) or '(none)'}")
    try:
        return model.model_validate(params)
    except ValidationError as e:
        raise TripodError(_message(e, model, where)) from None


def check_params(model: type[Params], params: dict, where: str) -> dict:
    """Validate ``params`` against ``model``; returns the given keys with checked values.

    ``where`` prefixes the message, e.g. ``"sweep.yaml: seeders[0].params"``.
    """
    checked = validate_params(model, params, where)
    return {k: getattr(checked, k) for k in params}


def _message(err: ValidationError, model: type[Params], where: str) -> str:
    e = err.errors()[0]
    if not e["loc"]:  # a check across parameters (a model validator)
        return f"{where}: {e['msg'].removeprefix('Value error, ')}"
    key = str(e["loc"][0])
    got = f"(got {e.get('input')!r})"
    f = model.model_fields.get(key)
    if e["type"] in ("value_error", "assertion_error") or f is None:
        return f"{where}.{key}: {e['msg'].removeprefix('Value error, ')} {got}"
    bound = _bound(e["type"], e.get("ctx") or {})
    if bound:
        return f"{where}.{key}: {bound} {got}"
    return f"{where}.{key}: expected {type_name(f.annotation)} {got}"


#: pydantic's range errors -> the words of a message ("must be < 1")
_BOUNDS = {"greater_than": ("gt", "must be > {}"), "greater_than_equal": ("ge", "must be >= {}"),
           "less_than": ("lt", "must be < {}"), "less_than_equal": ("le", "must be <= {}"),
           "too_short": ("min_length", "must have at least {} item(s)"),
           "too_long": ("max_length", "must have at most {} item(s)")}


def _bound(kind: str, ctx: dict) -> str:
    """The words for a range error (``must be >= 2``), '' for any other error."""
    if kind == "finite_number":
        return "must be a finite number"
    if kind in _BOUNDS:
        key, text = _BOUNDS[kind]
        v = ctx.get(key, "?")
        return text.format(int(v) if isinstance(v, float) and v.is_integer() else v)
    return ""


class Plugin:
    """What seeders and refiners share: a ``name`` and a ``Params`` model, the one place that
    declares each parameter with its type, range and default (docs/architecture.md, plug-ins).

    The constructor follows from the model: ``Plugin.__init__(**params)`` validates the
    keywords through it (a bad one is one ``TripodError`` line) and sets every field as an
    attribute; ``setup`` then derives what the plug-in computes from them. A subclass that
    writes its own ``__init__`` and no ``Params`` (a third-party plug-in) gets a model made
    from that constructor's signature; one that writes neither inherits its parent's.
    """

    name: str = "abstract"
    Params: typing.ClassVar[type[Params]] = Params

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "Params" not in cls.__dict__ and "__init__" in cls.__dict__:
            cls.Params = params_model(cls)
        if cls.__init__ is Plugin.__init__:
            cls.__signature__ = model_signature(cls.Params)

    def __init__(self, **params: Any) -> None:
        checked = validate_params(type(self).Params, params, self.name)
        for key in type(self).Params.model_fields:
            setattr(self, key, getattr(checked, key))
        self.setup()

    def setup(self) -> None:
        """Derived attributes, computed once from the checked parameters (none by default)."""


def model_signature(model: type[Params]) -> inspect.Signature:
    """The keyword-only signature a ``Params`` model gives the constructor (for ``help``)."""
    kw = inspect.Parameter.KEYWORD_ONLY
    return inspect.Signature([
        inspect.Parameter(k, kw, default=inspect.Parameter.empty if f.is_required() else f.default,
                          annotation=f.annotation) for k, f in model.model_fields.items()])


__all__ = ["Params", "Plugin", "check_params", "model_signature", "params_model", "type_name",
           "validate_params"]
