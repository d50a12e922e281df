"""fmu_common/slave_support.py: what EhssPlant and EhssController share.

Fast fmi2GetReal / fmi2SetReal equal pythonfmu's own loop (values, order, errors), units
and <UnitDefinitions> in the model description (fmu_common/model_description.py), errors
recorded without raising, and each FMU bundling byte-identical copies of the runtime
modules in its own core package (and importing only those).
"""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Any

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

from fmu_common.build import ENTRY_MODULE, RUNTIME_MODULES
from fmu_common.model_description import (
    BASE_UNITS,
    UNIT_EXPONENTS,
    model_description_xml,
    unit_definitions_element,
)
from fmu_common.slave_support import SlaveSupport
from fmu_common.variables import table_from_data


class _PlainSlave(Fmi2Slave):
    """A slave with pythonfmu's own get_real / set_real: the reference."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.a, self.b, self.err = 1.5, 2.5, 0
        self.register_variable(Real("a", causality=Fmi2Causality.input))
        self.register_variable(Integer("err", causality=Fmi2Causality.local,
                                       variability=Fmi2Variability.discrete))
        self.register_variable(Real("b", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))
        self.register_variable(Real("c", causality=Fmi2Causality.output,
                                    getter=lambda: 3))  # an int; no setter

    def do_step(self, current_time: float, step_size: float) -> bool:
        """Nothing to integrate."""
        return True


#: The units of _PlainSlave's Reals (as a variable table gives them).
UNITS = {"a": "m/s", "b": "1", "c": "V"}


class _FastSlave(SlaveSupport, _PlainSlave):
    """The same variables through SlaveSupport."""

    error_variable = "err"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.index_reals(Real)


class _PlainAttributes(Fmi2Slave):
    """Reals that are all plain attributes, pythonfmu's own get_real / set_real."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.a, self.err, self.b = 1.5, 0, 2
        for name in ("a", "err", "b"):
            kind = Integer if name == "err" else Real
            self.register_variable(kind(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable,
                                        **self._access(name)))

    def _access(self, name: str) -> dict[str, Any]:
        """pythonfmu's default getter and setter."""
        return {}

    def do_step(self, current_time: float, step_size: float) -> bool:
        """Nothing to integrate."""
        return True


class _FastAttributes(SlaveSupport, _PlainAttributes):
    """The same through SlaveSupport.attribute_access (the instance __dict__ path)."""

    error_variable = "err"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.index_reals(Real)

    def _access(self, name: str) -> dict[str, Any]:
        """SlaveSupport's getter and setter, for the Reals."""
        return {} if name == "err" else self.attribute_access(name)


def _outcome(call: Any) -> Any:
    """Result of ``call()`` or the type and text of what it raised."""
    try:
        return call()
    except Exception as exc:  # noqa: BLE001 - the exception is the outcome compared
        return (type(exc), str(exc))


def test_fast_get_and_set_real_behave_as_pythonfmu() -> None:
    """Same values in any order and repetition, same TypeError for an Integer or for a
    Real without setter, and pythonfmu's zip (extra references ignored)."""
    plain, fast = _PlainSlave(instance_name="p"), _FastSlave(instance_name="f")
    assert set(fast._real_getters) == {0, 2, 3} and set(fast._real_setters) == {0, 2}
    for vrs in ([0, 2, 3], [3, 3, 0], [2], [], [0, 1], [1]):
        assert _outcome(lambda v=vrs: fast.get_real(v)) == _outcome(
            lambda v=vrs: plain.get_real(v)), vrs
    assert fast.get_real([3, 0, 2]) == [3.0, 1.5, 2.5]
    assert type(fast.get_real([3])[0]) is float  # float() of the getter, as pythonfmu
    for vrs, values in (([0, 2], [7.0, 8.0]), ([2, 0, 2], [1.0, 2.0, 3.0]),
                        ([0, 2], [4.0]), ([0, 1], [5.0, 6.0]), ([3], [1.0])):
        assert _outcome(lambda v=vrs, x=values: fast.set_real(v, x)) == _outcome(
            lambda v=vrs, x=values: plain.set_real(v, x)), vrs
        assert (fast.a, fast.b, fast.err) == (plain.a, plain.b, plain.err)
    assert (fast.a, fast.b) == (5.0, 3.0)


