"""The plant's physical ranges (docs/plant.md, "Physical ranges"): what it refuses at
validation, and where it stops a run.

* The derived quantities (parameters.derived_quantities, C twin plant_derived) agree bit
  for bit, and the stability limit h_stable is real: beyond it the fixed-step RK4 of the
  stiff oil of the issue (beta_e = 7e10 Pa) diverges, at it the run matches a fine-step
  one. Every validation rule with a derived bound is probed just inside and just outside
  through the Python reference and all three C paths by tests/test_fmu_validation.py.
* At run time a state beyond an end stop by more than x_margin, or a pressure above p_max,
  stops the step with the state unchanged: each bound is probed from a state of
  equilibrium just inside (accepted) and just outside (refused, the same message) in the
  Python reference and the C core, and a runaway load stops every plant FMU at the same
  step with fmi2Error, the reason and plant_error = out_of_range.
"""

from __future__ import annotations

import math
import random
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from fmu_common.build import compile_extension
from orchestration.master.fmi import logging_callbacks, release
from plant_fmu.build import build_native_fmu, python_spec, table
from plant_fmu.core import load
from plant_fmu.parameters import (
    RK4_STABLE_HL,
    ParameterError,
    PlantParameters,
    derived_quantities,
    parameter_set,
)
from plant_fmu.physics import HydraulicPlant, StateRangeError

FMI2_ERROR = 3
OUT_OF_RANGE = next(i.value for i in table().enumerations["plant_error"]
                    if i.name == "out_of_range")


@pytest.fixture(scope="module")
def ext(tmp_path_factory: pytest.TempPathFactory):
    """The C core as a CPython extension, built from the current sources."""
    return load(compile_extension(python_spec().extension, table(),
                                  tmp_path_factory.mktemp("core")))


# -- validation: the derived bounds ---------------------------------------------------------

def _random_valid(rng: random.Random) -> PlantParameters:
    base = rng.choice([PlantParameters(), parameter_set("realistic_valve")])
    return base.with_changes(
        m=rng.uniform(1.0, 20.0), beta_e=rng.uniform(1e8, 2e9), B=rng.uniform(0.0, 2e3),
        k=rng.uniform(0.0, 1e5), Ci=rng.uniform(0.0, 1e-11), Ce=rng.uniform(0.0, 1e-12),
        k_stop=rng.uniform(1e6, 2e7), c_stop=rng.uniform(0.0, 3e4), ps=rng.uniform(1e6, 2e7),
        p0=rng.choice([0.0, 1e5]), omega_v=rng.choice([0.0, 300.0, 2000.0]),
        zeta_v=rng.uniform(0.1, 2.0), xv_max=rng.choice([0.0, 1e-4, 4e-3]),
        k_spring=rng.choice([0.0, 3e3]), h_max=1e-5, C_vl=rng.choice([0.0, 5e-12]))


def test_derived_quantities_agree_bit_for_bit(ext) -> None:
    rng = random.Random(41)
    names = [d.name for d in table().derived]
    for _ in range(300):
        params = _random_valid(rng)
        python = derived_quantities(vars(params))
        assert list(python) == names
        assert ext.derived(params.as_vector()) == tuple(python.values())


def test_the_paper_set_is_inside_every_derived_bound() -> None:
    p = PlantParameters()
    d = derived_quantities(vars(p))
    # the hand calculation of docs/plant.md: K at the volumes V1(x_min), V2(x_max)
    K = 8e8 * (4.9e-4 ** 2 / 4.5e-5 + 2.9e-4 ** 2 / (4.5e-5 - 2.9e-4 * 0.1)) + 1e7
    assert d["h_stable"] == pytest.approx(RK4_STABLE_HL / math.sqrt(K / 4.0), rel=1e-12)
    assert p.h_max < d["h_stable"] < 1e-3
    assert d["F_max"] == 4.9e-4 * 4e6
    assert d["p_max"] == 4e6 + 8e8
    assert d["v_max"] == pytest.approx(0.8 * 0.012 * math.sqrt(2 / 850) * 1e-2 * 2000 / 2.9e-4)


@pytest.mark.parametrize("name", ["beta_e", "A1", "Ci", "Ce", "F_c", "k_spring", "F_spring0",
                                  "v0", "p1_0", "p2_0"])
