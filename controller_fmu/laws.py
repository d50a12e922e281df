"""The registry of the control laws and state estimators.

Standard library only: bundled into ``EhssController.fmu`` as ``ehss_controller_core.laws``.
The registry is the variable table's ``algorithm`` and ``estimator`` enumerations
(``controller_fmu/variables.toml``): each item names its FMU code, its module in this
package and the factory there. A law's factory is ``build(config, actuator)``, an
estimator's ``build(config)``. The FMU's ``algorithm`` parameter, the scenarios'
``controller.algorithm`` names (``orchestration/scenario/presets.py``), the study's list of
laws and the docs' list all come from here.

A law object has ``sample(x_meas, x1, x2, x3, x_ref, dx_ref, ddx_ref, dddx_ref) -> u``
(one sample: the measured position, the estimated position, velocity, acceleration [m, m/s,
m/s^2], the reference and its first three derivatives; u [V]), the outputs ``e`` [m],
``s`` [m/s^2], ``u`` [V] and ``phi_hat`` (4 floats), and ``reset``, ``get_state`` /
``set_state`` (a flat list of floats in the order of its ``STATE_NAMES``). An estimator has
``update(x_meas, v_meas, a_meas, p1_meas, p2_meas)``, the estimates ``x1, x2, x3`` and the
same state methods.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ._variables import ENUMERATIONS

__all__ = ["ESTIMATORS", "LAWS", "LAW_CODES", "Entry"]


@dataclass(frozen=True)
class Entry:
    """One registered law or estimator: its name, FMU code, title, meaning and factory."""

    name: str
    value: int
    title: str
    description: str
    module: str
    factory: str

    @property
    def build(self) -> Callable[..., Any]:
        """The factory (the module is imported on first use)."""
        return getattr(importlib.import_module(f".{self.module}", __package__), self.factory)


def _entries(enumeration: str) -> dict[int, Entry]:
    return {value: Entry(name, value, extra.get("title", name), description, extra["module"],
                         extra["factory"])
            for name, value, description, extra in ENUMERATIONS[enumeration]}


#: The control laws by FMU code (the ``algorithm`` parameter).
LAWS: dict[int, Entry] = _entries("algorithm")
#: The state estimators by FMU code (the ``estimator`` parameter).
ESTIMATORS: dict[int, Entry] = _entries("estimator")
#: Law name (as scenarios and the study write it) -> FMU code.
LAW_CODES: dict[str, int] = {entry.name: code for code, entry in LAWS.items()}
