"""Where an exported FMU's start values come from: a preset, a scenario, a fit, ``--set``.

Each source gives a :class:`Values`: the FMU half (``plant`` or ``controller``), the
parameter values in the contract's names (SI units, docs/interfaces.md) and a line naming
their origin, which becomes part of the copy's description.

* :func:`preset_values`: a plant preset (``kind = "plant"``: its parameter set's values,
  then its parameters) or a controller preset (its law as the ``algorithm`` Integer and its
  gains), looked up as a scenario looks them up: ``presets/`` beside ``base_dir``, then the
  shipped ``scenarios/presets``.
* :func:`scenario_values`: every value a scenario sets on the component (its parameter
  set, preset, ``[plant.parameters]``, spring, sensors and the x0 its trajectory starts
  at; the controller's law, preset and parameters): what ``ehss run`` sets after
  ``fmi2SetupExperiment``.
* :func:`fit_values`: the ``value`` of every parameter in a ``fit.json`` of ``ehss fit``
  (``{"parameters": {NAME: {"value": ...}}}``, docs/fit.md).
* :func:`with_sets`: ``NAME=VALUE`` items on top (a TOML value: ``Kv=1.2e-3``,
  ``algorithm=3``).
* :func:`collect_values`: at most one of the three sources, then the items, as
  ``ehss export-fmu`` takes them.
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from orchestration.errors import UserInputError
from orchestration.scenario import CONTROLLER_ALGORITHMS, Scenario, build_system
from orchestration.scenario.plant_presets import plant_preset, read_plant_preset
from orchestration.scenario.presets import find_preset, preset_folders, read_preset

__all__ = ["HALVES", "Values", "collect_values", "fit_values", "preset_values",
           "scenario_values", "with_sets"]

#: The FMU halves an export copies.
HALVES = ("plant", "controller")


@dataclass(frozen=True)
class Values:
    """Start values for a copy of the ``half`` FMU: {parameter: value}, where from, and the
    names given one by one (``--set``), which the export never drops."""

    half: str
    values: dict[str, Any]
    origin: str
    given: frozenset[str] = frozenset()


def _half(half: str) -> str:
    if half not in HALVES:
        raise UserInputError(f"expected plant or controller, got {half!r}")
    return half


def preset_values(half: str, name: str, base_dir: Path | None = None) -> Values:
    """The values of the preset ``name`` for ``half``; UserInputError naming the preset
    file and what is wrong (no such preset, a controller preset named for the plant, a
    value the plant's own check refuses). ``name`` may also be the path of a preset file
    (``DIR/NAME.toml``, e.g. what ``ehss fit -o DIR`` wrote): it is then read from there."""
    base = Path(base_dir) if base_dir is not None else Path.cwd()
    given: Path | None = None
    if name.endswith(".toml"):
        given = base / name
        if not given.is_file():
            raise UserInputError(f"--preset: no preset file {name!r}")
    if _half(half) == "plant":
        from plant_fmu.parameters import PARAMETER_SETS, ParameterError, PlantParameters

        if given is not None:
            preset = read_plant_preset(given)
        else:
            problems: list[str] = []
            found = plant_preset(name, base, "--preset", problems)
            if found is None:
                raise UserInputError(problems[0].replace("key '--preset'", "--preset"))
            preset = found
        values: dict[str, Any] = {}
        if preset.parameter_set is not None:
            if preset.parameter_set not in PARAMETER_SETS:
                raise UserInputError(f"{preset.path}: key 'parameter_set': expected one of "
                                     f"{', '.join(sorted(PARAMETER_SETS))}, got "
                                     f"{preset.parameter_set!r}")
            values.update(PARAMETER_SETS[preset.parameter_set].as_dict())
        values.update(preset.parameters)
        try:
            PlantParameters().with_changes(**values)
        except (ParameterError, TypeError) as exc:
            raise UserInputError(f"{preset.path}: {exc}") from None
        return Values("plant", values, f"plant preset {preset.name} ({preset.path.name})")
    path = given if given is not None else find_preset(name, preset_folders(base))
    if path is None:
        known = sorted({p.stem for d in preset_folders(base) if d.is_dir()
                        for p in d.glob("*.toml")})
        raise UserInputError(f"--preset: no controller preset {name!r} (known: "
                             f"{', '.join(known)})")
    preset = read_preset(path)
    values = {**preset.parameters, "algorithm": CONTROLLER_ALGORITHMS[preset.algorithm]}
    return Values("controller", values,
                  f"controller preset {preset.name} ({preset.algorithm}, {path.name})")


def scenario_values(half: str, scenario: Scenario) -> Values:
    """Every parameter value ``scenario`` sets on its ``half`` component."""
    system = build_system(scenario)
    values = dict(system.components[_half(half)].parameters)
    return Values(half, values, f"scenario {scenario.name} ({Path(scenario.source).name})")


def fit_values(path: Path) -> Values:
    """The fitted plant values of ``path`` (a ``fit.json``); UserInputError naming the
    file and the key for anything but ``{"parameters": {NAME: {"value": number}}}``."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UserInputError(f"{path}: cannot read it as JSON ({exc})") from None
    parameters = data.get("parameters") if isinstance(data, dict) else None
    if not isinstance(parameters, dict) or not parameters:
        raise UserInputError(f"{path}: key 'parameters': expected an object of fitted "
                             f"parameters, {{NAME: {{\"value\": number, ...}}}}")
    values: dict[str, Any] = {}
    for name, entry in parameters.items():
        value = entry.get("value") if isinstance(entry, dict) else None
        if isinstance(value, bool) or not isinstance(value, int | float) \
                or not math.isfinite(value):
            raise UserInputError(f"{path}: key 'parameters.{name}.value': expected a finite "
                                 f"number, got {value!r}")
        values[name] = float(value)
    return Values("plant", values, f"fit {path.name}")


def with_sets(values: Values, items: Sequence[str]) -> Values:
    """``values`` with each ``NAME=VALUE`` of ``items`` applied (a TOML value)."""
    if not items:
        return values
    changed = dict(values.values)
    given = set(values.given)
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name.isidentifier():
            raise UserInputError(f"--set {item!r}: expected NAME=VALUE, NAME a parameter of "
                                 f"the {values.half} FMU")
        try:
            changed[name] = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            raise UserInputError(f"--set {item!r}: expected a number after '='") from None
        given.add(name)
    sets = ", ".join(items)
    origin = f"{values.origin}, --set {sets}" if values.origin else f"--set {sets}"
    return Values(values.half, changed, origin, frozenset(given))


def collect_values(half: str, *, preset: str | None = None, scenario: Scenario | None = None,
                   fit: Path | None = None, sets: Sequence[str] = ()) -> Values:
    """The values of at most one source for ``half`` (the preset named ``preset``, the
    scenario ``scenario``, the ``fit.json`` at ``fit``: plant only; none: no values), then
    the ``NAME=VALUE`` items ``sets`` on top (:func:`with_sets`)."""
    if preset is not None:
        values = preset_values(half, preset)
    elif scenario is not None:
        values = scenario_values(half, scenario)
    elif fit is not None:
        if half != "plant":
            raise UserInputError("--fit: a fit gives plant values; expected export-fmu plant")
        values = fit_values(fit)
    else:
        values = Values(_half(half), {}, "")
    return with_sets(values, sets)
