"""A Model Exchange instance of the native plant, driven directly through fmpy's
``FMU2Model``: parameters set before initialisation, then states, inputs and time set in
continuous-time mode, as an ME host does between its solver's steps."""

from __future__ import annotations

import ctypes
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model

from orchestration.master.fmi import logging_callbacks, release

__all__ = ["MePlant", "held_signal"]


def held_signal(times: np.ndarray, u_held: np.ndarray) -> np.ndarray:
    """fmpy's input table of a valve command held over [t_k, t_k+1): a repeated time at
    every step (an input event there, the new value after it), F_ext = 0."""
    tt = np.repeat(times, 2)[1:-1]
    signal = np.zeros(len(tt), dtype=[("time", float), ("u", float), ("F_ext", float)])
    signal["time"] = tt
    signal["u"] = np.repeat(u_held, 2)
    return signal


class MePlant:
    """One ME instance in continuous-time mode; ``messages`` collects its log."""

    def __init__(self, fmu: Path, work: Path, parameters: Mapping[str, float] = (),
                 name: str = "me") -> None:
        self.md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.nx = self.md.numberOfContinuousStates
        self.nz = self.md.numberOfEventIndicators
        #: state names in the order of <Derivatives>, and their derivatives' names
        self.states = [d.variable.derivative.name for d in self.md.derivatives]
        self.derivatives = [d.variable.name for d in self.md.derivatives]
        self.messages: list[str] = []
        self._callbacks, self._key = logging_callbacks(
            lambda _status, text: self.messages.append(text))
        self.fmu = FMU2Model(guid=self.md.guid, unzipDirectory=extract(str(fmu), str(work)),
                             modelIdentifier=self.md.modelExchange.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(callbacks=self._callbacks)
        self.fmu.setupExperiment(startTime=0.0)
        for key, value in dict(parameters).items():
            self.fmu.setReal([self.vr[key]], [float(value)])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.fmu.newDiscreteStates()
        self.fmu.enterContinuousTimeMode()

    def set(self, t: float, y: Sequence[float], u: float, F_ext: float) -> None:
        """Time, the state vector (in :attr:`states` order) and the inputs."""
        self.fmu.setTime(t)
        x = (ctypes.c_double * self.nx)(*y)
        self.fmu.setContinuousStates(x, self.nx)
        self.fmu.setReal([self.vr["u"], self.vr["F_ext"]], [u, F_ext])

    def states_now(self) -> list[float]:
        x = (ctypes.c_double * self.nx)()
        self.fmu.getContinuousStates(x, self.nx)
        return list(x)

    def derivatives_now(self) -> list[float]:
        dx = (ctypes.c_double * self.nx)()
        self.fmu.getDerivatives(dx, self.nx)
        return list(dx)

    def indicators_now(self) -> list[float]:
        z = (ctypes.c_double * self.nz)()
        self.fmu.getEventIndicators(z, self.nz)
        return list(z)

    def directional(self, unknowns: Sequence[str], known: str) -> list[float]:
        """d unknown / d known (seed 1) for each name of ``unknowns``."""
        return self.fmu.getDirectionalDerivative([self.vr[n] for n in unknowns],
                                                 [self.vr[known]], [1.0])

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
        release(self._key)
