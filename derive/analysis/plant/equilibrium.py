"""Where the spacecraft rests in the orbit frame, for any pivot angle.

The linear models (8)-(10) and the closed loops (31), (41) for eta != 0 are
about the orbit frame, which the nonlinear dynamics (3)-(6) hold only under
the constant roll torque ``omega_0 (h sin(eta) - Ixz omega_0)`` of the linear
model's ``c``. Without it the spacecraft turning with the orbit frame rests
at another attitude: :func:`orbit_frame_hold` finds it by Gauss-Newton on the
generated ``dynamics`` (CasADi's exact Jacobian). ``generated/DERIVATION.md``
states the Table I case (eta = 0.3: roll near -0.3 rad).
"""
from dataclasses import dataclass
from typing import Optional

import casadi as ca
import numpy as np

from generated import casadi_model as cm

from derive.errors import NumericalError
from derive.analysis.plant.types import Record

_CACHE = {}


def _residual():
    """CasADi ``(q, p, h, eta) -> (w', x')`` at attitude ``q`` turning with the
    orbit frame (body rate ``C_bo (0, 0, omega_0)``, kinematics behind (7))."""
    if "f" not in _CACHE:
        q = ca.SX.sym("q", 3)
        p = ca.SX.sym("p", 5)
        h = ca.SX.sym("h")
        eta = ca.SX.sym("eta")
        psi, phi = q[0], q[1]
        w = p[4] * ca.vertcat(-ca.sin(phi), ca.sin(psi) * ca.cos(phi),
                              ca.cos(psi) * ca.cos(phi))
        xdot = cm.dynamics(p, ca.vertcat(q, w, h, eta), ca.DM.zeros(5))
        r = xdot[3:6]
        _CACHE["f"] = ca.Function("rest", [q, p, h, eta], [r, ca.jacobian(r, q), xdot])
    return _CACHE["f"]


def free_attitude(p, h, eta, tol=1e-14, max_iter=60):
    """Attitude at which the nonlinear dynamics (3)-(6) rest in the orbit
    frame with no external torque.

    Parameters
    ----------
    p : sequence of float
        ``[Ix, Iy, Iz, Ixz, omega_0]``.
    h, eta : float
        Wheel momentum and pivot angle [rad].

    Returns
    -------
    (numpy.ndarray, float)
        ``(psi, phi, theta)`` [rad] (pitch does not enter: it stays 0) and
        the largest ``|x'|`` there.

    Raises
    ------
    NumericalError
        When Gauss-Newton (minimum-norm steps) does not converge.
    """
    f = _residual()
    q = np.array([0.0, -float(eta), 0.0])
    for _ in range(max_iter):
        r, J, _ = f(q, p, h, eta)
        step = np.linalg.lstsq(np.array(J), -np.array(r).ravel(), rcond=None)[0]
        q = q + step
        if np.max(np.abs(step)) < tol:
            break
    else:
        raise NumericalError(f"no rest attitude found for eta = {eta:g} rad "
                             f"(Gauss-Newton did not converge in {max_iter} steps)")
    xdot = np.array(f(q, p, h, eta)[2]).ravel()
    return q, float(np.max(np.abs(xdot)))


@dataclass(frozen=True)
class OrbitFrameHold(Record):
    """What holds the orbit frame for the eta-general loops (``to_json()``:
    the ``orbit_frame`` object of ``analyze --json``).

    Attributes
    ----------
    roll_torque : float
        ``omega_0 (h sin(eta) - Ixz omega_0)``, the constant roll torque of
        ``c`` in (9) that makes the orbit frame an equilibrium.
    free_attitude : tuple of float or None
        ``[psi, phi, theta]`` [rad] where the spacecraft rests without it
        (None when no rest attitude is found).
    residual : float or None
        The largest ``|x'|`` there.
    """
    roll_torque: float
    free_attitude: Optional[tuple]
    residual: Optional[float]


def orbit_frame_hold(sc):
    """What holds the orbit frame for the eta-general results of ``sc``.

    Parameters
    ----------
    sc : derive.analysis.plant.config.Spacecraft

    Returns
    -------
    OrbitFrameHold
    """
    try:
        q, res = free_attitude(sc.p, sc.h, sc.eta)
    except NumericalError:
        q, res = None, None
    c = np.array(cm.linear_model(sc.p, sc.h, sc.eta)[2]).ravel()
    return OrbitFrameHold(roll_torque=float(-sc.Iy * c[4]),
                          free_attitude=None if q is None else tuple(float(v) + 0.0 for v in q),
                          residual=res)
