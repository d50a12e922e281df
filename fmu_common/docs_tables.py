"""Markdown tables (and the equations) of a variable table, and their place in README.md
and docs/*.md.

A generated table stands between two marker comments, ``<!-- generated:NAME -->`` and
``<!-- /generated:NAME -->``; :func:`replace_generated` rewrites what is between them and
leaves the rest of the file alone. Build time only.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from fmu_common.variables import Item, Table, Variable

__all__ = ["derived_table", "enumeration_table", "equations_block", "parameter_table",
           "replace_generated", "variable_table"]


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _start(var: Variable) -> str:
    if var.start is None:
        return ""
    return repr(var.start) if var.type == "Real" else str(var.start)


def _accepted(table: Table, var: Variable) -> str:
    rules = [c.text for c in var.checks]
    if var.type == "Real":
        rules.insert(0, "finite")
    elif var.enumeration is not None:
        rules.insert(0, ", ".join(str(i.value) for i in table.enumerations[var.enumeration]))
    return "; ".join(rules) if rules else "any integer"


def variable_table(table: Table, causalities: Iterable[str] = ("input", "output", "local")
                   ) -> str:
    """``| name | causality | type | unit | meaning |`` of the variables of ``causalities``."""
    wanted = tuple(causalities)
    rows = ["| name | causality | type | unit | meaning |", "|---|---|---|---|---|"]
    rows += [f"| `{v.name}` | {v.causality} | {v.type} | {v.unit or '-'} | "
             f"{_cell(table.full_description(v))} |"
             for v in table.variables if v.causality in wanted]
    return "\n".join(rows)


def parameter_table(table: Table) -> str:
    """``| name | default | unit | accepted | meaning |`` of every parameter (row order)."""
    rows = ["| name | default | unit | accepted | meaning |", "|---|---|---|---|---|"]
    rows += [f"| `{v.name}` | {_start(v)} | {v.unit or '-'} | {_cell(_accepted(table, v))} | "
             f"{_cell(table.full_description(v))} |" for v in table.of("parameter")]
    return "\n".join(rows)


def derived_table(table: Table) -> str:
    """``| name | unit | meaning | bounds |`` of the derived quantities and the rules that
    name them."""
    rows = ["| name | unit | meaning | bound of |", "|---|---|---|---|"]
    for d in table.derived:
        users = [f"`{v.name} {c.op} {c.bound_text}`" for v in table.model_parameters
                 for c in v.checks if d.name in c.refs]
        rows.append(f"| `{d.name}` | {d.unit or '-'} | {_cell(d.description)} | "
                    f"{', '.join(users) or 'the state at run time'} |")
    return "\n".join(rows)


def enumeration_table(items: Iterable[Item], columns: Iterable[str] = ()) -> str:
    """``| value | name | meaning |`` (plus the ``extra`` ``columns``) of an enumeration."""
    extra = tuple(columns)
    head = ["value", "name", *extra, "meaning"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for item in items:
        cells = [str(item.value), f"`{item.name}`",
                 *(f"`{item.extra.get(c, '')}`" for c in extra), _cell(item.description)]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def equations_block(table: Table) -> str:
    """The table's equations (``[documentation] equations``) as a fenced text block: the
    same text the FMU's documentation/index.html shows."""
    return f"```text\n{table.equations.strip()}\n```"


def replace_generated(text: str, name: str, content: str) -> str:
    """``text`` with what stands between the markers of ``name`` replaced by ``content``.

    ValueError if the markers are missing or appear more than once.
    """
    begin, end = f"<!-- generated:{name} -->", f"<!-- /generated:{name} -->"
    pattern = re.compile(re.escape(begin) + r"\n.*?" + re.escape(end), re.DOTALL)
    if len(pattern.findall(text)) != 1:
        raise ValueError(f"expected the markers {begin} ... {end} once each")
    return pattern.sub(lambda _m: f"{begin}\n{content}\n{end}", text)
