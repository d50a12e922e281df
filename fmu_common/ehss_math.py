"""The elementary functions of the project's numerics, the same bits on every platform.

Standard library only. The C twin is ``fmu_common/c/ehss_math.h``: each function here
performs exactly its operations, in the same order, in Python floats (IEEE-754 doubles), so
the Python references (plant_fmu/physics.py, plant_fmu/sensors.py) and the C cores agree bit
for bit, and so do Linux, Windows and macOS builds: the platforms' libm (and therefore
``math.tanh``, ``math.log``, ``math.sin``, ``math.cos``) differ in the last bits
(docs/plant.md, "Portable maths"). Only +, -, *, / and exact operations are used
(``math.floor``, ``math.frexp`` and ``math.ldexp`` are exact on every platform, where the C
twin splits the bits). tests/test_fmu_ehss_math.py holds Python and C equal and measures the
error against a 60-digit reference.

Each FMU bundles this file, byte for byte, into its core package (fmu_common/build.py); in
the project ``plant_fmu.ehss_math`` re-exports it. Accuracy: at most 2 ulp on the domains
below (1 ulp or less for most arguments).

* :func:`expm1`: exp(x) - 1 for |x| <= 700;
* :func:`exp`: exp(x) for |x| <= 700, 0 below, inf above (Stribeck friction);
* :func:`tanh`: every float (friction, plant_fmu/physics.py);
* :func:`log`: every float (Box-Muller, plant_fmu/sensors.py);
* :func:`sin`, :func:`cos`: |x| < 2^28, NaN outside (Box-Muller uses [0, 2 pi)).
"""

from __future__ import annotations

import math

__all__ = ["cos", "exp", "expm1", "log", "sin", "tanh"]

_floor = math.floor
_ldexp = math.ldexp
_frexp = math.frexp

LN2_HI = 0.6931471805598903  # ln 2 to 42 bits: e * LN2_HI is exact for |e| < 2^11
LN2_LO = 5.497923018708371e-14  # ln 2 - LN2_HI
INV_LN2 = 1.4426950408889634
SQRT2 = 1.4142135623730951
PIO2_1 = 1.5707963109016418  # pi/2 in three parts of 25, 25 and 53 bits
PIO2_2 = 1.5893254712295857e-08
PIO2_3 = 6.123233995736766e-17
TWO_OVER_PI = 0.6366197723675814
_NAN = float("nan")
_INF = float("inf")


def _horner(z: float, coefficients: tuple[float, ...]) -> float:
    """The polynomial with these coefficients (highest power first) at z, by Horner's rule:
    q = c0, then q = c + z q for each next c; the C twin's kernels evaluate the same
    operations in the same order (``fmu_common/c/ehss_math.h``)."""
    q = coefficients[0]
    for c in coefficients[1:]:
        q = c + z * q
    return q


#: exp(r) - 1 = r (1 + r/2! + ... + r^13/14!): 1/14! ... 1/1!.
_EXPM1 = (
    1.1470745597729725e-11, 1.6059043836821613e-10, 2.08767569878681e-09,
    2.505210838544172e-08, 2.755731922398589e-07, 2.7557319223985893e-06, 2.48015873015873e-05,
    0.0001984126984126984, 0.001388888888888889, 0.008333333333333333, 0.041666666666666664,
    0.16666666666666666, 0.5, 1.0,
)
#: tanh(a) = a + a^3 (...): the Taylor coefficients of a^27 ... a^3.
_TANH = (
    -6.451689215655431e-06, 1.5918905069328964e-05, -3.927832388331683e-05,
    9.691537956929451e-05, -0.00023912911424355248, 0.000590027440945586,
    -0.0014558343870513183, 0.003592128036572481, -0.008863235529902197, 0.021869488536155203,
    -0.05396825396825397, 0.13333333333333333, -0.3333333333333333,
)
#: log(m) = 2 atanh(s): 2/21 ... 2/3 of s^2.
_LOG = (
    0.09523809523809523, 0.10526315789473684, 0.11764705882352941, 0.13333333333333333,
    0.15384615384615385, 0.18181818181818182, 0.2222222222222222, 0.2857142857142857, 0.4,
    0.6666666666666666,
)
#: sin(r) = r + r^3 (...): the Taylor coefficients of r^19 ... r^3.
_SIN = (
    -8.22063524662433e-18, 2.8114572543455206e-15, -7.647163731819816e-13,
    1.6059043836821613e-10, -2.505210838544172e-08, 2.7557319223985893e-06,
    -0.0001984126984126984, 0.008333333333333333, -0.16666666666666666,
)
#: cos(r) = 1 - r^2/2 + r^4 (...): the Taylor coefficients of r^20 ... r^4.
_COS = (
    4.110317623312165e-19, -1.5619206968586225e-16, 4.779477332387385e-14,
    -1.1470745597729725e-11, 2.08767569878681e-09, -2.755731922398589e-07,
    2.48015873015873e-05, -0.001388888888888889, 0.041666666666666664,
)


