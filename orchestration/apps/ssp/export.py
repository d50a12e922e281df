"""``ehss export-ssp``: a scenario's closed loop as a self-contained SSP 1.0 package.

The package holds the scenario's controller and plant with their parameter values and, as
a third component ``source``, an FMU that plays back the scenario's driven inputs (the
trajectory ``x_ref`` .. ``dddx_ref`` and the force profiles' ``F_ext``) exactly as this
project's master samples them on its time grid
(:func:`orchestration.scenario.scenario_inputs`). A third-party master thus runs the
whole closed loop without this project's orchestrator.

Which FMUs (``fmus``, the command's ``--fmus``):

* ``native`` (the default): the native C twins. ``EhssPlant`` and ``EhssController`` become
  ``EhssPlantNative`` and ``EhssControllerNative`` (the same variables and parameters; the
  pythonfmu FMUs' settings ``rk4_core``, ``controller_core`` are dropped), FMUs that are
  native already (``AcmeServoCylinder``) stay, and the source is ``EhssSourceNative`` with
  the scenario's table as its resource. The package then runs in any FMI 2.0 host on Linux
  and Windows with no Python (libcosim, the project's C host, FMPy), gives the same
  numbers bit for bit (tests/test_controller_native.py, tests/test_ssp_native.py) and runs
  10 to 100 times faster. The native source FMU comes from the folder of the scenario's
  FMUs, else from ``fmus/``.
* ``scenario``: the FMUs the scenario names (by default the pythonfmu pair, which need a
  Python with pythonfmu on the host) and the generated pythonfmu source ``EhssSource``.

Each of this project's FMUs in the package is a copy exported with the scenario's values as
its start values (``ehss export-fmu``, :func:`exported_scenario`; a native copy is compiled
from the project's sources for linux64 and win64), and the package's ``.ssv`` binds the
same values. A host that applies ``ParameterBindings`` and one that ignores them (fmpy's
``simulate_ssp`` without a parameter set, fmucontainer) thus run the same system. A
third-party FMU the scenario names is packed as it is, its values in the ``.ssv`` only.

Which FMI version (``fmi``, the command's ``--fmi``): 2 (the default), or 3 for the native
twins' FMI 3.0 twins (``EhssPlantNative3``, ``EhssControllerNative3``,
``EhssSourceNative3``: fmu_common/fmi3.py), with the same numbers bit for bit
(tests/test_fmi3_twins.py); only with ``native`` FMUs, and only for FMUs that have an FMI 3.0
twin (the vendor variant has none). The FMI 3.0 twins are packed as copies too (``ehss
export-fmu --fmi 3``), their start values the scenario's, as the FMI 2.0 FMUs are.

Stepping order recorded for Gauss-Seidel masters: the scenario's order (controller,
plant), then ``source`` last, so each step reads the source's outputs at t_k, as the
master's scenario actions do. Jacobi masters read everything at t_k anyway.
"""

from __future__ import annotations

import dataclasses
import tempfile
from collections.abc import Sequence
from pathlib import Path

from controller_fmu.build import table as controller_table
from fmu_common.fmi3 import fmi3_identifier
from fmu_common.platforms import NATIVE_PLATFORMS
from orchestration.apps.export_fmu import FMI3_KINDS, FMU_KINDS, Values, export_fmu
from orchestration.apps.ssp import FMU_CHOICES
from orchestration.apps.ssp.fmu_info import fmu_component
from orchestration.apps.ssp.model import Connection, SystemDescription
from orchestration.apps.ssp.source_fmu import build_source_fmu
from orchestration.apps.ssp.source_fmu.native import MODEL_IDENTIFIER as SOURCE_NATIVE
from orchestration.apps.ssp.source_fmu.native import native_source_fmu
from orchestration.apps.ssp.source_table import SignalTable
from orchestration.apps.ssp.writer import write_ssp
from orchestration.errors import UserInputError
from orchestration.master.algorithm import time_grid
from orchestration.master.model_description import cached_model_description
from orchestration.master.system import SystemStructure
from orchestration.progress import Progress
from orchestration.resources import fmu_file
from orchestration.scenario import Scenario, build_system, scenario_inputs
from orchestration.scenario.project_models import CONTROLLER, PLANT
from plant_fmu.build import table as plant_table

