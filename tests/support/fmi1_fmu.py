"""A tiny FMI 1.0 Co-Simulation FMU in C: an integrator, for the FMI 1.0 cases.

``Integrator1`` (FMI 1.0 CS stand-alone, linux64): input ``u`` (vr 0), output ``y``
(vr 1; ``minus_y`` is its negated alias), parameters ``k`` (vr 2, default 1) and
``fail_at`` (vr 3, default -1 s: never):
each ``fmiDoStep(t, h)`` adds (k u) h to y (exact for a constant u: y(t) = k u (t - t0)).
It follows FMI 1.0's call sequence (fmiInstantiateSlave, parameters, fmiInitializeSlave,
fmiDoStep...; every function prefixed with the model identifier) and refuses, with
fmiError and a logged reason: a step before initialisation, a step at t >= fail_at >= 0,
a parameter set after initialisation; fmiInstantiateSlave returns NULL with a logged
reason for another GUID than its own. fmpy ships no FMI 1.0 FMU; this one is built
with gcc.
"""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

IDENTIFIER = "Integrator1"
GUID = "{6c1c7a4e-8b0d-4c55-9f1e-1d0a1f1e0001}"
#: The Implementation element of a stand-alone co-simulation FMU.
STAND_ALONE = """<Implementation>
    <CoSimulation_StandAlone>
      <Capabilities canHandleVariableCommunicationStepSize="true"/>
    </CoSimulation_StandAlone>
  </Implementation>"""

MODEL_DESCRIPTION = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="1.0" modelName="{identifier}" modelIdentifier="{identifier}"
    guid="{guid}" numberOfContinuousStates="0"
    numberOfEventIndicators="0">
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output"><Real start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="k" valueReference="2" variability="parameter">
      <Real start="1.0"/></ScalarVariable>
    <ScalarVariable name="fail_at" valueReference="3" variability="parameter">
      <Real start="-1.0"/></ScalarVariable>
    <ScalarVariable name="minus_y" valueReference="1" causality="output"
      alias="negatedAlias"><Real/></ScalarVariable>
  </ModelVariables>
  {implementation}
