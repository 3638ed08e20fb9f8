"""Nonlinear simulation of the closed loops (Figs. 6, 7 and the tuned design).

The plant is the generated ``dynamics(p, x, u)`` (exact kinematics and
Euler's equation (3)-(6)); the controller is the paper's ideal law

    h_dot = KP e + KD e' + G_nut(s) phi,   e = theta + k phi - theta_ref    (25)-(27), (38)

with ``e'`` the exact rate ``theta' + k phi'`` (the angle rates are the first
outputs of ``dynamics``, which do not depend on ``u``), and the network (37)
realized as ``x_c1' = x_c2``, ``tau1 tau2 x_c2' = phi - x_c1 - (tau1 + tau2) x_c2``,
output ``K_nut x_c2`` (so ``x_c2 = s phi / ((1 + tau1 s)(1 + tau2 s))``).
The closed loop is one CasADi SX expression integrated with CVODES.
:func:`simulate_linear` runs the same law on the linear model (8)-(10)
(``generated.casadi_model.linear_model``, secular term included).
"""
from dataclasses import dataclass

import casadi as ca
import numpy as np

from generated import casadi_model as cm

_CACHE = {}


@dataclass
class Simulation:
    """Time ``t`` (N,) s; state ``x`` (N, 8) in the order of
    ``generated.casadi_model.X_NAMES``; network state ``xc`` (N, 2); wheel
    torque command ``h_dot`` (N,)."""
    t: np.ndarray
    x: np.ndarray
    xc: np.ndarray
    h_dot: np.ndarray

    @property
    def angles(self):
        """``(N, 3)``: yaw psi, roll phi, pitch theta (rad)."""
        return self.x[:, :3]


def _closed_loop():
    """CasADi closed-loop RHS: state [x (8), xc (2)], parameters
    [p (5), kp, kd, k, knut, tau1, tau2, theta_ref]."""
    if "f" in _CACHE:
        return _CACHE["f"]
    x = ca.SX.sym("x", 8)
    xc = ca.SX.sym("xc", 2)
    p = ca.SX.sym("p", 5)
    g = ca.SX.sym("g", 7)
    kp, kd, k, knut, t1, t2, ref = (g[i] for i in range(7))
    rates = cm.dynamics(p, x, ca.DM.zeros(5))          # angle rates do not depend on u
    e = x[2] + k * x[1] - ref
    ed = rates[2] + k * rates[1]
    hdot = kp * e + kd * ed + knut * xc[1]
    u = ca.vertcat(hdot, 0, 0, 0, 0)
    xdot = cm.dynamics(p, x, u)
    xcdot = ca.vertcat(xc[1], (x[1] - xc[0] - (t1 + t2) * xc[1]) / (t1 * t2))
    f = {"x": ca.vertcat(x, xc), "p": ca.vertcat(p, g), "ode": ca.vertcat(xdot, xcdot)}
    hfun = ca.Function("hdot", [ca.vertcat(x, xc), ca.vertcat(p, g)], [hdot])
    _CACHE["f"] = (f, hfun)
    return _CACHE["f"]


def initial_state(sc, initial_rate=None, attitude=(0.0, 0.0, 0.0)):
    """``x0``: attitude (rad) and body rate = rate relative to the orbit frame
    (``initial_rate``, rad/s about yaw, roll, pitch) + the orbit rate about
    pitch (at zero attitude), wheel ``h``, pivot ``eta``."""
    w = np.asarray(sc.initial_rate if initial_rate is None else initial_rate, float)
    psi, phi, theta = attitude
    # orbit rate in body axes, C_bo (0, 0, omega_0) with C_bo = R_x(psi) R_y(phi) R_z(theta)
    wo = sc.omega_0 * np.array([-np.sin(phi), np.sin(psi) * np.cos(phi),
                                np.cos(psi) * np.cos(phi)])
    return np.concatenate([[psi, phi, theta], w + wo, [sc.h, sc.eta]])


def simulate(sc, design=None, duration=None, n=2001, initial_rate=None, theta_ref=0.0,
             rtol=1e-10, atol=1e-13):
    """Integrate the nonlinear closed loop.

    Parameters
    ----------
    sc : Spacecraft
        Plant and default design.
    design : dict, optional
        Any of ``kp, kd, k, knut, tau1, tau2`` overriding ``sc``'s.
    duration : float, optional
        Seconds (default ``sc.duration``); ``n`` output points.
    initial_rate : 3 floats, optional
        Initial body rate relative to the orbit frame (default ``sc.initial_rate``).
    theta_ref : float
        Pitch reference (32), rad.

    Returns
    -------
    Simulation
    """
    g = {**sc.gains(), **(design or {})}
    T = float(sc.duration if duration is None else duration)
    if not (T > 0):
        raise ValueError(f"duration must be > 0 s, got {T!r}")
    tgrid = np.linspace(0.0, T, int(n))
    f, hfun = _closed_loop()
    key = ("F", T, int(n), rtol, atol)
    if key not in _CACHE:
        _CACHE[key] = ca.integrator("closed_loop", "cvodes", f, 0.0, tgrid[1:],
                                    {"abstol": atol, "reltol": rtol, "max_num_steps": 200000})
    F = _CACHE[key]
    x0 = np.concatenate([initial_state(sc, initial_rate), [0.0, 0.0]])
    par = np.concatenate([sc.p, [g["kp"], g["kd"], g["k"], g["knut"], g["tau1"], g["tau2"],
                                 theta_ref]])
    X = np.asarray(F(x0=x0, p=par)["xf"]).T
    X = np.vstack([x0, X])
    hd = np.asarray(hfun.map(X.shape[0])(X.T, par)).ravel()
    return Simulation(t=tgrid, x=X[:, :8], xc=X[:, 8:], h_dot=hd)


def simulate_linear(sc, design=None, duration=None, n=2001, initial_rate=None,
                    theta_ref=0.0):
    """The same law on the linear model ``z' = A z + B u + c`` (8)-(10).

    Returns ``(t, z)`` with ``z = [psi, phi, theta, psi', phi', theta']``;
    the initial ``z`` follows from (7) at zero attitude.
    """
    from scipy.integrate import solve_ivp
    g = {**sc.gains(), **(design or {})}
    A, B, c = (np.asarray(a) for a in cm.linear_model(sc.p, sc.h, sc.eta))
    c = np.ravel(c)
    b = B[:, 0]
    T = float(sc.duration if duration is None else duration)
    t = np.linspace(0.0, T, int(n))
    kp, kd, k, knut, t1, t2 = (g[x] for x in ("kp", "kd", "k", "knut", "tau1", "tau2"))
    w = np.asarray(sc.initial_rate if initial_rate is None else initial_rate, float)

    def rhs(_, y):
        z, xc = y[:6], y[6:]
        u = kp * (z[2] + k * z[1] - theta_ref) + kd * (z[5] + k * z[4]) + knut * xc[1]
        return np.concatenate([A @ z + b * u + c,
                               [xc[1], (z[1] - xc[0] - (t1 + t2) * xc[1]) / (t1 * t2)]])

    y0 = np.concatenate([[0, 0, 0], w, [0, 0]])
    sol = solve_ivp(rhs, (0, T), y0, t_eval=t, rtol=1e-10, atol=1e-14, method="DOP853")
    return sol.t, sol.y[:6].T