def test_an_absurd_value_is_refused_at_validation(name: str) -> None:
    """1e30 for any of these parameters cannot be integrated (an unbounded run would reach
    x = 2.4e96 m within 10 ms): it is refused before the run."""
    with pytest.raises(ParameterError) as err:
        PlantParameters().with_changes(**{name: 1e30})
    assert err.value.name in (name, "h_max")
    assert "must be <=" in str(err.value)


#: Tiny positive values: each passes "> 0", and divided by (or multiplied with another
#: small number) each would make a derived quantity infinite, NaN or zero.
TINY = (5e-324, 1e-310, 1e-300, 1e-200, 1e-100, 1e-30)


def _lower_bounds(name: str) -> list[float]:
    """The positive constant lower bounds of parameter ``name`` (unconditional, or
    conditional on the parameter itself being > 0)."""
    return [check.number for check in table()[name].checks
            if check.op in (">", ">=") and not check.refs and check.number > 0.0
            and (check.when is None or check.when[0] == name)]


def _finite_run(p: PlantParameters, ext) -> None:
    """20 steps of 1 ms in the C core (the Python reference's twin, bit for bit), valve
    open then reversed: every output finite (the sensors' too), or a stop at the physical
    range (a reasoned refusal). A step of more than MAX_SUBSTEPS substeps of h_max is
    refused by the master before the run (PlantRules.inner_steps)."""
    from orchestration.scenario.project_models import PlantRules

    problems: list = []
    PlantRules().inner_steps("plant", {"h_max": p.h_max}, 1e-3, problems)
    if problems:
        assert problems[0][0] == "h_max"
        return
    core = ext.Plant(p.as_vector(), 0.0)
    for k in range(20):
        u = p.u_max if k < 10 else -p.u_max
        try:
            out = core.advance(k * 1e-3, 1e-3, u, 0.0)
        except ValueError as exc:
            assert "physical range" in str(exc), str(exc)
            return
        assert all(math.isfinite(y) for y in out), (k, out)


_FRICTION = {"F_c": 10.0, "F_st": 5.0, "B": 100.0, "Ce": 1e-13, "k": 100.0, "k_spring": 1e4,
             "F_spring0": 100.0, "x_noise": 1e-6, "p_noise": 1e3, "x_res": 1e-6,
             "p_res": 1e3, "dp_lam": 1e4}


@pytest.mark.parametrize("case", ["paper", "realistic_valve", "friction and sensors"])
def test_no_tiny_positive_value_gives_a_derived_quantity_that_is_not_finite(ext, case):
    """Every Real parameter at tiny positive values and at its own lower bounds (and the
    double below them): refused at validation by the Python reference and the C check
    alike, or every derived quantity finite and non-zero and a short run finite. A1 =
    5e-324 (pL = p1 - (A2/A1) p2 = NaN) is refused naming A1."""
    base = (parameter_set("paper").with_changes(**_FRICTION) if case.startswith("friction")
            else parameter_set(case))
    for var in table().model_parameters:
        if var.type != "Real":
            continue
        bounds = _lower_bounds(var.name)
        for value in (*TINY, *bounds, *(math.nextafter(b, 0.0) for b in bounds)):
            changed = base.as_dict() | {var.name: value}
            refusal = ext.check(PlantParameters(**changed).as_vector())
            try:
                p = base.with_changes(**{var.name: value})
            except ParameterError as exc:
                assert refusal == str(exc), (var.name, value)
                continue
            assert refusal is None, (var.name, value, refusal)
            derived = derived_quantities(vars(p))
            assert all(math.isfinite(d) and d != 0.0 for d in derived.values()), (
                var.name, value, derived)
            _finite_run(p, ext)
    with pytest.raises(ParameterError, match=r"^parameter 'A1': must be >= 1e-9, got 5e-324"):
        base.with_changes(A1=5e-324)


def test_the_stiff_oil_is_refused_and_runs_with_a_stable_substep() -> None:
    stiff = {"beta_e": 7e10}
    with pytest.raises(ParameterError, match="'h_max': must be <= h_stable = "):
        PlantParameters().with_changes(**stiff)
    limit = derived_quantities({**vars(PlantParameters()), **stiff})["h_stable"]
    PlantParameters().with_changes(**stiff, h_max=limit)  # exactly the limit: accepted


