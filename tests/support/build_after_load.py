"""Build a pythonfmu FMU in a process that has a pythonfmu FMU loaded, in its own process.

A loaded pythonfmu FMU imports ``pythonfmu`` from its own ``resources/`` (the copy every
pythonfmu FMU bundles, which has no binaries): :func:`fmu_common.build.pythonfmu_builder`
must build with the installed package all the same, and put the FMU's copy back after.

Run as a program, it instantiates the FMU ``LOADED``, initialises it and takes one step
of 1 ms; ``released`` then frees the instance and deletes its extracted folder, ``live``
keeps both. It then builds ``EhssController.fmu`` into ``DEST`` (controller_fmu.build) and
the tiny plant twice (tests/support/tiny_fmus.py, into ``DEST/tiny1`` and ``DEST/tiny2``),
takes one more step of the live instance, resets it and runs it again with the PID law
(whose module the instance looks up by name), and prints one JSON line: where ``pythonfmu``
came from before and after the builds, the built FMUs' paths, the status of that step::

    python tests/support/build_after_load.py LOADED DEST {live,released}
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

#: Communication step, s.
H = 1e-3
#: The controller's ``algorithm`` code of the PID (controller_fmu/variables.toml).
PID = 3


def main(loaded: str, dest: str, mode: str) -> dict[str, object]:
    """Load ``loaded``, build into ``dest`` (``mode``: ``live`` or ``released``)."""
    from fmpy_slave import initialised_slave  # beside this script (tests/support)

    _md, fmu, unzip = initialised_slave(loaded, "loaded")
    fmu.doStep(0.0, H)
    before = sys.modules["pythonfmu"].__file__
    if mode == "released":
        fmu.terminate()
        fmu.freeInstance()
        shutil.rmtree(unzip, ignore_errors=True)

    from tiny_fmus import build_tiny_plant  # beside this script

    from controller_fmu.build import build_fmu

    built = build_fmu(Path(dest))
    # twice with one slave module: the second build imports the first one's module again
    tiny = [str(build_tiny_plant(Path(dest) / f"tiny{k}", suffix="AfterLoad")) for k in (1, 2)]
    after = sys.modules["pythonfmu"].__file__
    status = None
    if mode == "live":
        fmu.doStep(H, H)
        # the live instance starts again with another law: it looks its module up by name
        md = _md
        algorithm = next(v.valueReference for v in md.modelVariables
                         if v.name == "algorithm")
        fmu.reset()
        fmu.setupExperiment(startTime=0.0)
        fmu.setInteger([algorithm], [PID])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(0.0, H)
        status = 0
        fmu.terminate()
        fmu.freeInstance()
    return {"before": before, "after": after, "built": str(built), "tiny": tiny,
            "step": status, "unzip": unzip}


if __name__ == "__main__":
    print(json.dumps(main(*sys.argv[1:4])), flush=True)
