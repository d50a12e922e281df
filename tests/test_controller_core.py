"""The controller's C core (controller_fmu/c/controller_core.c through the extension
py_core.c) against the readable reference, controller_fmu/controller.py with the law
modules: the same outputs, states, refusals and messages, bit for bit, on random inputs,
random parameter sets and every law with every estimator."""

from __future__ import annotations

import math
import random
import re
from dataclasses import replace

import pytest

from controller_fmu.build import python_spec, table
from controller_fmu.config import ConfigError, ControllerConfig
from controller_fmu.controller import SampledController
from controller_fmu.core import load
from controller_fmu.sampling import NonFiniteInputError, StepSizeError
from fmu_common.build import compile_extension

LAWS = (1, 2, 3)  # asmc, smc, pid
ESTIMATORS = (0, 1, 2)  # measured, kalman, pressures


@pytest.fixture(scope="module")
def ext(tmp_path_factory: pytest.TempPathFactory):
    """The C core compiled from the current sources."""
    return load(compile_extension(python_spec().extension, table(),
                                  tmp_path_factory.mktemp("core")))


def vector(config: ControllerConfig) -> tuple[float, ...]:
    """The model parameters as the C core takes them (table row order)."""
    return tuple(float(getattr(config, name)) for name in ControllerConfig.names())


def random_config(rng: random.Random, algorithm: int, estimator: int) -> ControllerConfig:
    """A valid parameter set around the defaults, every optional part switched."""
    base = ControllerConfig()
    return replace(
        base, algorithm=algorithm, estimator=estimator,
        dac_bits=rng.choice([0, 8, 12, 16]), Ts=rng.choice([1e-3, 5e-4, 2e-3]),
        u_max=rng.uniform(2.0, 10.0), sigma=rng.choice([0.0, rng.uniform(1.0, 100.0)]),
        k_s=base.k_s * rng.uniform(0.5, 2.0), eta=rng.uniform(0.0, 0.05),
        gamma1=rng.choice([0.0, 1e-3]), gamma2=rng.uniform(0.0, 5.0),
        gamma3=rng.uniform(0.0, 1e-5), gamma4=rng.uniform(0.0, 1e-10),
        Kp=rng.uniform(0.0, 300.0), Ki=rng.uniform(0.0, 500.0), Kd=rng.uniform(0.0, 0.5),
        Tf=rng.uniform(0.0, 0.01), Kff=rng.uniform(0.0, 20.0),
        est_jerk_psd=10.0 ** rng.uniform(-4, 2), est_x_res=rng.choice([1e-6, 1e-5]),
        est_x_noise=rng.choice([0.0, 2e-6]), B_nom=rng.uniform(0.0, 200.0))


def random_inputs(rng: random.Random, t: float) -> tuple[float, ...]:
    """x_ref .. dddx_ref of a sine, noisy measurements: 9 inputs in table order."""
    w = math.pi / 2.0
    x_ref = 0.035 + 0.025 * math.sin(w * t)
    x = x_ref + rng.gauss(0.0, 2e-3)
    return (x_ref, 0.025 * w * math.cos(w * t), -0.025 * w * w * math.sin(w * t),
            -0.025 * w ** 3 * math.cos(w * t), x, rng.gauss(0.0, 0.05), rng.gauss(0.0, 5.0),
            rng.uniform(3e5, 3e6), rng.uniform(3e5, 3e6))


@pytest.mark.parametrize("estimator", ESTIMATORS)
@pytest.mark.parametrize("algorithm", LAWS)
def test_core_equals_the_reference_on_random_inputs(ext, algorithm: int, estimator: int
                                                    ) -> None:
    rng = random.Random(100 * algorithm + estimator)
    for _ in range(4):
        config = random_config(rng, algorithm, estimator)
        ref = SampledController(config)
        c = ext.Controller(vector(config))
        assert c.get_state() == ref.get_state()
        assert c.outputs() == (ref.u, ref.e, ref.s, *ref.phi_hat, ref.v_est, ref.a_est)
        t = 0.0
        for k in range(400):
            n = rng.choice([1, 1, 1, 2, 3])
            h = n * config.Ts
            inputs = random_inputs(rng, t)
            assert c.exchange(h, inputs) == ref.exchange(h, inputs), (config, k)
            t += h
        assert c.get_state() == ref.get_state()


def test_core_state_round_trip_between_cores(ext) -> None:
    """A state saved by either core continues bit for bit in the other."""
    rng = random.Random(7)
    for algorithm in LAWS:
        for estimator in ESTIMATORS:
            config = random_config(rng, algorithm, estimator)
            ref, c = SampledController(config), ext.Controller(vector(config))
            for k in range(50):
                inputs = random_inputs(rng, k * config.Ts)
                ref.exchange(config.Ts, inputs)
            c.set_state(ref.get_state())
            assert c.get_state() == ref.get_state()
            for k in range(50, 100):
                inputs = random_inputs(rng, k * config.Ts)
                assert c.exchange(config.Ts, inputs) == ref.exchange(config.Ts, inputs)
            ref2 = SampledController(config)
            ref2.set_state(c.get_state())
            inputs = random_inputs(rng, 0.1)
            assert ref2.exchange(config.Ts, inputs) == c.exchange(config.Ts, inputs)


