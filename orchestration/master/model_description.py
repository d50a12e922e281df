"""FMU model descriptions, read once, and the load-time checks of a system against them.

:func:`cached_model_description` is the one reader of ``modelDescription.xml`` (fmpy's, cached by
file, size and time). :func:`check_system` checks a
:class:`~orchestration.master.system.SystemStructure` before anything is instantiated.
Everything is checked before anything is instantiated, and every problem is collected so
that one :class:`~orchestration.errors.UserInputError` reports them all at once:

- the FMU file is a zip archive of sane size with a ``modelDescription.xml``
  (:func:`archive_problem`, before fmpy reads it), FMI 2.0 or 3.0 with Co-Simulation
  support or FMI 1.0 co-simulation stand-alone (fmpy's reader gives an FMI 1.0 parameter,
  ``variability="parameter"``, causality parameter and variability fixed, so the checks
  below hold for both; an FMI 3.0 FMU's Float64 and Int32 variables are checked as FMI
  2.0's Real and Integer ones: :class:`Fmi3Variable`),
  with a shared library for this platform that is one (:func:`binary_problem`);
- each connected variable exists (after the component's name map), is Real, and goes
  from an output to an input; each scenario action targets a Real input;
- each parameter exists and may be set, and its value fits the variable
  (:func:`value_problem`: its type, the fmi2Integer range, the declared min and max), so
  a third-party FMU gets the same checks as the project's own;
- an FMU with model rules (:mod:`.rules`, handed in by model identifier) also gets
  its own accept rules, and, for a run of a given step, the step it refuses and the
  work limits (:mod:`.limits`).
"""

from __future__ import annotations

import difflib
import hashlib
import math
import os
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from stat import S_ISREG
from typing import Any

from orchestration.errors import UserInputError, shown
from orchestration.master.limits import DEFAULT_LIMITS, Limits
from orchestration.master.rules import NO_RULES, ModelRules, Problem
from orchestration.master.system import SystemStructure

#: The largest FMU archive content extracted (the sum of its uncompressed files), bytes.
MAX_FMU_UNZIPPED = 2 << 30
#: The largest ``modelDescription.xml`` read, bytes.
MAX_MODEL_DESCRIPTION = 64 << 20
#: The FMI versions whose co-simulation FMUs the master runs (1.0: fmpy's FMU1Slave,
#: :class:`~orchestration.master.fmi.Instance1`).
FMI_VERSIONS = ("2.0", "1.0", "3.0")
#: fmi2ValueReference is a C unsigned int (fmiValueReference too).
FMI2_VALUE_REFERENCE_MAX = 2 ** 32 - 1
#: fmi2Integer is a C int: the values an Integer parameter can take.
FMI2_INTEGER_RANGE = (-(2 ** 31), 2 ** 31 - 1)
#: The first bytes of a shared library, per fmpy platform (ELF, PE, Mach-O 64-bit).
_LIBRARY_MAGIC = {"linux64": (b"\x7fELF\x02",), "linux32": (b"\x7fELF\x01",),
                  "win64": (b"MZ",), "win32": (b"MZ",),
                  "darwin64": (b"\xcf\xfa\xed\xfe", b"\xca\xfe\xba\xbe")}


@dataclass
class FmuInfo:
    """What the master needs from one FMU's ``modelDescription.xml``; ``negated``: the
    FMI 1.0 negated aliases, which the master neither sets, connects nor records."""

    path: Path
    model_description: object
    variables: dict[str, object]
    negated: frozenset[str] = frozenset()

    @property
    def guid(self) -> str:
        return self.model_description.guid

    @property
    def model_identifier(self) -> str:
        return self.model_description.coSimulation.modelIdentifier

    @property
    def sha256(self) -> str:
        """The SHA-256 hex digest of the FMU file as it is now (:func:`sha256_of`)."""
        return sha256_of(self.path)


#: Digests by (path, modification time, size): an unchanged file is hashed once.
_DIGESTS: dict[tuple[str, int, int], str] = {}


