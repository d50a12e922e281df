"""Markdown helpers of the report: number formats, tables, and reading tables back.

Errors are printed in mm with three decimals (:func:`fmt_mm`), so a test can parse the
report and compare every number with the results file to that precision.
"""

from __future__ import annotations

import math
import re


def fmt_mm(x: float | None) -> str:
    """A length in m as mm with three decimals; '-' for a missing value."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{1e3 * x:.3f}"


def fmt_g(x: float | None) -> str:
    """A quantity with four significant digits; '-' for a missing value."""
    return "-" if x is None else f"{x:.4g}"


def fmt_pct(x: float | None) -> str:
    """A fraction as a percentage with one decimal; '-' for a missing value."""
    return "-" if x is None else f"{100 * x:.1f}"


def row(cells: list[str]) -> str:
    """One table row (pipes in cells escaped)."""
    return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"


def table(header: tuple[str, ...] | list[str], rows: list[list[str]]) -> list[str]:
    """A pipe table's lines."""
    return [row(list(header)), row(["---"] * len(header)), *(row(r) for r in rows)]


def _split_row(line: str) -> list[str]:
    inner = line.strip()[1:-1]
    return [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", inner)]


def parse_markdown_tables(text: str) -> list[list[dict[str, str]]]:
    """Every pipe table in ``text`` as a list of {header: cell} rows (for checking reports)."""
    tables: list[list[dict[str, str]]] = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].startswith("| ") and i + 1 < len(lines) and lines[i + 1].startswith("| ---"):
            header = _split_row(lines[i])
            rows = []
            i += 2
            while i < len(lines) and lines[i].startswith("| "):
                cells = _split_row(lines[i])
                rows.append(dict(zip(header, cells, strict=True)))
                i += 1
            tables.append(rows)
        else:
            i += 1
    return tables
