"""FMI 2.0 call sequences, and a driver that runs one of them on one FMU in its own process.

The sequences are data: a list of operations on one instance (``OPERATIONS`` says what
each does) and what must come of it. An *illegal* sequence (:data:`ILLEGAL`) must succeed
up to its last call, which must return fmi2Error and log a line containing the expected
text; a *legal* one (:data:`LEGAL`) must succeed in every call. The one exception in both
are ``bad_step``, a refused step, and ``bad_set_states``, states of the wrong length,
each of which puts the instance into the error state (:func:`expected_status`). A sequence
of ``interface`` "me" runs on a Model Exchange instance and applies only to an FMU that
offers it (role ``model_exchange``). Sequences name variables by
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
    # Model Exchange (sequences with interface "me", on an instance of fmi2ModelExchange)
    "enter_event": "fmi2EnterEventMode",
    "new_discrete": "fmi2NewDiscreteStates",
    "enter_ct": "fmi2EnterContinuousTimeMode",
    "completed": "fmi2CompletedIntegratorStep",
    "set_time": "fmi2SetTime(t)",
    "get_states": "fmi2GetContinuousStates (recorded)",
    "set_states": "fmi2SetContinuousStates of the last states read",
    "bad_set_states": "fmi2SetContinuousStates of 3 states: must give fmi2Error",
    "get_derivatives": "fmi2GetDerivatives (recorded)",
    "get_indicators": "fmi2GetEventIndicators",
    "get_nominals": "fmi2GetNominalsOfContinuousStates",
    "directional": "fmi2GetDirectionalDerivative of every derivative by the first state",
}

_INIT = [("setup",), ("enter",), ("exit",)]
_RUN = [*_INIT, ("step", 0.0, H), ("step", H, H)]
#: Model Exchange: initialised (event mode), then in continuous-time mode, then one
#: integrator step taken and the event it ends with handled.
_ME_CT = [*_INIT, ("new_discrete",), ("enter_ct",)]
_ME_RUN = [*_ME_CT, ("get_states",), ("set_time", H), ("set_states",), ("get_derivatives",),
           ("get_indicators",), ("completed",), ("enter_event",), ("new_discrete",),
           ("enter_ct",)]


@dataclass(frozen=True)
class Sequence:
    """Operations on one instance after fmi2Instantiate (``free``: fmi2FreeInstance at the
    end) and, for an illegal one, the text the refusal logs."""

    ops: tuple[tuple, ...]
    refusal: str | None = None
    free: bool = True
    interface: str = "cs"  # "me": on an instance of fmi2ModelExchange

    def roles(self) -> set[str]:
        """The variable roles the sequence uses (and ``model_exchange`` for an ME one)."""
        roles = {op[1] for op in self.ops if op[0] in ("set", "get")}
        return roles | {"model_exchange"} if self.interface == "me" else roles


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
    # Model Exchange (FMI 2.0.1, section 3.2.3)
    "me_step": Sequence((*_INIT, ("step", 0.0, H)),
                        "fmi2DoStep: illegal call sequence in state EventMode", interface="me"),
    "me_set_time_in_initialisation": Sequence((("setup",), ("enter",), ("set_time", 0.0)),
                                              "fmi2SetTime: illegal call sequence in state "
                                              "InitializationMode", interface="me"),
    "me_enter_event_in_initialisation": Sequence((("setup",), ("enter",), ("enter_event",)),
                                                 "fmi2EnterEventMode: illegal call sequence "
                                                 "in state InitializationMode", interface="me"),
    "me_set_states_in_event_mode": Sequence((*_INIT, ("get_states",), ("set_states",)),
                                            "fmi2SetContinuousStates: illegal call sequence "
                                            "in state EventMode", interface="me"),
    "me_completed_in_event_mode": Sequence((*_INIT, ("completed",)),
                                           "fmi2CompletedIntegratorStep: illegal call "
                                           "sequence in state EventMode", interface="me"),
    "me_new_discrete_in_continuous_time": Sequence((*_ME_CT, ("new_discrete",)),
                                                   "fmi2NewDiscreteStates: illegal call "
                                                   "sequence in state ContinuousTimeMode",
                                                   interface="me"),
    "me_enter_continuous_time_twice": Sequence((*_ME_CT, ("enter_ct",)),
                                               "fmi2EnterContinuousTimeMode: illegal call "
                                               "sequence in state ContinuousTimeMode",
                                               interface="me"),
    "me_exit_initialisation_twice": Sequence((*_INIT, ("exit",)),
                                             "fmi2ExitInitializationMode: illegal call "
                                             "sequence in state EventMode", interface="me"),
    "me_fixed_parameter_set_in_continuous_time": Sequence(
        (*_ME_CT, ("set", "parameter", 1.0)), "cannot be set in state ContinuousTimeMode",
        interface="me"),
    "me_output_set_in_event_mode": Sequence((*_INIT, ("set", "output", 1.0)),
                                            "cannot be set in state EventMode", interface="me"),
    "me_wrong_number_of_states": Sequence((*_ME_CT, ("get_states",), ("bad_set_states",)),
                                          "x has 3 elements, the model has", interface="me"),
    "me_terminate_twice": Sequence((*_INIT, ("terminate",), ("terminate",)),
                                   "fmi2Terminate: illegal call sequence in state Terminated",
                                   interface="me"),
    "me_set_time_after_terminate": Sequence((*_INIT, ("terminate",), ("set_time", H)),
                                            "fmi2SetTime: illegal call sequence in state "
                                            "Terminated", interface="me"),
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
    # Model Exchange
    "me_instantiate_then_free": Sequence((), interface="me"),
    "me_full_run": Sequence((*_ME_RUN, ("get", "output"), ("terminate",)), interface="me"),
    "me_free_in_continuous_time": Sequence(tuple(_ME_RUN), interface="me"),
    "me_states_read_in_initialisation": Sequence((
        ("get_nominals",), ("setup",), ("enter",), ("get_states",), ("get_derivatives",),
        ("get_indicators",), ("exit",), ("get_states",)), interface="me"),
    "me_inputs_set_in_continuous_time": Sequence((
        *_ME_CT, ("set", "input", 1.0), ("get_derivatives",), ("get", "output")),
        interface="me"),
    "me_reset_in_continuous_time": Sequence((*_ME_RUN, ("reset",), *_ME_RUN), interface="me"),
    "me_reset_after_an_error": Sequence((*_ME_CT, ("get_states",), ("bad_set_states",),
                                         ("reset",), *_ME_RUN), interface="me"),
    "me_directional_derivatives": Sequence((*_ME_CT, ("directional",), ("enter_event",),
                                            ("directional",)), interface="me"),
    # restored, the instance is back in its saved mode, time and states
    "me_state_saved_and_restored": Sequence((
        *_ME_RUN, ("save",), ("get_derivatives",), ("set", "input", 1.0),
        ("get_derivatives",), ("restore",), ("get_derivatives",), ("completed",),
        ("release",)), interface="me"),
    "me_time_events_reported": Sequence((*_INIT, ("new_discrete",), ("enter_ct",)),
                                        interface="me"),
}


def expected_status(op: str) -> int:
    """The status a call of a sequence must return (before an illegal one's last call):
    fmi2Error for a refused step and for states of the wrong length."""
    return FMI2_ERROR if op in ("bad_step", "bad_set_states") else FMI2_OK


def applies(sequence: Sequence, roles: set[str]) -> bool:
    """Does ``sequence`` apply to an FMU whose variables have these ``roles``?"""
    return sequence.roles() <= roles


def roles_of(model_description: object, real: str = "Real") -> dict[str, object]:
    """The variable of each role in an fmpy model description: the first input, fixed
    parameter and output of type ``real`` ("Real" in FMI 2.0, "Float64" in FMI 3.0)."""
    found: dict[str, object] = {}
    for var in model_description.modelVariables:
        if var.type != real:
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
    import ctypes

    from fmpy import read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Model, FMU2Slave

    from orchestration.master.fmi import logging_callbacks, release

    md = read_model_description(str(unzipped / "modelDescription.xml"))
    roles = roles_of(md)
    log: list[list] = []
    callbacks, key = logging_callbacks(lambda status, text: log.append([status, text]))
    me = sequence.interface == "me"
    fmu = (FMU2Model if me else FMU2Slave)(
        guid=md.guid, unzipDirectory=str(unzipped), instanceName="seq",
        modelIdentifier=(md.modelExchange if me else md.coSimulation).modelIdentifier)
    fmu.instantiate(callbacks=callbacks, loggingOn=True)
    slots: list = [None]
    statuses: list[list] = []
    values: list[float] = []
    nx = md.numberOfContinuousStates
    states = (ctypes.c_double * max(nx, 1))()

    def vector(n: int) -> ctypes.Array:
        return (ctypes.c_double * max(n, 1))()

    def call(op: tuple) -> None:
        name = op[0]
        if name == "enter_event":
            fmu.enterEventMode()
        elif name == "new_discrete":
            info = fmu.newDiscreteStates()
            values.append(info[5] if info[4] else float("nan"))  # the next time event
        elif name == "enter_ct":
            fmu.enterContinuousTimeMode()
        elif name == "completed":
            fmu.completedIntegratorStep()
        elif name == "set_time":
            fmu.setTime(op[1])
        elif name == "get_states":
            fmu.getContinuousStates(states, nx)
            values.extend(states[:nx])
        elif name in ("set_states", "bad_set_states"):
            fmu.setContinuousStates(states, 3 if name == "bad_set_states" else nx)
        elif name == "get_derivatives":
            dx = vector(nx)
            fmu.getDerivatives(dx, nx)
            values.extend(dx[:nx])
        elif name == "get_indicators":
            z = vector(md.numberOfEventIndicators)
            fmu.getEventIndicators(z, md.numberOfEventIndicators)
        elif name == "get_nominals":
            fmu.getNominalsOfContinuousStates(vector(nx), nx)
        elif name == "directional":
            derivatives = [d.variable.valueReference for d in md.derivatives]
            values.extend(fmu.getDirectionalDerivative(
                derivatives, [md.derivatives[0].variable.derivative.valueReference], [1.0]))
        elif name in ("setup", "setup_stop"):
            fmu.setupExperiment(startTime=0.0, stopTime=2 * H if name == "setup_stop" else None)
        elif name == "enter":
            fmu.enterInitializationMode()
        elif name == "exit":
            fmu.exitInitializationMode()
        elif name == "step" and me:  # not in fmpy's FMU2Model: the raw call
            do_step = fmu.dll.fmi2DoStep
            do_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
            status = do_step(fmu.component, op[1], op[2], 1)
            if status > 1:
                raise FMICallException(function="fmi2DoStep", status=status)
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
