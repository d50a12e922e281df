"""The FMI 3.0 call sequence of the native FMUs' FMI 3.0 twins (fmu_common/c/fmi3_states.h:
one mask per function; fmu_common/c/fmi3_functions.c), held against the same illegal and
legal sequences as the FMI 2.0 FMUs (tests/support/fmi_sequences.py), in FMI 3.0's calls
and words, and against what only FMI 3.0 has (event mode, early return, the independent
variable, nValues, the functions of other interface types).

Every refusal must be fmi3Error with the reason in the log, naming the instance. The twins
are C throughout, so the sequences run in this process (one fresh instance each).
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Callable
from functools import cache
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException

from fmu_common.fmi3 import TIME_VALUE_REFERENCE
from orchestration.master.fmi import fmi3_logging_callback, release
from orchestration.master.fmi3 import Fmi3Slave
from support import fmi_sequences as seq

FMI3_OK, FMI3_ERROR = 0, 3
H = seq.H
ALL_ROLES = frozenset({"input", "parameter", "output"})

#: The FMI 2.0 words of a refusal -> FMI 3.0's (function names, state names, type names).
WORDS = (("fmi2DoStep", "fmi3DoStep"), ("fmi2ExitInitializationMode",
                                         "fmi3ExitInitializationMode"),
         ("fmi2EnterInitializationMode", "fmi3EnterInitializationMode"),
         ("fmi2Terminate", "fmi3Terminate"), ("fmi2GetReal", "fmi3GetFloat64"),
         ("fmi2SetReal", "fmi3SetFloat64"), ("fmi2DeSerializeFMUstate",
                                             "fmi3DeserializeFMUState"),
         ("StepComplete", "StepMode"), ("no Real variable", "no Float64 variable"))
#: FMI 2.0 sequences without an FMI 3.0 counterpart: fmi2SetupExperiment is no call of
#: FMI 3.0 (its times are arguments of fmi3EnterInitializationMode).
NOT_IN_FMI3 = {"setup_in_step_mode"}


def fmi3_words(text: str) -> str:
    """An FMI 2.0 refusal text in FMI 3.0's words."""
    for old, new in WORDS:
        text = text.replace(old, new)
    return text


def _twins() -> dict[str, tuple[Callable[[Path], Path], frozenset[str]]]:
    from controller_fmu.build import build_native_fmu3 as controller
    from orchestration.apps.ssp.source_fmu.native import build_native_source_fmu3
    from plant_fmu.build import build_native_fmu3 as plant

    return {"plant3": (plant, ALL_ROLES), "controller3": (controller, ALL_ROLES),
            "source3": (build_native_source_fmu3, frozenset({"output"}))}


TWINS = _twins()
CASES = {kind: [(key, name) for key, (_build, roles) in TWINS.items()
                for name, sequence in sequences.items()
                if seq.applies(sequence, roles) and name not in NOT_IN_FMI3]
         for kind, sequences in (("illegal", seq.ILLEGAL), ("legal", seq.LEGAL))}


@pytest.fixture(scope="module")
def root(tmp_path_factory: pytest.TempPathFactory) -> str:
    return str(tmp_path_factory.mktemp("fmi3"))


@cache
def _unzipped(key: str, root: str) -> Path:
    fmu = TWINS[key][0](Path(root) / key)
    return Path(extract(str(fmu), str(Path(root) / f"{key}_unzipped")))


