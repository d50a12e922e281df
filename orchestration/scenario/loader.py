"""Scenario files (``scenarios/*.toml``): schema, loading, overrides and resolution.

A scenario is declarative TOML (see docs/master.md for every key). :func:`load_scenario`
reads a file or takes an already-loaded dict, applies ``--set``-style overrides, validates
everything against :func:`scenario_schema` (collecting every problem into one
:class:`~orchestration.errors.UserInputError` that names the file and the keys) and
returns a :class:`Scenario` with the controller preset and the plant parameter set
merged in. :func:`build_system` turns it into a
:class:`~orchestration.master.system.SystemStructure` and :func:`scenario_inputs` its
trajectory and force profiles into input samples on the time grid: the system and the
actions the master runs.
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from orchestration.errors import UserInputError
from orchestration.master.actions import (
    FORCES,
    TRAJECTORIES,
    trajectory_samples,
)
from orchestration.master.actions.registry import TableFileError
from orchestration.master.algorithm import ALGORITHMS, GAUSS_SEIDEL, exact_steps
from orchestration.master.limits import DEFAULT_LIMITS, MAX_TABLE_BYTES, Limits
from orchestration.master.model_description import read_fmu_info
from orchestration.resources import fmu_file
from orchestration.scenario import schema as sch
from orchestration.scenario.plant_presets import plant_preset
from orchestration.scenario.presets import CONTROLLER_ALGORITHMS, preset_parameters
from orchestration.scenario.profiles import force_node, trajectory_node
from orchestration.scenario.project_models import (
    CONTROLLER,
    PLANT,
    parameter_types,
)
from plant_fmu.core import RK4_CORES as PLANT_RK4_CORES

#: ``[disturbance.spring]`` keys -> plant parameters (Section 4.2 tension spring).
SPRING_PARAMETERS = {"stiffness": "k_spring", "unstretched_position": "x_spring0",
                     "preload": "F_spring0", "t_on": "t_spring_on", "t_off": "t_spring_off"}
#: ``plant.rk4_core`` -> EhssPlant's Integer parameter ``rk4_core`` (docs/plant.md).
RK4_CORES: dict[str, int] = dict(PLANT_RK4_CORES)
#: The plant parameter of the initial position [m]: a scenario that does not set it starts
#: the plant at the trajectory's first value x_d(0) (docs/master.md, "[plant]").
INITIAL_POSITION = "x0"
#: ``[sensors]`` keys are plant parameters of the same name.
SENSOR_PARAMETERS = ("x_res", "x_noise", "p_res", "p_noise", "seed")


def _parameters(kind: str) -> sch.Map:
    """A table of parameters of the project FMU of component ``kind`` (:data:`PLANT` or
    :data:`CONTROLLER`); a refused value says what the
    parameter's type wants (a finite number, an integer, a boolean)."""
    return sch.Map(default=dict, types=lambda: parameter_types(kind))


def _gains_table() -> sch.Table:
    return sch.Table(fields={"preset": sch.FileName(),
                             "parameters": _parameters(CONTROLLER)},
                     default=dict)


ACCEPTANCE = sch.Table(fields={
    "name": sch.String(), "signal": sch.String(), "metric": sch.String(),
    "controllers": sch.Array(item=sch.String(choices=tuple(CONTROLLER_ALGORITHMS))),
    "after": sch.Number(lo=0.0, default=0.0), "before": sch.Number(lo=0.0, allow_inf=True),
    "max_abs": sch.Number(lo=0.0), "min": sch.Number(), "max": sch.Number()})


def scenario_schema() -> sch.Table:
    """The schema of a scenario file (its trajectory and force tables from the registries
    of profiles, so a profile registered later is a valid ``type`` too): built once per
    set of registered profiles."""
    key = (tuple(TRAJECTORIES.profiles), tuple(FORCES.profiles))
    if _SCHEMA.get("key") != key:
        _SCHEMA.update(key=key, schema=_scenario_schema())
    return _SCHEMA["schema"]


_SCHEMA: dict[str, Any] = {}


