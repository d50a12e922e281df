"""Seeded mutations of the shipped scenarios, and the checks of one ``ehss`` run on them.

:func:`cases` turns ``scenarios/*.toml`` into ``n`` mutated files, reproducibly from a
seed: one to three mutations each, of a random key of the document (delete it, change its
type, give it a huge, tiny, negative, zero, NaN or infinite number, a hostile string, an
unknown sibling, a deep nesting) or of the file's text (truncate it, flip bytes, splice
in binary junk), or the file unchanged with hostile ``--set`` options. Before mutating,
each base scenario gets a short ``stop_time`` (``cap`` s) and acceptance windows inside
it, and the FMUs under test, so that a mutation that passes validation runs briefly.

:func:`check_outcome` is what the fuzz test asserts of every case: no exception out of
``main`` (a traceback), an exit status of 0, 1 or 2, and for 2 one printable line of at
most :data:`~orchestration.errors.MAX_MESSAGE` characters after the prefix.
"""

from __future__ import annotations

import copy
import math
import random
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from orchestration.errors import MAX_MESSAGE

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "scenarios").glob("*.toml"))


class Raw(str):
    """TOML text emitted as it is (deep nestings that a recursive writer cannot write)."""


HUGE = [1e308, -1e308, 10 ** 400, -(10 ** 30), 2 ** 31, 2 ** 63, 1e12, 1e30, 7e10]
TINY = [1e-300, 5e-324, 1e-12, -1e-300, 1e-9]
SPECIAL = [math.nan, math.inf, -math.inf, 0, 0.0, -1, -1.0, -0.5, True, False, 1, 3, 7]
STRINGS = ["", " ", "../../escape", "/tmp/absolute", "a/b", "..", "nul", "$\\frac{a}{b}$",
           "$x$", "x" * 5000, "\u00e9\u4e2d\U0001f600", "with\nnewline", "tab\there",
           "\x1b[2J", "'; rm -rf /", "{name}", "%s%s%n", "paper_asmc", "gauss-seidel",
           "sine", "table", "asmc", "pid", "C:\\Windows\\System32", "\\\\server\\share",
           "scenarios/paper_no_load.toml", "CON", "plant.x", "controller.e", "rms_e"]
JUNK = [b"\x00\xff\xfe", bytes(range(256)), b"\x80\x81\x82" * 50, b"[[[[", b"= = =",
        b'"""', b"\xef\xbb\xbf"]


@dataclass
class Case:
    """One fuzz case: the file's bytes, extra CLI options, what was done (for messages)."""

    index: int
    text: bytes
    options: list[str] = field(default_factory=list)
    command: str = "run"
    mutations: list[str] = field(default_factory=list)

    def describe(self) -> str:
        return f"case {self.index}: {', '.join(self.mutations)} {self.options}"


# -- a small TOML writer (inline tables, enough for scenarios) -----------------------------

def _string(text: str) -> str:
    out = []
    for ch in text:
        code = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif code < 0x20 or code == 0x7F:
            out.append(f"\\u{code:04x}")
        elif 0xD800 <= code <= 0xDFFF:
            out.append("?")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _key(key: str) -> str:
    if key and all(c.isalnum() or c in "_-" for c in key) and key.isascii():
        return key
    return _string(key)


def toml_value(value: Any) -> str:
    """``value`` as TOML (tables inline)."""
    if isinstance(value, Raw):
        return str(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"cannot write {type(value)}")


def toml_document(doc: dict[str, Any]) -> str:
    """A top-level table as ``key = value`` lines."""
    return "".join(f"{_key(k)} = {toml_value(v)}\n" for k, v in doc.items())


# -- base documents and mutations --------------------------------------------------------

def base_documents(cap: float, plant_fmu: Path, controller_fmu: Path
                   ) -> list[dict[str, Any]]:
    """The shipped scenarios, shortened to ``cap`` s, acceptance windows inside the run,
    on the given FMUs."""
    docs = []
    for path in SHIPPED:
        doc = tomllib.loads(path.read_text())
        doc["stop_time"] = min(float(doc.get("stop_time", cap)), cap)
        for rule in doc.get("acceptance", []):
            if rule.get("after", 0.0) > cap:
                rule["after"] = cap / 2
            if "before" in rule and rule["before"] > cap:
                rule.pop("before")
        traj = doc.get("trajectory", {})
        for key in ("start_time", "end_time", "move_time", "dwell_time", "duration"):
            if isinstance(traj.get(key), float | int) and traj[key] > cap:
                traj[key] = cap / 4
        if traj.get("type") == "ramp":
            traj["blend_time"] = cap / 10
        doc["fmus"] = {"plant": str(plant_fmu), "controller": str(controller_fmu)}
        # relative preset names and tables resolve beside the shipped file
        doc.setdefault("description", f"fuzz base {path.stem}")
        docs.append(doc)
    return docs


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path of a document (into tables and arrays)."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append(prefix + (k,))
            out.extend(_paths(v, prefix + (k,)))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append(prefix + (i,))
            out.extend(_paths(v, prefix + (i,)))
    return out


def _parent(doc: Any, path: tuple) -> tuple[Any, Any]:
    node = doc
    for part in path[:-1]:
        node = node[part]
    return node, path[-1]


