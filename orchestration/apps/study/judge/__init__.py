"""Judge: what the runs show. Figures of merit, the tuning cost, limit cycles, the
paper's claims and their verdicts, the paper-conditions grid and read access to the
results (see the package docstring of :mod:`orchestration.apps.study` for the map)."""
