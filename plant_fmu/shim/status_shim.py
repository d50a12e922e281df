"""The fmi2Error status shim shared by the project's pythonfmu FMUs.

pythonfmu 0.7 cannot report fmi2Error: a Python exception in the slave becomes fmi2Fatal
and destroys the instance, and ``do_step`` returning False becomes fmi2Discard. A slave
that wants fmi2Error therefore never raises; it logs the cause with status fmi2Error,
sets an Integer **local** error variable (0 = no error) and returns False from
``do_step``. The C shim ``ehss_status_shim.c`` (beside this module) is compiled into the
FMU's ``binaries/linux64/<modelIdentifier>.so``; it forwards every FMI call to
pythonfmu's library, shipped beside it as ``<modelIdentifier>_pythonfmu.so``, and returns
fmi2Error

* from ``fmi2ExitInitializationMode`` when the error variable is non-zero afterwards, and
* from ``fmi2DoStep`` when pythonfmu reports fmi2Discard.

Used by ``plant_fmu/build.py`` (``plant_error``) and ``controller_fmu/build.py``
(``controller_error``). Needs a C compiler (``cc``) and the FMI 2.0 headers fmpy ships in
``fmpy/c-code``. win64 keeps pythonfmu's DLL without the shim.
"""

from __future__ import annotations

import subprocess
import sysconfig
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

#: The C source of the shim.
SHIM_SOURCE = Path(__file__).resolve().parent / "ehss_status_shim.c"
#: Suffix of pythonfmu's library once the shim has taken its file name.
REAL_LIBRARY_SUFFIX = "_pythonfmu"

__all__ = ["SHIM_SOURCE", "REAL_LIBRARY_SUFFIX", "compile_status_shim",
           "install_status_shim", "model_identifier", "value_reference"]


def fmi_include_dir() -> Path:
    """Directory holding the FMI 2.0 headers (fmpy ships them as ``fmpy/c-code``)."""
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "c-code"


def value_reference(model_description: bytes, name: str) -> int:
    """Value reference of the Integer variable ``name`` in a modelDescription.xml.

    Raises RuntimeError if the variable is missing or not an Integer (the shim reads it
    with fmi2GetInteger).
    """
    for var in ET.fromstring(model_description).iter("ScalarVariable"):
        if var.get("name") == name:
            if var.find("Integer") is None:
                raise RuntimeError(f"variable {name!r} of modelDescription.xml is not an "
                                   "Integer")
            return int(var.get("valueReference"))
    raise RuntimeError(f"variable {name!r} missing from modelDescription.xml")


def model_identifier(model_description: bytes) -> str:
    """The Co-Simulation ``modelIdentifier`` of a modelDescription.xml."""
    cosim = ET.fromstring(model_description).find("CoSimulation")
    if cosim is None or not cosim.get("modelIdentifier"):
        raise RuntimeError("modelDescription.xml has no CoSimulation modelIdentifier")
    return cosim.get("modelIdentifier")


def compile_status_shim(output: Path, error_vr: int, real_library: str) -> Path:
    """Compile the shim into the shared library ``output`` and return its path.

    Args:
        output: file to write (``<modelIdentifier>.so``).
        error_vr: value reference of the slave's Integer error variable
            (``-DEHSS_ERROR_VR``).
        real_library: file name of pythonfmu's library, looked up in the directory of the
            shim at load time (``-DREAL_LIBRARY``), e.g. ``EhssPlant_pythonfmu.so``.

    Raises subprocess.CalledProcessError (with the compiler's output) if compiling fails.
    """
    if "/" in real_library or '"' in real_library or "\\" in real_library:
        raise ValueError(f"real_library must be a plain file name, got {real_library!r}")
    output = Path(output)
    cc = sysconfig.get_config_var("CC") or "cc"
    cmd = [cc.split()[0], "-shared", "-fPIC", "-O2", f"-I{fmi_include_dir()}",
           f"-DEHSS_ERROR_VR={int(error_vr)}", f'-DREAL_LIBRARY="{real_library}"',
           str(SHIM_SOURCE), "-o", str(output), "-ldl"]
    subprocess.run(cmd, check=True, capture_output=True)
    return output


def install_status_shim(fmu: Path, error_variable: str) -> None:
    """Make the status shim the linux64 binary of ``fmu`` (rewritten in place).

    pythonfmu's ``binaries/linux64/<id>.so`` is renamed ``<id>_pythonfmu.so`` and the shim,
    compiled for the value reference of the Integer variable ``error_variable``, takes
    its place; every other entry is copied unchanged.
    """
    fmu = Path(fmu)
    with zipfile.ZipFile(fmu) as zin:
        entries = [(info, zin.read(info.filename)) for info in zin.infolist()]
    md = next(data for info, data in entries if info.filename == "modelDescription.xml")
    ident = model_identifier(md)
    binary = f"binaries/linux64/{ident}.so"
    real_name = f"{ident}{REAL_LIBRARY_SUFFIX}.so"
    names = {info.filename for info, _ in entries}
    if binary not in names:
        raise RuntimeError(f"{fmu}: no {binary} to wrap")
    if f"binaries/linux64/{real_name}" in names:
        raise RuntimeError(f"{fmu}: the status shim is installed already")
    vr = value_reference(md, error_variable)
    with tempfile.TemporaryDirectory(prefix="ehss_status_shim_") as tmp:
        shim_bytes = compile_status_shim(Path(tmp) / f"{ident}.so", vr,
                                         real_name).read_bytes()
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as zout:
        for info, data in entries:
            if info.filename == binary:
                zout.writestr(f"binaries/linux64/{real_name}", data)
                zout.writestr(binary, shim_bytes)
            else:
                zout.writestr(info, data)