def _held_valve(params: PlantParameters, steps: int = 300) -> list[float]:
    """The valve closed (u = 0: only the oil column holds the piston, the case the substep
    count does not adapt to) and a 50 N load from 10 ms on, 1 ms steps; positions [m]."""
    plant = HydraulicPlant(params)
    out = []
    for i in range(steps):
        plant.advance(i * 1e-3, 1e-3, 0.0, 50.0 if i >= 10 else 0.0)
        out.append(plant.x)
    return out


def test_beyond_the_stability_limit_rk4_diverges(monkeypatch: pytest.MonkeyPatch) -> None:
    """With the validation rule lifted, beta_e = 7e10 at the default h_max leaves the
    physical range within the first steps (the divergence the rule prevents); at
    h_max = h_stable it agrees with a run at a tenth of it."""
    stiff = {**vars(PlantParameters()), "beta_e": 7e10}
    limit = derived_quantities(stiff)["h_stable"]
    fine = _held_valve(PlantParameters(**{**stiff, "h_max": limit / 10}).validate())
    at_limit = _held_valve(PlantParameters(**{**stiff, "h_max": limit}).validate())
    assert max(abs(a - b) for a, b in zip(at_limit, fine, strict=True)) < 1e-7
    import plant_fmu.parameters as parameters

    monkeypatch.setattr(parameters, "RULES", tuple(r for r in parameters.RULES
                                                   if r[6] != "h_stable"))
    unstable = PlantParameters(**stiff).validate()  # h_max = 5e-4 > limit
    assert unstable.h_max > limit
    with pytest.raises(StateRangeError):
        _held_valve(unstable)


# -- run time: the state's range -----------------------------------------------------------

def _equilibrium(p: PlantParameters, x: float, p1: float, p2: float) -> tuple[list, float]:
    """A state at rest at x with the chamber pressures p1, p2 and the load F_ext that holds
    it there (valve closed: u = 0; the end stop's force included)."""
    stop = (p.k_stop * (x - p.x_max) if x > p.x_max else
            -p.k_stop * (p.x_min - x) if x < p.x_min else 0.0)
    return [x, 0.0, p1, p2, 0.0, 0.0], p.A1 * p1 - p.A2 * p2 - p.k * x - stop


def _boundary_states(p: PlantParameters) -> dict[str, tuple[list, float, list, float]]:
    """{bound: (state just inside, its load, state just outside, its load)}: a relative
    1e-9 of the bound on each side."""
    d = derived_quantities(vars(p))
    hi, lo, pmax = p.x_max + d["x_margin"], p.x_min - d["x_margin"], d["p_max"]
    mid = 0.5 * (p.x_min + p.x_max)
    out = {}
    for bound, (inside, outside) in {
        "x_max": (_equilibrium(p, hi - 1e-9 * d["x_margin"], 1e6, 1e6),
                  _equilibrium(p, hi + 1e-9 * d["x_margin"], 1e6, 1e6)),
        "x_min": (_equilibrium(p, lo + 1e-9 * d["x_margin"], 1e6, 1e6),
                  _equilibrium(p, lo - 1e-9 * d["x_margin"], 1e6, 1e6)),
        "p_max": (_equilibrium(p, mid, pmax * (1 - 1e-9), pmax * (1 - 1e-9)),
                  _equilibrium(p, mid, pmax * (1 + 1e-9), pmax * (1 + 1e-9))),
    }.items():
        out[bound] = (*inside, *outside)
    return out


@pytest.mark.parametrize("bound", ["x_max", "x_min", "p_max"])
@pytest.mark.parametrize("case", ["paper", "realistic_valve"])
def test_each_range_bound_accepts_inside_and_refuses_outside(ext, bound: str,
                                                             case: str) -> None:
    p = parameter_set(case).with_changes(Ci=0.0, Ce=0.0)  # pressures at rest stay put
    inside, load_in, outside, load_out = _boundary_states(p)[bound]
    for y, force, refused in ((inside, load_in, False), (outside, load_out, True)):
        ref = HydraulicPlant(p)
        ref.set_state(y, 0.0)
        c = ext.Plant(p.as_vector(), 0.0)
        c.set_state([[0.0, *y, 0.0, 0.0], c.get_state()[1]])
        if not refused:
            ref.advance(0.0, 1e-3, 0.0, force)
            c.advance(0.0, 1e-3, 0.0, force)
            assert c.get_state()[0][1:7] == ref.state
            continue
        with pytest.raises(StateRangeError) as py_err:
            ref.advance(0.0, 1e-3, 0.0, force)
        with pytest.raises(ValueError) as c_err:
            c.advance(0.0, 1e-3, 0.0, force)
        assert str(c_err.value) == str(py_err.value)
        assert str(py_err.value).startswith("state out of its physical range at t = 0.001 s: ")
        assert ref.state == y  # nothing changed
        assert c.get_state()[0][1:7] == y


