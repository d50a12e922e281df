"""Build SSP components from FMU files: connectors from the model description, typed values.

A value given for a parameter takes the type the FMU declares for it (a scenario's ``0``
for a Real parameter becomes ``0.0``), since masters such as ecos set a parameter through
the setter of its SSP type. Names the FMU does not have are reported as user errors.
"""

from __future__ import annotations

from pathlib import Path

from orchestration.apps.ssp.model import Component, Connector, ParameterValue
from orchestration.errors import UserInputError
from orchestration.master.model_description import Fmi3Variable, cached_model_description

#: Causalities whose start value a parameter binding may set.
SETTABLE_CAUSALITIES: tuple[str, ...] = ("parameter", "input")


def coerce_value(value: object, fmi_type: str, where: str) -> ParameterValue:
    """``value`` as the Python type of ``fmi_type``; ``UserInputError`` naming ``where``."""
    if fmi_type == "Real" and isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    if fmi_type in ("Integer", "Enumeration") and isinstance(value, int | float) \
            and not isinstance(value, bool) and float(value).is_integer():
        return int(value)
    if fmi_type == "Boolean" and isinstance(value, bool):
        return value
    if fmi_type == "String" and isinstance(value, str):
        return value
    raise UserInputError(f"{where}: expected a {fmi_type} value, got {value!r}")


def fmu_component(name: str, fmu: Path, parameters: dict[str, object] | None = None,
                  where: str = "") -> Component:
    """A :class:`Component` for ``fmu`` with every input and output as a connector.

    ``parameters`` maps FMU variable names to values; ``where`` prefixes error messages
    (for example ``"scenario.toml: plant.parameters"``) so that they name file and key.
    """
    try:
        md = cached_model_description(Path(fmu))
    except Exception as exc:  # fmpy raises several types for unreadable files
        raise UserInputError(f"{where or fmu}: cannot read FMU {fmu}: {exc}") from None
    if md.coSimulation is None:
        raise UserInputError(f"{where or fmu}: {fmu} is not a co-simulation FMU")
    # an FMI 3.0 FMU's variables as their FMI 2.0 kinds (Float64: Real, Int32: Integer)
    wrap = Fmi3Variable if md.fmiVersion == "3.0" else (lambda v: v)
    by_name = {v.name: wrap(v) for v in md.modelVariables}
    connectors = [
        Connector(v.name, v.causality, v.type if v.type != "Enumeration" else "Integer",
                  (v.unit or (v.declaredType.unit if v.declaredType else None)) or None)
        for v in by_name.values() if v.causality in ("input", "output")
    ]
    values: dict[str, ParameterValue] = {}
    for key, value in (parameters or {}).items():
        label = f"{where}.{key}" if where else key
        var = by_name.get(key)
        if var is None or var.causality not in SETTABLE_CAUSALITIES:
            known = ", ".join(sorted(v.name for v in md.modelVariables
                                     if v.causality in SETTABLE_CAUSALITIES))
            raise UserInputError(f"{label}: {Path(fmu).name} has no parameter or input "
                                 f"{key!r}; expected one of: {known}")
        values[key] = coerce_value(value, var.type, label)
    return Component(name=name, fmu=Path(fmu), connectors=connectors, parameters=values)
