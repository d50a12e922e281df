"""``ehss export-fmu``: a copy of a plant or controller FMU whose defaults are given values.

The values come from a plant or controller preset, a scenario, a ``fit.json`` of
``ehss fit`` or ``--set NAME=VALUE`` (:mod:`.values`). The copy is built by the one FMU
builder (:mod:`fmu_common.build`) from the FMU's variable table with those start values
(:meth:`fmu_common.variables.Table.with_starts`), so its modelDescription.xml, the C header
its native binaries are compiled with and the ``_variables.py`` its pythonfmu slave
registers from all hold the same numbers, and the copy gets its own GUID and a description
that says where its values came from (:mod:`.export`). After the build the copy is
instantiated and initialised in a child process and every parameter is read back through
FMPy (:mod:`.readback`); a value the FMU refuses or holds differently stops the export.
An FMI 3.0 copy (``fmi=3``) is the same values in the native FMU's FMI 3.0 twin.
The SSP export packs such copies (:mod:`orchestration.apps.ssp.export`), so a host that
ignores a package's parameter bindings runs the scenario's system all the same.
"""

from orchestration.apps.export_fmu.export import (
    EXPORT_STAGES,
    FMI3_KINDS,
    FMU_KINDS,
    ExportedFmu,
    export_fmu,
)
from orchestration.apps.export_fmu.readback import read_back
from orchestration.apps.export_fmu.values import (
    Values,
    collect_values,
    fit_values,
    preset_values,
    scenario_values,
    with_sets,
)

__all__ = ["EXPORT_STAGES", "FMI3_KINDS", "FMU_KINDS", "ExportedFmu", "Values", "collect_values",
           "export_fmu", "fit_values", "preset_values", "read_back", "scenario_values",
           "with_sets"]
