"""Generated files from a variable table: the C header and the Python module ``_variables.py``.

Both hold data only (names, indices, starts, rules, enumerations): the code that reads them is
written once, in ``fmu_common/param_check.py`` / ``c/param_check.c`` and in each model. The
committed copies (``plant_fmu/_variables.py``, ``plant_fmu/c/plant_variables.h``, ...) are
rewritten by ``python -m fmu_common.generate`` and checked fresh by tests/test_fmu_tables.py;
each build writes fresh ones into the FMU. Build time only.
"""

from __future__ import annotations

from fmu_common.variables import Check, Table, Variable

__all__ = ["c_header", "python_module", "settable_mask", "shim_header"]

_C_OPS = {">": "PARAM_GT", ">=": "PARAM_GE", "<": "PARAM_LT", "<=": "PARAM_LE",
          "==": "PARAM_EQ"}


def _c_string(text: str) -> str:
    """A C string literal of ``text`` (ASCII)."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _allowed(table: Table, var: Variable) -> tuple[int, ...] | None:
    """The values an Integer model parameter with an enumeration may take."""
    if var.type != "Integer" or var.enumeration is None:
        return None
    return tuple(item.value for item in table.enumerations[var.enumeration])


def settable_mask(var: Variable) -> str:
    """The ``SETTABLE_*`` mask of fmi2_states.h for ``var`` (FMI 2.0, section 4.2.4): an
    input (or a tunable parameter) wherever setting is allowed, a fixed parameter until
    initialisation ends, an output or a local never."""
    if var.causality == "input" or (var.causality == "parameter"
                                    and var.variability == "tunable"):
        return "SETTABLE_INPUT"
    if var.causality == "parameter":
        return "SETTABLE_PARAMETER"
    return "SETTABLE_NEVER"


def _rules(table: Table) -> list[tuple[Variable, Check]]:
    return [(var, check) for var in table.model_parameters for check in var.checks]


def _note(table: Table, check: Check) -> str:
    """What a refusal by ``check`` adds after its bound: the meaning of the derived quantity
    it names (empty for a parameter or a number)."""
    derived = [table.derived_quantity(ref) for ref in check.refs]
    return "; ".join(d.description for d in derived if d is not None)


def python_module(table: Table, source: str) -> str:
    """The text of ``_variables.py`` for ``table`` (``source``: the table's path as shown)."""
    lines = [
        "# ruff: noqa: E501",
        f'"""The variables of {table.model_identifier}, generated from {source} by',
        "fmu_common/codegen.py: do not edit (``make generate`` rewrites it).",
        "",
        "Data only, no imports: bundled into the FMU with the model modules. Row order is",
        'the value reference of the pythonfmu FMU."""',
        "",
        f"MODEL_IDENTIFIER = {table.model_identifier!r}",
        f"ERROR_VARIABLE = {table.error_variable!r}",
        "",
        "#: Every variable in row order: (name, causality, variability, type, unit, start,",
        "#: description with the enumeration's values).",
        "VARIABLES = (",
    ]
    for var in table.pythonfmu_variables():
        row = (var.name, var.causality, var.variability, var.type, var.unit, var.start,
               table.full_description(var))
        lines.append(f"    {row!r},")
    lines += [")", ""]
    lines.append(f"INPUTS = {tuple(v.name for v in table.of('input'))!r}")
    lines.append(f"OUTPUTS = {tuple(v.name for v in table.of('output'))!r}")
    lines += ["", "#: The model parameters in row order: (name, type, start, allowed values or "
                  "None).", "PARAMETERS = ("]
    for var in table.model_parameters:
        lines.append(f"    {(var.name, var.type, var.start, _allowed(table, var))!r},")
    lines += [")", "", "#: The derived quantities a rule may name (the model computes them):",
              "#: (name, unit, description).", "DERIVED = ("]
    lines += [f"    {(d.name, d.unit, d.description)!r}," for d in table.derived]
    lines += [")", "", "#: The accept rules in row order: (name, op, number, sign, refs, when,",
              "#: bound text, when text, note); see fmu_common/param_check.py.", "RULES = ("]
    for var, c in _rules(table):
        rule = (var.name, c.op, c.number, c.sign, c.refs, c.when, c.bound_text, c.when_text,
                _note(table, c))
        lines.append(f"    {rule!r},")
    lines += [")", "", "#: Every enumeration: name -> ((item, value, description, extra), ...).",
              "ENUMERATIONS = {"]
    for name, items in table.enumerations.items():
        lines.append(f"    {name!r}: (")
        for item in items:
            lines.append(f"        {(item.name, item.value, item.description, item.extra)!r},")
        lines.append("    ),")
    lines += ["}", ""]
    return "\n".join(lines)


def c_header(table: Table, prefix: str, source: str) -> str:
    """The text of the C header for ``table``; every name starts with ``prefix`` (e.g.
    ``PLANT``). Macros and enumerations only (no storage): each C file expands what it
    uses (``PLANT_RULES(X)`` ...)."""
    guard = f"{prefix}_VARIABLES_H"
    params = table.model_parameters
    index = {v.name: f"{prefix}_P_{v.name}" for v in params}
    out = [f"/* The variables of {table.model_identifier}, generated from {source} by",
           " * fmu_common/codegen.py: do not edit (make generate rewrites it). */",
           f"#ifndef {guard}", f"#define {guard}", "",
           f'#define {prefix}_MODEL_IDENTIFIER "{table.model_identifier}"', "",
           "/* The model parameters in row order: their index in the parameter vector. */",
           "enum {"]
    out += [f"    {index[v.name]}, /* {v.unit or '-'}: {v.description} */" for v in params]
    out += [f"    {prefix}_N_PARAMETERS", "};", ""]
    derived = {d.name: f"{prefix}_D_{d.name}" for d in table.derived}
    out += ["/* The derived quantities a rule may name, computed by the model from the",
            " * parameters: their index in the checked vector (after the parameters). */",
            "enum {"]
    out += [f"    {derived[d.name]}{' = ' + prefix + '_N_PARAMETERS' if i == 0 else ''}, "
            f"/* {d.unit or '-'}: {d.description} */" for i, d in enumerate(table.derived)]
    out += [f"    {prefix}_N_CHECKED{'' if table.derived else ' = ' + prefix + '_N_PARAMETERS'}",
            "};", f"#define {prefix}_N_DERIVED ({prefix}_N_CHECKED - {prefix}_N_PARAMETERS)",
            ""]
    index.update(derived)
    out.append(f"#define {prefix}_PARAMETER_NAMES {{" + ", ".join(
        _c_string(v.name) for v in params) + "}")
    out.append(f"#define {prefix}_PARAMETER_STARTS {{" + ", ".join(
        repr(float(v.start)) for v in params) + "}")
    out.append(f"#define {prefix}_PARAMETER_TYPES {{" + ", ".join(
        "PARAM_INTEGER" if v.type == "Integer" else "PARAM_REAL" for v in params) + "}")
    out += ["", "/* The values an Integer parameter may take: X(parameter, value). */",
            f"#define {prefix}_ALLOWED(X) \\"]
    out += [f"    X({index[v.name]}, {value}) \\" for v in params
            for value in (_allowed(table, v) or ())]
    out += ["", "/* The accept rules in row order: X(parameter, op, number, sign, ref_a, ref_b,",
            " * when, when_op, when_value, bound_text, when_text, note); -1: no reference. */",
            f"#define {prefix}_RULES(X) \\"]
    for var, c in _rules(table):
        refs = [index[r] for r in c.refs] + ["-1"] * (2 - len(c.refs))
        when, when_op, when_value = ((index[c.when[0]], _C_OPS[c.when[1]], repr(c.when[2]))
                                     if c.when else ("-1", "PARAM_GT", "0.0"))
        out.append(f"    X({index[var.name]}, {_C_OPS[c.op]}, {c.number!r}, {c.sign!r}, "
                   f"{refs[0]}, {refs[1]}, {when}, {when_op}, {when_value}, "
                   f"{_c_string(c.bound_text)}, {_c_string(c.when_text)}, "
                   f"{_c_string(_note(table, c))}) \\")
    out.append("")
    for causality, tag in (("input", "IN"), ("output", "OUT")):
        names = [v.name for v in table.of(causality)]
        out += [f"/* The {causality}s in row order: their index in the {causality} vector. */",
                "enum {"]
        out += [f"    {prefix}_{tag}_{name}," for name in names]
        out += [f"    {prefix}_N_{causality.upper()}S", "};", ""]
    for name, items in table.enumerations.items():
        out += [f"/* enumeration {name} */", "enum {"]
        out += [f"    {prefix}_{name.upper()}_{item.name.upper()} = {item.value}, "
                f"/* {item.description} */" for item in items]
        out += ["};", ""]
    kinds = {"input": "FMU_INPUT", "output": "FMU_OUTPUT", "parameter": "FMU_PARAMETER",
             "local": "FMU_LOCAL"}
    slots = {"input": f"{prefix}_IN_", "output": f"{prefix}_OUT_", "parameter": f"{prefix}_P_",
             "local": f"{prefix}_L_"}
    native = table.native_variables()
    locals_ = [v for v in native if v.causality == "local"]
    out += ["/* The locals of the native variants in value-reference order: their index in the",
            " * local vector. */", "enum {"]
    out += [f"    {prefix}_L_{v.name}, /* {v.unit or '-'}: {v.description} */" for v in locals_]
    out += [f"    {prefix}_N_LOCALS", "};", ""]
    if table.model_exchange:
        out += ["/* Model Exchange: the continuous states in order, X(index, value reference of",
                " * the state, value reference of its derivative). */",
                f"#define {prefix}_STATES(X) \\"]
        out += [f"    X({i}, {state.native_vr}, {der.native_vr}) \\"
                for i, (state, der) in enumerate(table.states())]
        out += ["", f"#define {prefix}_N_STATES {len(table.states())}", "",
                "/* Model Exchange: the event indicators, in order. */", "enum {"]
        out += [f"    {prefix}_Z_{z.name}, /* {z.description} */"
                for z in table.event_indicators]
        out += [f"    {prefix}_N_EVENT_INDICATORS", "};", ""]
    out += ["/* The variables of the native variants, by value reference: X(value reference,",
            " * type, kind, index in the vector of that kind, states it may be set in). */",
            f"#define {prefix}_NATIVE_VARIABLES(X) \\"]
    out += [f"    X({v.native_vr}, FMU_{v.type.upper()}, {kinds[v.causality]}, "
            f"{slots[v.causality]}{v.name}, {settable_mask(v)}) \\" for v in native]
    out += ["", f"#define {prefix}_N_NATIVE_VARIABLES {len(native)}", "", "#endif", ""]
    return "\n".join(out)


def shim_header(table: Table, source: str) -> str:
    """The text of ``shim_variables.h``: what the status shim of a pythonfmu FMU
    (fmu_common/c/pythonfmu_shim.c) knows of its variables. The value reference is the table
    row (pythonfmu numbers its variables in registration order, the slave registers the
    rows in order). Macros only: ``SHIM_VARIABLES(X)`` rows X(value reference, name, type,
    states it may be set in)."""
    error = table.error_variable
    out = [f"/* The variables of {table.model_identifier} for its status shim, generated "
           f"from {source}",
           " * by fmu_common/codegen.py (fmu_common/build.py writes it into each build). */",
           "#ifndef SHIM_VARIABLES_H", "#define SHIM_VARIABLES_H", "",
           f'#define SHIM_MODEL_IDENTIFIER "{table.model_identifier}"',
           "/* Value reference of the Integer error variable the shim reads after",
           " * fmi2ExitInitializationMode (-1: none). */",
           f"#define SHIM_ERROR_VR {table[error].vr if error else -1}",
           f"#define SHIM_N_VARIABLES {len(table.pythonfmu_variables())}", "",
           "#define SHIM_VARIABLES(X) \\"]
    out += [f"    X({v.vr}, {_c_string(v.name)}, SHIM_{v.type.upper()}, {settable_mask(v)}) \\"
            for v in table.pythonfmu_variables()]
    out += ["", "#endif", ""]
    return "\n".join(out)
