"""Typed plug-in parameters: each seeder and refiner has a pydantic ``Params`` model.

A plug-in class either declares ``class Params(framework.base.params.Params)`` itself or gets one
made from its constructor's signature (annotations and defaults), so the constructor stays
the one place that lists the parameters. ``check_params`` validates a mapping against the
model and answers a bad key or a wrong type with one ``TripodError`` line naming where the
value came from, the key path and the expected type.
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
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(annotation))
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        return " or ".join(type_name(a) for a in typing.get_args(annotation))
    if annotation is type(None):
        return "None"
    return getattr(annotation, "__name__", str(annotation).replace("typing.", ""))


def check_params(model: type[Params], params: dict, where: str) -> dict:
    """Validate ``params`` against ``model``; returns the given keys with checked values.

    ``where`` prefixes the message, e.g. ``"sweep.yaml: seeders[0].params"``.
    """
    known = list(model.model_fields)
    for key in params:
        if key not in known:
            raise TripodError(f"{where}: unknown parameter '{key}'{did_you_mean(key, known)}; "
                              f"known: {', '.join(known) or '(none)'}")
    try:
        checked = model.model_validate(params)
    except ValidationError as e:
        raise TripodError(_message(e, model, where)) from None
    return {k: getattr(checked, k) for k in params}


def _message(err: ValidationError, model: type[Params], where: str) -> str:
    e = err.errors()[0]
    key = str(e["loc"][0]) if e["loc"] else "?"
    f = model.model_fields.get(key)
    if e["type"] in ("value_error", "assertion_error") or f is None:
        return f"{where}.{key}: {e['msg'].removeprefix('Value error, ')} (got {e.get('input')!r})"
    return f"{where}.{key}: expected {type_name(f.annotation)} (got {e.get('input')!r})"


class Plugin:
    """What seeders and refiners share: a ``name`` and a ``Params`` model (declared, or made
    from the constructor's signature when the subclass is defined)."""

    name: str = "abstract"
    Params: typing.ClassVar[type[Params]] = Params

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "Params" not in cls.__dict__:
            cls.Params = params_model(cls)


__all__ = ["Params", "Plugin", "check_params", "params_model", "type_name"]
