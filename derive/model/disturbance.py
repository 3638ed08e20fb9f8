"""Closed-loop responses to the external torques ``Tx, Ty, Tz``: the
disturbance transfer functions of the laws (31), (41) and the combined law,
for any pivot angle (beyond the paper, which gives the reference responses
(35)-(36) only).

With the Laplace form of (8)-(10), ``P(s) q + g h_dot + G_T T = 0``
(``G_T`` the torque columns of the linear model's ``G``, the inputs
``u[2:5]``), and a law ``h_dot = (row / den) q``
(:func:`derive.model.laws.feedback_row`), the loop is
``(den P + g row) q = -den G_T T``. Its determinant is ``den^2 CL`` with
``CL = den det P + row adj(P) g`` the closed-loop characteristic polynomial
(:mod:`derive.model.closed_loop`), and since ``g row`` has rank one the
adjugate of a 3 x 3 matrix splits exactly,
``adj(den P + g row) = den^2 adj(P) + den D(P, g row)``, with ``D`` the
polarised (bilinear) part of the adjugate (``adj(g row) = 0``). Hence

    q = N(s) T / CL(s),     N = -(den adj(P) + D(P, g row)) G_T,

with no division left to check: the numerators are polynomials by
construction. The coefficients are computed by polynomial arithmetic on the
coefficient lists of the entries of ``P = M s^2 + D s + K`` without
multiplying them out (as
:func:`derive.model.closed_loop.charpoly_coefficients`), which keeps
the general model (full inertia tensor, gravity gradient) cheap; the paper's
model is its special case ``Ixy = Iyz = gg = 0``.
"""
from dataclasses import dataclass
from typing import Tuple

import sympy as sp

from derive.model import laws, polynomials
from derive.model.symbols import PAPER_CASE, U, Tx, Ty, Tz, s
# polynomial arithmetic on ascending coefficient lists, shared with the
# combined law's characteristic polynomial
from derive.model.transfer import _padd, _plist, _pmul

#: The disturbance inputs (the external torques of ``u``) and the outputs.
INPUT_NAMES = ("Tx", "Ty", "Tz")
OUTPUT_NAMES = ("psi", "phi", "theta")
#: Columns of the torques in the linear model's ``G`` (``u[2:5]``).
TORQUE_COLUMNS = tuple(U.index(t) for t in (Tx, Ty, Tz))
#: Coefficients of the emitted numerators and denominator (degree 8, padded).
N_COEFFS = 9


def _pneg(a):
    return [-x for x in a]


def _minor(L, rows, cols):
    """The 2 x 2 minor of the coefficient-list matrix ``L``."""
    (r0, r1), (c0, c1) = rows, cols
    return _padd(_pmul(L[r0][c0], L[r1][c1]), _pneg(_pmul(L[r0][c1], L[r1][c0])))


def _polar_minor(L, B, rows, cols):
    """The part of the minor of ``L + B`` linear in ``B``."""
    (r0, r1), (c0, c1) = rows, cols
    return _padd(_pmul(L[r0][c0], B[r1][c1]), _pmul(B[r0][c0], L[r1][c1]),
                 _pneg(_pmul(L[r0][c1], B[r1][c0])), _pneg(_pmul(B[r0][c1], L[r1][c0])))


