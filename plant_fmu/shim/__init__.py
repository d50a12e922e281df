"""What the plant and controller FMU builds share: the fmi2Error status shim (see
:mod:`plant_fmu.shim.status_shim`) and the slave support module ``slave_support.py``,
which each build copies into its FMU's core package (:func:`bundle_slave_support`)."""

import shutil
from pathlib import Path

from .status_shim import (
    REAL_LIBRARY_SUFFIX,
    SHIM_SOURCE,
    compile_status_shim,
    install_status_shim,
    model_identifier,
    value_reference,
)

#: The shared slave module; each FMU bundles a byte-identical copy in its core package.
SLAVE_SUPPORT_SOURCE = Path(__file__).resolve().parent / "slave_support.py"


def bundle_slave_support(core_package_dir: Path) -> Path:
    """Copy ``slave_support.py`` (byte for byte) into an FMU's staged core package."""
    target = Path(core_package_dir) / SLAVE_SUPPORT_SOURCE.name
    shutil.copy2(SLAVE_SUPPORT_SOURCE, target)
    return target


__all__ = ["SLAVE_SUPPORT_SOURCE", "bundle_slave_support", "SHIM_SOURCE",
           "REAL_LIBRARY_SUFFIX", "compile_status_shim", "install_status_shim",
           "model_identifier", "value_reference"]
