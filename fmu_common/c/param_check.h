/*
 * Accept or reject a parameter vector by the rules of its variable table: the C twin of
 * fmu_common/param_check.py (check_parameters), same order, same messages. Knows no model
 * variable: the rules come from the generated header of the model (<PREFIX>_RULES(X),
 * <PREFIX>_ALLOWED(X), <PREFIX>_PARAMETER_TYPES, <PREFIX>_PARAMETER_NAMES).
 *
 * Standard C99 and libm only; no FMI, no Python.
 */
#ifndef EHSS_PARAM_CHECK_H
#define EHSS_PARAM_CHECK_H

#include <stddef.h>

typedef enum { PARAM_GT, PARAM_GE, PARAM_LT, PARAM_LE, PARAM_EQ } ParamOp;
typedef enum { PARAM_REAL, PARAM_INTEGER } ParamType;

/* One accept rule: values[param] OP bound, only when values[when] WHEN_OP when_value
 * (when = -1: always). bound = number, or sign * values[ref_a] (* values[ref_b]): a
 * parameter, or a derived quantity (its index after the parameters); note: what a refusal
 * adds after the bound (the derived quantity's meaning), or "". */
typedef struct {
    int param;
    ParamOp op;
    double number;
    double sign;
    int ref_a, ref_b;
    int when;
    ParamOp when_op;
    double when_value;
    const char *bound_text;
    const char *when_text;
    const char *note;
} ParamRule;

/* One value an Integer parameter may take (a parameter without entries takes any). */
typedef struct {
    int param;
    double value;
} ParamAllowed;

typedef struct {
    size_t n;                 /* parameters */
    const char *const *names; /* n names, row order */
    const ParamType *types;   /* n types */
    const ParamRule *rules;
    size_t n_rules;
    const ParamAllowed *allowed;
    size_t n_allowed;
} ParamTable;

/* Expands a generated X(...) row into a ParamRule / ParamAllowed initialiser. */
#define PARAM_RULE(p, op, num, sign, a, b, when, when_op, when_value, bound, when_text, note)  \
    {p, op, num, sign, a, b, when, when_op, when_value, bound, when_text, note},
#define PARAM_ALLOWED(p, value) {p, value},

/* The ParamTable TABLE of a core and the arrays it points to (PARAMETER_NAMES,
 * PARAMETER_TYPES, RULES, ALLOWED), from the generated header of prefix PREFIX
 * (PLANT_RULES(X), PLANT_ALLOWED(X), ...). */
#define PARAM_TABLE(PREFIX)                                                                    \
    static const char *const PARAMETER_NAMES[] = PREFIX##_PARAMETER_NAMES;                     \
    static const ParamType PARAMETER_TYPES[] = PREFIX##_PARAMETER_TYPES;                       \
    static const ParamRule RULES[] = {PREFIX##_RULES(PARAM_RULE)};                             \
    static const ParamAllowed ALLOWED[] = {PREFIX##_ALLOWED(PARAM_ALLOWED){-1, 0.0}};          \
    static const ParamTable TABLE = {PREFIX##_N_PARAMETERS,                                    \
                                     PARAMETER_NAMES,                                          \
                                     PARAMETER_TYPES,                                          \
                                     RULES,                                                    \
                                     sizeof RULES / sizeof RULES[0],                           \
                                     ALLOWED,                                                  \
                                     sizeof ALLOWED / sizeof ALLOWED[0] - 1}

/* The index of the first parameter that values[0 .. t->n) violates, with the reason
 * ("must be > 0, got 0.0") in message[0 .. size); -1 if every value is accepted. values
 * continues with the derived quantities the rules name (after the n parameters). */
int param_check(const ParamTable *t, const double *values, char *message, size_t size);

/* value as Python's repr(float) writes it: the shortest digits that read back exactly,
 * fixed notation for decimal exponents -4 .. 15, else d.ddde+XX ("nan", "inf", "-0.0"). */
void format_repr(double value, char *out, size_t size);

#endif
