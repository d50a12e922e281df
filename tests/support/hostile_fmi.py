"""Hostile FMI 2.0 calls on one FMU through fmpy, one case per process.

Run as a program: ``python tests/support/hostile_fmi.py FMU CASE`` unpacks ``FMU``, drives
a fresh instance through ``CASE`` (:data:`CASES`) and prints one JSON line: every call's
fmi2Status, whether the outputs read after an accepted step are finite, and for
``cycles`` the resident set per instance. A crash shows as the process's signal, a hang
as its timeout, in the caller (tests/support/hostile_run.py).

The cases complement the call sequences of tests/support/fmi_sequences.py (which hold
the FMI 2.0 state machine): values (NaN, inf, 1e308 into every Real input and every
Real parameter), step sizes and communication points far off the grid, FMU states that
are no states (NULL, random bytes, a truncated or altered serialization), and 1,000
instantiate/free cycles. The rule for each: fmi2Error with a reason, or fmi2OK with
finite outputs; never a crash, a hang, or fmi2OK with a NaN or infinite output.
"""

from __future__ import annotations

import ctypes
import json
import math
import random
import resource
import sys
from pathlib import Path

H = 1e-3
FMI2_OK = 0
VALUES = {"nan": math.nan, "inf": math.inf, "ninf": -math.inf, "big": 1e308, "nbig": -1e308}
STEPS = {"huge": 1e308, "inf": math.inf, "nan": math.nan, "tiny": 1e-300, "denormal": 5e-324,
         "hundred_s": 100.0}
#: Cycles of the leak check and the cycle from which growth is measured.
CYCLES, FROM = 1000, 100


def _cases() -> list[str]:
    out = [f"input_{v}" for v in VALUES] + [f"param_{v}" for v in VALUES]
    out += [f"step_{s}" for s in STEPS] + ["time_nan", "time_inf"]
    out += ["state_set_null", "state_free_null", "state_other_instance",
            "state_many_unreleased", "deserialize_garbage", "deserialize_truncated",
            "deserialize_altered", "deserialize_empty", "cycles"]
    return out


CASES = _cases()


class Driver:
    """One FMU instance with every call's status recorded."""

    def __init__(self, unzipped: Path) -> None:
        from fmpy import read_model_description
        from fmpy.fmi2 import FMU2Slave

        from orchestration.master.fmi import logging_callbacks

        self.md = read_model_description(str(unzipped / "modelDescription.xml"))
        self.log: list[str] = []
        self.callbacks, self.key = logging_callbacks(lambda s, t: self.log.append(t))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=str(unzipped),
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName="hostile")
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)
        self.statuses: list[list] = []
        self.finite = True

    def reals(self, causality: str) -> list:
        return [v for v in self.md.modelVariables
                if v.type == "Real" and v.causality == causality]

    def call(self, name: str, fn, *args) -> int:
        from fmpy.fmi1 import FMICallException

        try:
            fn(*args)
            status = FMI2_OK
        except FMICallException as exc:
            status = exc.status
        self.statuses.append([name, status])
        return status

    def init(self) -> bool:
        fmu = self.fmu
        return (self.call("setup", fmu.setupExperiment, 0.0) == FMI2_OK
                and self.call("enter", fmu.enterInitializationMode) == FMI2_OK
                and self.call("exit", fmu.exitInitializationMode) == FMI2_OK)

    def step(self, t: float, h: float) -> int:
        status = self.call("step", self.fmu.doStep, t, h)
        if status == FMI2_OK:
            self.check_outputs()
        return status

    def check_outputs(self) -> None:
        outputs = [v.valueReference for v in self.reals("output")]
        if outputs:
            values = self.fmu.getReal(outputs)
            if not all(math.isfinite(x) for x in values):
                self.finite = False

    def outcome(self, **extra) -> dict:
        return {"statuses": self.statuses, "finite": self.finite,
                "log": self.log[-3:], **extra}


