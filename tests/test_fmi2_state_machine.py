"""The FMI 2.0 call sequence of every FMU of the project (fmu_common/c/fmi2_states.h: one
mask per function, one settable mask per variable, the doStep argument checks), for
Co-Simulation and, on the native plant and its vendor variant, for Model Exchange (event
mode, continuous-time mode), enforced by
the native FMUs' API (fmu_common/c/fmi2_functions.c) and by the status shim of the
pythonfmu FMUs (fmu_common/c/pythonfmu_shim.c).

Every FMU of :data:`FMUS` goes through one list of illegal sequences (each must end in
fmi2Error with the reason in the log, naming the instance, the call and the state) and
through every legal sequence that matters (each call must succeed). The sequences
(tests/support/fmi_sequences.py) run in subprocesses, one per FMU and kind, so that a crash
during a call or at process exit is a test failure (exit status), not a dead pytest. The
plant-specific cases below (a model error, the state after it) run in process on the
native plant.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from collections.abc import Callable
from functools import cache
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from orchestration.master.fmi import logging_callbacks, release
from plant_fmu.build import build_native_fmu
from plant_fmu.build import table as plant_table
from support import fmi_sequences as seq

FMI2_ERROR = 3
DRIVER = Path(seq.__file__)
ALL_ROLES = frozenset({"input", "parameter", "output"})
ME_ROLES = ALL_ROLES | {"model_exchange"}  # also offers Model Exchange


def _source_fmu(dest: Path) -> Path:
    from orchestration.apps.ssp.source_fmu import build_source_fmu
    from orchestration.apps.ssp.source_table import SignalTable

    t = [k * seq.H for k in range(11)]
    table = SignalTable(0.0, seq.H, {"x_ref": [0.035 + 0.01 * s for s in t],
                                     "F_ext": [50.0 * math.sin(s) for s in t]},
                        units={"x_ref": "m", "F_ext": "N"})
    return build_source_fmu(table, dest)


def _fmus() -> dict[str, tuple[Callable[[Path], Path], frozenset[str]]]:
    """Every FMU of the project: {key: (builder into a directory, variable roles)}."""
    from controller_fmu import build as controller
    from orchestration.apps.ssp.source_fmu.native import build_native_source_fmu
    from plant_fmu import build as plant

    fmus = {
        "native_plant": (plant.build_native_fmu, ME_ROLES),
        "vendor_plant": (lambda d: plant.build_native_fmu(d, vendor=True), ME_ROLES),
        "pythonfmu_plant": (plant.build_fmu, ALL_ROLES),
        "pythonfmu_controller": (controller.build_fmu, ALL_ROLES),
        "source": (_source_fmu, frozenset({"output"})),
        "native_controller": (controller.build_native_fmu, ALL_ROLES),
        "native_source": (build_native_source_fmu, frozenset({"output"})),
    }
    return fmus


FMUS = _fmus()
CASES = {kind: [(key, name) for key, (_build, roles) in FMUS.items()
                for name, sequence in sequences.items() if seq.applies(sequence, roles)]
         for kind, sequences in (("illegal", seq.ILLEGAL), ("legal", seq.LEGAL))}


@cache
def _unzipped(key: str, root: str) -> Path:
    fmu = FMUS[key][0](Path(root) / key)
    return Path(extract(str(fmu), str(Path(root) / f"{key}_unzipped")))


@cache
def _outcomes(key: str, kind: str, root: str) -> tuple[dict[str, dict], int, str]:
    """Run every applicable sequence of ``kind`` on FMU ``key`` in one subprocess:
    ({sequence: outcome}, exit status, stderr)."""
    names = [name for k, name in CASES[kind] if k == key]
    done = subprocess.run([sys.executable, str(DRIVER), str(_unzipped(key, root)), *names],
                          capture_output=True, text=True, timeout=600, check=False)
    outcomes = {}
    for line in done.stdout.splitlines():
        if line.startswith("{"):
            outcome = json.loads(line)
            outcomes[outcome.pop("sequence")] = outcome
    return outcomes, done.returncode, done.stderr[-3000:]


@pytest.fixture(scope="module")
def sequence_root(tmp_path_factory: pytest.TempPathFactory) -> str:
    return str(tmp_path_factory.mktemp("sequences"))


def _outcome(key: str, kind: str, name: str, root: str) -> dict:
    outcomes, returncode, stderr = _outcomes(key, kind, root)
    assert returncode == 0, (f"{key}: the process running the {kind} sequences exited with "
                             f"{returncode} (in or after {name!r}?):\n{stderr}")
    assert name in outcomes, f"{key}: no outcome of {name!r}:\n{stderr}"
    return outcomes[name]


@pytest.mark.integration
@pytest.mark.parametrize(("key", "name"), CASES["illegal"])
def test_illegal_sequence_is_refused(key: str, name: str, sequence_root: str) -> None:
    outcome = _outcome(key, "illegal", name, sequence_root)
    *before, (last, status) = outcome["statuses"]
    assert all(s == seq.expected_status(op) for op, s in before), outcome
    assert (last, status) == (seq.ILLEGAL[name].ops[-1][0], FMI2_ERROR), outcome
    refusal = seq.ILLEGAL[name].refusal
    lines = [text for s, text in outcome["log"] if s == FMI2_ERROR and refusal in text]
    assert lines, outcome["log"]
    assert "'seq'" in lines[0], lines  # the instance name


@pytest.mark.integration
@pytest.mark.parametrize(("key", "name"), CASES["legal"])
def test_legal_sequence_succeeds(key: str, name: str, sequence_root: str) -> None:
    outcome = _outcome(key, "legal", name, sequence_root)
    assert all(s == seq.expected_status(op) for op, s in outcome["statuses"]), outcome
    if name == "state_saved_and_restored":  # the restored state gives the saved outputs
        assert outcome["values"][0] == outcome["values"][1]
    values = outcome["values"]
    if name == "me_state_saved_and_restored":  # the input set after saving is undone
        saved, changed, restored = values[-18:-12], values[-12:-6], values[-6:]
        assert restored == saved and changed != saved, values
    if name == "me_time_events_reported":  # from t = 0 the spring's switch-off is next
        assert values == [plant_table()["t_spring_off"].start], values
    if name == "me_directional_derivatives":  # d(dx/dt)/dx = 0, d(dv/dt)/dx = -k/m - ...
        assert values[-12] == 0.0 and values[-12:-6] == values[-6:], values



@pytest.fixture(scope="module")
def native(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    fmu = build_native_fmu(tmp_path_factory.mktemp("native"))
    return fmu, extract(str(fmu), str(tmp_path_factory.mktemp("unzipped")))


class Instance:
    """One native plant instance; ``messages`` collects the log."""

    def __init__(self, native: tuple[Path, str]) -> None:
        md = read_model_description(str(native[0]))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.callbacks, self._key = logging_callbacks(
            lambda status, text: self.messages.append((status, text)))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=native[1],
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName="sequence")
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)

    def initialise(self) -> None:
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def refused(self, call: Callable[[], object], reason: str) -> None:
        """``call`` returns fmi2Error and logs ``reason``."""
        self.messages.clear()
        with pytest.raises(FMICallException) as exc:
            call()
        assert exc.value.status == FMI2_ERROR
        assert any(status == FMI2_ERROR and reason in text for status, text in self.messages), \
            self.messages

    def close(self) -> None:
        self.fmu.freeInstance()
        release(self._key)


def test_after_an_error_only_getters_reset_and_free(native) -> None:
    inst = Instance(native)
    inst.initialise()
    inst.fmu.setReal([inst.vr["u"]], [float("nan")])
    inst.refused(lambda: inst.fmu.doStep(0.0, 1e-3), "non-finite u = nan at t = 0.0 s")
    inst.refused(lambda: inst.fmu.doStep(0.0, 1e-3), "fmi2DoStep: illegal call sequence")
    inst.refused(inst.fmu.terminate, "fmi2Terminate: illegal call sequence")
    assert inst.fmu.getReal([inst.vr["x"]]) == [0.035]  # the state before the failed step
    inst.fmu.reset()
    inst.initialise()
    inst.fmu.doStep(0.0, 1e-3)
    inst.close()


def test_unknown_value_references_and_types(native) -> None:
    inst = Instance(native)
    inst.initialise()
    inst.refused(lambda: inst.fmu.getReal([999]), "no Real variable has value reference 999")
    inst.fmu.reset()
    inst.initialise()
    inst.refused(lambda: inst.fmu.getInteger([inst.vr["x"]]), "no Integer variable")
    inst.close()