class Twin:
    """One fresh instance of an unzipped FMI 3.0 twin; ``log`` collects its messages."""

    def __init__(self, unzipped: Path, **instantiate: bool) -> None:
        md = read_model_description(str(unzipped / "modelDescription.xml"))
        self.md = md
        self.roles = seq.roles_of(md, "Float64")
        self.log: list[tuple[int, str]] = []
        self.callback, self.key = fmi3_logging_callback(
            lambda status, text: self.log.append((status, text)))
        self.slave = Fmi3Slave(md.guid, str(unzipped), md.coSimulation.modelIdentifier, "seq")
        self.fmu = self.slave._fmu
        self.slots: list = [None]
        self.values: list[float] = []
        self.stop: float | None = None

    def instantiate(self, event_mode: bool = False, early_return: bool = False) -> int | None:
        from fmpy.fmi3 import fmi3IntermediateUpdateCallback, fmi3ValueReference

        resources = str(Path(self.fmu.unzipDirectory) / "resources") + "/"
        handle = self.fmu.fmi3InstantiateCoSimulation(
            b"seq", self.md.guid.encode(), resources.encode(), False, True, event_mode,
            early_return, (fmi3ValueReference * 0)(), 0, ctypes.c_void_p(self.key),
            self.callback, fmi3IntermediateUpdateCallback())
        self.fmu.component = handle
        return handle

    def step(self, t: float, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def call(self, op: tuple) -> None:
        """One operation of tests/support/fmi_sequences.py in FMI 3.0 calls."""
        name, fmu = op[0], self.fmu
        if name in ("setup", "setup_stop"):
            self.stop = 2 * H if name == "setup_stop" else None
        elif name == "enter":
            fmu.enterInitializationMode(startTime=0.0, stopTime=self.stop)
        elif name == "exit":
            fmu.exitInitializationMode()
        elif name == "step":
            self.step(op[1], op[2])
        elif name == "bad_step":
            self.step(op[1], -H)
        elif name == "terminate":
            fmu.terminate()
        elif name == "reset":
            fmu.reset()
        elif name == "set":
            var = self.roles[op[1]]
            fmu.setFloat64([var.valueReference], [float(var.start) if op[2] is None else op[2]])
        elif name == "get":
            self.values.extend(fmu.getFloat64([self.roles[op[1]].valueReference]))
        elif name == "get_vr":
            self.values.extend(fmu.getFloat64([op[1]]))
        elif name == "save":
            self.slots[0] = fmu.getFMUState()
        elif name == "restore":
            fmu.setFMUState(self.slots[0])
        elif name == "release":
            fmu.freeFMUState(self.slots[0])
            self.slots[0] = None
        elif name == "deserialize_altered":
            data = bytearray(fmu.serializeFMUState(self.slots[0]))
            data[op[1]] ^= 0x5A
            fmu.deserializeFMUState(bytes(data))
        elif name == "serialize":
            data = fmu.serializeFMUState(self.slots[0])
            fmu.freeFMUState(self.slots[0])
            self.slots[0] = fmu.deserializeFMUState(data)
        else:
            raise ValueError(f"unknown operation {name!r}")

    def run(self, ops: tuple[tuple, ...]) -> list[tuple[str, int]]:
        statuses = []
        for op in ops:
            try:
                self.call(op)
                status = FMI3_OK
            except FMICallException as exc:
                status = exc.status
            statuses.append((op[0], status))
        return statuses

    def refused(self, call: Callable[[], object], reason: str) -> None:
        """``call`` returns fmi3Error and logs ``reason`` (with the instance name)."""
        self.log.clear()
        with pytest.raises(FMICallException) as exc:
            call()
        assert exc.value.status == FMI3_ERROR
        assert any(s == FMI3_ERROR and reason in t and "'seq'" in t for s, t in self.log), \
            self.log

    def close(self) -> None:
        self.fmu.freeInstance()
        release(self.key)


def _twin(key: str, root: str) -> Twin:
    twin = Twin(_unzipped(key, root))
    assert twin.instantiate(), twin.log
    return twin


@pytest.mark.integration
@pytest.mark.parametrize(("key", "name"), CASES["illegal"])
def test_illegal_sequence_is_refused(key: str, name: str, root: str) -> None:
    twin = _twin(key, root)
    sequence = seq.ILLEGAL[name]
    *before, (last, status) = twin.run(sequence.ops)
    assert all(s == seq.expected_status(op) for op, s in before), before
    assert (last, status) == (sequence.ops[-1][0], FMI3_ERROR)
    refusal = fmi3_words(sequence.refusal)
    assert any(s == FMI3_ERROR and refusal in t and "'seq'" in t for s, t in twin.log), \
        (refusal, twin.log)
    twin.close()


@pytest.mark.integration
@pytest.mark.parametrize(("key", "name"), CASES["legal"])
def test_legal_sequence_succeeds(key: str, name: str, root: str) -> None:
    twin = _twin(key, root)
    statuses = twin.run(seq.LEGAL[name].ops)
    assert all(s == seq.expected_status(op) for op, s in statuses), (statuses, twin.log)
    if name == "state_saved_and_restored":  # the restored state gives the saved outputs
        assert twin.values[0] == twin.values[1]
    twin.close()


@pytest.mark.integration
@pytest.mark.parametrize(("event_mode", "early_return", "reason"), [
    (True, False, "event mode is not supported"),
    (False, True, "early return is not supported")])
def test_instantiation_refuses_what_the_fmu_does_not_offer(event_mode: bool,
                                                           early_return: bool, reason: str,
                                                           root: str) -> None:
    twin = Twin(_unzipped("plant3", root))
    assert not twin.instantiate(event_mode, early_return)
    assert any(s == FMI3_ERROR and "fmi3InstantiateCoSimulation" in t and reason in t
               for s, t in twin.log), twin.log
    release(twin.key)


@pytest.mark.integration
def test_instantiation_refuses_another_token(root: str) -> None:
    twin = Twin(_unzipped("controller3", root))
    twin.md.guid = "{00000000-0000-0000-0000-000000000000}"
    assert not twin.instantiate()
    assert any("instantiationToken mismatch" in t for _s, t in twin.log), twin.log
    release(twin.key)


@pytest.mark.integration
@pytest.mark.parametrize("key", sorted(TWINS))
def test_calls_of_modes_and_interfaces_the_fmu_never_enters(key: str, root: str) -> None:
    """Event Mode, Configuration Mode, Model Exchange and clocks: refused in every state the
    instance reaches, with the state named."""
    twin = _twin(key, root)
    fmu = twin.fmu
    twin.refused(lambda: fmu.fmi3EnterStepMode(fmu.component),
                 "fmi3EnterStepMode: illegal call sequence in state Instantiated")
    fmu.reset()
    twin.run((("enter",), ("exit",)))
    twin.refused(lambda: fmu.fmi3EnterEventMode(fmu.component),
                 "fmi3EnterEventMode: illegal call sequence in state StepMode")
    fmu.reset()
    twin.run((("enter",), ("exit",)))
    twin.refused(lambda: fmu.fmi3SetTime(fmu.component, 0.0),
                 "fmi3SetTime: illegal call sequence in state StepMode")
    fmu.reset()
    twin.refused(lambda: fmu.fmi3EnterConfigurationMode(fmu.component),
                 "fmi3EnterConfigurationMode: no structural parameters")
    fmu.reset()
    twin.run((("enter",), ("exit",)))
    twin.refused(lambda: fmu.getFloat32([0]), "fmi3GetFloat32: no variable of this type")
    twin.close()


@pytest.mark.integration
def test_independent_variable_and_scalar_counts(root: str) -> None:
    twin = _twin("plant3", root)
    fmu = twin.fmu
    twin.run((("enter",), ("exit",), ("step", 0.0, H), ("step", H, H)))
    assert fmu.getFloat64([TIME_VALUE_REFERENCE]) == [2 * H]
    twin.refused(lambda: fmu.setFloat64([TIME_VALUE_REFERENCE], [0.0]),
                 "time, the independent variable, cannot be set")
    fmu.reset()
    twin.run((("enter",), ("exit",)))
    twin.refused(lambda: fmu.getFloat64([twin.roles["output"].valueReference], nValues=2),
                 "nValues = 2 must equal nValueReferences = 1")
    twin.close()


@pytest.mark.integration
def test_do_step_reports_no_event_and_the_time_reached(root: str) -> None:
    from fmpy.fmi3 import fmi3Boolean, fmi3Float64

    twin = _twin("plant3", root)
    twin.run((("enter",), ("exit",)))
    flags = [fmi3Boolean(True) for _ in range(3)]
    last = fmi3Float64(math.nan)
    status = twin.fmu.fmi3DoStep(twin.fmu.component, 0.0, H, fmi3Boolean(True),
                                 *(ctypes.byref(f) for f in flags), ctypes.byref(last))
    assert status == FMI3_OK
    assert [f.value for f in flags] == [False, False, False]
    assert last.value == H
    twin.close()
