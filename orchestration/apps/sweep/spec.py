"""Sweep files: the declarative TOML format of ``ehss sweep``, loaded and validated.

A sweep file names a base scenario, the controllers, and the parameters to vary. Each
parameter is either a *grid axis* (an explicit list of values, or ``start``/``stop``/``num``)
or a *random variable* (``uniform``, ``normal`` or ``lognormal``, with optional bounds that
truncate it). The runs are the Cartesian product of the grid axes, times ``samples`` draws of
the random variables (plain Monte Carlo or a Latin hypercube), times the controllers. The
same draws are used for every grid point and every controller (common random numbers), so
controllers are compared on identical plants.

Nothing in the file is evaluated as code. It is checked with the project's one schema
engine (:mod:`orchestration.scenario.schema`), as scenario files are: every problem is
collected into one :class:`orchestration.errors.UserInputError` that names the file, each
key, and what was expected. See ``docs/sweep.md`` for the format with examples.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from orchestration.errors import UserInputError, shown
from orchestration.master.limits import count
from orchestration.scenario import schema as sch
from orchestration.scenario.loader import PATH_KEYS

#: Values a grid axis may hold (TOML scalars; floats must be finite).
GridValue = int | float | bool | str

#: Override keys as the master's ``--set`` takes them: dotted identifiers.
_KEY_PATTERN = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")

#: The most runs one sweep file may ask for (grid points x samples x controllers): a
#: million runs of a few seconds is already weeks of one core.
MAX_RUNS = 1_000_000

SAMPLING_METHODS = ("random", "latin_hypercube")
DISTRIBUTIONS = ("uniform", "normal", "lognormal")

SWEEP_SCHEMA = sch.Table(fields={
    "sweep": sch.Table(required=True, fields={
        "name": sch.String(), "description": sch.String(default=""),
        "scenario": sch.String(required=True),
        "controllers": sch.Array(item=sch.String(nonempty=True), unique=True, default=list),
        "samples": sch.Integer(lo=1, hi=MAX_RUNS), "seed": sch.Integer(lo=0, default=0),
        "sampling": sch.String(choices=SAMPLING_METHODS), "set": sch.Free(default=dict)}),
    "parameters": sch.Free(default=dict),
    "output": sch.Table(default=dict, fields={
        "series": sch.Boolean(default=True), "decimate": sch.Integer(lo=1, default=1)}),
    "summary": sch.Table(default=dict, fields={
        "metrics": sch.Array(item=sch.String(nonempty=True), unique=True, default=list),
        "rank_by": sch.String(), "worst": sch.Integer(lo=0, default=5)}),
})

#: A grid axis: ``values = [...]``, or ``start``/``stop``/``num`` (inclusive, linear).
GRID_AXIS = sch.Table(fields={
    "values": sch.Array(item=sch.Scalar(), min_len=1, unique=True),
    "start": sch.Number(), "stop": sch.Number(), "num": sch.Integer(lo=2, hi=MAX_RUNS)})
_GRID_KEYS = tuple(GRID_AXIS.fields)

#: A random variable, by its ``distribution``.
RANDOM_VARIABLE = sch.Tagged(tag="distribution", variants={
    "uniform": sch.Table(fields={"low": sch.Number(required=True),
                                 "high": sch.Number(required=True)}),
    "normal": sch.Table(fields={"mean": sch.Number(required=True),
                                "std": sch.Number(lo=0.0, lo_open=True, required=True),
                                "min": sch.Number(), "max": sch.Number()}),
    "lognormal": sch.Table(fields={"median": sch.Number(lo=0.0, lo_open=True, required=True),
                                   "sigma": sch.Number(lo=0.0, lo_open=True, required=True),
                                   "min": sch.Number(lo=0.0), "max": sch.Number()}),
})


@dataclass(frozen=True)
class GridAxis:
    """A parameter that takes each of ``values`` in turn (one grid axis)."""

    name: str
    values: tuple[GridValue, ...]


@dataclass(frozen=True)
class RandomVariable:
    """A parameter drawn from a distribution, truncated to ``[lower, upper]``.

    ``uniform``: ``a`` = low, ``b`` = high. ``normal``: ``a`` = mean, ``b`` = standard
    deviation. ``lognormal``: ``a`` = median (= exp(mu)), ``b`` = sigma, the standard
    deviation of ln(value). Units are those of the parameter itself (SI); ``b`` of a
    lognormal is dimensionless. ``lower``/``upper`` are -inf/+inf (0/+inf for lognormal)
    when the file gives no bound.
    """

    name: str
    distribution: str
    a: float
    b: float
    lower: float
    upper: float


@dataclass(frozen=True)
class OutputOptions:
    """What each run stores: the time series (every ``decimate``-th row) or only metrics."""

    series: bool = True
    decimate: int = 1


@dataclass(frozen=True)
class SummaryOptions:
    """Summary settings: metrics to tabulate (empty = all), ranking metric, worst-run count."""

    metrics: tuple[str, ...] = ()
    rank_by: str | None = None
    worst: int = 5


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep file. Paths are absolute; ``source`` is the sweep file itself."""

    source: Path
    name: str
    description: str
    scenario: Path
    controllers: tuple[str, ...]
    grid: tuple[GridAxis, ...]
    random: tuple[RandomVariable, ...]
    samples: int
    seed: int
    sampling: str
    fixed: dict[str, Any] = field(default_factory=dict)
    output: OutputOptions = field(default_factory=OutputOptions)
    summary: SummaryOptions = field(default_factory=SummaryOptions)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Every varied parameter, grid axes first, in file order."""
        return tuple(a.name for a in self.grid) + tuple(r.name for r in self.random)

    @property
    def run_count(self) -> int:
        """Number of runs: grid points x samples x controllers."""
        points = math.prod(len(a.values) for a in self.grid)
        return points * self.samples * max(len(self.controllers), 1)


def _grid_axis(name: str, table: dict[str, Any], where: str,
               problems: list[str]) -> GridAxis | None:
    """A grid axis from a validated ``values = [...]`` or ``start``/``stop``/``num``."""
    if "values" in table:
        if any(k in table for k in ("start", "stop", "num")):
            problems.append(f"key '{where}': expected either 'values' or "
                            f"'start'/'stop'/'num', not both")
            return None
        return GridAxis(name, tuple(table["values"]))
    missing = [k for k in ("start", "stop", "num") if k not in table]
    for k in missing:
        problems.append(f"missing key '{where}.{k}': expected "
                        f"{GRID_AXIS.fields[k].describe()}")
    if missing:
        return None
    start, stop, num = table["start"], table["stop"], table["num"]
    if stop <= start:
        problems.append(f"key '{where}.stop': expected a number greater than start "
                        f"({start!r}), got {stop!r}")
        return None
    step = (stop - start) / (num - 1)
    return GridAxis(name, tuple(start + i * step for i in range(num - 1)) + (stop,))


def _random_variable(name: str, table: dict[str, Any], where: str,
                     problems: list[str]) -> RandomVariable | None:
    """A truncated random variable from a validated table; checks bounds for consistency."""
    dist = table["distribution"]
    if dist == "uniform":
        low, high = table["low"], table["high"]
        if high <= low:
            problems.append(f"key '{where}.high': expected a number greater than low "
                            f"({low!r}), got {high!r}")
            return None
        return RandomVariable(name, dist, low, high, low, high)
    a, b = (table["mean"], table["std"]) if dist == "normal" else (table["median"],
                                                                    table["sigma"])
    lower = table.get("min", -math.inf if dist == "normal" else 0.0)
    upper = table.get("max", math.inf)
    if upper <= lower:
        problems.append(f"key '{where}.max': expected a number greater than min "
                        f"({lower!r}), got {upper!r}")
        return None
    rv = RandomVariable(name, dist, a, b, lower, upper)
    from orchestration.apps.sweep.sampling import has_mass  # sampling imports this module

    if not has_mass(rv):
        shape = ", ".join(f"{k} = {table[k]!r}" for k in ("mean", "std", "median", "sigma")
                          if k in table)
        problems.append(f"key '{where}': the {dist} distribution ({shape}) has no "
                        f"probability mass in [{lower!r}, {upper!r}] in double precision; "
                        f"expected bounds where it can be drawn")
        return None
    return rv


def _parameter(name: str, table: Any, fixed: dict[str, Any],
               problems: list[str]) -> GridAxis | RandomVariable | None:
    """One ``[parameters."<key>"]`` table as a grid axis or a random variable."""
    where = f'parameters."{name}"'
    if name in fixed:
        problems.append(f"key '{where}': expected a key not also fixed in sweep.set")
    elif not _KEY_PATTERN.match(name):
        problems.append(f"key '{where}': expected a parameter key such as "
                        f"\"plant.parameters.beta_e\"")
    elif isinstance(table, dict) and "distribution" in table:
        n = len(problems)
        checked = RANDOM_VARIABLE.check(table, where, problems)
        return _random_variable(name, checked, where, problems) if len(problems) == n \
            else None
    elif isinstance(table, dict) and any(k in table for k in _GRID_KEYS):
        n = len(problems)
        checked = GRID_AXIS.check(table, where, problems)
        return _grid_axis(name, checked, where, problems) if len(problems) == n else None
    else:
        problems.append(f"key '{where}': expected a table with 'values', "
                        f"'start'/'stop'/'num' or 'distribution', got {shown(table)}")
    return None


def flatten_keys(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}``: TOML dotted keys and quoted dotted keys alike."""
    flat: dict[str, Any] = {}
    for key, value in table.items():
        full = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten_keys(value, f"{full}."))
        else:
            flat[full] = value
    return flat


