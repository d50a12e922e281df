"""FMI 2.0 call sequences, and a driver that runs one of them on one FMU in its own process.

The sequences are data: a list of operations on one instance (``OPERATIONS`` says what
each does) and what must come of it. An *illegal* sequence (:data:`ILLEGAL`) must succeed
up to its last call, which must return fmi2Error and log a line containing the expected
text; a *legal* one (:data:`LEGAL`) must succeed in every call. The one exception in both
is ``bad_step``, a refused step that puts the instance into the error state
(:func:`expected_status`). Sequences name variables by
role (``input``, ``parameter``, ``output``: the first Real of that causality in the model
description, a fixed parameter), so one list serves every FMU; a sequence that needs a role
an FMU does not have (the source FMU has no input and no parameter) does not apply to it
(:func:`applies`).

Run as a program, it drives one FMU through the named sequences in a fresh process, each
on a new instance, and prints the outcome of each as one JSON line as soon as it is known;
then it returns from ``main``: the interpreter exits normally, so a crash in any call or at
process exit (pythonfmu's teardown) shows as an exit status that is not 0::

    python tests/support/fmi_sequences.py UNZIPPED_FMU_DIR SEQUENCE [SEQUENCE ...]
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

#: Communication step of every sequence, s (the controller's default Ts).
H = 1e-3
FMI2_OK, FMI2_ERROR = 0, 3

#: What each operation does (arguments after the name).
OPERATIONS = {
    "setup": "fmi2SetupExperiment(start 0, no stop time)",
    "setup_stop": "fmi2SetupExperiment(start 0, stop time 2 H)",
    "enter": "fmi2EnterInitializationMode",
    "exit": "fmi2ExitInitializationMode",
    "step": "fmi2DoStep(t, h)",
    "bad_step": "fmi2DoStep(t, -H): must give fmi2Error (the instance is then in error)",
    "terminate": "fmi2Terminate",
    "reset": "fmi2Reset",
    "set": "fmi2SetReal of the variable of a role to a value",
    "get": "fmi2GetReal of the variable of a role (recorded)",
    "get_vr": "fmi2GetReal of a value reference",
    "save": "fmi2GetFMUstate into slot 0",
    "restore": "fmi2SetFMUstate from slot 0",
    "release": "fmi2FreeFMUstate of slot 0",
    "serialize": "serialize slot 0 and de-serialize it into slot 0",
    "deserialize_altered": "serialize slot 0, change byte i (from the end if negative) and "
                           "de-serialize that into a new state",
}

_INIT = [("setup",), ("enter",), ("exit",)]
_RUN = [*_INIT, ("step", 0.0, H), ("step", H, H)]


@dataclass(frozen=True)
class Sequence:
    """Operations on one instance after fmi2Instantiate (``free``: fmi2FreeInstance at the
    end) and, for an illegal one, the text the refusal logs."""

    ops: tuple[tuple, ...]
    refusal: str | None = None
    free: bool = True

    def roles(self) -> set[str]:
        """The variable roles the sequence uses."""
        return {op[1] for op in self.ops if op[0] in ("set", "get")}


#: Illegal sequences: the last call gives fmi2Error with a log line containing ``refusal``.
ILLEGAL: dict[str, Sequence] = {
    "step_before_initialisation": Sequence((("setup",), ("step", 0.0, H)),
                                           "fmi2DoStep: illegal call sequence in state "
                                           "Instantiated"),
    "step_in_initialisation_mode": Sequence((("setup",), ("enter",), ("step", 0.0, H)),
                                            "fmi2DoStep: illegal call sequence in state "
                                            "InitializationMode"),
    "step_after_terminate": Sequence((*_RUN, ("terminate",), ("step", 2 * H, H)),
                                     "fmi2DoStep: illegal call sequence in state Terminated"),
    "exit_initialisation_twice": Sequence((*_INIT, ("exit",)),
                                          "fmi2ExitInitializationMode: illegal call "
                                          "sequence in state StepComplete"),
    "enter_initialisation_twice": Sequence((("setup",), ("enter",), ("enter",)),
                                           "fmi2EnterInitializationMode: illegal call "
                                           "sequence in state InitializationMode"),
    "setup_in_step_mode": Sequence((*_INIT, ("setup",)),
                                   "fmi2SetupExperiment: illegal call sequence in state "
                                   "StepComplete"),
    "terminate_twice": Sequence((*_RUN, ("terminate",), ("terminate",)),
                                "fmi2Terminate: illegal call sequence in state Terminated"),
    "get_before_initialisation": Sequence((("get", "output"),),
                                          "fmi2GetReal: illegal call sequence in state "
                                          "Instantiated"),
    "fixed_parameter_set_in_step_mode": Sequence((*_INIT, ("set", "parameter", 1.0)),
                                                 "cannot be set in state StepComplete"),
    "output_set": Sequence((("set", "output", 1.0),), "cannot be set in state Instantiated"),
    "output_set_in_step_mode": Sequence((*_INIT, ("set", "output", 1.0)),
                                        "cannot be set in state StepComplete"),
    "unknown_value_reference": Sequence((*_INIT, ("get_vr", 9999)),
                                        "no Real variable has value reference 9999"),
    "zero_step_size": Sequence((*_INIT, ("step", 0.0, 0.0)),
                               "communicationStepSize must be finite and > 0, got 0"),
    "negative_step_size": Sequence((*_INIT, ("step", 0.0, -H)),
                                   "communicationStepSize must be finite and > 0, got -0.001"),
    "gap_in_communication_points": Sequence((*_INIT, ("step", 0.0, H), ("step", 3 * H, H)),
                                            "does not continue the last communication "
                                            "point 0.001 s (a gap)"),
    "overlap_in_communication_points": Sequence((*_INIT, ("step", 0.0, H), ("step", 0.0, H)),
                                                "(an overlap)"),
    "first_step_not_at_start_time": Sequence((*_INIT, ("step", H, H)), "(a gap)"),
    "step_beyond_stop_time": Sequence((("setup_stop",), ("enter",), ("exit",),
                                       ("step", 0.0, H), ("step", H, H), ("step", 2 * H, H)),
                                      "ends after the stop time 0.002 s"),
    "step_after_an_error": Sequence((*_INIT, ("bad_step", 0.0), ("step", 0.0, H)),
                                    "fmi2DoStep: illegal call sequence in state Error"),
    "terminate_after_an_error": Sequence((*_INIT, ("bad_step", 0.0), ("terminate",)),
                                         "fmi2Terminate: illegal call sequence in state "
                                         "Error"),
    # bytes the FMU did not serialize are no state: the head (the FMI state, the clock)
    # or the model's data changed, each refused before anything is restored
    "deserialize_an_altered_head": Sequence((*_INIT, ("step", 0.0, H), ("save",),
                                             ("deserialize_altered", 24)),
                                            "fmi2DeSerializeFMUstate: not a"),
    "deserialize_altered_data": Sequence((*_INIT, ("step", 0.0, H), ("save",),
                                          ("deserialize_altered", -9)),
                                         "fmi2DeSerializeFMUstate: not a"),
    "set_after_an_error": Sequence((*_INIT, ("bad_step", 0.0), ("set", "input", 0.0)),
                                   "fmi2SetReal: illegal call sequence in state Error"),
}

#: Legal sequences: every call succeeds, and so does the process exit.
LEGAL: dict[str, Sequence] = {
    "instantiate_then_free": Sequence(()),
    "full_run": Sequence((*_RUN, ("get", "output"), ("terminate",))),
    "free_without_terminate": Sequence(_RUN),
    "free_in_initialisation_mode": Sequence((("setup",), ("enter",))),
    "free_after_an_error": Sequence((*_INIT, ("bad_step", 0.0))),
    "reset_when_instantiated": Sequence((("reset",), *_RUN)),
    "reset_in_initialisation_mode": Sequence((("setup",), ("enter",), ("reset",), *_RUN)),
    "reset_in_step_mode": Sequence((*_RUN, ("reset",), *_RUN)),
    "reset_when_terminated": Sequence((*_RUN, ("terminate",), ("reset",), *_RUN)),
    "reset_after_an_error": Sequence((*_INIT, ("bad_step", 0.0), ("reset",), *_RUN)),
    "inputs_and_parameters_set_when_allowed": Sequence((
        ("set", "parameter", None), ("setup",), ("set", "parameter", None), ("enter",),
        ("set", "input", 0.0), ("exit",), ("set", "input", 0.0), ("step", 0.0, H))),
    # a saved state carries the FMI state and the clock: restored, the instance continues
    # from the saved communication point, also after an error or a terminate
    "state_saved_and_restored": Sequence((
        *_INIT, ("step", 0.0, H), ("save",), ("get", "output"), ("step", H, H),
        ("step", 2 * H, H), ("restore",), ("get", "output"), ("step", H, H),
        ("release",))),
    "state_restored_after_an_error": Sequence((
        *_INIT, ("step", 0.0, H), ("save",), ("bad_step", H), ("restore",), ("step", H, H),
        ("release",))),
    "state_restored_after_terminate": Sequence((
        *_INIT, ("step", 0.0, H), ("save",), ("terminate",), ("restore",), ("step", H, H),
        ("release",))),
    "state_serialized_round_trip": Sequence((
        *_INIT, ("step", 0.0, H), ("save",), ("serialize",), ("step", H, H),
        ("restore",), ("step", H, H), ("release",))),
    "state_saved_before_initialisation": Sequence((
        ("save",), *_RUN, ("restore",), *_RUN, ("release",))),
}


def expected_status(op: str) -> int:
    """The status a call of a sequence must return (before an illegal one's last call)."""
    return FMI2_ERROR if op == "bad_step" else FMI2_OK


def applies(sequence: Sequence, roles: set[str]) -> bool:
    """Does ``sequence`` apply to an FMU whose variables have these ``roles``?"""
    return sequence.roles() <= roles


def roles_of(model_description: object) -> dict[str, object]:
    """The variable of each role in an fmpy model description: the first Real input, fixed
    parameter and output."""
    found: dict[str, object] = {}
    for var in model_description.modelVariables:
        if var.type != "Real":
            continue
        role = {"input": "input", "output": "output"}.get(var.causality)
        if var.causality == "parameter" and var.variability == "fixed":
            role = "parameter"
        if role is not None and role not in found:
            found[role] = var
    return found


def run(unzipped: Path, sequence: Sequence) -> dict:
    """Drive a fresh instance of the FMU unzipped at ``unzipped`` through ``sequence``.

    Returns {"statuses": [[operation, status], ...], "log": [[status, text], ...],
    "values": [...]}: every call's fmi2Status (fmpy raises above fmi2Warning: the status
    is taken from the exception) and every message the instance logged.
    """
    from fmpy import read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    from orchestration.master.fmi import logging_callbacks, release

    md = read_model_description(str(unzipped / "modelDescription.xml"))
    roles = roles_of(md)
    log: list[list] = []
    callbacks, key = logging_callbacks(lambda status, text: log.append([status, text]))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipped),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="seq")
    fmu.instantiate(callbacks=callbacks, loggingOn=True)
    slots: list = [None]
    statuses: list[list] = []
    values: list[float] = []

    def call(op: tuple) -> None:
        name = op[0]
        if name in ("setup", "setup_stop"):
            fmu.setupExperiment(startTime=0.0, stopTime=2 * H if name == "setup_stop" else None)
        elif name == "enter":
            fmu.enterInitializationMode()
        elif name == "exit":
            fmu.exitInitializationMode()
        elif name == "step":
            fmu.doStep(currentCommunicationPoint=op[1], communicationStepSize=op[2])
        elif name == "bad_step":
            fmu.doStep(currentCommunicationPoint=op[1], communicationStepSize=-H)
        elif name == "terminate":
            fmu.terminate()
        elif name == "reset":
            fmu.reset()
        elif name == "set":
            var = roles[op[1]]
            value = float(var.start) if op[2] is None else op[2]
            fmu.setReal([var.valueReference], [value])
        elif name == "get":
            values.extend(fmu.getReal([roles[op[1]].valueReference]))
        elif name == "get_vr":
            values.extend(fmu.getReal([op[1]]))
        elif name == "save":
            slots[0] = fmu.getFMUstate()
        elif name == "restore":
            fmu.setFMUstate(slots[0])
        elif name == "release":
            fmu.freeFMUstate(slots[0])
            slots[0] = None
        elif name == "deserialize_altered":
            data = bytearray(fmu.serializeFMUstate(slots[0]))
            data[op[1]] ^= 0x5A
            fmu.deSerializeFMUstate(bytes(data))
        elif name == "serialize":
            data = fmu.serializeFMUstate(slots[0])
            fmu.freeFMUstate(slots[0])
            slots[0] = fmu.deSerializeFMUstate(data)
        else:
            raise ValueError(f"unknown operation {name!r}")

    for op in sequence.ops:
        try:
            call(op)
            status = FMI2_OK
        except FMICallException as exc:
            status = exc.status
        statuses.append([op[0], status])
    if sequence.free:
        fmu.freeInstance()
    release(key)
    return {"statuses": statuses, "log": log, "values": values}


def main(argv: list[str]) -> int:
    """``UNZIPPED_FMU_DIR SEQUENCE ...``: run each, print {"sequence": name, **outcome} as
    one JSON line."""
    unzipped = Path(argv[0])
    for name in argv[1:]:
        sequence = ILLEGAL.get(name) or LEGAL[name]
        print(json.dumps({"sequence": name, **run(unzipped, sequence)}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