</fmiModelDescription>
"""

SOURCE = r"""
#include <stdlib.h>
#include <stdio.h>
#include <string.h>
#define F(name) Integrator1_##name
#define GUID "@GUID@"
typedef void *fmiComponent;
typedef unsigned int fmiValueReference;
typedef double fmiReal;
typedef int fmiInteger;
typedef char fmiBoolean;
typedef const char *fmiString;
typedef int fmiStatus; /* fmiOK 0, fmiWarning 1, fmiDiscard 2, fmiError 3, fmiFatal 4 */
typedef struct {
    void (*logger)(fmiComponent, fmiString, fmiStatus, fmiString, fmiString, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    fmiStatus (*stepFinished)(fmiComponent, fmiStatus);
} fmiCallbackFunctions;
typedef struct {
    double v[4]; /* u, y, k, fail_at */
    int initialised;
    fmiCallbackFunctions cb;
    char name[64];
} Instance;

static fmiStatus refuse(Instance *s, const char *why) {
    if (s->cb.logger) s->cb.logger(s, s->name, 3, "error", why);
    return 3;
}
const char *F(fmiGetTypesPlatform)(void) { return "standard32"; }
const char *F(fmiGetVersion)(void) { return "1.0"; }
fmiComponent F(fmiInstantiateSlave)(fmiString name, fmiString guid, fmiString location,
                                    fmiString mime, fmiReal timeout, fmiBoolean visible,
                                    fmiBoolean interactive, fmiCallbackFunctions cb,
                                    fmiBoolean logging) {
    (void)location; (void)mime; (void)timeout; (void)visible;
    (void)interactive; (void)logging;
    if (!guid || strcmp(guid, GUID) != 0) {
        if (cb.logger) cb.logger(NULL, name, 3, "error", "GUID %s is not mine",
                                 guid ? guid : "(null)");
        return NULL;
    }
    Instance *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    s->v[2] = 1.0;
    s->v[3] = -1.0;
    s->cb = cb;
    strncpy(s->name, name ? name : "", sizeof s->name - 1);
    return s;
}
fmiStatus F(fmiInitializeSlave)(fmiComponent c, fmiReal t0, fmiBoolean stop_defined,
                                fmiReal t_stop) {
    (void)t0; (void)stop_defined; (void)t_stop;
    ((Instance *)c)->initialised = 1;
    return 0;
}
fmiStatus F(fmiTerminateSlave)(fmiComponent c) { (void)c; return 0; }
fmiStatus F(fmiResetSlave)(fmiComponent c) {
    Instance *s = c;
    s->v[0] = s->v[1] = 0.0; s->v[2] = 1.0; s->v[3] = -1.0; s->initialised = 0;
    return 0;
}
void F(fmiFreeSlaveInstance)(fmiComponent c) { free(c); }
fmiStatus F(fmiSetDebugLogging)(fmiComponent c, fmiBoolean on) { (void)c; (void)on; return 0; }
fmiStatus F(fmiDoStep)(fmiComponent c, fmiReal t, fmiReal h, fmiBoolean new_step) {
    Instance *s = c;
    (void)t; (void)new_step;
    if (!s->initialised) return refuse(s, "fmiDoStep before fmiInitializeSlave");
    if (s->v[3] >= 0.0 && t >= s->v[3]) return refuse(s, "fmiDoStep: failure requested by fail_at");
    s->v[1] += s->v[2] * s->v[0] * h;
    return 0;
}
fmiStatus F(fmiCancelStep)(fmiComponent c) { (void)c; return 3; }
fmiStatus F(fmiSetReal)(fmiComponent c, const fmiValueReference vr[], size_t n,
                        const fmiReal value[]) {
    Instance *s = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] > 3 || vr[i] == 1) return refuse(s, "fmiSetReal: not an input or parameter");
        if (vr[i] >= 2 && s->initialised)
            return refuse(s, "fmiSetReal: a parameter after initialisation");
        s->v[vr[i]] = value[i];
    }
    return 0;
}
fmiStatus F(fmiGetReal)(fmiComponent c, const fmiValueReference vr[], size_t n,
                        fmiReal value[]) {
    Instance *s = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] > 3) return refuse(s, "fmiGetReal: unknown value reference");
        value[i] = s->v[vr[i]];
    }
    return 0;
}
#define NONE(name, ...) fmiStatus F(name)(__VA_ARGS__) { return 3; }
NONE(fmiSetInteger, fmiComponent c, const fmiValueReference *vr, size_t n, const fmiInteger *v)
NONE(fmiSetBoolean, fmiComponent c, const fmiValueReference *vr, size_t n, const fmiBoolean *v)
NONE(fmiSetString, fmiComponent c, const fmiValueReference *vr, size_t n, const fmiString *v)
NONE(fmiGetInteger, fmiComponent c, const fmiValueReference *vr, size_t n, fmiInteger *v)
NONE(fmiGetBoolean, fmiComponent c, const fmiValueReference *vr, size_t n, fmiBoolean *v)
NONE(fmiGetString, fmiComponent c, const fmiValueReference *vr, size_t n, fmiString *v)
NONE(fmiSetRealInputDerivatives, fmiComponent c, const fmiValueReference *vr, size_t n,
     const fmiInteger *order, const fmiReal *v)
NONE(fmiGetRealOutputDerivatives, fmiComponent c, const fmiValueReference *vr, size_t n,
     const fmiInteger *order, fmiReal *v)
NONE(fmiGetStatus, fmiComponent c, int kind, fmiStatus *v)
NONE(fmiGetRealStatus, fmiComponent c, int kind, fmiReal *v)
NONE(fmiGetIntegerStatus, fmiComponent c, int kind, fmiInteger *v)
NONE(fmiGetBooleanStatus, fmiComponent c, int kind, fmiBoolean *v)
NONE(fmiGetStringStatus, fmiComponent c, int kind, fmiString *v)
"""


def build_fmi1_fmu(dest: Path, name: str = IDENTIFIER, guid: str = GUID,
                   implementation: str = STAND_ALONE) -> Path:
    """``dest/<name>.fmu``, compiled with gcc for linux64; ``guid``: the GUID its
    modelDescription.xml declares (the library accepts only :data:`GUID`);
    ``implementation``: its Implementation element ("" for a model exchange FMU's
    modelDescription.xml: the same library, which has no model exchange functions)."""
    source = dest / f"{IDENTIFIER}.c"
    source.write_text(SOURCE.replace("@GUID@", GUID))
    library = dest / f"{IDENTIFIER}.so"
    if not library.is_file():
        subprocess.run(["gcc", "-shared", "-fPIC", "-O2", "-o", str(library), str(source)],
                       check=True)
    path = dest / f"{name}.fmu"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("modelDescription.xml", MODEL_DESCRIPTION.format(
            identifier=IDENTIFIER, guid=guid, implementation=implementation))
        archive.write(library, f"binaries/linux64/{IDENTIFIER}.so")
    return path
