"""Kinematics of the orbit-referenced Euler angles, and the small-angle form (7).

The orbit frame turns at ``omega_0`` about its z (orbit-normal) axis. The
rotation from the orbit frame to the body frame is

    C_bo = R_x(psi) R_y(phi) R_z(theta)

(pitch first about z, then roll about y, then yaw about x), with ``R_i(a)`` the
*frame* rotation by ``a`` about axis ``i``. The paper gives only the
small-angle form (7); the exact form is the one stated in the spec.
"""
import sympy as sp

from derive.model.symbols import Q, QD, w0


def R_x(a):
    """Frame rotation by ``a`` about x.

    Builds C_bo of the kinematics behind (7)."""
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[1, 0, 0], [0, c, s], [0, -s, c]])


def R_y(a):
    """Frame rotation by ``a`` about y.

    Builds C_bo of the kinematics behind (7)."""
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, 0, -s], [0, 1, 0], [s, 0, c]])


def R_z(a):
    """Frame rotation by ``a`` about z.

    Builds C_bo of the kinematics behind (7)."""
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, s, 0], [-s, c, 0], [0, 0, 1]])


def C_bo(q=Q):
    """Direction cosine matrix orbit -> body, ``R_x(psi) R_y(phi) R_z(theta)``.

    Exact kinematics behind (7)."""
    psi, phi, theta = q
    return R_x(psi) * R_y(phi) * R_z(theta)


def rate_matrix(q=Q):
    """Matrix ``S(q)`` with ``w = S(q) q' + C_bo(q) (0, 0, omega_0)``.

    Its columns are ``e_x``, ``R_x(psi) e_y`` and ``R_x(psi) R_y(phi) e_z``;
    ``det S = cos(phi)``: the Euler angles are singular at ``phi = +-pi/2``.

    Exact kinematics behind (7).
    """
    psi, phi, _ = q
    ex, ey, ez = sp.eye(3).col(0), sp.eye(3).col(1), sp.eye(3).col(2)
    return sp.Matrix.hstack(ex, R_x(psi) * ey, R_x(psi) * R_y(phi) * ez)


def orbit_rate_in_body(q=Q):
    """Orbit angular velocity expressed in body axes, ``C_bo (0, 0, omega_0)``.

    Its small-angle form gives the omega_0 terms of (7)."""
    return C_bo(q) * sp.Matrix([0, 0, w0])


def body_rate(q=Q, qd=QD):
    """Exact body angular velocity relative to inertial space (kinematics behind (7))."""
    return rate_matrix(q) * sp.Matrix(qd) + orbit_rate_in_body(q)


def euler_rates(w, q=Q):
    """Angle rates ``q'`` from the body rate ``w``: the inverse of :func:`body_rate`.

    ``S(q) = R_x(psi) [e_x, e_y, R_y(phi) e_z]``, so ``S q' = w - C_bo (0, 0, omega_0)``
    becomes the upper-triangular system ``[e_x, e_y, R_y(phi) e_z] q' = R_x(psi)^T
    (w - C_bo (0, 0, omega_0))``, solved by back substitution; singular where
    ``cos(phi) = 0``.

    Used by the nonlinear model x' = f(x, u) with (4)-(6).
    """
    psi, phi, _ = q
    ex, ey, ez = sp.eye(3).col(0), sp.eye(3).col(1), sp.eye(3).col(2)
    U = sp.Matrix.hstack(ex, ey, R_y(phi) * ez)
    assert (R_x(psi) * U - rate_matrix(q)).applyfunc(sp.simplify) == sp.zeros(3)
    rhs = R_x(psi).T * (sp.Matrix(w) - orbit_rate_in_body(q))
    return U.upper_triangular_solve(rhs)


def body_rate_small_angle(q=Q, qd=QD):
    """Small-angle kinematics, eq. (7):
    ``wx = psi' - omega_0 phi, wy = phi' + omega_0 psi, wz = theta' + omega_0``."""
    psi, phi, _ = q
    dpsi, dphi, dtheta = qd
    return sp.Matrix([dpsi - w0 * phi, dphi + w0 * psi, dtheta + w0])
