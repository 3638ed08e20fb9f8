"""Laplace forms (14)-(16) and the transfer-function polynomials (17)-(24),
plus the pointing transfer functions (35)-(36).

Everything here is at ``eta = 0`` with ``Tx = Ty = Tz = 0`` (the paper's
Sec. II), written in the paper's p1..p4; :func:`to_physical` substitutes their
definitions.
"""
from dataclasses import dataclass

import sympy as sp

from derive.model.linearize import p_definitions
from derive.model.polynomials import coefficients
from derive.model.symbols import U, eta, hdot, s


def to_physical(expr):
    """Substitute the definitions of p1..p4 (at ``eta = 0``) into ``expr``.

    p1..p4 are defined under (8)-(10)."""
    defs = {k: v.subs(eta, 0) for k, v in p_definitions().items()}
    return sp.expand(sp.sympify(expr).subs(defs))


def polynomial_matrix(lin, eta_value=None, paper_form=True):
    """Laplace transform of the linear equations: ``P(s) q(s) + g h_dot(s) = 0``.

    With ``eta_value = 0`` and ``paper_form`` this is (14)-(16) in p1..p4:
    rows are yaw (14), roll (15), pitch (16). ``g`` is the column of the wheel
    torque ``h_dot`` (``dF/dh_dot``, ``(sin eta, 0, cos eta)``).
    Returns ``(P, g)``.
    """
    M, D, K = lin.M, lin.D, lin.K
    P = M * s**2 + D * s + K
    g = lin.G[:, U.index(hdot)]
    if eta_value is not None:
        P = P.subs(eta, eta_value)
        g = g.subs(eta, eta_value)
    P = P.applyfunc(sp.expand)
    if paper_form and eta_value == 0:
        # name the paper's p1..p4 where a coefficient of s^0 or s^1 equals one
        named = {sp.expand(v.subs(eta, 0)): k for k, v in p_definitions().items()}

        def name_p(e):
            out = 0
            for (power,), c in sp.Poly(e, s).terms():
                out += named.get(sp.expand(c), c) * s**power
            return out
        P = P.applyfunc(name_p)
    return P, g


@dataclass(frozen=True)
class TransferPolynomials:
    """Delta, A, B of (19) and Gamma of (22), in p1..p4 (``s`` the Laplace variable)."""
    Delta: sp.Expr
    A: sp.Expr
    B: sp.Expr
    Gamma: sp.Expr

    def physical(self):
        """The same four polynomials with p1..p4 substituted (eta = 0)."""
        return TransferPolynomials(*(to_physical(e) for e in
                                     (self.Delta, self.A, self.B, self.Gamma)))

    def coefficients(self):
        """Coefficient lists in descending powers of s, fixed lengths 5, 5, 4, 7."""
        return [coefficients(e, n) for e, n in
                ((self.Delta, 4), (self.A, 4), (self.B, 3), (self.Gamma, 6))]


def transfer_polynomials(lin):
    """Solve (14)-(15) for yaw and roll in terms of pitch, (17)-(20), by Cramer's
    rule, then substitute into (16) for Gamma, (22).

    ``Delta`` is the determinant of the yaw/roll block, ``A`` and ``B`` the
    Cramer numerators with the pitch column moved to the right,
    ``Psi = (A/Delta) Theta``, ``Phi = (B/Delta) Theta``, and
    ``Gamma = Delta * (row 16 applied to (A/Delta, B/Delta, 1))``.
    """
    P, _ = polynomial_matrix(lin, eta_value=0)
    blk = P[0:2, 0:2]
    rhs = -P[0:2, 2]
    Delta = sp.expand(blk.det())
    A = sp.expand(sp.Matrix.hstack(rhs, blk[:, 1]).det())
    B = sp.expand(sp.Matrix.hstack(blk[:, 0], rhs).det())
    Gamma = sp.expand(P[2, 0] * A + P[2, 1] * B + P[2, 2] * Delta)
    return TransferPolynomials(Delta, A, B, Gamma)


def transfer_functions(tp):
    """(21), (23), (24): ``Theta/Hw_dot = -Delta/Gamma``, ``Psi/Hw_dot = -A/Gamma``,
    ``Phi/Hw_dot = -B/Gamma`` (the body receives ``-h_dot`` about pitch)."""
    return {"theta": -tp.Delta / tp.Gamma, "psi": -tp.A / tp.Gamma,
            "phi": -tp.B / tp.Gamma}


def pointing_transfer_functions(tp, kp_, kd_, k_):
    """(35), (36): response to a pitch reference ``r`` in ``e = theta + k phi - r``:
    ``Theta/R = (KP + KD s) Delta / CL``, ``Phi/R = (KP + KD s) B / CL`` with
    ``CL`` the left side of (31)."""
    Gc = kp_ + kd_ * s
    CL = tp.Gamma + Gc * (tp.Delta + k_ * tp.B)
    return {"theta": Gc * tp.Delta / CL, "phi": Gc * tp.B / CL}



def _padd(*ps):
    n = max(len(p) for p in ps)
    return [sp.Add(*(p[i] for p in ps if i < len(p))) for i in range(n)]


def _pmul(a, b):
    out = [[] for _ in range(len(a) + len(b) - 1)]
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            if x != 0 and y != 0:
                out[i + j].append(x * y)
    return [sp.Add(*t) for t in out]


def _plist(e):
    """Ascending coefficients in s of a polynomial entry of P(s)."""
    e = sp.expand(e)
    return [e.coeff(s, n) for n in range(sp.degree(e, s) + 1)] if e != 0 else [sp.Integer(0)]


# --------------------------------------------------------------------------
# Determinants of matrices of coefficient lists (ascending powers of s),
# kept unexpanded: the general model's entries multiply out to far larger sums
# --------------------------------------------------------------------------

def _is_zero(p):
    return all(c == 0 for c in p)


def _pneg(p):
    return [-c for c in p]


def _pdet(L):
    """Determinant of a square matrix of coefficient lists, by Laplace
    expansion along the first row (zero entries skipped)."""
    n = len(L)
    if n == 1:
        return L[0][0]
    terms = []
    for j in range(n):
        if _is_zero(L[0][j]):
            continue
        minor = [[L[i][c] for c in range(n) if c != j] for i in range(1, n)]
        t = _pmul(L[0][j], _pdet(minor))
        terms.append(t if j % 2 == 0 else _pneg(t))
    return _padd(*terms) if terms else [sp.Integer(0)]
