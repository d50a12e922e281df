/*
 * The table-driven parameter check (param_check.h), transcribing
 * fmu_common/param_check.py: check_parameters, in the same order with the same messages.
 */
#include "param_check.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const OP_TEXT[] = {">", ">=", "<", "<=", "=="};

static int compare(double value, ParamOp op, double bound) {
    switch (op) {
    case PARAM_GT: return value > bound;
    case PARAM_GE: return value >= bound;
    case PARAM_LT: return value < bound;
    case PARAM_LE: return value <= bound;
    default: return value == bound;
    }
}

void format_repr(double value, char *out, size_t size) {
    if (isnan(value)) {
        snprintf(out, size, "nan");
        return;
    }
    if (isinf(value)) {
        snprintf(out, size, value < 0 ? "-inf" : "inf");
        return;
    }
    if (value == 0.0) {
        snprintf(out, size, signbit(value) ? "-0.0" : "0.0");
        return;
    }
    /* the shortest %.Ne that reads back exactly: the correctly rounded shortest digits */
    char buf[40];
    for (int precision = 0; precision < 17; precision++) {
        snprintf(buf, sizeof buf, "%.*e", precision, value);
        if (strtod(buf, NULL) == value) break;
    }
    const char *p = buf;
    int negative = *p == '-';
    if (negative) p++;
    char digits[20];
    int n = 0;
    for (; *p && *p != 'e'; p++) {
        if (*p != '.') digits[n++] = *p;
    }
    digits[n] = '\0';
    int decpt = atoi(p + 1) + 1; /* digits d1 d2 ... stand for 0.d1d2... x 10^decpt */
    char text[64];
    static const char zeros[] = "0000000000000000";
    if (decpt > -4 && decpt <= 16) { /* fixed notation, as repr */
        if (decpt <= 0) {
            snprintf(text, sizeof text, "0.%.*s%s", -decpt, zeros, digits);
        } else if (decpt >= n) {
            snprintf(text, sizeof text, "%s%.*s.0", digits, decpt - n, zeros);
        } else {
            snprintf(text, sizeof text, "%.*s.%s", decpt, digits, digits + decpt);
        }
    } else {
        int exponent = decpt - 1;
        snprintf(text, sizeof text, "%c%s%se%c%02d", digits[0], n > 1 ? "." : "", digits + 1,
                 exponent < 0 ? '-' : '+', exponent < 0 ? -exponent : exponent);
    }
    snprintf(out, size, "%s%s", negative ? "-" : "", text);
}

/* Why the Integer parameter i (value) is refused, into message; 0 if it is accepted. */
static int refuse_integer(const ParamTable *t, size_t i, double value, char *message,
                          size_t size) {
    char list[256] = "";
    size_t len = 0;
    int listed = 0;
    for (size_t k = 0; k < t->n_allowed; k++) {
        if ((size_t)t->allowed[k].param != i) continue;
        if (t->allowed[k].value == value) return 0;
        len += (size_t)snprintf(list + len, sizeof list - len, "%s%lld", listed ? ", " : "",
                                (long long)t->allowed[k].value);
        if (len >= sizeof list) len = sizeof list - 1;
        listed = 1;
    }
    if (!listed) return 0;
    snprintf(message, size, "must be one of %s, got %lld", list, (long long)value);
    return 1;
}

/* Does rule r refuse values? Then the reason into message (1), else 0. */
static int refused(const ParamRule *r, const double *values, char *message, size_t size) {
    char got[32], bound_text[32];
    if (r->when >= 0 && !compare(values[r->when], r->when_op, r->when_value)) return 0;
    double bound = r->number;
    if (r->ref_a >= 0) {
        bound = r->ref_b >= 0 ? r->sign * (values[r->ref_a] * values[r->ref_b])
                              : r->sign * values[r->ref_a];
    }
    if (compare(values[r->param], r->op, bound)) return 0;
    size_t len =
        (size_t)snprintf(message, size, "must be %s %s", OP_TEXT[r->op], r->bound_text);
    if (r->ref_a >= 0 && len < size) {
        format_repr(bound, bound_text, sizeof bound_text);
        len += (size_t)snprintf(message + len, size - len, " = %s", bound_text);
    }
    if (r->note[0] != '\0' && len < size) {
        len += (size_t)snprintf(message + len, size - len, " (%s)", r->note);
    }
    if (r->when >= 0 && len < size) {
        len += (size_t)snprintf(message + len, size - len, " if %s", r->when_text);
    }
    if (len < size) {
        format_repr(values[r->param], got, sizeof got);
        snprintf(message + len, size - len, ", got %s", got);
    }
    return 1;
}

int param_check(const ParamTable *t, const double *values, char *message, size_t size) {
    char got[32];
    for (size_t i = 0; i < t->n; i++) {
        if (t->types[i] == PARAM_INTEGER) {
            if (refuse_integer(t, i, values[i], message, size)) return (int)i;
        } else if (!isfinite(values[i])) {
            format_repr(values[i], got, sizeof got);
            snprintf(message, size, "must be finite, got %s", got);
            return (int)i;
        }
    }
    /* the rules in row order, those with a derived bound (an index after the parameters)
     * after all others */
    for (int late = 0; late < 2; late++) {
        for (size_t k = 0; k < t->n_rules; k++) {
            const ParamRule *r = &t->rules[k];
            int derived = (r->ref_a >= 0 && (size_t)r->ref_a >= t->n) ||
                          (r->ref_b >= 0 && (size_t)r->ref_b >= t->n);
            if (derived == late && refused(r, values, message, size)) return r->param;
        }
    }
    return -1;
}