#: Component name of the generated source FMU inside the package.
SOURCE = "source"


def native_twins() -> dict[str, tuple[str, frozenset[str]]]:
    """pythonfmu model identifier -> (its native twin's, the settings the twin lacks)."""
    return {t.model_identifier: (t.variants["native"].model_identifier,
                                 frozenset(v.name for v in t.variables if v.setting))
            for t in (plant_table(), controller_table())}


def _native_file(identifier: str, beside: Path) -> Path:
    """``<identifier>.fmu`` beside the scenario's FMU, else in ``fmus/``."""
    for path in (beside.parent / f"{identifier}.fmu", fmu_file(f"{identifier}.fmu")):
        if path.is_file():
            return path
    raise UserInputError(f"{identifier}.fmu: not found beside {beside} nor in "
                         f"{fmu_file('')} (run `ehss build`)")


def fmi3_twins() -> dict[str, str]:
    """Model identifier of a pythonfmu FMU or its native twin -> the native twin's FMI 3.0
    twin's."""
    out = {}
    for t in (plant_table(), controller_table()):
        twin = fmi3_identifier(t.variants["native"].model_identifier)
        out.update({t.model_identifier: twin, t.variants["native"].model_identifier: twin,
                    twin: twin})
    return out


def native_scenario(scenario: Scenario, fmi: int = 2) -> Scenario:
    """``scenario`` with the native twins of its pythonfmu plant and controller (settings
    of the pythonfmu FMUs dropped); native FMUs stay. ``fmi`` 3: the FMI 3.0 twins of both
    (UserInputError for an FMU without one)."""
    changes = {}
    for key, params in (("plant", "plant_parameters"), ("controller", "controller_parameters")):
        path = getattr(scenario, f"{key}_fmu")
        identifier = cached_model_description(path).coSimulation.modelIdentifier
        twin = native_twins().get(identifier)
        if fmi == 3:
            if identifier not in fmi3_twins():
                raise UserInputError(f"{scenario.source}: {key}: {path} ({identifier}) has no "
                                     f"FMI 3.0 twin; --fmi 3 packs "
                                     f"{', '.join(sorted(set(fmi3_twins().values())))}")
            changes[f"{key}_fmu"] = _native_file(fmi3_twins()[identifier], path)
        elif twin is None:
            continue
        else:
            changes[f"{key}_fmu"] = _native_file(twin[0], path)
        if twin is not None:
            changes[params] = {k: v for k, v in getattr(scenario, params).items()
                               if k not in twin[1]}
    return dataclasses.replace(scenario, **changes)


def _units(path: Path) -> dict[str, str]:
    md = cached_model_description(path)
    return {v.name: (v.unit or (v.declaredType.unit if v.declaredType else None) or "")
            for v in md.modelVariables}


def source_table(scenario: Scenario, system: SystemStructure) -> tuple[SignalTable,
                                                                       list[Connection]]:
    """The scenario's driven inputs as a table, and the connections from the source."""
    times = time_grid(scenario.n_steps, scenario.step_num, scenario.step_den)
    inputs = scenario_inputs(scenario, times)
    all_vars = [v for s in inputs for v in s.variables]
    columns: dict[str, list[float]] = {}
    units: dict[str, str] = {}
    descriptions: dict[str, str] = {}
    connections: list[Connection] = []
    for sampled in inputs:
        comp = system.components[sampled.component]
        target_units = _units(comp.fmu_path)
        for j, var in enumerate(sampled.variables):
            name = var if all_vars.count(var) == 1 else f"{sampled.component}_{var}"
            columns[name] = sampled.values[:, j].tolist()
            fmu_name = comp.fmu_name(var)
            units[name] = target_units.get(fmu_name, "")
            descriptions[name] = (f"scenario '{scenario.name}': input {var} of "
                                  f"{sampled.component}")
            connections.append(Connection(SOURCE, name, sampled.component, fmu_name))
    table = SignalTable(t0=float(times[0]), h=scenario.step, columns=columns, units=units,
                        descriptions=descriptions)
    return table, connections


