"""Validation helpers shared by the scene and sweep schemas (pydantic v2).

Every error names the file, the key path and the bad value, with a close-match suggestion
for misspelt keys.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

from framework.base.errors import TripodError, did_you_mean


class Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """PyYAML's SafeLoader (its libyaml parser where installed, ~10x faster) with YAML 1.2 numbers: ``1e-3``, ``1E5``, ``.5`` and ``+2.0e+1`` are
    floats (YAML 1.1, PyYAML's default, needs a dot and a signed exponent: ``1.0e-3``), ``012``
    is twelve and ``1:30`` a string."""


_NUMBER_TAGS = ("tag:yaml.org,2002:float", "tag:yaml.org,2002:int")
Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag not in _NUMBER_TAGS]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
# YAML 1.2 core schema integers: decimal, 0o octal, 0x hex (no 1.1 sexagesimal 1:30, no 012 octal)
Loader.add_implicit_resolver(
    "tag:yaml.org,2002:int", re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$"), list("-+0123456789"))
Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?
                |[-+]?\.(?:inf|Inf|INF)
                |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."),
)


def _int(loader: yaml.SafeLoader, node: yaml.Node) -> int:
    text = loader.construct_scalar(node)
    return int(text, 0) if text[:2] in ("0o", "0x") else int(text, 10)


Loader.add_constructor("tag:yaml.org,2002:int", _int)


def yaml_load(text_or_stream: Any) -> Any:
    """``yaml.load`` with YAML 1.2 numbers (``Loader``)."""
    return yaml.load(text_or_stream, Loader=Loader)  # noqa: S506 - a SafeLoader subclass


def parse_scalar(text: str) -> Any:
    """One ``key=value`` value as YAML 1.2 (a number, bool, null, list ...); else the text."""
    try:
        return yaml_load(text)
    except yaml.YAMLError:
        return text


class Strict(BaseModel):
    """Base model: unknown keys are errors."""

    model_config = ConfigDict(extra="forbid", arbitrary_types_allowed=True)


def _vocabulary(model: type[BaseModel], seen: set | None = None) -> set[str]:
    """Every field name reachable from ``model`` (for 'did you mean' on unknown keys)."""
    import typing

    seen = seen if seen is not None else set()
    if model in seen:
        return set()
    seen.add(model)
    names: set[str] = set()
    for name, f in model.model_fields.items():
        names.add(f.alias or name)
        stack = [f.annotation]
        while stack:
            t = stack.pop()
            if isinstance(t, type) and issubclass(t, BaseModel):
                names |= _vocabulary(t, seen)
            stack.extend(typing.get_args(t))
    return names


def _models_in(annotation) -> list[type[BaseModel]]:
    import typing

    out, stack = [], [annotation]
    while stack:
        t = stack.pop()
        if isinstance(t, type) and issubclass(t, BaseModel):
            out.append(t)
        else:
            stack.extend(typing.get_args(t))
    return out


def _keys_at(model: type[BaseModel], loc: tuple) -> set[str]:
    """The keys allowed where ``loc`` points (the parent of an unknown key), else empty."""
    models = [model]
    for part in loc:
        if isinstance(part, int):
            continue
        nxt = []
        for m in models:
            f = m.model_fields.get(str(part))
            if f is not None:
                nxt.extend(_models_in(f.annotation))
        if not nxt:
            return set()
        models = nxt
    return {f.alias or n for m in models for n, f in m.model_fields.items()}


def _loc(loc: tuple) -> str:
    parts: list[str] = []
    for p in loc:
        if isinstance(p, int):
            parts.append(f"[{p}]")
        elif "[" in str(p) or "-" in str(p) and not str(p).replace("-", "").isalnum():
            continue  # pydantic's union-branch labels, not keys of the file
        else:
            parts.append(("." if parts else "") + str(p))
    return "".join(parts) or "(top level)"


def format_error(err: ValidationError, model: type[BaseModel], source: str) -> str:
    """One line per problem (the first few), each naming file, key path and bad value."""
    vocab = _vocabulary(model)
    lines = []
    seen = set()
    for e in err.errors():
        loc = tuple(p for p in e["loc"] if not (isinstance(p, str) and (":" in p or "function-" in p or p.startswith(("tagged-union", "union")))))
        path = _loc(loc)
        if e["type"] == "extra_forbidden":
            key = str(loc[-1]) if loc else "?"
            # suggest a key of the same place first, any key of the schema second
            here = _keys_at(model, loc[:-1]) - {key}
            msg = f"{source}: unknown key '{path}'{did_you_mean(key, here) or did_you_mean(key, vocab - {key})}"
        elif e["type"] == "missing":
            msg = f"{source}: missing required key '{path}'"
        else:
            text = e["msg"].removeprefix("Value error, ")
            msg = f"{source}: {path}: {text} (got {e.get('input')!r})"
            if e["type"] == "literal_error" and isinstance(e.get("input"), str):
                import re

                choices = re.findall(r"'([^']*)'", str(e.get("ctx", {}).get("expected", "")))
                msg += did_you_mean(e["input"], choices)
        if msg not in seen:
            seen.add(msg)
            lines.append(msg)
    return "; ".join(lines[:3]) + (f" (and {len(lines) - 3} more)" if len(lines) > 3 else "")


def validate(model: type[BaseModel], data: Any, source: str):
    if data is None:
        raise TripodError(f"{source}: the file is empty (expected a mapping of keys)")
    if not isinstance(data, dict):
        raise TripodError(f"{source}: expected a mapping of keys at the top level (got {type(data).__name__})")
    try:
        return model.model_validate(data)
    except ValidationError as e:
        raise TripodError(format_error(e, model, source)) from None


def load_yaml(path: str | Path) -> Any:
    path = Path(path)
    if not path.exists():
        raise TripodError(f"file not found: {path}")
    try:
        with open(path) as f:
            return yaml_load(f)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise TripodError(f"{path}:{where}: not valid YAML: {problem}") from None
