"""What the project's pythonfmu slaves share (standard library only, no project imports).

Each FMU build copies this file, byte for byte, into the FMU's own core package
(``ehss_plant_core.slave_support``, ``ehss_controller_core.slave_support``), so every FMU
imports only its bundled copy (docs/ARCHITECTURE.md, "FMU self-containment").

* :class:`SlaveSupport`, a mixin placed before ``Fmi2Slave`` in a slave's bases:

  - fast ``fmi2GetReal`` / ``fmi2SetReal``: the getters and setters of the Real variables
    in dicts built once (:meth:`SlaveSupport.index_reals`), instead of pythonfmu's loop
    with an ``isinstance`` ABC check (about half a microsecond) per value; a slave whose
    Reals are all plain attributes (:meth:`SlaveSupport.attribute_access`) reads and
    writes its ``__dict__`` directly;
  - SI units on the Real variables and FMI 2.0 ``<UnitDefinitions>`` in the model
    description (pythonfmu 0.7 writes neither), from the class attribute
    ``variable_units`` and :data:`UNIT_EXPONENTS`;
  - :meth:`SlaveSupport.fail`: record an error without raising (pythonfmu turns an
    exception into fmi2Fatal and destroys the instance); the status shim
    (``plant_fmu/shim/ehss_status_shim.c``) then reports fmi2Error.

* :func:`add_units`, the model-description part on its own.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from functools import partial
from typing import Any
from xml.etree.ElementTree import Element, SubElement

#: FMI 2.0 ``<BaseUnit>`` attributes, in the order they are written.
BASE_UNITS: tuple[str, ...] = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

_V = {"kg": 1, "m": 2, "s": -3, "A": -1}  # volt = kg m^2 s^-3 A^-1


def _times(*parts: tuple[Mapping[str, int], int]) -> dict[str, int]:
    """Exponents of a product of powers of units (zero exponents dropped)."""
    out: dict[str, int] = {}
    for exponents, power in parts:
        for base, exponent in exponents.items():
            out[base] = out.get(base, 0) + exponent * power
    return {base: out[base] for base in BASE_UNITS if out.get(base)}


_M, _S = {"m": 1}, {"s": 1}

#: SI base-unit exponents of every unit the project's FMUs use, by unit name.
UNIT_EXPONENTS: dict[str, dict[str, int]] = {
    "m": {"m": 1}, "m2": {"m": 2}, "m3": {"m": 3}, "kg": {"kg": 1}, "s": {"s": 1},
    "1/s": {"s": -1}, "1/s2": {"s": -2},
    "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2}, "m/s3": {"m": 1, "s": -3},
    "m2/s5": {"m": 2, "s": -5}, "m3/s": {"m": 3, "s": -1},
    "Pa": {"kg": 1, "m": -1, "s": -2}, "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2}, "N.s/m": {"kg": 1, "s": -1}, "kg/m3": {"kg": 1, "m": -3},
    "m3/(s.Pa)": {"kg": -1, "m": 4, "s": 1}, "rad/s": {"s": -1, "rad": 1},
    "V": dict(_V),
    "m/V": _times((_M, 1), (_V, -1)),
    "V/m": _times((_V, 1), (_M, -1)),
    "V/(m.s)": _times((_V, 1), (_M, -1), (_S, -1)),
    "V.s/m": _times((_V, 1), (_S, 1), (_M, -1)),
    "V.s2/m": _times((_V, 1), (_S, 2), (_M, -1)),
    "V.s3/m": _times((_V, 1), (_S, 3), (_M, -1)),
    "V.s/m3": _times((_V, 1), (_S, 1), (_M, -3)),
    "V.s3/m3": _times((_V, 1), (_S, 3), (_M, -3)),
    "V.s5/m3": _times((_V, 1), (_S, 5), (_M, -3)),
    "V.s7/m3": _times((_V, 1), (_S, 7), (_M, -3)),
}

#: Units written without a ``unit`` attribute (dimensionless).
DIMENSIONLESS = ("", "1")


def unit_definitions_element(used: Iterable[str]) -> Element:
    """``<UnitDefinitions>`` with one ``<Unit>`` (and its ``<BaseUnit>``) per unit name,
    sorted by name. Raises KeyError for a name missing from :data:`UNIT_EXPONENTS`."""
    root = Element("UnitDefinitions")
    for name in sorted(set(used)):
        exponents = UNIT_EXPONENTS[name]
        unit = SubElement(root, "Unit", {"name": name})
        SubElement(unit, "BaseUnit", {base: str(exponents[base]) for base in BASE_UNITS
                                      if exponents.get(base)})
    return root


def add_units(root: Element, units: Mapping[str, str]) -> Element:
    """Give the Real variables of a model description their units; return ``root``.

    ``units`` maps a variable name to its unit (``""`` or ``"1"``: none written). The
    ``unit`` attribute goes on the variable's ``<Real>`` element; ``<UnitDefinitions>``
    with the units used is inserted right after ``<CoSimulation>`` (FMI 2.0 order).
    """
    used: set[str] = set()
    for variable in root.iter("ScalarVariable"):
        unit = units.get(variable.get("name", ""), "")
        real = variable.find("Real")
        if real is not None and unit not in DIMENSIONLESS:
            real.set("unit", unit)
            used.add(unit)
    cosim = root.find("CoSimulation")
    position = list(root).index(cosim) + 1 if cosim is not None else 0
    root.insert(position, unit_definitions_element(used))
    return root


class SlaveSupport:
    """Mixin for a pythonfmu slave: ``class Slave(SlaveSupport, Fmi2Slave)``.

    The slave sets the class attributes :attr:`variable_units` and :attr:`error_variable`,
    registers its variables, then calls :meth:`index_reals` once (end of ``__init__``).
    """

    # set by the slave class (no defaults here: a mixin's default would shadow those of
    # any base class after it in the MRO)
    #: Variable name -> unit, for the model description (see :func:`add_units`).
    variable_units: Mapping[str, str]
    #: Name of the slave's Integer local error variable (0 = no error).
    error_variable: str

    # provided by pythonfmu's Fmi2Slave
    vars: dict[int, Any]
    _error_message: str
    # built by index_reals
    _real_getters: dict[int, Callable[[], Any]]
    _real_setters: dict[int, Callable[[Any], Any]]
    _real_attributes: dict[int, str]
    _plain_reals_only: bool

    def attribute_access(self, name: str) -> dict[str, Any]:
        """``getter`` and ``setter`` keyword arguments of a variable that is the plain
        instance attribute ``name`` of this slave (pass them to pythonfmu's ``Real``).

        C-level ``getattr`` / ``setattr`` partials: the values of pythonfmu's default
        lambdas (``getattr(owner, var.local_name)``) without a Python frame per value.
        When every Real is declared this way, get_real and set_real read and write the
        instance ``__dict__`` directly. Raises ValueError if the class defines ``name``
        (a class attribute or property would not live in the instance ``__dict__``).
        """
        if hasattr(type(self), name) or "." in name:
            raise ValueError(f"{name!r} cannot be a plain instance attribute")
        self.__dict__.setdefault("_attribute_names", set()).add(name)
        return {"getter": partial(getattr, self, name), "setter": partial(setattr, self, name)}

    def index_reals(self, real_type: type) -> None:
        """Build the value reference -> getter / setter dicts of the registered variables
        of type ``real_type`` (pythonfmu's ``Real``), used by get_real and set_real."""
        reals = {vr: var for vr, var in self.vars.items() if isinstance(var, real_type)}
        self._real_getters = {vr: var.getter for vr, var in reals.items()}
        self._real_setters = {vr: var.setter for vr, var in reals.items()
                              if var.setter is not None}
        plain = self.__dict__.get("_attribute_names", set())
        self._real_attributes = {vr: var.name for vr, var in reals.items()
                                 if var.name in plain}
        self._plain_reals_only = len(self._real_attributes) == len(reals)

    def get_real(self, vrs: list[int]) -> list[float]:
        """fmi2GetReal: ``float(getter())`` of each value reference, as pythonfmu does.

        Any reference that is not a Real goes to pythonfmu (its TypeError).
        """
        if self._plain_reals_only:
            names, values = self._real_attributes, self.__dict__
            try:
                return [float(values[names[vr]]) for vr in vrs]
            except KeyError:
                return super().get_real(vrs)  # type: ignore[misc]
        getters = self._real_getters
        try:
            return [float(getters[vr]()) for vr in vrs]
        except KeyError:
            return super().get_real(vrs)  # type: ignore[misc]

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        """fmi2SetReal: each Real's setter, as pythonfmu does (without its per-value check);
        a reference without one goes to pythonfmu (its TypeError)."""
        if self._plain_reals_only:
            try:  # pythonfmu's zip; the pairs before a bad reference are set, as there
                self.__dict__.update(zip(map(self._real_attributes.__getitem__, vrs), values,
                                         strict=False))
            except KeyError:
                super().set_real(vrs, values)  # type: ignore[misc]
            return
        setters = self._real_setters
        for vr, value in zip(vrs, values, strict=False):  # pythonfmu's zip
            setter = setters.get(vr)
            if setter is None:
                super().set_real([vr], [value])  # type: ignore[misc]
            else:
                setter(value)

    def to_xml(self, model_options: dict[str, str] | None = None) -> Element:
        """pythonfmu's model description plus units and ``<UnitDefinitions>``."""
        root = super().to_xml(model_options or {})  # type: ignore[misc]
        return add_units(root, self.variable_units)

    def fail(self, code: int, message: str, status: Any) -> None:
        """Record an error without raising: set the error variable to ``code``, remember
        ``message`` and log it with ``status`` (pythonfmu's ``Fmi2Status.error``)."""
        setattr(self, self.error_variable, code)
        self._error_message = message
        self.log(message, status)  # type: ignore[attr-defined]