class _Fmu:
    """One plant FMU through fmpy: a runaway push until it refuses a step."""

    def __init__(self, path: Path, work: Path, rk4_core: int | None) -> None:
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.callbacks, self._key = logging_callbacks(
            lambda status, text: self.messages.append((status, text)))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path), str(work)),
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName="range")
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if rk4_core is not None:
            self.fmu.setInteger([self.vr["rk4_core"]], [rk4_core])
        self.fmu.exitInitializationMode()
        self.core = rk4_core

    def push(self, load: float, steps: int) -> tuple[int, list[float], str]:
        """Steps with u = 10 V and F_ext = load until one is refused: (its index, the
        last accepted [x, p1, p2], the reason logged)."""
        names = [n for n in ("x", "p1", "p2", "u", "F_ext") if n in self.vr]
        if len(names) < 5:  # the vendor variant's names
            names = ["rod_position", "p_cap", "p_annulus", "valve_cmd_V", "load_force_N"]
        x, p1, p2, u, f = (self.vr[n] for n in names)
        last = self.fmu.getReal([x, p1, p2])
        for k in range(steps):
            self.fmu.setReal([u, f], [10.0, load])
            try:
                self.fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
            except FMICallException as exc:
                assert exc.status == FMI2_ERROR
                assert self.fmu.getReal([x, p1, p2]) == last  # nothing changed
                if self.core is not None:
                    assert self.fmu.getInteger([self.vr["plant_error"]]) == [OUT_OF_RANGE]
                reason = [t for s, t in self.messages if s == FMI2_ERROR][-1]
                return k, last, reason.split(": ", 1)[1]
            last = self.fmu.getReal([x, p1, p2])
        raise AssertionError("no step was refused")

    def close(self) -> None:
        self.fmu.freeInstance()
        release(self._key)


def test_every_plant_fmu_stops_a_runaway_at_the_same_step(plant_fmu_path: Path,
                                                         tmp_path: Path, ext) -> None:
    """A load of -1 MN (pushing the rod out, 500 times what the cylinder can hold) with the
    valve fully open: the piston passes the extended stop; every FMU (native, vendor, the
    pythonfmu FMU with the C core and with physics.py) refuses the same step with the same
    reason, the Python reference and the C core too; the step before is inside."""
    native = build_native_fmu(tmp_path / "native")
    vendor = build_native_fmu(tmp_path / "vendor", vendor=True)
    outcomes = {}
    for label, path, core in (("native", native, None), ("vendor", vendor, None),
                              ("pythonfmu C core", plant_fmu_path, 2),
                              ("pythonfmu physics.py", plant_fmu_path, 1)):
        fmu = _Fmu(path, tmp_path / label.replace(" ", "_"), core)
        outcomes[label] = fmu.push(-1e6, 200)
        fmu.close()
    assert len(set(map(str, outcomes.values()))) == 1, outcomes
    k, last, reason = outcomes["native"]
    p = PlantParameters()
    limit = p.x_max + derived_quantities(vars(p))["x_margin"]
    assert last[0] <= limit  # the last accepted state is inside the range
    assert reason.startswith(f"state out of its physical range at t = {(k + 1) * 1e-3!r} s: "
                             "x = ")
    assert "beyond the extended end stop x_max = 0.1 m by more than x_margin" in reason
    ref = HydraulicPlant(p)
    for i in range(k):
        ref.advance(i * 1e-3, 1e-3, 10.0, -1e6)
    with pytest.raises(StateRangeError) as err:
        ref.advance(k * 1e-3, 1e-3, 10.0, -1e6)
    assert str(err.value) == reason
