"""The loop's linear model: the laws' linear equivalents against controller_fmu's own
modules, ``ehss linearize`` and its files, and ``ehss freqresp``'s measurement on the
native pair against the linear loop (1 dB, 5 degrees below the hydraulic mode)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from controller_fmu.controller import ASMC, PID, SMC, ControllerConfig, SampledController
from orchestration.apps.linear import linear_loop
from orchestration.apps.linear.freqresp import fit_amplitude, measure
from orchestration.apps.linear.laws import linear_law
from orchestration.apps.linear.report import compare
from orchestration.cli import main
from orchestration.resources import scenario_file

SCENARIO = scenario_file("paper_no_load.toml")
#: The controller's inputs at the point: at rest at x0 on a constant reference.
X0 = 0.035
W0 = np.array([X0, 0.0, 0.0, 1.5e6, 2.5e6, X0, 0.0, 0.0, 0.0])
#: The size of a perturbation of each input [m, m/s, m/s^2, Pa, Pa, m, m/s, m/s^2, m/s^3].
SCALE = np.array([1e-7, 1e-5, 1e-3, 10.0, 10.0, 1e-7, 1e-5, 1e-3, 1e-1])


def run_both(config: ControllerConfig, size: float, samples: int = 200, seed: int = 1
             ) -> tuple[np.ndarray, np.ndarray]:
    """(nonlinear u - u0, linear du) of the controller module and its linear equivalent
    driven by the same random perturbations of ``size`` x SCALE around W0."""
    rng = np.random.default_rng(seed)
    ctl = SampledController(config)

    def fmu_order(w: np.ndarray) -> tuple[float, ...]:  # references first, as the FMU
        return tuple(np.concatenate([w[5:], w[:5]]))

    u0 = ctl.exchange(config.Ts, fmu_order(W0))[0]
    law = linear_law(config, {"x1": X0})
    z = np.zeros(law.Az.shape[0])
    nonlinear, linear = [], []
    for _ in range(samples):
        dw = rng.standard_normal(9) * SCALE * size
        nonlinear.append(ctl.exchange(config.Ts, fmu_order(W0 + dw))[0] - u0)
        linear.append((law.Cz @ z + law.Dz @ dw)[0])
        z = law.Az @ z + law.Bz @ dw
    return np.array(nonlinear), np.array(linear)


@pytest.mark.parametrize("algorithm, estimator, extra", [
    (PID, 0, {}), (PID, 1, {"est_x_res": 1e-6, "Kd": 0.1}), (SMC, 0, {}),
    (SMC, 1, {"est_x_res": 1e-6}), (SMC, 2, {"est_x_res": 1e-6}), (ASMC, 0, {"gamma2": 0.0,
                                                                             "gamma3": 0.0,
                                                                             "gamma4": 0.0})],
    ids=["pid", "pid-kalman", "smc", "smc-kalman", "smc-pressures", "asmc-no-adaptation"])
def test_linear_laws_equal_the_law_modules(algorithm, estimator, extra) -> None:
    """Where a law is linear (the integrator integrating, inside the boundary layer, the
    D/A ideal) its equivalent equals the module sample for sample, to rounding."""
    config = ControllerConfig(algorithm=algorithm, estimator=estimator, dac_bits=0,
                              **extra).validate()
    nonlinear, linear = run_both(config, 1.0)
    assert np.max(np.abs(linear)) > 0.0
    assert np.max(np.abs(nonlinear - linear)) <= 1e-8 * np.max(np.abs(linear))


@pytest.mark.parametrize("estimator", [0, 1])
def test_linearised_adaptation_is_first_order_exact(estimator: int) -> None:
    """ASMC's Eq. (22) is a product of signals: the linearised law is off by a second-order
    term, so halving the perturbation halves the relative error."""
    config = ControllerConfig(algorithm=ASMC, estimator=estimator, dac_bits=0, gamma1=1e3,
                              est_x_res=1e-6).validate()
    errors = []
    for size in (1.0, 0.5):
        nonlinear, linear = run_both(config, size)
        errors.append(np.max(np.abs(nonlinear - linear)) / np.max(np.abs(linear)))
    assert 0.0 < errors[0] < 1e-4
    assert errors[1] / errors[0] == pytest.approx(0.5, rel=0.05)


def test_sign_switching_has_no_linear_equivalent() -> None:
    from orchestration.errors import UserInputError

    with pytest.raises(UserInputError, match="sigma = 0"):
        linear_law(ControllerConfig(algorithm=SMC, sigma=0.0).validate())


def test_fit_amplitude_recovers_a_sine_on_a_drift() -> None:
    t = np.arange(0.0, 2.0, 1e-3)
    y = 0.3 + 0.01 * t + 2.0 * np.cos(2 * np.pi * 3.0 * t - 0.7)
    Y, residual = fit_amplitude(t, y, 3.0)
    assert abs(Y) == pytest.approx(2.0, rel=1e-9)
    assert np.angle(Y) == pytest.approx(-0.7, abs=1e-9)
    assert residual < 1e-9


def test_linearize_writes_the_model_and_the_loop(tmp_path, capsys) -> None:
    out = tmp_path / "lin"
    status = main(["linearize", str(SCENARIO), "--operating-point", "x=0.035,v=0",
                   "--controller", "paper_pid", "-o", str(out)])
    assert status == 0
    data = json.loads((out / "linear.json").read_text())
    assert data["states"] == ["x", "v", "p1", "p2"] and data["inputs"] == ["u", "F_ext"]
    A = np.array(data["A"])
    assert A.shape == (4, 4) and np.array(data["B"]).shape == (4, 2)
    assert np.array(data["C"]).shape == (len(data["outputs"]), 4)
    assert data["operating_point"]["x"] == 0.035 and data["operating_point"]["v"] == 0.0
    assert np.allclose(sorted(np.linalg.eigvals(A).imag), sorted(p[1] for p in data["poles"]))
    loop = json.loads((out / "loop.json").read_text())
    assert loop["law"] == "pid" and loop["stable"]
    for key in ("gain_margin_db", "phase_margin_deg", "Ms", "bandwidth_hz"):
        assert math.isfinite(loop[key]) and loop[key] > 0.0
    # the margins bound each other: Ms >= 1 / (1 - 1/GM) (|1 + L| <= 1 - 1/GM where L
    # crosses the negative real axis), and the disk margins, simultaneous variations, are
    # within the classical ones
    assert loop["Ms"] >= 1.0 / (1.0 - 10 ** (-loop["gain_margin_db"] / 20.0)) - 1e-9
    assert 0.0 < loop["disk_gain_margin_db"] <= loop["gain_margin_db"] + 1e-9
    assert 0.0 < loop["disk_phase_margin_deg"] <= loop["phase_margin_deg"] + 1e-9
    for name in ("bode_x_u.png", "bode_x_F_ext.png", "sensitivity.png"):
        assert (out / name).stat().st_size > 1000
    printed = capsys.readouterr().out
    assert "gain margin" in printed and "hydraulic mode" in printed


def test_linearize_needs_a_point(capsys) -> None:
    with pytest.raises(SystemExit):
        main(["linearize", str(SCENARIO)])
    assert main(["linearize", str(SCENARIO), "--operating-point", "v=0"]) == 2
    assert "x=POSITION" in capsys.readouterr().err


def test_linearize_at_a_time_of_the_run(tmp_path, native_plant_fmu_path,
                                        native_controller_fmu_path) -> None:
    """--at T takes the state of the run at T: the point lies on the recorded trajectory
    and the loop has the run's adapted estimates."""
    items = [f"fmus.plant={native_plant_fmu_path}",
             f"fmus.controller={native_controller_fmu_path}", "stop_time=2.0", "acceptance=[]"]
    loop = linear_loop(SCENARIO, at=1.0, controller="asmc", overrides=items)
    op = loop.model.operating_point
    assert op.t == 1.0
    # x_d(1 s) = 35 + 25 sin(pi/2) mm, tracked within 1.5 mm
    assert op.x == pytest.approx(0.060, abs=1.5e-3)
    assert set(op.controller) >= {"phi2_hat", "x_ref", "dddx_ref", "a"}
    assert "adapting" in loop.law.region
    assert loop.margins()["phase_margin_deg"] > 0.0


