"""What the model is, and what it leaves out, computed from the derivation.

The report (``generated/DERIVATION.md``, section "What the model is") states
these facts; every number in it is computed here from the derived
expressions (the same ones the emitters print), at Table I values:

* the state's body rates are inertial: the orbit-frame equilibrium has
  ``wz = omega_0`` (kinematics behind (7)), and the dynamics (3)-(6) are at
  rest there only with the constant roll torque of the linear model's ``c``
  (the secular term of (9) and, for ``eta != 0``, ``omega_0 h sin(eta)``);
* without that torque the orbit-frame equilibrium is elsewhere: found by a
  Gauss-Newton solve on the nonlinear dynamics;
* the wheel is a gyrostat: the motor torque differs from ``h_dot`` by
  ``Js`` times the spin-axis component of the body's angular acceleration;
* what the neglected effects (inertia change with the pivot angle, the
  rotor's transverse momentum, gravity gradient, eccentricity) would change.

The only numbers not computed are the stated assumptions about the wheel
(:data:`WHEEL_SPEED_RPM`, :data:`ROTOR_TRANSVERSE_RATIO`), the example pivot
angle :data:`ETA_EXAMPLE` and the example eccentricity :data:`ECCENTRICITY`.
"""
from dataclasses import dataclass
from typing import Dict, Tuple

import numpy as np
import sympy as sp

from derive.model import kinematics, rigid_body as model, paper
from derive.errors import NumericalError
from derive.model.numeric import substitution
from derive.model.symbols import Q, QD, U, X, Tx, Ty, Tz, eta, etadot, gg, h, hdot, w0

#: Assumed wheel speed [rpm] for the rotor's axial inertia ``Js = h / Omega``:
#: momentum wheels of the paper's size run at a few thousand rpm.
WHEEL_SPEED_RPM = 6000
#: Assumed rotor transverse inertia as a fraction of the axial one
#: (``J_t = Js / 2`` is a thin disc; rings and solid rotors are close to it).
ROTOR_TRANSVERSE_RATIO = sp.Rational(1, 2)
#: The pivot angle of the eta-general example [rad].
ETA_EXAMPLE = sp.Rational(3, 10)
#: An example orbit eccentricity (a geostationary orbit is kept below it).
ECCENTRICITY = sp.Rational(1, 1000)


def orbit_frame_state():
    """State ``x`` at rest in the orbit frame (zero attitude, zero angle rates).

    The body rates are the kinematics of (7) at ``q = q' = 0``: the orbit
    rate expressed in body axes, ``C_bo (0, 0, omega_0) = (0, 0, omega_0)``.

    Returns
    -------
    sympy.Matrix
        ``[0, 0, 0, 0, 0, omega_0, h, eta]`` (8 x 1), in the order of ``X``.
    """
    w = kinematics.body_rate(Q, QD).subs({v: 0 for v in Q + QD})
    return sp.Matrix([0, 0, 0, *w, h, eta])


def holding_torque(d):
    """External torque that makes the orbit-frame state an equilibrium of the
    nonlinear dynamics (3)-(6) with ``h_dot = eta_dot = 0``.

    Parameters
    ----------
    d : derive.model.pipeline.Derivation

    Returns
    -------
    sympy.Matrix
        ``(Tx, Ty, Tz)`` (3 x 1); it is ``(0, omega_0 (h sin(eta) - Ixz omega_0), 0)``,
        the constant term of the linear model (8)-(10).
    """
    f = _at_orbit_state(d, {hdot: 0, etadot: 0})
    sol = sp.solve(list(f[3:6]), [Tx, Ty, Tz], dict=True)
    if len(sol) != 1:
        raise AssertionError("holding torque not unique")
    return sp.Matrix([sp.factor(sol[0].get(T, T)) for T in (Tx, Ty, Tz)])


def _at_orbit_state(d, extra):
    xe = orbit_frame_state()
    return d.dynamics.xreplace(dict(zip(X, xe))).xreplace(extra).applyfunc(sp.expand)


def gyrostat_ratio(d):
    """Relative difference between the motor torque and ``h_dot``.

    For a gyrostat (``I`` the whole spacecraft's inertia, rotor included;
    ``h = Js Omega`` the rotor's spin momentum relative to the body, along
    ``a = (sin eta, 0, cos eta)``) the motor torque on the rotor is
    ``u_s = h_dot + Js a . w'``. With ``w'`` from the dynamics (3)-(6) the
    part driven by ``h_dot`` itself is ``Js a . (d w'/d h_dot) h_dot``.

    Returns
    -------
    sympy.Expr
        ``a . d w'/d h_dot`` (per unit ``Js``; units 1/inertia), so that
        ``u_s = h_dot (1 + Js * ratio)`` when nothing else accelerates the body.
    """
    a = model.wheel_axis(eta)
    dw = d.dynamics[3:6, 0].jacobian([hdot])
    return sp.simplify((a.T * dw)[0, 0])


