"""The one schema engine of the project's declarative files: scenarios, presets, sweeps.

Nothing in these files is evaluated as code: :func:`read_toml` reads a file, and values
are checked against these node types and copied. Every problem names the dotted key and
says what was expected; an unknown key comes with the nearest valid one (``difflib``).
Problems are collected, not raised one by one, so a file with three mistakes reports
three.
"""

from __future__ import annotations

import copy
import difflib
import math
import os
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from stat import S_ISREG
from typing import Any

from orchestration.errors import UserInputError, shown

#: The largest scenario, preset or sweep file read, bytes (the shipped ones are < 4 kB).
MAX_TOML_BYTES = 1 << 20
#: The deepest nesting of arrays and tables in such a file (the shipped ones use 3).
MAX_DEPTH = 16


#: Parsed files by (path, modification time, size): a file read again unchanged (the
#: scenario of every run of a sweep or a tuning) is parsed once. Bounded: the oldest entry
#: goes first.
_PARSED: dict[tuple[str, int, int], dict[str, Any]] = {}
_PARSED_MAX = 64


def read_toml(path: Path) -> dict[str, Any]:
    """Parse a TOML file; a missing, unreadable, oversized, binary, malformed or too deeply
    nested file is a one-line ``UserInputError`` naming it (see :data:`MAX_TOML_BYTES` and
    :data:`MAX_DEPTH`). Returns a fresh dict each call (the caller may change it); an
    unchanged file is parsed once (:data:`_PARSED`)."""
    path = Path(path)
    try:
        stat = path.stat()
    except OSError:
        stat = None
    if stat is not None and stat_is_file(stat):
        key = (str(path), stat.st_mtime_ns, stat.st_size)
        doc = _PARSED.get(key)
        if doc is None:
            doc = _read_toml(path)
            if len(_PARSED) >= _PARSED_MAX:
                del _PARSED[next(iter(_PARSED))]
            _PARSED[key] = doc
        return copy.deepcopy(doc)
    return _read_toml(path)


def stat_is_file(stat: os.stat_result) -> bool:
    """Whether ``stat`` is that of a regular file."""
    return S_ISREG(stat.st_mode)


