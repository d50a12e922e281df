"""``ehss compare SCENARIO [--controllers LAW,...|all] [-o DIR]``: one scenario, several laws.

Writes ``DIR/<law>/`` (the files of ``ehss run``) for each law, ``DIR/comparison.csv``
and ``comparison.json`` (one metrics table) and overlay plots ``DIR/compare_*.png``.
Exit status 0 when every law passed (or ran to the end of a scenario without acceptance
rules: ``completed``), 1 when any run failed numerically or failed an
acceptance rule (each such law is named on stderr, with the rules it failed), 2 for bad
input.
"""

from __future__ import annotations

import argparse
import sys

from orchestration.cli.commands import common
from orchestration.errors import one_line


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``compare`` sub-command."""
    p = common.add_command(subparsers, "compare", "run one scenario with several controllers", (
        "ehss compare paper_no_load         # every law; out/paper_no_load_compare/",
        "ehss compare scenarios/point_to_point.toml --controllers asmc,pid --no-plots"))
    p.add_argument("--controllers", "--controller", dest="controllers", default="all",
                   metavar="LAW[,LAW...]|all",
                   help="the laws to run, comma-separated, or all: every law of the "
                        "controller registry (default all); --controller is the same "
                        "option")
    common.add_scenario_command(p, ".toml", "out/<scenario name>_compare", run)


def run(args: argparse.Namespace) -> int:
    """Run every law, write per-law files, the table and overlays."""
    import pandas as pd

    from orchestration.api import FAILED, REJECTED, ScenarioRunner
    from orchestration.files import write_json
    from orchestration.results.plots import save_comparison_plots
    from orchestration.results.writers import make_output_dir, write_outputs

    laws = common.split_controllers(args.controllers)
    path = common.scenario_path(args.scenario)
    scenarios = {law: common.load_scenario_args(path, args, f'controller.algorithm="{law}"')
                 for law in laws}
    out = make_output_dir(args.output or common.default_output(
        scenarios[laws[0]].name, "_compare", source=path))
    results = {}
    with ScenarioRunner() as runner:
        for law in laws:
            results[law] = common.simulate_args(scenarios[law], args, runner)
            write_outputs(results[law], out / law, plots=not args.no_plots)
    common.print_warnings("compare", scenarios[laws[0]])  # once the runs are accepted
    table = {law: {k: v for k, v in r.metrics.items() if k != "acceptance"}
             for law, r in results.items()}
    pd.DataFrame(table).T.rename_axis("controller").to_csv(out / "comparison.csv")
    write_json(out / "comparison.json", {law: r.metrics for law, r in results.items()})
    if not args.no_plots:
        save_comparison_plots({law: r.frame for law, r in results.items()}, out,
                              title=scenarios[laws[0]].name)
    if args.json:
        common.print_json({law: r.metrics for law, r in results.items()})
    elif not args.quiet:
        print(f"scenario {scenarios[laws[0]].name}: {', '.join(laws)}")
        print(f"  {'metric':28s}" + "".join(f"{law:>12s}" for law in laws))
        print(f"  {'status':28s}" + "".join(f"{results[law].status:>12s}" for law in laws))
        for note in sorted({r.metrics.get("acceptance_note") for r in results.values()}
                           - {None}):
            print(f"  {'':28s}  completed: {note}")
        for key, unit, scale in common.SUMMARY:
            row = [common.format_value(results[law].metrics.get(key), scale) for law in laws]
            print(f"  {key + ' [' + unit + ']':28s}" + "".join(f"{v:>12s}" for v in row))
        for law in laws:
            if results[law].message:
                print(f"  {law}: {results[law].message}")
        print(f"  results in {out}/")
    for law, result in results.items():
        if result.status == FAILED:
            print(one_line(f"ehss compare: {law}: FAILED: {result.message}"), file=sys.stderr)
        elif result.status == REJECTED:
            failed = [str(r["name"]) for r in result.metrics.get("acceptance", [])
                      if not r["passed"]]
            print(one_line(f"ehss compare: {law}: REJECTED: failed {'; '.join(failed)}"),
                  file=sys.stderr)
    return 0 if all(r.ok for r in results.values()) else 1