def _new_value(rng: random.Random, old: Any) -> tuple[str, Any]:
    """A replacement for ``old`` and the name of the mutation."""
    kind = rng.choice(["huge", "tiny", "special", "string", "type", "nesting", "scale",
                       "scale", "neighbour"])
    if kind == "huge":
        return kind, rng.choice(HUGE)
    if kind == "tiny":
        return kind, rng.choice(TINY)
    if kind == "special":
        return kind, rng.choice(SPECIAL)
    if kind == "string":
        return kind, rng.choice(STRINGS)
    if kind == "type":
        return kind, rng.choice([[], [1, "a", True], {}, {"x": 1}, "1.0", [old], {"v": old},
                                 Raw("1979-05-27T07:32:00Z"), Raw("0x7fffffff")])
    if kind == "nesting":
        depth = rng.choice([20, 200, 3000])
        return f"nesting {depth}", Raw("[" * depth + "1" + "]" * depth)
    if kind == "scale" and isinstance(old, int | float) and not isinstance(old, bool):
        factor = rng.choice([-1, 0, 1e-6, 1e-3, 0.5, 2, 10, 1e3, 1e6, 1e9])
        return f"scale {factor}", old * factor
    return kind, rng.choice(HUGE + TINY + SPECIAL + STRINGS[:10])


def mutate_document(rng: random.Random, doc: dict[str, Any], done: list[str]) -> None:
    """One structural mutation of ``doc`` (in place); its name appended to ``done``."""
    paths = _paths(doc)
    path = rng.choice(paths)
    parent, key = _parent(doc, path)
    op = rng.random()
    name = ".".join(map(str, path))
    if op < 0.2:
        del parent[key]
        done.append(f"delete {name}")
    elif op < 0.3 and isinstance(parent, dict):
        unknown = rng.choice(["stop_tme", "x" * 300, "\x1b", "", "a.b", "typ", "parameters",
                              f"k{rng.randrange(10 ** 6)}"])
        parent[unknown] = rng.choice(HUGE + STRINGS[:5] + [{}])
        done.append(f"unknown key beside {name}")
    elif op < 0.35 and isinstance(parent, list):
        parent.extend(copy.deepcopy(parent) * rng.choice([1, 5]))
        done.append(f"repeat items of {name}")
    else:
        what, value = _new_value(rng, parent[key])
        parent[key] = value
        done.append(f"{what} at {name}")


def mutate_text(rng: random.Random, text: bytes, done: list[str]) -> bytes:
    """One mutation of the file's bytes."""
    op = rng.choice(["truncate", "flip", "junk", "duplicate_line", "empty"])
    done.append(f"text {op}")
    if op == "truncate":
        return text[:rng.randrange(len(text) + 1)]
    if op == "flip":
        data = bytearray(text)
        for _ in range(rng.randint(1, 8)):
            i = rng.randrange(len(data))
            data[i] = rng.randrange(256)
        return bytes(data)
    if op == "junk":
        i = rng.randrange(len(text) + 1)
        return text[:i] + rng.choice(JUNK) + text[i:]
    if op == "duplicate_line":
        lines = text.splitlines(keepends=True)
        return b"".join(lines + [rng.choice(lines)]) if lines else text
    return b""


SET_KEYS = ["stop_time", "step", "plant.parameters.h_max", "controller.parameters.Ts",
            "controller.parameters.u_max", "plant.parameters.beta_e", "sensors.seed",
            "trajectory.frequency", "controller.algorithm", "name", "fmus.plant",
            "controller.asmc.preset", "acceptance", "plant.parameters.ps", "record.variables",
            "disturbance.force", "plant.rk4_core", "a..b", "", "="]
SET_VALUES = ["1e12", "0", "-1", "nan", "inf", "1e-300", "true", '"../x"', "[]", "[[[1]]]",
              "{a=1}", "0.002", "1e-7", "3", "99999999999999999999", '"asmc"', '"$x$"',
              "'unterminated", ""]


def cases(n: int, seed: int, cap: float, plant_fmu: Path, controller_fmu: Path
          ) -> list[Case]:
    """``n`` fuzz cases from ``seed`` (see the module docstring)."""
    rng = random.Random(seed)
    bases = base_documents(cap, plant_fmu, controller_fmu)
    out = []
    for index in range(n):
        doc = copy.deepcopy(rng.choice(bases))
        done: list[str] = []
        options: list[str] = []
        roll = rng.random()
        if roll < 0.1:  # the file as it is, hostile --set options
            for _ in range(rng.randint(1, 3)):
                options += ["--set", f"{rng.choice(SET_KEYS)}={rng.choice(SET_VALUES)}"]
            done.append("--set only")
            text = toml_document(doc).encode()
        else:
            for _ in range(rng.choice([1, 1, 1, 2, 3])):
                if _paths(doc):
                    mutate_document(rng, doc, done)
            text = toml_document(doc).encode("utf-8", "surrogatepass")
            if roll > 0.9:
                text = mutate_text(rng, text, done)
        command = "compare" if rng.random() < 0.03 else "run"
        if command == "compare":
            options += ["--controllers", rng.choice(["asmc,pid", "smc", "pid,pid"])]
        out.append(Case(index, text, options, command, done))
    return out


def check_outcome(case: Case, code: Any, err: str, raised: BaseException | None) -> list[str]:
    """What is wrong with one case's outcome (empty: nothing)."""
    if raised is not None:
        return [f"{case.describe()}: raised {type(raised).__name__}: {raised}"]
    problems = []
    if code not in (0, 1, 2):
        problems.append(f"{case.describe()}: exit status {code!r}")
    if "Traceback" in err:
        problems.append(f"{case.describe()}: traceback on stderr")
    if code == 2:
        lines = err.strip().splitlines()
        if len(lines) != 1:
            problems.append(f"{case.describe()}: {len(lines)} lines for exit 2: {err[:300]!r}")
        elif len(lines[0]) > MAX_MESSAGE + 40 or not lines[0].isprintable():
            problems.append(f"{case.describe()}: message not one short printable line: "
                            f"{lines[0][:200]!r}")
    return problems
