"""Nested systems and system connectors, flattened into one system of FMU components.

SSP lets a ``ssd:System`` hold components and further systems, each with its own
connectors, connections and parameter bindings. This project's master runs one flat
system, so the import flattens it:

* a component of a nested system ``sub`` is named ``sub.comp`` (systems nest further:
  ``outer.inner.comp``), as fmpy's SSP runner names them;
* a connection to or from a system connector (no ``startElement``/``endElement``: the
  system's own; a nested system's name: that system's) is traced through every system
  connector on its way to the component output that drives it, and becomes one
  connection between components, with the ``ssc:LinearTransformation`` (factor, offset)
  of the one connection on the way that has one (two on one way are refused: composing
  them would round differently from applying them in turn). A component input whose
  chain ends at an undriven system input (the top system's, which nothing outside feeds)
  stays unconnected and keeps its start value;
* a parameter binding of a system names ``comp.variable`` or ``sub.comp.variable``
  relative to that system, or one of the system's parameter connectors, whose value then
  goes to every component parameter connected to it. Bindings of an outer system win over
  inner ones, which win over the component's own, as SSP 1.0 says.

Refused, each naming the file, the line and the element: elements other than
``ssd:Component`` and ``ssd:System`` (signal dictionaries, references to other SSDs),
components that are not FMUs, FMUs of another FMI version than 2.0 and 1.0 (FMI 3.0;
an FMI 1.0 model exchange FMU is refused by the master's check),
components that OSP's annotation steps at a multiple of the base step
(``StepSizeDecimationFactor`` other than 1),
and Boolean, Integer and Enumeration mapping transformations on connections (the
master connects Real variables).
"""

from __future__ import annotations

from dataclasses import dataclass

from lxml import etree

from orchestration.apps.ssp.model import (
    SCALAR_TYPES,
    Component,
    Connection,
    Connector,
    ParameterValue,
)
from orchestration.apps.ssp.package import Package, child_elements, local_name
from orchestration.apps.ssp.values import bindings
from orchestration.apps.ssp.xml_names import FMU_MIME, SSD_FILE, q
from orchestration.errors import UserInputError
from orchestration.master.model_description import FMI_VERSIONS

_REFUSED = ("BooleanMappingTransformation", "IntegerMappingTransformation",
            "EnumerationMappingTransformation")


@dataclass(frozen=True)
class End:
    """One end of a connection: a connector of a component (``system=False``, ``owner``
    its flattened name) or of a system (``owner`` its path, ``""`` for the top)."""

    system: bool
    owner: str
    connector: str


@dataclass(frozen=True)
class Edge:
    """A connection as written, ``where`` its place in the package (file, line, path);
    ``gain`` its (factor, offset), ``None`` without a transformation."""

    start: End
    end: End
    where: str
    gain: tuple[float, float] | None = None


@dataclass
class _Flat:
    components: list[Component]
    edges: list[Edge]
    system_values: dict[End, ParameterValue]


def connectors(element: etree._Element) -> list[Connector]:
    """The ``ssd:Connectors`` of a component or system."""
    out = []
    for c in element.iterfind(f"{q('ssd', 'Connectors')}/{q('ssd', 'Connector')}"):
        ssp_type, unit = "Real", None
        for t in SCALAR_TYPES:
            el = c.find(q("ssc", t))
            if el is not None:
                ssp_type, unit = t, el.get("unit")
                break
        out.append(Connector(c.get("name", ""), c.get("kind", ""), ssp_type, unit))
    return out


def _component(pkg: Package, el: etree._Element, full: str, where: str) -> Component:
    if el.get("type", FMU_MIME) != FMU_MIME:
        raise UserInputError(f"{pkg.at(SSD_FILE, el, where)} type: expected {FMU_MIME}, got "
                             f"{el.get('type')!r}")
    source = el.get("source", "")
    member = pkg.has(source) if source else None
    if member is None:
        raise UserInputError(f"{pkg.at(SSD_FILE, el, where)} source: no file {source!r} in "
                             "the package")
    for d in el.iterfind(".//{*}StepSizeDecimationFactor"):
        factor = d.get("value", (d.text or "").strip())
        if factor not in ("1", "1.0"):
            raise UserInputError(f"{pkg.at(SSD_FILE, d, where)}: StepSizeDecimationFactor "
                                 f"{factor!r} is not supported (this project's master steps "
                                 "every component at the one step size)")
    version = pkg.fmi_version(member)
    if version is not None and version not in FMI_VERSIONS:
        raise UserInputError(f"{pkg.inside(member)}: an FMI {version} FMU ({SSD_FILE} line "
                             f"{el.sourceline}: {where}); this project's master runs FMI "
                             "1.0, 2.0 and 3.0 co-simulation FMUs only")
    return Component(full, pkg.extract(member), connectors(el),
                     bindings(pkg, SSD_FILE, el, where))


def _gain(pkg: Package, t: etree._Element, attr: str, default: float, where: str) -> float:
    text = t.get(attr)
    if text is None:
        return default
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if value != value or value in (float("inf"), float("-inf")):
        raise UserInputError(f"{pkg.at(SSD_FILE, t, where)}: ssc:LinearTransformation "
                             f"{attr}: expected a finite number, got {text!r}")
    return value


def _side(cn: etree._Element, which: str) -> str:
    """``element.connector``, or ``connector`` for the system's own connector."""
    element, connector = cn.get(f"{which}Element"), cn.get(f"{which}Connector")
    return f"{element}.{connector}" if element else str(connector)