def rotor_inertia_change(js, jt, eta_value):
    """Change of the inertia (1) when the pivot turns the rotor by ``eta``.

    The rotor's tensor is ``Jt 1 + (Js - Jt) a a^T``; the model keeps it at
    ``eta = 0``.

    Parameters
    ----------
    js, jt : sympy.Expr or number
        The rotor's axial and transverse inertia.
    eta_value : sympy.Expr or number
        Pivot angle [rad].

    Returns
    -------
    tuple of sympy.Expr
        ``(dIx, dIz, dIxz)``, with ``I13 = -Ixz`` as in (1).
    """
    a = model.wheel_axis(eta_value)
    J = jt * sp.eye(3) + (js - jt) * a * a.T
    a0 = model.wheel_axis(0)
    dJ = J - (jt * sp.eye(3) + (js - jt) * a0 * a0.T)
    return dJ[0, 0], dJ[2, 2], -dJ[0, 2]


def gravity_gradient_torque(q=Q):
    """Gravity-gradient torque ``3 omega_0^2 r x (I r)`` in body axes of the
    paper's inertia (1) (:func:`derive.model.rigid_body.gravity_gradient` at
    ``gg = 1``, ``Ixy = Iyz = 0``), which the model (3)-(6) leaves out.

    Parameters
    ----------
    q : tuple of sympy.Symbol
        Attitude ``(psi, phi, theta)`` of the kinematics behind (7).

    Returns
    -------
    sympy.Matrix
        ``(Tx, Ty, Tz)`` (3 x 1); ``(0, 3 omega_0^2 Ixz, 0)`` at zero attitude.
    """
    return model.gravity_gradient(q, model.inertia_matrix()).subs(gg, 1)


def equilibrium(d, values, torque=None, guess=(0.0, 0.0, 0.0), tol=1e-14, max_iter=50):
    """Attitude at which the nonlinear dynamics (3)-(6), turning with the
    orbit frame, are at rest with ``u = 0`` (or the attitude-dependent
    external ``torque(q)``, a 3-vector of SymPy expressions in ``Q``).

    The body rate is the orbit rate in body axes (kinematics behind (7) with
    ``q' = 0``); the unknowns are ``(psi, phi, theta)`` and the equations
    ``w' = 0``. Gauss-Newton (minimum-norm steps: without a torque the pitch
    angle does not enter and stays at its guess) with the exact Jacobian.

    Parameters
    ----------
    d : derive.model.pipeline.Derivation
    values : dict
        ``{"Ix", "Iy", "Iz", "Ixz", "omega_0", "h", "eta"}`` (numbers).
    torque : sequence of sympy.Expr, optional
        External torque ``(Tx, Ty, Tz)`` as expressions of the attitude ``Q``.
    guess : tuple of float
        Starting attitude [rad].

    Returns
    -------
    (numpy.ndarray, float)
        ``(psi, phi, theta)`` [rad] and the largest ``|x'|`` of the full
        dynamics at the solution.

    Raises
    ------
    NumericalError
        When Gauss-Newton does not converge.
    """
    xq = sp.Matrix([*Q, *kinematics.body_rate(Q, QD).subs({v: 0 for v in QD}), h, eta])
    uq = sp.Matrix([0, 0, *(torque if torque is not None else (0, 0, 0))])
    sub = substitution(values)
    full = d.dynamics.xreplace(dict(zip(X, xq))).xreplace(dict(zip(U, uq))).xreplace(sub)
    res = full[3:6, 0]
    f = sp.lambdify([Q], list(res), "numpy")
    jac = sp.lambdify([Q], res.jacobian(Q).tolist(), "numpy")
    f_all = sp.lambdify([Q], list(full), "numpy")
    q = np.array(guess, float)
    for _ in range(max_iter):
        r = np.array(f(q), float)
        step = np.linalg.lstsq(np.array(jac(q), float), -r, rcond=None)[0]
        q = q + step
        if np.max(np.abs(step)) < tol:
            break
    else:
        raise NumericalError(
            f"equilibrium: Gauss-Newton did not converge in {max_iter} steps from {guess}")
    return q, float(np.max(np.abs(np.array(f_all(q), float))))


