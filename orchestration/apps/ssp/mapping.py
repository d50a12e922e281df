"""SSP ParameterMapping: renaming and linear transformation of bound parameter values.

A ``ssd:ParameterMapping`` in a ``ssd:ParameterBinding`` (inline ``ssm:ParameterMapping``,
or a ``.ssm`` file named by ``source``) maps the names of the binding's parameter source
to the names of the element it binds. Each ``ssm:MappingEntry source="a" target="b"``
gives the value of source parameter ``a`` to target ``b``, through an optional
``ssc:LinearTransformation``: b = factor a + offset (factor default 1, offset default 0;
Real values only); source names are the names written in the parameter source, target
names the element's own (the binding's ``prefix`` applies to the other names). Source
parameters that no entry names keep their names, as without a mapping. Boolean, Integer
and Enumeration mapping transformations are refused, naming the file, line and element;
values are taken in the units they are written in (no unit conversion).
"""

from __future__ import annotations

from dataclasses import dataclass

from lxml import etree

from orchestration.apps.ssp.model import ParameterValue
from orchestration.apps.ssp.package import Package, child_elements, local_name, namespace
from orchestration.apps.ssp.xml_names import SSM_NS, q
from orchestration.errors import UserInputError

_REFUSED_TRANSFORMATIONS = ("BooleanMappingTransformation", "IntegerMappingTransformation",
                            "EnumerationMappingTransformation")


@dataclass(frozen=True)
class MappingEntry:
    """Target parameter ``target`` takes factor * value(source) + offset."""

    source: str
    target: str
    factor: float = 1.0
    offset: float = 0.0
    where: str = ""


def _entries(pkg: Package, member: str, root: etree._Element) -> list[MappingEntry]:
    if root.tag != f"{{{SSM_NS}}}ParameterMapping":
        raise UserInputError(f"{pkg.at(member, root)}: expected an ssm:ParameterMapping "
                             f"element in namespace {SSM_NS}, found {local_name(root.tag)} "
                             f"in namespace {namespace(root.tag) or '(none)'}")
    out = []
    for el in root.iterfind(f"{{{SSM_NS}}}MappingEntry"):
        where = pkg.at(member, el, f"ssm:MappingEntry {el.get('source')!r}")
        source, target = el.get("source"), el.get("target")
        if not source or not target:
            raise UserInputError(f"{where}: expected source and target attributes")
        factor, offset = 1.0, 0.0
        for t in child_elements(el):
            name = local_name(t.tag)
            if name == "LinearTransformation":
                factor = pkg.number(member, t, "factor", "ssc:LinearTransformation", 1.0)
                offset = pkg.number(member, t, "offset", "ssc:LinearTransformation", 0.0)
            elif name in _REFUSED_TRANSFORMATIONS:
                raise UserInputError(f"{pkg.at(member, t, 'ssc:' + name)}: {name} is not "
                                     "supported (only ssc:LinearTransformation of Real "
                                     "values)")
        out.append(MappingEntry(source, target, factor, offset, where))
    return out


def read_mapping(pkg: Package, member: str, binding: etree._Element) -> list[MappingEntry]:
    """The entries of ``binding``'s ParameterMapping (none without one); ``member`` is
    the XML member ``binding`` is in."""
    mapping = binding.find(q("ssd", "ParameterMapping"))
    if mapping is None:
        return []
    source = mapping.get("source")
    if source:
        ssm = pkg.has(source)
        if ssm is None:
            raise UserInputError(f"{pkg.at(member, mapping, 'ssd:ParameterMapping')} source: "
                                 f"no file {source!r} in the package")
        return _entries(pkg, ssm, pkg.xml(ssm))
    inline = child_elements(mapping)
    if len(inline) != 1:
        raise UserInputError(f"{pkg.at(member, mapping, 'ssd:ParameterMapping')}: expected "
                             "a source attribute or one inline ssm:ParameterMapping")
    return _entries(pkg, member, inline[0])


def apply_mapping(values: dict[str, ParameterValue],
                  entries: list[MappingEntry]) -> dict[str, ParameterValue]:
    """The target values of ``entries``, from ``values`` (named as in the parameter
    source): renamed and transformed."""
    out: dict[str, ParameterValue] = {}
    for e in entries:
        if e.source not in values:
            raise UserInputError(f"{e.where}: the parameter source has no parameter "
                                 f"{e.source!r}")
        value = values[e.source]
        if e.factor != 1.0 or e.offset != 0.0:
            if isinstance(value, bool) or not isinstance(value, float):
                raise UserInputError(f"{e.where}: a LinearTransformation needs a Real "
                                     f"value, got {value!r}")
            value = e.factor * value + e.offset
        out[e.target] = value
    return out