def _scenario_schema() -> sch.Table:
    """:func:`scenario_schema`, built."""
    return sch.Table(fields={
        "name": sch.FileName(required=True),
        "description": sch.String(default=""),
        "stop_time": sch.Number(lo=0.0, lo_open=True, required=True),
        "step": sch.Number(lo=0.0, lo_open=True, default=0.001),
        "algorithm": sch.String(choices=ALGORITHMS, default=GAUSS_SEIDEL),
        "controller": sch.Table(required=True, fields={
            "algorithm": sch.String(choices=tuple(CONTROLLER_ALGORITHMS), required=True),
            "parameters": _parameters(CONTROLLER),
            **{name: _gains_table() for name in CONTROLLER_ALGORITHMS}}),
        "plant": sch.Table(default=dict, fields={
            "parameter_set": sch.String(), "preset": sch.FileName(),
            "parameters": _parameters(PLANT),
            "rk4_core": sch.String(choices=tuple(RK4_CORES))}),
        "trajectory": trajectory_node(),
        "disturbance": sch.Table(default=dict, fields={
            "spring": sch.Table(fields={
                k: sch.Number(lo=0.0, allow_inf=True) if k.startswith("t_") else sch.Number()
                for k in SPRING_PARAMETERS}),
            "force": sch.Array(item=force_node(), max_len=100, default=list)}),
        "sensors": sch.Table(default=dict, fields={
            "x_res": sch.Number(lo=0.0), "x_noise": sch.Number(lo=0.0),
            "p_res": sch.Number(lo=0.0), "p_noise": sch.Number(lo=0.0),
            "seed": sch.Integer(lo=0, hi=2 ** 31 - 1)}),
        "record": sch.Table(default=dict, fields={
            "variables": sch.Array(item=sch.String(), max_len=1000)}),
        "fmus": sch.Table(default=dict, fields={
            "plant": sch.String(), "controller": sch.String(),
            "plant_name_map": sch.Map(value=sch.String(), default=dict),
            "controller_name_map": sch.Map(value=sch.String(), default=dict)}),
        "acceptance": sch.Array(item=ACCEPTANCE, max_len=100, default=list),
    })


@dataclass
class Scenario:
    """A validated, resolved scenario (every path absolute, presets merged).

    ``step_num / step_den`` is the communication step as an exact ratio of integers and
    ``n_steps`` = stop_time / step exactly (see :mod:`orchestration.master.algorithm`).
    """

    name: str
    description: str
    source: str
    stop_time: float
    step: float
    step_num: int
    step_den: int
    n_steps: int
    algorithm: str
    controller_algorithm: str
    controller_parameters: dict[str, Any]
    plant_parameters: dict[str, Any]
    trajectory: dict[str, Any]
    forces: list[dict[str, Any]]
    record: list[str] | None
    plant_fmu: Path
    controller_fmu: Path
    plant_name_map: dict[str, str]
    controller_name_map: dict[str, str]
    acceptance: list[dict[str, Any]]
    base_dir: Path
    resolved: dict[str, Any] = field(default_factory=dict)
    #: component -> parameter -> (file, key) where its value is written (the scenario, its
    #: preset); a value of the plant's parameter set has none.
    parameter_sources: dict[str, dict[str, tuple[str, str]]] = field(default_factory=dict)
    #: What the scenario asks for that runs but does no work, one line each naming the
    #: file and the key (a spring or force switched on at or after ``stop_time``); the CLI
    #: prints them.
    warnings: list[str] = field(default_factory=list)


#: Keys holding paths: relative to the scenario file in a file, to the cwd in an override.
PATH_KEYS = ("fmus.plant", "fmus.controller", "trajectory.file")


def parse_override(item: str) -> tuple[str, Any]:
    """``'a.b=value'`` -> ('a.b', value), the value read as a TOML value or else a string."""
    if "=" not in item:
        raise UserInputError(f"--set {item!r}: expected KEY=VALUE")
    key, text = item.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise UserInputError(f"--set {item!r}: expected a dotted key like plant.parameters.ps")
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text
    return key, value


