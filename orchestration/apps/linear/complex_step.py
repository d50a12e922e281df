"""Complex-step differentiation: exact first derivatives of real code, to rounding.

For a function f that is real-analytic at x and evaluated with complex arithmetic,
Taylor's theorem gives f(x + i h) = f(x) + i h f'(x) - h^2 f''(x) / 2 - i h^3 f'''(x) / 6 +
..., so

    f'(x) = Im f(x + i h) / h + O(h^2)                                        (CS)

Unlike a finite difference, (CS) subtracts nothing: the imaginary part is computed by the
same operations as the real part, each with a relative rounding error of about one ulp,
so the result is f'(x) to rounding for any h small enough that the O(h^2) term is below
it. With h = 1e-200 that term is ~1e-400 f''', far below the ulp of anything a double can
hold: the derivative is exact to rounding (Squire and Trapp, SIAM Review 40 (1998) 110;
Martins, Sturdza and Alonso, ACM TOMS 29 (2003) 245).

The plant's reference right-hand side (``plant_fmu/physics.py: make_rhs``) is plain
arithmetic, square roots, ``tanh`` and ``exp``, and comparisons that choose a branch
(spool sign, laminar region, cavitation floor, end stops, spring window). :class:`Dual`
carries a complex value through it: arithmetic is complex arithmetic, comparisons look at
the real part only (so the branch taken is the branch of the real evaluation, and the
derivative is that branch's: one-sided exactly at a switching surface), and ``sqrt``,
``tanh``, ``exp`` are the complex functions (:data:`FUNCTIONS`, handed to ``make_rhs``).
Each branch is analytic, so (CS) holds inside it.
"""

from __future__ import annotations

import cmath
from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["FUNCTIONS", "STEP", "Dual", "jacobian"]

#: The imaginary step h of (CS). Any h below about 1e-20 x |x| gives the same digits; a
#: tiny one also keeps the O(h^2) change of the real part out of the branch tests.
STEP = 1e-200


def _z(value: object) -> complex:
    return value.z if isinstance(value, Dual) else complex(value)  # type: ignore[arg-type]


def _re(value: object) -> float:
    return value.z.real if isinstance(value, Dual) else float(value)  # type: ignore[arg-type]


class Dual:
    """A complex number whose comparisons see only its real part (see the module text)."""

    __slots__ = ("z",)

    def __init__(self, z: complex) -> None:
        self.z = complex(z)

    def __add__(self, other: object) -> Dual:
        return Dual(self.z + _z(other))

    __radd__ = __add__

    def __sub__(self, other: object) -> Dual:
        return Dual(self.z - _z(other))

    def __rsub__(self, other: object) -> Dual:
        return Dual(_z(other) - self.z)

    def __mul__(self, other: object) -> Dual:
        return Dual(self.z * _z(other))

    __rmul__ = __mul__

    def __truediv__(self, other: object) -> Dual:
        return Dual(self.z / _z(other))

    def __rtruediv__(self, other: object) -> Dual:
        return Dual(_z(other) / self.z)

    def __neg__(self) -> Dual:
        return Dual(-self.z)

    def __pos__(self) -> Dual:
        return self

    def __abs__(self) -> Dual:
        return Dual(-self.z if self.z.real < 0.0 else self.z)  # analytic on either side

    def __lt__(self, other: object) -> bool:
        return self.z.real < _re(other)

    def __le__(self, other: object) -> bool:
        return self.z.real <= _re(other)

    def __gt__(self, other: object) -> bool:
        return self.z.real > _re(other)

    def __ge__(self, other: object) -> bool:
        return self.z.real >= _re(other)

    def __eq__(self, other: object) -> bool:
        return self.z.real == _re(other)

    def __ne__(self, other: object) -> bool:
        return self.z.real != _re(other)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"Dual({self.z!r})"


def _sqrt(value: object) -> Dual:
    return Dual(cmath.sqrt(_z(value)))


def _tanh(value: object) -> Dual:
    return Dual(cmath.tanh(_z(value)))


def _exp(value: object) -> Dual:
    return Dual(cmath.exp(_z(value)))


#: The elementary functions of ``make_rhs`` for :class:`Dual` arguments: (sqrt, tanh, exp).
FUNCTIONS: tuple[Callable[[object], Dual], ...] = (_sqrt, _tanh, _exp)


def jacobian(f: Callable[[Sequence[object]], Sequence[object]], x0: Sequence[float],
             h: float = STEP) -> np.ndarray:
    """J[i, j] = d f_i / d x_j at ``x0`` by (CS): one evaluation of ``f`` per column.

    ``f`` takes a sequence of :class:`Dual` and returns numbers or :class:`Dual` (a
    component that does not depend on the arguments may come back as a plain float: its
    column entries are 0).
    """
    x0 = [float(v) for v in x0]
    columns = []
    for j in range(len(x0)):
        args = [Dual(complex(v, h if i == j else 0.0)) for i, v in enumerate(x0)]
        columns.append([_z(y).imag / h for y in f(args)])
    return np.array(columns, dtype=float).T
