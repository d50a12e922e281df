"""SI units of the controller's variables as FMI 2.0 ``<Unit>`` definitions (data only).

pythonfmu 0.7 writes no ``unit`` attributes; the slave adds them to its model description
from :data:`UNITS` and :func:`unit_definitions_element`. Exponents are of the SI base
units (kg, m, s, A); a volt is kg m^2 s^-3 A^-1.
"""

from __future__ import annotations

from xml.etree.ElementTree import Element, SubElement

_V = (1, 2, -3, -1)


def _mul(*parts: tuple[tuple[int, int, int, int], int]) -> tuple[int, int, int, int]:
    out = [0, 0, 0, 0]
    for base, power in parts:
        for i in range(4):
            out[i] += base[i] * power
    return tuple(out)  # type: ignore[return-value]


_M = (0, 1, 0, 0)
_S = (0, 0, 1, 0)
_KG = (1, 0, 0, 0)

#: unit name -> exponents of (kg, m, s, A)
UNITS: dict[str, tuple[int, int, int, int]] = {
    "m": _M,
    "m/s": _mul((_M, 1), (_S, -1)),
    "m/s2": _mul((_M, 1), (_S, -2)),
    "m/s3": _mul((_M, 1), (_S, -3)),
    "m2": _mul((_M, 2)),
    "m2/s5": _mul((_M, 2), (_S, -5)),
    "Pa": _mul((_KG, 1), (_M, -1), (_S, -2)),
    "kg": _KG,
    "s": _S,
    "1/s": _mul((_S, -1)),
    "1/s2": _mul((_S, -2)),
    "N.s/m": _mul((_KG, 1), (_S, -1)),
    "V": _V,
    "V/m": _mul((_V, 1), (_M, -1)),
    "V/(m.s)": _mul((_V, 1), (_M, -1), (_S, -1)),
    "V.s/m": _mul((_V, 1), (_S, 1), (_M, -1)),
    "V.s2/m": _mul((_V, 1), (_S, 2), (_M, -1)),
    "V.s3/m": _mul((_V, 1), (_S, 3), (_M, -1)),
    "V.s/m3": _mul((_V, 1), (_S, 1), (_M, -3)),
    "V.s3/m3": _mul((_V, 1), (_S, 3), (_M, -3)),
    "V.s5/m3": _mul((_V, 1), (_S, 5), (_M, -3)),
    "V.s7/m3": _mul((_V, 1), (_S, 7), (_M, -3)),
}

_BASE_NAMES = ("kg", "m", "s", "A")


def unit_definitions_element(used: set[str]) -> Element:
    """``<UnitDefinitions>`` with one ``<Unit>`` (and its ``<BaseUnit>``) per used name."""
    root = Element("UnitDefinitions")
    for name in sorted(used):
        unit = SubElement(root, "Unit", {"name": name})
        exps = UNITS[name]
        SubElement(unit, "BaseUnit",
                   {b: str(e) for b, e in zip(_BASE_NAMES, exps, strict=True) if e})
    return root
