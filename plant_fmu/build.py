"""Build ``EhssPlant.fmu`` from the sources (``plant_fmu.build.build_fmu(dest_dir)``).

The plain modules are copied into a staging directory as the package ``ehss_plant_core``
(unique to this FMU, so it never collides with ``plant_fmu`` or another FMU's modules in
the host's one interpreter) next to the slave script ``ehss_plant_slave.py``; pythonfmu
then bundles both into ``resources/``. The FMU imports only the standard library, the
bundled ``pythonfmu`` facade and ``ehss_plant_core``.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

from plant_fmu.native.build import compile_rk4_module
from plant_fmu.shim import bundle_slave_support, install_status_shim

HERE = Path(__file__).resolve().parent
SLAVE_SCRIPT = HERE / "ehss_plant_slave.py"
CORE_PACKAGE = "ehss_plant_core"
CORE_MODULES = ("parameters.py", "physics.py", "rk4_native.py", "rk4_steppers.py",
                "sensors.py")
#: Integer local variable the status shim reads after fmi2ExitInitializationMode.
ERROR_VARIABLE = "plant_error"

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
        bundle_slave_support(core)  # ehss_plant_core.slave_support
        compile_rk4_module(core)  # ehss_plant_core/_ehss_rk4.abi3.so (native RK4 core)
        try:
            path = FmuBuilder.build_FMU(
                script, dest=dest_dir, project_files=[core],
                canGetAndSetFMUstate="true", canSerializeFMUstate="true",
                canHandleVariableCommunicationStepSize="true",
                canBeInstantiatedOnlyOncePerProcess="false",
                needsExecutionTool="false")
        finally:
            _forget_staging_modules(str(staging))
    # fmi2Error instead of fmi2Discard/fmi2Fatal: plant_fmu/shim (docs/plant.md, "Errors")
    install_status_shim(Path(path), ERROR_VARIABLE)
    return Path(path)