@pytest.mark.parametrize("law, frequencies", [
    ("pid", [0.5, 2.0, 10.0, 50.0]), ("smc", [1.0, 10.0, 40.0, 80.0, 160.0])])
def test_measured_response_agrees_with_the_linear_loop(law, frequencies,
                                                       native_plant_fmu_path,
                                                       native_controller_fmu_path) -> None:
    """Stepped sines of 0.1 mm on the native pair (D/A ideal) agree with the linear loop
    within 1 dB and 5 degrees below the hydraulic mode (178 Hz), PID and SMC over the whole
    band, with the valve's kink at the spool's null taken by its describing function
    (orchestration/apps/linear/describing.py). On the point's branch alone SMC is more than
    1 dB off at 80 Hz: near its 47 Hz bandwidth the spool swings well across the null, and
    the other branch's flow gain carries nearly half of it (docs/linear.md)."""
    from orchestration.apps.linear import law_point, load, plant_parameters
    from orchestration.apps.linear.describing import describing_response

    items = [f"controller.algorithm={law}", "controller.parameters.dac_bits=0"]
    measured = measure(SCENARIO, frequencies, amplitude=1e-4, overrides=items,
                       fmus=(native_plant_fmu_path, native_controller_fmu_path))
    loop = linear_loop(SCENARIO, operating_point={"x": measured.offset}, overrides=items)
    sc = load(SCENARIO, items)
    point = loop.model.operating_point
    described = describing_response(plant_parameters(sc), point,
                                    linear_law(sc.controller_parameters, law_point(point)),
                                    sc.step, frequencies, 1e-4)
    rows = compare(measured, loop, described)
    for row in rows:
        assert abs(row["difference_db"]) < 1.0, row
        assert abs(row["difference_deg"]) < 5.0, row
    if law == "pid":  # a response far from flat: the test sees the loop's dynamics
        spread = max(r["linear_db"] for r in rows) - min(r["linear_db"] for r in rows)
        assert spread > 20.0
    else:  # the one-sided linearisation does not hold there; the swing crosses the null
        at_80 = next(r for r in rows if r["frequency_hz"] == 80.0)
        assert abs(at_80["measured_db"] - at_80["branch_db"]) > 1.0
        assert at_80["other_branch_weight"] > 0.4
        assert rows[0]["other_branch_weight"] == 0.0  # 1 Hz: the spool stays on its side