def test_plain_attribute_path_behaves_as_pythonfmu() -> None:
    """All Reals plain attributes: the __dict__ path gives pythonfmu's values (float() of
    an int too), errors and partial effects; a class attribute cannot be declared so."""
    plain, fast = _PlainAttributes(instance_name="p"), _FastAttributes(instance_name="f")
    assert fast._plain_reals_only and fast._real_attributes == {0: "a", 2: "b"}
    assert not _FastSlave(instance_name="f")._plain_reals_only
    for vrs in ([0, 2], [2, 2, 0], [], [0, 1], [1], [7]):
        assert _outcome(lambda v=vrs: fast.get_real(v)) == _outcome(
            lambda v=vrs: plain.get_real(v)), vrs
    assert fast.get_real([2, 0]) == [2.0, 1.5] and type(fast.get_real([2])[0]) is float
    for vrs, values in (([0, 2], [7.0, 8.0]), ([2, 0, 2], [1.0, 2.0, 3.0]),
                        ([0, 2], [4.0]), ([0, 1, 2], [5.0, 6.0, 9.0]), ([2, 9], [1.0, 1.0])):
        assert _outcome(lambda v=vrs, x=values: fast.set_real(v, x)) == _outcome(
            lambda v=vrs, x=values: plain.set_real(v, x)), vrs
        assert (fast.a, fast.b, fast.err) == (plain.a, plain.b, plain.err)
        assert fast.get_real([0, 2]) == plain.get_real([0, 2])
    assert (fast.a, fast.b, fast.err) == (5.0, 1.0, 0)
    with pytest.raises(ValueError, match="do_step"):
        fast.attribute_access("do_step")


def test_fail_sets_the_error_variable_and_logs() -> None:
    """fail() never raises: it sets the error variable and logs at the given status."""
    fast = _FastSlave(instance_name="f")
    fast.fail(2, "something broke", Fmi2Status.error)
    assert fast.err == 2 and fast._error_message == "something broke"
    assert [(m.status, m.msg) for m in fast.log_queue] == [(Fmi2Status.error,
                                                            "something broke")]


def _tiny_table():
    """_PlainSlave's variables as a variable table gives them (units of :data:`UNITS`)."""
    rows = [{"name": "a", "causality": "input", "unit": UNITS["a"], "start": 1.5},
            {"name": "err", "causality": "local", "type": "Integer", "start": 0},
            {"name": "b", "causality": "parameter", "unit": UNITS["b"], "start": 2.5},
            {"name": "c", "causality": "output", "unit": UNITS["c"]}]
    data = {"fmu": {"model_identifier": "Tiny", "description": "tiny"},
            "variable": [{**row, "description": row["name"]} for row in rows]}
    return table_from_data(data, Path("tiny.toml"), repr(data))


def test_model_description_units() -> None:
    """Units on the Reals (none for "1" and for Integers), <UnitDefinitions> right after
    <CoSimulation> with exactly the units used, sorted, base units in FMI order."""
    xml = model_description_xml(_tiny_table(), "{0}", model_identifier="Tiny",
                                description="t", variant=None, cosimulation={},
                                generation_tool="test")
    root = ET.fromstring(xml)
    children = [child.tag for child in root]
    assert children == ["CoSimulation", "UnitDefinitions", "DefaultExperiment",
                        "ModelVariables", "ModelStructure"]
    reals = {sv.get("name"): sv.find("Real") for sv in root.iter("ScalarVariable")}
    assert reals["a"].get("unit") == "m/s" and reals["c"].get("unit") == "V"
    assert reals["b"].get("unit") is None and reals["err"] is None
    units = root.find("UnitDefinitions")
    assert [u.get("name") for u in units] == ["V", "m/s"]
    assert [list(u.find("BaseUnit").items()) for u in units] == [
        [("kg", "1"), ("m", "2"), ("s", "-3"), ("A", "-1")], [("m", "1"), ("s", "-1")]]


def test_unit_table() -> None:
    """Derived units by hand (volt = kg m2 s-3 A-1), only known base units, no zeros; an
    unknown unit fails the build (KeyError)."""
    assert UNIT_EXPONENTS["V.s/m"] == {"kg": 1, "m": 1, "s": -2, "A": -1}
    assert UNIT_EXPONENTS["V.s7/m3"] == {"kg": 1, "m": -1, "s": 4, "A": -1}
    assert UNIT_EXPONENTS["m/V"] == {"kg": -1, "m": -1, "s": 3, "A": 1}
    assert UNIT_EXPONENTS["V/(m.s)"] == {"kg": 1, "m": 1, "s": -4, "A": -1}
    assert UNIT_EXPONENTS["m3/(s.Pa)"] == {"kg": -1, "m": 4, "s": 1}
    for name, exponents in UNIT_EXPONENTS.items():
        assert exponents and set(exponents) <= set(BASE_UNITS) and all(exponents.values()), name
    with pytest.raises(KeyError):
        unit_definitions_element({"furlong"})