def sha256_of(path: Path) -> str:
    """SHA-256 hex digest of a file (remembered per file version: path, mtime, size)."""
    stat = os.stat(path)
    key = (str(path), stat.st_mtime_ns, stat.st_size)
    if key not in _DIGESTS:
        _DIGESTS[key] = _sha256(path)
    return _DIGESTS[key]


def _sha256(path: Path) -> str:
    """:func:`sha256_of`, computed."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


_CACHE: dict[tuple[str, int, int], object] = {}


def cached_model_description(path: Path) -> object:
    """fmpy's model description of ``path``, cached by (path, mtime, size).

    Not validated (``fmpy.validation.validate_fmu`` does that); unreadable files raise
    what fmpy raises.
    """
    from fmpy import read_model_description

    path = Path(path)
    stat = path.stat()
    key = (str(path.resolve()), stat.st_mtime_ns, stat.st_size)
    if key not in _CACHE:
        _CACHE[key] = read_model_description(str(path), validate=False)
    return _CACHE[key]


def _bytes(n: int) -> str:
    """``n`` bytes for a message: in GiB, MiB or KiB, three significant digits."""
    for unit, size in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n} bytes"


def archive_problem(path: Path) -> str | None:
    """Why the file ``path`` is not an FMU archive fmpy may open and extract, or None.

    A zip archive no larger than :data:`MAX_FMU_UNZIPPED`, its files no larger than that
    together either (a zip bomb would fill the disk on extraction), none outside the
    archive's folder, with a ``modelDescription.xml`` of at most
    :data:`MAX_MODEL_DESCRIPTION` bytes.
    """
    size = Path(path).stat().st_size
    if size > MAX_FMU_UNZIPPED:
        return (f"the file is {_bytes(size)}, larger than the limit of "
                f"{_bytes(MAX_FMU_UNZIPPED)}")
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as exc:
        return f"not a zip archive ({exc})"
    total = sum(m.file_size for m in members)
    if total > MAX_FMU_UNZIPPED:
        return (f"its files are {_bytes(total)} uncompressed, more than the limit of "
                f"{_bytes(MAX_FMU_UNZIPPED)}")
    outside = [m.filename for m in members
               if m.filename.startswith(("/", "\\")) or ".." in Path(m.filename).parts]
    if outside:
        return f"holds a file outside its folder: {shown(outside[0])}"
    xml = [m for m in members if m.filename == "modelDescription.xml"]
    if not xml:
        return "has no modelDescription.xml"
    if xml[0].file_size > MAX_MODEL_DESCRIPTION:
        return (f"its modelDescription.xml is larger than the limit of "
                f"{MAX_MODEL_DESCRIPTION >> 20} MiB")
    return None


def fmi1_facts(path: Path) -> tuple[str | None, frozenset[str]]:
    """What fmpy's reader leaves out of an FMI 1.0 model description: why the FMU cannot
    run here (a ``CoSimulation_Tool`` implementation couples a simulation tool, which the
    master cannot start: it loads the shared library as a stand-alone slave), or None;
    and the names of its ``alias="negatedAlias"`` variables (each the negation of the
    variable whose value reference it shares: set or got by that reference, it would
    give the other's value)."""
    from lxml import etree

    parser = etree.XMLParser(resolve_entities=False, no_network=True)
    try:
        with zipfile.ZipFile(path) as archive:
            root = etree.fromstring(archive.read("modelDescription.xml"), parser)
    except (zipfile.BadZipFile, KeyError, OSError, etree.XMLSyntaxError):
        return None, frozenset()  # fmpy has read it; nothing more to say
    negated = frozenset(v.get("name") for v in root.iterfind("ModelVariables/ScalarVariable")
                        if v.get("alias") == "negatedAlias")
    if root.find("Implementation/CoSimulation_Tool") is not None:
        return ("is an FMI 1.0 tool coupling FMU (Implementation/CoSimulation_Tool); the "
                "master runs stand-alone co-simulation FMUs (CoSimulation_StandAlone) "
                "only"), negated
    return None, negated


def library_path(model_identifier: str, fmi_version: str = "2.0") -> str:
    """The archive path of an FMU's shared library for this platform (as fmpy loads it:
    FMI 3.0 names the folder by its platform tuple, ``x86_64-linux``)."""
    from fmpy import platform, platform_tuple, sharedLibraryExtension

    folder = platform_tuple if fmi_version.startswith("3.") else platform
    return f"binaries/{folder}/{model_identifier}{sharedLibraryExtension}"


#: An FMI 3.0 variable type -> the FMI 2.0 type the master checks and sets it as.
FMI3_KINDS = {"Float64": "Real", "Int32": "Integer"}


class Fmi3Variable:
    """An FMI 3.0 variable (fmpy's) seen by the master's checks as an FMI 2.0 one: ``type``
    is Real for Float64 and Integer for Int32 (the types whose values the master sets and
    gets; any other keeps its name and is refused as not supported), every other
    attribute fmpy's."""

    def __init__(self, variable: Any) -> None:
        self._variable = variable

    @property
    def type(self) -> str:
        return FMI3_KINDS.get(self._variable.type, self._variable.type)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._variable, name)


