"""Hand-made bad files and seeded mutations for every ``ehss`` command, and the judge of
one outcome (tests/support/hostile_run.py runs them and prints the counts).

A :class:`Case` is a command line, the files it needs (written into its own working
folder), the exit statuses it may end with and the file its message must name. Every
case runs in a child process in a folder of its own; nothing may appear outside that
folder's ``out/`` and the ``-o`` folder the case gives.
"""

from __future__ import annotations

import io
import json
import random
import subprocess
import sys
import tomllib
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from orchestration.errors import MAX_MESSAGE
from support.scenario_fuzz import mutate_document, mutate_text, toml_document

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
#: Seconds one case may take (a short run, a refused tune or study, an export).
TIMEOUT = 240.0
#: Options that keep a run that passes validation short.
SHORT = ["--set", "stop_time=0.05", "--set", "acceptance=[]"]


@dataclass
class Case:
    """One command line: ``argv`` after ``ehss``, ``files`` {name: bytes} written into the
    case's folder first, the exit statuses ``expect`` allowed (None: 0, 1 or 2), and
    ``names`` the file an exit-2 message must name."""

    label: str
    argv: list[str]
    files: dict[str, bytes] = field(default_factory=dict)
    expect: tuple[int, ...] | None = None
    names: str | None = None
    folder: Path | None = None


def _shipped(name: str) -> str:
    return (SCENARIOS / name).read_text()


def _short(text: str, stop: float = 0.05, **changes) -> str:
    """A shipped scenario's text, ``stop`` s long, no acceptance rules, top-level keys
    replaced by ``changes``."""
    doc = tomllib.loads(text)
    doc["stop_time"] = stop
    doc.pop("acceptance", None)
    doc.update(changes)
    return toml_document(doc)


def _preset_scenario(text: str) -> str:
    """A shipped scenario whose law takes its gains from the preset ``p`` (the case's
    ``presets/p.toml``)."""
    doc = tomllib.loads(_short(text))
    doc["controller"][doc["controller"]["algorithm"]] = {"preset": "p"}
    return toml_document(doc)


def _with(text: str, extra: str) -> bytes:
    return (text + "\n" + extra + "\n").encode()


def _ssp(base: Path, edit) -> bytes:
    """The shipped-style package at ``base`` with ``edit(name, data) -> data | None``
    applied to every member (None drops it)."""
    out = io.BytesIO()
    with zipfile.ZipFile(base) as src, zipfile.ZipFile(out, "w") as dst:
        for info in src.infolist():
            data = edit(info.filename, src.read(info))
            if data is not None:
                dst.writestr(info.filename, data)
    return out.getvalue()


def _ssd_edit(old: bytes, new: bytes):
    return lambda name, data: data.replace(old, new) if name.endswith(".ssd") else data


def base_package(tmp: Path) -> Path:
    """A short package of paper_no_load, exported once per hostile run."""
    path = tmp / "base.ssp"
    if not path.exists():
        subprocess.run([sys.executable, "-m", "orchestration.cli", "export-ssp",
                        "paper_no_load", "-o", str(path), *SHORT], check=True,
                       capture_output=True, cwd=tmp)
    return path


