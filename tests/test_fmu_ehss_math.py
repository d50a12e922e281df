"""The portable elementary functions: fmu_common/ehss_math.py and its C twin
fmu_common/c/ehss_math.h give the same bits, and both are within 2 ulp of a 60-digit
reference (Python's decimal module) on the domains the cores use and beyond."""

from __future__ import annotations

import ctypes
import math
import random
import struct
from collections.abc import Callable
from decimal import Decimal, localcontext
from pathlib import Path

import pytest

from fmu_common import ehss_math
from fmu_common.build import C_DIR, compile_library

PROBE = Path(__file__).resolve().parent / "support" / "ehss_math_probe.c"
NAMES = ("tanh", "log", "sin", "cos", "expm1", "exp", "floor", "ceil", "round_half_even")


@pytest.fixture(scope="module")
def native(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Callable[[float], float]]:
    """The C functions, compiled with the cores' flags (fmu_common.build.CFLAGS)."""
    library = ctypes.CDLL(str(compile_library(tmp_path_factory.mktemp("probe") / "probe.so",
                                              [PROBE], include_dirs=[C_DIR])))
    functions = {}
    for name in NAMES:
        fn = getattr(library, f"probe_{name}")
        fn.restype, fn.argtypes = ctypes.c_double, [ctypes.c_double]
        functions[name] = fn
    return functions


def bits(x: float) -> int:
    return struct.unpack("<q", struct.pack("<d", x))[0]


def ulps(a: float, b: float) -> int:
    """Distance in units in the last place (same sign assumed; 0 when equal)."""
    return 0 if a == b else abs(bits(a) - bits(b))


# -- the 60-digit reference -----------------------------------------------------------------

def _pi() -> Decimal:
    """pi by Machin's formula, 70 digits."""
    def arctan_inv(n: int) -> Decimal:
        x = Decimal(1) / n
        x2, term, total, k = x * x, x, x, 1
        while abs(term) > Decimal(10) ** -72:
            term *= -x2
            k += 2
            total += term / k
        return total
    with localcontext() as ctx:
        ctx.prec = 75
        return 4 * (4 * arctan_inv(5) - arctan_inv(239))


PI = _pi()


def ref_sin_cos(x: float) -> tuple[float, float]:
    with localcontext() as ctx:
        ctx.prec = 60
        d = Decimal(x)
        k = (d / (PI / 2)).to_integral_value()
        r = d - k * (PI / 2)
        s = c = Decimal(0)
        term_s, term_c, n = r, Decimal(1), 0
        while abs(term_s) > Decimal(10) ** -65 or abs(term_c) > Decimal(10) ** -65:
            s += term_s
            c += term_c
            term_s *= -r * r / ((2 * n + 2) * (2 * n + 3))
            term_c *= -r * r / ((2 * n + 1) * (2 * n + 2))
            n += 1
        q = int(k) % 4
        sin_x, cos_x = [(s, c), (c, -s), (-s, -c), (-c, s)][q]
        return float(sin_x), float(cos_x)


def reference(name: str, x: float) -> float:
    with localcontext() as ctx:
        ctx.prec = 60
        d = Decimal(x)
        if name == "tanh":
            e = (2 * d).exp()
            return float((e - 1) / (e + 1))
        if name == "log":
            return float(d.ln())
        if name == "expm1":
            return float(d.exp() - 1)
        if name == "exp":
            return float(d.exp())
    return ref_sin_cos(x)[0 if name == "sin" else 1]


#: (function, argument generator) of each accuracy case.
CASES = {
    "tanh friction range": ("tanh", lambda r: r.uniform(-30.0, 30.0)),
    "tanh near 0": ("tanh", lambda r: r.uniform(-1.0, 1.0)),
    "tanh tiny": ("tanh", lambda r: math.ldexp(r.uniform(0.5, 1.0), r.randint(-40, -1))),
    "log (0, 1]": ("log", lambda r: 1.0 - r.random()),
    "log wide": ("log", lambda r: math.exp(r.uniform(-700.0, 700.0))),
    "log near 1": ("log", lambda r: 1.0 + r.uniform(-1e-3, 1e-3)),
    "sin [0, 2 pi)": ("sin", lambda r: r.random() * 2.0 * math.pi),
    "cos [0, 2 pi)": ("cos", lambda r: r.random() * 2.0 * math.pi),
    "sin wide": ("sin", lambda r: r.uniform(-1e4, 1e4)),
    "cos wide": ("cos", lambda r: r.uniform(-1e4, 1e4)),
    "expm1": ("expm1", lambda r: r.uniform(-40.0, 40.0)),
    "exp Stribeck range": ("exp", lambda r: -r.uniform(0.0, 50.0)),
    "exp wide": ("exp", lambda r: r.uniform(-700.0, 700.0)),
}