def binary_problem(info: FmuInfo) -> str | None:
    """Why ``info``'s FMU has no usable shared library for this platform, or None: the
    file fmpy would load must exist and start as a shared library of this platform does.
    """
    from fmpy import platform

    wanted = library_path(info.model_identifier, info.model_description.fmiVersion)
    try:
        with zipfile.ZipFile(info.path) as archive:
            names = archive.namelist()
            if wanted not in names:
                found = sorted(n for n in names if n.startswith("binaries/") and
                               not n.endswith("/"))
                return (f"has no {wanted} (the model identifier is "
                        f"{shown(info.model_identifier)}; binaries in the FMU: "
                        f"{', '.join(found[:4]) or 'none'})")
            with archive.open(wanted) as handle:
                head = handle.read(8)
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as exc:
        return f"cannot read {wanted} ({exc})"
    magic = _LIBRARY_MAGIC.get(platform, ())
    if magic and not head.startswith(magic):
        return f"{wanted} is not a shared library for {platform}"
    return None


#: Findings of the checks of FMU files by (check, file version): what _cached keeps and
#: the results of read_fmu_info, cleared together.
_CHECKED: dict[tuple[Any, ...], Any] = {}


def _cached(check: Any, subject: Any) -> Any:
    """``check(subject)`` for an FMU file (``subject`` or its ``path``), once per file
    version (path, mtime, size), as :func:`cached_model_description` reads it once."""
    path = Path(getattr(subject, "path", subject))
    stat = path.stat()
    key = (check.__name__, str(path.resolve()), stat.st_mtime_ns, stat.st_size)
    if key not in _CHECKED:
        _CHECKED[key] = check(subject)
    return _CHECKED[key]


def read_fmu_info(path: Path, problems: list[str], label: str,
                  binaries: bool = False) -> FmuInfo | None:
    """Read an FMU's model description; append a problem and return None if unusable.

    ``binaries``: also require a shared library for this platform
    (:func:`binary_problem`; not needed to read the model description). Cached per
    file version with the checks (:data:`_CHECKED`): the info, or the problem with a
    placeholder for ``label``; an FMU file read again unchanged (every run of a sweep)
    is read and checked once.
    """
    path = Path(path)
    try:
        stat = path.stat()
    except OSError:
        stat = None
    if stat is None or not S_ISREG(stat.st_mode):
        problems.append(f"{label}: FMU file {path} not found (run `ehss build`?)")
        return None
    key = ("read_fmu_info", str(path), stat.st_mtime_ns, stat.st_size, binaries)
    found = _CHECKED.get(key)
    if found is None:
        found_problems: list[str] = []
        found = (_read_fmu_info(path, found_problems, "\0", binaries),
                 found_problems[0] if found_problems else None)
        _CHECKED[key] = found
    info, problem = found
    if problem is not None:
        problems.append(problem.replace("\0", label, 1))
    return info


