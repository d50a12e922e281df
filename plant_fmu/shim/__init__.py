"""fmi2Error status shim shared by the plant and controller FMU builds (see
:mod:`plant_fmu.shim.status_shim`)."""

from .status_shim import (
    REAL_LIBRARY_SUFFIX,
    SHIM_SOURCE,
    compile_status_shim,
    install_status_shim,
    model_identifier,
    value_reference,
)

__all__ = ["SHIM_SOURCE", "REAL_LIBRARY_SUFFIX", "compile_status_shim",
           "install_status_shim", "model_identifier", "value_reference"]
