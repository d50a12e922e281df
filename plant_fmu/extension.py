"""fmu_common/extension.py, which the FMU bundles under this name (docs/ARCHITECTURE.md)."""
from fmu_common.extension import CoreUnavailableError, bundled_core, load_extension

__all__ = ["CoreUnavailableError", "bundled_core", "load_extension"]
