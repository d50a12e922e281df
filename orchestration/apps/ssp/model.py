"""In-memory description of an SSP 1.0 system: components, connections, parameter values.

This is the neutral form that :mod:`orchestration.apps.ssp.writer` turns into a package and
:mod:`orchestration.apps.ssp.reader` reads back. It knows nothing of FMI calls or of the
project's master; adapters convert it to and from the master's system structure.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

#: SSP / FMI scalar type names that this package reads and writes.
SCALAR_TYPES: tuple[str, ...] = ("Real", "Integer", "Boolean", "String")

#: The step semantics a package can request of a master (recorded as an annotation).
ALGORITHMS: tuple[str, ...] = ("jacobi", "gauss-seidel")

ParameterValue = float | int | bool | str


@dataclass(frozen=True)
class Connector:
    """One variable of a component that is visible in the system.

    ``kind`` is ``"input"``, ``"output"`` or ``"parameter"``; ``type`` one of
    :data:`SCALAR_TYPES`; ``unit`` the FMU's unit name (SI), or ``None``.
    """

    name: str
    kind: str
    type: str = "Real"
    unit: str | None = None


@dataclass
class Component:
    """One FMU instance of the system.

    ``fmu`` is the FMU file on disk: the file to copy into ``resources/`` when writing, the
    extracted file when reading. ``parameters`` maps FMU variable names (relative to the
    component, as SSP 1.0 component-level bindings require) to their values; the Python
    type of each value carries the SSP type (``float`` Real, ``int`` Integer, ``bool``
    Boolean, ``str`` String).
    """

    name: str
    fmu: Path
    connectors: list[Connector] = field(default_factory=list)
    parameters: dict[str, ParameterValue] = field(default_factory=dict)


@dataclass(frozen=True)
class Connection:
    """A signal from ``start_element.start_connector`` to ``end_element.end_connector``;
    the end gets ``factor * start + offset`` (SSP's ``ssc:LinearTransformation``)."""

    start_element: str
    start_connector: str
    end_element: str
    end_connector: str
    factor: float = 1.0
    offset: float = 0.0


@dataclass
class SystemDescription:
    """A closed system of FMU components with its default experiment.

    Times in s; ``stop_time`` is ``None`` when the package declares none.
    ``step_size`` is the communication step and ``step_origin`` what declared it (empty:
    nobody, the import's default), ``algorithm`` one of
    :data:`ALGORITHMS`, ``order`` the component names in the order a Gauss-Seidel master
    steps them (and in which a Jacobi master may step them). ``parameter_set`` names the
    SSP parameter set that carries every component's values (ecos applies a set by name).
    """

    name: str
    components: list[Component]
    connections: list[Connection]
    start_time: float = 0.0
    stop_time: float | None = 1.0
    step_size: float = 1e-3
    step_origin: str = ""
    algorithm: str = "gauss-seidel"
    order: list[str] = field(default_factory=list)
    parameter_set: str = "scenario"

    def component(self, name: str) -> Component:
        """The component called ``name``; ``KeyError`` when there is none."""
        for comp in self.components:
            if comp.name == name:
                return comp
        raise KeyError(name)
