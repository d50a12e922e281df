"""``ehss run SCENARIO [-o DIR] [--set key=value ...]``: one run, files, pass/fail status.

Exit status: 0 when the run reached the stop time and every acceptance rule passed (or the
scenario has none: ``completed``), 1 when an acceptance rule failed, the run failed
numerically or an FMU failed to initialise or did not keep a parameter value it was given,
2 for bad input.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

from orchestration.cli.commands import common
from orchestration.errors import UserInputError

#: ``ehss run FILE`` dispatches on FILE's suffix to ``"module:function"``, called with
#: ``(path, args)`` and returning the exit status: a scenario, or an SSP package.
RUN_HANDLERS: dict[str, str] = {
    ".toml": "orchestration.cli.commands.run:run_scenario_file",
    ".ssp": "orchestration.cli.commands.run:run_ssp_file",
}


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``run`` sub-command."""
    p = common.add_command(subparsers, "run", "run one scenario (TOML) and write its results", (
        "ehss run paper_no_load             # a shipped scenario; results in out/paper_no_load/",
        "ehss run scenarios/paper_spring.toml --set stop_time=4.0 -o out/spring"))
    common.add_scenario_command(p, ".toml or .ssp", "out/<scenario name>", run)


def run(args: argparse.Namespace) -> int:
    """Dispatch on the file suffix (see RUN_HANDLERS); a bare name is a shipped scenario."""

    path = common.scenario_path(args.scenario)
    handler = RUN_HANDLERS.get(path.suffix.lower())
    if handler is None:
        raise UserInputError(f"{path}: expected a file ending in "
                             f"{' or '.join(sorted(RUN_HANDLERS))}")
    module, func = handler.split(":")
    return int(getattr(importlib.import_module(module), func)(path, args))


def run_scenario_file(path: Path, args: argparse.Namespace) -> int:
    """Run a TOML scenario: load (with --set), run, write files, print the summary."""
    from orchestration.results.writers import make_output_dir

    scenario = common.load_scenario_args(path, args)
    out = make_output_dir(args.output or common.default_output(scenario.name, source=path))
    result = common.simulate_args(scenario, args)
    common.print_warnings("run", scenario)  # once the run is accepted: bad input stays one line
    return report_and_write(result, args, out)


def run_ssp_file(path: Path, args: argparse.Namespace) -> int:
    """Run an SSP package (``--set`` run keys or COMPONENT.PARAMETER values), write files,
    print the summary."""
    from orchestration.apps.ssp.run_ssp import run_package
    from orchestration.scenario import parse_override

    if getattr(args, "realtime", None):
        raise UserInputError(f"{path}: --realtime is not supported for SSP packages")
    from orchestration.results.writers import make_output_dir

    overrides = dict(parse_override(item) for item in getattr(args, "overrides", []))
    if args.output:
        make_output_dir(args.output)
    result = run_package(path, overrides, limits=common.limits(args))
    return report_and_write(result, args,
                            args.output or common.default_output(result.name, source=path))


def report_and_write(result, args: argparse.Namespace, out: Path) -> int:
    """Write the run's files into ``out`` and print the summary; return the exit status."""
    from orchestration.results.writers import write_outputs

    write_outputs(result, out, plots=not args.no_plots)
    if args.json:
        common.print_json(result.metrics)
    elif not args.quiet:
        print_summary(result, out)
    elif result.message:
        print(f"ehss run: {result.message}", file=sys.stderr)
    return 0 if result.ok else 1


def status_text(result) -> str:
    """``PASSED``, ``REJECTED``, ``FAILED`` or ``COMPLETED (no acceptance rules)``."""
    note = result.metrics.get("acceptance_note")
    return f"{result.status.upper()} ({note})" if note else result.status.upper()


def print_summary(result, out: Path) -> None:
    """A short human-readable report of one run."""
    info = result.run_info
    print(f"scenario {result.name} ({result.label}): {status_text(result)}")
    if result.message:
        print(f"  stopped: {result.message}")
    print(f"  {len(result.frame)} rows to t = {result.metrics.get('t_end', 0):.6g} s, "
          f"wall {info['wall_time_s']:.3f} s, {info['realtime_factor']:.1f}x real time")
    if info.get("realtime"):
        print(f"  realtime x{info['realtime']['factor']:g}: "
              f"{info['realtime']['overruns']} overruns")
    for key, unit, scale in common.SUMMARY:
        if key in result.metrics:
            print(f"  {key:28s} {common.format_value(result.metrics[key], scale):>10s} {unit}")
    for rule in result.metrics.get("acceptance", []):
        verdict = "pass" if rule["passed"] else "FAIL"
        print(f"  acceptance {rule['name']}: {verdict} ({rule.get('value')}"
              f"{'; ' + rule['detail'] if rule.get('detail') else ''})")
    print(f"  results in {out}/")
