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
#: below it (``closing``, the context-manager base of the progress display, lies below
#: the other base modules). ``scenario`` and ``results`` are one floor but do not know
#: each other, and neither do the apps; the FMU export is a floor below them (the SSP
#: export packs its copies).
LAYERS: tuple[tuple[str, ...], ...] = (
    ("orchestration.closing",),
    ("orchestration.errors", "orchestration.files", "orchestration.progress",
     "orchestration.resources"),
    ("orchestration.master",),
    ("orchestration.scenario", "orchestration.results"),
    ("orchestration.api",),
    ("orchestration.apps.export_fmu",),
    ("orchestration.apps.ssp", "orchestration.apps.sweep", "orchestration.apps.study",
     "orchestration.apps.linear", "orchestration.apps.fit"),
    ("orchestration.cli",),
)

#: What the orchestrator may import from the FMU packages, and from where: the plant's
#: named parameter sets, its parameter check and its RK4 core choices (scenario loading),
#: the FMUs' own accept rules, substep count and sample-time rule, their variable tables
#: (the rules and contracts of the project's FMUs, scenario.project_models),
#: the controller's law registry (scenario and preset names), the controller's nominal
#: estimates (Eq. 12, 27) and documented defaults (the paper study), the FMU build entry
#: points and variable tables (``ehss build``, the native twins of the SSP export), the
#: one build procedure, its platforms and the table reader (the SSP's source FMUs, the C
#: host, ``ehss build``'s check for the Python headers, the FMU export and its parameter
#: sets and package version), and for the linear models the plant's reference equations
#: and parameters, the controller's configuration, registry and Kalman gain (apps.linear),
#: and the FMI 3.0 twins' identifiers and build (their rules, contract, SSP export, source
#: FMU and FMU export).
FMU_IMPORTS: dict[str, tuple[str, ...]] = {
    "plant_fmu.parameters": ("orchestration.scenario.loader",
                             "orchestration.scenario.project_models",
                             "orchestration.apps.linear",
                             "orchestration.apps.export_fmu.values"),
    "plant_fmu.core": ("orchestration.scenario.loader",
                       "orchestration.scenario.project_models"),
    "plant_fmu.physics": ("orchestration.scenario.project_models", "orchestration.apps.linear"),
    "controller_fmu.config": ("orchestration.scenario.project_models",
                              "orchestration.apps.linear"),
    "controller_fmu.estimators": ("orchestration.apps.linear",),
    "controller_fmu.sampling": ("orchestration.scenario.project_models",),
    "fmu_common.variables": ("orchestration.scenario.project_models",
                             "orchestration.apps.ssp.source_fmu",
                             "orchestration.apps.export_fmu.export"),
    "controller_fmu.laws": ("orchestration.scenario.presets", "orchestration.apps.linear"),
    "controller_fmu.nominal": ("orchestration.apps.study",),
    "controller_fmu.controller": ("orchestration.apps.study",
                                  "orchestration.scenario.project_models"),
    "plant_fmu.build": ("orchestration.cli.commands.build", "orchestration.apps.ssp.export",
                        "orchestration.apps.export_fmu.export"),
    "controller_fmu.build": ("orchestration.cli.commands.build",
                             "orchestration.apps.ssp.export",
                             "orchestration.apps.export_fmu.export"),
    "fmu_common.build": ("orchestration.apps.ssp.source_fmu", "orchestration.apps.ssp.chost",
                         "orchestration.apps.export_fmu.export",
                         "orchestration.cli.commands.build"),
    "fmu_common.fmi3": ("orchestration.scenario.project_models",
                        "orchestration.apps.ssp.export", "orchestration.apps.ssp.source_fmu",
                        "orchestration.apps.export_fmu.export"),
    "fmu_common.platforms": ("orchestration.apps.ssp.source_fmu",
                             "orchestration.apps.ssp.chost", "orchestration.cli.commands.build",
                             "orchestration.apps.export_fmu.export",
                             "orchestration.apps.ssp.export"),
    "fmu_common.package_info": ("orchestration.apps.export_fmu.export",),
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


def test_the_results_work_on_frames_and_know_no_master() -> None:
    """The results layer (metrics, acceptance, provenance, writers) imports nothing of the
    master, type annotations included: what it judges comes to it as frames and values."""
    bad = [f"{module_name(p)}:{line} imports {name}"
           for p in sources("orchestration/results") for line, name in imports(p)
           if within(name, ("orchestration.master",))]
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


#: The paper study's public surface: its package ``__init__`` names the entry points.
STUDY = "orchestration.apps.study"


def study_public_names() -> set[str]:
    import orchestration.apps.study as study

    return set(study.__all__)


def imports_past_the_study_surface(path: Path, public: set[str]) -> list[str]:
    """The imports in ``path`` of a study module, or of a name the study does not export."""
    bad = []
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            bad += [f"{path.name}:{node.lineno} imports {a.name}" for a in node.names
                    if a.name != STUDY and within(a.name, (STUDY,))]
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            if node.module == STUDY:
                bad += [f"{path.name}:{node.lineno} imports {STUDY}.{a.name}"
                        for a in node.names if a.name not in public]
            elif within(node.module, (STUDY,)):
                bad.append(f"{path.name}:{node.lineno} imports {node.module}")
    return bad


def test_the_study_is_used_through_its_public_names() -> None:
    """The product, the benchmarks and every test but the study's own white-box tests
    (``test_study_*`` and their helpers ``support/study_*``) import only the names
    ``orchestration/apps/study/__init__.py`` exports, and every exported name resolves."""
    import orchestration.apps.study as study

    public = study_public_names()
    outside = [p for p in ORCHESTRATOR if not within(module_name(p), (STUDY,))]
    outside += sources("benchmarks")
    outside += [p for p in sources("tests")
                if not p.name.startswith(("test_study_", "study_"))]
    bad = [b for p in outside for b in imports_past_the_study_surface(p, public)]
    assert not bad, "\n".join(bad)
    assert [n for n in sorted(public) if getattr(study, n, None) is None] == []


def test_the_study_surface_check_sees_an_import_past_it(tmp_path: Path) -> None:
    probe = tmp_path / "probe.py"
    probe.write_text("import orchestration.apps.study.run.session\n"
                     "from orchestration.apps.study.run.session import StudySession\n"
                     "from orchestration.apps.study import StudySession, Index\n")
    bad = imports_past_the_study_surface(probe, study_public_names())
    assert [b.split(" imports ")[1] for b in bad] == [
        "orchestration.apps.study.run.session", "orchestration.apps.study.run.session",
        "orchestration.apps.study.Index"]


#: The study's stages in import order: a stage imports only from itself and earlier
#: stages (the run stage prices its runs with the judge's cost, so judge comes before run).
STUDY_STAGES = ("define", "judge", "run", "write")
#: The one module that may import a later stage: the pipeline drives all four.
STUDY_DRIVER = f"{STUDY}.run.pipeline"


def study_stage(name: str) -> int | None:
    """The index in :data:`STUDY_STAGES` of a study module's stage (None: no stage)."""
    parts = name.split(".")
    prefix = STUDY.split(".")
    if parts[:len(prefix)] != prefix or len(parts) <= len(prefix):
        return None
    stage = parts[len(prefix)]
    return STUDY_STAGES.index(stage) if stage in STUDY_STAGES else None


def later_stage_imports(path: Path, name: str) -> list[str]:
    """The imports in ``path`` (study module ``name``) of a later stage than its own."""
    mine = study_stage(name)
    if mine is None or name == STUDY_DRIVER:
        return []
    return [f"{name}:{line} imports {other}" for line, other in imports(path, name)
            if (study_stage(other) or 0) > mine]


def test_every_study_module_is_in_a_stage_and_imports_no_later_one() -> None:
    modules = [p for p in ORCHESTRATOR if within(module_name(p), (STUDY,))]
    assert {module_name(p) for p in modules if study_stage(module_name(p)) is None} == {STUDY}
    bad = [b for p in modules for b in later_stage_imports(p, module_name(p))]
    assert not bad, "\n".join(bad)


def test_the_stage_check_sees_an_import_of_a_later_stage(tmp_path: Path) -> None:
    probe = tmp_path / "probe.py"
    probe.write_text(f"from {STUDY}.run.session import StudySession\n"
                     f"from {STUDY}.define.plants import PLANT_SETS\n"
                     "from ..write import layout\n")
    bad = later_stage_imports(probe, f"{STUDY}.judge.probe")
    assert {int(b.split(" imports ")[0].rsplit(":", 1)[1]) for b in bad} == {1, 3}
    assert later_stage_imports(probe, f"{STUDY}.write.probe") == []
    assert later_stage_imports(probe, STUDY_DRIVER) == []
