"""One EhssPlant instance through fmpy with its messages (the tests of the plant's
``rk4_core`` choice, in this process and in fresh interpreters)."""

from __future__ import annotations

import math
from pathlib import Path

from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from orchestration.master.fmi import logging_callbacks, release


class PlantInstance:
    """One instance of a plant FMU through fmpy, instantiated with logging on and its
    messages collected (a fresh FMU2Slave each: freeInstance unloads the library)."""

    def __init__(self, fmu: Path, unzipped: str, name: str = "plant") -> None:
        md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.callbacks, self._key = logging_callbacks(
            lambda status, text: self.messages.append((status, text)))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
        release(self._key)


class Plant(PlantInstance):
    """One EhssPlant instance in initialisation mode, for the ``rk4_core`` choice."""

    def __init__(self, fmu: Path, unzipped: str) -> None:
        super().__init__(fmu, unzipped, "rk4")
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()

    def start(self, rk4_core: int, **params: float) -> int:
        """Set rk4_core and Real parameters, end initialisation; the core in use."""
        self.fmu.setInteger([self.vr["rk4_core"]], [rk4_core])
        for name, value in params.items():
            self.fmu.setReal([self.vr[name]], [value])
        self.fmu.exitInitializationMode()
        return self.fmu.getInteger([self.vr["rk4_core_active"]])[0]

    def run(self, steps: int, k0: int = 0) -> list[list[float]]:
        """``steps`` closed-loop steps from communication point k0 ms."""
        names = ["x", "v", "a", "p1", "p2", "q1", "q2", "xv", "x_meas", "p1_meas"]
        refs = [self.vr[n] for n in names]
        out = []
        for i in range(k0, k0 + steps):
            t = i * 1e-3
            x_meas = self.fmu.getReal([self.vr["x_meas"]])[0]
            u = 30.0 * (0.035 + 0.025 * math.sin(math.pi * t / 2) - x_meas)
            self.fmu.setReal([self.vr["u"]], [u])
            self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=1e-3)
            out.append(self.fmu.getReal(refs))
        return out