def load_scenario(source: str | Path | dict[str, Any],
                  overrides: dict[str, Any] | list[str] | None = None,
                  base_dir: Path | None = None, limits: Limits = DEFAULT_LIMITS,
                  label: str | None = None) -> Scenario:
    """Load, override, validate and resolve a scenario.

    Args:
        source: a TOML file path, or an already-loaded dict (for sweeps and tuning; it is
            deep-copied, never modified).
        overrides: dotted key -> value (``{"plant.parameters.ps": 5e6}``) or a list of
            ``'key=value'`` strings as ``ehss run --set`` takes them; applied before
            validation, so a bad override is reported like a bad file entry.
        base_dir: folder that relative paths (FMUs, CSV tables, presets) are relative to;
            default the file's folder, or the current folder for a dict.
        limits: the work the scenario may ask for (here: the number of steps; the FMU
            checks of the run apply the rest).
        label: for a dict, the file it was read from, which messages name (default: the
            scenario's name).
    """
    if isinstance(source, dict):
        label = label or str(source.get("name", "<scenario>"))
        deep = sch.too_deep(source)
        if deep is not None:
            raise UserInputError(f"{label}: key {deep!r}: arrays or tables nested more than "
                                 f"{sch.MAX_DEPTH} levels deep")
        raw = copy.deepcopy(source)
        base = Path(base_dir) if base_dir is not None else Path.cwd()
    else:
        path = Path(source)
        label = str(path)
        raw = sch.read_toml(path)
        base = Path(base_dir) if base_dir is not None else path.resolve().parent
    command_line: dict[str, str] = {}  # key -> the --set item that gives it
    if isinstance(overrides, list):
        command_line = {parse_override(item)[0]: item for item in overrides}
        overrides = dict(parse_override(item) for item in overrides)
    for key, value in (overrides or {}).items():
        if key in PATH_KEYS and isinstance(value, str) and "\0" not in value:
            value = str(Path(value).resolve())  # an override's path is relative to the cwd
        sch.nested_set(raw, key, value)
    deep = sch.too_deep(raw)
    if deep is not None:
        raise UserInputError(f"{label}: key {deep!r}: arrays or tables nested more than "
                             f"{sch.MAX_DEPTH} levels deep")
    problems: list[str] = []
    data = scenario_schema().check(raw, "", problems)
    if problems:
        raise _refusal(str(label), problems, command_line)
    scenario = _resolve(data, label, base, problems, limits)
    if problems:
        raise _refusal(str(label), problems, command_line)
    for sources in scenario.parameter_sources.values():
        for name, (_file, key) in sources.items():
            item = _given_by(key, command_line)
            if item is not None:
                sources[name] = (f"--set {item}", key)
    return scenario


#: The key a problem of the scenario is about (every problem starts so): ``key 'K': why``
#: or ``unknown key 'K' ...``.
_PROBLEM_KEY = re.compile(r"(?:unknown )?key '([^']*)'")


def _given_by(key: str, command_line: dict[str, str]) -> str | None:
    """The ``--set`` item that gives ``key`` (itself, or a table above it), or None."""
    for given, item in command_line.items():
        if key == given or key.startswith((f"{given}.", f"{given}[")):
            return item
    return None


def _refusal(label: str, problems: list[str], command_line: dict[str, str]
             ) -> UserInputError:
    """One error for ``problems``: each one about a value given on the command line names
    its ``--set KEY=VALUE`` instead of the file ``label`` (which the others name)."""
    in_file: list[str] = []
    given: list[tuple[str, str]] = []
    for problem in problems:
        match = _PROBLEM_KEY.match(problem)
        item = _given_by(match.group(1), command_line) if match else None
        if item is None:
            in_file.append(problem)
        else:
            given.append((item, problem))
    if not given:
        return UserInputError(label, problems)
    lines = [f"--set {item}: {text}" for item, text in given]
    if not in_file:
        return UserInputError(f"--set {given[0][0]}", [given[0][1], *lines[1:]])
    return UserInputError(label, [*in_file, *lines])


