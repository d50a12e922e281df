"""The controller's per-step hot path: SampledController.exchange (the FMU's doStep), the
cached sample count, and the laws' hoisted constants, all bit for bit against the plain
formulas, the attribute API (do_step) and the parts sampled one by one (:func:`run`)."""

from __future__ import annotations

import json
import math
import random

import pytest

from controller_fmu.actuation import Actuator
from controller_fmu.controller import (
    INPUT_NAMES,
    OUTPUT_NAMES,
    ControllerConfig,
    SampledController,
)
from controller_fmu.estimators import KalmanDifferentiator
from controller_fmu.pid import PidController, PidGains
from controller_fmu.sampling import NonFiniteInputError, StepSizeError
from controller_fmu.sliding_mode import SlidingModeController, SlidingModeGains, switching_term

CONFIGS = [dict(algorithm=a, estimator=e) for a in (1, 2, 3) for e in (0, 1, 2)]
W = math.pi / 2


def inputs_at(k: int) -> tuple[float, ...]:
    """The paper's sinusoid, a lagging quantised 'measurement' and pressures (SI)."""
    t = k * 1e-3
    return (0.035 + 0.025 * math.sin(W * t), 0.025 * W * math.cos(W * t),
            -0.025 * W * W * math.sin(W * t), -0.025 * W ** 3 * math.cos(W * t),
            1e-5 * math.floor((0.035 + 0.02 * math.sin(W * t - 0.1)) / 1e-5 + 0.5),
            0.02 * W * math.cos(W * t), -0.02 * W * W * math.sin(W * t),
            1e6 + 1e5 * math.sin(t), 1.5e6)


def set_inputs(ctl: SampledController, values: tuple[float, ...]) -> None:
    for name, value in zip(INPUT_NAMES, values, strict=True):
        setattr(ctl, name, value)


def run(ctl: SampledController, n: int) -> None:
    """n samples with the input attributes, through the parts one by one (the reference
    for the inlined loop of SampledController.exchange; no step-size or input check)."""
    est, law = ctl.estimator, ctl.law
    for _ in range(n):
        est.update(ctl.x_meas, ctl.v_meas, ctl.a_meas, ctl.p1_meas, ctl.p2_meas)
        law.sample(ctl.x_meas, est.x1, est.x2, est.x3, ctl.x_ref, ctl.dx_ref, ctl.ddx_ref,
                   ctl.dddx_ref)
    ctl.u, ctl.e, ctl.s, ctl.v_est, ctl.a_est = law.u, law.e, law.s, est.x2, est.x3


def outputs(ctl: SampledController) -> tuple[float, ...]:
    """The output attributes in OUTPUT_NAMES order."""
    return (ctl.u, ctl.e, ctl.s, *ctl.phi_hat, ctl.v_est, ctl.a_est)


def test_output_names_are_the_fmu_outputs() -> None:
    assert OUTPUT_NAMES == ("u", "e", "s", "phi1_hat", "phi2_hat", "phi3_hat", "phi4_hat",
                            "v_est", "a_est")
    assert len(INPUT_NAMES) == 9


@pytest.mark.parametrize("params", CONFIGS)
def test_exchange_do_step_and_run_agree_bit_for_bit(params) -> None:
    cfg = ControllerConfig(**params)
    by_exchange, by_do_step, by_run = (SampledController(cfg) for _ in range(3))
    for k in range(400):
        values = inputs_at(k)
        n = 3 if k % 50 == 7 else 1               # some multi-sample steps
        returned = by_exchange.exchange(n * 1e-3, values)
        set_inputs(by_do_step, values)
        assert by_do_step.do_step(n * 1e-3) == n
        set_inputs(by_run, values)
        run(by_run, n)
        assert returned == outputs(by_exchange) == outputs(by_do_step) == outputs(by_run)
        assert all(type(v) is float for v in returned)
    assert by_exchange.get_state() == by_do_step.get_state() == by_run.get_state()
    # exchange neither reads nor writes the input attributes
    assert all(getattr(by_exchange, name) == 0.0 for name in INPUT_NAMES)


def test_step_size_changes_are_followed() -> None:
    """The sample count is cached per step size; every change of step size counts anew."""
    ctl, ref = SampledController(), SampledController()
    set_inputs(ctl, inputs_at(10))
    set_inputs(ref, inputs_at(10))
    for h, n in ((1e-3, 1), (5e-3, 5), (5e-3, 5), (1e-3, 1), (2e-3, 2), (0.1, 100),
                 (1e-3, 1)):
        assert ctl.do_step(h) == n
        run(ref, n)
        assert ctl.get_state() == ref.get_state()
        assert ctl.exchange(h, inputs_at(10)) == outputs(ctl)
        run(ref, n)
        assert ctl.get_state() == ref.get_state()


