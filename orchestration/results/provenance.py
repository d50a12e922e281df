"""Provenance of a run: what ran, with which FMUs and versions, and how long (run.json)."""

from __future__ import annotations

import functools
import platform
import time
from typing import Any


@functools.cache
def package_versions() -> dict[str, str]:
    """Versions of the packages a run depends on (looked up once per process)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for name in ("ehss-cosim", "fmpy", "pythonfmu", "numpy", "pandas", "scipy"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def provenance(system: Any, sim: Any, algorithm: str, step: float, n_steps: int,
               started: float, realtime: float | None, status: str) -> dict[str, Any]:
    """What ran (``system``, the master's ``SystemStructure``, with its parameter values,
    ``n_steps`` of ``step`` [s] by ``algorithm``), with which FMUs and versions (``sim``,
    the master's ``SimulationResult``), when (``started``, s since the epoch) and how long
    it took (run.json).

    ``parameters`` holds the values the FMUs hold after initialisation, read back
    (empty for a component whose initialisation failed before the read-back);
    ``parameters_set`` the values the master set.
    """
    return {
        "parameters": {n: sim.parameters.get(n, {}) for n in system.components},
        "parameters_set": {n: dict(c.parameters) for n, c in system.components.items()},
        "connections": [str(c) for c in system.connections],
        "stepping": {"algorithm": algorithm, "step": step, "n_steps": n_steps,
                     "order": system.stepping_order()},
        "fmus": sim.fmus,
        "versions": package_versions(),
        "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(started)),
        "wall_time_s": sim.wall_time,
        "realtime_factor": sim.realtime_factor,
        "realtime": {"factor": realtime, "overruns": sim.overruns} if realtime else None,
        "status": status,
        "message": sim.message,
        "fmu_log_tail": {n: msgs[-5:] for n, msgs in sim.log.items() if msgs},
    }