@pytest.mark.parametrize("case", list(CASES))
def test_python_and_c_agree_bit_for_bit_and_within_2_ulp(native, case: str) -> None:
    name, draw = CASES[case]
    rng = random.Random(case)
    py, c = getattr(ehss_math, name), native[name]
    worst = 0
    for _ in range(3000):
        x = draw(rng)
        a = py(x)
        assert bits(a) == bits(c(x)), (name, x)
        worst = max(worst, ulps(a, reference(name, x)))
    assert worst <= 2, (case, worst)


def test_many_more_arguments_agree_bit_for_bit(native) -> None:
    """100,000 arguments per function (no reference: the bits of Python and C)."""
    rng = random.Random(11)
    for name, draw in (("tanh", lambda: rng.uniform(-25.0, 25.0)),
                       ("log", lambda: 1.0 - rng.random()),
                       ("sin", lambda: rng.random() * 2.0 * math.pi),
                       ("cos", lambda: rng.random() * 2.0 * math.pi),
                       ("exp", lambda: -rng.uniform(0.0, 50.0))):
        py, c = getattr(ehss_math, name), native[name]
        for _ in range(100_000):
            x = draw()
            assert bits(py(x)) == bits(c(x)), (name, x)


SPECIAL = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1e-300, 3.725290298461914e-09,
           0.3, -0.3, 0.29999999999999993, 1.0, 22.0, 22.000000000000004, 700.0, 1e300,
           math.inf, -math.inf, math.nan, math.pi, math.pi / 2, -math.pi, 2 * math.pi,
           268435455.0, 268435456.0, -268435456.0]


@pytest.mark.parametrize("name", ["tanh", "log", "sin", "cos", "exp"])
def test_special_arguments_agree(native, name: str) -> None:
    py, c = getattr(ehss_math, name), native[name]
    for x in SPECIAL:
        a, b = py(x), c(x)
        assert bits(a) == bits(b) or (math.isnan(a) and math.isnan(b)), (name, x, a, b)


def test_special_values() -> None:
    m = ehss_math
    assert m.tanh(0.0) == 0.0 and math.copysign(1.0, m.tanh(-0.0)) == -1.0
    assert m.tanh(math.inf) == 1.0 and m.tanh(-math.inf) == -1.0 and m.tanh(30.0) == 1.0
    assert math.isnan(m.tanh(math.nan))
    assert m.log(0.0) == -math.inf and m.log(math.inf) == math.inf and m.log(1.0) == 0.0
    assert math.isnan(m.log(-1.0)) and math.isnan(m.log(math.nan))
    assert ulps(m.log(5e-324), reference("log", 5e-324)) <= 1  # subnormal
    assert m.sin(0.0) == 0.0 and m.cos(0.0) == 1.0
    assert m.exp(0.0) == 1.0 and m.exp(-0.0) == 1.0 and m.exp(-701.0) == 0.0
    assert m.exp(701.0) == math.inf and m.exp(-math.inf) == 0.0 and math.isnan(m.exp(math.nan))
    assert math.isnan(m.sin(1e9)) and math.isnan(m.cos(math.inf))


@pytest.mark.parametrize("name", ["floor", "ceil", "round_half_even"])
def test_exact_roundings_equal_pythons(native, name: str) -> None:
    expected = {"floor": math.floor, "ceil": math.ceil, "round_half_even": round}[name]
    values = [0.5, 1.5, 2.5, -0.5, -1.5, -2.5, 3.7, -3.7, 1e-300, -1e-300, 0.49999999999999994,
              4503599627370495.5, -4503599627370495.5, 1e15 + 0.5, 123456.5, 7.0, -7.0]
    rng = random.Random(3)
    values += [rng.uniform(-1e6, 1e6) for _ in range(2000)]
    for x in values:
        assert native[name](x) == expected(x), (name, x)
    assert native["floor"](-0.0) == 0.0 and math.copysign(1.0, native["floor"](-0.0)) == -1.0
    assert native["floor"](1e300) == 1e300 and math.isnan(native["floor"](math.nan))
