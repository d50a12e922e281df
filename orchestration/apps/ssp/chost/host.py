"""The project's C host (``ehss_host.c`` beside this module): build it, feed it an SSP
package, run it, read its trajectory.

The host is a co-simulation master in C99 for the native FMUs, without Python: it loads the
FMUs of a system, steps them Gauss-Seidel in the package's order at its step size with the
master's own step loop (``orchestration/master/loop.c``, compiled in), and
writes every recorded output (CSV, 17 digits: exact). It is built for linux64 (gcc) and
win64 (MinGW-w64, run under Wine here) with the FMUs' own flags
(:func:`fmu_common.build.compile_library`). What it reads is a plain system file
(format in ``ehss_host.c``) that :func:`system_file` writes from an SSP package: each FMU
unpacked, its start values as IEEE bits, the connections and the recorded outputs by value
reference. tests/test_chost.py holds its trajectory of the paper scenario equal to this
project's master, on linux64 and, under Wine, on win64.

    .venv/bin/python -m orchestration.apps.ssp.chost.host PACKAGE.ssp [--platform win64]
"""

from __future__ import annotations

import argparse
import os
import struct
import subprocess
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fmu_common.build import C_DIR, compile_library
from fmu_common.platforms import PLATFORMS
from orchestration.apps.ssp.reader import read_ssp
from orchestration.errors import UserInputError
from orchestration.master.algorithm import exact_steps
from orchestration.master.fmi3 import SOURCE as FMI3_CALLS_SOURCE
from orchestration.master.model_description import Fmi3Variable, cached_model_description
from orchestration.master.native_loop import SOURCE as LOOP_SOURCE

__all__ = ["HostRun", "build_host", "host_path", "main", "run_host", "system_file"]

SOURCE = Path(__file__).with_name("ehss_host.c")
#: Environment of a Wine run: no Wine debug output on stderr.
WINE_ENV = {"WINEDEBUG": "-all"}


def build_host(platform: str, dest_dir: Path) -> Path:
    """Compile the host for ``platform`` (``linux64`` or ``win64``) into ``dest_dir``: its
    source, the loader headers beside it, the master's step loop (``loop.c``) and its FMI
    3.0 call adapter (``fmi3_calls.c``)."""
    target = PLATFORMS[platform]
    return compile_library(Path(dest_dir) / f"ehss_host{target.executable_suffix}",
                           [SOURCE, LOOP_SOURCE, FMI3_CALLS_SOURCE],
                           include_dirs=[C_DIR, SOURCE.parent, LOOP_SOURCE.parent],
                           platform=platform, executable=True)


def host_path(path: Path, platform: str) -> str:
    """``path`` as the host of ``platform`` reads it: a Wine drive path (``Z:\\...``, Wine's
    view of /) for win64."""
    path = Path(path).resolve()
    return "Z:" + str(path).replace("/", "\\") if platform == "win64" else str(path)


def _bits(value: float) -> str:
    return f"0x{struct.unpack('<Q', struct.pack('<d', float(value)))[0]:016x}"


def system_file(ssp: Path, work: Path, platform: str = "linux64") -> tuple[Path, list[str]]:
    """Unpack the package ``ssp`` and each of its FMUs under ``work`` and write the host's
    system file for ``platform``; returns (its path, the recorded columns): every Real
    output of every component, as ``component.variable`` (the master's record names)."""
    work = Path(work)
    desc = read_ssp(Path(ssp), work / "package")
    grid = (None if desc.stop_time is None
            else exact_steps(desc.start_time, desc.stop_time, desc.step_size))
    if grid is None or desc.start_time != 0.0:
        raise UserInputError(f"{ssp}: the C host needs start 0 and a step that divides the "
                             f"stop time, got {desc.start_time!r} .. {desc.stop_time!r} by "
                             f"{desc.step_size!r}")
    n_steps, num, den = grid
    components = {c.name: c for c in desc.components}
    order = desc.order or [c.name for c in desc.components]
    lines = [f"# {ssp.name}: {desc.name}", f"step {num} {den}", f"steps {n_steps}"]
    variables: dict[str, dict[str, object]] = {}
    for name in order:
        comp = components[name]
        md = cached_model_description(comp.fmu)
        unpacked = work / "fmus" / name
        with zipfile.ZipFile(comp.fmu) as zf:
            zf.extractall(unpacked)
        wrap = Fmi3Variable if md.fmiVersion == "3.0" else (lambda v: v)
        variables[name] = {v.name: wrap(v) for v in md.modelVariables}
        keyword = "component3" if md.fmiVersion == "3.0" else "component"
        lines.append(f"{keyword} {name} {md.coSimulation.modelIdentifier} {md.guid} "
                     f"{host_path(unpacked, platform)}")
    for name in order:
        for key, value in components[name].parameters.items():
            var = variables[name][key]
            if var.type == "Real":
                lines.append(f"real {name} {var.valueReference} {_bits(value)}  # {key}")
            else:
                lines.append(f"integer {name} {var.valueReference} {int(value)}  # {key}")
    for c in desc.connections:
        source = variables[c.start_element][c.start_connector]
        target = variables[c.end_element][c.end_connector]
        lines.append(f"connect {c.start_element} {source.valueReference} {c.end_element} "
                     f"{target.valueReference}  # {c.start_connector} -> {c.end_connector}")
    columns = []
    for name in order:
        for var in variables[name].values():
            if var.causality == "output" and var.type == "Real":
                columns.append(f"{name}.{var.name}")
                lines.append(f"record {name} {var.valueReference} {name}.{var.name}")
    path = work / "system.txt"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path, columns


@dataclass
class HostRun:
    """One run of the host: its summary (stdout) and trajectory (``time`` first)."""

    stdout: str
    columns: list[str]
    values: np.ndarray

    def column(self, name: str) -> np.ndarray:
        """The values of one recorded column."""
        return self.values[:, self.columns.index(name)]


def run_host(executable: Path, system: Path, output: Path, platform: str = "linux64",
             timeout: float = 600.0) -> HostRun:
    """Run ``executable`` (built for ``platform``; win64 under Wine) on ``system``, writing
    the trajectory to ``output``; RuntimeError with its stderr when it fails."""
    runner = PLATFORMS[platform].runner
    cmd = [*runner, str(executable), host_path(system, platform), host_path(output, platform)]
    env = {**os.environ, **(WINE_ENV if runner else {})}
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env,
                          check=False)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {done.returncode}:\n{done.stderr}")
    text = Path(output).read_text(encoding="utf-8").splitlines()
    columns = text[0].split(",")
    values = np.array([[float(x) for x in row.split(",")] for row in text[1:]])
    return HostRun(done.stdout, columns, values)


def main(argv: list[str] | None = None) -> int:
    """Build the host, run a package, print its summary."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("ssp", type=Path, help="the package (ehss export-ssp, --fmus native)")
    parser.add_argument("--platform", choices=tuple(PLATFORMS), default="linux64")
    parser.add_argument("-o", "--output", type=Path, default=Path("host_run"),
                        help="work folder: the unpacked FMUs, system.txt, trajectory.csv")
    args = parser.parse_args(argv)
    exe = build_host(args.platform, args.output)
    system, _ = system_file(args.ssp, args.output, args.platform)
    run = run_host(exe, system, args.output / "trajectory.csv", args.platform)
    sys.stdout.write(run.stdout)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
