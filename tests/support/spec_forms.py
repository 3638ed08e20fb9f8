"""The spec's printed equations (EQUATIONS.md), typed in by hand for the tests.

Independent of derive/model/paper.py on purpose: the tests compare the derivation
against this text, never against the code under test.
"""
import sympy as sp

from derive.model.symbols import (Ix, Iy, Iz, Ixz, Tx, Ty, Tz, eta, etadot, h, hdot, k, kd, knut, kp, s, tau1, tau2, w0, wx, wy, wz)

c, sn = sp.cos(eta), sp.sin(eta)
wxd, wyd, wzd = sp.symbols("omega_x_dot omega_y_dot omega_z_dot", real=True)

EQ4 = Ix*wxd - Ixz*wzd + (Iz - Iy)*wy*wz - Ixz*wx*wy + h*c*wy + h*etadot*c + hdot*sn - Tx
EQ5 = Iy*wyd + (Ix - Iz)*wx*wz + Ixz*(wx**2 - wz**2) - h*(wx*c - wz*sn) - Ty
EQ6 = Iz*wzd - Ixz*wxd + (Iy - Ix)*wx*wy + Ixz*wy*wz - h*sn*wy - h*etadot*sn + hdot*c - Tz

P1 = (Iz - Iy)*w0**2 + w0*h*c
P2 = (Iz - Ix - Iy)*w0 + h*c
P3 = (Iz - Ix)*w0**2 + w0*h*c
P4 = (Ix + Iy - Iz)*w0 - h*c


def eq7(psi, phi, theta, dpsi, dphi, dtheta):
    return sp.Matrix([dpsi - w0*phi, dphi + w0*psi, dtheta + w0])


def eq8_10(q, qd, qdd):
    psi, phi, theta = q
    dpsi, dphi, dtheta = qd
    ddpsi, ddphi, ddtheta = qdd
    wz7, wy7 = dtheta + w0, dphi + w0*psi
    return sp.Matrix([
        Ix*ddpsi - Ixz*ddtheta + P1*psi + P2*dphi + h*etadot*c + hdot*sn - Tx,
        Iy*ddphi + P3*phi + P4*dpsi - 2*Ixz*w0*dtheta + h*wz7*sn - Ty,
        Iz*ddtheta - Ixz*ddpsi + 2*Ixz*w0*dphi + Ixz*w0**2*psi - h*sn*wy7 - h*etadot*sn
        + hdot*c - Tz])


_p = {eta: 0}
p1, p2, p3, p4 = (e.subs(_p) for e in (P1, P2, P3, P4))
DELTA = Ix*Iy*s**4 + (p1*Iy + p3*Ix - p2*p4)*s**2 + p1*p3
A = Iy*Ixz*s**4 + (p3*Ixz - 2*p2*Ixz*w0)*s**2
B = (2*Ixz*Ix*w0 - p4*Ixz)*s**3 + 2*p1*Ixz*w0*s
GAMMA = Iz*s**2*DELTA + Ixz*(w0**2 - s**2)*A + 2*Ixz*w0*s*B
CL31 = GAMMA + (kp + kd*s)*(DELTA + k*B)
CL41 = (GAMMA + (kp + kd*s)*DELTA)*(1 + tau1*s)*(1 + tau2*s) + knut*s*B
DET_I = Iy*(Ix*Iz - Ixz**2)

#: Table I, "what (19), (22) give" (spec), as (polynomial, [(re, im) of the
#: nonzero roots with im >= 0], number of zero roots, printed significant digits).
TABLE_I = {
    "Gamma": ([(0, 2.78559e-2), (0, 7.2722e-5)], 2, 6),
    "Delta": ([(0, 2.78033e-2), (0, 7.2722e-5)], 0, 6),
    "A": ([(1.44023e-3, 0)], 2, 6),
    "B": ([(0, 1.02710e-4)], 1, 5),   # printed "1.02710e-4": five digits carry
}
PAPER = dict(Ix=17581, Iy=16533, Iz=3529, Ixz=482, h=475, omega_0=7.2722e-5)
