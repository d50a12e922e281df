"""Asking a Co-Simulation-only FMU for a Model Exchange instance, in FMI 2.0 or 3.0.

The native FMUs that declare no ``<ModelExchange>`` must refuse
``fmi2Instantiate(fmi2ModelExchange)`` and ``fmi3InstantiateModelExchange`` with a
logged reason and no instance (tests/test_fmi3_model_exchange.py).
"""

from __future__ import annotations

import ctypes
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model
from fmpy.fmi3 import FMU3Model

from orchestration.master.fmi import fmi3_logging_callback, logging_callbacks, release


def instantiate_model_exchange(fmu: Path, folder: Path) -> tuple[bool, list[str], object]:
    """Unpack ``fmu`` into ``folder`` and instantiate it for Model Exchange through fmpy,
    by its FMI version: (whether an instance came back, the messages the FMU logged, its
    model description)."""
    md = read_model_description(str(fmu))
    messages: list[str] = []

    def sink(_status: int, text: str) -> None:
        messages.append(text)

    options = {"guid": md.guid, "modelIdentifier": md.coSimulation.modelIdentifier,
               "unzipDirectory": extract(str(fmu), str(folder)), "instanceName": "me"}
    if md.fmiVersion.startswith("3"):
        callback, key = fmi3_logging_callback(sink)
        handle = FMU3Model(**options).fmi3InstantiateModelExchange(
            b"me", md.guid.encode(), b"", False, True, ctypes.c_void_p(key), callback)
        instantiated = bool(handle)
    else:
        callbacks, key = logging_callbacks(sink)
        try:
            FMU2Model(**options).instantiate(callbacks=callbacks)
            instantiated = True
        except Exception as exc:  # fmpy raises a bare Exception when no instance came back
            assert "Failed to instantiate" in str(exc), exc
            instantiated = False
    release(key)
    return instantiated, messages, md