def _read_fmu_info(path: Path, problems: list[str], label: str,
                   binaries: bool) -> FmuInfo | None:
    """:func:`read_fmu_info` of a file that exists, without the cache."""
    broken = _cached(archive_problem, path)
    if broken is not None:
        problems.append(f"{label}: {path} is not a usable FMU: {broken}")
        return None
    try:
        md = cached_model_description(path)
    except Exception as exc:  # noqa: BLE001 - any unreadable archive is a user problem
        problems.append(f"{label}: {path} is not a readable FMU ({exc})".replace("\n", " "))
        return None
    if md.fmiVersion not in FMI_VERSIONS:
        problems.append(f"{label}: {path} is FMI {md.fmiVersion}, expected FMI 2.0, 3.0 or "
                        "1.0 co-simulation")
        return None
    if md.coSimulation is None:
        problems.append(f"{label}: {path} is an FMI 1.0 model exchange FMU; the master "
                        "runs co-simulation FMUs only" if md.fmiVersion == "1.0" else
                        f"{label}: {path} does not support Co-Simulation")
        return None
    negated: frozenset[str] = frozenset()
    if md.fmiVersion == "1.0":
        tool, negated = _cached(fmi1_facts, path)
        if tool is not None:
            problems.append(f"{label}: {path} {tool}")
            return None
    wrap = Fmi3Variable if md.fmiVersion == "3.0" else (lambda v: v)
    info = FmuInfo(path, md, {v.name: wrap(v) for v in md.modelVariables}, negated)
    if len(info.variables) != len(md.modelVariables):
        problems.append(f"{label}: {path} declares a variable name twice")
        return None
    bad = next((v for v in md.modelVariables
                if not (isinstance(v.valueReference, int)
                        and 0 <= v.valueReference <= FMI2_VALUE_REFERENCE_MAX)), None)
    if bad is not None:
        problems.append(f"{label}: {path}: variable {shown(bad.name)} has valueReference "
                        f"{shown(bad.valueReference)}, expected an fmi2ValueReference "
                        f"(0 .. {FMI2_VALUE_REFERENCE_MAX})")
        return None
    if binaries:
        broken = _cached(binary_problem, info)
        if broken is not None:
            problems.append(f"{label}: {path} cannot be loaded here: it {broken}"
                            if broken.startswith("has") else
                            f"{label}: {path} cannot be loaded here: {broken}")
            return None
    return info


def _declared(var: Any, attribute: str) -> float | None:
    """The variable's (else its declared type's) ``min`` or ``max`` as a float, or None."""
    value = getattr(var, attribute, None)
    if value is None and getattr(var, "declaredType", None) is not None:
        value = getattr(var.declaredType, attribute, None)
    try:
        return None if value is None else float(value)
    except (TypeError, ValueError):
        return None


def value_problem(var: Any, value: Any) -> str | None:
    """Why the FMU variable ``var`` cannot take ``value`` as a start value, or None.

    Real: a finite number; Integer and Enumeration: an integer in the fmi2Integer range
    (an Enumeration one of its items); Boolean: true or false; and within the declared
    ``min`` and ``max`` (of the variable or its declared type).
    """
    kind = var.type
    if kind == "Boolean":
        ok = isinstance(value, bool) or (isinstance(value, int) and value in (0, 1))
        return None if ok else f"expected true or false, got {shown(value)}"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return f"expected a number, got {shown(value)}"
    if kind == "Real":
        try:
            number = float(value)
        except OverflowError:
            return "expected a number, got an integer too large for one"
        if not math.isfinite(number):
            return f"expected a finite number, got {number!r}"
    elif kind in ("Integer", "Enumeration"):
        if isinstance(value, float) and not value.is_integer():
            return f"expected an integer, got {shown(value)}"
        number = int(value)
        lo, hi = FMI2_INTEGER_RANGE
        if not lo <= number <= hi:
            return f"expected an integer in [{lo}, {hi}] (fmi2Integer), got {shown(number)}"
        items = getattr(getattr(var, "declaredType", None), "items", None) or []
        if kind == "Enumeration" and items:
            values = sorted({int(item.value) for item in items})
            if number not in values:
                return f"expected one of {', '.join(map(str, values))}, got {number}"
    else:
        return f"type {kind} is not supported"
    lo, hi = _declared(var, "min"), _declared(var, "max")
    if lo is not None and number < lo:
        return f"expected >= {_bound_text(kind, lo)} (the FMU's declared min), got {number!r}"
    if hi is not None and number > hi:
        return f"expected <= {_bound_text(kind, hi)} (the FMU's declared max), got {number!r}"
    return None


