"""System structure: components (FMUs), their parameter values and name maps, connections.

The setup phase of the master (after libcosim's ``system_structure``): *what* is
simulated, independent of how a scenario file spells it and of how it is stepped; it runs
no model code and can serve many runs. The SSP importer (``orchestration/apps/ssp``) and
the scenario loader both produce a :class:`SystemStructure`;
:mod:`orchestration.master.model_description` checks one against the FMUs' model
descriptions; :mod:`orchestration.master.execution` runs one.

Variable names in connections, parameters and action targets are *canonical* names, those
the system is written in (for this project's FMUs, the names of the interface contract,
``docs/interfaces.md``). A component's ``name_map`` translates a canonical name into the
name its FMU actually uses, so an FMU with other variable names takes a component's place
without a code change.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from orchestration.errors import UserInputError


@dataclass
class Component:
    """One FMU instance in the system.

    Attributes:
        name: instance name, unique in the system (used in result columns ``name.var``).
        fmu_path: path of the ``.fmu`` file.
        parameters: canonical variable name -> start value (float, int or bool) set before
            initialisation.
        name_map: canonical name -> the FMU's own variable name, for renamed variables only.
        sources: canonical parameter name -> (file, key): where its value is written (a
            scenario, a preset it includes), so that a refused value is reported naming
            that file and key; a parameter without one is reported with the run's context.
    """

    name: str
    fmu_path: Path
    parameters: dict[str, float | int | bool] = field(default_factory=dict)
    name_map: dict[str, str] = field(default_factory=dict)
    sources: dict[str, tuple[str, str]] = field(default_factory=dict)

    def fmu_name(self, canonical: str) -> str:
        """The FMU's own name of the canonical variable ``canonical``."""
        return self.name_map.get(canonical, canonical)


@dataclass(frozen=True)
class Connection:
    """A Real output of one component feeding a Real input of another (canonical names).

    The input gets ``factor * output + offset`` (a linear transformation, as SSP's
    ``ssc:LinearTransformation``); the default 1, 0 copies the output's bits unchanged.
    """

    source: str
    source_var: str
    target: str
    target_var: str
    factor: float = 1.0
    offset: float = 0.0

    def __str__(self) -> str:
        text = f"{self.source}.{self.source_var} -> {self.target}.{self.target_var}"
        if self.factor != 1.0 or self.offset != 0.0:
            text += f" (x {self.factor!r} + {self.offset!r})"
        return text


@dataclass
class SystemStructure:
    """Components and connections; ``order`` is the Gauss-Seidel stepping order.

    ``order`` defaults to the components' insertion order.
    """

    components: dict[str, Component] = field(default_factory=dict)
    connections: list[Connection] = field(default_factory=list)
    order: list[str] = field(default_factory=list)

    def add_component(self, component: Component) -> Component:
        """Add ``component`` (its name must be new) and append it to the stepping order."""
        if component.name in self.components:
            raise ValueError(f"component {component.name!r} is already in the system")
        self.components[component.name] = component
        self.order.append(component.name)
        return component

    def connect(self, source: str, source_var: str, target: str, target_var: str,
                factor: float = 1.0, offset: float = 0.0) -> None:
        """Connect ``source.source_var`` (output) to ``target.target_var`` (input), which
        gets ``factor * output + offset``."""
        self.connections.append(Connection(source, source_var, target, target_var,
                                           factor, offset))

    def set_start_values(self, values: Mapping[str, Mapping[str, float | int | bool]]
                         ) -> None:
        """Set ``values`` (component -> canonical name -> value) over the components'
        parameters, as FMPy's ``start_values``; a value set here is reported as the run's,
        not at the file and key a scenario wrote it in. An unknown component is a
        ``UserInputError``."""
        for comp, given in values.items():
            if comp not in self.components:
                raise UserInputError(f"start_values: no component {comp!r} (expected one "
                                     f"of {', '.join(self.components)})")
            self.components[comp].parameters.update(given)
            for name in given:  # set here, not where the scenario wrote it
                self.components[comp].sources.pop(name, None)

    def with_start_values(self, values: Mapping[str, Mapping[str, float | int | bool]]
                          ) -> SystemStructure:
        """A copy of this system with ``values`` set as :meth:`set_start_values` sets them
        (the same FMU files and connections; this system is left as it is)."""
        copy = SystemStructure(
            {n: dataclasses.replace(c, parameters=dict(c.parameters),
                                    sources=dict(c.sources))
             for n, c in self.components.items()},
            list(self.connections), list(self.order))
        copy.set_start_values(values)
        return copy

    def stepping_order(self) -> list[str]:
        """Component names in stepping order (every component exactly once)."""
        rest = [name for name in self.components if name not in self.order]
        return [name for name in self.order if name in self.components] + rest