def test_the_describing_weight_of_the_kink() -> None:
    """w(d) of a sine about a point d A off the kink: 1/2 on the kink, 0 where the swing
    never reaches it, and the first harmonic of max(x, 0) computed numerically between."""
    from orchestration.apps.linear.describing import other_branch_weight

    assert other_branch_weight(0.0) == 0.5
    assert other_branch_weight(1.0) == other_branch_weight(3.0) == 0.0
    theta = np.linspace(0.0, 2.0 * np.pi, 200001)[:-1]
    for d in (0.1, 0.5, 0.9):
        x = -d + np.sin(theta)  # the point on the negative side, d A from the kink
        first = 2.0 * np.mean(np.maximum(x, 0.0) * np.sin(theta))  # of the positive part
        assert other_branch_weight(d) == pytest.approx(first, abs=1e-6)


def test_the_other_branch_weight_mixes_the_one_sided_jacobians() -> None:
    from orchestration.apps.linear import load, plant_parameters, point_of
    from orchestration.apps.linear.plant import linearize_plant

    sc = load(SCENARIO, ["controller.parameters.dac_bits=0"])
    params = plant_parameters(sc)
    point = point_of(sc, point={"x": 0.035})
    assert point.u < 0.0  # the leakage holds the spool on the retracting side at rest
    own, mixed, other = (linearize_plant(params, point, w) for w in (0.0, 0.5, 1.0))
    np.testing.assert_allclose(mixed.B, 0.5 * (own.B + other.B), rtol=1e-12)
    ratio = other.B[2, 0] / own.B[2, 0]  # dp1/dt per volt: the flow gains of the two edges
    assert ratio == pytest.approx(0.738 / 0.568, rel=0.02)
    with pytest.raises(ValueError, match="other_branch"):
        linearize_plant(params, point, 1.5)


def test_freqresp_command_writes_the_comparison(tmp_path, native_plant_fmu_path,
                                                native_controller_fmu_path, capsys) -> None:
    """``ehss freqresp`` on the scenario's own FMUs (here the fresh native build): the
    table, freqresp.json with both responses, the plot."""
    out = tmp_path / "fr"
    status = main(["freqresp", str(SCENARIO), "--fmus", "scenario", "--frequencies", "1,10",
                   "--periods", "2", "--settle", "0.5", "-o", str(out),
                   "--set", f"fmus.plant={native_plant_fmu_path}",
                   "--set", f"fmus.controller={native_controller_fmu_path}",
                   "--set", "controller.algorithm=pid",
                   "--set", "controller.parameters.dac_bits=0"])
    assert status == 0
    data = json.loads((out / "freqresp.json").read_text())
    assert data["law"] == "pid" and data["measured"]["frequency_hz"] == [1.0, 10.0]
    assert 170.0 < data["hydraulic_mode_hz"] < 190.0
    for row in data["comparison"]:
        assert abs(row["difference_db"]) < 1.0 and abs(row["difference_deg"]) < 5.0
    assert (out / "freqresp.png").stat().st_size > 1000
    printed = capsys.readouterr().out
    assert "difference [dB]" in printed and printed.count("\n") >= 4


@pytest.mark.parametrize("args, message", [
    (["--at", "99"], "expected a time in [0, stop_time = 16.0] s"),
    (["--operating-point", "x=0.035,q=1"], "KEY one of x, v, u"),
    (["--operating-point", "x=0.035,v=abc"], "expected a finite number [m/s]"),
    (["--operating-point", "x=0.035,v=0,u=1"], "give v or u, not both"),
    (["--operating-point", "x=0.035", "--controller", "nosuch"], "neither a law"),
])
def test_linearize_refuses_bad_input_in_one_line(args, message, capsys) -> None:
    assert main(["linearize", str(SCENARIO), "--no-plots", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
