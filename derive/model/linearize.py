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

from derive.model import euler, kinematics, polynomials
from derive.model.symbols import Ix, Iy, Iz, Q, QD, QDD, U, eta, h, p1, p2, p3, p4, w0


def p_definitions():
    """The paper's abbreviations under (8)-(10), ``{p1: ..., p4: ...}``."""
    return {
        p1: (Iz - Iy) * w0**2 + w0 * h * sp.cos(eta),
        p2: (Iz - Ix - Iy) * w0 + h * sp.cos(eta),
        p3: (Iz - Ix) * w0**2 + w0 * h * sp.cos(eta),
        p4: (Ix + Iy - Iz) * w0 - h * sp.cos(eta),
    }


def implicit_equations(general=False, expand=True, residual=None):
    """``F(q, q', q'', u)``: Euler's equation (3) with the exact kinematics
    substituted, ``w = S(q) q' + C_bo(q) (0, 0, omega_0)`` and ``w'`` its total
    time derivative. ``F = 0`` is the nonlinear model in attitude coordinates;
    ``general``: the general model (full inertia tensor, gravity gradient),
    see :func:`derive.model.euler.euler_residual`; ``expand``: expand each
    row (otherwise keep the structure of (3)). ``residual``: the unexpanded
    residual of (3) in ``w``, ``w'`` already derived (``general``'s), into
    which the kinematics are substituted instead of deriving (3) again."""
    w = kinematics.body_rate(Q, QD)
    wdot = w.jacobian(Q) * sp.Matrix(QD) + w.jacobian(QD) * sp.Matrix(QDD)
    if residual is None:
        return euler.euler_residual(w=list(w), wdot=list(wdot), expand=expand, general=general)
    rep = dict(zip(euler.W + euler.WDOT, list(w) + list(wdot)))
    F = residual.xreplace(rep)
    return F.applyfunc(sp.expand) if expand else F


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

    def special_case(self, values):
        """The same model with ``values`` substituted (e.g.
        :data:`~derive.model.symbols.PAPER_CASE`: the general (8)-(10) become
        the paper's), each coefficient expanded again."""
        sub = lambda m: m.applyfunc(lambda x: polynomials.expand(x, values))
        return LinearModel(*(sub(m) for m in (self.M, self.D, self.K, self.G, self.c,
                                               self.secular)))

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

    def state_space_adjugate(self):
        """``z' = A z + B u + c_z`` as :meth:`state_space`, with
        ``M^-1 = adj(M) / det(M)``: each entry of the lower blocks one
        expanded polynomial over ``det(M)`` (the general model's M is the full
        inertia tensor, whose entrywise factored inverse is slow to simplify)."""
        adj, det = self.M.adjugate(), self.M.det()
        low = lambda X: (-(adj * X)).applyfunc(lambda e: sp.expand(e) / det)
        Z3, I3 = sp.zeros(3), sp.eye(3)
        A = sp.Matrix.vstack(sp.Matrix.hstack(Z3, I3),
                             sp.Matrix.hstack(low(self.K), low(self.D)))
        B = sp.Matrix.vstack(sp.zeros(3, len(U)), low(self.G))
        c = sp.Matrix.vstack(sp.zeros(3, 1), low(self.c))
        return A, B, c


def linearize(F=None, general=False):
    """Linearize the implicit equations about ``q = q' = q'' = 0``: (8)-(10).

    Returns a :class:`LinearModel`. Coefficients are exact Jacobians of ``F``
    at the reference; the inputs ``u`` enter (4)-(6) linearly with
    attitude-free coefficients, so ``G = dF/du`` there. ``general``: the
    general model (``F`` of :func:`implicit_equations` with ``general``), whose
    ``K`` carries the gravity-gradient stiffnesses and ``c`` the constant
    gravity-gradient torque at zero attitude.

    The Jacobians are taken at once as the directional derivative
    ``d/de F(e v)`` at ``e = 0`` (``v`` all of q, q', q'', u), which is
    ``J v``, linear in ``v``; each block is then read off that linear form.
    """
    if F is None:
        F = implicit_equations(general=general, expand=False)
    V = Q + QD + QDD + U
    e = sp.Dummy("e")
    F1 = F.xreplace({v: e * v for v in V}).diff(e).xreplace({e: 0}).applyfunc(sp.expand)
    M, D, K, G = (F1.jacobian(vs).applyfunc(sp.expand) for vs in (QDD, QD, Q, U))
    c = F.xreplace({v: 0 for v in V}).applyfunc(polynomials.expand)
    secular = c.applyfunc(lambda x: polynomials.expand(x, {eta: 0}))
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
