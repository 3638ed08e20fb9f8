"""The numbers of the C library's own sine and cosine (beyond the paper).

Every sine and cosine the model functions call, of (3)-(7), (8)-(10) and of
the polynomials of eta (19), (22), (31), (41), takes an argument the validity
table bounds (``|psi|, |phi|, |theta| <= 4 pi``, ``|eta| <= 1``). For such
arguments the C library does not call libm. It evaluates

* the reduction ``x = k pi/2 + r``, ``|r| <= pi/4``, with ``k`` the nearest
  integer to ``x 2/pi`` and ``pi/2`` in three pieces (Cody and Waite): the
  first two have so few significant bits that ``k`` times each is exact for
  every ``|x| <= DOMAIN``;
* ``sin r = r + r z P_s(z)`` and ``cos r = 1 - z/2 + z^2 P_c(z)``, ``z = r^2``,
  with ``P_s``, ``P_c`` near-minimax polynomials on ``0 <= z <= (pi/4)^2``
  (Chebyshev fits, :func:`mpmath.chebyfit`), rounded to the precision;
* the quadrant ``k mod 4`` choosing the polynomial and the sign.

Below ``FAST`` (< pi/4) the reduction is skipped (``k`` is 0 there anyway), so
the result is the same bits either way. The cost is bounded (no loop, no
table), the code is the same on every IEEE-754 target, so the host and a
Cortex-M give the same bits, and no libm is linked for sine and cosine. The
error is measured, not assumed (``tests/test_trig.py``).

This module holds numbers only; :func:`derive.codegen.c_backend.trig_view`
prints them and the ``bounded_trig`` macro of ``templates/c/macros.j2`` lays
the functions out in the header.
"""
from dataclasses import dataclass
from functools import lru_cache
from typing import Tuple

import mpmath
import numpy as np

#: Largest |x| the functions are exact for: the reduction pieces and the
#: offset of the integer rounding are sized for it. Every caller passes an
#: angle of at most 4 pi (the validity table), well inside.
DOMAIN = 64.0

#: The integer rounding adds OFFSET + 1/2 before truncating toward zero, so
#: the truncated value is positive for every |x| <= DOMAIN; a multiple of 4,
#: so it leaves the quadrant unchanged.
OFFSET = 64

#: Below this |x| the reduction is skipped (k is 0 for every |x| < pi/4).
FAST = 0.785

#: The reduced argument is clamped to |r| <= R_MAX, a bound just above pi/4
#: that the nearest k keeps, the rounding of x 2/pi included (float: at most
#: 4e-6 past pi/4 for |x| <= DOMAIN), so the clamp changes no value; an interval
#: analyser (Frama-C EVA) cannot relate k to x and needs it stated.
R_MAX = 0.7855

#: The error the tests hold the functions to, in units in the last place of
#: the result. Below FAST, r = x exactly: the final sum rounds once (0.5 ulp),
#: the polynomial's term adds less than 0.3 ulp (|z P| < 0.1 with rounded
#: coefficients); the cosine is evaluated as 1 - (z/2 - z^2 P), where the
#: roundings of z = r^2 and of the difference pass a quarter of an ulp each:
#: 1 ulp (a first form, (1 - z/2) + z^2 P, rounds twice at full weight and
#: measured 1.19 ulp).
#: Above FAST the reduced r carries two more roundings (the second and third
#: pieces, 0.5 ulp of r each), which sine and cosine pass on with a factor at
#: most 1: 2 ulp.
ERROR_BOUND_ULP = 2.0
FAST_ERROR_BOUND_ULP = 1.0

#: The interval of z = r^2 the polynomials are fitted on: |r| up to R_MAX.
Z_MAX = R_MAX ** 2 * 1.0001


@dataclass(frozen=True)
class TrigNumbers:
    """The constants of one precision.

    Attributes
    ----------
    precision : str
        ``"double"`` or ``"float"``.
    two_over_pi : float
        2/pi rounded to the precision.
    pio2 : tuple of float
        pi/2 in three pieces, each rounded to the precision; the first two
        have ``piece_bits`` significant bits.
    piece_bits : int
        Significant bits of the first two pieces (k * piece exact for
        ``|k| <= DOMAIN 2/pi + 1``).
    sin_coeffs, cos_coeffs : tuple of float
        ``P_s``, ``P_c`` in ascending powers of z, each rounded to the precision.
    fit_error : tuple of float
        The Chebyshev fits' largest error of ``P_s`` and ``P_c`` (before rounding).
    """
    precision: str
    two_over_pi: float
    pio2: Tuple[float, float, float]
    piece_bits: int
    sin_coeffs: Tuple[float, ...]
    cos_coeffs: Tuple[float, ...]
    fit_error: Tuple[float, float]


#: Precision: (significand bits, terms of P_s, terms of P_c).
PRECISIONS = {"double": (53, 6, 6), "float": (24, 4, 4)}


def _round(x, precision):
    """``x`` (an mpmath number) rounded to nearest in ``precision``, as a float."""
    return float(np.float32(float(x))) if precision == "float" else float(x)


def _split(value, bits):
    """``value`` rounded to ``bits`` significant bits (an mpmath number)."""
    m, e = mpmath.frexp(value)
    return mpmath.ldexp(mpmath.nint(mpmath.ldexp(m, bits)), e - bits)


@lru_cache(maxsize=None)
def numbers(precision):
    """The :class:`TrigNumbers` of ``"double"`` or ``"float"``."""
    sig, ns, nc = PRECISIONS[precision]
    with mpmath.workdps(50):
        kmax = int(DOMAIN * 2 / float(mpmath.pi)) + 2
        # k (at most kmax, so kbits bits) times a piece of sig - kbits bits is exact
        bits = sig - kmax.bit_length()
        half_pi = mpmath.pi / 2
        p1 = _split(half_pi, bits)
        p2 = _split(half_pi - p1, bits)
        p3 = half_pi - p1 - p2
        pieces = (_round(p1, precision), _round(p2, precision), _round(p3, precision))
        assert mpmath.mpf(pieces[0]) == p1 and mpmath.mpf(pieces[1]) == p2

        def g_sin(z):
            r = mpmath.sqrt(z)
            return (mpmath.sin(r) - r) / (r * z)

        def g_cos(z):
            r = mpmath.sqrt(z)
            return (mpmath.cos(r) - 1 + z / 2) / (z * z)

        fits = []
        for g, n in ((g_sin, ns), (g_cos, nc)):
            coeffs, err = mpmath.chebyfit(g, [0, Z_MAX], n, error=True)
            fits.append((tuple(_round(c, precision) for c in reversed(coeffs)), float(err)))
        return TrigNumbers(precision, _round(2 / mpmath.pi, precision), pieces, bits,
                           fits[0][0], fits[1][0], (fits[0][1], fits[1][1]))


def estrin(coeffs):
    """``coeffs`` (ascending powers of z) grouped for Estrin's scheme: a
    list of pairs ``(c_2i, c_2i+1)`` (the last may be ``(c, None)``); the
    pair ``i`` is multiplied by ``z^(2i)``. The groups are independent, so
    the evaluation's latency grows with log2 of the degree, not the degree."""
    return [(coeffs[i], coeffs[i + 1] if i + 1 < len(coeffs) else None)
            for i in range(0, len(coeffs), 2)]

