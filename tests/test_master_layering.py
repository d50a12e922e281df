"""Imports go downward only: cli -> apps -> api -> scenario, results -> master -> base.

Read from the source (``ast``, every ``import`` including those inside functions), so an
upward import fails here before anything runs. The FMU packages import nothing of the
orchestrator, and the orchestrator takes from them only what :data:`FMU_IMPORTS` lists.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: The orchestrator's layers, bottom first; a module may import its own layer and those
#: below it. ``scenario`` and ``results`` are one floor but do not know each other, and
#: neither do the three apps.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("orchestration.errors", "orchestration.files", "orchestration.progress",
     "orchestration.resources"),
    ("orchestration.master",),
    ("orchestration.scenario", "orchestration.results"),
    ("orchestration.api",),
    ("orchestration.apps.ssp", "orchestration.apps.sweep", "orchestration.apps.study"),
    ("orchestration.cli",),
)

#: What the orchestrator may import from the FMU packages, and from where: the plant's
#: named parameter sets, its parameter check and its RK4 core choices (scenario loading),
#: the FMUs' own accept rules, substep count and sample-time rule, their variable tables'
#: model identifiers (the rules of the project's FMUs, scenario.project_models),
#: the controller's law registry (scenario and preset names), the controller's nominal
#: estimates (Eq. 12, 27) and documented defaults (the paper study), the FMU build entry
#: points and variable tables (``ehss build``, ``ehss validate``, the native twins of the
#: SSP export), the one build procedure, its platforms and the table reader (the SSP's
#: source FMUs, the C host, ``ehss build``), and the FMI 3.0 twins' identifiers and build
#: (their rules, contract, SSP export and source FMU).
FMU_IMPORTS: dict[str, tuple[str, ...]] = {
    "plant_fmu.parameters": ("orchestration.scenario.loader",
                             "orchestration.scenario.project_models"),
    "plant_fmu.core": ("orchestration.scenario.loader",
                       "orchestration.scenario.project_models"),
    "plant_fmu.physics": ("orchestration.scenario.project_models",),
    "controller_fmu.config": ("orchestration.scenario.project_models",),
    "controller_fmu.sampling": ("orchestration.scenario.project_models",),
    "fmu_common.variables": ("orchestration.scenario.project_models",
                             "orchestration.apps.ssp.source_fmu"),
    "controller_fmu.laws": ("orchestration.scenario.presets",),
    "controller_fmu.nominal": ("orchestration.apps.study",),
    "controller_fmu.controller": ("orchestration.apps.study",
                                  "orchestration.scenario.project_models"),
    "plant_fmu.build": ("orchestration.cli.commands.build",
                        "orchestration.cli.commands.validate", "orchestration.apps.ssp.export"),
    "controller_fmu.build": ("orchestration.cli.commands.build",
                             "orchestration.cli.commands.validate",
                             "orchestration.apps.ssp.export"),
    "fmu_common.build": ("orchestration.apps.ssp.source_fmu", "orchestration.apps.ssp.chost",
                         "orchestration.cli.commands.build"),
    "fmu_common.fmi3": ("orchestration.scenario.project_models",
                        "orchestration.apps.ssp.export", "orchestration.apps.ssp.source_fmu",
                        "orchestration.cli.commands.validate"),
    "fmu_common.platforms": ("orchestration.apps.ssp.source_fmu",
                             "orchestration.apps.ssp.chost", "orchestration.cli.commands.build"),
}
FMU_PACKAGES = ("plant_fmu", "controller_fmu", "fmu_common")
#: The project's model packages, of which the master knows nothing (libcosim: the
#: algorithm and the execution are model-blind).
MODEL_PACKAGES = ("plant_fmu", "controller_fmu")

#: Parts of the master that stay below the others (libcosim: the algorithm sees neither
#: observers nor scenarios), and what the master as a whole never imports.
ALGORITHM = ("orchestration.master.algorithm", "orchestration.master.native_loop",
             "orchestration.master.fmi")
ABOVE_ALGORITHM = ("orchestration.master.observers", "orchestration.master.execution",
                   "orchestration.master.actions")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(path: Path, name: str | None = None) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in ``path`` (module ``name``)."""
    tree = ast.parse(path.read_text(), str(path))
    package = (name or module_name(path)).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package[:len(package) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            out.append((node.lineno, base))
            # ``from package import module`` imports the module
            out += [(node.lineno, f"{base}.{alias.name}") for alias in node.names]
    return out


def within(name: str, prefixes: tuple[str, ...]) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def layer_of(name: str) -> tuple[int, str] | None:
    """(floor, the layer entry) of an orchestrator module, None for the package itself."""
    for floor, entries in enumerate(LAYERS):
        for entry in entries:
            if within(name, (entry,)):
                return floor, entry
    return None


def sources(package: str) -> list[Path]:
    return sorted(p for p in (ROOT / package).rglob("*.py") if "__pycache__" not in p.parts)


ORCHESTRATOR = sources("orchestration")


def test_every_orchestrator_module_has_a_layer() -> None:
    faces = ("orchestration", "orchestration.apps")  # package docstrings, no code
    missing = [module_name(p) for p in ORCHESTRATOR
               if module_name(p) not in faces and layer_of(module_name(p)) is None]
    assert not missing, f"modules on no layer of LAYERS: {missing}"
    assert not [i for face in faces for i in imports(ROOT / face.replace(".", "/") /
                                                      "__init__.py")]


def upward_imports(path: Path, module: str | None = None) -> list[str]:
    """The imports of ``path`` (module ``module``) that go up or sideways between layer
    entries."""
    module = module or module_name(path)
    me = layer_of(module)
    bad = []
    for line, name in imports(path, module):
        if not within(name, ("orchestration",)) or name == "orchestration":
            continue
        other = layer_of(name)
        if me is None or other is None:
            continue
        if other[0] > me[0] or (other[0] == me[0] and other[1] != me[1]):
            bad.append(f"{module}:{line} imports {name}")
    return bad


def test_imports_only_go_down() -> None:
    bad = [b for p in ORCHESTRATOR for b in upward_imports(p)]
    assert not bad, "\n".join(bad)


def test_the_check_sees_an_upward_import(tmp_path: Path) -> None:
    """The check itself can fail: a master module importing the CLI and (relatively) the
    scenario package is reported twice."""
    probe = tmp_path / "probe.py"
    probe.write_text("import numpy\nfrom orchestration.cli.main import main\n"
                     "from ..scenario import load_scenario\nfrom .fmi import Instance\n")
    bad = upward_imports(probe, "orchestration.master.probe")
    assert {b.split(" imports ")[1] for b in bad} == {
        "orchestration.cli.main", "orchestration.cli.main.main", "orchestration.scenario",
        "orchestration.scenario.load_scenario"}


def test_the_master_knows_no_toml_and_the_algorithm_no_observer() -> None:
    bad = []
    for path in sources("orchestration/master"):
        name = module_name(path)
        for line, imported in imports(path):
            if imported == "tomllib" or within(imported, ("orchestration.scenario",)):
                bad.append(f"{name}:{line} imports {imported}")
            if within(name, ALGORITHM) and within(imported, ABOVE_ALGORITHM):
                bad.append(f"{name}:{line} imports {imported}")
    assert not bad, "\n".join(bad)


def model_imports(path: Path, module: str | None = None) -> list[str]:
    """The imports of a model package (:data:`MODEL_PACKAGES`) in ``path``."""
    return [f"{module or module_name(path)}:{line} imports {name}"
            for line, name in imports(path, module) if within(name, MODEL_PACKAGES)]


def test_the_master_imports_no_model() -> None:
    """No module of the master imports the plant or the controller, with no exception:
    what it knows of the project's FMUs comes from the scenario layer as data."""
    bad = [b for p in sources("orchestration/master") for b in model_imports(p)]
    assert not bad, "\n".join(bad)


def test_the_check_sees_a_model_import(tmp_path: Path) -> None:
    """The check itself can fail: a master module importing the plant, inside a function
    too, is reported."""
    probe = tmp_path / "probe.py"
    probe.write_text("import fmu_common.variables\n"
                     "def rules():\n    from plant_fmu.core import RK4_CORES\n"
                     "    import controller_fmu\n")
    bad = model_imports(probe, "orchestration.master.probe")
    assert [b.split(" imports ")[1] for b in bad] == [
        "plant_fmu.core", "plant_fmu.core.RK4_CORES", "controller_fmu"]


def test_apps_run_through_the_one_entry() -> None:
    """The apps reach the runner only through ``orchestration.api.simulate``."""
    bad = [f"{module_name(p)}:{line} imports {name}"
           for p in sources("orchestration/apps") for line, name in imports(p)
           if within(name, ("orchestration.master.execution",))]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("package", [p for p in FMU_PACKAGES if (ROOT / p).is_dir()])
def test_fmu_packages_import_nothing_of_the_orchestrator(package: str) -> None:
    bad = [f"{module_name(p)}:{line} imports {name}"
           for p in sources(package) for line, name in imports(p)
           if within(name, ("orchestration", "support"))]
    assert not bad, "\n".join(bad)


def test_the_orchestrator_takes_from_the_fmus_only_what_is_listed() -> None:
    bad = []
    for path in ORCHESTRATOR:
        me = module_name(path)
        for line, name in imports(path):
            if not within(name, FMU_PACKAGES) or name in FMU_PACKAGES:
                continue
            entry = next((e for e in FMU_IMPORTS if within(name, (e,))), None)
            if entry is None or not within(me, FMU_IMPORTS[entry]):
                bad.append(f"{me}:{line} imports {name}")
    assert not bad, "\n".join(bad)


def test_test_modules_take_helpers_from_support_only() -> None:
    """A helper shared by test modules lives in tests/support; no test module imports
    another."""
    bad = [f"{path.name}:{line} imports {name}"
           for path in sorted((ROOT / "tests").glob("test_*.py"))
           for line, name in imports(path, f"tests.{path.stem}")
           if name.split(".")[0].startswith("test_") or within(name, ("tests",))]
    assert not bad, "\n".join(bad)


def test_the_installed_package_holds_no_test_helper() -> None:
    bad = [f"{module_name(p)}:{line} imports {name}"
           for p in ORCHESTRATOR for line, name in imports(p)
           if within(name, ("support", "tests"))]
    assert not bad, "\n".join(bad)
    assert not (ROOT / "orchestration" / "testing").exists()
