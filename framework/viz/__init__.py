"""Looking at results: the robot's motion (``animate``), an interactive HTML report (``report``)
and OMPL's benchmark database for Planner Arena (``export_ompl``). See docs/look.md."""

#: the modules that add a command to ``tripod`` (each has ``add_parser(sub)``)
COMMAND_MODULES = ("framework.viz.animate", "framework.viz.report", "framework.viz.export_ompl")


def add_parsers(sub) -> None:
    """Register ``tripod animate``, ``tripod report`` and ``tripod export-ompl``."""
    import importlib

    for name in COMMAND_MODULES:
        importlib.import_module(name).add_parser(sub)
