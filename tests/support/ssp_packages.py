"""SSP packages written by hand, as other tools write them, around the tiny FMUs.

Each package is the tiny plant (``plant``) and the tiny PD controller (``ctrl``) of
tests/support/tiny_fmus.py in a closed loop (``plant.x_meas -> ctrl.x_meas``,
``ctrl.u -> plant.u``), the plant starting at x0 = 0.02 m, written once flat and once in
other shapes that mean the same system: nested systems with their connectors,
parameter values through a ParameterMapping. The import must run each like the flat
one, bit for bit.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

NAMESPACES = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
              'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
              'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
              'xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" '
              'xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"')


def ssd(system: str, experiment: str = '<ssd:DefaultExperiment startTime="0.0" '
        'stopTime="0.1"/>', version: str = "1.0", name: str = "loop") -> str:
    """A SystemStructure.ssd around the ``ssd:System`` text ``system``."""
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssd:SystemStructureDescription '
            f'{NAMESPACES} version="{version}" name="{name}">\n{system}\n{experiment}\n'
            '</ssd:SystemStructureDescription>\n')


def connector(name: str, kind: str) -> str:
    return f'<ssd:Connector name="{name}" kind="{kind}"><ssc:Real/></ssd:Connector>'


def values(pairs: dict[str, float], set_name: str = "values") -> str:
    """An ``ssv:ParameterSet`` of Real values."""
    params = "".join(f'<ssv:Parameter name="{k}"><ssv:Real value="{v!r}"/></ssv:Parameter>'
                     for k, v in pairs.items())
    return (f'<ssv:ParameterSet version="1.0" name="{set_name}"><ssv:Parameters>{params}'
            '</ssv:Parameters></ssv:ParameterSet>')


def inline_binding(pairs: dict[str, float], extra: str = "") -> str:
    return ('<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
            f'{values(pairs)}</ssd:ParameterValues>{extra}</ssd:ParameterBinding>'
            '</ssd:ParameterBindings>')


def plant(fmu: Path, bindings: str | None = None) -> str:
    bindings = inline_binding({"x0": 0.02}) if bindings is None else bindings
    return (f'<ssd:Component name="plant" source="resources/{fmu.name}"><ssd:Connectors>'
            f'{connector("u", "input")}{connector("x_meas", "output")}'
            f'{connector("x", "output")}</ssd:Connectors>{bindings}</ssd:Component>')


def ctrl(fmu: Path, bindings: str = "") -> str:
    return (f'<ssd:Component name="ctrl" source="resources/{fmu.name}"><ssd:Connectors>'
            f'{connector("x_meas", "input")}{connector("u", "output")}</ssd:Connectors>'
            f'{bindings}</ssd:Component>')


def connection(a: str | None, ac: str, b: str | None, bc: str, inner: str = "") -> str:
    start = f'startElement="{a}" ' if a else ""
    end = f'endElement="{b}" ' if b else ""
    tail = f">{inner}</ssd:Connection>" if inner else "/>"
    return f'<ssd:Connection {start}startConnector="{ac}" {end}endConnector="{bc}"{tail}'


def flat_system(plant_fmu: Path, ctrl_fmu: Path, plant_bindings: str | None = None,
                ctrl_bindings: str = "", u_inner: str = "") -> str:
    return ('<ssd:System name="top"><ssd:Elements>'
            f'{plant(plant_fmu, plant_bindings)}{ctrl(ctrl_fmu, ctrl_bindings)}'
            '</ssd:Elements><ssd:Connections>'
            f'{connection("plant", "x_meas", "ctrl", "x_meas")}'
            f'{connection("ctrl", "u", "plant", "u", u_inner)}'
            '</ssd:Connections></ssd:System>')


def nested_system(plant_fmu: Path, ctrl_fmu: Path) -> str:
    """The same loop as :func:`flat_system`: the plant in system ``loop``, the controller
    one level deeper in ``loop.ctl``, every signal through system connectors; the top
    system exposes the position as its output ``position`` and binds ``Kp`` from above,
    overriding the controller's own value."""
    ctl = ('<ssd:System name="ctl"><ssd:Connectors>'
           f'{connector("x_meas", "input")}{connector("u", "output")}</ssd:Connectors>'
           f'<ssd:Elements>{ctrl(ctrl_fmu, inline_binding({"Kp": 5.0}))}</ssd:Elements>'
           f'<ssd:Connections>{connection(None, "x_meas", "ctrl", "x_meas")}'
           f'{connection("ctrl", "u", None, "u")}</ssd:Connections></ssd:System>')
    loop = ('<ssd:System name="loop"><ssd:Connectors>'
            f'{connector("x", "output")}</ssd:Connectors>'
            f'<ssd:Elements>{plant(plant_fmu)}{ctl}</ssd:Elements><ssd:Connections>'
            f'{connection("plant", "x_meas", "ctl", "x_meas")}'
            f'{connection("ctl", "u", "plant", "u")}'
            f'{connection("plant", "x", None, "x")}</ssd:Connections></ssd:System>')
    return ('<ssd:System name="top"><ssd:Connectors>'
            f'{connector("position", "output")}</ssd:Connectors>'
            f'{inline_binding({"loop.ctl.ctrl.Kp": 30.0})}'
            f'<ssd:Elements>{loop}</ssd:Elements><ssd:Connections>'
            f'{connection("loop", "x", None, "position")}</ssd:Connections></ssd:System>')


def write_package(path: Path, ssd_text: str, fmus: list[Path],
                  files: dict[str, str] | None = None) -> Path:
    """The package ``path``: ``ssd_text`` as SystemStructure.ssd, ``fmus`` under
    ``resources/``, ``files`` (member name -> text) beside them."""
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("SystemStructure.ssd", ssd_text)
        for fmu in fmus:
            zf.write(fmu, f"resources/{fmu.name}")
        for name, text in (files or {}).items():
            zf.writestr(name, text)
    return path
