"""What the project's pythonfmu slaves share (standard library only, no project imports).

Each FMU build copies this file, byte for byte, into the FMU's own core package
(``ehss_plant_core.slave_support``, ``ehss_controller_core.slave_support``), so every FMU
imports only its bundled copy (fmu_common/build.py).

* :class:`SlaveSupport`, a mixin placed before ``Fmi2Slave`` in a slave's bases:

  - fast ``fmi2GetReal`` / ``fmi2SetReal``: the getters and setters of the Real variables
    in dicts built once (:meth:`SlaveSupport.index_reals`), instead of pythonfmu's loop
    with an ``isinstance`` ABC check per value; a slave whose Reals are all plain
    attributes (:meth:`SlaveSupport.attribute_access`) reads and writes its ``__dict__``
    directly;
  - :meth:`SlaveSupport.fail`: record an error without raising (pythonfmu turns an
    exception into fmi2Fatal and destroys the instance); the status shim
    (``fmu_common/c/pythonfmu_shim.c``) then reports fmi2Error;
  - :meth:`SlaveSupport.register_table` starts every parameter at the value that
    ``resources/start_values.json`` of the instance's own FMU holds (the starts its
    modelDescription.xml declares, written by the build): all pythonfmu FMUs of a host
    share one interpreter, so a copy of an FMU with other start values
    (``ehss export-ssp``, ``ehss export-fmu``) and the original import each other's cached
    modules, but each instance reads its own file.

* :class:`ExchangeTable`: the continuous Real inputs and outputs of a slave in one C
  array of doubles. The FMU's linux64 binary (the status shim, item 2 of
  ``pythonfmu_shim.c``) reads and writes it directly for fmi2GetReal / fmi2SetReal and
  calls the slave's doStep through a ctypes callback, so the hot 1 ms exchange does not
  pay pythonfmu's fixed cost per FMI call (:meth:`SlaveSupport.attach_exchange`).

Units, descriptions and bounds of the model description come from the variable table
(fmu_common/model_description.py, at build time).
"""

from __future__ import annotations

import ctypes
import json
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import Any

#: The file in an FMU's ``resources/`` that holds the start value of every parameter, as its
#: modelDescription.xml declares them (fmu_common/build.py writes it from the table).
START_VALUES = "start_values.json"
#: Bit a step callback ORs into its fmi2Status when log messages are queued
#: (``EHSS_STEP_FLUSH_LOGS`` of ``pythonfmu_shim.c``): the shim then has pythonfmu deliver
#: them.
STEP_FLUSH_LOGS = 0x100
#: fmi2Status codes the step callback returns.
FMI2_OK, FMI2_ERROR = 0, 3
#: C type of the step callback: ``int step(double t, double h, int no_set_prior)``.
STEP_CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_double, ctypes.c_double, ctypes.c_int)

#: Error-variable code of an exception escaping ``do_step`` (a bug, never by design).
ERROR_INTERNAL = 9


class ExchangeTable:
    """Storage of a slave's continuous Real inputs and outputs: one C array of doubles.

    ``array[slot[name]]`` holds the value of variable ``name`` (SI units). The slave
    registers those variables with :meth:`accessors` (pythonfmu's getters and setters then
    read and write the array), reads its inputs from the array and writes its outputs
    into it. Attached to the FMU binary (:meth:`attach`), the host's fmi2GetReal /
    fmi2SetReal of these variables and fmi2DoStep do not enter pythonfmu.
    """

    def __init__(self, names: Sequence[str]) -> None:
        self.names: tuple[str, ...] = tuple(names)
        self.slot: dict[str, int] = {name: i for i, name in enumerate(self.names)}
        if len(self.slot) != len(self.names):
            raise ValueError(f"duplicate names in {self.names}")
        self.array = (ctypes.c_double * len(self.names))()
        self.attached = False
        self._keep: tuple[Any, ...] = ()  # what the C side points to while attached

    def accessors(self, name: str) -> dict[str, Any]:
        """``getter`` and ``setter`` keyword arguments (pythonfmu's ``Real``) of ``name``."""
        index = self.slot[name]
        return {"getter": partial(self.array.__getitem__, index),
                "setter": partial(self.array.__setitem__, index)}

    def attach(self, binary: Path, value_references: Mapping[str, int],
               step: Callable[[float, float, int], int]) -> bool:
        """Hand the table and ``step`` to the FMU binary ``binary`` if it is the status shim
        that is instantiating this slave right now; True when attached.

        ``binary`` is only looked up among the libraries already loaded
        (``RTLD_NOLOAD``): a host that loaded pythonfmu's library itself, or a platform
        without the shim, leaves the slave on pythonfmu's path (False). ``step(t, h,
        no_set_prior)`` returns an fmi2Status, | :data:`STEP_FLUSH_LOGS` when the slave
        queued log messages; it must not raise (ctypes would report fmi2OK).
        """
        mode = getattr(os, "RTLD_NOLOAD", 0)
        if not mode or not binary.is_file():
            return False
        try:
            library = ctypes.CDLL(str(binary), mode=mode | os.RTLD_NOW)
        except OSError:  # not loaded by the host: not the binary instantiating us
            return False
        try:
            attach = library.ehss_shim_attach
        except AttributeError:  # pythonfmu's own library: no fast exchange
            return False
        finally:
            _release(library)
        n_vr = max(value_references.values(), default=-1) + 1
        slots = (ctypes.c_int32 * n_vr)(*([-1] * n_vr))
        for name, vr in value_references.items():
            slots[vr] = self.slot[name]
        callback = STEP_CALLBACK(step)
        attach.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_uint32, STEP_CALLBACK]
        attach.restype = ctypes.c_int
        self.attached = bool(attach(ctypes.addressof(self.array), ctypes.addressof(slots),
                                    n_vr, callback))
        self._keep = (slots, callback) if self.attached else ()
        return self.attached


