"""The paper's printed results, as restored in the spec (EQUATIONS.md): the
forms the report compares the derivation against, and Table I's figures shown
beside the computed ones. Nothing here feeds a computation."""
import sympy as sp

from derive.model.symbols import (Ix, Iy, Iz, Ixz, Tx, Ty, Tz, eta, etadot, h, hdot, k, kd, knut, kp, p1, p2, p3, p4, s, tau1, tau2, w0, wx, wy, wz)

_wxd, _wyd, _wzd = sp.symbols("omega_x_dot omega_y_dot omega_z_dot", real=True)

#: Table I parameter set (in-lbf-s^2, in-lbf-s, rad/s).
TABLE_I_PARAMETERS = {"Ix": 17581, "Iy": 16533, "Iz": 3529, "Ixz": 482,
                      "h": 475, "omega_0": sp.Rational(72722, 10**9)}
#: The paper's PD gains (Fig. 4).
PAPER_GAINS = {"kp": 20, "kd": 150}
#: The paper's nutation network (37)-(41): ``tau1 = tau2`` near 1 / (nutation
#: frequency), 1 / 2.78e-2 s to six digits, and a ``K_nut`` at which the loop
#: is stable (1e4; unstable at 1e5). ``paper.toml`` configures the same.
PAPER_NETWORK = {"knut": 10000, "tau1": sp.Rational("35.9712"), "tau2": sp.Rational("35.9712")}

#: Table I as printed: text, and the magnitudes of its nonzero entries
#: (each printed with four significant digits).
TABLE_I = {
    "Gamma": ("0, 0, ±2.805e-2 i, ±7.272e-5 i", (2.805e-2, 7.272e-5)),
    "Delta": ("±2.785e-2 i, ±7.272e-5 i", (2.785e-2, 7.272e-5)),
    "A": ("0, 0, ±1.440e-3", (1.440e-3,)),
    "B": ("0, ±1.027e-4 i", (1.027e-4,)),
}
TABLE_I_DIGITS = 4

#: The paper's claim on the sign of k (Sec. III-B): "the sign of k should be negative".
PAPER_K_SIGN = -1
#: The roll weighting the paper runs (Sec. III-B), ``paper.toml``'s ``k``.
PAPER_K = -1


def euler_4_6():
    """(4)-(6) as printed (left side minus right side)."""
    return sp.Matrix([
        Ix * _wxd - Ixz * _wzd + (Iz - Iy) * wy * wz - Ixz * wx * wy + h * sp.cos(eta) * wy
        + h * etadot * sp.cos(eta) + hdot * sp.sin(eta) - Tx,
        Iy * _wyd + (Ix - Iz) * wx * wz + Ixz * (wx**2 - wz**2)
        - h * (wx * sp.cos(eta) - wz * sp.sin(eta)) - Ty,
        Iz * _wzd - Ixz * _wxd + (Iy - Ix) * wx * wy + Ixz * wy * wz - h * sp.sin(eta) * wy
        - h * etadot * sp.sin(eta) + hdot * sp.cos(eta) - Tz,
    ])


def linear_8_10(q, qd, qdd):
    """(8)-(10) as printed, in p1..p4 (wy, wz from (7))."""
    psi, phi, theta = q
    dpsi, dphi, dtheta = qd
    ddpsi, ddphi, ddtheta = qdd
    wy7, wz7 = dphi + w0 * psi, dtheta + w0
    return sp.Matrix([
        Ix * ddpsi - Ixz * ddtheta + p1 * psi + p2 * dphi + h * etadot * sp.cos(eta)
        + hdot * sp.sin(eta) - Tx,
        Iy * ddphi + p3 * phi + p4 * dpsi - 2 * Ixz * w0 * dtheta + h * wz7 * sp.sin(eta) - Ty,
        Iz * ddtheta - Ixz * ddpsi + 2 * Ixz * w0 * dphi + Ixz * w0**2 * psi
        - h * sp.sin(eta) * wy7 - h * etadot * sp.sin(eta) + hdot * sp.cos(eta) - Tz,
    ])


def polynomials_19_22():
    """Delta, A, B (19) and Gamma (22) as printed, in p1..p4."""
    Delta = Ix * Iy * s**4 + (p1 * Iy + p3 * Ix - p2 * p4) * s**2 + p1 * p3
    A = Iy * Ixz * s**4 + (p3 * Ixz - 2 * p2 * Ixz * w0) * s**2
    B = (2 * Ixz * Ix * w0 - p4 * Ixz) * s**3 + 2 * p1 * Ixz * w0 * s
    Gamma = Iz * s**2 * Delta + Ixz * (w0**2 - s**2) * A + 2 * Ixz * w0 * s * B
    return Delta, A, B, Gamma


def closed_loop_31_41(Delta, B, Gamma):
    """(31) and (41) as printed, on given Delta, B, Gamma."""
    cl31 = Gamma + (kp + kd * s) * (Delta + k * B)
    cl41 = (Gamma + (kp + kd * s) * Delta) * (1 + tau1 * s) * (1 + tau2 * s) + knut * s * B
    return cl31, cl41