def _end(pkg: Package, cn: etree._Element, which: str, path: str,
         local: dict[str, bool], where: str) -> End:
    element, connector = cn.get(f"{which}Element"), cn.get(f"{which}Connector", "")
    if not connector:
        raise UserInputError(f"{pkg.at(SSD_FILE, cn, where)}: expected a {which}Connector")
    if not element:
        return End(True, path, connector)
    if element not in local:
        raise UserInputError(f"{pkg.at(SSD_FILE, cn, where)}: {which}Element {element!r} is "
                             f"not an element of this system ({', '.join(sorted(local))})")
    full = f"{path}.{element}" if path else element
    return End(local[element], full, connector)


def _system_binding(pkg: Package, sys_el: etree._Element, path: str, where: str,
                    flat: _Flat, first: int) -> None:
    """Apply the system's own bindings to its components (from index ``first``) and to
    its parameter connectors."""
    own = {c.name for c in connectors(sys_el) if c.kind in ("parameter", "calculatedParameter")}
    scope = f"{path}." if path else ""
    inner = flat.components[first:]
    for name, value in bindings(pkg, SSD_FILE, sys_el, where).items():
        if name in own:
            flat.system_values[End(True, path, name)] = value
            continue
        full = scope + name
        owner = max((c for c in inner if full.startswith(c.name + ".")),
                    key=lambda c: len(c.name), default=None)
        if owner is None:
            raise UserInputError(f"{pkg.at(SSD_FILE, sys_el, where)} ParameterBinding: "
                                 f"{name!r} names no component variable nor parameter "
                                 "connector of this system")
        owner.parameters[full[len(owner.name) + 1:]] = value


def _collect(pkg: Package, sys_el: etree._Element, path: str, where: str,
             flat: _Flat) -> None:
    first = len(flat.components)
    local: dict[str, bool] = {}
    elements = sys_el.find(q("ssd", "Elements"))
    for el in child_elements(elements):
        kind, name = local_name(el.tag), el.get("name", "")
        here = f"{where}/{kind} {name!r}"
        if kind not in ("Component", "System"):
            raise UserInputError(f"{pkg.at(SSD_FILE, el, here)}: only ssd:Component and "
                                 f"ssd:System elements are supported, found {kind}")
        full = f"{path}.{name}" if path else name
        if not name or name in local or any(c.name == full for c in flat.components):
            raise UserInputError(f"{pkg.at(SSD_FILE, el, here)}: expected a name, unique in "
                                 "the system (and, flattened, among all components)")
        local[name] = kind == "System"
        if kind == "Component":
            flat.components.append(_component(pkg, el, full, here))
        else:
            _collect(pkg, el, full, here, flat)
    _system_binding(pkg, sys_el, path, where, flat, first)
    for cn in sys_el.iterfind(f"{q('ssd', 'Connections')}/{q('ssd', 'Connection')}"):
        label = f"{where}/Connection {_side(cn, 'start')} -> {_side(cn, 'end')}"
        gain = None
        for t in child_elements(cn):
            if local_name(t.tag) in _REFUSED:
                raise UserInputError(f"{pkg.at(SSD_FILE, t, label)}: {local_name(t.tag)} "
                                     "is not supported (the master connects Real variables; "
                                     "ssc:LinearTransformation is)")
            if local_name(t.tag) == "LinearTransformation":
                gain = (_gain(pkg, t, "factor", 1.0, label), _gain(pkg, t, "offset", 0.0, label))
        flat.edges.append(Edge(_end(pkg, cn, "start", path, local, label),
                               _end(pkg, cn, "end", path, local, label),
                               pkg.at(SSD_FILE, cn, label), gain))


def _driver(edge: Edge, into: dict[End, list[Edge]], flat: _Flat
            ) -> tuple[End | ParameterValue | None, tuple[float, float] | None]:
    """What drives the end of ``edge`` (a component output, a system parameter's value,
    or nothing) and the one linear transformation on the way (``None``: none)."""
    end, gain, seen = edge.start, edge.gain, {edge.end}
    while end.system:
        if end in flat.system_values:
            return flat.system_values[end], gain
        drivers = into.get(end, [])
        if not drivers:
            return None, gain
        if drivers[0].gain is not None:
            if gain is not None:
                raise UserInputError(f"{drivers[0].where}: a second LinearTransformation "
                                     f"on the way to {edge.end.owner}.{edge.end.connector} "
                                     "is not supported")
            gain = drivers[0].gain
        end = drivers[0].start
        if end in seen:
            raise UserInputError(f"{drivers[0].where}: the connections through system "
                                 "connectors form a loop")
        seen.add(end)
    return end, gain


def flatten(pkg: Package, sys_el: etree._Element) -> tuple[list[Component], list[Connection]]:
    """The components and component-to-component connections of the top system
    ``sys_el``, nested systems and system connectors flattened."""
    flat = _Flat([], [], {})
    _collect(pkg, sys_el, "", f"System {sys_el.get('name', '')!r}", flat)
    into: dict[End, list[Edge]] = {}
    for e in flat.edges:
        into.setdefault(e.end, []).append(e)
        if len(into[e.end]) > 1:
            kind = "system connector" if e.end.system else "input"
            raise UserInputError(f"{e.where}: {kind} "
                                 f"{e.end.owner or '(top)'}.{e.end.connector} is driven by "
                                 "more than one connection")
    by_name = {c.name: c for c in flat.components}
    connections = []
    for e in flat.edges:
        if e.end.system:
            continue
        src, gain = _driver(e, into, flat)
        if src is None:
            continue
        if isinstance(src, End):
            factor, offset = gain if gain is not None else (1.0, 0.0)
            connections.append(Connection(src.owner, src.connector, e.end.owner,
                                          e.end.connector, factor, offset))
        elif gain is not None:
            raise UserInputError(f"{e.where}: a LinearTransformation on a parameter value "
                                 "from a system parameter connector is not supported")
        else:
            by_name[e.end.owner].parameters[e.end.connector] = src
    return flat.components, connections
