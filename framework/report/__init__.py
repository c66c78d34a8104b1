"""Looking at results: the robot's motion (``animate``), an interactive HTML report (``report``)
and OMPL's benchmark database for Planner Arena (``export_ompl``). Each module has
``add_parser(sub)`` for ``framework.cli``. See docs/look.md."""
