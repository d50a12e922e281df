"""Build ``EhssPlant.fmu`` from the sources (``plant_fmu.build.build_fmu(dest_dir)``).

The plain modules are copied into a staging directory as the package ``ehss_plant_core``
(unique to this FMU, so it never collides with ``plant_fmu`` or another FMU's modules in
the host's one interpreter) next to the slave script ``ehss_plant_slave.py``; pythonfmu
then bundles both into ``resources/``. The FMU imports only the standard library, the
bundled ``pythonfmu`` facade and ``ehss_plant_core``.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
SLAVE_SCRIPT = HERE / "ehss_plant_slave.py"
CORE_PACKAGE = "ehss_plant_core"
CORE_MODULES = ("parameters.py", "physics.py", "sensors.py")
SHIM_SOURCE = HERE / "shim" / "ehss_status_shim.c"
LINUX_BINARY = "binaries/linux64/EhssPlant.so"
LINUX_REAL_BINARY = "binaries/linux64/EhssPlant_pythonfmu.so"

__all__ = ["build_fmu", "CORE_PACKAGE", "CORE_MODULES"]


def _forget_staging_modules(staging: str) -> None:
    """Drop the modules and path entry pythonfmu's builder imported from ``staging``.

    The builder imports the slave script to read its variables; leaving those modules in
    ``sys.modules`` would make a later FMU instance in this process reuse them instead of
    the files inside the FMU.
    """
    for name in list(sys.modules):
        if name == "ehss_plant_slave" or name == CORE_PACKAGE or name.startswith(
                CORE_PACKAGE + "."):
            del sys.modules[name]
    while staging in sys.path:
        sys.path.remove(staging)


def build_fmu(dest_dir: Path) -> Path:
    """Write ``EhssPlant.fmu`` into ``dest_dir`` (created if missing) and return its path."""
    from pythonfmu.builder import FmuBuilder

    dest_dir = Path(dest_dir)
    dest_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="ehss_plant_build_") as tmp:
        staging = Path(tmp)
        script = staging / SLAVE_SCRIPT.name
        shutil.copy2(SLAVE_SCRIPT, script)
        core = staging / CORE_PACKAGE
        core.mkdir()
        (core / "__init__.py").write_text(
            '"""Plain physics modules of EhssPlant (copied from plant_fmu at build time)."""\n')
        for module in CORE_MODULES:
            shutil.copy2(HERE / module, core / module)
        try:
            path = FmuBuilder.build_FMU(
                script, dest=dest_dir, project_files=[core],
                canGetAndSetFMUstate="true", canSerializeFMUstate="true",
                canHandleVariableCommunicationStepSize="true",
                canBeInstantiatedOnlyOncePerProcess="false",
                needsExecutionTool="false")
        finally:
            _forget_staging_modules(str(staging))
    _install_status_shim(Path(path))
    return Path(path)


def _fmi_include_dir() -> Path:
    """Directory holding the FMI 2.0 headers (fmpy ships them as ``fmpy/c-code``)."""
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "c-code"


def _value_reference(model_description: bytes, name: str) -> int:
    """Value reference of the variable ``name`` in a modelDescription.xml."""
    for var in ET.fromstring(model_description).iter("ScalarVariable"):
        if var.get("name") == name:
            return int(var.get("valueReference"))
    raise RuntimeError(f"variable {name!r} missing from modelDescription.xml")


def _install_status_shim(fmu: Path) -> None:
    """Replace the linux64 binary by the status shim, pythonfmu's library moved beside it.

    The shim (``shim/ehss_status_shim.c``) reports fmi2Error where pythonfmu could only
    report fmi2Discard or fmi2Fatal; see its header comment. Needs a C compiler (``cc``).
    """
    with zipfile.ZipFile(fmu) as zin:
        entries = [(info, zin.read(info.filename)) for info in zin.infolist()]
    md = next(data for info, data in entries if info.filename == "modelDescription.xml")
    vr = _value_reference(md, "plant_error")
    with tempfile.TemporaryDirectory(prefix="ehss_plant_shim_") as tmp:
        shim = Path(tmp) / "EhssPlant.so"
        cc = sysconfig.get_config_var("CC") or "cc"
        cmd = [cc.split()[0], "-shared", "-fPIC", "-O2", f"-I{_fmi_include_dir()}",
               f"-DEHSS_ERROR_VR={vr}", str(SHIM_SOURCE), "-o", str(shim), "-ldl"]
        subprocess.run(cmd, check=True, capture_output=True)
        shim_bytes = shim.read_bytes()
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as zout:
        for info, data in entries:
            if info.filename == LINUX_BINARY:
                zout.writestr(LINUX_REAL_BINARY, data)
                zout.writestr(LINUX_BINARY, shim_bytes)
            else:
                zout.writestr(info, data)
