"""The co-simulation master, one module per concept (after libcosim); it knows no TOML and
no model: what it is told of an FMU beyond its model description comes in as data.

- :mod:`.system`: the system structure (components, parameters, name maps, connections);
- :mod:`.model_description`: the FMUs' model descriptions and the load-time checks;
- :mod:`.validation`: one FMU's problems as a list (``ehss validate``: fmpy's
  ``validate_fmu``, loadability, an interface contract given as data);
- :mod:`.rules`: ``ModelRules``, what an FMU refuses beyond its model description, handed
  to the checks by model identifier;
- :mod:`.fmi`: the raw FMI calls, the one logger, FMU instances, status to exception;
- :mod:`.algorithm`: the time grid and the fixed-step Gauss-Seidel / Jacobi steps, with
  the C loop in :mod:`.native_loop` (``loop.c``);
- :mod:`.execution`: the runner: instantiate; a run compiled once (``CompiledRun``),
  then initialised, run chunk by chunk and collected as often as asked; the runners kept
  between runs (``ScenarioRunner``);
- :mod:`.observers`: what watches the record between chunks (NaN check, progress) and the
  real-time pacer;
- :mod:`.actions`: the driven inputs (trajectories, force profiles; a scenario's input
  profiles) sampled on the grid.
"""
