"""Symbolic discretisation of the control law's sections: Tustin's bilinear
map, optionally prewarped, and the difference equation of each section.

The continuous law of the flight controller combines the PD law on pitch with
weighted roll (25)-(27), the pitch reference of (32) and the nutation control
network (37)-(38); :mod:`derive.emit.controller` splits it into rational sections
in ``s`` and discretises each one here. Everything is exact SymPy: the
coefficients come out as expressions of the law's parameters and of the
Tustin constant ``c`` (``2 / T``, or ``omega / tan(omega T / 2)`` prewarped),
so the C and CasADi emitters print them once, at initialisation.

Conventions
-----------
``q = z**-1`` (the unit delay). A section is ``b(q) / a(q)`` with coefficient
lists in ascending powers of ``q`` and ``a[0] = 1``, the convention of
``scipy.signal.lfilter`` and of python-control's discrete transfer functions
(whose polynomials in ``z`` have the same coefficient lists, descending).
"""
from dataclasses import dataclass
from typing import Tuple

import sympy as sp

#: The unit delay ``q = z**-1`` (internal variable of the bilinear map).
q = sp.Symbol("q")


@dataclass(frozen=True)
class Section:
    """A discrete rational section ``b(q) / a(q)``, ``q = z**-1``, ``a[0] = 1``.

    Attributes
    ----------
    b, a : tuple of sympy.Expr
        Numerator and denominator coefficients in ascending powers of ``q``,
        both of length ``order + 1``.
    """
    b: Tuple[sp.Expr, ...]
    a: Tuple[sp.Expr, ...]

    @property
    def order(self):
        return len(self.a) - 1

    def transfer_function(self, z):
        """``H(z) = sum b_i z**-i / sum a_i z**-i`` as a SymPy expression."""
        num = sum(bi * z**-i for i, bi in enumerate(self.b))
        den = sum(ai * z**-i for i, ai in enumerate(self.a))
        return num / den


def tustin_constant(T, omega=None):
    """The constant ``c`` of the bilinear map ``s = c (1 - q) / (1 + q)``.

    Parameters
    ----------
    T : sympy.Expr
        Sample period [s].
    omega : sympy.Expr, optional
        Prewarp frequency [rad/s]. ``None`` gives plain Tustin.

    Returns
    -------
    sympy.Expr
        ``2 / T`` (plain), or ``omega / tan(omega T / 2)``: then the discrete
        section's frequency response at ``omega`` equals the continuous one
        exactly (gain and phase), the usual prewarp of a notch or a lead at a
        frequency that matters -- here the nutation frequency of (37).
        Tends to ``2 / T`` as ``omega -> 0``.
    """
    if omega is None:
        return 2 / T
    return omega / sp.tan(omega * T / 2)


def tustin(num, den, s, c):
    """Bilinear (Tustin) map of the rational section ``num(s) / den(s)``.

    Substitutes ``s = c (1 - q) / (1 + q)``, clears the ``(1 + q)`` powers
    and normalises the leading denominator coefficient to one.

    Parameters
    ----------
    num, den : sympy.Expr
        Polynomials in ``s`` (proper section: ``deg num <= deg den`` is not
        required; the order is the larger degree).
    s : sympy.Symbol
        The Laplace variable.
    c : sympy.Expr
        Tustin constant, see :func:`tustin_constant`.

    Returns
    -------
    Section
        Coefficients as factored expressions of the section's symbols and
        ``c`` (products such as ``(1 - tau c) / (1 + tau c)`` stay products,
        which is what keeps them accurate in single precision).

    Notes
    -----
    A symbolic ``den`` whose leading coefficient may vanish (a time constant
    set to zero) is handled by the same formulas: the order is fixed by the
    symbolic degree and the normalisation is ``den`` evaluated at ``s = c``,
    which is positive for non-negative time constants and ``c > 0``.
    """
    pn, pd = sp.Poly(sp.expand(num), s), sp.Poly(sp.expand(den), s)
    n = max(pn.degree(), pd.degree())

    def mapped(poly):
        acc = sp.Integer(0)
        for (i,), coeff in poly.terms():
            acc += coeff * c**i * (1 - q)**i * (1 + q)**(n - i)
        return [sp.expand(x) for x in reversed(sp.Poly(sp.expand(acc), q).all_coeffs())]

    bn, an = mapped(pn), mapped(pd)
    bn += [sp.Integer(0)] * (n + 1 - len(bn))
    an += [sp.Integer(0)] * (n + 1 - len(an))
    a0 = sp.factor(an[0])
    b = tuple(sp.factor(sp.cancel(x / a0)) for x in bn)
    a = tuple(sp.factor(sp.cancel(x / a0)) for x in an)
    return Section(b, a)


def df2t(section, x, w):
    """One step of the section in transposed direct form II.

    The difference equation
    ``y[n] = b0 x[n] + b1 x[n-1] + ... - a1 y[n-1] - ...`` realised with
    ``order`` memory values ``w``::

        y      = b0 x + w1
        w1'    = b1 x - a1 y + w2
        ...
        w_n'   = bn x - an y

    Parameters
    ----------
    section : Section
        Its coefficients may be expressions or plain symbols (the emitted
        step uses symbols for the precomputed coefficients).
    x : sympy.Expr
        The section's input at this sample.
    w : sequence of sympy.Symbol
        The memory, ``len(w) == section.order``.

    Returns
    -------
    (sympy.Expr, tuple of sympy.Expr)
        The output ``y`` and the next memory.
    """
    n = section.order
    if len(w) != n:
        raise ValueError(f"section of order {n} needs {n} memory values, got {len(w)}")
    b, a = section.b, section.a
    y = b[0] * x + (w[0] if n else 0)
    nxt = []
    for i in range(1, n + 1):
        nxt.append(b[i] * x - a[i] * y + (w[i] if i < n else 0))
    return y, tuple(nxt)
