"""The experiment harness: sweep files, the runner and its executors, the result store."""

from framework.experiment.schema import Sweep, load_sweep

__all__ = ["Sweep", "load_sweep"]
