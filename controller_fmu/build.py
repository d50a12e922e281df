"""Build ``EhssController.fmu``: the slave script plus the plain modules bundled as the
package ``ehss_controller_core`` (unique to this FMU, see docs/ARCHITECTURE.md), with the
status shim of ``plant_fmu/shim`` as the linux64 binary (fmi2Error, docs/controller.md)."""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

from plant_fmu.shim import bundle_slave_support, install_status_shim

HERE = Path(__file__).resolve().parent
SLAVE_SCRIPT = HERE / "ehss_controller_slave.py"
CORE_PACKAGE = "ehss_controller_core"
#: Integer local variable the status shim reads after fmi2ExitInitializationMode.
ERROR_VARIABLE = "controller_error"
#: project modules that are not part of the FMU's plain core
_NOT_BUNDLED = {"build.py", SLAVE_SCRIPT.name}


def core_modules() -> list[Path]:
    """The plain modules copied into the FMU as ``ehss_controller_core``."""
    return sorted(p for p in HERE.glob("*.py") if p.name not in _NOT_BUNDLED)


def build_fmu(dest_dir: Path) -> Path:
    """Write ``EhssController.fmu`` into ``dest_dir`` and return its path.

    pythonfmu imports the script while building; the staging directory and the modules it
    imported are removed from ``sys.path`` / ``sys.modules`` afterwards so that the FMU,
    when later loaded in this process, imports its own bundled copy. The linux64 binary is
    then replaced by the status shim (needs a C compiler, ``cc``).
    """
    from pythonfmu.builder import FmuBuilder

    dest_dir = Path(dest_dir)
    dest_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="ehss_controller_build_") as tmp:
        stage = Path(tmp)
        core = stage / CORE_PACKAGE
        core.mkdir()
        for module in core_modules():
            shutil.copy2(module, core / module.name)
        bundle_slave_support(core)  # ehss_controller_core.slave_support
        script = stage / SLAVE_SCRIPT.name
        shutil.copy2(SLAVE_SCRIPT, script)
        try:
            path = FmuBuilder.build_FMU(
                script, dest=dest_dir, project_files=[core],
                canGetAndSetFMUstate=True, canSerializeFMUstate=True,
            )
        finally:
            if str(stage) in sys.path:
                sys.path.remove(str(stage))
            for name in list(sys.modules):
                if name == SLAVE_SCRIPT.stem or name == CORE_PACKAGE or \
                        name.startswith(CORE_PACKAGE + "."):
                    del sys.modules[name]
    install_status_shim(Path(path), ERROR_VARIABLE)
    return Path(path)


if __name__ == "__main__":  # pragma: no cover - convenience
    print(build_fmu(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE.parent / "fmus"))
