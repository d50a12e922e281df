/*
 * The elementary functions of the project's C cores, from +, -, *, / and bit operations
 * only, so that a core gives the same bits on every IEEE-754 double platform (glibc,
 * mingw-w64 on Windows, Wine, macOS): the platforms' libm differ in the last bits of
 * tanh, log, sin and cos (docs/plant.md, "Portable maths"). fmu_common/ehss_math.py
 * performs exactly the same operations in Python floats; tests/test_fmu_ehss_math.py holds
 * the two equal bit for bit and measures the error against a 60-digit reference (at most
 * 2 ulp here).
 *
 *   ehss_floor, ehss_ceil  exact (as C99 floor, ceil)
 *   ehss_round_half_even   exact (as Python's round(x) of a float)
 *   ehss_expm1             exp(x) - 1 for |x| <= 700 (argument reduction by ln 2, Taylor
 *                          polynomial of degree 14 on |r| <= ln2/2)
 *   ehss_exp               exp(x) = 2^k (1 + expm1(r)) for |x| <= 700 (the same
 *                          reduction); 0 below -700, +inf above 700
 *   ehss_tanh              Taylor series to x^27 below |x| = 0.3, else from
 *                          ehss_expm1(2|x|); +-1 beyond |x| = 22
 *   ehss_log               x = m 2^e, m in [sqrt(2)/2, sqrt(2)], log(m) = 2 atanh(s) with
 *                          s = (m - 1)/(m + 1), series to s^21
 *   ehss_sin, ehss_cos     reduction by pi/2 (three-part constant, exact products for
 *                          |x| < 2^28), Taylor kernels to degree 19 / 20 on |r| <= pi/4;
 *                          NaN outside |x| < 2^28 (the cores use [0, 2 pi))
 *
 * Compile with -ffp-contract=off and without fast-math; no long double, SSE2 on x86-64.
 * static inline: each core compiles its own copy, nothing is exported.
 */
#ifndef EHSS_MATH_H
#define EHSS_MATH_H

#include <stdint.h>
#include <string.h>

/* EHSS_INLINE: a function of a core's step that is inlined into every caller, so that its
 * results stay in registers (an out-of-line call returns them through memory, and the
 * caller's packed loads of them then wait for the scalar stores). Inlining changes no
 * operation and no result. GCC, Clang and MinGW-w64 honour it; other compilers see plain
 * static inline. */
#if defined(__GNUC__)
#define EHSS_INLINE static inline __attribute__((always_inline))
#else
#define EHSS_INLINE static inline
#endif

