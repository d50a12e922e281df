"""fmu_common/ehss_math.py, which the FMU bundles under this name (docs/ARCHITECTURE.md)."""
from fmu_common.ehss_math import cos, exp, expm1, log, sin, tanh

__all__ = ["cos", "exp", "expm1", "log", "sin", "tanh"]
