"""The one FMU builder: pythonfmu FMUs and native C FMUs, byte for byte reproducible.

* :func:`build_pythonfmu` (EhssPlant, EhssController, the SSP source FMU): stage the slave
  script and a core package (the model modules, the bundled ``fmu_common`` runtime files,
  ``_variables.py`` generated from the table, a compiled CPython extension), let pythonfmu
  write the FMU with ``resources/start_values.json`` (every parameter's start, which the
  slave starts from: :func:`start_values_json`), drop what its builder imported
  (``sys.modules``, ``sys.path``), install the entry module (``pythonfmu_entry.py``,
  against pythonfmu's per-instance leak) and the status shim as the linux64 binary, write
  the model description from the table
  (:func:`fmu_common.model_description.pythonfmu_model_description`, after checking
  pythonfmu's against it), the documentation and the licences (:mod:`fmu_common.fmu_docs`)
  and write the archive.
* :func:`build_native` (EhssPlantNative, AcmeServoCylinder, EhssControllerNative,
  EhssSourceNative): generate the header and the model description from the table,
  compile the model with the shared FMI 2.0 API (``fmu_common/c``) once per platform
  (:data:`fmu_common.platforms.NATIVE_PLATFORMS`: linux64 and win64 in one FMU), ship the
  sources and the FMI 2.0 headers in ``sources/`` with ``<SourceFiles>`` listing them, so
  a host can compile the FMU itself; the documentation and the licence beside them.
* :func:`compile_library`: the one compiler call, strict and deterministic
  (:data:`CFLAGS`: C99, every warning an error, no FMA contraction, no fast-math, no
  math errno; sources compiled under their bare names so no build path enters a binary;
  the platform's few own flags in :mod:`fmu_common.platforms`).

Archives are written with fixed time stamps and member order, and GUIDs are hashes of the
table and the sources, so a rebuild from the same sources gives the same bytes
(tests/test_deliverables.py compares the committed ``fmus/`` with a fresh build).
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

from fmu_common.codegen import c_header, python_module, shim_header
from fmu_common.fmu_docs import PYTHONFMU_LICENSE_MEMBER, documentation_members
from fmu_common.model_description import (
    model_description_xml,
    model_guid,
    pythonfmu_model_description,
)
from fmu_common.package_info import (
    DEFAULT_EXPERIMENT,
    Experiment,
    package_info,
    pythonfmu_license,
)
from fmu_common.platforms import NATIVE_PLATFORMS, PLATFORMS, PlatformError, missing_compilers
from fmu_common.slave_support import START_VALUES
from fmu_common.variables import Table

__all__ = ["C_DIR", "CFLAGS", "NATIVE_CAPABILITIES", "RUNTIME_MODULES", "Experiment",
           "Extension", "NativeFmu", "PythonFmu", "build_native", "build_pythonfmu",
           "compile_library", "kept_binary", "missing_python_headers", "model_modules",
           "native_binaries", "native_sources", "pythonfmu_builder", "read_fmu_members",
           "write_fmu"]

HERE = Path(__file__).resolve().parent
#: The shared C sources and the pinned FMI 2.0 headers.
C_DIR = HERE / "c"
#: Runtime modules every pythonfmu FMU bundles into its core package, byte for byte.
RUNTIME_MODULES: tuple[Path, ...] = (HERE / "slave_support.py", HERE / "param_check.py",
                                     HERE / "extension.py", HERE / "ehss_math.py")
#: Modules of a model package that are not its model modules: the package's face, its
#: build, its slave (bundled as the slave script) and its generated ``_variables.py``
#: (written fresh from the table into the core package).
NOT_MODEL_MODULES = frozenset({"__init__.py", "build.py", "slave.py", "_variables.py"})
#: The entry module of every pythonfmu FMU (the slave script becomes ``<module>_impl.py``).
ENTRY_MODULE = HERE / "pythonfmu_entry.py"
#: The compiler flags of every binary: -O3, C99, every warning an error, no FMA contraction,
#: no fast-math, and no errno from maths (sqrt is then always the IEEE-exact instruction,
#: never a libm call); the elementary functions come from ehss_math.h, not from libm.
CFLAGS: tuple[str, ...] = ("-O3", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror",
                           "-ffp-contract=off", "-fno-fast-math", "-fno-math-errno")
#: The shared C files every CPython extension of a core is compiled with.
EXTENSION_COMMON = ("param_check.c", "param_check.h", "ehss_math.h", "py_core_common.h")
#: FMI 2.0 headers shipped in a native FMU's sources/.
FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
#: FMI 3.0 headers shipped in an FMI 3.0 twin's sources/ (pinned as published, like 2.0's).
FMI3_HEADERS = ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")
#: The shared FMI 2.0 API of the native FMUs (fmi2_common.{h,c}: the part the status shim
#: shares; fmu_layer.{h,c} and model_instance.{h,c}: the part the FMI 3.0 twins share).
NATIVE_COMMON = ("fmi2_functions.c", "fmi2_common.c", "fmi2_common.h", "fmi2_states.h",
                 "fmu_layer.c", "fmu_layer.h", "model_instance.c", "model_instance.h",
                 "model.h", "param_check.c", "param_check.h", "ehss_math.h")
#: The shared FMI 3.0 API of the native FMUs' FMI 3.0 twins (fmu_common/fmi3.py), over the
#: same model hooks (model.h) and the same instance and FMU-state code as FMI 2.0's.
NATIVE_COMMON3 = ("fmi3_functions.c", "fmi3_states.h", "fmi2_states.h", "fmu_layer.c",
                  "fmu_layer.h", "model_instance.c", "model_instance.h", "model.h",
                  "param_check.c", "param_check.h", "ehss_math.h")
#: The status shim of the pythonfmu FMUs: the FMI layer over pythonfmu's library, its
#: loader (libpython, the teardown workarounds) and the part it shares with the native API
#: (fmi2_common.c; fmu_layer.c: the checksum of a serialized state).
SHIM_SOURCES = ("pythonfmu_shim.c", "pythonfmu_loader.c", "fmi2_common.c", "fmu_layer.c")
#: Time stamp of every archive member (a fixed one: the same sources give the same bytes).
ZIP_DATE = (2000, 1, 1, 0, 0, 0)
#: The shared libpython the status shim loads first in a host without Python: the build
#: interpreter's version (it tries 3.13 to 3.10 after it, EHSS_LIBPYTHON before it).
LIBPYTHON = f"libpython{sys.version_info.major}.{sys.version_info.minor}.so.1.0"
#: Suffix of pythonfmu's library once the status shim has taken its file name.
REAL_LIBRARY_SUFFIX = "_pythonfmu"


def compile_library(out: Path, sources: Sequence[Path], include_dirs: Sequence[Path] = (),
                    defines: Mapping[str, str] | None = None, libraries: Sequence[str] = (),
                    hidden: bool = True, platform: str = "linux64",
                    executable: bool = False) -> Path:
    """Compile ``sources`` into the shared library (``executable``: the program) ``out``
    for ``platform`` (:data:`fmu_common.platforms.PLATFORMS`) with :data:`CFLAGS`.

    The sources are copied into a scratch directory and compiled there under their bare
    names, so the binary depends on their contents only. ``hidden`` (linux64): export only
    what the sources mark for export (the FMI functions, ``PyInit_*``; on win64 the FMI
    headers' ``dllexport`` does that). RuntimeError with the compiler's output on failure,
    :class:`~fmu_common.platforms.PlatformError` when the compiler is missing.
    """
    target = PLATFORMS[platform]
    missing = missing_compilers((platform,))
    if missing:
        raise PlatformError(missing[0])
    out = Path(out)
    kind = (target.executable_flags if executable else
            tuple(f for f in target.library_flags if hidden or f != "-fvisibility=hidden"))
    binary = "out" + (target.executable_suffix if executable else target.library_suffix)
    with tempfile.TemporaryDirectory(prefix="ehss_cc_") as tmp:
        work = Path(tmp)
        for source in sources:
            shutil.copyfile(source, work / source.name)
        cmd = [target.compiler, *CFLAGS, *target.flags,
               *(f"-I{d}" for d in include_dirs),
               *(f"-D{k}={v}" for k, v in (defines or {}).items()),
               *(s.name for s in sources), "-o", binary, *kind,
               *(f"-l{lib}" for lib in libraries)]
        try:
            done = subprocess.run(cmd, cwd=work, capture_output=True, text=True, check=False)
        except OSError as exc:
            raise RuntimeError(f"cannot run {target.compiler}: {exc}") from None
        if done.returncode != 0:
            raise RuntimeError(f"{target.compiler} failed ({' '.join(cmd)}):\n{done.stderr}")
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(work / binary, out)
    if executable:
        out.chmod(0o755)
    return out


def read_fmu_members(path: Path) -> dict[str, bytes]:
    """Every member of an FMU archive: {name: bytes}, in archive order."""
    with zipfile.ZipFile(path) as zf:
        return {info.filename: zf.read(info) for info in zf.infolist() if not info.is_dir()}


def write_fmu(path: Path, members: Mapping[str, bytes]) -> Path:
    """Write the archive ``path`` atomically: modelDescription.xml first, then the other
    members sorted by name, each with the time stamp :data:`ZIP_DATE`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    part = path.with_name(path.name + ".part")
    names = sorted(members, key=lambda n: (n != "modelDescription.xml", n))
    with zipfile.ZipFile(part, "w") as zf:
        for name in names:
            info = zipfile.ZipInfo(name, date_time=ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 3
            info.external_attr = 0o644 << 16
            zf.writestr(info, members[name])
    part.replace(path)
    return path


def _digest_parts(table: Table, files: Mapping[str, bytes]) -> list[bytes]:
    """What a GUID hashes: the table and every file (name and bytes), sorted by name."""
    parts = [table.text.encode()]
    for name in sorted(files):
        parts += [name.encode(), files[name]]
    return parts


# -- native FMUs --------------------------------------------------------------------------

@dataclass(frozen=True)
class NativeFmu:
    """A native C FMU: its table, the prefix of its generated names and its model sources
    (``model.c`` with the hooks, the core) and headers."""

    table: Table
    prefix: str
    sources: tuple[Path, ...]
    headers: tuple[Path, ...] = ()

    @property
    def header_name(self) -> str:
        """File name of the generated header (``plant_variables.h``)."""
        return f"{self.prefix.lower()}_variables.h"


def native_sources(spec: NativeFmu, variant: str, identifier: str | None = None,
                   common: Sequence[str] = (*NATIVE_COMMON, *FMI_HEADERS)
                   ) -> tuple[str, dict[str, bytes]]:
    """(GUID, {file name: bytes}) of the native ``variant``: every file its binaries are
    compiled from (the model's sources, the shared API, the FMI 2.0 headers, the generated
    header and ``fmu_variant.h``), as shipped in the FMU's ``sources/``. ``identifier`` and
    ``common`` (the files of ``fmu_common/c``): those of another FMU of the variant's
    model (its FMI 3.0 twin, fmu_common/fmi3.py)."""
    table = spec.table
    identifier = identifier or table.variants[variant].model_identifier
    header = c_header(table, spec.prefix, _label(table.path)).encode()
    sources: dict[str, bytes] = {p.name: p.read_bytes() for p in (*spec.sources, *spec.headers)}
    sources.update({name: (C_DIR / name).read_bytes() for name in common})
    sources[spec.header_name] = header
    guid = model_guid(identifier.encode(), *_digest_parts(table, sources))
    sources["fmu_variant.h"] = (f'/* Generated by fmu_common/build.py: the variant {variant}. */\n'
                                f'#define FMU_GUID "{guid}"\n'
                                f'#define FMU_MODEL_IDENTIFIER "{identifier}"\n').encode()
    return guid, sources


def native_binaries(identifier: str, sources: Mapping[str, bytes],
                    platforms: Sequence[str] = NATIVE_PLATFORMS,
                    keep_from: Sequence[Path] = (),
                    folders: Mapping[str, str] | None = None) -> dict[str, bytes]:
    """{``binaries/<platform>/<identifier><suffix>``: bytes}: the C files of ``sources``
    compiled for each platform, in the order of ``platforms`` (``folders``: the folder
    name of each platform under ``binaries/`` where it is not the platform's name, as
    FMI 3.0's ``x86_64-linux``).

    A platform whose compiler is missing takes its binary from ``<identifier>.fmu`` in the
    first folder of ``keep_from`` where that archive was built from exactly these
    ``sources`` (:func:`kept_binary`); with none, PlatformError names the missing compiler
    and its package before anything is compiled."""
    archives = [Path(folder) / f"{identifier}.fmu" for folder in dict.fromkeys(keep_from)]
    folders = folders or {}
    kept: dict[str, bytes] = {}
    for platform in platforms:
        if not missing_compilers((platform,)):
            continue
        name = (f"binaries/{folders.get(platform, platform)}/"
                f"{identifier}{PLATFORMS[platform].library_suffix}")
        binary = kept_binary(name, sources, archives)
        if binary is None:
            raise PlatformError(_cannot_keep(platform, identifier, archives))
        kept[name] = binary
    members: dict[str, bytes] = {}
    with tempfile.TemporaryDirectory(prefix="ehss_native_") as tmp:
        work = Path(tmp)
        for name, data in sources.items():
            (work / name).write_bytes(data)
        c_files = [work / n for n in sorted(sources) if n.endswith(".c")]
        for platform in platforms:
            binary = f"{identifier}{PLATFORMS[platform].library_suffix}"
            member = f"binaries/{folders.get(platform, platform)}/{binary}"
            if member in kept:
                members[member] = kept[member]
                continue
            library = compile_library(work / platform / binary, c_files, include_dirs=[work],
                                      platform=platform)
            members[member] = library.read_bytes()
    return members


def kept_binary(member: str, sources: Mapping[str, bytes],
                archives: Sequence[Path]) -> bytes | None:
    """The binary ``member`` (``binaries/win64/X.dll``) of the first FMU of ``archives``
    that exists and was built from exactly ``sources``: its ``sources/`` members are these
    files, byte for byte (the generated ``fmu_variant.h`` among them carries the GUID, a
    hash of the table and every source). None if no archive qualifies."""
    wanted = {f"sources/{name}": data for name, data in sources.items()}
    for archive in archives:
        if not Path(archive).is_file():
            continue
        members = read_fmu_members(archive)
        shipped = {n: d for n, d in members.items() if n.startswith("sources/")}
        if shipped == wanted and member in members:
            return members[member]
    return None


def _cannot_keep(platform: str, identifier: str, archives: Sequence[Path]) -> str:
    """The one line of a platform that can be neither compiled nor kept."""
    reason = missing_compilers((platform,))[0]
    if not archives:
        return f"cannot build the {platform} binary of {identifier}: {reason}"
    looked = ", ".join(str(a) for a in archives)
    return (f"cannot build the {platform} binary of {identifier}: {reason}, and no FMU "
            f"built from the same sources to keep it from ({looked})")


#: The ``<CoSimulation>`` capabilities of every native FMU (fmu_common/c/fmi2_functions.c).
NATIVE_CAPABILITIES: dict[str, str] = {
    "needsExecutionTool": "false", "canHandleVariableCommunicationStepSize": "true",
    "canBeInstantiatedOnlyOncePerProcess": "false", "canGetAndSetFMUstate": "true",
    "canSerializeFMUstate": "true", "canNotUseMemoryManagementFunctions": "true"}


#: The ``<ModelExchange>`` capabilities of a native FMU whose table has ``[model_exchange]``
#: (its model implements the Model Exchange hooks of fmu_common/c/model.h).
NATIVE_ME_CAPABILITIES: dict[str, str] = {
    "needsExecutionTool": "false", "completedIntegratorStepNotNeeded": "true",
    "canBeInstantiatedOnlyOncePerProcess": "false", "canNotUseMemoryManagementFunctions": "true",
    "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
    "providesDirectionalDerivative": "true"}


def build_native(spec: NativeFmu, variant: str, dest_dir: Path,
                 platforms: Sequence[str] = NATIVE_PLATFORMS,
                 resources: Mapping[str, bytes] | None = None,
                 keep_from: Sequence[Path] = ()) -> Path:
    """Compile and package the native ``variant`` of ``spec`` into ``dest_dir``: one binary
    per platform of ``platforms``, the sources they were compiled from in ``sources/``
    (listed in the model description's ``<SourceFiles>``), ``resources`` {name: bytes}
    in ``resources/``, the documentation and the licence in ``documentation/``.

    ``keep_from``: folders of built FMUs (``fmus/``); a platform without its compiler keeps
    the binary of this variant's FMU there when it was built from the same sources
    (:func:`native_binaries`), so the archive is the one a full build would write."""
    table = spec.table
    info = table.variants[variant]
    guid, sources = native_sources(spec, variant)
    c_files = sorted(n for n in sources if n.endswith(".c"))
    cosimulation = dict(NATIVE_CAPABILITIES)
    if table.model_exchange:  # the model's directional derivatives serve both interfaces
        cosimulation["providesDirectionalDerivative"] = "true"
    xml = model_description_xml(table, guid, model_identifier=info.model_identifier,
                                description=info.description, variant=variant,
                                cosimulation=cosimulation, source_files=c_files,
                                generation_tool=f"ehss-cosim {package_info().version}",
                                model_exchange=NATIVE_ME_CAPABILITIES if table.model_exchange
                                else None)
    members = {"modelDescription.xml": xml,
               **native_binaries(info.model_identifier, sources, platforms, keep_from),
               **{f"sources/{name}": data for name, data in sources.items()},
               **{f"resources/{name}": data for name, data in (resources or {}).items()},
               **documentation_members(table, variant, info.model_identifier,
                                       info.description, package_info(),
                                       DEFAULT_EXPERIMENT, needs_python=False)}
    return write_fmu(Path(dest_dir) / f"{info.model_identifier}.fmu", members)


# -- pythonfmu FMUs -----------------------------------------------------------------------

@dataclass(frozen=True)
class Extension:
    """A CPython extension (stable ABI) compiled into the core package as
    ``<name>.abi3.so``; ``SOURCE_SHA256`` names its sources."""

    name: str
    sources: tuple[Path, ...]
    headers: tuple[Path, ...] = ()
    generated_header: str | None = None  # file name of the table's C header (prefix below)
    prefix: str = ""


@dataclass(frozen=True)
class PythonFmu:
    """A pythonfmu FMU: the slave script (bundled as ``slave_module``.py, the class of that
    name being the model identifier), its variable table (the slave registers its rows in
    order), its core package and what goes into it."""

    slave_script: Path
    slave_module: str
    core_package: str
    table: Table
    modules: tuple[Path, ...] = ()
    runtime: tuple[Path, ...] = RUNTIME_MODULES
    extension: Extension | None = None
    options: dict[str, str] = field(default_factory=dict)
    #: Extra resources: {file name: bytes} beside the script.
    resources: dict[str, bytes] = field(default_factory=dict)
    #: The FMU's ``<DefaultExperiment>``.
    experiment: Experiment = DEFAULT_EXPERIMENT


def source_digest(paths: Sequence[Path], extra: Mapping[str, bytes] | None = None) -> str:
    """SHA-256 (hex) of files (name and bytes) and ``extra`` {name: bytes}."""
    import hashlib

    digest = hashlib.sha256()
    items = {p.name: p.read_bytes() for p in paths}
    items.update(extra or {})
    for name in sorted(items):
        digest.update(name.encode() + b"\0" + items[name])
    return digest.hexdigest()


def extension_sources(ext: Extension, table: Table | None) -> dict[str, bytes]:
    """The files an extension is compiled from: {name: bytes} (the generated header too)."""
    files = {p.name: p.read_bytes() for p in (*ext.sources, *ext.headers)}
    files.update({name: (C_DIR / name).read_bytes() for name in EXTENSION_COMMON})
    if ext.generated_header and table is not None:
        files[ext.generated_header] = c_header(table, ext.prefix, _label(table.path)).encode()
    return files


def missing_python_headers() -> str | None:
    """The one line saying that this interpreter's C headers (``Python.h``, which the
    plant's CPython extension is compiled against) are missing, with their Debian package;
    None when they are there."""
    include = Path(sysconfig.get_paths()["include"])
    if (include / "Python.h").is_file():
        return None
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    return (f"Python.h not found in {include} (Debian: apt-get install python{version}-dev, "
            f"python3-dev for the system's python3)")


def compile_extension(ext: Extension, table: Table | None, dest_dir: Path) -> Path:
    """Compile ``ext`` into ``dest_dir/<name>.abi3.so`` (needs gcc and Python.h)."""
    missing = missing_python_headers()
    if missing:
        raise PlatformError(missing)
    include = Path(sysconfig.get_paths()["include"])
    files = extension_sources(ext, table)
    digest = source_digest((), files)
    with tempfile.TemporaryDirectory(prefix="ehss_ext_") as tmp:
        work = Path(tmp)
        for name, data in files.items():
            (work / name).write_bytes(data)
        return compile_library(Path(dest_dir) / f"{ext.name}.abi3.so",
                               [work / n for n in sorted(files) if n.endswith(".c")],
                               include_dirs=[work, include],
                               defines={"EHSS_SOURCE_SHA256": f'"{digest}"'})


def _label(path: Path) -> str:
    """``plant_fmu/variables.toml``: a table's path as the generated files name it."""
    return f"{path.parent.name}/{path.name}"


def _forget(staging: Path, names: Sequence[str]) -> dict[str, object]:
    """Drop the modules ``names`` (and their submodules) and the path entry ``staging``;
    return what was dropped. Before the build, so pythonfmu's builder imports the staged
    files; after it, so the staged files are gone again, and the caller puts back what the
    first call dropped: an FMU instance already live in this process keeps the modules it
    imported from its own folder (its law modules among them, which it looks up by name)."""
    dropped = {name: module for name, module in sys.modules.items()
               if any(name == n or name.startswith(n + ".") for n in names)}
    for name in dropped:
        del sys.modules[name]
    while str(staging) in sys.path:
        sys.path.remove(str(staging))
    return dropped


def model_modules(package: Path) -> tuple[Path, ...]:
    """The model modules that a pythonfmu FMU of the model package in the folder
    ``package`` bundles into its core package, sorted by name: every module of the package
    but :data:`NOT_MODEL_MODULES` and those of a runtime module's name
    (:data:`RUNTIME_MODULES`: the package re-exports them, the FMU bundles the runtime's
    own). A new model module (a law, an estimator) is bundled without a list to edit."""
    skip = NOT_MODEL_MODULES | {module.name for module in RUNTIME_MODULES}
    return tuple(sorted(p for p in Path(package).glob("*.py") if p.name not in skip))


def _stage_core(spec: PythonFmu, core: Path) -> None:
    """The core package: model modules, runtime files, ``_variables.py``, the extension."""
    core.mkdir()
    (core / "__init__.py").write_text(f'"""The bundled modules of {spec.slave_module} '
                                      '(copied by fmu_common/build.py)."""\n')
    for module in (*spec.modules, *spec.runtime):
        shutil.copyfile(module, core / module.name)
    (core / "_variables.py").write_text(python_module(spec.table, _label(spec.table.path)))
    if spec.extension is not None:
        compile_extension(spec.extension, spec.table, core)


def start_values_json(table: Table) -> bytes:
    """``resources/start_values.json`` of a pythonfmu FMU: {parameter: start} of every
    parameter of ``table`` in row order (JSON writes floats as ``repr``: exact), which the
    slave starts from (``SlaveSupport.register_table``)."""
    import json

    starts = {v.name: v.start for v in table.of("parameter")}
    return (json.dumps(starts, indent=1) + "\n").encode()


def _install_shim(members: dict[str, bytes], identifier: str, table: Table) -> None:
    """Make the status shim (:data:`SHIM_SOURCES` of fmu_common/c, with the table's
    ``shim_variables.h``) the linux64 binary; pythonfmu's library moves to
    ``<id>_pythonfmu.so`` beside it."""
    binary = f"binaries/linux64/{identifier}.so"
    real_name = f"{identifier}{REAL_LIBRARY_SUFFIX}.so"
    if binary not in members:
        raise RuntimeError(f"{identifier}: no {binary} to wrap")
    with tempfile.TemporaryDirectory(prefix="ehss_shim_") as tmp:
        work = Path(tmp)
        (work / "shim_variables.h").write_text(shim_header(table, _label(table.path)))
        shim = compile_library(work / "shim.so", [C_DIR / name for name in SHIM_SOURCES],
                               include_dirs=[work, C_DIR], libraries=["dl", "pthread"],
                               hidden=False, defines={"REAL_LIBRARY": f'"{real_name}"',
                                                      "EHSS_LIBPYTHON": f'"{LIBPYTHON}"'})
        members[f"binaries/linux64/{real_name}"] = members[binary]
        members[binary] = shim.read_bytes()


def _install_entry(members: dict[str, bytes], spec: PythonFmu, identifier: str) -> None:
    """Make :data:`ENTRY_MODULE` the module pythonfmu loads, the slave script
    ``resources/<module>_impl.py`` beside it (fmu_common/pythonfmu_entry.py says why).
    RuntimeError if the script's ``__all__`` is not ``[identifier]``."""
    entry = f"resources/{spec.slave_module}.py"
    script = members.pop(entry)
    names = None
    for node in ast.parse(script).body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "__all__"
                                                for t in node.targets):
            names = ast.literal_eval(node.value)
    if names != [identifier]:
        raise RuntimeError(f"{spec.slave_script}: __all__ must be [{identifier!r}] (the slave "
                           f"class the entry module binds), got {names!r}")
    members[f"resources/{spec.slave_module}_impl.py"] = script
    members[entry] = ENTRY_MODULE.read_bytes()


def _installed_pythonfmu() -> Path:
    """The folder of the installed ``pythonfmu`` package (its distribution's files)."""
    from importlib.metadata import PackageNotFoundError, distribution

    try:
        init = Path(str(distribution("pythonfmu").locate_file("pythonfmu/__init__.py")))
    except PackageNotFoundError:
        raise RuntimeError("pythonfmu is not installed (pip install -e '.[test]')") from None
    return init.resolve().parent


#: The installed ``pythonfmu`` modules once :func:`pythonfmu_builder` has loaded them:
#: every later build puts these same objects back, so that a slave module imported by one
#: build still derives from the builder's ``Fmi2Slave`` in the next.
_INSTALLED_MODULES: dict[str, ModuleType] = {}


def _pythonfmu_modules() -> dict[str, ModuleType]:
    """The ``pythonfmu`` package and its submodules in ``sys.modules``."""
    return {name: module for name, module in sys.modules.items()
            if name == "pythonfmu" or name.startswith("pythonfmu.")}


def _load_installed(installed: Path) -> None:
    """Put the installed ``pythonfmu`` (folder ``installed``) into ``sys.modules``."""
    if _INSTALLED_MODULES:
        sys.modules.update(_INSTALLED_MODULES)
        return
    spec = importlib.util.spec_from_file_location(
        "pythonfmu", installed / "__init__.py", submodule_search_locations=[str(installed)])
    if spec is None or spec.loader is None:
        raise RuntimeError(f"cannot load pythonfmu from {installed}")
    package = importlib.util.module_from_spec(spec)
    sys.modules["pythonfmu"] = package
    try:
        spec.loader.exec_module(package)
        importlib.import_module("pythonfmu.builder")
    except BaseException:
        for name in _pythonfmu_modules():
            del sys.modules[name]
        raise


@contextmanager
def pythonfmu_builder() -> Iterator[Any]:
    """pythonfmu's ``FmuBuilder`` from the installed package, with that package as
    ``pythonfmu`` in ``sys.modules`` while the block runs.

    A pythonfmu FMU loaded into this process imports ``pythonfmu`` from its own
    ``resources/`` when no ``pythonfmu`` is imported yet (the copy every FMU bundles,
    without pythonfmu's binaries); a builder imported from that copy would write an FMU
    without ``binaries/``. So the installed package is loaded from its folder when
    ``sys.modules`` holds none (it stays, as an import would leave it) or another copy
    (the copy's modules are put back afterwards: FMU instances of this process keep
    theirs)."""
    installed = _installed_pythonfmu()
    current = sys.modules.get("pythonfmu")
    if current is not None and Path(current.__file__ or "").resolve().parent == installed:
        yield importlib.import_module("pythonfmu.builder").FmuBuilder
        return
    saved = _pythonfmu_modules()
    for name in saved:
        del sys.modules[name]
    _load_installed(installed)
    try:
        yield importlib.import_module("pythonfmu.builder").FmuBuilder
    finally:
        _INSTALLED_MODULES.update(_pythonfmu_modules())
        if saved:
            for name in _pythonfmu_modules():
                del sys.modules[name]
            sys.modules.update(saved)


def build_pythonfmu(spec: PythonFmu, dest_dir: Path) -> Path:
    """Build the FMU of ``spec`` into ``dest_dir``; return its path (pythonfmu's builder
    from the installed package: :func:`pythonfmu_builder`)."""
    identifier = spec.slave_module  # provisional, read back from pythonfmu's output below
    with tempfile.TemporaryDirectory(prefix="ehss_pythonfmu_") as tmp, \
            pythonfmu_builder() as builder:
        staging = Path(tmp) / "stage"
        staging.mkdir()
        script = staging / f"{spec.slave_module}.py"
        shutil.copyfile(spec.slave_script, script)
        _stage_core(spec, staging / spec.core_package)
        extra = []
        for name, data in {START_VALUES: start_values_json(spec.table),
                           **spec.resources}.items():
            (staging / name).write_bytes(data)
            extra.append(staging / name)
        live = _forget(staging, (spec.slave_module, spec.core_package))
        try:
            built = Path(builder.build_FMU(
                script, dest=Path(tmp) / "out", project_files=[staging / spec.core_package,
                                                                 *extra], **spec.options))
        finally:
            _forget(staging, (spec.slave_module, spec.core_package))
            sys.modules.update(live)
        members = read_fmu_members(built)
    identifier = built.stem
    xml = members.pop("modelDescription.xml")
    _install_entry(members, spec, identifier)
    _install_shim(members, identifier, spec.table)
    members.update(documentation_members(
        spec.table, None, identifier, spec.table.description, package_info(),
        spec.experiment, needs_python=True,
        extra_licenses={PYTHONFMU_LICENSE_MEMBER: pythonfmu_license()}))
    guid = model_guid(identifier.encode(), *_digest_parts(spec.table, members))
    members["modelDescription.xml"] = pythonfmu_model_description(xml, spec.table, guid,
                                                                  spec.experiment)
    return write_fmu(Path(dest_dir) / f"{identifier}.fmu", members)