static inline uint64_t ehss_bits(double x) {
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

static inline double ehss_from_bits(uint64_t b) {
    double x;
    memcpy(&x, &b, sizeof x);
    return x;
}

/* 2^k for -1022 <= k <= 1023 (math.ldexp(1.0, k)). */
static inline double ehss_pow2(int k) { return ehss_from_bits((uint64_t)(k + 1023) << 52); }

/* floor(x), exact: adding and removing 2^52 rounds to an integer (round to nearest),
 * corrected by one where that went up. +-0, NaN, +-inf and |x| >= 2^52 are returned. */
static inline double ehss_floor(double x) {
    const double two52 = 4503599627370496.0;
    if (!(x > -two52 && x < two52) || x == 0.0) return x;
    double r = x >= 0.0 ? (x + two52) - two52 : (x - two52) + two52;
    return r > x ? r - 1.0 : r;
}

/* ceil(x) = -floor(-x), exact. */
static inline double ehss_ceil(double x) { return -ehss_floor(-x); }

/* Python's round(x) of a finite float: the nearest integer, halves to even. */
static inline double ehss_round_half_even(double x) {
    double r = ehss_floor(x);
    double d = x - r; /* exact: the fraction of x */
    if (d > 0.5 || (d == 0.5 && ehss_floor(0.5 * r) != 0.5 * r)) r += 1.0;
    return r;
}

#define EHSS_LN2_HI 0.6931471805598903    /* ln 2 to 42 bits: e ln2_hi exact, |e| < 2^11 */
#define EHSS_LN2_LO 5.497923018708371e-14 /* ln 2 - EHSS_LN2_HI */
#define EHSS_INV_LN2 1.4426950408889634
#define EHSS_SQRT2 1.4142135623730951

/* The polynomial of the n coefficients c (highest power first) at z, by Horner's rule:
 * q = c[0], then q = c[i] + z q for i = 1 .. n-1 (fmu_common/ehss_math.py: _horner, the
 * same operations in the same order). The kernels below pass their Taylor coefficients. */
EHSS_INLINE double ehss_horner(double z, const double *c, int n) {
    double q = c[0];
    for (int i = 1; i < n; ++i) q = c[i] + z * q;
    return q;
}

/* exp(r) - 1 for |r| <= ln2/2 (0.3466): r (1 + r/2! + r^2/3! + ... + r^13/14!). */
static inline double ehss_expm1_kernel(double r) {
    /* 1/14!, 1/13!, ..., 1/2!, 1/1! */
    /* clang-format off */
    static const double c[] = {
        1.1470745597729725e-11, 1.6059043836821613e-10, 2.08767569878681e-09,
        2.505210838544172e-08, 2.755731922398589e-07, 2.7557319223985893e-06,
        2.48015873015873e-05, 0.0001984126984126984, 0.001388888888888889,
        0.008333333333333333, 0.041666666666666664, 0.16666666666666666,
        0.5, 1.0};
    /* clang-format on */
    return r * ehss_horner(r, c, (int)(sizeof c / sizeof c[0]));
}

/* exp(x) - 1 for |x| <= 700: x = k ln2 + r, exp(x) - 1 = (2^k - 1) + 2^k expm1(r). */
static inline double ehss_expm1(double x) {
    double k = ehss_floor(x * EHSS_INV_LN2 + 0.5);
    double r = (x - k * EHSS_LN2_HI) - k * EHSS_LN2_LO;
    double p = ehss_expm1_kernel(r);
    if (k == 0.0) return p;
    double two_k = ehss_pow2((int)k);
    return (two_k - 1.0) + two_k * p;
}

/* exp(x) for |x| <= 700: x = k ln2 + r, exp(x) = 2^k + 2^k expm1(r) (the products by 2^k
 * exact); 0 below -700, +inf above 700 (within a factor of 10^4 of the double range's
 * ends), NaN gives NaN. */
static inline double ehss_exp(double x) {
    if (x != x) return x;
    if (x < -700.0) return 0.0;
    if (x > 700.0) return ehss_from_bits(0x7ff0000000000000ULL);
    double k = ehss_floor(x * EHSS_INV_LN2 + 0.5);
    double r = (x - k * EHSS_LN2_HI) - k * EHSS_LN2_LO;
    double two_k = ehss_pow2((int)k);
    return two_k + two_k * ehss_expm1_kernel(r);
}

/* tanh(a) for |a| < 0.3: its Taylor series to a^27 (coefficients 2^2n (2^2n - 1) B_2n /
 * (2n)!), a + a^3 (-1/3 + a^2 2/15 - ...). */
static inline double ehss_tanh_kernel(double a) {
    /* the coefficients of a^27, a^25, ..., a^5, a^3 */
    /* clang-format off */
    static const double c[] = {
        -6.451689215655431e-06, 1.5918905069328964e-05, -3.927832388331683e-05,
        9.691537956929451e-05, -0.00023912911424355248, 0.000590027440945586,
        -0.0014558343870513183, 0.003592128036572481, -0.008863235529902197,
        0.021869488536155203, -0.05396825396825397, 0.13333333333333333,
        -0.3333333333333333};
    /* clang-format on */
    double z = a * a;
    return a + (a * z) * ehss_horner(z, c, (int)(sizeof c / sizeof c[0]));
}

/* tanh(x): the Taylor kernel below |x| = 0.3, else E / (E + 2) with E = expm1(2|x|), the
 * sign of x; x itself below 2^-28 (where tanh(x) rounds to x), +-1 beyond 22 (where it
 * rounds to +-1). NaN gives NaN. */
static inline double ehss_tanh(double x) {
    if (x != x) return x;
    double a = x < 0.0 ? -x : x;
    if (a < 3.725290298461914e-09) return x; /* 2^-28 */
    double t;
    if (a < 0.3) {
        t = ehss_tanh_kernel(a);
    } else if (a > 22.0) {
        t = 1.0;
    } else {
        double e = ehss_expm1(2.0 * a);
        t = e / (e + 2.0);
    }
    return x < 0.0 ? -t : t;
}

/* log(x): -inf at 0, NaN below 0 and for NaN, +inf at +inf. */
static inline double ehss_log(double x) {
    if (x != x || x < 0.0) return ehss_from_bits(0x7ff8000000000000ULL);
    if (x == 0.0) return -ehss_from_bits(0x7ff0000000000000ULL);
    if (x > 1.7976931348623157e308) return x;
    uint64_t b = ehss_bits(x);
    int e = (int)(b >> 52) - 1023;
    if (e == -1023) { /* subnormal: scale by 2^54 */
        b = ehss_bits(x * 18014398509481984.0);
        e = (int)(b >> 52) - 1023 - 54;
    }
    double m = ehss_from_bits((b & 0x000fffffffffffffULL) | 0x3ff0000000000000ULL);
    if (m > EHSS_SQRT2) { /* m in [sqrt(2)/2, sqrt(2)] */
        m = 0.5 * m;
        e += 1;
    }
    double f = m - 1.0; /* exact */
    double s = f / (2.0 + f);
    double z = s * s;
    /* 2/21, 2/19, ..., 2/5, 2/3 */
    /* clang-format off */
    static const double c[] = {
        0.09523809523809523, 0.10526315789473684, 0.11764705882352941,
        0.13333333333333333, 0.15384615384615385, 0.18181818181818182,
        0.2222222222222222, 0.2857142857142857, 0.4,
        0.6666666666666666};
    /* clang-format on */
    double r = z * ehss_horner(z, c, (int)(sizeof c / sizeof c[0]));
    double hfsq = 0.5 * f * f;
    double de = (double)e;
    /* log(1 + f) = f - (hfsq - s (hfsq + R)), since 2s = f - s f and s f = hfsq (1 - s) */
    return de * EHSS_LN2_HI + (f - (hfsq - (s * (hfsq + r) + de * EHSS_LN2_LO)));
}

#define EHSS_PIO2_1 1.5707963109016418 /* pi/2 in three parts of 25, 25 and 53 bits */
#define EHSS_PIO2_2 1.5893254712295857e-08
#define EHSS_PIO2_3 6.123233995736766e-17
#define EHSS_TWO_OVER_PI 0.6366197723675814

/* sin(r) for |r| <= pi/4: r + r^3 (-1/3! + r^2/5! - ... - r^16/19!). */
static inline double ehss_sin_kernel(double r) {
    /* -1/19!, 1/17!, ..., 1/5!, -1/3! */
    /* clang-format off */
    static const double c[] = {
        -8.22063524662433e-18, 2.8114572543455206e-15, -7.647163731819816e-13,
        1.6059043836821613e-10, -2.505210838544172e-08, 2.7557319223985893e-06,
        -0.0001984126984126984, 0.008333333333333333, -0.16666666666666666};
    /* clang-format on */
    double z = r * r;
    return r + (r * z) * ehss_horner(z, c, (int)(sizeof c / sizeof c[0]));
}

/* cos(r) for |r| <= pi/4: w = 1 - r^2/2 with its rounding error, + r^4 (1/4! - ...). */
static inline double ehss_cos_kernel(double r) {
    /* 1/20!, -1/18!, ..., -1/6!, 1/4! */
    /* clang-format off */
    static const double c[] = {
        4.110317623312165e-19, -1.5619206968586225e-16, 4.779477332387385e-14,
        -1.1470745597729725e-11, 2.08767569878681e-09, -2.755731922398589e-07,
        2.48015873015873e-05, -0.001388888888888889, 0.041666666666666664};
    /* clang-format on */
    double z = r * r;
    double q = ehss_horner(z, c, (int)(sizeof c / sizeof c[0]));
    double hz = 0.5 * z;
    double w = 1.0 - hz;
    return w + (((1.0 - w) - hz) + (z * z) * q);
}

/* x = k pi/2 + r, |r| <= pi/4 (about): k into *quadrant (k mod 4), r returned; NaN when
 * x is not within |x| < 2^28. */
static inline double ehss_reduce_pio2(double x, int *quadrant) {
    if (!(x > -268435456.0 && x < 268435456.0)) {
        *quadrant = 0;
        return ehss_from_bits(0x7ff8000000000000ULL);
    }
    double k = ehss_floor(x * EHSS_TWO_OVER_PI + 0.5);
    *quadrant = (int)((int64_t)k & 3);
    return ((x - k * EHSS_PIO2_1) - k * EHSS_PIO2_2) - k * EHSS_PIO2_3;
}

static inline double ehss_sin(double x) {
    int n;
    double r = ehss_reduce_pio2(x, &n);
    switch (n) {
    case 0: return ehss_sin_kernel(r);
    case 1: return ehss_cos_kernel(r);
    case 2: return -ehss_sin_kernel(r);
    default: return -ehss_cos_kernel(r);
    }
}

static inline double ehss_cos(double x) {
    int n;
    double r = ehss_reduce_pio2(x, &n);
    switch (n) {
    case 0: return ehss_cos_kernel(r);
    case 1: return -ehss_sin_kernel(r);
    case 2: return -ehss_cos_kernel(r);
    default: return ehss_sin_kernel(r);
    }
}

#endif
