"""One controller FMU instance driven through fmpy: the contract's units, an instance with
its log, and the paper's sinusoid fed sample by sample (tests of the controller FMUs)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from orchestration.master.fmi import logging_callbacks

CONTRACT_INPUTS = {"x_ref": "m", "dx_ref": "m/s", "ddx_ref": "m/s2", "dddx_ref": "m/s3",
                   "x_meas": "m", "v_meas": "m/s", "a_meas": "m/s2", "p1_meas": "Pa",
                   "p2_meas": "Pa"}
CONTRACT_OUTPUTS = {"u": "V", "e": "m", "s": "m/s2", "v_est": "m/s", "a_est": "m/s2",
                    "phi1_hat": "V/m", "phi2_hat": "V.s/m", "phi3_hat": "V.s2/m",
                    "phi4_hat": "V.s3/m"}



def unzipped(fmu: Path, folder: Path) -> tuple[Any, str]:
    """(model description, unzipped directory) of the FMU ``fmu``, extracted into
    ``folder``."""
    return read_model_description(str(fmu)), extract(str(fmu), str(folder))


class Instance:
    """One FMU2Slave (a new one per instance: freeInstance unloads the library)."""

    def __init__(self, fmu, name: str = "ctl", initialise: bool = True, **params) -> None:
        md, unzipped = fmu
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.messages: list[tuple[int, str]] = []

        self._cb, self._log_key = logging_callbacks(
            lambda status, text: self.messages.append((status, text)))
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                               modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName=name)
        self.slave.instantiate(callbacks=self._cb, loggingOn=True)
        if initialise:
            self.initialise(**params)

    def initialise(self, **params: float) -> None:
        """setupExperiment, parameters, enter/exit initialisation (FMICallException if
        exitInitializationMode fails)."""
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        for key, value in params.items():
            if self.types[key] == "Integer":
                self.slave.setInteger([self.vr[key]], [int(value)])
            else:
                self.slave.setReal([self.vr[key]], [float(value)])
        self.slave.exitInitializationMode()

    def error_code(self) -> int:
        """The Integer local ``controller_error``."""
        return self.slave.getInteger([self.vr["controller_error"]])[0]

    def errors(self) -> list[str]:
        """Messages logged with status fmi2Error (3)."""
        return [m for s, m in self.messages if s == 3]

    def set(self, **values: float) -> None:
        self.slave.setReal([self.vr[k] for k in values], list(values.values()))

    def get(self, *names: str) -> list[float]:
        return self.slave.getReal([self.vr[n] for n in names])

    def close(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()


OUTS = tuple(CONTRACT_OUTPUTS)


def drive(inst: Instance, k0: int, k1: int, h: float = 1e-3) -> list[list[float]]:
    """Feed the paper's sinusoid and a lagging 'measurement' from sample k0 to k1."""
    rows = []
    for k in range(k0, k1):
        t = k * h
        w = math.pi / 2
        inst.set(x_ref=0.035 + 0.025 * math.sin(w * t), dx_ref=0.025 * w * math.cos(w * t),
                 ddx_ref=-0.025 * w * w * math.sin(w * t),
                 dddx_ref=-0.025 * w ** 3 * math.cos(w * t),
                 x_meas=1e-5 * math.floor((0.035 + 0.02 * math.sin(w * t)) / 1e-5 + 0.5),
                 v_meas=0.02 * w * math.cos(w * t), a_meas=-0.02 * w * w * math.sin(w * t),
                 p1_meas=1e6 + 1e5 * math.sin(t), p2_meas=1.5e6)
        inst.slave.doStep(t, h)
        rows.append(inst.get(*OUTS))
    return rows