def run_case(unzipped: Path, case: str) -> dict:
    """Drive a fresh instance through ``case``; the outcome as a dict."""
    d = Driver(unzipped)
    fmu = d.fmu
    kind, _, arg = case.partition("_")
    if kind == "input":
        d.init()
        for var in d.reals("input"):
            d.call(f"set {var.name}", fmu.setReal, [var.valueReference], [VALUES[arg]])
        d.step(0.0, H)
    elif kind == "param":
        # one instance per parameter: each value alone must be refused or give finite outputs
        params = d.reals("parameter")
        for var in params:
            d = Driver(unzipped) if var is not params[0] else d
            fmu = d.fmu
            d.call(f"set {var.name}", fmu.setReal, [var.valueReference], [VALUES[arg]])
            if d.init():
                d.step(0.0, H)
            if not d.finite:
                return d.outcome(parameter=var.name)
        return d.outcome()
    elif kind == "step":
        d.init()
        d.step(0.0, STEPS[arg])
        d.step(0.0, H)  # after a refusal the instance is in error: refused again, no crash
    elif kind == "time":
        d.init()
        d.step(math.nan if arg == "nan" else math.inf, H)
    elif case == "state_set_null":
        from fmpy.fmi2 import fmi2FMUstate

        d.init()
        d.call("set NULL state", fmu.fmi2SetFMUstate, fmu.component, fmi2FMUstate())
    elif case == "state_free_null":
        from fmpy.fmi2 import fmi2FMUstate

        d.init()
        null = fmi2FMUstate()
        d.call("free NULL state", fmu.fmi2FreeFMUstate, fmu.component, ctypes.byref(null))
        d.step(0.0, H)
    elif case == "state_other_instance":
        other = Driver(unzipped)
        d.init()
        other.init()
        d.step(0.0, H)
        state = fmu.getFMUstate()
        other.call("set state of another instance", other.fmu.setFMUstate, state)
        other.step(H, H)
        fmu.freeFMUstate(state)
        d.statuses += other.statuses
        d.finite = d.finite and other.finite
    elif case == "state_many_unreleased":
        d.init()
        for _ in range(1000):
            fmu.getFMUstate()
        d.step(0.0, H)
    elif case.startswith("deserialize"):
        d.init()
        d.step(0.0, H)
        state = fmu.getFMUstate()
        data = fmu.serializeFMUstate(state)
        rng = random.Random(7)
        if case == "deserialize_garbage":
            blobs = [bytes(rng.randrange(256) for _ in range(n)) for n in (1, 7, 64, 4096)]
            blobs.append(bytes(rng.randrange(256) for _ in range(len(data))))
        elif case == "deserialize_truncated":
            blobs = [data[:n] for n in (1, len(data) // 2, len(data) - 1)]
        elif case == "deserialize_altered":
            blobs = []
            for _ in range(20):
                b = bytearray(data)
                for _ in range(4):
                    b[rng.randrange(len(b))] = rng.randrange(256)
                blobs.append(bytes(b))
        else:
            blobs = [b""]
        for blob in blobs:
            from fmpy.fmi2 import fmi2FMUstate

            target = fmi2FMUstate()
            buffer = ctypes.create_string_buffer(blob, size=max(len(blob), 1))
            status = d.call("deserialize", fmu.fmi2DeSerializeFMUstate, fmu.component,
                            buffer, len(blob), ctypes.byref(target))
            if status == FMI2_OK and target:
                if d.call("set deserialized", fmu.setFMUstate, target) == FMI2_OK:
                    d.step(H, H)
                d.call("free deserialized", fmu.freeFMUstate, target)
        d.call("free state", fmu.freeFMUstate, state)
    elif case == "cycles":
        fmu.fmi2FreeInstance(fmu.component)
        rss = {}
        for cycle in range(1, CYCLES + 1):
            fmu.instantiate(callbacks=d.callbacks, loggingOn=False)
            if d.init():
                d.step(0.0, H)
                d.call("terminate", fmu.terminate)
            fmu.fmi2FreeInstance(fmu.component)
            if cycle in (FROM, CYCLES):
                rss[cycle] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
            del d.statuses[:]
        per_instance = (rss[CYCLES] - rss[FROM]) / (CYCLES - FROM)
        return d.outcome(kb_per_instance=per_instance)
    else:
        raise ValueError(f"unknown case {case!r}")
    return d.outcome()


def main(argv: list[str]) -> int:
    """``FMU CASE``: the outcome as one JSON line."""
    import tempfile

    from fmpy import extract

    with tempfile.TemporaryDirectory() as tmp:
        unzipped = Path(extract(argv[0], tmp))
        print(json.dumps({"case": argv[1], **run_case(unzipped, argv[1])}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
