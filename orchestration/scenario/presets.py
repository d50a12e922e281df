"""Controller presets: named gain sets, ``<name>.toml`` files, read and written here only.

A preset file holds ``algorithm`` (``asmc``, ``smc`` or ``pid``), ``description`` and a
``[parameters]`` table of controller FMU parameters (docs/master.md). A scenario names
one as ``[controller.<algorithm>] preset = "<name>"``: it is looked up in the
``presets/`` folder beside the scenario file, then in ``scenarios/presets``
(:data:`orchestration.resources.PRESETS_DIR`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from controller_fmu.laws import LAW_CODES
from orchestration.errors import UserInputError
from orchestration.resources import PRESETS_DIR
from orchestration.scenario import schema as sch

#: Controller algorithm names -> the controller FMU's ``algorithm`` Integer: the law
#: registry of the controller's variable table (docs/interfaces.md).
CONTROLLER_ALGORITHMS: dict[str, int] = dict(LAW_CODES)

PRESET_SCHEMA = sch.Table(fields={
    "algorithm": sch.String(choices=tuple(CONTROLLER_ALGORITHMS), required=True),
    "description": sch.String(default=""), "parameters": sch.Map(default=dict)})


@dataclass(frozen=True)
class Preset:
    """A validated preset file: its name (the file's stem), path, algorithm, description
    and controller parameters (in file order)."""

    name: str
    path: Path
    algorithm: str
    description: str
    parameters: dict[str, Any]


def preset_folders(base_dir: Path) -> tuple[Path, Path]:
    """Where a scenario in ``base_dir`` finds presets: ``base_dir/presets``, then the
    shipped ones."""
    return (Path(base_dir) / "presets", PRESETS_DIR)


def find_preset(name: str, folders: Sequence[Path]) -> Path | None:
    """The first ``<folder>/<name>.toml`` that exists, else None (always None for a name
    that is not a plain file name: ``../x`` is looked up nowhere)."""
    if not sch.is_file_name(name):
        return None
    for folder in folders:
        candidate = Path(folder) / f"{name}.toml"
        if candidate.is_file():
            return candidate
    return None


#: Presets already read, by (path, modification time, size): a sweep validates and loads
#: its base scenario once per run, each time naming the same preset files.
_READ: dict[tuple[str, int, int], Preset] = {}


def read_preset(path: Path) -> Preset:
    """Read and validate the preset file ``path``; every problem in one ``UserInputError``.
    A file read before and unchanged since (same modification time and size) is not read
    again; the caller gets its own copy of the parameters."""
    path = Path(path)
    try:
        stat = path.stat()
    except OSError:
        return _read_preset(path)  # the reader names the missing file
    key = (str(path.resolve()), stat.st_mtime_ns, stat.st_size)
    preset = _READ.get(key)
    if preset is None:
        if len(_READ) > 256:
            _READ.clear()
        preset = _READ[key] = _read_preset(path)
    return replace(preset, parameters=dict(preset.parameters))


def _read_preset(path: Path) -> Preset:
    problems: list[str] = []
    data = PRESET_SCHEMA.check(sch.read_toml(path), "", problems)
    if problems:
        raise UserInputError(str(path), problems)
    return Preset(path.stem, path, data["algorithm"], data["description"],
                  dict(data["parameters"]))


def preset_parameters(name: str, base_dir: Path, algorithm: str, key: str,
                      problems: list[str]) -> tuple[dict[str, Any], Path | None]:
    """The parameters of preset ``name`` for a scenario in ``base_dir`` that runs
    ``algorithm`` (scenario ``key`` named it), and the preset file (None if there is
    none); problems are appended, not raised."""
    folders = preset_folders(base_dir)
    path = find_preset(name, folders)
    if path is None:
        known = sorted({p.stem for d in folders if d.is_dir() for p in d.glob("*.toml")
                        if p.is_file()})
        problems.append(f"key '{key}': no preset {name!r} (known: {', '.join(known)})")
        return {}, None
    preset = read_preset(path)
    if preset.algorithm != algorithm:
        problems.append(f"key '{key}': preset {name!r} ({path}) is for {preset.algorithm}, "
                        f"expected one for {algorithm}")
    return dict(preset.parameters), path


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"cannot write {v!r} to a preset")
        return repr(v)
    return json.dumps(str(v))


def write_preset(name: str, algorithm: str, description: str, parameters: Mapping[str, Any],
                 header: list[str], preset_dir: Path = PRESETS_DIR) -> Path:
    """Write ``preset_dir/<name>.toml`` (``header`` lines as comments); return its path.

    ``name`` must be a plain file name (``UserInputError`` otherwise)."""
    if not sch.is_file_name(name):
        raise UserInputError(f"preset name {name!r}: expected a plain file name (1 to 100 "
                             f"printable characters, no / \\ : * ? \" < > |)")
    preset_dir.mkdir(parents=True, exist_ok=True)
    lines = [f"# {h}" for h in header]
    lines += [f"algorithm = {_toml_value(algorithm)}",
              f"description = {_toml_value(description)}", "", "[parameters]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in parameters.items()]
    path = preset_dir / f"{name}.toml"
    path.write_text("\n".join(lines) + "\n")
    return path
