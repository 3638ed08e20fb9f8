"""Euler's equation (3) applied to the spacecraft with its pivoted wheel,
giving the nonlinear equations of motion (4)-(6), and the explicit nonlinear
state-space model ``x' = f(x, u)`` used by the emitters.
"""
import sympy as sp

from derive.model import kinematics, rigid_body as model
from derive.model.symbols import Q, Tx, Ty, Tz, U, X, eta, etadot, h, hdot, t, wx, wy, wz


#: The body rates and their derivatives of :func:`euler_residual` by default.
W = (wx, wy, wz)
WDOT = sp.symbols("omega_x_dot omega_y_dot omega_z_dot", real=True)


def euler_residual(w=(wx, wy, wz), wdot=None, expand=True, general=False):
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
    general : bool
        The general model: ``H`` with the full inertia tensor
        (:func:`~derive.model.rigid_body.inertia_full`) and the gravity-gradient
        torque (:func:`~derive.model.rigid_body.gravity_gradient`, a function
        of the attitude ``(psi, phi, theta)``) beside ``T``. Substituting
        ``Ixy = Iyz = gg = 0`` gives the paper's (4)-(6) exactly.
    """
    wf = [sp.Function(f"w{i}")(t) for i in range(3)]
    hf, ef = sp.Function("h_t")(t), sp.Function("eta_t")(t)
    H = model.angular_momentum(wf, hf, ef, general=general)
    dHdt = H.diff(t)
    wv = sp.Matrix(wf)
    res = dHdt + wv.cross(H) - sp.Matrix([Tx, Ty, Tz])
    if general:
        res = res - model.gravity_gradient(Q)
    if wdot is None:
        wdot = WDOT
    rep = {sp.Derivative(wf[i], t): wdot[i] for i in range(3)}
    rep.update({sp.Derivative(hf, t): hdot, sp.Derivative(ef, t): etadot})
    res = res.subs(rep)
    res = res.subs({wf[0]: w[0], wf[1]: w[1], wf[2]: w[2], hf: h, ef: eta})
    return res.applyfunc(sp.expand) if expand else res


def body_acceleration(residual=None):
    """Explicit ``w' = -I^-1 n`` from (3), i.e. (4)-(6) solved for the body
    angular acceleration, with ``I = dF/dw'`` and ``n = F(w' = 0)`` (gyroscopic,
    wheel and external torques) kept unexpanded so that code generation shares
    ``H`` and ``n`` instead of multiplying out every product.

    ``residual``: the unexpanded residual of (3) to solve (default: the
    paper's, :func:`euler_residual` with ``expand=False``)."""
    wd = sp.symbols("omega_x_dot omega_y_dot omega_z_dot", real=True)
    res = euler_residual(wdot=wd, expand=False) if residual is None else residual
    M = res.jacobian(wd)
    n = res.subs({v: 0 for v in wd})
    M_inv = (M.adjugate() / M.det()).applyfunc(sp.cancel)
    return -(M_inv * n)


def dynamics(residual=None):
    """Nonlinear state-space model ``x' = f(x, u)`` in the orders of
    :mod:`derive.model.symbols` (``x = [psi, phi, theta, wx, wy, wz, h, eta]``,
    ``u = [h_dot, eta_dot, Tx, Ty, Tz]``): exact kinematics (inverse of the
    rates behind (7)) and Euler's equation (4)-(6).

    Sign convention: ``h_dot`` is the rate of the wheel's momentum, so the
    body receives ``-h_dot`` about pitch (spec eq. (13)).

    ``residual``: the unexpanded residual of (3) (default the paper's; pass
    the general one, ``euler_residual(expand=False, general=True)``, or its
    special case for the general model).
    """
    q = X[0:3]
    w = X[3:6]
    qd = kinematics.euler_rates(w, q)
    wd = body_acceleration(residual)
    return sp.Matrix(list(qd) + list(wd) + [U[0], U[1]])
