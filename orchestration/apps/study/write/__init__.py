"""Write: the report and its figures, from the results file alone. Report, sections,
explanations, figures, Markdown helpers and the study directory's layout (see the package
docstring of :mod:`orchestration.apps.study` for the map)."""
