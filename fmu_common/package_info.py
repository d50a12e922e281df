"""What every FMU says about where it comes from: version, author, licence, copyright, the
licence text, and its default experiment.

* The version is the installed distribution's (``pyproject.toml``, read through
  ``importlib.metadata``), the licence its SPDX id (``license`` in ``pyproject.toml``).
* The licence text is the repository's ``LICENSE``; the package carries a copy,
  ``fmu_common/LICENSE.txt`` (``python -m fmu_common.package_info --generate`` writes it,
  a test checks it fresh), so that a build from an installed wheel writes the same bytes.
* :data:`DEFAULT_EXPERIMENT` is the paper's tracking experiment
  (``scenarios/paper_no_load.toml``: 0 .. 16 s at 1 ms; a test holds the two equal).

Build time only.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from functools import cache
from importlib import metadata
from pathlib import Path

from fmu_common.generate import Generated, main_generate

__all__ = ["AUTHOR", "COPYRIGHT", "DEFAULT_EXPERIMENT", "DISTRIBUTION", "LICENSE_FILE",
           "Experiment", "PackageInfo", "generated_files", "package_info",
           "pythonfmu_license"]

HERE = Path(__file__).resolve().parent
#: The distribution whose version and licence the FMUs carry.
DISTRIBUTION = "ehss-cosim"
#: ``author`` of every FMU.
AUTHOR = "The ehss-cosim authors"
#: ``copyright`` of every FMU: the copyright line of ``LICENSE``.
COPYRIGHT = "Copyright (c) The ehss-cosim authors"
#: The package's copy of the repository's ``LICENSE`` (the FMUs' licence text).
LICENSE_FILE = HERE / "LICENSE.txt"


@dataclass(frozen=True)
class Experiment:
    """An FMU's ``<DefaultExperiment>``: start and stop time [s], communication step [s]."""

    start: float
    stop: float
    step: float


#: The default experiment of the project's FMUs: the paper's tracking run (Section 4.2,
#: four periods of x_d = 35 + 25 sin(pi t / 2) mm sampled at 1 kHz).
DEFAULT_EXPERIMENT = Experiment(0.0, 16.0, 0.001)


@dataclass(frozen=True)
class PackageInfo:
    """The ``fmiModelDescription`` attributes that are the package's, not the model's."""

    version: str
    author: str
    license: str
    copyright: str
    license_text: str


@cache
def package_info() -> PackageInfo:
    """The installed distribution's :class:`PackageInfo`; RuntimeError when the package is
    not installed (an FMU built without it would not name its version) or the licence copy
    does not hold its copyright line."""
    try:
        dist = metadata.distribution(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        raise RuntimeError(f"the distribution {DISTRIBUTION} is not installed (pip install "
                           "-e .): the FMUs carry its version and licence") from None
    spdx = dist.metadata.get("License-Expression") or dist.metadata.get("License")
    if not spdx:
        raise RuntimeError(f"{DISTRIBUTION} declares no licence (pyproject.toml: license)")
    text = LICENSE_FILE.read_text(encoding="utf-8")
    if COPYRIGHT not in text.splitlines():
        raise RuntimeError(f"{LICENSE_FILE}: no line {COPYRIGHT!r}")
    return PackageInfo(version=dist.version, author=AUTHOR, license=spdx,
                       copyright=COPYRIGHT, license_text=text)


def pythonfmu_license() -> str:
    """The licence text of the installed pythonfmu (its files ship in every pythonfmu FMU);
    RuntimeError when the distribution does not carry one."""
    dist = metadata.distribution("pythonfmu")
    for name in ("licenses/LICENSE", "LICENSE", "LICENSE.txt"):
        text = dist.read_text(name)
        if text:
            return text
    raise RuntimeError("the installed pythonfmu carries no LICENSE file")


def generated_files(root: Path) -> list[Generated]:
    """The package's copy of the repository's ``LICENSE`` (under the checkout ``root``)."""
    return [Generated(LICENSE_FILE, (root / "LICENSE").read_text(encoding="utf-8"))]


if __name__ == "__main__":  # pragma: no cover - the command line of generated_files
    main_generate(generated_files, argparse.ArgumentParser(description=__doc__.splitlines()[0]))
