"""The fast exchange of the pythonfmu FMUs (fmu_common/c/pythonfmu_shim.c item 3,
fmu_common/slave_support.py: ExchangeTable).

Loaded through its linux64 binary (the status shim), each FMU attaches its exchange
table: fmi2GetReal / fmi2SetReal of the inputs and outputs and fmi2DoStep then bypass
pythonfmu. Loading pythonfmu's own library of the same FMU (``<id>_pythonfmu.so``) gives
the plain pythonfmu path. Both must give the same values bit for bit, through a reset,
and report errors the same way.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from orchestration.master.fmi import logging_callbacks, release

ATTACHED = "fast exchange attached"
STEPS = 1500
DT = 1e-3


class Instance:
    """One instance of ``fmu`` through the binary ``binary`` (a model identifier)."""

    def __init__(self, fmu: Path, binary: str, unzipped: Path) -> None:
        md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.outputs = [v.name for v in md.modelVariables if v.causality == "output"]
        self.messages: list[tuple[int, str]] = []
        self.callbacks, self._key = logging_callbacks(
            lambda status, text: self.messages.append((status, text)))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipped),
                             modelIdentifier=binary, instanceName=binary)
        self.fmu.instantiate(loggingOn=True, callbacks=self.callbacks)
        self.start()

    def start(self) -> None:
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def attached(self) -> int:
        """How many times the slave reported the fast exchange attached."""
        return sum(ATTACHED in text for _, text in self.messages)

    def get(self, names: list[str]) -> list[float]:
        return self.fmu.getReal([self.vr[n] for n in names])

    def set(self, values: dict[str, float]) -> None:
        self.fmu.setReal([self.vr[n] for n in values], list(values.values()))

    def close(self, terminate: bool = True) -> None:
        """fmi2Terminate (unless the instance is in the error state, where FMI 2.0 allows
        only fmi2Reset and fmi2FreeInstance), then fmi2FreeInstance."""
        if terminate:
            self.fmu.terminate()
        self.fmu.freeInstance()
        release(self._key)


def x_d(t: float) -> float:
    """The paper's sinusoid, m."""
    return 0.035 + 0.025 * math.sin(math.pi * t / 2.0)


def plant_run(inst: Instance) -> list[list[float]]:
    """P control (30 V/m) of the plant on the paper's sinusoid: all outputs per step."""
    rows = []
    x = inst.get(["x_meas"])[0]
    for i in range(STEPS):
        t = i * DT
        inst.set({"u": 30.0 * (x_d(t) - x), "F_ext": 5.0 * math.sin(t)})
        inst.fmu.doStep(t, DT)
        rows.append(inst.get(inst.outputs))
        x = rows[-1][inst.outputs.index("x_meas")]
    return rows


def controller_run(inst: Instance) -> list[list[float]]:
    """The ASMC on a measured position lagging the sinusoid: all outputs per step."""
    rows = []
    for i in range(STEPS):
        t = i * DT
        w = math.pi / 2.0
        inst.set({"x_ref": x_d(t), "dx_ref": 0.025 * w * math.cos(w * t),
                  "ddx_ref": -0.025 * w * w * math.sin(w * t),
                  "dddx_ref": -0.025 * w ** 3 * math.cos(w * t),
                  "x_meas": x_d(t - 0.01), "v_meas": 0.025 * w * math.cos(w * (t - 0.01)),
                  "a_meas": 0.0, "p1_meas": 1e6, "p2_meas": 1.5e6})
        inst.fmu.doStep(t, DT)
        rows.append(inst.get(inst.outputs))
    return rows


CASES = [("plant_fmu_path", "EhssPlant", plant_run),
         ("controller_fmu_path", "EhssController", controller_run)]


@pytest.mark.parametrize(("fixture", "ident", "run"), CASES)
def test_fast_path_equals_pythonfmu_path(fixture, ident, run, request, tmp_path) -> None:
    """Same outputs bit for bit with and without the fast exchange, before and after
    fmi2Reset; the shim attaches at instantiation and again at reset, pythonfmu's own
    library never does."""
    fmu = request.getfixturevalue(fixture)
    unzipped = Path(extract(str(fmu), str(tmp_path / "x")))
    fast = Instance(fmu, ident, unzipped)
    plain = Instance(fmu, f"{ident}_pythonfmu", unzipped)
    try:
        assert fast.attached() == 1 and plain.attached() == 0
        first = run(fast)
        assert first == run(plain)
        assert len({tuple(row) for row in first}) > STEPS // 2  # the outputs do move
        fast.fmu.reset()
        plain.fmu.reset()
        fast.start()  # (pythonfmu delivers the messages of the new object's constructor)
        plain.start()
        assert fast.attached() == 2 and plain.attached() == 0
        assert run(fast) == run(plain) == first
    finally:
        fast.close()
        plain.close()


def test_fast_path_set_get_and_mixed_references(plant_fmu_path: Path, tmp_path: Path) -> None:
    """A set input reads back at once; a get mixing a parameter with outputs (outside the
    table: pythonfmu serves it) returns the same values as separate gets."""
    inst = Instance(plant_fmu_path, "EhssPlant", Path(extract(str(plant_fmu_path),
                                                            str(tmp_path / "x"))))
    try:
        assert inst.attached() == 1
        inst.set({"u": 1.25, "F_ext": -3.0})
        assert inst.get(["F_ext", "u"]) == [-3.0, 1.25]
        inst.fmu.doStep(0.0, DT)
        outputs = inst.get(["x", "p1"])
        assert inst.get(["x", "m", "p1"]) == [outputs[0], 4.0, outputs[1]]
    finally:
        inst.close()


def test_fast_path_reports_an_error_with_its_message(plant_fmu_path: Path,
                                                     tmp_path: Path) -> None:
    """A NaN input: fmi2DoStep returns fmi2Error through the fast path, and the slave's
    message reaches the host's logger in the same call."""
    inst = Instance(plant_fmu_path, "EhssPlant", Path(extract(str(plant_fmu_path),
                                                            str(tmp_path / "x"))))
    try:
        assert inst.attached() == 1
        inst.set({"u": float("nan")})
        status = inst.fmu.dll.fmi2DoStep(inst.fmu.component, 0.0, DT, 1)
        assert status == 3  # fmi2Error
        assert any(level == 3 and "non-finite u" in text for level, text in inst.messages)
    finally:
        inst.close(terminate=False)
