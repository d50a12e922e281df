"""Read an FMU's parameters back after instantiation: what its binary uses, against the
start values its modelDescription.xml declares (FMI 2.0 requires that they agree).

:func:`read_back` instantiates the FMU through FMPy (``FMU2Slave``, with the master's one
logger; an FMI 3.0 copy through the master's :class:`~orchestration.master.fmi3.Fmi3Slave`,
fmpy's ``FMU3Slave`` with the same calls), sets up an experiment at t = 0, enters and exits
initialisation mode without setting anything, and reads every Real and Integer (FMI 3.0:
Float64 and Int32) parameter. :func:`check_in_child` does
it in a child process (``python -m orchestration.apps.export_fmu.readback FMU``): the
export never loads a pythonfmu FMU into its own interpreter, which pythonfmu's builder
has just used, and a broken copy cannot take the export down.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

from orchestration.master.fmi import fmi3_logging_callback, logging_callbacks, release

__all__ = ["ReadBackError", "check_in_child", "mismatches", "read_back"]

#: Seconds the child may take (a pythonfmu FMU starts an interpreter's imports).
TIMEOUT = 120.0


class ReadBackError(RuntimeError):
    """The FMU refused a call on the way: the call, its status and the FMU's messages."""


#: The two types of parameter read back, by FMI major version: (real, integer).
TYPES = {"2": ("Real", "Integer"), "3": ("Float64", "Int32")}


def _typed(start: str | None, kind: str) -> Any:
    if start is None:
        return None
    return float(start) if kind in ("Real", "Float64") else int(start)


def _instance(md: Any, unzip: str, sink: Any) -> tuple[Any, int]:
    """The instantiated slave of the FMU (FMI 2.0 or 3.0) and the key of its log sink."""
    if md.fmiVersion.startswith("3"):
        from orchestration.master.fmi3 import Fmi3Slave

        callback, key = fmi3_logging_callback(sink)
        fmu3 = Fmi3Slave(guid=md.guid, unzipDirectory=unzip, instanceName="readback",
                         modelIdentifier=md.coSimulation.modelIdentifier)
        try:
            fmu3.instantiate(callback, key)
        except Exception:
            release(key)
            raise
        return fmu3, key
    from fmpy.fmi2 import FMU2Slave

    callbacks, key = logging_callbacks(sink)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="readback")
    try:
        fmu.instantiate(callbacks=callbacks, loggingOn=True)
    except Exception:
        release(key)
        raise
    return fmu, key


def read_back(path: Path) -> dict[str, tuple[Any, Any]]:
    """{parameter: (start in modelDescription.xml, value after initialisation)} of every
    Real and Integer parameter (FMI 3.0: Float64 and Int32) of the FMU ``path``;
    ReadBackError when a call fails."""
    from fmpy import extract, read_model_description

    md = read_model_description(str(path))
    real, integer = TYPES[md.fmiVersion[0]]
    params = [v for v in md.modelVariables
              if v.causality == "parameter" and v.type in (real, integer)]
    messages: list[str] = []
    unzip = extract(str(path))
    fmu, key = None, None
    try:
        fmu, key = _instance(md, unzip, lambda _status, text: messages.append(text))
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        held: dict[str, Any] = {}
        for kind, get in ((real, fmu.getReal), (integer, fmu.getInteger)):
            chosen = [v for v in params if v.type == kind]
            if chosen:
                held.update(zip((v.name for v in chosen),
                                get([v.valueReference for v in chosen]), strict=True))
        fmu.terminate()
    except Exception as exc:  # FMPy's FMICallException, or a load failure
        said = "; ".join(m.strip() for m in messages if m.strip())
        raise ReadBackError(f"{exc}{': ' + said if said else ''}") from None
    finally:
        if fmu is not None:
            fmu.freeInstance()
        if key is not None:
            release(key)
        shutil.rmtree(unzip, ignore_errors=True)
    return {v.name: (_typed(v.start, v.type), held[v.name]) for v in params}


def mismatches(values: dict[str, tuple[Any, Any]]) -> list[str]:
    """``name: declared start S, held H`` for every parameter whose two values differ."""
    return [f"{name}: declared start {start!r}, held {held!r}"
            for name, (start, held) in values.items() if start != held]


def check_in_child(path: Path) -> dict[str, tuple[Any, Any]]:
    """:func:`read_back` of ``path`` in a child process; ReadBackError with the reason
    when the FMU refuses, crashes or holds another value than it declares."""
    proc = subprocess.run([sys.executable, "-m", "orchestration.apps.export_fmu.readback",
                           str(path)], capture_output=True, text=True, errors="replace",
                          timeout=TIMEOUT, stdin=subprocess.DEVNULL, check=False)
    lines = [line for line in proc.stdout.splitlines() if line.startswith("{")]
    if not lines:
        detail = (proc.stderr.strip().splitlines() or [f"exit status {proc.returncode}"])[-1]
        raise ReadBackError(f"the check process ended without an answer: {detail}")
    answer = json.loads(lines[-1])
    if "error" in answer:
        raise ReadBackError(answer["error"])
    values = {name: tuple(pair) for name, pair in answer["values"].items()}
    wrong = mismatches(values)
    if wrong:
        raise ReadBackError("the binary holds other values than modelDescription.xml "
                            "declares: " + "; ".join(wrong))
    return values


def _main(path: str) -> int:
    try:
        answer: dict[str, Any] = {"values": {k: list(v) for k, v in
                                             read_back(Path(path)).items()}}
    except ReadBackError as exc:
        answer = {"error": str(exc)}
    print(json.dumps(answer), flush=True)
    return 0


if __name__ == "__main__":
    import os

    code = _main(sys.argv[1])
    sys.stdout.flush()
    os._exit(code)  # no interpreter teardown after a pythonfmu FMU
