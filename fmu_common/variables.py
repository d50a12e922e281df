"""The variable table of an FMU half (``variables.toml``): reader and data model.

One table per FMU half is the single definition of its variables: name, causality,
variability, type, unit, start value, accept rules (``check``), value reference in each
variant, and meaning. Everything else is generated from it:

* :mod:`fmu_common.model_description`: the modelDescription.xml of the native variants and
  the post-pass over pythonfmu's (units, descriptions, min/max, value references checked);
* :mod:`fmu_common.codegen`: the C header (value references, parameter indices, starts,
  accept rules, enumerations) and the Python module ``_variables.py`` of each core package;
* :mod:`fmu_common.docs_tables`: the variable tables in README.md and docs/*.md;
* the interface contract ``ehss validate`` checks (:meth:`Table.contract`).

Build time only (needs Python >= 3.11 for ``tomllib``); nothing here is bundled into an FMU.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

__all__ = ["CAUSALITIES", "Check", "Derived", "EventIndicator", "Item", "Table", "TableError",
           "Variable", "Variant", "load_table", "parse_check", "table_from_data"]

CAUSALITIES = ("input", "output", "parameter", "local")
TYPES = ("Real", "Integer")
DEFAULT_VARIABILITY = {"input": "continuous", "output": "continuous", "parameter": "fixed",
                       "local": "discrete"}
OPERATORS = (">=", "<=", ">", "<")
_COLUMNS = {"name", "causality", "type", "variability", "unit", "start", "check",
            "enumeration", "setting", "native_vr", "vendor", "description", "derivative",
            "native_only"}
_NAME = r"[A-Za-z_]\w*"
_BOUND = re.compile(rf"^(-?)({_NAME})(?:\*({_NAME}))?$")
_CHECK = re.compile(rf"^(>=|<=|>|<)\s*(\S+)(?:\s+if\s+({_NAME})\s*(>=|<=|>|<|==)\s*(\S+))?$")


class TableError(ValueError):
    """A malformed variable table; the message names the file, the row and the column."""


@dataclass(frozen=True)
class Check:
    """One accept rule of a parameter: ``value OP bound`` (only when ``when`` holds).

    ``bound`` is ``number`` (when ``refs`` is empty) or ``sign * refs[0] [* refs[1]]`` (the
    values of other parameters, or of a derived quantity of the table: :class:`Derived`).
    ``when`` = (parameter, operator, number) or None.
    """

    op: str
    number: float
    sign: float
    refs: tuple[str, ...]
    when: tuple[str, str, float] | None
    text: str
    bound_text: str
    when_text: str

    @property
    def is_numeric(self) -> bool:
        """A constant, unconditional bound (written into modelDescription.xml)."""
        return not self.refs and self.when is None


def parse_check(text: str) -> Check:
    """A :class:`Check` from its table text, e.g. ``"> 0"``, ``">= -A1*x_min"`` or
    ``"> 0 if omega_v > 0"``; ValueError for anything else."""
    match = _CHECK.match(text.strip())
    if match is None:
        raise ValueError(f"expected 'OP BOUND' or 'OP BOUND if NAME OP NUMBER', got {text!r}")
    op, bound, when_name, when_op, when_value = match.groups()
    when = (when_name, when_op, float(when_value)) if when_name else None
    when_text = f"{when_name} {when_op} {when_value}" if when_name else ""
    try:
        return Check(op, float(bound), 1.0, (), when, text.strip(), bound, when_text)
    except ValueError:
        pass
    ref = _BOUND.match(bound)
    if ref is None:
        raise ValueError(f"bound {bound!r}: expected a number, NAME, -NAME or NAME*NAME")
    sign, a, b = ref.groups()
    return Check(op, 0.0, -1.0 if sign else 1.0, (a,) if b is None else (a, b), when,
                 text.strip(), bound, when_text)


@dataclass(frozen=True)
class Derived:
    """A quantity the model computes from its parameters (``[derived.NAME]`` of the table),
    which an accept rule may use as its bound: e.g. the plant's largest stable RK4 substep
    ``h_stable``. Its formula is the model's (Python reference and C core, held equal by a
    test); the table gives its name, unit and meaning (appended to a refusal's message)."""

    name: str
    unit: str
    description: str


@dataclass(frozen=True)
class Item:
    """One value of an Integer enumeration (error codes, ``rk4_core``, ``algorithm``)."""

    name: str
    value: int
    description: str
    extra: dict[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class Variable:
    """One row of the table; ``vr`` is its value reference in the pythonfmu FMU (its row
    index among the rows that FMU has; -1 for a ``native_only`` row). ``derivative``: the
    name of the continuous state this row is the time derivative of (Model Exchange of the
    native variants), or None."""

    vr: int
    name: str
    causality: str
    type: str
    variability: str
    unit: str
    start: float | int | None
    description: str
    checks: tuple[Check, ...] = ()
    enumeration: str | None = None
    setting: bool = False
    native_vr: int | None = None
    vendor: str | None = None
    derivative: str | None = None
    native_only: bool = False

    @property
    def is_model_parameter(self) -> bool:
        """A parameter of the model (not an FMU setting such as ``rk4_core``)."""
        return self.causality == "parameter" and not self.setting

    def numeric_bounds(self) -> tuple[float | None, float | None]:
        """(min, max) of the unconditional constant checks (None: unbounded)."""
        lo = [c.number for c in self.checks if c.is_numeric and c.op in (">", ">=")]
        hi = [c.number for c in self.checks if c.is_numeric and c.op in ("<", "<=")]
        return (max(lo) if lo else None, min(hi) if hi else None)


@dataclass(frozen=True)
class EventIndicator:
    """One event indicator of the Model Exchange interface (``[model_exchange]
    event_indicator`` of the table): a function of the state and inputs whose sign change
    is a state event; ``description`` says which function (in the model's C core)."""

    name: str
    description: str


@dataclass(frozen=True)
class Variant:
    """A build of the same table under another model identifier (native C, vendor names)."""

    key: str
    model_identifier: str
    description: str
    names: str | None  # "vendor": variables take their ``vendor`` name


def fmi3_identifier(identifier: str) -> str:
    """The model identifier of the FMI 3.0 twin of the FMU ``identifier`` (built by
    :mod:`fmu_common.fmi3`): ``identifier`` with a ``3`` appended."""
    return f"{identifier}3"


@dataclass(frozen=True)
class Table:
    """A whole ``variables.toml``: the FMU, its variants, enumerations and variables."""

    path: Path
    text: str
    model_identifier: str
    description: str
    error_variable: str | None  # None: the FMU has no error variable
    variants: dict[str, Variant]
    enumerations: dict[str, tuple[Item, ...]]
    variables: tuple[Variable, ...]
    derived: tuple[Derived, ...] = ()
    #: The model's equations (or laws) as preformatted text, with the paper's equation
    #: numbers (``[documentation] equations``): the docs page and the FMU's
    #: documentation/index.html show them.
    equations: str = ""
    #: The event indicators of the native variants' Model Exchange interface, in order
    #: (empty: no Model Exchange, or no state event).
    event_indicators: tuple[EventIndicator, ...] = ()
    #: True when the native variants also offer FMI 2.0 Model Exchange (``[model_exchange]``).
    model_exchange: bool = False

    def __getitem__(self, name: str) -> Variable:
        for var in self.variables:
            if var.name == name:
                return var
        raise KeyError(name)

    def of(self, causality: str) -> tuple[Variable, ...]:
        """The variables of one causality, in row order."""
        return tuple(v for v in self.variables if v.causality == causality)

    @property
    def model_parameters(self) -> tuple[Variable, ...]:
        """The parameters of the model, in row order (the fields of its parameter class)."""
        return tuple(v for v in self.variables if v.is_model_parameter)

    def derived_quantity(self, name: str) -> Derived | None:
        """The derived quantity ``name``, or None."""
        return next((d for d in self.derived if d.name == name), None)

    def enumeration_text(self, name: str) -> str:
        """``"0: no error; 1: ..."`` for an enumeration (the descriptions in the docs and
        in modelDescription.xml)."""
        return "; ".join(f"{i.value} = {i.description}" for i in self.enumerations[name])

    def full_description(self, var: Variable) -> str:
        """The description of ``var`` with its enumeration's values appended."""
        if var.enumeration is None:
            return var.description
        return f"{var.description}: {self.enumeration_text(var.enumeration)}"

    def with_starts(self, starts: Mapping[str, float | int], description: str
                    ) -> Table:
        """This table with other start values of some parameters and another description
        (of the FMU and of every variant): what an exported copy of an FMU is built from
        (``ehss export-fmu``). Every generated file follows, so the copy's
        modelDescription.xml and the starts its binary holds are the same numbers; the new
        starts are appended to :attr:`text` as comments, so the GUID (a hash of it) is the
        copy's own. TableError for a name that is no parameter, or a value that is not a
        finite Real or an int for an Integer."""
        names = {v.name: v for v in self.variables}
        changed: dict[str, float | int] = {}
        for name, value in starts.items():
            var = names.get(name)
            if var is None or var.causality != "parameter":
                known = ", ".join(v.name for v in self.of("parameter"))
                raise _fail(self.path, f"start {name!r}", f"not a parameter (known: {known})")
            if var.type == "Integer":
                ok = isinstance(value, int) and not isinstance(value, bool)
            else:
                ok = isinstance(value, int | float) and not isinstance(value, bool) \
                    and math.isfinite(value)
            if not ok:
                raise _fail(self.path, f"start {name!r}", f"expected a finite {var.type}, "
                                                          f"got {value!r}")
            changed[name] = int(value) if var.type == "Integer" else float(value)
        variables = tuple(replace(v, start=changed[v.name]) if v.name in changed else v
                          for v in self.variables)
        note = "".join(f"\n# export: {name} = {value!r}" for name, value in changed.items())
        variants = {key: replace(v, description=description)
                    for key, v in self.variants.items()}
        return replace(self, text=f"{self.text}\n# export: {description}{note}\n",
                       description=description, variants=variants, variables=variables)

    def pythonfmu_variables(self) -> tuple[Variable, ...]:
        """The rows the pythonfmu FMU has (every row but the ``native_only`` ones), in
        row order = its value-reference order."""
        return tuple(v for v in self.variables if not v.native_only)

    def states(self) -> tuple[tuple[Variable, Variable], ...]:
        """The continuous states of the Model Exchange interface, (state, derivative)
        pairs in the order of the derivatives' native value references (the order of
        ``<Derivatives>``, which is the state vector's)."""
        return tuple((self[v.derivative], v) for v in sorted(
            (v for v in self.variables if v.derivative is not None),
            key=lambda v: v.native_vr if v.native_vr is not None else -1))

    def native_variables(self) -> tuple[Variable, ...]:
        """The variables of the native variants, in native value-reference order."""
        return tuple(sorted((v for v in self.variables if v.native_vr is not None),
                            key=lambda v: v.native_vr))

    def variant_name(self, var: Variable, variant: str | None) -> str:
        """The name of ``var`` in ``variant`` (None: the table's own FMU)."""
        if variant is not None and self.variants[variant].names == "vendor" and var.vendor:
            return var.vendor
        return var.name

    def contract(self, variant: str | None = None) -> dict[str, str]:
        """{name: causality} of every input and output (in ``variant``: of those it has,
        under its names): the interface ``ehss validate`` checks on an FMU of that model
        identifier."""
        return {self.variant_name(v, variant): v.causality for v in self.variables
                if v.causality in ("input", "output")
                and (variant is None or v.native_vr is not None)}

    def contracts(self) -> dict[str, dict[str, str]]:
        """{model identifier: :meth:`contract`} of the FMU and of every variant."""
        return {self.model_identifier: self.contract(),
                **{info.model_identifier: self.contract(key)
                   for key, info in self.variants.items()}}


def _fail(path: Path, where: str, message: str) -> TableError:
    return TableError(f"{path}: {where}: {message}")


def _variable(path: Path, vr: int, row: dict[str, Any],
              enumerations: dict[str, tuple[Item, ...]]) -> Variable:
    where = f"variable[{vr}] ({row.get('name', '?')})"
    unknown = set(row) - _COLUMNS
    if unknown:
        raise _fail(path, where, f"unknown columns {sorted(unknown)}")
    for key in ("name", "causality", "description"):
        if not isinstance(row.get(key), str) or not row[key]:
            raise _fail(path, where, f"column {key!r}: expected a non-empty string")
    causality = row["causality"]
    if causality not in CAUSALITIES:
        raise _fail(path, where, f"causality: expected one of {CAUSALITIES}, got {causality!r}")
    vtype = row.get("type", "Real")
    if vtype not in TYPES:
        raise _fail(path, where, f"type: expected one of {TYPES}, got {vtype!r}")
    start = row.get("start")
    continuous_local = causality == "local" and row.get("variability") == "continuous"
    if causality in ("input", "parameter", "local") and start is None and not continuous_local:
        raise _fail(path, where, "start: required for inputs, parameters and discrete locals")
    if start is not None:
        ok = (isinstance(start, int) and not isinstance(start, bool)) if vtype == "Integer" \
            else isinstance(start, float) and math.isfinite(start)
        if not ok:
            raise _fail(path, where, f"start: expected a finite {vtype}, got {start!r}")
    try:
        checks = tuple(parse_check(text) for text in row.get("check", ()))
    except ValueError as exc:
        raise _fail(path, where, f"check: {exc}") from None
    if checks and causality != "parameter":
        raise _fail(path, where, "check: only parameters have accept rules")
    enumeration = row.get("enumeration")
    if enumeration is not None and enumeration not in enumerations:
        raise _fail(path, where, f"enumeration {enumeration!r} is not defined")
    derivative = row.get("derivative")
    if derivative is not None and (not isinstance(derivative, str) or vtype != "Real"):
        raise _fail(path, where, "derivative: expected the name of a Real state")
    native_only = row.get("native_only", False)
    if not isinstance(native_only, bool) or (native_only and row.get("native_vr") is None):
        raise _fail(path, where, "native_only: expected true or false (true needs native_vr)")
    return Variable(vr=-1 if native_only else vr, name=row["name"], causality=causality,
                    type=vtype,
                    variability=row.get("variability", DEFAULT_VARIABILITY[causality]),
                    unit=row.get("unit", ""), start=start, description=row["description"],
                    checks=checks, enumeration=enumeration, setting=bool(row.get("setting")),
                    native_vr=row.get("native_vr"), vendor=row.get("vendor"),
                    derivative=derivative, native_only=native_only)


def _items(path: Path, name: str, rows: list[dict[str, Any]]) -> tuple[Item, ...]:
    items = []
    for row in rows:
        if not isinstance(row.get("name"), str) or not isinstance(row.get("value"), int) \
                or not isinstance(row.get("description"), str):
            raise _fail(path, f"enumeration {name!r}", f"expected name, value, description in "
                                                        f"each item, got {row!r}")
        extra = {k: v for k, v in row.items() if k not in ("name", "value", "description")}
        items.append(Item(row["name"], row["value"], row["description"], extra))
    if len({i.value for i in items}) != len(items) or len({i.name for i in items}) != len(items):
        raise _fail(path, f"enumeration {name!r}", "names and values must be unique")
    return tuple(items)


def _check_references(table: Table) -> None:
    names = {v.name: v for v in table.variables}
    if len(names) != len(table.variables):
        raise _fail(table.path, "variable", "names must be unique")
    derived = {d.name for d in table.derived}
    if derived & set(names):
        raise _fail(table.path, "derived", f"{sorted(derived & set(names))} are variables")
    for var in table.variables:
        for check in var.checks:
            for ref in check.refs:
                other = names.get(ref)
                if ref not in derived and (other is None or not other.is_model_parameter):
                    raise _fail(table.path, f"variable {var.name!r}",
                                f"check {check.text!r}: {ref!r} is not a model parameter "
                                "or a derived quantity")
            if check.when and (check.when[0] not in names
                               or not names[check.when[0]].is_model_parameter):
                raise _fail(table.path, f"variable {var.name!r}",
                            f"check {check.text!r}: {check.when[0]!r} is not a model "
                            "parameter")
    native = [v.native_vr for v in table.variables if v.native_vr is not None]
    if sorted(native) != list(range(len(native))):
        raise _fail(table.path, "native_vr", "expected the numbers 0 .. n-1, each once")
    for var in table.variables:
        state = names.get(var.derivative) if var.derivative is not None else None
        if var.derivative is not None and (state is None or state.type != "Real"
                                           or state.causality not in ("output", "local")
                                           or state.native_vr is None):
            raise _fail(table.path, f"variable {var.name!r}",
                        f"derivative {var.derivative!r}: expected a Real output or local of "
                        "the native variants")
    states = [v.derivative for v in table.variables if v.derivative is not None]
    if len(set(states)) != len(states):
        raise _fail(table.path, "derivative", "each state has one derivative row")
    if table.error_variable is not None and table.error_variable not in names:
        raise _fail(table.path, "fmu.error_variable", f"{table.error_variable!r} is no variable")


def load_table(path: Path, extra_enumerations: dict[str, tuple[Item, ...]] | None = None
               ) -> Table:
    """Read and check the table at ``path``; TableError naming the row and column.

    ``extra_enumerations`` adds enumerations defined elsewhere (none so far).
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise TableError(f"{path}: {exc}") from None
    return table_from_data(data, path, text, extra_enumerations)


def table_from_data(data: dict[str, Any], path: Path, text: str,
                    extra_enumerations: dict[str, tuple[Item, ...]] | None = None) -> Table:
    """The table of ``data`` (what ``variables.toml`` holds, as a dict), checked as
    :func:`load_table` checks a file. ``path`` names it in messages, ``text`` is what its
    GUID hashes. For an FMU whose variables are made by a program (the SSP's source FMU)."""
    path = Path(path)
    fmu = data.get("fmu", {})
    for key in ("model_identifier", "description"):
        if not isinstance(fmu.get(key), str):
            raise _fail(path, "fmu", f"{key}: expected a string")
    error_variable = fmu.get("error_variable")
    if error_variable is not None and not isinstance(error_variable, str):
        raise _fail(path, "fmu", "error_variable: expected a string")
    enumerations = {name: _items(path, name, rows)
                    for name, rows in data.get("enumeration", {}).items()}
    enumerations.update(extra_enumerations or {})
    variants = {key: Variant(key, v["model_identifier"], v.get("description", ""),
                             v.get("names")) for key, v in data.get("variants", {}).items()}
    rows = data.get("variable", [])
    derived = []
    for name, row in data.get("derived", {}).items():
        if not isinstance(row, dict) or not isinstance(row.get("description"), str) \
                or not isinstance(row.get("unit", ""), str) or set(row) - {"unit",
                                                                         "description"}:
            raise _fail(path, f"derived {name!r}", "expected a unit and a description")
        derived.append(Derived(name, row.get("unit", ""), row["description"]))
    documentation = data.get("documentation", {})
    if not isinstance(documentation, dict) or set(documentation) - {"equations"} \
            or not isinstance(documentation.get("equations", ""), str):
        raise _fail(path, "documentation", "expected only equations, a string")
    me = data.get("model_exchange")
    indicators: list[EventIndicator] = []
    if me is not None:
        if not isinstance(me, dict) or set(me) - {"event_indicator"}:
            raise _fail(path, "model_exchange", "expected only event_indicator rows")
        for row in me.get("event_indicator", []):
            if not isinstance(row, dict) or set(row) != {"name", "description"} \
                    or not all(isinstance(row[k], str) for k in row):
                raise _fail(path, "model_exchange.event_indicator",
                            f"expected a name and a description, got {row!r}")
            indicators.append(EventIndicator(row["name"], row["description"]))
    counter = iter(range(len(rows)))
    variables = []
    for row in rows:
        native_only = isinstance(row, dict) and row.get("native_only") is True
        variables.append(_variable(path, -1 if native_only else next(counter), row,
                                   enumerations))
    table = Table(path=path, text=text, model_identifier=fmu["model_identifier"],
                  description=fmu["description"], error_variable=error_variable,
                  variants=variants, enumerations=enumerations,
                  variables=tuple(variables),
                  derived=tuple(derived), equations=documentation.get("equations", ""),
                  event_indicators=tuple(indicators), model_exchange=me is not None)
    _check_references(table)
    return table