def _resolve(data: dict[str, Any], label: str, base: Path, problems: list[str],
             limits: Limits = DEFAULT_LIMITS) -> Scenario:
    steps = exact_steps(0.0, data["stop_time"], data["step"])
    if steps is None:
        problems.append(f"key 'step': {data['step']!r} s does not divide stop_time = "
                        f"{data['stop_time']!r} s into a whole number of steps")
        steps = (0, 1, 1)
    elif steps[0] > limits.max_steps:
        problems.append(limits.steps_problem(steps[0]))
    n_steps, num, den = steps

    ctrl = data["controller"]
    algo = ctrl["algorithm"]
    gains = ctrl.get(algo, {})
    controller_parameters: dict[str, Any] = {}
    for key, given in (("controller.parameters", ctrl["parameters"]),
                       (f"controller.{algo}.parameters", gains.get("parameters", {}))):
        if "algorithm" in given:
            problems.append(f"key '{key}.algorithm': the law is chosen by "
                            f"controller.algorithm (one of {', '.join(CONTROLLER_ALGORITHMS)})"
                            f", not by a parameter")
    # where each value is written (file, key), for the messages of the FMU checks
    controller_sources: dict[str, tuple[str, str]] = {}
    if "preset" in gains:
        preset, preset_path = preset_parameters(gains["preset"], base, algo,
                                                f"controller.{algo}.preset", problems)
        controller_parameters.update(preset)
        if preset_path is not None:
            controller_sources.update({name: (str(preset_path), f"parameters.{name}")
                                       for name in preset})
    for key, given in (("controller.parameters", ctrl["parameters"]),
                       (f"controller.{algo}.parameters", gains.get("parameters", {}))):
        controller_parameters.update(given)
        controller_sources.update({name: (label, f"{key}.{name}") for name in given})
    controller_parameters["algorithm"] = CONTROLLER_ALGORITHMS[algo]
    controller_sources["algorithm"] = (label, "controller.algorithm")

    plant = data["plant"]
    plant_parameters: dict[str, Any] = {}
    plant_sources: dict[str, tuple[str, str]] = {}
    preset = (plant_preset(plant["preset"], base, "plant.preset", problems)
              if "preset" in plant else None)
    parameter_set = plant.get("parameter_set", preset and preset.parameter_set)
    if preset is not None and preset.parameter_set not in (None, parameter_set):
        problems.append(f"key 'plant.parameter_set': {parameter_set!r}, but plant preset "
                        f"{preset.name!r} ({preset.path}) completes {preset.parameter_set!r};"
                        f" expected one of the two")
    if parameter_set is not None:
        plant_parameters.update(_plant_set(parameter_set, problems))
    if preset is not None:
        plant_parameters.update(preset.parameters)
        plant_sources.update({name: (str(preset.path), f"parameters.{name}")
                              for name in preset.parameters})
    plant_parameters.update(plant["parameters"])
    plant_sources.update({name: (label, f"plant.parameters.{name}")
                          for name in plant["parameters"]})
    for table, given, names in (
            ("disturbance.spring", data["disturbance"].get("spring", {}), SPRING_PARAMETERS),
            ("sensors", data["sensors"], {name: name for name in SENSOR_PARAMETERS})):
        for key, name in names.items():
            if key not in given:
                continue
            if name in plant["parameters"]:
                problems.append(f"key 'plant.parameters.{name}': also given as {table}.{key}"
                                f"; expected one of the two")
            plant_parameters[name] = given[key]
            plant_sources[name] = (label, f"{table}.{key}")
    fmus = data["fmus"]

    def fmu_path(key: str, default: str) -> Path:
        return (base / fmus[key]).resolve() if key in fmus else fmu_file(default)

    plant_fmu = fmu_path("plant", "EhssPlant.fmu")
    traj = dict(data["trajectory"])
    if traj["type"] == "table":
        traj["file"] = _table_file(base, traj["file"], "trajectory.file", problems)
    if INITIAL_POSITION not in plant["parameters"] and not problems and _declares(
            plant_fmu, fmus["plant_name_map"].get(INITIAL_POSITION, INITIAL_POSITION)):
        start = _trajectory_start(traj)
        if start is not None:
            plant_parameters[INITIAL_POSITION] = start
            plant_sources[INITIAL_POSITION] = (label, "trajectory")
    _check_spring(plant_parameters, data, problems)
    if parameter_set is not None or preset is not None:
        _check_plant_values(plant_parameters, plant_sources, problems, label)
    if "rk4_core" in plant:  # how EhssPlant integrates, not a physical parameter
        plant_parameters["rk4_core"] = RK4_CORES[plant["rk4_core"]]
        plant_sources["rk4_core"] = (label, "plant.rk4_core")

    if traj["type"] == "multisine":
        n = len(traj["amplitudes"])
        for k in ("frequencies", "phases"):
            if k in traj and len(traj[k]) != n:
                problems.append(f"key 'trajectory.{k}': expected {n} items like amplitudes")
    if traj["type"] == "ramp" and traj["end_time"] - traj["start_time"] < 2 * traj["blend_time"]:
        problems.append("key 'trajectory.end_time': expected end_time - start_time >= "
                        "2 blend_time")
    _check_frequencies(traj, "trajectory", data["step"], problems)
    forces = []
    for i, force in enumerate(data["disturbance"]["force"]):
        force = dict(force)
        if force["type"] == "table":
            force["file"] = _table_file(base, force["file"], f"disturbance.force[{i}].file",
                                        problems)
        _check_frequencies(force, f"disturbance.force[{i}]", data["step"], problems)
        forces.append(force)

    for i, rule in enumerate(data["acceptance"]):
        if ("signal" in rule) == ("metric" in rule):
            problems.append(f"key 'acceptance[{i}]': expected exactly one of signal, metric")
        if not any(k in rule for k in ("max_abs", "min", "max")):
            problems.append(f"key 'acceptance[{i}]': expected a bound max_abs, min or max")
        after, before = rule.get("after", 0.0), rule.get("before", math.inf)
        if before < after:
            problems.append(f"key 'acceptance[{i}].before': expected a window end >= after = "
                            f"{after!r} s, got {before!r} s")
        elif after > data["stop_time"] and algo in rule.get("controllers", (algo,)):
            problems.append(f"key 'acceptance[{i}].after': the window starts at {after!r} s, "
                            f"after the run ends (stop_time = {data['stop_time']!r} s); "
                            f"shorten the window or drop the rules with --set acceptance=[]")

    warnings = _late_events(plant_parameters, plant_sources, forces, data["stop_time"], label)
    return Scenario(
        name=data["name"], description=data["description"], source=label,
        stop_time=data["stop_time"], step=data["step"], step_num=num, step_den=den,
        n_steps=n_steps, algorithm=data["algorithm"], controller_algorithm=algo,
        controller_parameters=controller_parameters, plant_parameters=plant_parameters,
        trajectory=traj, forces=forces, record=data["record"].get("variables"),
        plant_fmu=plant_fmu,
        controller_fmu=fmu_path("controller", "EhssController.fmu"),
        plant_name_map=dict(fmus["plant_name_map"]),
        controller_name_map=dict(fmus["controller_name_map"]),
        acceptance=[rule for rule in data["acceptance"]
                    if algo in rule.get("controllers", CONTROLLER_ALGORITHMS)],
        base_dir=base, resolved=data,
        parameter_sources={CONTROLLER: controller_sources, PLANT: plant_sources},
        warnings=warnings)