def _adjugates(L, B):
    """``adj(P)`` and the polarised part ``D(P, B)`` of ``adj(P + B)``, as
    3 x 3 lists of ascending coefficient lists (``adj[i][j]`` is the
    cofactor ``(j, i)``)."""
    def others(i):
        return tuple(x for x in range(3) if x != i)
    adj = [[None] * 3 for _ in range(3)]
    pol = [[None] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(3):
            sign = (-1) ** (i + j)
            rows, cols = others(j), others(i)
            adj[i][j] = [sign * c for c in _minor(L, rows, cols)]
            pol[i][j] = [sign * c for c in _polar_minor(L, B, rows, cols)]
    return adj, pol


@dataclass(frozen=True)
class DisturbancePolynomials:
    """The closed-loop responses ``q = (num / den) T`` of one law.

    Attributes
    ----------
    law : str
        The law's name (:data:`derive.model.laws.LAWS`).
    den : tuple of sympy.Expr
        Ascending coefficients in ``s`` of the characteristic polynomial
        ``den_law det P + row adj(P) g`` (the closed loop's, as
        :mod:`derive.model.closed_loop`).
    num : tuple of tuple of tuple of sympy.Expr
        ``num[i][j]``: ascending coefficients of the numerator from torque
        ``j`` (:data:`INPUT_NAMES`) to angle ``i`` (:data:`OUTPUT_NAMES`).
    """
    law: str
    den: Tuple
    num: Tuple

    def special_case(self, values):
        """The same with ``values`` substituted and every coefficient
        expanded (:data:`~derive.model.symbols.PAPER_CASE`: the paper's model)."""
        flat = list(self.den) + [c for row in self.num for e in row for c in e]
        out = iter(polynomials.expand_all(flat, values))
        den = tuple(next(out) for _ in self.den)
        num = tuple(tuple(tuple(next(out) for _ in e) for e in row) for row in self.num)
        return DisturbancePolynomials(self.law, den, num)

    def expanded(self):
        """Every coefficient expanded (:meth:`special_case` with no substitution)."""
        return self.special_case({})

    def expanded_den(self):
        """The same with the denominator's coefficients expanded (the
        numerators as they are: unexpanded, they are cheaper to emit)."""
        return DisturbancePolynomials(self.law, tuple(polynomials.expand(c) for c in self.den),
                                      self.num)

    def descending(self, n=N_COEFFS):
        """``(den, num)`` as descending coefficient lists padded with leading
        zeros to ``n``: ``den`` of length ``n``, ``num`` a list of 9 such
        lists, row ``3 i + j`` from torque ``j`` to angle ``i``."""
        def pad(c):
            c = list(c)
            while len(c) > n and c[-1] == 0:
                c.pop()
            if len(c) > n:
                raise ValueError(f"degree {len(c) - 1} exceeds {n - 1}")
            return ([sp.Integer(0)] * (n - len(c)) + c[::-1])
        return pad(self.den), [pad(self.num[i][j]) for i in range(3) for j in range(3)]

    def polynomial(self, i, j):
        """The numerator from torque ``j`` to angle ``i`` as an expression in ``s``."""
        return sum(c * s**n for n, c in enumerate(self.num[i][j]))

    def characteristic(self):
        """The denominator as an expression in ``s``."""
        return sum(c * s**n for n, c in enumerate(self.den))


def disturbance_polynomials(P, g, G, name="combined"):
    """The closed-loop torque responses of the law ``name``.

    Parameters
    ----------
    P : sympy.Matrix
        ``P(s) = M s^2 + D s + K``, the Laplace form of (8)-(10)
        (:func:`derive.model.transfer.polynomial_matrix`), any pivot angle.
    g : sympy.Matrix
        The column of ``h_dot`` (3 x 1).
    G : sympy.Matrix
        The linear model's input matrix ``G`` (3 x 5); its torque columns
        ``u[2:5]`` are ``G_T``.
    name : str
        ``"pd"`` (31), ``"nutation"`` (41) or ``"combined"``
        (:func:`derive.model.laws.feedback_row`).

    Returns
    -------
    DisturbancePolynomials
        ``q = (num / den) T`` with ``num = -(den_law adj(P) + D(P, g row)) G_T``
        and ``den = den_law det P + row adj(P) g`` (coefficients unexpanded).
    """
    row, lden = laws.feedback_row(name)
    L = [[_plist(P[i, j]) for j in range(3)] for i in range(3)]
    gl = [_plist(g[i]) for i in range(3)]
    rl = [_plist(row[0, j]) for j in range(3)]
    dl = _plist(lden)
    B = [[_pmul(gl[i], rl[j]) for j in range(3)] for i in range(3)]
    adj, pol = _adjugates(L, B)
    det = _padd(*(_pmul(L[0][j], adj[j][0]) for j in range(3)))
    fb = _padd(*(_pmul(rl[i], _pmul(adj[i][j], gl[j])) for i in range(3) for j in range(3)))
    den = _padd(_pmul(dl, det), fb)
    inner = [[_padd(_pmul(dl, adj[i][j]), pol[i][j]) for j in range(3)] for i in range(3)]
    GT = [[_plist(G[i, c]) for c in TORQUE_COLUMNS] for i in range(3)]
    num = tuple(tuple(tuple(_pneg(_padd(*(_pmul(inner[i][m], GT[m][j]) for m in range(3)))))
                      for j in range(3)) for i in range(3))
    return DisturbancePolynomials(name, tuple(den), num)


def paper_case(dp):
    """The general model's :class:`DisturbancePolynomials` at ``Ixy = Iyz =
    gg = 0``: the paper's model."""
    return dp.special_case(PAPER_CASE)


def dc_gains(dp):
    """The exact DC gain matrix ``num(0) / den(0)`` (3 x 3, rows
    :data:`OUTPUT_NAMES`, columns :data:`INPUT_NAMES`): the steady-state
    angle per unit constant torque (beyond the paper). Numerator and
    denominator are factored each, so their common factors cancel."""
    d0 = sp.factor(dp.den[0])
    return sp.Matrix(3, 3, lambda i, j: sp.factor(dp.num[i][j][0]) / d0)