@pytest.mark.parametrize("bad", [1.5e-3, 0.5e-3, 0.0, -1e-3])
def test_bad_step_size_after_good_ones_is_refused_every_time(bad: float) -> None:
    ctl = SampledController()
    values = inputs_at(3)
    ctl.exchange(1e-3, values)
    before = json.dumps(ctl.get_state())
    message = (f"communication step {bad!r} s is not a whole multiple of the controller "
               f"sample time Ts = 0.001 s")
    for _ in range(2):                            # a bad size is never cached
        with pytest.raises(StepSizeError) as exc:
            ctl.exchange(bad, values)
        assert str(exc.value) == message
        with pytest.raises(StepSizeError) as exc:
            ctl.do_step(bad)
        assert str(exc.value) == message
    assert json.dumps(ctl.get_state()) == before  # nothing ran
    assert ctl.do_step(1e-3) == 1                 # the good size still works


@pytest.mark.parametrize("index", range(9))
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_input_names_the_first_and_nothing_runs(index: int, value: float) -> None:
    ctl = SampledController(ControllerConfig(estimator=2))
    ctl.exchange(1e-3, inputs_at(0))
    before = json.dumps(ctl.get_state())
    values = list(inputs_at(1))
    values[index] = value
    if index < 8:
        values[8] = math.nan                      # a later one is not the one named
    expected = f"input {INPUT_NAMES[index]} is not finite: {value!r}"
    with pytest.raises(NonFiniteInputError) as exc:
        ctl.exchange(1e-3, tuple(values))
    assert str(exc.value) == expected
    set_inputs(ctl, tuple(values))
    with pytest.raises(NonFiniteInputError) as exc:
        ctl.do_step(1e-3)
    assert str(exc.value) == expected
    with pytest.raises(StepSizeError):            # the step size is checked first
        ctl.exchange(1.5e-3, tuple(values))
    assert json.dumps(ctl.get_state()) == before


def test_finite_inputs_whose_sum_overflows_still_run() -> None:
    ctl = SampledController(ControllerConfig(algorithm=3, dac_bits=0))
    ctl.exchange(1e-3, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.7e308, 1.7e308))
    assert ctl.u == 0.0


@pytest.mark.parametrize("params", [dict(algorithm=1, estimator=1), dict(algorithm=3)])
def test_reset_and_set_state_keep_the_hot_path_on_the_same_parts(params) -> None:
    cfg = ControllerConfig(**params)
    ctl, fresh = SampledController(cfg), SampledController(cfg)
    first = [ctl.exchange(1e-3, inputs_at(k)) for k in range(100)]
    state = json.loads(json.dumps(ctl.get_state()))
    later = [ctl.exchange(1e-3, inputs_at(k)) for k in range(100, 150)]
    ctl.reset()
    assert [ctl.exchange(1e-3, inputs_at(k)) for k in range(100)] == first
    ctl.set_state(state)
    assert [ctl.exchange(1e-3, inputs_at(k)) for k in range(100, 150)] == later
    fresh.set_state(state)
    assert [fresh.exchange(1e-3, inputs_at(k)) for k in range(100, 150)] == later


# -- the laws' hoisted constants give the plain formulas' results exactly ---------------


def reference_sliding_mode(law: SlidingModeController, x1: float, x2: float, x3: float,
                           x_ref: float, dx_ref: float, ddx_ref: float,
                           dddx_ref: float) -> float:
    """SlidingModeController.step written from the formulas (Eqs. 13, 22, 23, 27, 28)."""
    g = law.gains
    phi = law.phi_hat
    e1, e2, e3 = x1 - x_ref, x2 - dx_ref, x3 - ddx_ref
    s = g.c1 * e1 + g.c2 * e2 + e3
    w4 = dddx_ref - g.c1 * e2 - g.c2 * e3
    u_eq = phi[0] * x1 + phi[1] * x2 + phi[2] * x3 + phi[3] * w4
    u = law.actuator.apply(u_eq + switching_term(s, g.k_s, g.eta, g.sigma))
    if law.adaptive:
        for i, chi in enumerate((x1, x2, x3, w4)):
            p = phi[i] - law.Ts * s * law.gammas[i] * chi
            phi[i] = min(max(p, law.estimates.minimum[i]), law.estimates.maximum[i])
    law.e, law.s, law.u = e1, s, u
    return u