def _parameter_tables(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Parameter name -> its spec table; ``[parameters.plant.parameters.m]`` (nested by
    TOML) and ``[parameters."plant.parameters.m"]`` both give ``plant.parameters.m``."""
    specs: dict[str, Any] = {}
    spec_keys = ("distribution", *_GRID_KEYS)
    for key, value in table.items():
        full = f"{prefix}{key}"
        if isinstance(value, dict) and value and not any(k in value for k in spec_keys) \
                and all(isinstance(v, dict) for v in value.values()):
            specs.update(_parameter_tables(value, f"{full}."))
        else:
            specs[full] = value
    return specs


def load_sweep(path: Path | str) -> SweepSpec:
    """Read and validate a sweep file; relative paths in it are relative to the file.

    Raises :class:`UserInputError` (one line: file, every key, expectation) on any problem.
    """
    source = Path(path).resolve()
    problems: list[str] = []
    doc = SWEEP_SCHEMA.check(sch.read_toml(source), "", problems)
    if problems:
        raise UserInputError(str(source), problems)
    sweep, output, summary = doc["sweep"], doc["output"], doc["summary"]

    scenario = (source.parent / sweep["scenario"]).resolve()
    if not scenario.is_file():
        problems.append(f"key 'sweep.scenario': expected the path of an existing scenario "
                        f"file (relative to the sweep file), got {sweep['scenario']!r}")
    fixed = flatten_keys(sweep["set"])
    for key in fixed:
        if not _KEY_PATTERN.match(key):
            problems.append(f"key 'sweep.set.\"{key}\"': expected a scenario key such as "
                            f"\"stop_time\"")
        elif key in PATH_KEYS and isinstance(fixed[key], str):  # relative to the sweep file
            fixed[key] = str((source.parent / fixed[key]).resolve())
    grid: list[GridAxis] = []
    random: list[RandomVariable] = []
    for name, table in _parameter_tables(doc["parameters"]).items():
        parameter = _parameter(name, table, fixed, problems)
        if isinstance(parameter, GridAxis):
            grid.append(parameter)
        elif parameter is not None:
            random.append(parameter)
    drawn = any(isinstance(t, dict) and "distribution" in t
                for t in _parameter_tables(doc["parameters"]).values())
    if not drawn:
        for key in ("samples", "sampling"):
            if key in sweep:
                problems.append(f"key 'sweep.{key}': expected no '{key}' when no parameter "
                                f"has a 'distribution' (a pure grid), got {sweep[key]!r}")
    elif "samples" not in sweep:
        problems.append("missing key 'sweep.samples': expected an integer >= 1 (the number "
                        "of random draws)")
    runs = math.prod(len(a.values) for a in grid) * (sweep.get("samples", 1) if random else 1) \
        * max(len(sweep["controllers"]), 1)
    if runs > MAX_RUNS:
        problems.append(f"key 'parameters': {count(runs)} runs (grid points x samples x "
                        f"controllers), more than the limit of {MAX_RUNS:.0e} of one sweep "
                        f"file (split it into several)")
    rank_by = summary.get("rank_by") or None
    if rank_by and summary["metrics"] and rank_by not in summary["metrics"]:
        problems.append(f"key 'summary.rank_by': expected one of summary.metrics "
                        f"({', '.join(summary['metrics'])}), got {rank_by!r}")
    if problems:
        raise UserInputError(str(source), problems)

    return SweepSpec(
        source=source,
        name=sweep.get("name", source.stem),
        description=sweep["description"],
        scenario=scenario,
        controllers=tuple(sweep["controllers"]),
        grid=tuple(grid),
        random=tuple(random),
        samples=sweep.get("samples", 1),
        seed=sweep["seed"],
        sampling=sweep.get("sampling", "random"),
        fixed=fixed,
        output=OutputOptions(series=output["series"], decimate=output["decimate"]),
        summary=SummaryOptions(metrics=tuple(summary["metrics"]), rank_by=rank_by,
                               worst=summary["worst"]),
    )
