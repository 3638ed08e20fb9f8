"""Numbers from the symbolic results: substitution of a parameter set, and
deterministic roots (SymPy's arbitrary-precision ``nroots`` on the exact
rational coefficients, so the report is the same on every machine)."""
import math
from fractions import Fraction

import sympy as sp

from derive.model import rigid_body as model, validity
from derive.model.symbols import (Ix, Iy, Iz, Ixz, eta, h, k, kd, knut, kp, ktd, ktp, s, tau1,
                                  tau2, w0)

SYMBOLS = {"Ix": Ix, "Iy": Iy, "Iz": Iz, "Ixz": Ixz, "omega_0": w0, "h": h, "eta": eta,
           "kp": kp, "kd": kd, "k": k, "knut": knut, "tau1": tau1, "tau2": tau2,
           "ktp": ktp, "ktd": ktd}


def rational(x):
    """Exact SymPy rational of a number, the toolkit's one float-to-exact
    conversion (the symbolic (1)-(41), the Hurwitz tests of
    :mod:`derive.model.stability`, the exact replay of the generated functions).

    SymPy rationals and ints are kept as they are, a ``Fraction`` exactly, a
    float (or SymPy ``Float``) as the shortest decimal that rounds back to it,
    the decimal it prints as (``7.2722e-5 -> 36361/500000000``).

    Raises
    ------
    ValueError
        For a bool, or a SymPy expression that is not a rational number.
    """
    if isinstance(x, sp.Rational):
        return x
    if isinstance(x, Fraction):
        return sp.Rational(x.numerator, x.denominator)
    if isinstance(x, sp.Float):
        return sp.Rational(str(x))
    if isinstance(x, sp.Basic):
        if x.is_Rational:
            return x
        raise ValueError(f"not a rational number: {x}")
    if isinstance(x, bool):
        raise ValueError(f"not a number: {x!r}")
    if isinstance(x, int):
        return sp.Integer(x)
    return sp.Rational(repr(float(x)))


def substitution(values):
    """``{symbol: exact number}`` from ``{"Ix": .., "h": .., ...}``; checks the
    values against the rules of :mod:`derive.model.validity` (InputError naming the
    input) when all of Ix, Iy, Iz, Ixz are given.
    Floats are taken as the exact decimal they print as (``repr``).

    Numbers enter the symbolic (1)-(41) only here."""
    unknown = set(values) - set(SYMBOLS)
    if unknown:
        raise ValueError(f"unknown parameter(s): {', '.join(sorted(unknown))}")
    model.check_finite(**values)
    if all(n in values for n in ("Ix", "Iy", "Iz", "Ixz")):
        validity.check(values, ("model", "wheel", "gains"))
    return {SYMBOLS[n]: rational(v) if isinstance(v, float) else
            sp.sympify(v) for n, v in values.items()}


def roots(expr, values, digits=15):
    """Roots in s of the polynomial ``expr`` at ``values``, as Python complex,
    sorted by (|imag|, real). Exact zero roots (vanishing trailing
    coefficients) are returned as exact zeros.

    Table I roots of (19), (22); closed-loop roots of (31), (41)."""
    e = sp.expand(sp.sympify(expr).xreplace(substitution(values)))
    poly = sp.Poly(e, s)
    if poly.free_symbols - {s}:
        raise ValueError(f"symbols left after substitution: {poly.free_symbols - {s}}")
    coeffs = poly.all_coeffs()
    nzero = 0
    while coeffs and coeffs[-1] == 0:
        coeffs.pop()
        nzero += 1
    rest = sp.Poly(coeffs, s).nroots(n=digits, maxsteps=200) if len(coeffs) > 1 else []
    out = [complex(0.0)] * nzero + [complex(r) for r in rest]
    return sorted(out, key=lambda z: (round(abs(z.imag), 12), z.real))


def fmt_complex(z, digits=6, rel=1e-12):
    """``a ± b i`` text for a root; parts below ``rel`` of |z| print as exact zero."""
    mag = abs(z)
    re = 0.0 if abs(z.real) <= rel * mag else z.real
    im = 0.0 if abs(z.imag) <= rel * mag else z.imag
    f = lambda v: f"{v:.{digits}g}"
    if im == 0.0:
        return f(re) if re != 0.0 else "0"
    if re == 0.0:
        return f"{f(im)} i"
    return f"{f(re)} {'+' if im > 0 else '-'} {f(abs(im))} i"


def fmt_roots_pm(rs, digits=6, rel=1e-12):
    """Roots as the paper lists them: zeros, then ``±b i`` / ``±a`` pairs.

    Table I format."""
    items, used = [], [False] * len(rs)
    for i, z in enumerate(rs):
        if used[i]:
            continue
        used[i] = True
        mag = abs(z)
        re = 0.0 if abs(z.real) <= rel * max(mag, 1e-300) else z.real
        im = 0.0 if abs(z.imag) <= rel * max(mag, 1e-300) else z.imag
        for j in range(i + 1, len(rs)):
            if not used[j] and math.isclose(abs(rs[j]), mag, rel_tol=1e-9) and (
                    (re == 0.0 and abs(rs[j].real) <= rel * mag and im != 0.0) or
                    (im == 0.0 and abs(rs[j].imag) <= rel * mag and re != 0.0)):
                used[j] = True
                items.append(f"±{abs(im):.{digits - 1}e} i" if re == 0.0
                             else f"±{abs(re):.{digits - 1}e}")
                break
        else:
            items.append(fmt_complex(complex(re, im), digits, rel))
    return ", ".join(items)
