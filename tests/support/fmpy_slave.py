"""One FMI 2.0 co-simulation instance through fmpy, initialised at t = 0.

Imports only the standard library and fmpy, so that the programs run in a fresh virtual
environment without this project (fresh_venv_probe.py) can use it beside the tests.
"""

from __future__ import annotations

from typing import Any

__all__ = ["initialised_slave"]


def initialised_slave(path: str, instance_name: str,
                      unzipdir: str | None = None) -> tuple[Any, Any, str]:
    """(model description, ``FMU2Slave``, extracted folder) of the FMU ``path``: extracted
    (into ``unzipdir`` if given), instantiated as ``instance_name``, its experiment set up
    at t = 0 s and initialisation mode entered and left."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    unzip = str(extract(str(path), unzipdir=unzipdir))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return md, fmu, unzip