@pytest.mark.parametrize("h", [1.5e-3, 0.0, -1e-3, 4e-4, math.nan, math.inf, 1e-3 * (1 + 2e-6)])
def test_step_size_refusal_is_the_same(ext, h: float) -> None:
    config = ControllerConfig()
    ref, c = SampledController(config), ext.Controller(vector(config))
    inputs = random_inputs(random.Random(1), 0.0)
    with pytest.raises(StepSizeError) as py_err:
        ref.exchange(h, inputs)
    with pytest.raises(ValueError) as c_err:
        c.exchange(h, inputs)
    assert str(c_err.value) == str(py_err.value)
    assert c.get_state() == ref.get_state()  # nothing ran


def test_step_sizes_within_the_tolerance_are_accepted(ext) -> None:
    config = ControllerConfig()
    ref, c = SampledController(config), ext.Controller(vector(config))
    inputs = random_inputs(random.Random(1), 0.0)
    for h in (1e-3 * (1 + 5e-7), 3e-3, 0.002 + 1e-10, 2.5e-3 * 2):
        assert c.exchange(h, inputs) == ref.exchange(h, inputs)


@pytest.mark.parametrize("index", range(9))
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_input_refusal_is_the_same(ext, index: int, bad: float) -> None:
    config = ControllerConfig()
    ref, c = SampledController(config), ext.Controller(vector(config))
    inputs = list(random_inputs(random.Random(2), 0.3))
    inputs[index] = bad
    with pytest.raises(NonFiniteInputError) as py_err:
        ref.exchange(config.Ts, tuple(inputs))
    with pytest.raises(ValueError) as c_err:
        c.exchange(config.Ts, tuple(inputs))
    assert str(c_err.value) == str(py_err.value)
    assert c.get_state() == ref.get_state()


#: Parameter sets each core must refuse, with the parameter named.
REFUSED = [
    {"Ts": 0.0}, {"u_max": -1.0}, {"dac_bits": 33}, {"algorithm": 4}, {"estimator": 3},
    {"sigma": -1.0}, {"Ts": math.nan}, {"c1": math.inf},
    {"estimator": 1, "est_jerk_psd": 0.0}, {"estimator": 2, "m_nom": 0.0},
    {"estimator": 1, "est_x_res": 0.0, "est_x_noise": 0.0},
    {"estimator": 2, "est_x_res": 1e-200, "est_x_noise": 0.0},
    {"estimator": 1, "Ts": 1e-100}, {"estimator": 1, "est_jerk_psd": 1e-30},
    {"estimator": 2, "est_jerk_psd": 5e-324},
    {"phi2_0": 5.0}, {"phi4_0": 0.0}, {"phi1_min": 0.5},
    {"algorithm": 3, "Tf": -1e-3},
]


def below(value: float, kind: str) -> float | int:
    """The next value of type ``kind`` (Real or Integer) below ``value``."""
    lower = math.nextafter(value, -math.inf)
    return math.floor(lower) if kind == "Integer" else lower


#: From the table: each unconditional lower bound, with the next value below it and -1,
#: under every law (a gain of another law is refused too).
REFUSED += [{"algorithm": algorithm, v.name: value}
            for v in table().model_parameters if (lo := v.numeric_bounds()[0]) is not None
            for value in (below(lo, v.type), -1) for algorithm in LAWS]


@pytest.mark.parametrize("changes", REFUSED, ids=[str(c) for c in REFUSED])
def test_parameter_refusal_is_the_same(ext, changes: dict) -> None:
    config = replace(ControllerConfig(), **changes)
    with pytest.raises(ConfigError) as py_err:  # a refusal names the parameter
        SampledController(config)
    message = ext.check(vector(config))
    assert message == str(py_err.value)
    with pytest.raises(ValueError, match="^" + re.escape(message) + "$"):
        ext.Controller(vector(config))


def test_accepted_parameter_sets_pass_both_checks(ext) -> None:
    rng = random.Random(3)
    for algorithm in LAWS:
        for estimator in ESTIMATORS:
            config = random_config(rng, algorithm, estimator)
            SampledController(config)
            assert ext.check(vector(config)) is None
    # phi*_0 outside its bounds is accepted by PID, which uses no estimate
    assert ext.check(vector(replace(ControllerConfig(), algorithm=3, phi2_0=5.0))) is None
    SampledController(replace(ControllerConfig(), algorithm=3, phi2_0=5.0))


def test_the_kalman_gain_is_the_reference_gain(ext) -> None:
    """Estimator 1 on a step: the first samples expose K_x, K_v, K_a exactly."""
    from controller_fmu.estimators import measurement_variance, steady_state_kalman_gain

    config = replace(ControllerConfig(), estimator=1, dac_bits=0)
    c = ext.Controller(vector(config))
    zero = (0.0,) * 9
    c.exchange(config.Ts, zero)  # starts the filter at 0
    out = c.exchange(config.Ts, (0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0))
    kx, kv, ka = steady_state_kalman_gain(
        config.Ts, config.est_jerk_psd, measurement_variance(config.est_x_res,
                                                             config.est_x_noise))
    assert (out[7], out[8]) == (kv, ka)
    assert c.get_state()["estimator"][1] == kx
