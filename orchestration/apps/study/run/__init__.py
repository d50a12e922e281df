"""Run: the closed-loop runs through the FMUs. The session over one FMU pair, one run
judged, the tuning search, the tuned presets, the stability margins and the study's
pipeline (see the package docstring of :mod:`orchestration.apps.study` for the map)."""