def scenario_description(scenario: Scenario, source_fmu: Path,
                         source_connections: list[Connection]) -> SystemDescription:
    """The scenario's system with the source FMU, in FMU variable names (name maps applied)."""
    system = build_system(scenario)
    components = []
    for name in system.stepping_order():
        comp = system.components[name]
        values = {comp.fmu_name(k): v for k, v in comp.parameters.items()}
        components.append(fmu_component(name, comp.fmu_path, values,
                                        where=f"{scenario.source}: {name} parameters"))
    components.append(fmu_component(SOURCE, source_fmu))
    connections = [Connection(c.source, system.components[c.source].fmu_name(c.source_var),
                              c.target, system.components[c.target].fmu_name(c.target_var))
                   for c in system.connections]
    return SystemDescription(
        name=scenario.name, components=components,
        connections=connections + source_connections, start_time=0.0,
        stop_time=scenario.stop_time, step_size=scenario.step, algorithm=scenario.algorithm,
        order=[*system.stepping_order(), SOURCE])



def exported_scenario(scenario: Scenario, folder: Path,
                      platforms: Sequence[str] = NATIVE_PLATFORMS,
                      progress: Progress | None = None) -> Scenario:
    """``scenario`` with each of its FMUs that is one of this project's
    (:data:`~orchestration.apps.export_fmu.FMU_KINDS`, or an FMI 3.0 twin of one:
    :data:`~orchestration.apps.export_fmu.FMI3_KINDS`) replaced by a copy whose start
    values are the scenario's values for it (``ehss export-fmu``), written to
    ``folder/<component>/<model identifier>.fmu``; another FMU stays as it is."""
    system = build_system(scenario)
    changes = {}
    for key in (PLANT, CONTROLLER):
        path = getattr(scenario, f"{key}_fmu")
        identifier = cached_model_description(path).coSimulation.modelIdentifier
        if identifier not in FMU_KINDS and identifier not in FMI3_KINDS:
            continue
        values = Values(key, dict(system.components[key].parameters),
                        f"scenario {scenario.name} ({Path(scenario.source).name})")
        done = export_fmu(values, Path(folder) / key / f"{identifier}.fmu", fmu=identifier,
                          platforms=platforms, progress=progress)
        changes[f"{key}_fmu"] = done.path
    return dataclasses.replace(scenario, **changes)


def export_scenario(scenario: Scenario, dest: Path, fmus: str = "native",
                    platforms: Sequence[str] = NATIVE_PLATFORMS,
                    progress: Progress | None = None, fmi: int = 2) -> Path:
    """Write the SSP package of ``scenario`` to ``dest`` (a ``.ssp`` file) with the FMUs
    ``fmus`` chooses (:data:`FMU_CHOICES`, module docstring) of FMI version ``fmi`` (2 or
    3: module docstring), each of this project's FMUs exported with the scenario's
    values as its start values (:func:`exported_scenario`; ``platforms``: the binaries of
    a native copy); return it. ``progress`` counts
    :data:`~orchestration.apps.export_fmu.EXPORT_STAGES` units per copy."""
    if fmus not in FMU_CHOICES:
        raise UserInputError(f"fmus: expected one of {', '.join(FMU_CHOICES)}, got {fmus!r}")
    if fmi not in (2, 3):
        raise UserInputError(f"fmi: expected 2 or 3, got {fmi!r}")
    if fmi == 3 and fmus != "native":
        raise UserInputError("--fmi 3: only the native FMUs have FMI 3.0 twins (--fmus native)")
    if fmus == "native":
        scenario = native_scenario(scenario, fmi)
    source_beside = scenario.controller_fmu
    with tempfile.TemporaryDirectory(prefix="ehss_export_") as tmp:
        scenario = exported_scenario(scenario, Path(tmp) / "fmus", platforms, progress)
        system = build_system(scenario)
        table, source_connections = source_table(scenario, system)
        if fmus == "native":
            built = _native_file(SOURCE_NATIVE if fmi == 2 else fmi3_identifier(SOURCE_NATIVE),
                                 source_beside)
            source_fmu = native_source_fmu(table, built, Path(tmp))
        else:
            source_fmu = build_source_fmu(table, Path(tmp))
        description = scenario_description(scenario, source_fmu, source_connections)
        return write_ssp(description, Path(dest))
