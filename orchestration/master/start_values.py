"""Start values: the parameter values one run sets on one FMU, and what the FMU holds after.

When they are set. FMI 2.0 (section 4.2.4, the state machine of a co-simulation slave)
allows ``fmi2SetReal``/``Integer``/``Boolean`` in state *Instantiated* on every variable of
variability other than constant with initial = "exact" or "approx" (every parameter; and
inputs), and in *Initialization Mode* on those with initial = "exact" and on inputs.
Nothing in it keeps an FMU from putting its parameters back to their start values in
``fmi2SetupExperiment``, and some FMUs (20-sim's among them) do: values set before it are
lost without a word. So the master sets them after ``fmi2SetupExperiment`` and before
``fmi2EnterInitializationMode``, in the order of FMPy's ``simulate_fmu``: an FMU that
resets in ``fmi2SetupExperiment`` keeps them, and one that needs a value before
initialisation (a value its ``fmi2EnterInitializationMode`` sizes or selects something
with) has it there. libcosim sets them after ``fmi2EnterInitializationMode``, which is
also after the reset. FMI 1.0 co-simulation has no setup call and no initialisation
mode: the values are set after ``fmiInstantiateSlave`` and before
``fmiInitializeSlave``, on an instance instantiated for this run.

What the FMU holds. After ``fmi2ExitInitializationMode`` the master reads every value it
set back (:meth:`StartValues.held`) and refuses the run if the FMU holds another one
(:meth:`StartValues.changed`): a parameter or an input is the environment's to change,
never the FMU's. The values read back are what run.json records.

Both cost one FMI call per type and run (``fmi2SetReal``, ``fmi2SetInteger`` for Integer
and Enumeration, ``fmi2SetBoolean``; the same getters), none per step.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

#: FMI 2.0 type -> (the setter/getter's suffix, the Python type the master sets).
_KINDS: dict[str, tuple[str, Callable[[Any], Any]]] = {
    "Real": ("Real", float),
    "Integer": ("Integer", int),
    "Enumeration": ("Integer", int),
    "Boolean": ("Boolean", bool),
}


@dataclass(frozen=True)
class _Group:
    """The start values of one FMI call: canonical names, value references, values."""

    suffix: str
    names: tuple[str, ...]
    vrs: tuple[int, ...]
    values: tuple[Any, ...]


@dataclass(frozen=True)
class Difference:
    """A value the FMU holds after initialisation that is not the one the master set."""

    name: str
    set: Any
    held: Any

    def __str__(self) -> str:
        return f"{self.name} = {self.held!r} (set {self.set!r})"


class StartValues:
    """The start values of one component for one run, grouped by FMI call.

    Args:
        entries: (canonical name, value reference, FMI type, value) per value; the value
            is converted to the type the master sets (Real: float, Integer and
            Enumeration: int, Boolean: bool), already checked by
            :func:`~orchestration.master.model_description.check_system`.
        checked: the names whose value the FMU must still hold after initialisation (the
            others, inputs the master sets itself in initialisation mode, are not read
            back); None: all of them.
    """

    def __init__(self, entries: Iterable[tuple[str, int, str, Any]],
                 checked: Iterable[str] | None = None):
        rows = []
        for name, vr, kind, value in entries:
            suffix, convert = _KINDS[kind]
            rows.append((name, vr, suffix, convert(value)))
        keep = None if checked is None else set(checked)
        self.order = tuple(row[0] for row in rows)
        self.values = {row[0]: row[3] for row in rows}
        self.groups = _grouped(rows)
        self.checked = _grouped([r for r in rows if keep is None or r[0] in keep])

    def apply(self, slave: Any) -> None:
        """Set every value: one ``fmi2Set<Type>`` call per type (an fmpy ``FMU2Slave``, or
        ``fmiSet<Type>`` of an ``FMU1Slave``)."""
        for group in self.groups:
            getattr(slave, f"set{group.suffix}")(list(group.vrs), list(group.values))

    def held(self, slave: Any) -> dict[str, Any]:
        """Name -> the value the FMU holds, for every value read back: one
        ``fmi2Get<Type>`` call per type (an fmi2Boolean other than fmi2False is true)."""
        out: dict[str, Any] = {}
        for group in self.checked:
            got = getattr(slave, f"get{group.suffix}")(list(group.vrs))
            if group.suffix == "Boolean":
                got = [value != 0 for value in got]
            out.update(zip(group.names, got, strict=True))
        return {n: out[n] for n in self.order if n in out}

    def changed(self, held: Mapping[str, Any]) -> list[Difference]:
        """The values read back (``held``) that differ from the ones set, in set order."""
        return [Difference(n, self.values[n], held[n]) for n in self.order
                if n in held and held[n] != self.values[n]]


def _grouped(rows: Iterable[tuple[str, int, str, Any]]) -> list[_Group]:
    """(name, value reference, call suffix, value) rows as one group per call, in the
    order each call first appears."""
    by_suffix: dict[str, list[tuple[str, int, Any]]] = {}
    for name, vr, suffix, value in rows:
        by_suffix.setdefault(suffix, []).append((name, vr, value))
    return [_Group(suffix, *map(tuple, zip(*group, strict=True)))
            for suffix, group in by_suffix.items()]