def _late_events(plant: dict[str, Any], sources: dict[str, tuple[str, str]],
                 forces: list[dict[str, Any]], stop_time: float, label: str) -> list[str]:
    """One warning per spring or force the scenario switches on at or after ``stop_time``
    [s]: it runs, but that disturbance never acts on the plant."""
    out = []
    t_on = plant.get("t_spring_on")
    if "t_spring_on" in sources and isinstance(t_on, float | int) and t_on >= stop_time:
        out.append(f"{label}: key '{sources['t_spring_on'][1]}': the spring switches on at "
                   f"{t_on!r} s, at or after the end of the run (stop_time = {stop_time!r} "
                   f"s), so it never acts")
    for i, force in enumerate(forces):
        t_on = force.get("t_on")
        if isinstance(t_on, float | int) and t_on >= stop_time:
            out.append(f"{label}: key 'disturbance.force[{i}].t_on': the {force['type']} "
                       f"force switches on at {t_on!r} s, at or after the end of the run "
                       f"(stop_time = {stop_time!r} s), so it never acts")
    return out


def _trajectory_start(trajectory: dict[str, Any]) -> float | None:
    """x_d(0) [m], the trajectory's first value, or None if it cannot be sampled (the
    run's own sampling of the trajectory reports why, naming the key)."""
    try:
        with np.errstate(all="ignore"):
            start = float(trajectory_samples(trajectory, np.zeros(1))[0, 0])
    except (TableFileError, OverflowError, ValueError, ZeroDivisionError):
        return None
    return start if math.isfinite(start) else None


def _declares(fmu: Path, name: str) -> bool:
    """Whether the FMU ``fmu`` has a variable ``name`` (its own name, after the name map);
    True for a file that cannot be read, whose problem the FMU checks of the run report."""
    info = read_fmu_info(fmu, [], "plant")
    return info is None or name in info.variables


def _table_file(base: Path, name: str, key: str, problems: list[str]) -> str:
    """The absolute path of a profile's CSV table ``name`` (relative to ``base``); a
    missing file, or one above :data:`~orchestration.master.limits.MAX_TABLE_BYTES`, is a
    problem."""
    path = (base / name).resolve()
    if not path.is_file():
        problems.append(f"key '{key}': {path} not found")
    elif path.stat().st_size > MAX_TABLE_BYTES:
        problems.append(f"key '{key}': {path} is larger than the limit of "
                        f"{MAX_TABLE_BYTES >> 20} MiB for a table")
    return str(path)