def _bound_text(kind: str, bound: float) -> str:
    """A declared ``min`` or ``max`` as a message shows it: an Integer's or Enumeration's
    as an integer (``2``, not ``2.0``), a Real's as Python writes the float."""
    if kind != "Real" and bound.is_integer():
        return str(int(bound))
    return repr(bound)


SETTABLE_CAUSALITIES = ("parameter", "input")


def _as_declared(var: Any, value: Any) -> Any:
    """``value`` as the master sets it on ``var`` (Real: float, Integer: int)."""
    if var.type == "Real":
        return float(value)
    if var.type in ("Integer", "Enumeration"):
        return int(value)
    return value


def check_system(system: SystemStructure,
                 action_targets: dict[str, list[str]] | None = None,
                 context: str = "system", grid: tuple[int, float] | None = None,
                 limits: Limits = DEFAULT_LIMITS,
                 rules: Mapping[str, ModelRules] = NO_RULES) -> dict[str, FmuInfo]:
    """Check ``system`` (and action targets: component -> canonical input names).

    ``rules``: model identifier -> the :class:`~.rules.ModelRules` of such FMUs, applied
    to their parameter values after the generic checks. ``grid`` = (n_steps, step in s)
    of a run also checks what those FMUs refuse of that step, and the work limits of
    ``limits``. Returns the :class:`FmuInfo` of every
    component. Raises one ``UserInputError`` listing every problem, each naming the
    component and variable, prefixed by ``context`` (for example the scenario file).
    """
    problems: list[str] = []
    infos: dict[str, FmuInfo] = {}
    for name, comp in system.components.items():
        info = read_fmu_info(comp.fmu_path, problems, f"{name}", binaries=True)
        if info is not None:
            infos[name] = info
    #: problems of parameter values written in another file than ``context`` (a preset)
    elsewhere: dict[str, list[str]] = {}

    def parameter_problem(comp_name: str, canonical: str | None, text: str) -> None:
        """A refused parameter value, reported at the file and key it is written in
        (``Component.sources``), else under ``context``."""
        comp = system.components[comp_name]
        where = f"parameter {comp_name}.{canonical}" if canonical \
            else f"parameters of {comp_name}"
        source = comp.sources.get(canonical) if canonical else None
        if source is None:
            problems.append(f"{where}: {text}")
            return
        file, key = source
        line = f"key '{key}': {where}: {text}"
        if file == str(context):
            problems.append(line)
        else:
            elsewhere.setdefault(file, []).append(line)

    def lookup(comp_name: str, canonical: str, what: str,
               report: Any = None) -> object | None:
        report = report or (lambda text: problems.append(f"{what}: {text}"))
        if comp_name not in system.components:
            report(f"no component named {comp_name!r}")
            return None
        if comp_name not in infos:
            return None
        comp = system.components[comp_name]
        fmu_name = comp.fmu_name(canonical)
        var = infos[comp_name].variables.get(fmu_name)
        if var is None:
            mapped = f" (mapped to {fmu_name!r})" if fmu_name != canonical else ""
            near = difflib.get_close_matches(fmu_name, infos[comp_name].variables, 1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            report(f"{comp.fmu_path.name} has no variable {canonical!r}{mapped}{hint}")
        elif var.name in infos[comp_name].negated:
            report(f"{comp.fmu_path.name}: {var.name!r} is an FMI 1.0 negatedAlias (the "
                   f"negation of the variable of value reference {var.valueReference}); "
                   "use that variable")
            return None
        return var

    inputs_fed: dict[tuple[str, str], str] = {}
    for conn in system.connections:
        src = lookup(conn.source, conn.source_var, f"connection {conn}")
        dst = lookup(conn.target, conn.target_var, f"connection {conn}")
        for var, role, expected in ((src, "source", "output"), (dst, "target", "input")):
            if var is None:
                continue
            if var.type != "Real":
                problems.append(f"connection {conn}: {role} {var.name!r} is {var.type}, "
                                f"expected Real")
            if var.causality != expected:
                problems.append(f"connection {conn}: {role} {var.name!r} has causality "
                                f"{var.causality}, expected {expected}")
        key = (conn.target, conn.target_var)
        if key in inputs_fed:
            problems.append(f"connection {conn}: input already fed by {inputs_fed[key]}")
        inputs_fed[key] = str(conn)

    for comp_name, targets in (action_targets or {}).items():
        for canonical in targets:
            var = lookup(comp_name, canonical, f"input {comp_name}.{canonical}")
            if var is None:
                continue
            if var.type != "Real" or var.causality != "input":
                problems.append(f"input {comp_name}.{canonical}: expected a Real input, "
                                f"found {var.type} {var.causality}")
            if (comp_name, canonical) in inputs_fed:
                problems.append(f"input {comp_name}.{canonical}: driven by the scenario and "
                                f"by {inputs_fed[(comp_name, canonical)]}")

    inner = 0
    for comp_name, comp in system.components.items():
        refused: list[Problem] = []
        for canonical, value in comp.parameters.items():
            def report(text: str, canonical: str = canonical,
                       found: list[Problem] = refused) -> None:
                found.append((canonical, text))

            var = lookup(comp_name, canonical, "", report)
            if var is None:
                continue
            if var.causality not in SETTABLE_CAUSALITIES or var.variability == "constant":
                report(f"has causality {var.causality} and variability {var.variability}, "
                       f"expected a settable parameter")
            problem = value_problem(var, value)
            if problem is not None:
                report(problem)
        model = rules.get(infos[comp_name].model_identifier) if comp_name in infos else None
        if model is not None and not refused:  # the model's rules need the right types
            given = {k: _as_declared(infos[comp_name].variables[comp.fmu_name(k)], v)
                     for k, v in comp.parameters.items()}
            refused = model.value_problems(comp_name, given)
            if grid is not None and not refused:
                inner += model.inner_steps(comp_name, given, grid[1], refused)
        for canonical, text in refused:
            parameter_problem(comp_name, canonical, text)

    if grid is not None and not problems and not elsewhere:
        problem = limits.inner_steps_problem(grid[0] * inner)
        if problem is not None:
            problems.append(problem)
    if problems or elsewhere:
        raise _refusal(str(context), problems, elsewhere)
    return infos


def _refusal(context: str, problems: list[str], elsewhere: dict[str, list[str]]
             ) -> UserInputError:
    """One error for every problem: labelled with the one file they are all in, else
    with ``context`` and each other file before its problems."""
    if not problems and len(elsewhere) == 1:
        (file, found), = elsewhere.items()
        return UserInputError(file, found)
    return UserInputError(context, [
        *problems, *(f"{file}: {line}" for file, found in elsewhere.items() for line in found)])


def output_names(system: SystemStructure, infos: dict[str, FmuInfo]) -> dict[str, list[str]]:
    """Per component (stepping order), the canonical names of its FMU's Real outputs (what
    a run can record; FMI 1.0 negated aliases left out), from the ``infos``
    :func:`check_system` returns."""
    out: dict[str, list[str]] = {}
    for name in system.stepping_order():
        reverse = {v: k for k, v in system.components[name].name_map.items()}
        out[name] = [reverse.get(v.name, v.name)
                     for v in infos[name].variables.values()
                     if v.causality == "output" and v.type == "Real"
                     and v.name not in infos[name].negated]
    return out


def run_value(system: SystemStructure, infos: Mapping[str, FmuInfo], component: str,
              canonical: str) -> Any:
    """The value a run of ``system`` gives the variable ``canonical`` of ``component``:
    its parameter value, else the start value its FMU declares (in ``infos``, as
    :func:`check_system` returns them) as a float; None without such a component, variable
    or numeric start value."""
    comp = system.components.get(component)
    if comp is None:
        return None
    if canonical in comp.parameters:
        return comp.parameters[canonical]
    info = infos.get(component)
    var = info.variables.get(comp.fmu_name(canonical)) if info is not None else None
    try:
        return float(var.start) if var is not None and var.start is not None else None
    except (TypeError, ValueError):
        return None
