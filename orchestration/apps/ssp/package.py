"""An open SSP package: its zip members, its XML with line numbers, where an element is.

Every message about a package names the package file, the member and, for an element of
an XML member, its line and its path in the system tree, so a refusal points at the text
to change: ``pkg.ssp: SystemStructure.ssd line 12: System 'top'/Component 'a': ...``.
The XML is read with lxml (line numbers, no entity expansion, no network access).
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from lxml import etree

from orchestration.errors import UserInputError
from orchestration.master.model_description import MAX_MODEL_DESCRIPTION

_PARSER = etree.XMLParser(resolve_entities=False, no_network=True, huge_tree=False)


def local_name(tag: str) -> str:
    """``Component`` of ``{uri}Component``."""
    return tag.rpartition("}")[2]


def namespace(tag: str) -> str:
    """``uri`` of ``{uri}Component`` (empty without a namespace)."""
    return tag[1:].partition("}")[0] if tag.startswith("{") else ""


def child_elements(element: etree._Element | None) -> list[etree._Element]:
    """The element children of ``element`` (comments and processing instructions left
    out)."""
    return [] if element is None else [e for e in element if isinstance(e.tag, str)]


@dataclass
class Package:
    """The package ``ssp`` opened as ``zf``; ``member_of`` maps each extracted FMU file to
    its member name, so an FMU's errors can name ``pkg.ssp!/resources/x.fmu``."""

    ssp: Path
    zf: zipfile.ZipFile
    extract_dir: Path
    member_of: dict[Path, str] = field(default_factory=dict)

    def at(self, member: str, element: etree._Element | None = None, path: str = "") -> str:
        """``pkg.ssp: member line N: path``: where a message points."""
        text = f"{self.ssp}: {member}"
        if element is not None and element.sourceline:
            text += f" line {element.sourceline}"
        return f"{text}: {path}" if path else text

    def number(self, member: str, element: etree._Element, attr: str, path: str,
               default: float | None = None, unit: str = "") -> float | None:
        """The attribute ``attr`` of ``element`` (in ``member``, at ``path``) as a float,
        ``default`` when it is absent; UserInputError naming where (:meth:`at`) and that a
        number (in ``unit``) was expected."""
        text = element.get(attr)
        if text is None:
            return default
        try:
            return float(text)
        except ValueError:
            where = f" in {unit}" if unit else ""
            raise UserInputError(f"{self.at(member, element, path)} {attr}: expected a "
                                 f"number{where}, got {text!r}") from None

    def has(self, name: str) -> str | None:
        """The member called ``name`` (normalised), or ``None``."""
        member = str(PurePosixPath(name))
        return member if member in self.zf.namelist() else None

    def xml(self, member: str) -> etree._Element:
        """The root element of the XML member ``member``."""
        try:
            return etree.fromstring(self.zf.read(member), _PARSER)
        except etree.XMLSyntaxError as exc:
            raise UserInputError(f"{self.ssp}: {member}: not well-formed XML ({exc})") from None

    def fmi_version(self, member: str) -> str | None:
        """The ``fmiVersion`` of the FMU ``member`` (``None`` if it has no readable model
        description: the master then says what is wrong with it)."""
        try:
            with zipfile.ZipFile(self.zf.open(member)) as fmu:
                if fmu.getinfo("modelDescription.xml").file_size > MAX_MODEL_DESCRIPTION:
                    return None
                root = etree.fromstring(fmu.read("modelDescription.xml"), _PARSER)
        except (KeyError, zipfile.BadZipFile, etree.XMLSyntaxError):
            return None
        return root.get("fmiVersion")

    def extract(self, member: str) -> Path:
        """Extract ``member`` under the extraction folder; remember where it came from."""
        path = Path(self.zf.extract(member, self.extract_dir))
        self.member_of[path] = member
        self.member_of[path.resolve()] = member
        return path

    def inside(self, member: str) -> str:
        """How a user names a member: ``pkg.ssp!/resources/x.fmu``."""
        return f"{self.ssp}!/{member}"
