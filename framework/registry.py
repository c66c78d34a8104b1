"""Registries of seeders and refiners: a name -> a lazily imported "module:Class".

Importing the framework never imports OMPL or CasADi: an entry is imported when it is
first used. Other packages add entries through the entry-point groups ``tripod.seeders``
and ``tripod.refiners``.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
from importlib.metadata import entry_points
from typing import Any

from framework.errors import TripodError, did_you_mean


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
        """The class registered as ``name``; an unknown name lists the known ones."""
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

    def make(self, name: str, **params: Any):
        """An instance of ``name`` with constructor parameters; bad parameters are named."""
        cls = self.get(name)
        check_params(cls, params, f"{self.kind} '{name}'")
        self.check_available(name)
        try:
            return cls(**params)
        except TripodError:
            raise
        except (TypeError, ValueError) as e:
            raise TripodError(f"{self.kind} '{name}': bad parameters {params}: {e}") from None

    def parameters(self, name: str) -> dict[str, Any]:
        """Constructor parameters and their defaults (for ``tripod list``)."""
        sig = inspect.signature(self.get(name).__init__)
        return {
            p.name: (None if p.default is inspect.Parameter.empty else p.default)
            for p in sig.parameters.values()
            if p.name != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
        }


def check_params(cls: type, params: dict, what: str) -> None:
    sig = inspect.signature(cls.__init__)
    if any(p.kind == p.VAR_KEYWORD for p in sig.parameters.values()):
        return
    known = [p for p in sig.parameters if p != "self"]
    for key in params:
        if key not in known:
            raise TripodError(
                f"{what}: unknown parameter '{key}'{did_you_mean(key, known)}; known: {', '.join(known) or '(none)'}"
            )


SEEDERS = Registry(
    "seeder",
    "tripod.seeders",
    {
        "wave": "seeders.wave:WaveSeeder",
        "prm": "seeders.prm:PRMSeeder",
        "genetic": "seeders.genetic:GeneticSeeder",
        "swarm": "seeders.swarm:SwarmSeeder",
        "decomposition": "seeders.decomposition:DecompositionSeeder",
        # OMPL's optimal planners as peers (issue 6); they return raw, off-grid paths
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
        "gcs_corridor": "optimisers.gcs_corridor:GcsCorridorRefiner",
    },
)


def parse_spec(text: str) -> tuple[str, dict]:
    """``NAME:key=value:key=value`` -> (name, params); values parsed as YAML scalars."""
    import yaml

    name, *pairs = text.split(":")
    params: dict[str, Any] = {}
    for pair in pairs:
        if "=" not in pair:
            raise TripodError(f"'{text}': expected NAME:key=value[:key=value...], got '{pair}'")
        k, v = pair.split("=", 1)
        try:
            params[k.strip()] = yaml.safe_load(v)
        except yaml.YAMLError:
            params[k.strip()] = v
    return name.strip(), params
