"""Registries of seeders and refiners: a name -> a lazily imported "module:Class".

Importing the framework never imports OMPL or CasADi: an entry is imported when it is
first used. Other packages add entries through the entry-point groups ``tripod.seeders``
and ``tripod.refiners``.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import Any

from framework.base.errors import TripodError, did_you_mean
from framework.base.params import Params, check_params, params_model
from framework.base.validation import parse_scalar


class Registry:
    def __init__(self, kind: str, group: str, builtins: dict[str, str]) -> None:
        self.kind, self.group = kind, group
        self._entries: dict[str, str] = dict(builtins)
        self._plugins_loaded = False

    def register(self, name: str, target: str | type) -> None:
        """Add ``name`` -> ``"module:Class"`` (or a class)."""
        self._entries[name] = target

    def _load_plugins(self) -> None:
        if self._plugins_loaded:
            return
        self._plugins_loaded = True
        from importlib.metadata import entry_points  # ~20 ms: only when a name is not built in

        for ep in entry_points(group=self.group):
            self._entries.setdefault(ep.name, ep.value)

    def missing(self, name: str) -> tuple[list[str], str]:
        """Modules that plug-in ``name`` needs (its class's ``requires``) and are not
        installed, with the class's ``install`` hint; found without importing them."""
        cls = self.get(name)
        missing = [mod for mod in getattr(cls, "requires", ()) if importlib.util.find_spec(mod) is None]
        return missing, getattr(cls, "install", "")

    def check_available(self, name: str) -> None:
        """A clear error when ``name`` needs a module that is not installed."""
        missing, hint = self.missing(name)
        if missing:
            raise TripodError(f"{self.kind} '{name}' needs {', '.join(missing)}, which is not installed: "
                              f"{hint or 'pip install ' + ' '.join(missing)}")

    def names(self) -> list[str]:
        self._load_plugins()
        return sorted(self._entries)

    def __contains__(self, name: str) -> bool:
        self._load_plugins()
        return name in self._entries

    def get(self, name: str) -> type:
        """The class registered as ``name``; an unknown name lists the known ones. Installed
        entry points are read only for a name that is not built in (they never replace one)."""
        if name not in self._entries:
            self._load_plugins()
        if name not in self._entries:
            raise TripodError(
                f"unknown {self.kind} '{name}'{did_you_mean(name, self._entries)}; known: {', '.join(self.names())}"
            )
        target = self._entries[name]
        if isinstance(target, str):
            mod, _, attr = target.partition(":")
            try:
                target = getattr(importlib.import_module(mod), attr)
            except (ImportError, AttributeError) as e:
                raise TripodError(f"{self.kind} '{name}' cannot be loaded from '{self._entries[name]}': {e}") from None
            self._entries[name] = target
        return target

    def params_model(self, name: str) -> type:
        """The pydantic ``Params`` model of ``name`` (made from its constructor if it has none)."""
        cls = self.get(name)
        model = getattr(cls, "Params", None)
        return model if isinstance(model, type) and issubclass(model, Params) else params_model(cls)

    def check(self, name: str, params: dict, where: str | None = None) -> dict:
        """Checked parameters of ``name`` (``TripodError`` naming ``where``, the key and the type)."""
        return check_params(self.params_model(name), params, where or f"{self.kind} '{name}': params")

    def make(self, name: str, where: str | None = None, **params: Any):
        """An instance of ``name`` with checked constructor parameters; bad ones are named."""
        cls = self.get(name)
        where = where or f"{self.kind} '{name}': params"
        self.check_available(name)
        checked = self.check(name, params, where)
        try:
            return cls(**checked)
        except TripodError as e:
            raise TripodError(f"{where}: {e}") from None
        except (TypeError, ValueError) as e:
            raise TripodError(f"{where}: bad parameters {params}: {e}") from None

    def parameters(self, name: str) -> dict[str, Any]:
        """Parameters and their defaults (for ``tripod list``)."""
        return {k: (None if f.is_required() else f.default) for k, f in self.params_model(name).model_fields.items()}


SEEDERS = Registry(
    "seeder",
    "tripod.seeders",
    {
        "wave": "seeders.wave:WaveSeeder",
        "prm": "seeders.prm:PRMSeeder",
        "genetic": "seeders.genetic:GeneticSeeder",
        "swarm": "seeders.swarm:SwarmSeeder",
        "decomposition": "seeders.decomposition:DecompositionSeeder",
        # planners under the drive limits (docs/duration_refiners.md)
        "clear": "seeders.clear:ClearSeeder",
        "turn_wavefront": "seeders.turn_wavefront:TurnWavefrontSeeder",
        # OMPL's optimal planners as peers; they return raw, off-grid paths
        "ompl_rrtstar": "seeders.ompl_peers:RRTstarSeeder",
        "ompl_bitstar": "seeders.ompl_peers:BITstarSeeder",
        "ompl_aorrtc": "seeders.ompl_peers:AORRTCSeeder",
        "ompl_prmstar": "seeders.ompl_peers:PRMstarSeeder",
        # Drake's GCS over a box cover of B (optional: pip install -e '.[gcs]')
        "gcs": "seeders.gcs:GcsSeeder",
    },
)

REFINERS = Registry(
    "refiner",
    "tripod.refiners",
    {
        "discrete_local": "optimisers.discrete_local:DiscreteLocalRefiner",
        "casadi": "optimisers.casadi_relaxation:CasadiRefiner",
        # duration under the drive limits (docs/dynamics.md)
        "blend": "optimisers.blend:BlendRefiner",
        "fir": "optimisers.fir:FirRefiner",
        "casadi_time": "optimisers.casadi_time:CasadiTimeRefiner",
        # Drake's convex restriction over a box corridor (docs/gcs.md)
        "gcs_corridor": "optimisers.gcs_corridor:GcsCorridorRefiner",
    },
)


def parse_spec(text: str) -> tuple[str, dict]:
    """``NAME:key=value:key=value`` -> (name, params); values parsed as YAML 1.2 scalars
    (``1e-3`` is a number)."""
    name, *pairs = text.split(":")
    params: dict[str, Any] = {}
    for pair in pairs:
        if "=" not in pair:
            raise TripodError(f"'{text}': expected NAME:key=value[:key=value...], got '{pair}'")
        k, v = pair.split("=", 1)
        params[k.strip()] = parse_scalar(v)
    return name.strip(), params
