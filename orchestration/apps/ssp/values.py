"""Parameter values of a package: ``.ssv`` parameter sets and the bindings that use them.

A ``ssd:ParameterBinding`` takes its values from a ``.ssv`` file (``source``) or inline
``ssd:ParameterValues``, renames and transforms them through an optional
ParameterMapping (:mod:`.mapping`), and strips the optional ``prefix`` from the other
names that start with it (names without it are not for this element). Later bindings of
an element win over earlier ones.
"""

from __future__ import annotations

from lxml import etree

from orchestration.apps.ssp.mapping import apply_mapping, read_mapping
from orchestration.apps.ssp.model import SCALAR_TYPES, ParameterValue
from orchestration.apps.ssp.package import Package, local_name, namespace
from orchestration.apps.ssp.xml_names import SSV_NS, q
from orchestration.errors import UserInputError


def parse_value(ssp_type: str, text: str, where: str) -> ParameterValue:
    """The Python value of an ``ssv`` value attribute of type ``ssp_type``."""
    try:
        if ssp_type == "Real":
            return float(text)
        if ssp_type in ("Integer", "Enumeration"):
            return int(text)
        if ssp_type == "Boolean":
            if text in ("true", "1"):
                return True
            if text in ("false", "0"):
                return False
            raise ValueError(text)
        return text
    except ValueError:
        raise UserInputError(f"{where}: expected a {ssp_type} value, got {text!r}") from None


def parameter_set(pkg: Package, member: str, root: etree._Element) -> dict[str, ParameterValue]:
    """The values of the ``ssv:ParameterSet`` ``root`` (in the XML member ``member``)."""
    if root.tag != q("ssv", "ParameterSet"):
        raise UserInputError(f"{pkg.at(member, root)}: expected an ssv:ParameterSet root "
                             f"element in namespace {SSV_NS}, found {local_name(root.tag)} "
                             f"in namespace {namespace(root.tag) or '(none)'}")
    values: dict[str, ParameterValue] = {}
    for p in root.iterfind(f"{q('ssv', 'Parameters')}/{q('ssv', 'Parameter')}"):
        name = p.get("name")
        if not name:
            raise UserInputError(f"{pkg.at(member, p)}: ssv:Parameter without a name")
        for ssp_type in (*SCALAR_TYPES, "Enumeration"):
            el = p.find(q("ssv", ssp_type))
            if el is not None:
                values[name] = parse_value(ssp_type, el.get("value", ""),
                                           pkg.at(member, el, name))
                break
        else:
            raise UserInputError(f"{pkg.at(member, p)}: parameter {name!r} has no Real, "
                                 "Integer, Boolean or String value")
    return values


def _source_values(pkg: Package, member: str, b: etree._Element,
                   where: str) -> dict[str, ParameterValue]:
    inline = b.find(f"{q('ssd', 'ParameterValues')}/{q('ssv', 'ParameterSet')}")
    if inline is not None:
        return parameter_set(pkg, member, inline)
    source = b.get("source")
    if not source:
        values = b.find(q("ssd", "ParameterValues"))
        found = [e for e in (values if values is not None else []) if isinstance(e.tag, str)]
        if found:  # a ParameterSet in another namespace
            return parameter_set(pkg, member, found[0])
        raise UserInputError(f"{pkg.at(member, b, where)} ParameterBinding: expected a "
                             "source attribute or ParameterValues")
    ssv = pkg.has(source)
    if ssv is None:
        raise UserInputError(f"{pkg.at(member, b, where)} ParameterBinding source: no file "
                             f"{source!r} in the package")
    return parameter_set(pkg, ssv, pkg.xml(ssv))


def bindings(pkg: Package, member: str, element: etree._Element,
             where: str) -> dict[str, ParameterValue]:
    """All parameter values bound to ``element`` (``where`` names it), later bindings
    winning, with names relative to the element."""
    values: dict[str, ParameterValue] = {}
    for b in element.iterfind(f"{q('ssd', 'ParameterBindings')}/{q('ssd', 'ParameterBinding')}"):
        found = _source_values(pkg, member, b, where)
        entries = read_mapping(pkg, member, b)
        mapped = {e.source for e in entries}
        prefix = b.get("prefix", "")
        values.update({name[len(prefix):]: value for name, value in found.items()
                       if name.startswith(prefix) and name not in mapped})
        values.update(apply_mapping(found, entries))
    return values
