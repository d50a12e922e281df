"""The FMI 2.0 rules of a Co-Simulation modelDescription.xml that matter to a host, checked
with ElementTree: :func:`problems` returns one line per broken rule (empty: all hold).

Rules (FMI 2.0.4, section 2.2): unique variable names; unique value references per base
type; the legal combinations of causality, variability and initial (the table of section
2.2.7) and Real-only continuous variables; ``start`` present exactly where required or
allowed; ``<ModelStructure>``: every output in ``<Outputs>`` once, in index order, indices
valid, dependencies on inputs only; ``<InitialUnknowns>`` exactly the outputs with
``initial`` approx or calculated (and calculated parameters), dependencies on knowns only;
with ``<ModelExchange>`` also: ``<Derivatives>`` exactly the variables with a
``derivative`` attribute, in index order, each naming a continuous Real; the states and
derivatives among the ``<InitialUnknowns>`` (section 2.2.8); the states among the knowns of
``<Outputs>``;
every ``unit`` and ``displayUnit`` defined, every ``<Unit>`` with its ``<BaseUnit>`` (a
project rule: the standard makes it optional); ``min <= start <= max``; a
``<DefaultExperiment>`` with start < stop and step > 0 (a project rule).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

__all__ = ["ALLOWED_INITIAL", "problems"]

#: (causality, variability) -> the allowed values of ``initial`` (None: not given), the
#: first being the default (FMI 2.0, section 2.2.7, the table of causality and variability
#: with its cases a to e). A pair missing here is illegal.
ALLOWED_INITIAL: dict[tuple[str, str], tuple[str | None, ...]] = {
    ("parameter", "fixed"): ("exact",), ("parameter", "tunable"): ("exact",),
    ("calculatedParameter", "fixed"): ("calculated", "approx"),
    ("calculatedParameter", "tunable"): ("calculated", "approx"),
    ("input", "discrete"): (None,), ("input", "continuous"): (None,),
    ("output", "constant"): ("exact",), ("local", "constant"): ("exact",),
    ("output", "discrete"): ("calculated", "exact", "approx"),
    ("output", "continuous"): ("calculated", "exact", "approx"),
    ("local", "fixed"): ("calculated", "approx"), ("local", "tunable"): ("calculated", "approx"),
    ("local", "discrete"): ("calculated", "exact", "approx"),
    ("local", "continuous"): ("calculated", "exact", "approx"),
    ("independent", "continuous"): (None,),
}
_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration")


def _indices(text: str | None) -> list[str]:
    return (text or "").split()


def _variable_problems(variables: list[ET.Element], unit_names: dict[str, set[str]]
                       ) -> list[str]:
    out: list[str] = []
    names: dict[str, int] = {}
    refs: dict[tuple[str, str], str] = {}
    for index, sv in enumerate(variables, start=1):
        name = sv.get("name", "")
        where = f"variable {index} ({name})"
        if name in names:
            out.append(f"{where}: name used twice (also variable {names[name]})")
        names.setdefault(name, index)
        typed = next((c for c in sv if c.tag in _TYPES), None)
        if typed is None:
            out.append(f"{where}: no type element")
            continue
        base = "Integer" if typed.tag == "Enumeration" else typed.tag
        key = (base, sv.get("valueReference", ""))
        if key in refs:
            out.append(f"{where}: value reference {key[1]} of type {base} also used by "
                       f"{refs[key]}")
        refs.setdefault(key, name)
        causality = sv.get("causality", "local")
        variability = sv.get("variability", "continuous")
        allowed = ALLOWED_INITIAL.get((causality, variability))
        if allowed is None:
            out.append(f"{where}: causality {causality!r} with variability {variability!r} "
                       "is not a legal combination")
            continue
        if variability == "continuous" and typed.tag != "Real":
            out.append(f"{where}: variability 'continuous' needs a Real, not {typed.tag}")
        initial = sv.get("initial")
        if initial not in allowed:
            out.append(f"{where}: initial {initial!r} is not allowed for causality "
                       f"{causality!r} and variability {variability!r} (allowed: {allowed})")
        effective = initial if initial is not None else allowed[0]
        needs_start = (effective in ("exact", "approx") or causality in ("input", "parameter")
                       or variability == "constant")
        has_start = typed.get("start") is not None
        if needs_start and not has_start:
            out.append(f"{where}: start required (causality {causality!r}, initial "
                       f"{effective!r})")
        if has_start and not needs_start:
            out.append(f"{where}: start not allowed (initial {effective!r})")
        unit, shown = typed.get("unit"), typed.get("displayUnit")
        if unit is not None and unit not in unit_names:
            out.append(f"{where}: unit {unit!r} not in <UnitDefinitions>")
        if shown is not None and shown not in unit_names.get(unit or "", set()):
            out.append(f"{where}: displayUnit {shown!r} is not a <DisplayUnit> of unit "
                       f"{unit!r}")
        if typed.tag in ("Real", "Integer"):
            number = float if typed.tag == "Real" else int
            values = {k: number(typed.get(k)) for k in ("min", "start", "max")
                      if typed.get(k) is not None}
            order = [values[k] for k in ("min", "start", "max") if k in values]
            if order != sorted(order):
                out.append(f"{where}: min <= start <= max does not hold: {values}")
    return out


def _structure_problems(root: ET.Element, variables: list[ET.Element]) -> list[str]:
    out: list[str] = []
    n = len(variables)
    structure = root.find("ModelStructure")
    if structure is None:
        return ["no <ModelStructure>"]

    def causality(index: str) -> str | None:
        return variables[int(index) - 1].get("causality", "local") \
            if index.isdigit() and 1 <= int(index) <= n else None

    outputs = [str(i) for i, sv in enumerate(variables, start=1)
               if sv.get("causality") == "output"]
    initial = [str(i) for i, sv in enumerate(variables, start=1)
               if (sv.get("causality") == "output"
                   and (sv.get("initial") or "calculated") in ("approx", "calculated"))
               or sv.get("causality") == "calculatedParameter"]
    knowns_initial = {str(i) for i, sv in enumerate(variables, start=1)
                      if sv.get("causality") == "input"
                      or sv.get("initial") in ("exact", "approx")
                      or sv.get("causality") == "parameter"}
    derivatives: list[str] = []
    states: set[str] = set()
    for i, sv in enumerate(variables, start=1):
        real = sv.find("Real")
        of = real.get("derivative") if real is not None else None
        if of is None:
            continue
        derivatives.append(str(i))
        if not of.isdigit() or not 1 <= int(of) <= n \
                or variables[int(of) - 1].find("Real") is None \
                or variables[int(of) - 1].get("variability", "continuous") != "continuous":
            out.append(f"variable {i}: derivative {of!r} is no continuous Real variable")
            continue
        states.add(of)
    me = root.find("ModelExchange") is not None
    if derivatives and not me:
        out.append("derivative attributes without <ModelExchange>")
    if me:
        listed = structure.find("Derivatives")
        indices = [] if listed is None else [u.get("index", "") for u in listed]
        if indices != derivatives:
            out.append(f"ModelStructure/Derivatives: expected {derivatives}, got {indices}")
        initial = sorted(set(initial) | set(derivatives)
                         | {i for i in states
                            if (variables[int(i) - 1].get("initial") or "calculated")
                            in ("approx", "calculated")}, key=int)
    inputs = {str(i) for i, sv in enumerate(variables, start=1) if sv.get("causality") == "input"}
    for section, expected, knowns in (
            ("Outputs", outputs, inputs | states),
            ("InitialUnknowns", initial, knowns_initial)):
        element = structure.find(section)
        listed = [] if element is None else element.findall("Unknown")
        indices = [u.get("index", "") for u in listed]
        for index in indices:
            if causality(index) is None:
                out.append(f"ModelStructure/{section}: index {index!r} is no variable "
                           f"(1 .. {n})")
        if sorted(set(indices)) != sorted(indices):
            out.append(f"ModelStructure/{section}: an index is listed twice: {indices}")
        if indices != sorted(indices, key=lambda i: int(i) if i.isdigit() else 0):
            out.append(f"ModelStructure/{section}: not in index order: {indices}")
        if set(indices) != set(expected):
            missing = sorted(set(expected) - set(indices), key=int)
            extra = sorted(set(indices) - set(expected))
            out.append(f"ModelStructure/{section}: expected the indices {expected}, missing "
                       f"{missing}, not allowed {extra}")
        for unknown in listed:
            for dep in _indices(unknown.get("dependencies")):
                if dep not in knowns:
                    out.append(f"ModelStructure/{section}: index {unknown.get('index')} "
                               f"depends on {dep}, which is not a known of {section}")
            kinds = unknown.get("dependenciesKind")
            if kinds is not None and len(kinds.split()) != len(
                    _indices(unknown.get("dependencies"))):
                out.append(f"ModelStructure/{section}: index {unknown.get('index')}: "
                           "dependenciesKind and dependencies differ in length")
    return out


def problems(xml: bytes) -> list[str]:
    """Every broken rule of the module docstring in the modelDescription ``xml``."""
    root = ET.fromstring(xml)
    out: list[str] = []
    if root.get("fmiVersion") != "2.0":
        out.append(f"fmiVersion {root.get('fmiVersion')!r}, expected '2.0'")
    if root.find("CoSimulation") is None:
        out.append("no <CoSimulation>")
    unit_names: dict[str, set[str]] = {}
    for unit in root.iter("Unit"):
        unit_names[unit.get("name", "")] = {d.get("name", "") for d in unit.iter("DisplayUnit")}
        if unit.find("BaseUnit") is None:
            out.append(f"unit {unit.get('name')!r} has no <BaseUnit>")
    experiment = root.find("DefaultExperiment")
    if experiment is None:
        out.append("no <DefaultExperiment>")
    else:
        try:
            start, stop, step = (float(experiment.get(k, "nan"))
                                 for k in ("startTime", "stopTime", "stepSize"))
        except ValueError:
            start = stop = step = float("nan")
        if not (start < stop and step > 0):
            out.append(f"<DefaultExperiment> needs startTime < stopTime and stepSize > 0, "
                       f"got {dict(experiment.attrib)}")
    model_variables = root.find("ModelVariables")
    variables = [] if model_variables is None else model_variables.findall("ScalarVariable")
    out += _variable_problems(variables, unit_names)
    out += _structure_problems(root, variables)
    return out