def _read_toml(path: Path) -> dict[str, Any]:
    """:func:`read_toml` without the cache."""
    try:
        if path.is_dir():
            raise UserInputError(f"{path}: is a directory, expected a TOML file")
        if path.exists() and not path.is_file():
            raise UserInputError(f"{path}: is not a regular file, expected a TOML file")
        with open(path, "rb") as handle:
            data = handle.read(MAX_TOML_BYTES + 1)
    except FileNotFoundError:
        raise UserInputError(f"{path}: file not found") from None
    except OSError as exc:
        raise UserInputError(f"{path}: cannot read the file ({exc.strerror})") from None
    if len(data) > MAX_TOML_BYTES:
        raise UserInputError(f"{path}: larger than the limit of {MAX_TOML_BYTES >> 20} MiB "
                             f"for a TOML file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UserInputError(f"{path}: not a UTF-8 text file (byte {exc.start} cannot be "
                             f"decoded), expected TOML") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UserInputError(f"{path}: malformed TOML: {exc}") from None
    except RecursionError:
        raise UserInputError(f"{path}: arrays or tables nested more than {MAX_DEPTH} levels "
                             f"deep") from None
    deep = too_deep(doc)
    if deep is not None:
        raise UserInputError(f"{path}: key {shown(deep)}: arrays or tables nested more than "
                             f"{MAX_DEPTH} levels deep")
    return doc


def too_deep(value: Any, limit: int = MAX_DEPTH) -> str | None:
    """The dotted key of the first value nested deeper than ``limit`` arrays and tables in
    ``value``, or None (iterative: a deep value cannot exhaust the stack here)."""
    stack: list[tuple[Any, str, int]] = [(value, "", 0)]
    while stack:
        item, key, depth = stack.pop()
        if depth > limit:
            return key
        if isinstance(item, dict):
            stack.extend((v, f"{key}.{k}" if key else str(k), depth + 1)
                         for k, v in item.items())
        elif isinstance(item, list):
            stack.extend((v, f"{key}[{i}]", depth + 1) for i, v in enumerate(item))
    return None


#: Past this many problems, unknown keys get no suggestion (a message shows a few only).
HINTED_PROBLEMS = 20


@dataclass
class Node:
    """Base of the schema nodes; ``check`` returns the cleaned value or appends problems."""

    required: bool = False
    default: Any = None
    doc: str = ""

    def check(self, value: Any, key: str, problems: list[str]) -> Any:
        raise NotImplementedError

    def describe(self) -> str:
        raise NotImplementedError


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    return shown(value)


@dataclass
class Number(Node):
    """A finite float (integers accepted), optionally bounded: lo < x or lo <= x, x <= hi."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    allow_inf: bool = False

    def describe(self) -> str:
        parts = ["a number"]
        if self.lo is not None:
            parts.append(f"{'>' if self.lo_open else '>='} {self.lo:g}")
        if self.hi is not None:
            parts.append(f"<= {self.hi:g}")
        return " ".join(parts)

    def check(self, value: Any, key: str, problems: list[str]) -> Any:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            problems.append(f"key '{key}': expected {self.describe()}, got {_type_name(value)}")
            return None
        try:
            value = float(value)
        except OverflowError:
            problems.append(f"key '{key}': expected {self.describe()}, got an integer too "
                            f"large for a number")
            return None
        bad = math.isnan(value) or (math.isinf(value) and not self.allow_inf)
        if self.lo is not None and (value < self.lo or (self.lo_open and value == self.lo)):
            bad = True
        if self.hi is not None and value > self.hi:
            bad = True
        if bad:
            problems.append(f"key '{key}': expected {self.describe()}, got {value!r}")
            return None
        return value


@dataclass
class Integer(Node):
    """An integer, optionally bounded below/above."""

    lo: int | None = None
    hi: int | None = None

    def describe(self) -> str:
        if self.lo is not None and self.hi is not None:
            return f"an integer in [{self.lo}, {self.hi}]"
        return "an integer" + (f" >= {self.lo}" if self.lo is not None else "") + (
            f" <= {self.hi}" if self.hi is not None else "")

    def check(self, value: Any, key: str, problems: list[str]) -> Any:
        ok = isinstance(value, int) and not isinstance(value, bool)
        if ok and ((self.lo is not None and value < self.lo)
                   or (self.hi is not None and value > self.hi)):
            ok = False
        if not ok:
            problems.append(f"key '{key}': expected {self.describe()}, got {_type_name(value)}")
            return None
        return value


@dataclass
class String(Node):
    """A string; with ``choices``, one of them; with ``nonempty``, not ``""``."""

    choices: tuple[str, ...] = ()
    nonempty: bool = False

    def describe(self) -> str:
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        return "a non-empty string" if self.nonempty else "a string"

    def check(self, value: Any, key: str, problems: list[str]) -> Any:
        if isinstance(value, str) and "\0" in value:
            problems.append(f"key '{key}': expected {self.describe()} without NUL "
                            f"characters, got {shown(value)}")
            return None
        if not isinstance(value, str) or (self.choices and value not in self.choices) or (
                self.nonempty and not value):
            hint = ""
            if isinstance(value, str) and self.choices and len(value) <= 100:
                near = difflib.get_close_matches(value, self.choices, n=1)
                hint = f" (did you mean '{near[0]}'?)" if near else ""
            problems.append(f"key '{key}': expected {self.describe()}, got "
                            f"{_type_name(value)}{hint}")
            return None
        return value


@dataclass
class Array(Node):
    """An array whose items all match ``item``; at least ``min_len`` and at most
    ``max_len`` items; with ``unique``, no item twice."""

    item: Node = field(default_factory=lambda: Number())
    min_len: int = 0
    max_len: int | None = None
    unique: bool = False

    def describe(self) -> str:
        text = f"an array of {self.item.describe()}"
        if self.min_len:
            text += f" with at least {self.min_len} item{'s' if self.min_len > 1 else ''}"
        if self.max_len is not None:
            text += f"{' and' if self.min_len else ' with'} at most {self.max_len} items"
        return text + (" without repeats" if self.unique else "")

    def check(self, value: Any, key: str, problems: list[str]) -> Any:
        if isinstance(value, list) and self.max_len is not None and len(value) > self.max_len:
            problems.append(f"key '{key}': expected {self.describe()}, got {len(value)} items")
            return None
        if not isinstance(value, list) or len(value) < self.min_len:
            text = shown(value) if isinstance(value, list) else _type_name(value)
            problems.append(f"key '{key}': expected {self.describe()}, got {text}")
            return None
        if self.unique and len({repr(v) for v in value}) != len(value):
            problems.append(f"key '{key}': expected {self.describe()}, got {shown(value)}")
            return None
        return [self.item.check(v, f"{key}[{i}]", problems) for i, v in enumerate(value)]


@dataclass
class Kept(Node):
    """A value kept as it is if ``accepts(value)``; else a problem: expected ``what``."""

    what: str = "a value"
    accepts: Callable[[Any], bool] = field(default=lambda _value: True)

    def describe(self) -> str:
        return self.what

    def check(self, value: Any, key: str, problems: list[str]) -> Any:
        if not self.accepts(value):
            problems.append(f"key '{key}': expected {self.what}, got {_type_name(value)}")
            return None
        return value


def Boolean(**options: Any) -> Kept:
    """true or false."""
    return Kept(what="true or false", accepts=lambda v: isinstance(v, bool), **options)


def Scalar(**options: Any) -> Kept:
    """A TOML scalar kept as it is: a finite number (int kept as int), a boolean or a
    string."""
    return Kept(what="a finite number, boolean or string",
                accepts=lambda v: isinstance(v, bool) or isinstance(v, str) or (
                    isinstance(v, (int, float)) and _finite(v)), **options)


#: Characters no file or folder name may hold on some platform (and the separators).
_NOT_IN_NAMES = frozenset('/\\:*?"<>|')
#: Names Windows reserves for devices (with any extension).
_DEVICE_NAMES = frozenset({"CON", "PRN", "AUX", "NUL", *(f"COM{i}" for i in range(10)),
                           *(f"LPT{i}" for i in range(10))})


def is_file_name(value: Any) -> bool:
    """True for a string usable as one file or folder name on every platform: 1 to 100
    printable characters, none of ``/ \\ : * ? " < > |``, not ``.`` or ``..``, no space
    or dot at either end, no device name of Windows (``NUL``, ``COM1`` ...)."""
    return (isinstance(value, str) and 0 < len(value) <= 100
            and value not in (".", "..") and value == value.strip(" .")
            and all(ch.isprintable() and ch not in _NOT_IN_NAMES for ch in value)
            and value.split(".")[0].upper() not in _DEVICE_NAMES)


def FileName(**options: Any) -> Kept:
    """A name that becomes a file or folder name (:func:`is_file_name`)."""
    return Kept(what="a name usable as a file name (1 to 100 printable characters, none "
                     "of / \\ : * ? \" < > |, not . or .. or a device name)",
                accepts=is_file_name, **options)


def Free(**options: Any) -> Kept:
    """A table whose content its user checks (free keys, nested tables), copied as is."""
    return Kept(what="a table", accepts=lambda v: isinstance(v, dict), **options)


def _finite(value: int | float) -> bool:
    """A finite float, or an int that converts to one."""
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def _is_table(value: Any, key: str, problems: list[str]) -> bool:
    """True if ``value`` is a table; else a problem naming ``key``."""
    if isinstance(value, dict):
        return True
    problems.append(f"key '{key}': expected a table, got {_type_name(value)}")
    return False


#: What a value of a parameter of each FMI type must be, in a message.
_EXPECTED_OF_TYPE = {"Real": "a finite number", "Integer": "an integer",
                     "Boolean": "a boolean"}


@dataclass
class Map(Node):
    """A table of free keys (for example FMU parameter names) with values matching ``value``.

    ``value`` None accepts numbers (int kept as int) and booleans; ``types`` (key -> FMI
    type ``"Real"``, ``"Integer"`` or ``"Boolean"``, for the parameters of the project's
    FMUs) says what a refused value of a known key should have been.
    """

    value: Node | None = None
    types: Callable[[], dict[str, str]] | None = None

    def describe(self) -> str:
        return "a table"

    def check(self, value: Any, key: str, problems: list[str]) -> Any:
        if not _is_table(value, key, problems):
            return None
        out = {}
        for k, v in value.items():
            if self.value is not None:
                out[k] = self.value.check(v, f"{key}.{k}", problems)
            elif isinstance(v, bool) or (isinstance(v, (int, float)) and _finite(v)):
                out[k] = v
            else:
                kind = (self.types() if self.types is not None else {}).get(k)
                wanted = _EXPECTED_OF_TYPE.get(kind, "a finite number or boolean")
                problems.append(f"key '{key}.{k}': expected {wanted}, got {_type_name(v)}")
        return out


@dataclass
class Table(Node):
    """A table with known keys; unknown keys are problems with a suggestion."""

    fields: dict[str, Node] = field(default_factory=dict)

    def describe(self) -> str:
        return "a table"

    def check(self, value: Any, key: str, problems: list[str]) -> Any:
        if not _is_table(value, key, problems):
            return None
        prefix = f"{key}." if key else ""
        out: dict[str, Any] = {}
        for k, v in value.items():
            if k not in self.fields:
                if len(problems) >= HINTED_PROBLEMS:  # no message shows them all anyway
                    problems.append(f"unknown key {shown(prefix + str(k))}")
                    continue
                near = difflib.get_close_matches(k, list(self.fields), n=1, cutoff=0.5)
                hint = f" (did you mean '{prefix}{near[0]}'?)" if near else (
                    f" (expected one of {', '.join(self.fields)})")
                problems.append(f"unknown key {shown(prefix + str(k))}{hint}")
                continue
            out[k] = self.fields[k].check(v, f"{prefix}{k}", problems)
        for k, node in self.fields.items():
            if k in out:
                continue
            if node.required:
                problems.append(f"missing key '{prefix}{k}': expected {node.describe()}")
            elif node.default is not None:
                value = node.default() if callable(node.default) else node.default
                out[k] = node.check(value, f"{prefix}{k}", problems) if isinstance(
                    value, (dict, list)) else value
        return out


@dataclass
class Tagged(Node):
    """A table whose ``type`` key selects one of several :class:`Table` variants."""

    variants: dict[str, Table] = field(default_factory=dict)
    tag: str = "type"

    def describe(self) -> str:
        return f"a table with {self.tag} = " + " | ".join(repr(v) for v in self.variants)

    def check(self, value: Any, key: str, problems: list[str]) -> Any:
        if not isinstance(value, dict):
            problems.append(f"key '{key}': expected {self.describe()}, got {_type_name(value)}")
            return None
        prefix = f"{key}." if key else ""
        kind = String(choices=tuple(self.variants)).check(
            value.get(self.tag), f"{prefix}{self.tag}", problems)
        if kind is None:
            return None
        body = {k: v for k, v in value.items() if k != self.tag}
        out = self.variants[kind].check(body, key, problems)
        if out is not None:
            out[self.tag] = kind
        return out


def nested_set(data: dict, dotted: str, value: Any) -> None:
    """Set ``data['a']['b'] = value`` for ``dotted`` = 'a.b', creating tables on the way."""
    parts = dotted.split(".")
    node = data
    for part in parts[:-1]:
        child = node.get(part)
        if not isinstance(child, dict):
            child = {}
            node[part] = child
        node = child
    node[parts[-1]] = value
