"""Probe run inside a fresh virtual environment that has fmpy but not this project.

Usage: ``python fresh_venv_probe.py PACKAGE.ssp STOP STEP FMU...``. Imports only the
standard library, fmpy and ``fmpy_slave.py`` beside it (never ``orchestration``,
``plant_fmu`` or ``pythonfmu``: the pythonfmu FMUs carry their own copy). For every FMU
it validates the model description, instantiates it, takes ten 1 ms steps and reads
which core it runs (its ``*_core_active`` variables: 1 = Python, 2 = compiled C); then it
runs the package in fmpy's SSP runner with the package's own parameter sets. Prints one
JSON object on stdout.
"""

from __future__ import annotations

import importlib.util
import json
import shutil
import sys


def probe_fmu(path: str) -> dict:
    """Validate, instantiate and step one FMU; return what happened."""
    from fmpy.validation import validate_fmu
    from fmpy_slave import initialised_slave  # beside this script (tests/support)

    problems = validate_fmu(path)
    md, fmu, unzip = initialised_slave(path, "probe")
    outputs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    for k in range(10):
        fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
    values = fmu.getReal([v.valueReference for v in outputs])
    cores = [v for v in md.modelVariables if v.name.endswith("_core_active")]
    active = fmu.getInteger([v.valueReference for v in cores]) if cores else []
    fmu.terminate()
    fmu.freeInstance()
    shutil.rmtree(unzip, ignore_errors=True)
    return {"model": md.coSimulation.modelIdentifier, "problems": problems,
            "outputs": dict(zip([v.name for v in outputs], values, strict=True)),
            "cores": dict(zip([v.name for v in cores], active, strict=True))}


def run_package(ssp: str, stop: float, step: float) -> list[float]:
    """The package in fmpy's SSP runner; returns the plant's position trace, m."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    ssd = read_ssd(ssp)
    params = [Parameter(name=f"{e.name}.{p.name}", type=p.type, value=p.value)
              for e in ssd.system.elements for b in e.parameterBindings
              for s in b.parameterValues for p in s.parameters]
    result = simulate_ssp(ssp, stop_time=stop, step_size=step,
                          parameter_set=ParameterSet(name="scenario", parameters=params))
    return [float(x) for x in result["plant.x"]]


def main(argv: list[str]) -> int:
    ssp, stop, step, *fmus = argv
    isolated = {name: importlib.util.find_spec(name) is None
                for name in ("orchestration", "plant_fmu", "controller_fmu", "pythonfmu")}
    report = {"python": sys.version.split()[0], "isolated": isolated,
              "fmus": [probe_fmu(path) for path in fmus],
              "package_x": run_package(ssp, float(stop), float(step))}
    json.dump(report, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
