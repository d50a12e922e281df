"""Monte Carlo and parameter sweeps of scenarios on Dask, stored so that nothing is lost.

Public API: :func:`load_sweep` (validate a sweep file), :func:`generate_runs` (its runs with
stable ids), :func:`run_sweep` (run or resume it), :class:`SweepStore` (read the results).
See ``docs/sweep.md``.

The names are imported on first use (PEP 562), so that a Dask worker, which imports
:mod:`orchestration.apps.sweep.worker` to run a task, loads neither the client's engine
nor scipy and Dask's client side with it.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from orchestration.apps.sweep.api import SweepOutcome, run_sweep
    from orchestration.apps.sweep.sampling import RunSpec, generate_runs, run_id_for
    from orchestration.apps.sweep.spec import SweepSpec, load_sweep
    from orchestration.apps.sweep.store import RunRecord, SweepStore

#: public name -> the module of this package that defines it
_EXPORTS = {"SweepOutcome": "api", "run_sweep": "api", "RunSpec": "sampling",
            "generate_runs": "sampling", "run_id_for": "sampling", "SweepSpec": "spec",
            "load_sweep": "spec", "RunRecord": "store", "SweepStore": "store"}

__all__ = ["RunRecord", "RunSpec", "SweepOutcome", "SweepSpec", "SweepStore",
           "generate_runs", "load_sweep", "run_id_for", "run_sweep"]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{module}"), name)
