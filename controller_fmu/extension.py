"""fmu_common/extension.py, which the FMU bundles under this name (docs/ARCHITECTURE.md)."""
from fmu_common.extension import CoreUnavailableError, load_extension

__all__ = ["CoreUnavailableError", "load_extension"]
