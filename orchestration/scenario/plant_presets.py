"""Plant presets: named plant parameter values, ``<name>.toml`` files, read and written here.

A plant preset holds ``kind = "plant"``, a ``description``, optionally the
``parameter_set`` its values complete (``paper`` or ``realistic_valve``, docs/plant.md),
and a ``[parameters]`` table of plant FMU parameters (SI units). A scenario names one as
``[plant] preset = "<name>"``, looked up like a controller preset: the ``presets/``
folder beside the scenario file, then ``scenarios/presets``. The scenario's plant values
are merged in this order: the parameter set (the scenario's, else the preset's), the
preset's parameters, then ``[plant.parameters]`` and the spring and sensor tables.
``ehss fit`` writes its fitted values as such a preset (docs/fit.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from orchestration.errors import UserInputError
from orchestration.scenario import schema as sch
from orchestration.scenario.presets import _toml_value, find_preset, preset_folders

#: The value of ``kind`` that marks a plant preset (a controller preset has ``algorithm``).
PLANT_KIND = "plant"

PLANT_PRESET_SCHEMA = sch.Table(fields={
    "kind": sch.String(choices=(PLANT_KIND,), required=True),
    "description": sch.String(default=""),
    "parameter_set": sch.String(),
    "parameters": sch.Map(default=dict)})


@dataclass(frozen=True)
class PlantPreset:
    """A validated plant preset file: its name (the file's stem), path, description, the
    parameter set it completes (None: the plant's defaults) and its plant parameters."""

    name: str
    path: Path
    description: str
    parameter_set: str | None
    parameters: dict[str, Any]


def read_plant_preset(path: Path) -> PlantPreset:
    """Read and validate the plant preset ``path``; every problem in one ``UserInputError``
    (a controller preset named as a plant preset is refused as such)."""
    path = Path(path)
    raw = sch.read_toml(path)
    if "kind" not in raw and "algorithm" in raw:
        raise UserInputError(f"{path}: key 'algorithm': this is a controller preset, expected "
                             f"a plant preset (kind = \"plant\")")
    problems: list[str] = []
    data = PLANT_PRESET_SCHEMA.check(raw, "", problems)
    if problems:
        raise UserInputError(str(path), problems)
    return PlantPreset(path.stem, path, data["description"], data.get("parameter_set"),
                       dict(data["parameters"]))


def plant_preset(name: str, base_dir: Path, key: str, problems: list[str]
                 ) -> PlantPreset | None:
    """The plant preset ``name`` for a scenario in ``base_dir`` (scenario ``key`` named
    it), or None with a problem appended when there is no such file."""
    folders = preset_folders(base_dir)
    path = find_preset(name, folders)
    if path is None:
        known = sorted({p.stem for d in folders if d.is_dir() for p in d.glob("*.toml")
                        if _is_plant_preset(p)})
        problems.append(f"key '{key}': no plant preset {name!r} (known: "
                        f"{', '.join(known) or 'none'})")
        return None
    try:
        return read_plant_preset(path)
    except UserInputError as exc:
        problems.append(f"key '{key}': {exc}")
        return None


def _is_plant_preset(path: Path) -> bool:
    try:
        return sch.read_toml(path).get("kind") == PLANT_KIND
    except (UserInputError, OSError):
        return False


def write_plant_preset(name: str, description: str, parameters: Mapping[str, float],
                       header: list[str], preset_dir: Path,
                       parameter_set: str | None = None) -> Path:
    """Write ``preset_dir/<name>.toml`` (``header`` lines as comments); return its path.

    ``name`` must be a plain file name (``UserInputError`` otherwise)."""
    if not sch.is_file_name(name):
        raise UserInputError(f"preset name {name!r}: expected a plain file name (1 to 100 "
                             f"printable characters, no / \\ : * ? \" < > |)")
    preset_dir = Path(preset_dir)
    preset_dir.mkdir(parents=True, exist_ok=True)
    lines = [f"# {h}" for h in header]
    lines += [f"kind = {_toml_value(PLANT_KIND)}", f"description = {_toml_value(description)}"]
    if parameter_set is not None:
        lines.append(f"parameter_set = {_toml_value(parameter_set)}")
    lines += ["", "[parameters]"]
    lines += [f"{k} = {_toml_value(float(v))}" for k, v in parameters.items()]
    path = preset_dir / f"{name}.toml"
    path.write_text("\n".join(lines) + "\n")
    return path