def handmade(tmp: Path) -> list[Case]:
    """The hand-made cases: each a bad input a careless or hostile user would give."""
    spring = _short(_shipped("paper_spring.toml"))
    no_load = _short(_shipped("paper_no_load.toml"))
    sweep = (SCENARIOS / "sweeps" / "quick_mc.toml").read_text().replace(
        '"../paper_no_load.toml"', json.dumps(str(SCENARIOS / "paper_no_load.toml"))
    ).replace("stop_time = 4.0", "stop_time = 0.05").replace("samples = 8", "samples = 1")
    pkg = base_package(tmp)
    cases: list[Case] = []

    def bad(label, argv, files=None, names=None, expect=(2,)):
        cases.append(Case(label, argv, files or {}, expect, names))

    run = ["run", "s.toml", "-q", "--no-plots", "-o", "o"]
    # -- scenarios: values that would give a silent wrong answer
    bad("spring preload that never pulls", run + SHORT[2:] + ["--set",
        "disturbance.spring.preload=-1e7"], {"s.toml": spring.encode()}, "s.toml")
    bad("plant.parameters.k_spring beside [disturbance.spring]", run + ["--set",
        "plant.parameters.k_spring=1e12"], {"s.toml": spring.encode()}, "s.toml")
    bad("sensors.seed beside plant.parameters.seed", run + ["--set", "sensors.seed=3",
        "--set", "plant.parameters.seed=5"], {"s.toml": no_load.encode()}, "s.toml")
    bad("controller.parameters.algorithm beside controller.algorithm", run + ["--set",
        "controller.parameters.algorithm=2"], {"s.toml": no_load.encode()}, "s.toml")
    # accepted (docs/reliability.md): a run shortened with --set stop_time ends before it
    bad("spring switched on after the run", run + ["--set",
        "disturbance.spring.t_on=100.0"], {"s.toml": spring.encode()}, None, expect=(0,))
    bad("spring switched off before it is on", run + ["--set", "disturbance.spring.t_on=0.02",
        "--set", "disturbance.spring.t_off=0.01"], {"s.toml": spring.encode()}, "s.toml")
    bad("record of an unknown variable", run + ["--set", 'record.variables=["plant.nope"]'],
        {"s.toml": no_load.encode()}, "s.toml")
    bad("plant and controller FMUs swapped", run, {"s.toml": _with(no_load, "[fmus]\n"
        f"plant = {json.dumps(str(ROOT / 'fmus/EhssController.fmu'))}\n"
        f"controller = {json.dumps(str(ROOT / 'fmus/EhssPlant.fmu'))}")}, "s.toml")
    bad("an SSP package as the plant FMU", run, {"s.toml": _with(no_load, "[fmus]\n"
        f"plant = {json.dumps(str(pkg))}")}, "s.toml")
    bad("a folder as the plant FMU", run, {"s.toml": _with(no_load, "[fmus]\n"
        f"plant = {json.dumps(str(ROOT / 'fmus'))}")}, "s.toml")
    table = _short(_shipped("paper_no_load.toml"),
                   trajectory={"type": "table", "file": "t.csv"}).encode()
    rows = "".join(f"{0.01 * k},{0.035 + 1e-4 * k}\n" for k in range(8))
    bad("trajectory table of one row", run, {"s.toml": table, "t.csv": b"t,x\n0.0,0.035\n"},
        "t.csv")
    bad("trajectory table with a NaN", run, {"s.toml": table, "t.csv": (
        "t,x\n" + rows + "0.1,nan\n").encode()}, "t.csv")
    bad("trajectory table with a time twice", run, {"s.toml": table, "t.csv": (
        "t,x\n" + rows + rows.splitlines()[-1] + "\n").encode()}, "t.csv")
    bad("trajectory table that is binary", run, {"s.toml": table,
        "t.csv": bytes(range(256)) * 4}, "t.csv")
    bad("trajectory table without its columns", run, {"s.toml": table,
        "t.csv": ("time,pos\n" + rows).encode()}, "t.csv")
    bad("trajectory table that is a folder", run, {"s.toml": _short(
        _shipped("paper_no_load.toml"), trajectory={"type": "table", "file": "."}).encode()},
        "s.toml")
    bad("step not a multiple of Ts", run + ["--set", "step=0.0005"],
        {"s.toml": no_load.encode()}, "s.toml")
    bad("negative Ts", run + ["--set", "controller.parameters.Ts=-0.001"],
        {"s.toml": no_load.encode()}, "s.toml")
    # the FMUs take these values and give NaN outputs: the run stops with the reason
    bad("noise of 1e308", run + ["--set", "sensors.x_noise=1e308"],
        {"s.toml": no_load.encode()}, "s.toml", expect=(1, 2))
    bad("supply pressure below tank", run + ["--set", "plant.parameters.ps=-4e6"],
        {"s.toml": no_load.encode()}, "s.toml")
    bad("piston area of a denormal", run + ["--set", "plant.parameters.A1=5e-324"],
        {"s.toml": no_load.encode()}, "s.toml", expect=(1, 2))
    bad("stroke reversed", run + ["--set", "plant.parameters.x_max=-0.1"],
        {"s.toml": no_load.encode()}, "s.toml")
    bad("a name of a right-to-left override", run + ["--set", 'name="a\u202eb"'],
        {"s.toml": no_load.encode()}, "s.toml")
    bad("name of 100 dots", run[:-2] + ["--set", f'name="{"." * 100}"'],
        {"s.toml": no_load.encode()}, "s.toml")
    bad("unknown controller in acceptance.controllers", run, {"s.toml": _with(
        no_load, '[[acceptance]]\nname = "x"\nsignal = "controller.e"\nmax_abs = 1.0\n'
        'controllers = ["lqr"]')}, "s.toml")
    bad("acceptance window of zero width beyond the run", run, {"s.toml": _with(
        no_load, '[[acceptance]]\nname = "x"\nsignal = "controller.e"\nmax_abs = 1.0\n'
        'after = 1.0\nbefore = 1.0')}, "s.toml")
    bad("a UTF-16 file", run, {"s.toml": no_load.encode("utf-16")}, "s.toml")
    bad("a file with a NUL in a string", run, {"s.toml": no_load.replace(
        'description = "', 'description = "\\u0000').encode()}, "s.toml")
    bad("a shipped name that is a folder", ["run", "scenarios", "-q", "--no-plots"],
        {}, None)
    # -- presets
    preset = (SCENARIOS / "presets" / "paper_asmc.toml").read_text()
    law = _preset_scenario(_shipped("paper_no_load.toml")).encode()
    bad("preset of another law", run, {"s.toml": law, "presets/p.toml": (
        SCENARIOS / "presets" / "paper_pid.toml").read_bytes()}, "p.toml")
    bad("preset with an unknown gain", run, {"s.toml": law,
        "presets/p.toml": _with(preset, "c3 = 1.0")}, "p.toml")
    bad("preset with a NaN gain", run, {"s.toml": law,
        "presets/p.toml": preset.replace("c2 = 600.0", "c2 = nan").encode()}, "p.toml")
    bad("preset with a gain the law refuses", run, {"s.toml": law,
        "presets/p.toml": preset.replace("c2 = 600.0", "c2 = -600.0").encode()}, "p.toml")
    bad("preset that is binary", run, {"s.toml": law, "presets/p.toml": b"\x00\xff" * 100},
        "p.toml")
    bad("preset nested 40 deep", run, {"s.toml": law,
        "presets/p.toml": _with(preset, "x = " + "[" * 40 + "]" * 40)}, "p.toml")
    bad("preset that is a folder", run, {"s.toml": law, "presets/p.toml/x": b""}, "'p'")
    bad("preset name with a NUL", run + ["--set", 'controller.asmc.preset="a\\u0000b"'],
        {"s.toml": no_load.encode()}, "s.toml")
    # -- compare
    bad("compare: no laws", ["compare", "s.toml", "-q", "--no-plots", "-o", "o",
        "--controllers", ","], {"s.toml": no_load.encode()})
    bad("compare: -o is a file", ["compare", "s.toml", "-q", "--no-plots", "-o", "s.toml"],
        {"s.toml": no_load.encode()}, "s.toml")
    bad("compare: every law rejected", ["compare", "s.toml", "-q", "--no-plots", "-o", "o",
        "--controllers", "asmc,pid"], {"s.toml": _with(no_load, '[[acceptance]]\nname = '
        '"impossible"\nsignal = "controller.e"\nmax_abs = 0.0\nafter = 0.01')}, None,
        expect=(1,))
    # -- sweep files
    sw = ["sweep", "w.toml", "-o", "o", "--workers", "1", "--quiet"]
    bad("sweep: low above high", sw, {"w.toml": sweep.replace("low = 6.0e8", "low = 2e9")
        .encode()}, "w.toml")
    bad("sweep: negative std", sw, {"w.toml": sweep.replace("std = 0.2", "std = -0.2")
        .encode()}, "w.toml")
    bad("sweep: unknown parameter", sw, {"w.toml": sweep.replace(
        "plant.parameters.m", "plant.parameters.mass").encode()}, "w.toml")
    bad("sweep: a draw the plant refuses", sw, {"w.toml": sweep.replace(
        "mean = 4.0", "mean = -4.0").replace("min = 3.5", "min = -4.5").replace(
        "max = 4.5", "max = -3.5").encode()}, "w.toml")
    bad("sweep: the scenario is the sweep file", sw, {"w.toml": sweep.replace(
        json.dumps(str(SCENARIOS / "paper_no_load.toml")), '"w.toml"').encode()}, "w.toml")
    bad("sweep: an unknown law", sw, {"w.toml": sweep.replace('"pid"]', '"lqr"]')
        .encode()}, "w.toml")
    bad("sweep: set holds a bad stop_time", sw, {"w.toml": sweep.replace(
        "stop_time = 0.05", "stop_time = -1.0").encode()}, "w.toml")
    bad("sweep: a grid axis with a NaN", sw, {"w.toml": _with(
        sweep, '[parameters."plant.parameters.ps"]\nvalues = [4e6, nan]')}, "w.toml")
    bad("sweep: -o below a file", ["sweep", "w.toml", "-o", "w.toml/x", "--quiet"],
        {"w.toml": sweep.encode()}, "w.toml")
    bad("sweep: a bare string parameter", sw, {"w.toml": _with(
        sweep, '[parameters]\n"plant.parameters.k" = "oops"')}, "w.toml")
    cases.append(Case("sweep: every run rejected", sw, {"w.toml": sweep.replace(
        "stop_time = 0.05", 'stop_time = 0.05, acceptance = [{name = "impossible", signal '
        '= "controller.e", max_abs = 0.0, after = 0.01}]').encode()}, (1,)))
    # -- SSP packages
    pkg_run = ["run", "p.ssp", "-q", "--no-plots", "-o", "o"]
    bad("ssp: not a zip", pkg_run, {"p.ssp": b"PK\x03\x04 garbage"}, "p.ssp")
    bad("ssp: no SystemStructure.ssd", pkg_run, {"p.ssp": _ssp(
        pkg, lambda n, d: None if n.endswith(".ssd") else d)}, "p.ssp")
    bad("ssp: an entity bomb", pkg_run, {"p.ssp": _ssp(pkg, lambda n, d: (
        b'<?xml version="1.0"?><!DOCTYPE a [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;'
        b'&a;&a;&a;&a;&a;&a;&a;"><!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;"><!ENTITY d '
        b'"&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;">]><a>&d;&d;&d;&d;&d;&d;</a>')
        if n.endswith(".ssd") else d)}, "p.ssp")
    bad("ssp: a component outside the package", pkg_run, {"p.ssp": _ssp(pkg, _ssd_edit(
        b'source="resources/EhssPlantNative.fmu"', b'source="../../etc/passwd"'))}, "p.ssp")
    bad("ssp: a component URI on the web", pkg_run, {"p.ssp": _ssp(pkg, _ssd_edit(
        b'source="resources/EhssPlantNative.fmu"', b'source="http://example.com/x.fmu"'))},
        "p.ssp")
    bad("ssp: a step of zero", pkg_run, {"p.ssp": _ssp(pkg, _ssd_edit(
        b'stepSize="0.001"', b'stepSize="0"'))}, "p.ssp")
    bad("ssp: a stop time of 1e12", pkg_run, {"p.ssp": _ssp(pkg, _ssd_edit(
        b'stopTime="0.05"', b'stopTime="1e12"'))}, "p.ssp")
    bad("ssp: a NaN parameter value", pkg_run, {"p.ssp": _ssp(pkg, lambda n, d: d.replace(
        b'<ssv:Real value="4.0" />', b'<ssv:Real value="NaN" />', 1)
        if n.endswith("plant.ssv") else d)}, "p.ssp")
    bad("ssp: truncated XML", pkg_run, {"p.ssp": _ssp(pkg, lambda n, d: d[:len(d) // 2]
        if n.endswith(".ssd") else d)}, "p.ssp")
    bad("ssp: a system name with a slash", ["run", "p.ssp", "-q", "--no-plots"],
        {"p.ssp": _ssp(pkg, _ssd_edit(b'name="paper_no_load"', b'name="../../x"'))},
        "p.ssp")
    bad("ssp: an unknown algorithm", pkg_run, {"p.ssp": _ssp(pkg, _ssd_edit(
        b'algorithm="gauss-seidel"', b'algorithm="rk45"'))}, "p.ssp")
    bad("ssp: --set of an unknown component", pkg_run + ["--set", "nope.x=1"],
        {"p.ssp": pkg.read_bytes()}, None)
    bad("ssp: --set of a parameter to NaN", pkg_run + ["--set", "plant.beta_e=nan"],
        {"p.ssp": pkg.read_bytes()}, None)
    # -- export-ssp, validate, info, build, tune, study
    bad("export-ssp: -o below a file", ["export-ssp", "s.toml", "-o", "s.toml/x.ssp"],
        {"s.toml": no_load.encode()}, "s.toml")
    bad("export-ssp: a bad scenario", ["export-ssp", "s.toml", "-o", "x.ssp"],
        {"s.toml": no_load.replace("stop_time = 0.05", "stop_time = -1").encode()},
        "s.toml")
    bad("export-ssp: -o a folder", ["export-ssp", "s.toml", "-o", "."],
        {"s.toml": no_load.encode()})
    bad("validate: a text file", ["validate", "x.fmu"], {"x.fmu": b"hello"}, "x.fmu",
        expect=(1, 2))
    bad("validate: an SSP package", ["validate", "p.ssp"], {"p.ssp": pkg.read_bytes()},
        "p.ssp", expect=(1, 2))
    bad("info: a zip without a model description", ["info", "x.fmu"],
        {"x.fmu": _ssp(pkg, lambda n, d: d if n.endswith(".ssd") else None)}, "x.fmu")
    bad("build: -o below a file", ["build", "-o", "f/x"], {"f": b"a file"}, None)
    bad("build: unknown platform", ["build", "-o", "b", "--platforms", "amiga68k"], {},
        None)
    bad("tune: zero horizon", ["tune", "s.toml", "--controller", "pid", "--horizon", "0",
        "--preset-dir", "pd"], {"s.toml": no_load.encode()}, None)
    bad("tune: name with a slash", ["tune", "s.toml", "--controller", "pid", "--name",
        "../x", "--preset-dir", "pd"], {"s.toml": no_load.encode()}, None)
    bad("tune: preset-dir is a file", ["tune", "s.toml", "--controller", "pid",
        "--preset-dir", "s.toml"], {"s.toml": no_load.encode()}, None)
    bad("tune: seeds not numbers", ["tune", "s.toml", "--controller", "pid", "--seeds",
        "a,b", "--preset-dir", "pd"], {"s.toml": no_load.encode()}, None)
    bad("study: -o below a file", ["study", "paper", "-o", "f/x", "--short"],
        {"f": b"a file"}, None)
    bad("study: zero h-max", ["study", "paper", "-o", "st", "--h-max", "0"], {}, None)
    bad("study: unknown parameter set", ["study", "paper", "-o", "st", "--param-sets",
        "moon"], {}, None)
    return cases


def mutations(tmp: Path, n: int, seed: int) -> list[Case]:
    """``n`` seeded mutations of the shipped scenarios, presets and sweep files (a third
    each), through run, compare, export-ssp and sweep: any of exit 0, 1, 2 is allowed,
    only tracebacks, crashes, hangs, escapes and bad messages are findings."""
    rng = random.Random(seed)
    scenarios = [_short(p.read_text()) for p in sorted(SCENARIOS.glob("*.toml"))]
    presets = sorted((SCENARIOS / "presets").glob("*.toml"))
    sweep = (SCENARIOS / "sweeps" / "quick_mc.toml").read_text().replace(
        '"../paper_no_load.toml"', '"s.toml"').replace("stop_time = 4.0", "stop_time = 0.05"
        ).replace("samples = 8", "samples = 1")
    cases = []
    for i in range(n):
        kind = rng.choice(["scenario", "scenario", "preset", "sweep"])
        done: list[str] = []
        if kind == "scenario":
            doc = tomllib.loads(rng.choice(scenarios))
            for _ in range(rng.choice([1, 1, 2, 3])):
                mutate_document(rng, doc, done)
            text = toml_document(doc).encode("utf-8", "surrogatepass")
            if rng.random() < 0.15:
                text = mutate_text(rng, text, done)
            command = rng.choice(["run", "run", "run", "compare", "export-ssp"])
            argv = {"run": ["run", "s.toml", "-q", "--no-plots"],
                    "compare": ["compare", "s.toml", "-q", "--no-plots", "--controllers",
                                "pid,smc"],
                    "export-ssp": ["export-ssp", "s.toml", "-o", "o/x.ssp"]}[command]
            if command != "export-ssp" and rng.random() < 0.5:
                argv += ["-o", "o"]
            files = {"s.toml": text}
        elif kind == "preset":
            path = rng.choice(presets)
            doc = tomllib.loads(path.read_text())
            for _ in range(rng.choice([1, 1, 2])):
                mutate_document(rng, doc, done)
            law = doc.get("algorithm") if isinstance(doc.get("algorithm"), str) else "asmc"
            law = law if law in ("asmc", "smc", "pid") else "asmc"
            scenario = tomllib.loads(scenarios[1])
            scenario["controller"]["algorithm"] = law
            scenario["controller"][law] = {"preset": "p"}
            files = {"s.toml": toml_document(scenario).encode(),
                     "presets/p.toml": toml_document(doc).encode("utf-8", "surrogatepass")}
            argv = ["run", "s.toml", "-q", "--no-plots", "-o", "o"]
        else:
            doc = tomllib.loads(sweep)
            for _ in range(rng.choice([1, 1, 2])):
                mutate_document(rng, doc, done)
            files = {"w.toml": toml_document(doc).encode("utf-8", "surrogatepass"),
                     "s.toml": scenarios[1].encode()}
            argv = ["sweep", "w.toml", "-o", "o", "--workers", "1", "--quiet"]
        cases.append(Case(f"mutation {i} ({kind}: {', '.join(done)})", argv, files))
    return cases


def run(case: Case) -> tuple[int | None, str, str, Path]:
    """Run ``case`` in a fresh folder; (exit status or None for a hang, stdout, stderr,
    the folder)."""
    import tempfile

    folder = Path(tempfile.mkdtemp(prefix="case-")) / "w"
    folder.mkdir()
    for name, data in case.files.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_bytes(data)
    try:
        proc = subprocess.run([sys.executable, "-m", "orchestration.cli", *case.argv],
                              cwd=folder, capture_output=True, text=True, errors="replace",
                              timeout=TIMEOUT, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return None, "", "", folder
    return proc.returncode, proc.stdout, proc.stderr, folder


def _outputs(argv: list[str]) -> list[str]:
    out = ["out"]
    for flag in ("-o", "--output", "--preset-dir"):
        if flag in argv and argv.index(flag) + 1 < len(argv):
            out += Path(argv[argv.index(flag) + 1]).parts[:1]
    return out


def judge(case: Case, code: int | None, stdout: str, stderr: str, folder: Path
          ) -> list[tuple[str, str]]:
    """The findings of one outcome: [(class, text)] (hostile_run.CLASSES)."""
    import shutil

    what = f"{case.label}: ehss {' '.join(case.argv)[:120]}"
    found = []
    if code is None:
        found.append(("hang", what))
    elif code < 0:
        found.append(("crash", f"{what}: signal {-code}"))
    elif "Traceback" in stderr:
        found.append(("traceback", f"{what}: {stderr.strip().splitlines()[-1][:200]}"))
    elif code not in (0, 1, 2) and not (code == 2 and "usage:" in stderr):
        found.append(("traceback", f"{what}: exit status {code}"))
    else:
        expect = case.expect or (0, 1, 2)
        if code not in expect:
            found.append(("wrong verdict", f"{what}: exit {code}, expected {expect}: "
                          f"{stderr.strip()[:200]!r}"))
        if code == 0 and any(w in stdout for w in ("REJECTED", "FAILED")):
            found.append(("wrong verdict", f"{what}: exit 0 with {stdout[:200]!r}"))
        for run_json in folder.rglob("run.json"):
            status = json.loads(run_json.read_text()).get("status")
            if code == 0 and status not in ("passed", None):
                found.append(("wrong verdict", f"{what}: exit 0, {run_json.name} says "
                              f"{status}"))
        if code == 2 and "usage:" not in stderr:
            lines = stderr.strip().splitlines()
            text = lines[0] if lines else ""
            if len(lines) != 1 or len(text) > MAX_MESSAGE + 40 or not text.isprintable():
                found.append(("message", f"{what}: {len(lines)} lines, {len(text)} chars: "
                              f"{stderr[:200]!r}"))
            elif case.names and case.names not in text:
                found.append(("message", f"{what}: does not name {case.names}: {text!r}"))
    allowed = {Path(name).parts[0] for name in case.files} | set(_outputs(case.argv))
    extra = [p.name for p in folder.iterdir() if p.name not in allowed]
    extra += [f"../{p.name}" for p in folder.parent.iterdir() if p != folder]
    if extra:
        found.append(("escape", f"{what}: wrote {extra[:5]} outside its output folders"))
    shutil.rmtree(folder.parent, ignore_errors=True)
    return found
