"""Accept or reject a parameter set by the rules of its variable table (standard library only).

The rules come from the ``check`` column of ``variables.toml``, generated into each core
package's ``_variables.py`` as ``PARAMETERS`` and ``RULES``. A rule's bound may name a
derived quantity (``DERIVED``: computed by the model from the parameters, e.g. the plant's
largest stable RK4 substep, through the ``derived`` function the caller passes). Each FMU
bundles this file, byte for byte, into its core package (``ehss_plant_core.param_check``,
...); in the project ``plant_fmu.param_check`` and ``controller_fmu.param_check`` re-export
it. The C twin is
``fmu_common/c/param_check.c`` (``param_check``): the same rules in the same order with
the same messages (numbers written as Python's ``repr`` writes them), so that a native FMU
and a pythonfmu FMU reject the same values with the same words (tests/test_fmu_validation.py).

Order: first every parameter's type (Integer: an int; Real: a finite number), in table row
order, then every rule in table row order, the rules whose bound is a derived quantity
last (in row order among themselves: the model's formulas then see accepted values only).
The first failure is reported.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

__all__ = ["check_parameters", "compare"]

#: (name, type, start, allowed values or None) of a parameter; see codegen.python_module.
Parameter = tuple[str, str, Any, "tuple[int, ...] | None"]
#: (name, op, number, sign, refs, when, bound_text, when_text, note) of one rule.
Rule = tuple[str, str, float, float, tuple[str, ...], "tuple[str, str, float] | None", str,
             str, str]


def compare(value: float, op: str, bound: float) -> bool:
    """``value OP bound`` for OP in > >= < <= == (False when either side is NaN)."""
    if op == ">":
        return value > bound
    if op == ">=":
        return value >= bound
    if op == "<":
        return value < bound
    if op == "<=":
        return value <= bound
    return value == bound


def _type_problem(value: Any, kind: str, allowed: tuple[int, ...] | None) -> str | None:
    """Why ``value`` is not a valid ``kind`` ("Real" or "Integer"), or None."""
    if kind == "Integer":
        if isinstance(value, bool) or not isinstance(value, int):
            return f"expected an integer, got {value!r}"
        if allowed is not None and value not in allowed:
            return f"must be one of {', '.join(map(str, allowed))}, got {value!r}"
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return f"expected a number, got {value!r}"
    if not math.isfinite(value):
        return f"must be finite, got {float(value)!r}"
    return None


def check_parameters(values: Mapping[str, Any], parameters: Sequence[Parameter],
                     rules: Sequence[Rule],
                     derived: Callable[[Mapping[str, Any]], Mapping[str, float]] | None = None
                     ) -> tuple[str, str] | None:
    """(name, message) of the first parameter ``values`` violates, or None if all pass.

    ``values`` holds every parameter; ``derived(values)`` gives the derived quantities the
    rules name, computed once every other rule has passed (the model's formulas then see
    accepted values only; the C twin computes them first, to the same numbers).
    ``message`` reads after ``parameter 'NAME': ``, e.g. ``must be > 0, got 0.0`` or
    ``must be > A2*x_max = 2.9e-05, got 2e-05``; a derived bound adds its meaning in
    parentheses after its value.
    """
    for name, kind, _start, allowed in parameters:
        problem = _type_problem(values[name], kind, allowed)
        if problem is not None:
            return name, problem
    plain = [rule for rule in rules if all(r in values for r in rule[4])]
    late = [rule for rule in rules if rule not in plain]
    known: Mapping[str, Any] = values
    for name, op, number, sign, refs, when, bound_text, when_text, note in (*plain, *late):
        if when is not None and not compare(values[when[0]], when[1], when[2]):
            continue
        bound = number
        if refs:
            if known is values and any(r not in values for r in refs):
                if derived is None:
                    raise ValueError(f"rule of {name!r}: no values for {refs}")
                known = {**values, **derived(values)}
            bound = sign * known[refs[0]] if len(refs) == 1 else \
                sign * (known[refs[0]] * known[refs[1]])
        value = values[name]
        if not compare(value, op, bound):
            text = f"must be {op} {bound_text}"
            if refs:
                text += f" = {float(bound)!r}"
            if note:
                text += f" ({note})"
            if when is not None:
                text += f" if {when_text}"
            return name, f"{text}, got {float(value)!r}"
    return None
