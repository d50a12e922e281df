"""Where the project's data lives: shipped scenarios, controller presets, built FMUs.

Every lookup of the shipped scenarios, presets and FMUs goes through this module, and so
does the cache of compiled libraries. The data is package data, read with
:mod:`importlib.resources`, so a source checkout (an editable install) and an installed
wheel find the same files the same way: ``pyproject.toml`` maps the repository's
``scenarios/`` folder to the package ``orchestration._scenarios`` and ``fmus/`` to
``orchestration._fmus``. In a checkout they resolve to those two folders, in a wheel to
their copies under ``site-packages/orchestration/``.
"""

from __future__ import annotations

import os
import site
import sysconfig
from importlib import metadata, resources
from pathlib import Path

#: The distribution that carries this package (``pip install ehss-cosim``).
DISTRIBUTION = "ehss-cosim"
#: Package of the shipped scenarios: the repository's ``scenarios/`` folder.
SCENARIOS_PACKAGE = "orchestration._scenarios"
#: Package of the built FMUs: the repository's ``fmus/`` folder.
FMUS_PACKAGE = "orchestration._fmus"


def package_dir(package: str) -> Path:
    """The folder of the data package ``package`` on the file system."""
    root = resources.files(package)
    if not isinstance(root, Path):  # e.g. imported from a zip archive
        raise RuntimeError(f"{package} is not a folder on disk ({root!r}): install "
                           f"{DISTRIBUTION} as a wheel or from a source checkout")
    return root


#: Shipped scenario files (``paper_no_load.toml`` ...), ``presets/`` and ``sweeps/``.
SCENARIOS_DIR = package_dir(SCENARIOS_PACKAGE)
#: Named controller presets (``<name>.toml``, a tuned one with ``<name>.tuning.json``).
PRESETS_DIR = SCENARIOS_DIR / "presets"
#: Shipped sweep files.
SWEEPS_DIR = SCENARIOS_DIR / "sweeps"
#: The built FMUs that scenarios run by default (and ``ehss build`` rewrites in a checkout).
FMUS_DIR = package_dir(FMUS_PACKAGE)


def scenario_file(name: str) -> Path:
    """The shipped scenario ``name`` (a file name such as ``paper_no_load.toml``)."""
    return SCENARIOS_DIR / name


def fmu_file(name: str) -> Path:
    """The built FMU ``name`` (a file name such as ``EhssPlant.fmu``) in :data:`FMUS_DIR`."""
    return FMUS_DIR / name


def shipped_scenarios() -> list[str]:
    """Names of the shipped scenarios (file stems), sorted."""
    return sorted(p.stem for p in SCENARIOS_DIR.glob("*.toml"))


def is_source_checkout() -> bool:
    """True when the data packages are read from a source tree (an editable install, or
    the sources on ``sys.path``), False when they are installed in a ``site-packages``
    folder (from a wheel)."""
    here = FMUS_DIR.resolve()
    sites = {sysconfig.get_paths()[key] for key in ("purelib", "platlib")}
    sites.update(site.getsitepackages())
    sites.add(site.getusersitepackages())
    return not any(here.is_relative_to(Path(s).resolve()) for s in sites)


def default_build_dir() -> Path:
    """Where ``ehss build`` writes without ``-o``: :data:`FMUS_DIR` in a source checkout
    (the committed deliverables), the current folder when installed from a wheel (never
    into ``site-packages``)."""
    return FMUS_DIR if is_source_checkout() else Path.cwd()


def default_preset_dir() -> Path:
    """Where ``ehss tune`` writes a preset without ``--preset-dir``: :data:`PRESETS_DIR` in
    a source checkout, ``./presets`` when installed from a wheel (the folder a scenario in
    the current folder looks in first)."""
    return PRESETS_DIR if is_source_checkout() else Path.cwd() / "presets"


def package_version() -> str:
    """The installed version of the distribution, or ``"unknown"`` if it is not
    installed (the sources run without an install)."""
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return "unknown"


def cache_dir() -> Path:
    """Where compiled libraries are kept: ``$XDG_CACHE_HOME/ehss-cosim`` (default
    ``~/.cache/ehss-cosim``), shared by every process of the user."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "ehss-cosim"