def _release(library: ctypes.CDLL) -> None:
    """Drop the reference ``ctypes.CDLL`` took on an already loaded library (the host's
    own keeps it loaded; without this, fmi2FreeInstance could never unload the FMU)."""
    import _ctypes

    dlclose = getattr(_ctypes, "dlclose", None)
    if dlclose is not None and sys.platform != "win32":
        dlclose(library._handle)


class SlaveSupport:
    """Mixin for a pythonfmu slave: ``class Slave(SlaveSupport, Fmi2Slave)``.

    The slave sets the class attribute :attr:`error_variable`, registers its variables,
    then calls :meth:`index_reals` once (end of ``__init__``).
    """

    # set by the slave class (no default here: a mixin's default would shadow those of
    # any base class after it in the MRO)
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

    def register_table(self, variables: Sequence[tuple]) -> ExchangeTable:
        """Register every row of a generated ``VARIABLES`` table, in row order (the value
        reference is the row): inputs and outputs in a new :class:`ExchangeTable` (which is
        returned), Real parameters as plain attributes (:meth:`attribute_access`), Integer
        parameters and locals through pythonfmu's default accessors, each parameter and
        local starting at the table's start value, a parameter at its value in
        :meth:`resource_starts` when that holds it."""
        from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Variability, Integer, Real

        starts = self.resource_starts()
        table = ExchangeTable([row[0] for row in variables if row[1] in ("input", "output")])
        for name, causality, variability, kind, _unit, start, text in variables:
            if causality in ("input", "output"):
                access = table.accessors(name)
            else:
                setattr(self, name, starts.get(name, start) if causality == "parameter"
                        else start)
                access = self.attribute_access(name) if kind == "Real" else {}
            if causality in ("output", "local"):
                access["initial"] = Fmi2Initial.calculated
            self.register_variable((Real if kind == "Real" else Integer)(
                name, causality=Fmi2Causality[causality],
                variability=Fmi2Variability[variability], description=text, **access))
        return table

    def resource_starts(self) -> dict[str, Any]:
        """{parameter: start value} of ``<resources>/start_values.json`` (:data:`START_VALUES`,
        the declared starts of this FMU), {} without resources (pythonfmu's builder) or
        without the file."""
        resources = getattr(self, "resources", None)
        if not resources:
            return {}
        path = Path(resources) / START_VALUES
        if not path.is_file():
            return {}
        with path.open(encoding="utf-8") as fh:
            return dict(json.load(fh))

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

    def attach_exchange(self, table: ExchangeTable) -> bool:
        """Attach ``table`` (registered variables) and :meth:`_exchange_step` to the FMU
        binary instantiating this slave (:meth:`ExchangeTable.attach`); True if attached.

        The binary is ``<resources>/../binaries/linux64/<class name>.so``; without
        resources (a slave built outside an FMU, as at build time) nothing is attached.
        """
        resources = getattr(self, "resources", None)
        if not resources or not sys.platform.startswith("linux"):
            return False
        binary = (Path(resources).parent / "binaries" / "linux64"
                  / f"{type(self).__name__}.so")
        vrs = {var.name: vr for vr, var in self.vars.items() if var.name in table.slot}
        if len(vrs) != len(table.slot):
            raise ValueError(f"unregistered exchange variables: "
                             f"{sorted(set(table.slot) - set(vrs))}")
        if not table.attach(binary, vrs, self._exchange_step):
            return False
        from pythonfmu.enums import Fmi2Status

        self.log(f"{type(self).__name__}: fast exchange attached ({len(vrs)} Real inputs "
                 "and outputs, doStep without pythonfmu)", Fmi2Status.ok)
        return True

    def _exchange_step(self, current_time: float, step_size: float, _no_set_prior: int) -> int:
        """doStep as the status shim calls it: the slave's ``do_step``, its result as an
        fmi2Status (False: fmi2Error), | STEP_FLUSH_LOGS when messages are queued. An
        exception (a bug) is logged as fmi2Error: a raise here would read as fmi2OK."""
        try:
            ok = self.do_step(current_time, step_size)  # type: ignore[attr-defined]
        except BaseException as exc:  # noqa: BLE001 - see docstring
            from pythonfmu.enums import Fmi2Status

            self.fail(ERROR_INTERNAL, f"{type(self).__name__}: internal error in doStep: "
                      f"{exc!r}", Fmi2Status.error)
            ok = False
        status = FMI2_OK if ok else FMI2_ERROR
        return status | STEP_FLUSH_LOGS if self.log_queue else status  # type: ignore[attr-defined]

    def use_core(self, model: Any, active: int, native: int, active_variable: str) -> Any:
        """Make ``model`` the one that steps, and return it: a C core object (``active`` ==
        ``native``) is first bound to the slave's exchange table ``_exchange``, the Python
        reference already writes into it; its ``step`` becomes the slave's ``_step``,
        ``active`` goes into the Integer ``active_variable`` and the model publishes its
        outputs into the table."""
        if active == native:
            table = self._exchange.array  # type: ignore[attr-defined]
            model.bind(ctypes.addressof(table), table)
        self._step = model.step
        setattr(self, active_variable, active)
        model.publish()
        return model

    def fail(self, code: int, message: str, status: Any) -> None:
        """Record an error without raising: set the error variable to ``code``, remember
        ``message`` and log it with ``status`` (pythonfmu's ``Fmi2Status.error``)."""
        setattr(self, self.error_variable, code)
        self._error_message = message
        self.log(message, status)  # type: ignore[attr-defined]

    def choose_core(self, setting: str, cores: Mapping[str, int], error_code: int,
                    load: Callable[[], Any], unavailable: type[Exception],
                    reference: str) -> int | None:
        """The core the Integer parameter ``setting`` asks for: ``cores["python"]`` or
        ``cores["native"]`` (``cores``: the values auto, python, native of its enumeration),
        or None after recording the error ``error_code`` (an unknown value, or native where
        the C core cannot load). Auto runs the C core when ``load()`` succeeds and otherwise
        the ``reference`` with a warning (``unavailable``: the exception ``load`` raises)."""
        from pythonfmu.enums import Fmi2Status

        model = type(self).__name__
        requested = getattr(self, setting)
        if requested == cores["python"]:
            return requested
        if requested not in (cores["auto"], cores["native"]):
            self.fail(error_code, f"{model}: parameter {setting}: expected {cores['auto']} "
                      f"(auto), {cores['python']} (python) or {cores['native']} (native), "
                      f"got {requested!r}", Fmi2Status.error)
            return None
        try:
            load()
        except unavailable as err:
            if requested == cores["native"]:
                self.fail(error_code, f"{model}: parameter {setting} = {cores['native']} "
                          f"(native), but the C core is unavailable: {err}", Fmi2Status.error)
                return None
            self.log(f"{model}: the C core is unavailable ({err}); {setting} = "  # type: ignore[attr-defined]
                     f"{cores['auto']} runs the {reference} (same results, slower doStep)",
                     Fmi2Status.warning)
            return cores["python"]
        return cores["native"]

    def restored_core(self, active: int, cores: Mapping[str, int], load: Callable[[], Any],
                      unavailable: type[Exception], reference: str) -> int:
        """The core a restored FMU state runs: ``active``, the one it was saved with, or
        ``cores["python"]`` with a warning when that was the C core and ``load()`` fails
        here (the ``reference`` gives the same numbers)."""
        from pythonfmu.enums import Fmi2Status

        if active != cores["native"]:
            return active
        try:
            load()
        except unavailable as err:
            self.log(f"{type(self).__name__}: the restored state ran the C core, which is "  # type: ignore[attr-defined]
                     f"unavailable here ({err}); continuing with the {reference} (same "
                     "results, slower doStep)", Fmi2Status.warning)
            return cores["python"]
        return active
