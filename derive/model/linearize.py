"""Linearization about the orbit frame: eqs. (8)-(10), the paper's p1..p4, the
secular term, and the eta = 0 forms (11)-(13).

The exact kinematics are substituted into Euler's equation (4)-(6) to give the
implicit form ``F(q, q', q'') = 0``; its first-order Taylor expansion in the
attitude angles and their rates (``h``, ``eta``, ``h_dot``, ``eta_dot`` kept
arbitrary) is

    M q'' + D q' + K q + G u + c = 0,        u = [h_dot, eta_dot, Tx, Ty, Tz]

with ``c`` the constant generalised torque at the reference attitude.
"""
from dataclasses import dataclass

import sympy as sp

from derive.model import euler, kinematics
from derive.model.symbols import Ix, Iy, Iz, Q, QD, QDD, U, eta, h, p1, p2, p3, p4, w0


def p_definitions():
    """The paper's abbreviations under (8)-(10), ``{p1: ..., p4: ...}``."""
    return {
        p1: (Iz - Iy) * w0**2 + w0 * h * sp.cos(eta),
        p2: (Iz - Ix - Iy) * w0 + h * sp.cos(eta),
        p3: (Iz - Ix) * w0**2 + w0 * h * sp.cos(eta),
        p4: (Ix + Iy - Iz) * w0 - h * sp.cos(eta),
    }


def implicit_equations():
    """``F(q, q', q'', u)``: Euler's equation (3) with the exact kinematics
    substituted, ``w = S(q) q' + C_bo(q) (0, 0, omega_0)`` and ``w'`` its total
    time derivative. ``F = 0`` is the nonlinear model in attitude coordinates."""
    w = kinematics.body_rate(Q, QD)
    wdot = w.jacobian(Q) * sp.Matrix(QD) + w.jacobian(QD) * sp.Matrix(QDD)
    return euler.euler_residual(w=list(w), wdot=list(wdot))


@dataclass(frozen=True)
class LinearModel:
    """First-order model ``M q'' + D q' + K q + G u + c = 0`` of (8)-(10).

    Attributes are SymPy matrices in the physical parameters; ``secular`` is
    the constant that remains at ``eta = 0`` with no input (the paper's dropped
    ``-Ixz omega_0^2`` in (9)).
    """
    M: sp.Matrix
    D: sp.Matrix
    K: sp.Matrix
    G: sp.Matrix
    c: sp.Matrix
    secular: sp.Matrix

    def equations(self, q=Q, qd=QD, qdd=QDD, u=U):
        """The three linear equations (8), (9), (10) as expressions (``= 0``)."""
        return (self.M * sp.Matrix(qdd) + self.D * sp.Matrix(qd) + self.K * sp.Matrix(q)
                + self.G * sp.Matrix(u) + self.c)

    def state_space(self):
        """``z' = A z + B u + c_z`` with ``z = [q, q']`` (q'' solved from M)."""
        Minv = self.M.inv()
        Minv = Minv.applyfunc(sp.factor)
        Z3, I3 = sp.zeros(3), sp.eye(3)
        A = sp.Matrix.vstack(sp.Matrix.hstack(Z3, I3),
                             sp.Matrix.hstack(-Minv * self.K, -Minv * self.D))
        B = sp.Matrix.vstack(sp.zeros(3, len(U)), -Minv * self.G)
        c = sp.Matrix.vstack(sp.zeros(3, 1), -Minv * self.c)
        simp = lambda e: sp.factor_terms(sp.together(sp.expand(e)))
        return A.applyfunc(simp), B.applyfunc(simp), c.applyfunc(simp)


def linearize(F=None):
    """Linearize the implicit equations about ``q = q' = q'' = 0``: (8)-(10).

    Returns a :class:`LinearModel`. Coefficients are exact Jacobians of ``F``
    at the reference; the inputs ``u`` enter (4)-(6) linearly with
    attitude-free coefficients, so ``G = dF/du`` there.
    """
    if F is None:
        F = implicit_equations()
    zero = {v: 0 for v in Q + QD + QDD + U}
    at0 = lambda m: m.subs(zero).applyfunc(sp.expand)
    M = at0(F.jacobian(QDD))
    D = at0(F.jacobian(QD))
    K = at0(F.jacobian(Q))
    G = at0(F.jacobian(U))
    c = at0(F)
    secular = c.subs(eta, 0).applyfunc(sp.expand)
    return LinearModel(M, D, K, G, c, secular)


def paper_equations(lin):
    """(8)-(10) with the coefficients of ``psi``, ``phi'``, ``phi``, ``psi'``
    replaced by the paper's p1, p2, p3, p4 (each checked against its
    definition: a mismatch raises, so a changed model cannot be mislabelled).

    Returns the three expressions (``= 0``, external torques on the left) and
    the list of coefficient identifications made.
    """
    defs = p_definitions()
    eqs = lin.equations()
    psi, phi, _ = Q
    dpsi, dphi, _ = QD
    spots = [(0, psi, p1), (0, dphi, p2), (1, phi, p3), (1, dpsi, p4)]
    out = list(eqs)
    found = []
    for row, var, psym in spots:
        coeff = sp.expand(eqs[row]).coeff(var)
        if sp.expand(coeff - defs[psym]) != 0:
            raise AssertionError(f"coefficient of {var} in row {row} is {coeff}, not {psym}")
        out[row] = sp.expand(out[row] - coeff * var) + psym * var
        found.append((psym, var, row))
    return sp.Matrix(out), found


def secular_roll_offset(lin):
    """Roll offset ``phi_eq = Ixz omega_0^2 / p3`` that the secular term of (9)
    produces at ``eta = 0`` (constant torque against the roll stiffness p3)."""
    return sp.factor(-lin.secular[1] / lin.K[1, 1].subs(eta, 0))