@pytest.mark.parametrize(("fixture", "core", "slave"), [
    ("plant_fmu_path", "ehss_plant_core", "ehss_plant_slave"),
    ("controller_fmu_path", "ehss_controller_core", "ehss_controller_slave"),
])
def test_each_fmu_bundles_and_imports_its_own_copy(fixture: str, core: str, slave: str,
                                                   request: pytest.FixtureRequest) -> None:
    """The built FMU carries the runtime modules (slave_support.py, param_check.py) byte
    for byte in its own core package, and its slave imports them from there (never from
    fmu_common, plant_fmu or the other FMU). The module pythonfmu loads is the entry
    module, byte for byte; the slave script is beside it as ``<slave>_impl.py``."""
    with zipfile.ZipFile(request.getfixturevalue(fixture)) as fmu:
        for module in RUNTIME_MODULES:
            assert fmu.read(f"resources/{core}/{module.name}") == module.read_bytes()
        assert fmu.read(f"resources/{slave}.py") == ENTRY_MODULE.read_bytes()
        assert fmu.read("resources/slavemodule.txt").decode().strip() == slave
        sources = {n: fmu.read(n).decode() for n in fmu.namelist()
                   if n in (f"resources/{slave}.py", f"resources/{slave}_impl.py")
                   or (n.startswith(f"resources/{core}/") and n.endswith(".py"))}
    assert not any(n.endswith("unit_definitions.py") for n in sources)
    assert any(isinstance(node, ast.ImportFrom) and node.module == f"{core}.slave_support"
               and "SlaveSupport" in {alias.name for alias in node.names}
               for node in ast.walk(ast.parse(sources[f"resources/{slave}_impl.py"])))
    for name, text in sources.items():
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.ImportFrom) and node.level == 0:
                top = {node.module.split(".")[0]}
            elif isinstance(node, ast.Import):
                top = {alias.name.split(".")[0] for alias in node.names}
            else:
                continue
            assert top <= sys.stdlib_module_names | {core, "pythonfmu"}, (name, top)


CONTROLLER_OUTPUTS = ("u", "e", "s", "phi1_hat", "phi2_hat", "phi3_hat", "phi4_hat",
                      "v_est", "a_est")


def test_controller_fmu_get_and_set_real(controller_fmu_path: Path, tmp_path: Path) -> None:
    """The controller's fast fmi2GetReal / fmi2SetReal through fmpy: inputs, parameters
    and outputs in any order; an output is the same value however it is read."""
    md = read_model_description(str(controller_fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, modelIdentifier="EhssController", instanceName="getset",
                    unzipDirectory=extract(str(controller_fmu_path), str(tmp_path)))
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([vr["c2"], vr["Ts"]], [610.0, 1e-3])
    assert fmu.getReal([vr["Ts"], vr["c2"], vr["u_max"]]) == [1e-3, 610.0, 10.0]
    fmu.exitInitializationMode()
    inputs = ("x_ref", "dx_ref", "ddx_ref", "dddx_ref", "x_meas", "v_meas", "a_meas",
              "p1_meas", "p2_meas")
    refs = [vr[n] for n in CONTROLLER_OUTPUTS]
    for i in range(20):
        values = [0.03 + 1e-4 * i, 0.01, -0.2, 3.0, 0.03 + 0.9e-4 * i, 0.009, -0.1, 1e6, 1.2e6]
        fmu.setReal([vr[n] for n in inputs[::-1]], values[::-1])
        assert fmu.getReal([vr[n] for n in inputs]) == values
        fmu.doStep(currentCommunicationPoint=i * 1e-3, communicationStepSize=1e-3)
        out = fmu.getReal(refs)
        assert fmu.getReal(refs[::-1]) == out[::-1]
        assert fmu.getReal([refs[0], vr["x_meas"], refs[0]]) == [out[0], values[4], out[0]]
    assert out[0] != 0.0 and abs(out[1] - (values[4] - values[0])) < 1e-15
    fmu.terminate()
    fmu.freeInstance()


def test_both_fmus_bundle_their_model_modules_by_one_rule(tmp_path: Path) -> None:
    """One selection for every model package: each module but the package's face, build,
    slave and generated table, and those the runtime bundles under the same name."""
    from controller_fmu.build import python_spec as controller_spec
    from fmu_common.build import model_modules
    from plant_fmu.build import python_spec as plant_spec

    package = tmp_path / "model"
    package.mkdir()
    for name in ("__init__.py", "build.py", "slave.py", "_variables.py", "param_check.py",
                 "ehss_math.py", "physics.py", "a_law.py", "notes.txt"):
        (package / name).write_text("")
    assert [p.name for p in model_modules(package)] == ["a_law.py", "physics.py"]
    root = Path(__file__).resolve().parents[1]
    for spec, folder in ((plant_spec(), "plant_fmu"), (controller_spec(), "controller_fmu")):
        names = [p.name for p in spec.modules]
        assert names == [p.name for p in model_modules(root / folder)]
        assert "physics.py" in names or "controller.py" in names
        assert not {m.name for m in RUNTIME_MODULES} & set(names)
