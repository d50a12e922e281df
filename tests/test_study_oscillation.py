"""Limit-cycle detection, stability margins by bisection, the plant sets' valve figures and
the measurement chain (no FMU)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestration.apps.study.define.chain import DEFAULT_CHAIN, IDEAL_STATE, POSITION_RESOLUTION
from orchestration.apps.study.define.plants import ROBUST_CASES, speed_per_volt
from orchestration.apps.study.define.runs import RunLabel, RunSpec, RunSummary
from orchestration.apps.study.judge import oscillation as osc
from orchestration.apps.study.run.margins import K_MAX, TOLERANCE, MarginSearch, run_margins

#: The label of the bisection tests' searches.
LABEL = RunLabel("margin", "paper", "no_load", "pid", "s1")

T = np.round(np.arange(0, 8001) * 1e-3, 9)
X_REF = 0.035 + 0.025 * np.sin(np.pi * T / 2)


def _run(extra: np.ndarray, u_extra: np.ndarray | None = None) -> dict[str, np.ndarray]:
    slow = 0.2e-3 * np.sin(np.pi * T) + 0.05e-3 * np.sin(3 * np.pi * T)
    u = 0.02 * np.cos(np.pi * T / 2) + (0 if u_extra is None else u_extra)
    return {"t": T, "x": X_REF + slow + extra, "x_ref": X_REF, "u": u}


def test_a_sustained_oscillation_is_found_with_its_frequency_and_amplitude() -> None:
    a, f = 0.2e-3, 77.0
    lc = osc.limit_cycle(_run(a * np.sin(2 * np.pi * f * T), 3.0 * np.sin(2 * np.pi * f * T)),
                         1.0)
    assert lc["lc_flag"]
    assert lc["lc_freq"] == pytest.approx(f, abs=1.0)
    assert lc["lc_amp_e"] == pytest.approx(a, rel=0.1)
    assert lc["lc_amp_u"] == pytest.approx(3.0, rel=0.1)
    assert lc["lc_duty"] == 1.0


def test_bursts_have_a_low_duty_and_small_or_broadband_errors_are_not_flagged() -> None:
    a, f = 0.3e-3, 120.0
    burst = np.where((T % 2.0) < 0.4, a * np.sin(2 * np.pi * f * T), 0.0)
    lc = osc.limit_cycle(_run(burst), 1.0)
    assert lc["lc_flag"] and lc["lc_duty"] < 0.5
    small = osc.limit_cycle(_run(0.2 * osc.AMPLITUDE * np.sin(2 * np.pi * f * T)), 1.0)
    assert not small["lc_flag"]
    noise = np.random.default_rng(1).normal(0.0, 0.2e-3, T.size)
    broad = osc.limit_cycle(_run(noise), 1.0)
    assert broad["lc_prominence"] < osc.PROMINENCE and not broad["lc_flag"]
    clean = osc.limit_cycle(_run(np.zeros_like(T)), 1.0)
    assert not clean["lc_flag"]


class _Fake:
    """An executor whose loop is stable below a known factor of its gains (or its Kv)."""

    def __init__(self, limit: float):
        self.limit = limit
        self.calls = 0

    def map(self, fn, items):
        out = []
        for spec in items:
            self.calls += 1
            p, plant = dict(spec.parameters), dict(spec.plant)
            k = plant["Kv"] / 1e-3 if "Kv" in plant else p["Kp"] / 10.0
            out.append(RunSummary(spec, osc.STABLE if k < self.limit else osc.LIMIT_CYCLE, {}))
        return out


@pytest.mark.parametrize("limit", [1.7, 3.3, 20.0])
def test_margin_bisection_brackets_the_limit(limit: float) -> None:
    spec = RunSpec("no_load", "paper", "pid", (("Kd", 0.0), ("Ki", 1.0), ("Kp", 10.0)))
    searches = [MarginSearch(LABEL, spec, kind, "pid", 1e-3)
                for kind in ("loop", "gains")]
    fake = _Fake(limit)
    res = run_margins(fake, searches, {0: osc.STABLE, 1: osc.STABLE})
    for r in res:
        assert (r["plant_set"], r["controller"], r["tuning"]) == ("paper", "pid", "s1")
        if limit > K_MAX:
            assert r["capped"] and r["margin"] == K_MAX and len(r["tested"]) == 1
        else:
            assert r["margin"] < limit <= r["unstable_at"]
            assert r["unstable_at"] / r["margin"] <= 1 + TOLERANCE
    unstable = run_margins(fake, [MarginSearch(LABEL, spec, "loop", "pid", 1e-3)],
                           {0: osc.LIMIT_CYCLE})
    assert unstable[0]["margin"] is None and unstable[0]["tested"] == []


def test_speed_per_volt_of_the_printed_valve_in_each_direction() -> None:
    p = {"A1": 4.9e-4, "A2": 2.9e-4, "Cd": 0.8, "w": 0.012, "rho": 850.0, "Kv": 1e-3,
         "ps": 4e6, "p0": 0.0}
    v = speed_per_volt(p)
    assert v["extend"] == pytest.approx(1.730, abs=2e-3)
    assert v["retract"] == pytest.approx(1.331, abs=2e-3)
    assert v["symmetric"] == pytest.approx(1.344, abs=2e-3)
    # the flows agree with the steady force balance: q2 / q1 = A2 / A1 (Eq. 6)
    eps = p["A2"] / p["A1"]
    drop1 = p["ps"] / (1 + eps ** 3)
    p1 = p["ps"] - drop1
    p2 = p1 / eps
    assert math.sqrt(p2) / math.sqrt(drop1) == pytest.approx(eps, rel=1e-12)


def test_the_default_chain_is_the_rigs_and_the_same_for_every_law() -> None:
    assert POSITION_RESOLUTION == pytest.approx(0.29 / 4096)
    assert DEFAULT_CHAIN.plant["x_res"] == DEFAULT_CHAIN.controller["est_x_res"]
    assert DEFAULT_CHAIN.plant["x_noise"] == DEFAULT_CHAIN.controller["est_x_noise"] > 0
    assert DEFAULT_CHAIN.controller["estimator"] == 1
    assert IDEAL_STATE.controller == {"estimator": 0} and IDEAL_STATE.plant["x_res"] == 0.0


def test_the_robust_set_has_each_parameter_at_plus_and_minus_20_percent_and_the_spring() -> None:
    names = [c.name for c in ROBUST_CASES]
    assert names[0] == "nominal" and names[-1] == "spring"
    for p in ("beta_e", "ps", "m", "Kv"):
        assert f"{p} x0.8" in names and f"{p} x1.2" in names
    case = next(c for c in ROBUST_CASES if c.name == "Kv x1.2")
    assert case.plant_overrides({"Kv": 2.0}) == {"Kv": pytest.approx(2.4)}
