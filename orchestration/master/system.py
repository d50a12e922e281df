"""System structure: components (FMUs), their parameter values and name maps, connections.

The setup phase of the master (after libcosim's ``system_structure``): *what* is
simulated, independent of how a scenario file spells it and of how it is stepped; it runs
no model code and can serve many runs. The SSP importer (``orchestration/apps/ssp``) and
the scenario loader both produce a :class:`SystemStructure`;
:mod:`orchestration.master.model_description` checks one against the FMUs' model
descriptions; :mod:`orchestration.master.execution` runs one.

Variable names in connections, parameters and action targets are the *canonical* names of
the project's interface contract (``docs/interfaces.md``). A component's
``name_map`` translates a canonical name into the name its FMU actually uses, so a vendor
FMU with other variable names replaces either half without a code change.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

#: Component names of the default system.
CONTROLLER = "controller"
PLANT = "plant"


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

    ``order`` defaults to the components' insertion order. The default system puts the
    controller first so the plant integrates over [t, t + h] with the ``u`` computed from
    the measurements at t (docs/interfaces.md, Timing).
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

    def stepping_order(self) -> list[str]:
        """Component names in stepping order (every component exactly once)."""
        rest = [name for name in self.components if name not in self.order]
        return [name for name in self.order if name in self.components] + rest


#: Default wiring of the two project FMUs (docs/interfaces.md): (source, output, target, input).
DEFAULT_CONNECTIONS: tuple[tuple[str, str, str, str], ...] = (
    (PLANT, "x_meas", CONTROLLER, "x_meas"),
    (PLANT, "v", CONTROLLER, "v_meas"),
    (PLANT, "a", CONTROLLER, "a_meas"),
    (PLANT, "p1_meas", CONTROLLER, "p1_meas"),
    (PLANT, "p2_meas", CONTROLLER, "p2_meas"),
    (CONTROLLER, "u", PLANT, "u"),
)


def default_system(plant_fmu: Path, controller_fmu: Path,
                   plant_name_map: dict[str, str] | None = None,
                   controller_name_map: dict[str, str] | None = None) -> SystemStructure:
    """The project's closed loop: controller then plant, wired as docs/interfaces.md says.

    ``v_meas`` and ``a_meas`` come from the plant's true ``v`` and ``a`` (the controller reads
    them only with ``estimator`` = 0).
    """
    system = SystemStructure()
    system.add_component(Component(CONTROLLER, Path(controller_fmu),
                                   name_map=dict(controller_name_map or {})))
    system.add_component(Component(PLANT, Path(plant_fmu),
                                   name_map=dict(plant_name_map or {})))
    for connection in DEFAULT_CONNECTIONS:
        system.connect(*connection)
    return system
