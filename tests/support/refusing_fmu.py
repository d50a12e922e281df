"""A C FMU whose fmi2Instantiate refuses, as a vendor FMU without its licence does.

Its fmi2Instantiate logs ``license file not found`` with fmi2Error, then an fmi2OK line
(``instantiation aborted``, as vendor FMUs add a closing remark), and returns NULL; every
other FMI 2.0 function returns fmi2Error. The model description is the tiny plant's
(tests/support/tiny_fmus.py) under another model identifier, so the master reads it as a
valid FMU up to the moment it instantiates it.
"""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

#: Every FMI 2.0 function besides the three written out in :data:`SOURCE`.
_STUBS = ("fmi2SetDebugLogging", "fmi2FreeInstance", "fmi2SetupExperiment",
          "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
          "fmi2Reset", "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString",
          "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString",
          "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
          "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
          "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives",
          "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus",
          "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus",
          "fmi2GetStringStatus")

SOURCE = """
#include <stddef.h>
typedef void (*logger_t)(void *, const char *, int, const char *, const char *, ...);
typedef struct { logger_t logger; void *allocate; void *free; void *step_finished;
                 void *env; } callbacks_t;
#define EXPORT __attribute__((visibility("default")))
EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT void *fmi2Instantiate(const char *name, int type, const char *guid,
                             const char *resources, const callbacks_t *cb, int visible,
                             int logging_on) {
    (void)type; (void)guid; (void)resources; (void)visible; (void)logging_on;
    if (cb && cb->logger) {
        cb->logger(cb->env, name, 3, "logStatusError", "license file not found");
        cb->logger(cb->env, name, 0, "logAll", "instantiation aborted");
    }
    return NULL;
}
"""


def build_refusing_fmu(tiny_plant: Path, dest: Path, identifier: str = "LicensedPlant") -> Path:
    """``dest/<identifier>.fmu``: the tiny plant's interface with the refusing library."""
    source = dest / f"{identifier}.c"
    source.write_text(SOURCE + "".join(f"EXPORT int {name}() {{ return 3; }}\n"
                                       for name in _STUBS))
    library = dest / f"{identifier}.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-o", str(library), str(source)], check=True)
    with zipfile.ZipFile(tiny_plant) as archive:
        xml = archive.read("modelDescription.xml")
    xml = xml.replace(f'modelIdentifier="{tiny_plant.stem}"'.encode(),
                      f'modelIdentifier="{identifier}"'.encode())
    path = dest / f"{identifier}.fmu"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("modelDescription.xml", xml)
        archive.write(library, f"binaries/linux64/{identifier}.so")
        archive.writestr("resources/README", "a licence would be here")
    return path
