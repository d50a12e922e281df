"""Read an SSP package into a :class:`~orchestration.apps.ssp.model.SystemDescription`.

Supported: SSP 1.0 documents, and SSP 2.0 documents (``version="2.0"``, the same
namespaces) whose content is the 1.0 subset; FMU components; nested systems and system
connectors, flattened, and linear transformations on connections (:mod:`.flatten`);
parameter bindings on components and systems (``.ssv`` files or inline values, the
binding's ``prefix``, ParameterMapping with linear transformations: :mod:`.values`,
:mod:`.mapping`); the time grid of DefaultExperiment and
the masters' annotations (:mod:`.experiment`). Everything else is refused with a
``UserInputError`` naming the package, the file inside it, the line and the element
(docs/interop.md lists what is refused and why).
"""

from __future__ import annotations

import zipfile
from pathlib import Path

from orchestration.apps.ssp.experiment import read_experiment
from orchestration.apps.ssp.flatten import flatten
from orchestration.apps.ssp.model import SystemDescription
from orchestration.apps.ssp.package import Package, local_name, namespace
from orchestration.apps.ssp.values import parse_value
from orchestration.apps.ssp.xml_names import SSD_FILE, SSD_NS, q
from orchestration.errors import UserInputError
from orchestration.master.model_description import MAX_FMU_UNZIPPED, MAX_MODEL_DESCRIPTION

__all__ = ["SSD_VERSIONS", "parse_value", "read_package", "read_ssp"]

#: The SSD ``version`` attributes the import reads (2.0: its 1.0 subset).
SSD_VERSIONS: tuple[str, ...] = ("1.0", "2.0")


def _open(ssp: Path) -> zipfile.ZipFile:
    if not ssp.is_file():
        raise UserInputError(f"{ssp}: no such SSP file")
    try:
        zf = zipfile.ZipFile(ssp)
    except zipfile.BadZipFile:
        raise UserInputError(f"{ssp}: not an SSP package (expected a zip archive)") from None
    if SSD_FILE not in zf.namelist():
        zf.close()
        raise UserInputError(f"{ssp}: expected {SSD_FILE} at the root of the package")
    total = sum(m.file_size for m in zf.infolist())
    if total > MAX_FMU_UNZIPPED or zf.getinfo(SSD_FILE).file_size > MAX_MODEL_DESCRIPTION:
        zf.close()
        raise UserInputError(f"{ssp}: the package's files are larger than the limit of "
                             f"{MAX_FMU_UNZIPPED >> 30} GiB ({SSD_FILE}: "
                             f"{MAX_MODEL_DESCRIPTION >> 20} MiB)")
    return zf


def read_package(ssp: Path, extract_dir: Path) -> tuple[SystemDescription, dict[Path, str]]:
    """Read the package ``ssp``, extracting its FMUs under ``extract_dir``; also return
    each extracted FMU's member name in the package (to name it in messages).

    Every error in the package is a ``UserInputError`` naming the file and the element.
    """
    ssp = Path(ssp)
    with _open(ssp) as zf:
        pkg = Package(ssp, zf, Path(extract_dir))
        root = pkg.xml(SSD_FILE)
        if root.tag != q("ssd", "SystemStructureDescription"):
            raise UserInputError(f"{pkg.at(SSD_FILE, root)}: expected an "
                                 f"ssd:SystemStructureDescription in namespace {SSD_NS}, "
                                 f"found {local_name(root.tag)} in namespace "
                                 f"{namespace(root.tag) or '(none)'}")
        if root.get("version") not in SSD_VERSIONS:
            raise UserInputError(f"{pkg.at(SSD_FILE, root, 'SystemStructureDescription')} "
                                 f"version: expected an SSP 1.0 or 2.0 document "
                                 f"(version=\"1.0\" or \"2.0\"), got {root.get('version')!r}")
        sys_el = root.find(q("ssd", "System"))
        if sys_el is None:
            raise UserInputError(f"{pkg.at(SSD_FILE, root)}: expected an ssd:System element")
        components, connections = flatten(pkg, sys_el)
        system = SystemDescription(name=root.get("name", ssp.stem), components=components,
                                   connections=connections)
        read_experiment(pkg, root, system)
    return system, pkg.member_of


def read_ssp(ssp: Path, extract_dir: Path) -> SystemDescription:
    """Read the package ``ssp``, extracting its FMUs under ``extract_dir``
    (:func:`read_package` without the member names)."""
    return read_package(ssp, extract_dir)[0]