def _expm1_kernel(r: float) -> float:
    """exp(r) - 1 for |r| <= ln2/2: r (1 + r/2! + ... + r^13/14!), Horner."""
    q = _horner(r, _EXPM1)
    return r * q


def expm1(x: float) -> float:
    """exp(x) - 1 for |x| <= 700: x = k ln2 + r, exp(x) - 1 = (2^k - 1) + 2^k expm1(r)."""
    k = _floor(x * INV_LN2 + 0.5)
    r = (x - k * LN2_HI) - k * LN2_LO
    p = _expm1_kernel(r)
    if k == 0:
        return p
    two_k = _ldexp(1.0, k)
    return (two_k - 1.0) + two_k * p


def exp(x: float) -> float:
    """exp(x) for |x| <= 700: x = k ln2 + r, exp(x) = 2^k + 2^k expm1(r); 0 below -700,
    inf above 700, NaN gives NaN."""
    if x != x:
        return x
    if x < -700.0:
        return 0.0
    if x > 700.0:
        return _INF
    k = _floor(x * INV_LN2 + 0.5)
    r = (x - k * LN2_HI) - k * LN2_LO
    two_k = _ldexp(1.0, k)
    return two_k + two_k * _expm1_kernel(r)


def _tanh_kernel(a: float) -> float:
    """tanh(a) for |a| < 0.3: its Taylor series to a^27."""
    z = a * a
    q = _horner(z, _TANH)
    return a + (a * z) * q


def tanh(x: float) -> float:
    """tanh(x): the Taylor kernel below |x| = 0.3, else E / (E + 2) with E = expm1(2|x|),
    the sign of x; x below 2^-28, +-1 beyond 22. NaN gives NaN."""
    if x != x:
        return x
    a = -x if x < 0.0 else x
    if a < 3.725290298461914e-09:
        return x
    if a < 0.3:
        t = _tanh_kernel(a)
    elif a > 22.0:
        t = 1.0
    else:
        e = expm1(2.0 * a)
        t = e / (e + 2.0)
    return -t if x < 0.0 else t


def log(x: float) -> float:
    """Natural logarithm: x = m 2^e with m in [sqrt(2)/2, sqrt(2)], log(m) = 2 atanh(s),
    s = (m - 1)/(m + 1). -inf at 0, NaN below 0 and for NaN, inf at inf."""
    if x != x or x < 0.0:
        return _NAN
    if x == 0.0:
        return -_INF
    if x > 1.7976931348623157e308:
        return x
    m, e = _frexp(x)  # x = m 2^e, m in [0.5, 1): as the C twin, m in [1, 2)
    m = 2.0 * m
    e = e - 1
    if m > SQRT2:
        m = 0.5 * m
        e = e + 1
    f = m - 1.0
    s = f / (2.0 + f)
    z = s * s
    r = _horner(z, _LOG)
    r = z * r
    hfsq = 0.5 * f * f
    de = float(e)
    return de * LN2_HI + (f - (hfsq - (s * (hfsq + r) + de * LN2_LO)))


def _sin_kernel(r: float) -> float:
    """sin(r) for |r| <= pi/4."""
    z = r * r
    q = _horner(z, _SIN)
    return r + (r * z) * q


def _cos_kernel(r: float) -> float:
    """cos(r) for |r| <= pi/4: w = 1 - r^2/2 with its rounding error, + r^4 (...)."""
    z = r * r
    q = _horner(z, _COS)
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * z) * q)


def _reduce(x: float) -> tuple[int, float]:
    """(k mod 4, r) with x = k pi/2 + r, |r| <= pi/4 (about); r NaN unless |x| < 2^28."""
    if not -268435456.0 < x < 268435456.0:
        return 0, _NAN
    k = _floor(x * TWO_OVER_PI + 0.5)
    return k & 3, ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3


def sin(x: float) -> float:
    """Sine of x [rad], |x| < 2^28 (NaN outside)."""
    n, r = _reduce(x)
    if n == 0:
        return _sin_kernel(r)
    if n == 1:
        return _cos_kernel(r)
    if n == 2:
        return -_sin_kernel(r)
    return -_cos_kernel(r)


def cos(x: float) -> float:
    """Cosine of x [rad], |x| < 2^28 (NaN outside)."""
    n, r = _reduce(x)
    if n == 0:
        return _cos_kernel(r)
    if n == 1:
        return -_sin_kernel(r)
    if n == 2:
        return -_cos_kernel(r)
    return _sin_kernel(r)
