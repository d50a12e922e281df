"""One study run as data (:class:`RunSpec`), its name (:class:`RunLabel`) and its outcome
(:class:`RunSummary`).

A spec names everything that decides the run's numbers: the experiment, the plant set, the
law, the controller parameters (gains and any ablation), the plant overrides (a perturbed
parameter, the loop-gain factor, the sensor-noise seed), the measurement chain
(:mod:`.chain`), the plant's h_max, the horizon and the sample time. It is frozen and
picklable, so a list of specs can go to the sweep engine's workers;
:func:`orchestration.apps.study.run.execute.run_spec` executes one on a session.

A label says where a run's result belongs; it is the one key of a run everywhere in the
study: the planned runs, their series, the rows of ``results.json`` (read back with
:meth:`RunLabel.of_row`) and the report's lookups.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

Items = tuple[tuple[str, float], ...]

#: Default start of the "after the transient" window, s.
DEFAULT_T_TRANSIENT = 1.0

#: Plant h_max of every study and tuning run, s (the plant's default is 5e-4): the
#: switching laws and the 12-bit D/A excite the lightly damped hydraulic mode (~1200
#: rad/s) at the turnarounds; the study's integration check repeats its main runs at
#: h_max / 2 and reports the change.
STUDY_H_MAX = 1.0e-4


def items(d: Mapping[str, Any] | None) -> Items:
    """A mapping as a sorted tuple of (name, value) pairs (hashable, picklable)."""
    return tuple(sorted((str(k), v) for k, v in (d or {}).items()))


#: The fields of a label that name a run (its identity), in the order of a results row.
LABEL_FIELDS: tuple[str, ...] = ("group", "plant_set", "experiment", "controller", "tuning",
                                 "variant")


@dataclass(frozen=True)
class RunLabel:
    """Where a run's result belongs: ``group`` (what kind of run, see
    :mod:`orchestration.apps.study.define.plan`), ``plant_set``, ``experiment``,
    ``controller``, ``tuning`` (``s<seed>`` for a tuned preset, ``default`` for the
    controller FMU's documented gains) and ``variant`` (what is changed; empty: nothing).

    The paper-conditions runs also carry their bandwidth ``factor`` and sensor ``chain``;
    both are spelt out in their ``variant`` too, so they take no part in a label's
    identity (equality and hash).
    """

    group: str
    plant_set: str
    experiment: str
    controller: str
    tuning: str
    variant: str = ""
    factor: float | None = field(default=None, compare=False)
    chain: str | None = field(default=None, compare=False)

    def row(self) -> dict[str, Any]:
        """The label as the leading keys of a results row (``factor`` and ``chain`` only
        when set)."""
        out: dict[str, Any] = {k: getattr(self, k) for k in LABEL_FIELDS}
        if self.factor is not None:
            out["factor"] = self.factor
        if self.chain is not None:
            out["chain"] = self.chain
        return out

    @classmethod
    def of_row(cls, row: Mapping[str, Any]) -> RunLabel:
        """The label of a results row (``variant`` missing: empty)."""
        return cls(row["group"], row["plant_set"], row["experiment"], row["controller"],
                   row["tuning"], row.get("variant", ""), row.get("factor"), row.get("chain"))

    def with_(self, **changes: Any) -> RunLabel:
        """A copy with ``changes``."""
        return replace(self, **changes)


@dataclass(frozen=True)
class RunSpec:
    """One closed-loop run of the study (see the module docstring)."""

    experiment: str
    plant_set: str | None
    controller: str
    parameters: Items = ()
    plant: Items = ()
    chain: str = "default"
    h_max: float = STUDY_H_MAX
    horizon: float | None = None
    #: Communication step and the controller's sample time Ts, s (None: the scenario's).
    step: float | None = None
    t_transient: float = DEFAULT_T_TRANSIENT
    keep_series: bool = False

    def with_(self, **changes: Any) -> RunSpec:
        """A copy with ``changes`` (``parameters``/``plant`` as mappings are merged)."""
        for key in ("parameters", "plant"):
            if key in changes and isinstance(changes[key], Mapping):
                changes[key] = items({**dict(getattr(self, key)), **changes[key]})
        return replace(self, **changes)


@dataclass
class RunSummary:
    """A run's outcome: its stability class, metrics (SI; None when it failed), the
    failure message, wall time (s) and, if kept, the series."""

    spec: RunSpec
    status: str
    metrics: dict[str, Any] | None
    message: str = ""
    wall_time_s: float = 0.0
    series: dict[str, np.ndarray] | None = field(default=None, repr=False)

    def value(self, key: str) -> float | None:
        """A metric, or None when the run failed."""
        return None if self.metrics is None else self.metrics.get(key)
