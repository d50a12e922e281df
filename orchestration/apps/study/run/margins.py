"""Stability margins of each tuned law, found by bisection over closed-loop runs.

Two factors k, each searched on a log scale in [1, :data:`K_MAX`] by bisection until the
stable and the unstable factor are within :data:`TOLERANCE` of each other:

- ``loop``: the **loop-gain margin**: the plant's valve gain Kv times k, the controller and
  its nominal model unchanged. It is the classical gain margin of the loop broken at the
  valve command, the same for all three laws (with a static valve it equals scaling the
  command u by k).
- ``gains``: every gain of the law times k (PID Kp, Ki, Kd; SMC c1, c2, k_s, eta; ASMC
  also gamma1..gamma4; the ``gain_names`` of
  :data:`~orchestration.apps.study.define.spaces.SEARCH_SPACES`): the robustness of the
  controller's own numbers.

A factor counts as stable when the no-load run neither fails, diverges nor holds a limit
cycle (:func:`~orchestration.apps.study.judge.oscillation.stability`). The margin is the largest
stable factor found; ``>= K_MAX`` when the loop is still stable there, ``< 1`` when the
nominal loop is not. Bisection assumes one stable-to-unstable transition in the range;
every tested factor and its outcome is kept, so a reader can see if that failed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from orchestration.apps.study.define.plan import gains_spec, loop_gain_spec
from orchestration.apps.study.define.runs import RunLabel, RunSpec, RunSummary
from orchestration.apps.study.judge.oscillation import STABLE
from orchestration.apps.study.run.execute import run_spec

#: Largest factor searched.
K_MAX = 8.0
#: Bisection stops when unstable / stable factor <= 1 + TOLERANCE.
TOLERANCE = 0.03
#: The most runs one search takes: K_MAX, then bisection of [1, K_MAX] on a log scale until
#: the bracket is within 1 + TOLERANCE.
RUNS_PER_SEARCH = 1 + math.ceil(math.log2(math.log(K_MAX) / math.log(1.0 + TOLERANCE)))
MARGIN_KINDS: dict[str, str] = {
    "loop": "loop gain (plant valve gain Kv x k)",
    "gains": "the law's gains x k",
}


@dataclass
class MarginSearch:
    """One bisection: ``label`` (where it belongs), the nominal ``spec``, the ``kind``,
    the law, the nominal Kv; ``stable`` / ``unstable`` brackets and every tested factor."""

    label: RunLabel
    spec: RunSpec
    kind: str
    controller: str
    kv: float
    stable: float = 1.0
    unstable: float | None = None
    tested: list[tuple[float, str]] = field(default_factory=list)

    def spec_at(self, factor: float) -> RunSpec:
        """The run at factor k."""
        if self.kind == "loop":
            return loop_gain_spec(self.spec, self.kv, factor)
        return gains_spec(self.spec, self.controller, factor)

    def next_factor(self) -> float | None:
        """The next factor to test, or None when done."""
        if not self.tested:
            return K_MAX
        if self.unstable is None or self.stable is None:
            return None
        if self.unstable / self.stable <= 1.0 + TOLERANCE:
            return None
        return math.sqrt(self.stable * self.unstable)

    def runs_left(self) -> int:
        """The most runs this search may still take (0 when it is done)."""
        if not self.tested:
            return RUNS_PER_SEARCH
        if self.next_factor() is None:
            return 0
        ratio = math.log(self.unstable / self.stable) / math.log(1.0 + TOLERANCE)
        return max(1, math.ceil(math.log2(ratio)))

    def record(self, factor: float, status: str) -> None:
        """Take a tested factor's outcome."""
        self.tested.append((factor, status))
        if status == STABLE:
            self.stable = max(self.stable or 0.0, factor)
        else:
            self.unstable = factor if self.unstable is None else min(self.unstable, factor)

    def finish(self, nominal_stable: bool) -> None:
        """Mark a loop that is not stable at k = 1."""
        if not nominal_stable:
            self.stable = None  # type: ignore[assignment]

    def result(self) -> dict[str, Any]:
        """JSON-ready outcome: margin (largest stable factor; None if k = 1 is not
        stable), whether it is capped at :data:`K_MAX`, the first unstable factor and
        every tested factor."""
        capped = self.stable is not None and self.stable >= K_MAX
        return {"plant_set": self.label.plant_set, "controller": self.label.controller,
                "tuning": self.label.tuning, "kind": self.kind, "margin": self.stable,
                "capped": capped, "unstable_at": self.unstable,
                "tested": [[f, s] for f, s in self.tested]}


def run_margins(executor: Any, searches: Sequence[MarginSearch],
                nominal_status: Mapping[int, str],
                log: Callable[[str], None] = lambda _m: None,
                on_round: Callable[[int, int], None] | None = None) -> list[dict[str, Any]]:
    """Bisect every search, one batch of runs per round on ``executor``.

    ``nominal_status[i]`` is the stability of search i's k = 1 run (already run as a main
    run); a search whose nominal loop is not stable is not bisected. ``on_round(round,
    most runs left)`` before each round and once at the end (with 0 runs left), for a
    progress display.
    """
    active = []
    for i, s in enumerate(searches):
        if nominal_status.get(i) == STABLE:
            active.append(s)
        else:
            s.finish(False)
    rounds = 0
    while True:
        todo = [(s, s.next_factor()) for s in active]
        todo = [(s, f) for s, f in todo if f is not None]
        if not todo:
            break
        rounds += 1
        if on_round is not None:
            on_round(rounds, sum(s.runs_left() for s in active))
        results: list[RunSummary] = executor.map(run_spec, [s.spec_at(f) for s, f in todo])
        for (s, f), r in zip(todo, results, strict=True):
            s.record(f, r.status)
        log(f"margins: round {rounds}, {len(todo)} runs")
    if on_round is not None:
        on_round(rounds, 0)
    return [s.result() for s in searches]