@pytest.mark.parametrize("adaptive", [True, False])
def test_sliding_mode_step_is_the_formula(adaptive: bool) -> None:
    cfg = ControllerConfig()
    a, b = (SlidingModeController(SlidingModeGains(cfg.c1, cfg.c2, cfg.k_s, cfg.eta,
                                                   cfg.sigma),
                                  cfg.estimate_settings(),
                                  (1e-3, cfg.gamma2, cfg.gamma3, cfg.gamma4),
                                  Actuator(cfg.u_max, cfg.dac_bits), cfg.Ts, adaptive)
            for _ in range(2))
    rng = random.Random(1)
    for k in range(3000):
        xr, dxr, ddxr, dddxr, x, v, acc, _, _ = inputs_at(k)
        x1, x2, x3 = x + rng.gauss(0, 1e-4), v + rng.gauss(0, 1e-2), acc + rng.gauss(0, 1.0)
        assert a.step(x1, x2, x3, xr, dxr, ddxr, dddxr) == \
            reference_sliding_mode(b, x1, x2, x3, xr, dxr, ddxr, dddxr)
        assert (a.e, a.s, a.phi_hat) == (b.e, b.s, b.phi_hat)
    if adaptive:
        assert a.phi_hat != list(cfg.estimate_settings().initial)


def test_pid_step_is_the_formula() -> None:
    gains = PidGains(Kp=40.0, Ki=300.0, Kd=0.05, Tf=2e-3, Kff=1.0)
    law = PidController(gains, Actuator(1.0, 12), 1e-3)
    ref_act = Actuator(1.0, 12)
    integral = derivative = 0.0
    e_prev = None
    rng = random.Random(2)
    for k in range(3000):
        x_ref, dx_ref = inputs_at(k)[:2]
        x = x_ref + rng.gauss(0, 0.02)
        err = x_ref - x
        e_prev = err if e_prev is None else e_prev
        d = (gains.Tf * derivative + gains.Kd * (err - e_prev)) / (gains.Tf + 1e-3)
        u_raw = gains.Kp * err + integral + d + gains.Kff * dx_ref
        u = ref_act.apply(u_raw)
        if not (ref_act.saturated and err * u_raw > 0.0):
            integral = integral + gains.Ki * 1e-3 * err
        derivative, e_prev = d, err
        assert law.step(x, x_ref, dx_ref) == u
        assert (law.integral, law.derivative, law.e) == (integral, derivative, -err)


def test_kalman_update_is_the_formula() -> None:
    est = KalmanDifferentiator(1e-3, 1e-2, 1e-5)
    kx, kv, ka = est.gain
    T = 1e-3
    x1, x2, x3 = inputs_at(0)[4], 0.0, 0.0
    est.update(x1)
    for k in range(1, 3000):
        z = inputs_at(k)[4]
        x = x1 + T * x2 + 0.5 * T * T * x3
        v = x2 + T * x3
        innov = z - x
        x1, x2, x3 = x + kx * innov, v + kv * innov, x3 + ka * innov
        est.update(z)
        assert (est.x1, est.x2, est.x3) == (x1, x2, x3)


#: Tiny positive values: each passes "> 0"; divided by, or scaled down further, each would
#: make a quantity the controller derives (the D/A step, the Kalman gain, an estimate)
#: zero or infinite.
TINY = (5e-324, 1e-300, 1e-100)


@pytest.mark.parametrize("params", [dict(algorithm=1, estimator=0),
                                    dict(algorithm=2, estimator=1),
                                    dict(algorithm=3, estimator=2)])
def test_no_tiny_positive_parameter_makes_the_controller_non_finite(params) -> None:
    """Every Real parameter at tiny positive values: refused when the controller is built
    (as at fmi2ExitInitializationMode, naming a parameter), or 50 samples of the paper's
    sinusoid with every output finite. A step the sample time Ts cannot divide is the
    step check's (StepSizeError, refused by the master before the run)."""
    base = ControllerConfig(**params)
    for name, value in vars(base).items():
        if not isinstance(value, float):
            continue
        for tiny in TINY:
            try:
                ctl = SampledController(ControllerConfig(**{**vars(base), name: tiny}))
            except Exception as exc:  # noqa: BLE001 - a refusal names the parameter
                assert getattr(exc, "name", None), (name, tiny, exc)
                continue
            for k in range(50):
                try:
                    out = ctl.exchange(1e-3, inputs_at(k))
                except StepSizeError:
                    assert name == "Ts"
                    break
                assert all(math.isfinite(y) for y in out), (name, tiny, k, out)


def test_a_vanishing_d_a_step_or_nominal_mass_is_refused_naming_it() -> None:
    for changes, name in (({"u_max": 5e-324}, "u_max"),
                          ({"m_nom": 5e-324, "estimator": 2}, "m_nom")):
        with pytest.raises(Exception, match=f"parameter '{name}': must be >= 1e-6") as err:
            SampledController(ControllerConfig(**changes))
        assert err.value.name == name
