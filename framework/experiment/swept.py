"""Swept values of a sweep file: the ``sweep:`` block's keys and their combinations
(README.md, "Sweeps").

A key is a dotted scene key (``drives.amax``) or ``seeders.NAME.PARAM`` /
``refiners.NAME.PARAM``. The combinations are the Cartesian product of the block, in file
order. A swept *mapping* of a scene key sets its keys one by one, so a list of ``drives``
mappings sweeps limits that go together (``drives: [{amax: 0.1}, {amax: 0.1, jmax: 1.0}]``):
each of its keys is a dotted column of the rows (``drives.amax``, ``drives.jmax``), and a key
that a mapping leaves out keeps the scene's value (its column is empty in those rows).
"""

from __future__ import annotations

import itertools
from typing import Any


def plugin_key(key: str) -> tuple[str, str, str] | None:
    """``seeders.NAME.PARAM`` / ``refiners.NAME.PARAM`` -> (kind, name, param); None for a
    scene key (the scene schema has no key ``seeders`` or ``refiners``)."""
    parts = key.split(".")
    if len(parts) == 3 and parts[0] in ("seeders", "refiners"):
        return parts[0], parts[1], parts[2]
    return None


def flat_combination(combo: dict[str, Any]) -> dict[str, Any]:
    """One combination with every swept mapping of a scene key set key by key
    (``{"drives": {"amax": 0.1}}`` -> ``{"drives.amax": 0.1}``)."""
    out: dict[str, Any] = {}
    for key, v in combo.items():
        if isinstance(v, dict) and plugin_key(key) is None:
            out.update({f"{key}.{k}": x for k, x in v.items()})
        else:
            out[key] = v
    return out


def swept_combinations(sweep: dict[str, list[Any]], flat: bool = True) -> list[dict[str, Any]]:
    """The Cartesian product of ``sweep`` in file order, each combination flattened (with
    ``flat``) or as written."""
    combos = [dict(zip(sweep, vals, strict=True)) for vals in itertools.product(*sweep.values())]
    return [flat_combination(c) for c in combos] if flat else combos


def swept_columns(sweep: dict[str, list[Any]]) -> dict[str, list[Any]]:
    """The row columns the swept values fill and the distinct values of each (file order)."""
    cols: dict[str, list[Any]] = {}
    for combo in swept_combinations(sweep):
        for k, v in combo.items():
            if v not in cols.setdefault(k, []):
                cols[k].append(v)
    return cols
