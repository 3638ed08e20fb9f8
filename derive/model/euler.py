"""Euler's equation (3) applied to the spacecraft with its pivoted wheel,
giving the nonlinear equations of motion (4)-(6), and the explicit nonlinear
state-space model ``x' = f(x, u)`` used by the emitters.
"""
import sympy as sp

from derive.model import kinematics, rigid_body as model
from derive.model.symbols import Tx, Ty, Tz, U, X, eta, etadot, h, hdot, t, wx, wy, wz


def euler_residual(w=(wx, wy, wz), wdot=None, expand=True):
    """Residual of Euler's equation (3), ``dH/dt + w x H - T``, in body axes.

    SymPy differentiates ``H`` of (2) in time with ``w``, ``h`` and ``eta`` as
    functions of time, then names ``h' = hdot``, ``eta' = etadot`` and
    ``w' = wdot``. Setting each row to zero gives eqs. (4), (5), (6).

    Parameters
    ----------
    w : sequence of 3 expressions
        Body angular velocity.
    wdot : sequence of 3 expressions, optional
        Its time derivative; default: the symbols ``wx_dot, wy_dot, wz_dot``.
    expand : bool
        Expand each row (the printed form of (4)-(6)); otherwise keep the
        structure ``I w' + h_dot a + h eta_dot a' + w x H - T``.
    """
    wf = [sp.Function(f"w{i}")(t) for i in range(3)]
    hf, ef = sp.Function("h_t")(t), sp.Function("eta_t")(t)
    H = model.angular_momentum(wf, hf, ef)
    dHdt = H.diff(t)
    wv = sp.Matrix(wf)
    res = dHdt + wv.cross(H) - sp.Matrix([Tx, Ty, Tz])
    if wdot is None:
        wdot = sp.symbols("omega_x_dot omega_y_dot omega_z_dot", real=True)
    rep = {sp.Derivative(wf[i], t): wdot[i] for i in range(3)}
    rep.update({sp.Derivative(hf, t): hdot, sp.Derivative(ef, t): etadot})
    res = res.subs(rep)
    res = res.subs({wf[0]: w[0], wf[1]: w[1], wf[2]: w[2], hf: h, ef: eta})
    return res.applyfunc(sp.expand) if expand else res


def body_acceleration():
    """Explicit ``w' = -I^-1 n`` from (3), i.e. (4)-(6) solved for the body
    angular acceleration, with ``I = dF/dw'`` and ``n = F(w' = 0)`` (gyroscopic,
    wheel and external torques) kept unexpanded so that code generation shares
    ``H`` and ``n`` instead of multiplying out every product."""
    wd = sp.symbols("omega_x_dot omega_y_dot omega_z_dot", real=True)
    res = euler_residual(wdot=wd, expand=False)
    M = res.jacobian(wd)
    n = res.subs({v: 0 for v in wd})
    M_inv = (M.adjugate() / M.det()).applyfunc(sp.cancel)
    return -(M_inv * n)


def dynamics():
    """Nonlinear state-space model ``x' = f(x, u)`` in the orders of
    :mod:`derive.model.symbols` (``x = [psi, phi, theta, wx, wy, wz, h, eta]``,
    ``u = [h_dot, eta_dot, Tx, Ty, Tz]``): exact kinematics (inverse of the
    rates behind (7)) and Euler's equation (4)-(6).

    Sign convention: ``h_dot`` is the rate of the wheel's momentum, so the
    body receives ``-h_dot`` about pitch (spec eq. (13)).
    """
    q = X[0:3]
    w = X[3:6]
    qd = kinematics.euler_rates(w, q)
    wd = body_acceleration()
    return sp.Matrix(list(qd) + list(wd) + [U[0], U[1]])