@dataclass(frozen=True)
class Facts:
    """Every computed fact of the report's section "What the model is"; the
    numbers are floats at Table I values (in-lbf-s units)."""
    orbit_state: sp.Matrix
    holding: sp.Matrix
    holding_is_c: bool
    js: float
    jt: float
    wheel_speed: float
    gyro_ratio_expr: sp.Expr
    gyro_ratio: float
    inertia_change: Tuple[float, float, float]
    inertia_change_slope: float
    transverse_roll: float
    gg_torque: Tuple[float, float, float]
    secular_torque: float
    gg_equilibrium: Tuple[float, float, float]
    secular_equilibrium: Tuple[float, float, float]
    eta_example: float
    free_equilibrium: Tuple[float, float, float]
    free_residual: float
    linear_offset_eta: float
    eccentric_torque: float
    eccentric_libration: float
    values: Dict[str, float]


def facts(d):
    """Compute :class:`Facts` for derivation ``d`` at Table I values (the
    paper's wheel momentum ``h``, eta = 0 unless stated).

    Parameters
    ----------
    d : derive.model.pipeline.Derivation
        Its dynamics (3)-(6), kinematics (7) and linear model (8)-(10).

    Returns
    -------
    Facts
    """
    vals = dict(paper.TABLE_I_PARAMETERS, eta=0)
    sub = substitution(vals)
    num = lambda e, extra=None: float(sp.sympify(e).xreplace({**sub, **(extra or {})}))
    hold = holding_torque(d)
    omega = 2 * sp.pi * WHEEL_SPEED_RPM / 60
    js = sub[h] / omega
    jt = ROTOR_TRANSVERSE_RATIO * js
    ratio = gyrostat_ratio(d)
    dI = rotor_inertia_change(js, jt, ETA_EXAMPLE)
    slope = sp.diff(rotor_inertia_change(js, jt, eta)[2], eta).subs(eta, 0)
    gg = gravity_gradient_torque().subs({v: 0 for v in Q})
    gg_eq, _ = equilibrium(d, vals, torque=gravity_gradient_torque())
    sec_eq, _ = equilibrium(d, vals)
    vals_eta = dict(vals, eta=ETA_EXAMPLE)
    free, resid = equilibrium(d, vals_eta)
    # the linear model's answer for the same case: the constant roll torque of c
    # against the roll stiffness of (9) at that eta
    lin = d.lin
    lin_off = -lin.c[1] / lin.K[1, 1]
    # eccentricity: orbit rate omega_0 (1 + 2 e cos M) to first order in e; its
    # rate -2 e omega_0^2 sin M acts on pitch like a torque of amplitude
    # 2 e omega_0^2 Iz, and the local vertical librates by 2 e rad about the
    # uniformly turning frame.
    ecc_torque = 2 * ECCENTRICITY * w0**2 * model.inertia_matrix()[2, 2]
    return Facts(
        orbit_state=orbit_frame_state(), holding=hold,
        holding_is_c=sp.simplify(hold - d.lin.c) == sp.zeros(3, 1), js=float(js), jt=float(jt),
        wheel_speed=float(omega), gyro_ratio_expr=ratio,
        gyro_ratio=float(js) * num(ratio),
        inertia_change=tuple(float(v) for v in dI), inertia_change_slope=float(slope),
        transverse_roll=float(jt / sub[model.inertia_matrix()[1, 1]]),
        gg_torque=tuple(num(v) for v in gg), secular_torque=num(-lin.secular[1]),
        gg_equilibrium=tuple(float(v) for v in gg_eq),
        secular_equilibrium=tuple(float(v) for v in sec_eq),
        eta_example=float(ETA_EXAMPLE),
        free_equilibrium=tuple(float(v) for v in free), free_residual=resid,
        linear_offset_eta=num(lin_off, {eta: ETA_EXAMPLE}),
        eccentric_torque=num(ecc_torque), eccentric_libration=float(2 * ECCENTRICITY),
        values={k: float(v) for k, v in vals.items()})


__all__ = ["WHEEL_SPEED_RPM", "ROTOR_TRANSVERSE_RATIO", "ETA_EXAMPLE", "ECCENTRICITY",
           "orbit_frame_state", "holding_torque", "gyrostat_ratio", "rotor_inertia_change",
           "gravity_gradient_torque", "equilibrium", "Facts", "facts"]
