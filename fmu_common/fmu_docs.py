"""``documentation/index.html`` of an FMU, generated from its variable table.

FMI 2.0 puts an FMU's documentation in ``documentation/`` with ``index.html`` as the entry
point and the licence under ``documentation/licenses/``. The page holds the model's
description, the package's version, author and licence, the default experiment, the
equations of the table (``[documentation] equations``, the same text as the docs page),
every variable with causality, variability, type, unit, display unit, start, min, max and
meaning (as the modelDescription.xml declares it: the same helpers), and the units with
their SI base units. Plain HTML, no script, no time stamp: the same table gives the same
bytes. Build time only.
"""

from __future__ import annotations

from html import escape

from fmu_common.model_description import (
    BASE_UNITS,
    DIMENSIONLESS,
    DISPLAY_UNITS,
    UNIT_EXPONENTS,
    display_unit,
    fmu_variables,
    initial_of,
    parameter_bounds,
)
from fmu_common.package_info import Experiment, PackageInfo
from fmu_common.variables import Table

__all__ = ["LICENSE_MEMBER", "documentation_members", "index_html"]

#: The FMU's licence, where FMI 2.0 puts it.
LICENSE_MEMBER = "documentation/licenses/license.txt"
#: pythonfmu's licence in a pythonfmu FMU (its files are bundled).
PYTHONFMU_LICENSE_MEMBER = "documentation/licenses/pythonfmu.txt"

_STYLE = ("body{font-family:sans-serif;max-width:72em;margin:2em auto;padding:0 1em}"
          "table{border-collapse:collapse}td,th{border:1px solid #999;padding:.2em .5em;"
          "text-align:left;vertical-align:top}pre{background:#f4f4f4;padding:1em;"
          "overflow-x:auto}")


def _row(cells: list[str], tag: str = "td") -> str:
    return "<tr>" + "".join(f"<{tag}>{escape(c)}</{tag}>" for c in cells) + "</tr>"


def _base_units(unit: str) -> str:
    exponents = UNIT_EXPONENTS[unit]
    return " ".join(f"{b}^{exponents[b]}" if exponents[b] != 1 else b
                    for b in BASE_UNITS if exponents.get(b))


def index_html(table: Table, variant: str | None, model_identifier: str, description: str,
               info: PackageInfo, experiment: Experiment, needs_python: bool,
               fmi_version: str = "2.0") -> bytes:
    """The page of the FMU ``variant`` of ``table`` (None: its pythonfmu FMU), an FMI
    ``fmi_version`` ("2.0", or "3.0" for an FMI 3.0 twin) Co-Simulation FMU."""
    variables = fmu_variables(table, variant)
    head = ["name", "causality", "variability", "type", "unit", "display unit", "initial",
            "start", "min", "max", "meaning"]
    rows = []
    for f in variables:
        var = f.var
        lo, hi = parameter_bounds(table, var)
        start = "" if var.start is None or var.causality not in ("input", "parameter") \
            else repr(float(var.start)) if var.type == "Real" else str(var.start)
        unit = var.unit if var.unit not in DIMENSIONLESS else ""
        vtype = {"Real": "Float64", "Integer": "Int32"}.get(var.type, var.type) \
            if fmi_version == "3.0" else var.type
        rows.append(_row([f.name, var.causality, var.variability, vtype, unit,
                          (display_unit(unit) or "") if unit else "", initial_of(var) or "",
                          start, lo or "", hi or "", table.full_description(var)]))
    units = sorted({f.var.unit for f in variables
                    if f.var.type == "Real" and f.var.unit not in DIMENSIONLESS})
    unit_rows = [_row([u, _base_units(u), (f"{DISPLAY_UNITS[u][0]} = "
                                           f"{DISPLAY_UNITS[u][1]!r} {u}")
                       if u in DISPLAY_UNITS else ""]) for u in units]
    runtime = ("It runs in a Python interpreter (CPython 3.10 to 3.13, with the pythonfmu "
               "runtime bundled in resources/): modelDescription.xml says "
               "needsExecutionTool=\"true\"." if needs_python else
               "It is C throughout (binaries for linux64 and win64, the sources in "
               "sources/): it needs no execution tool.")
    parts = [
        "<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
        f"<title>{escape(model_identifier)}</title>", f"<style>{_STYLE}</style>", "</head>",
        "<body>", f"<h1>{escape(model_identifier)}</h1>", f"<p>{escape(description)}</p>",
        f"<p>FMI {fmi_version} Co-Simulation FMU. {escape(runtime)}</p>",
        "<table>",
        _row(["version", info.version]), _row(["author", info.author]),
        _row(["licence", f"{info.license} (licenses/license.txt)"]),
        _row(["copyright", info.copyright]),
        _row(["default experiment", f"{experiment.start!r} s to {experiment.stop!r} s, "
                                    f"communication step {experiment.step!r} s"]),
        "</table>",
    ]
    if table.equations:
        parts += ["<h2>Equations</h2>",
                  "<p>Equation numbers are those of Yang, Zhang, Lu, Xi and Wang, "
                  "<i>Adaptive Sliding Mode Control of a Nonlinear Electro-Hydraulic Servo "
                  "System for Position Tracking</i>.</p>",
                  f"<pre>{escape(table.equations.strip())}</pre>"]
    parts += [
        "<h2>Variables</h2>",
        "<p>All quantities are SI. Outputs and locals are calculated by the FMU at the end "
        "of initialisation and of every step; no output depends directly on an input. "
        "min and max are the parameter's constant accept rules; a strict rule (&gt; 0) is "
        "written as its closure (min 0); rules that name another parameter, hold only "
        "under a condition or list an Integer's values (its meaning gives them) have no "
        "min/max but are enforced all the same (the FMU returns "
        f"fmi{fmi_version[0]}Error and logs the rule).</p>",
        "<table>", _row(head, "th"), *rows, "</table>",
        "<h2>Units</h2>",
        "<table>", _row(["unit", "SI base units", "display unit"], "th"), *unit_rows,
        "</table>",
        "</body>", "</html>", ""]
    return "\n".join(parts).encode("utf-8")


def documentation_members(table: Table, variant: str | None, model_identifier: str,
                          description: str, info: PackageInfo, experiment: Experiment,
                          needs_python: bool, extra_licenses: dict[str, str] | None = None,
                          fmi_version: str = "2.0") -> dict[str, bytes]:
    """{member: bytes}: ``documentation/index.html``, the licence and ``extra_licenses``
    {member: text} (the licences of bundled third-party code)."""
    members = {"documentation/index.html": index_html(table, variant, model_identifier,
                                                      description, info, experiment,
                                                      needs_python, fmi_version),
               LICENSE_MEMBER: info.license_text.encode("utf-8")}
    members.update({name: text.encode("utf-8") for name, text in (extra_licenses or {}).items()})
    return members