#: Profile keys that hold frequencies, Hz: each must stay below the grid's Nyquist
#: frequency 1 / (2 step), or the sampled profile would alias to another signal.
FREQUENCY_KEYS = ("frequency", "frequencies")


def _check_frequencies(profile: dict[str, Any], key: str, step: float,
                       problems: list[str]) -> None:
    nyquist = 0.5 / step
    for name in FREQUENCY_KEYS:
        values = profile.get(name)
        for j, f in enumerate(values if isinstance(values, list) else [values]):
            if isinstance(f, float) and not f < nyquist:
                where = f"{name}[{j}]" if isinstance(values, list) else name
                problems.append(f"key '{key}.{where}': expected a frequency below the Nyquist "
                                f"frequency {nyquist:g} Hz of the step {step!r} s, got {f!r} "
                                f"Hz")


def _plant_set(name: str, problems: list[str]) -> dict[str, Any]:
    from plant_fmu.parameters import PARAMETER_SETS

    if name not in PARAMETER_SETS:
        problems.append(f"key 'plant.parameter_set': expected one of "
                        f"{', '.join(sorted(PARAMETER_SETS))}, got {name!r}")
        return {}
    return PARAMETER_SETS[name].as_dict()


def _check_spring(values: dict[str, Any], data: dict[str, Any], problems: list[str]
                  ) -> None:
    """A spring the scenario asks for must act in the run: switched on before the run ends,
    and pulling somewhere in the stroke (the tension spring of the plant pulls with
    k_spring (x - x_spring0) + F_spring0 where that is > 0, plant_fmu/physics.py)."""
    from plant_fmu.parameters import PlantParameters

    table = data["disturbance"].get("spring", {})
    names = {name: key for key, name in SPRING_PARAMETERS.items()}
    given = {name for name in names if name in data["plant"]["parameters"]}
    given |= {SPRING_PARAMETERS[key] for key in table}
    if not given & {"k_spring", "F_spring0"}:
        return

    def key(name: str) -> str:
        return (f"disturbance.spring.{names[name]}" if names[name] in table
                else f"plant.parameters.{name}")

    defaults = PlantParameters()
    value = {name: values.get(name, getattr(defaults, name))
             for name in (*names, "x_min", "x_max")}
    if not all(isinstance(v, float | int) and not isinstance(v, bool) for v in value.values()):
        return  # a type problem, reported by the plant's own checks
    k, x0, f0 = value["k_spring"], value["x_spring0"], value["F_spring0"]
    if k == 0.0 and f0 == 0.0 or not k >= 0.0:
        return  # no spring, or a negative stiffness, refused by the plant's own rule
    pull = max(k * (value["x_min"] - x0), k * (value["x_max"] - x0)) + f0
    if not pull > 0.0:
        problems.append(f"key '{key('F_spring0')}': the spring never pulls: k (x - x0) + "
                        f"preload is at most {pull:.6g} N over the stroke [{value['x_min']!r}, "
                        f"{value['x_max']!r}] m; expected a preload or stiffness that pulls "
                        f"somewhere in the stroke")


def _check_plant_values(values: dict[str, Any], sources: dict[str, tuple[str, str]],
                        problems: list[str], label: str = "") -> None:
    """Check the merged plant parameters with the plant's own validation; a refusal names
    the scenario key the value is written at (``sources``), else its plant.parameters key."""
    from plant_fmu.parameters import ParameterError, PlantParameters

    try:  # rk4_core is an FMU setting, not a model parameter (the FMU check has it)
        PlantParameters().with_changes(**{k: v for k, v in values.items() if k != "rk4_core"})
    except ParameterError as exc:
        file, key = sources.get(exc.name, (label, f"plant.parameters.{exc.name}"))
        where = "" if file == label else f"plant preset {file}: "
        if exc.name == INITIAL_POSITION and key == "trajectory":
            reason = str(exc).removeprefix(f"parameter '{exc.name}': ")
            problems.append(f"key 'trajectory': starts at x_d(0) = {values[exc.name]!r} m, "
                            f"where the plant starts when plant.parameters.x0 is not set; "
                            f"x0 {reason}")
        else:
            problems.append(f"{where}key '{key}': {exc}")
    except TypeError as exc:
        problems.append(f"key 'plant.parameters': {exc}")
