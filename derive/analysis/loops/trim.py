"""The closed-loop equilibrium (trim) of the general model, and the loop about it.

The linear models (8)-(10) and the closed loops (31), (41) are about the
orbit frame, which the nonlinear dynamics (3)-(6) hold only under the
constant torques of the linear model's ``c`` (the secular term
``-Ixz omega_0^2`` of (9), the gravity gradient's ``3 omega_0^2 Ixz`` with
``gg = 1``, the pivot's ``h omega_0 sin eta``). The controlled spacecraft
sits elsewhere: :func:`trim` finds where.

At an equilibrium of the combined law (25)-(27) + (37)-(38) with pitch
reference 0 (32) every rate vanishes, so the derivative term ``KD s`` and the
network ``K_nut s / ((1 + tau1 s)(1 + tau2 s))`` give nothing and the wheel
command is the law's DC gain on the attitude, ``h_dot = KP (theta + k phi)``
(computed from the law's one realisation, :func:`derive.model.laws.realisation`:
``D0 - C A^-1 B``; the network state rests at ``x_c = -A^-1 B y``). The trim
solves ``x' = 0`` for the attitude and body rates (six equations of the
generated ``dynamics_full``, the wheel momentum ``h`` and the pivot ``eta``
given) by CasADi's Newton ``rootfinder`` from the orbit frame, and checks
the residual. The wheel momentum is constant only when that command is zero:
a constant torque about the orbit normal must be taken up by the wheel (the
gravity gradient's pitch stiffness takes only part of it), so then no
equilibrium exists, and :class:`Trim` says so and gives the momentum drift
rate ``h_dot`` instead (the attitude is then the quasi-steady one at the
given ``h``).

:func:`linear_model_trim` linearises ``dynamics_full`` about the trim by
CasADi's algorithmic differentiation (``A = df/dx``, ``B = df/du``) and closes
the loop with the law's realisation (:func:`derive.model.laws.close_loop`),
the wheel momentum a state (``h' = h_dot``: without gravity gradient and
torques the inertial angular momentum is conserved, so the orbit-rate pair
and the momentum mode sit exactly on the imaginary axis; holding ``h``, as
the linear model (8)-(10) does, acts like an external torque and moves them
off it), ``eta`` held; its poles are the roots of
the exact characteristic polynomial of that matrix (rational arithmetic), named
from their eigenvectors (:mod:`derive.analysis.loops.modes`).

Torques. ``T`` is a constant body torque. An inertially fixed torque (solar
pressure, the sun fixed over an orbit) turns once per orbit in the orbit
frame except for its orbit-normal component ``Tn``: that constant part is
what enters the trim, as an orbit-frame-fixed torque ``Tn C_bo e_z`` (its
body components at the trim attitude; ``C_bo e_z = w / omega_0`` there). In
:func:`linear_model_trim` the torques are held at their trim values.
"""
import math
from dataclasses import dataclass
from typing import Optional

import casadi as ca
import numpy as np
import sympy as sp
from sympy.polys.matrices import DomainMatrix

from generated import casadi_model as cm

from derive.errors import InputError, NumericalError
from derive.model import closed_loop, laws, numeric
from derive.model.symbols import s as S
from derive.analysis.loops import modes
from derive.analysis.plant.types import Design, Record

#: Newton iterations of the trim before it is declared failed.
MAX_ITER = 60
#: The residual of the trim is accepted at this many units of rounding of its
#: largest term (the Newton tolerance and the check, :func:`_scales`).
ROUNDING_UNITS = 1024
#: Seconds per (Julian) year, for the mission horizon.
YEAR_S = 365.25 * 86400.0
#: The mission horizon of "does it settle" (years).
HORIZON_YEARS = 15.0
#: A mode has settled after this many time constants (e^-4: 2 %).
SETTLE_TIME_CONSTANTS = 4.0

_CACHE = {}


def _residual():
    """CasADi ``(v, par) -> r``: the scaled angle rates and body accelerations
    of ``dynamics_full`` at attitude ``v[0:3]``, body rate ``omega_0 v[3:6]``,
    under the law's DC command and the torques. ``par = [pf (8), h, eta,
    T (3), Tn, K_theta, K_phi]``."""
    if "r" not in _CACHE:
        v = ca.SX.sym("v", 6)
        par = ca.SX.sym("par", 16)
        pf, h, eta, T, Tn, K = par[0:8], par[8], par[9], par[10:13], par[13], par[14:16]
        w0 = pf[6]
        w = w0 * v[3:6]
        x = ca.vertcat(v[0:3], w, h, eta)
        hdot = K[0] * v[2] + K[1] * v[1]
        u = ca.vertcat(hdot, 0, T + Tn * v[3:6])
        xdot = cm.dynamics_full(pf, x, u)
        r = ca.vertcat(xdot[0:3] / w0, xdot[3:6] / w0**2)
        _CACHE["r"] = ca.Function("trim_residual", [v, par], [r])
        _CACHE["xu"] = ca.Function("trim_state", [v, par], [x, u])
    return _CACHE["r"], _CACHE["xu"]


def _rootfinder(abstol):
    key = ("rf", abstol)
    if key not in _CACHE:
        r, _ = _residual()
        _CACHE[key] = ca.rootfinder("trim", "newton", r,
                                    {"abstol": abstol, "abstolStep": 1e-18,
                                     "max_iter": MAX_ITER, "error_on_fail": True})
    return _CACHE[key]


def _principal_moments(pf):
    Ix, Iy, Iz, Ixy, Ixz, Iyz = pf[:6]
    I = np.array([[Ix, -Ixy, -Ixz], [-Ixy, Iy, -Iyz], [-Ixz, -Iyz, Iz]], float)
    return np.linalg.eigvalsh(I)


def _scales(pf, h, T, Tn):
    """``(tol, torque_tol)``: the accepted scaled residual (dimensionless,
    :data:`ROUNDING_UNITS` roundings of the largest term of the scaled body
    accelerations, ``(|h| omega_0 + 4 I_max omega_0^2 + |T| + |Tn|) /
    (I_min omega_0^2)``) and the torque it stands for (the same rounding
    on the torque terms: a wheel command below it is zero)."""
    lo, hi = _principal_moments(pf)[[0, -1]]
    w0 = float(pf[6])
    torque = abs(h) * w0 + 4.0 * hi * w0**2 + float(np.abs(T).sum()) + abs(Tn)
    eps = ROUNDING_UNITS * np.finfo(float).eps
    return eps * max(1.0, torque / (lo * w0**2)), eps * torque


def dc_gains(design):
    """``(realisation, K)`` of the combined law at ``design``: its numeric
    realisation (:func:`derive.model.laws.realisation`) and its DC gain
    ``K = D0 - C A^-1 B`` on ``(theta, phi, theta_ref)``: at rest the command
    is ``K . y`` and the law's state ``x_c = -A^-1 B y``."""
    real = laws.realisation("combined", **Design.of(design).as_dict())
    AinvB = np.linalg.solve(real.A, real.B)
    return real, real.D0 - real.C @ AinvB


@dataclass(frozen=True)
class Trim(Record):
    """The closed-loop equilibrium (``to_json()``: JSON-ready).

    Attributes
    ----------
    x : tuple of 8 float
        State ``[psi, phi, theta, wx, wy, wz, h, eta]`` (inertial body rates).
    u : tuple of 5 float
        ``[h_dot, eta_dot, Tx, Ty, Tz]``: the wheel command and the body
        torques there.
    xc : tuple of float
        The law's own state at rest (the network's).
    equilibrium : bool
        True when the wheel command vanishes (to ``torque_tolerance``): the
        wheel momentum is constant. False: no equilibrium at this ``h``,
        the momentum drifts at ``hdot``.
    hdot : float
        The wheel command at the trim: the momentum drift rate (0 at an
        equilibrium, to rounding).
    residual, tolerance : float
        Largest scaled ``|x'|`` (angle rates / omega_0, body accelerations
        / omega_0^2) at the solution, and the accepted one.
    torque_tolerance : float
        A wheel command below this is zero (torque units).
    """
    x: tuple
    u: tuple
    xc: tuple
    equilibrium: bool
    hdot: float
    residual: float
    tolerance: float
    torque_tolerance: float

    @property
    def attitude(self):
        """``(psi, phi, theta)`` [rad]."""
        return self.x[:3]

    @property
    def attitude_deg(self):
        return tuple(math.degrees(a) for a in self.attitude)

    def to_json(self):
        return {"attitude_rad": list(self.attitude), "attitude_deg": list(self.attitude_deg),
                "x": list(self.x), "u": list(self.u), "xc": list(self.xc),
                "equilibrium": bool(self.equilibrium), "momentum_drift_rate": self.hdot,
                "residual": self.residual, "tolerance": self.tolerance,
                "torque_tolerance": self.torque_tolerance}


def _checked(pf, h, eta, T, Tn):
    pf = np.asarray(pf, float).ravel()
    T = np.asarray(T, float).ravel()
    if pf.size != 8:
        raise InputError(f"pf needs 8 values {cm.PF_NAMES}, got {pf.size}")
    if T.size != 3:
        raise InputError(f"T needs 3 values (Tx, Ty, Tz), got {T.size}")
    vals = [*pf, h, eta, *T, Tn]
    if not all(math.isfinite(v) for v in vals):
        raise InputError(f"trim: every input must be finite, got pf = {list(pf)}, h = {h!r}, "
                         f"eta = {eta!r}, T = {list(T)}, Tn = {Tn!r}")
    return pf, float(h), float(eta), T, float(Tn)


def trim(pf, h, eta, T, design, orbit_normal_torque=0.0):
    """The closed-loop equilibrium under constant torques, pitch reference 0.

    Parameters
    ----------
    pf : sequence of 8 float
        ``[Ix, Iy, Iz, Ixy, Ixz, Iyz, omega_0, gg]`` (``PF_NAMES``).
    h, eta : float
        Wheel momentum (2) and pivot angle [rad].
    T : sequence of 3 float
        Constant body torque ``(Tx, Ty, Tz)``.
    design : Design or mapping
        Gains of the combined law (25)-(27) + (37)-(38).
    orbit_normal_torque : float
        Constant orbit-frame torque about the orbit normal (the constant
        part of an inertially fixed torque), applied as ``Tn C_bo e_z``.

    Returns
    -------
    Trim

    Raises
    ------
    NumericalError
        When Newton does not converge from the orbit frame, or its residual
        is above the tolerance.
    """
    pf, h, eta, T, Tn = _checked(pf, h, eta, T, orbit_normal_torque)
    real, K = dc_gains(design)
    tol, ttol = _scales(pf, h, T, Tn)
    rfun, xufun = _residual()
    par = np.concatenate([pf, [h, eta], T, [Tn], K[:2]])     # K_theta, K_phi
    v0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    what = (f"pf = [{', '.join(f'{v:g}' for v in pf)}], h = {h:g}, eta = {eta:g}, "
            f"T = [{', '.join(f'{v:g}' for v in T)}], Tn = {Tn:g}")
    try:
        v = np.array(_rootfinder(tol)(v0, par)).ravel()
    except RuntimeError:
        raise NumericalError(f"trim: no equilibrium found: Newton from the orbit frame did not "
                             f"converge in {MAX_ITER} iterations ({what})") from None
    res = float(np.max(np.abs(np.array(rfun(v, par)))))
    if not (res <= tol):
        raise NumericalError(f"trim: residual {res:.3g} above the tolerance {tol:.3g} ({what})")
    x, u = (np.array(a).ravel() for a in xufun(v, par))
    y = np.array([x[2], x[1], 0.0])
    xc = -np.linalg.solve(real.A, real.B @ y)
    hdot = float(u[0])
    return Trim(x=tuple(float(a) + 0.0 for a in x), u=tuple(float(a) + 0.0 for a in u),
                xc=tuple(float(a) + 0.0 for a in xc), equilibrium=bool(abs(hdot) <= ttol),
                hdot=hdot, residual=res, tolerance=tol, torque_tolerance=ttol)


# --------------------------------------------------------------------------
# The loop about the trim
# --------------------------------------------------------------------------

def _jacobians():
    if "AB" not in _CACHE:
        pf = ca.SX.sym("pf", 8)
        x = ca.SX.sym("x", 8)
        u = ca.SX.sym("u", 5)
        f = cm.dynamics_full(pf, x, u)
        _CACHE["AB"] = ca.Function("trim_jacobians", [pf, x, u],
                                   [ca.jacobian(f, x), ca.jacobian(f, u)])
    return _CACHE["AB"]


def exact_poles(M):
    """Eigenvalues of the float matrix ``M`` as the roots of its exact
    characteristic polynomial (entries as exact rationals,
    :func:`derive.model.numeric.rational`; roots by
    :func:`derive.model.numeric.roots`): deterministic, and the tiny real
    part of the orbit-rate pair is not lost to the rounding of an
    eigenvalue solver. Sorted by decreasing ``|s|``."""
    M = np.asarray(M, float)
    n = M.shape[0]
    dm = DomainMatrix([[sp.QQ.convert(numeric.rational(float(v))) for v in row] for row in M],
                      (n, n), sp.QQ)
    coeffs = [sp.QQ.to_sympy(c) for c in dm.charpoly()]
    poly = sp.Add(*[c * S**(n - i) for i, c in enumerate(coeffs)])
    return sorted(numeric.roots(poly, {}), key=lambda z: (-abs(z), z.imag))


@dataclass(frozen=True)
class TrimLoop:
    """The loop about a trim (:func:`linear_model_trim`).

    Attributes
    ----------
    trim : Trim
    A, B : ndarray
        ``df/dx`` (8 x 8), ``df/du`` (8 x 5) of ``dynamics_full`` at the trim.
    Acl : ndarray
        Closed loop over ``[psi, phi, theta, wx, wy, wz, h, x_c]``: the
        wheel momentum a state (``h' = h_dot``), ``eta`` held.
    poles : list of complex
        Its poles; with ``h`` a state one more than (8)-(10) have: the
        momentum mode (``s = 0`` exactly without gravity gradient and
        torques, where the inertial angular momentum is conserved).
    names : list of str
        Each pole's mode (:func:`derive.analysis.loops.modes.name`; ``"momentum"``
        for the momentum mode).
    poles_h_held : list of complex
        The poles with ``h`` held as in the linear model (8)-(10) (the
        loop of ``charpoly_combined_full``; eigenvalues, double precision).
    """
    trim: Trim
    A: np.ndarray
    B: np.ndarray
    Acl: np.ndarray
    poles: list
    names: list
    poles_h_held: list

    @property
    def orbit_pair(self):
        """The upper pole of the orbit-rate pair (None when no pole has that name)."""
        o = [z for z, n in zip(self.poles, self.names) if n == "orbit-rate" and z.imag > 0]
        return o[0] if o else None

    @property
    def slowest(self):
        """The pole with the largest real part (the slowest mode, or a growing one);
        of a pair the upper one."""
        return max(self.poles, key=lambda z: (z.real, z.imag))


#: Closed-loop state ``[q, w, h, x_c]`` reordered to ``[q, w, x_c, h]`` for
#: the groups of :data:`derive.analysis.loops.modes.GROUPS` (``h`` in none).
_NAMING_ORDER = (0, 1, 2, 3, 4, 5, 7, 8, 6)


def _names(Acl, poles, omega_0, omega_nut):
    """Each pole's mode name from the participation in ``Acl`` (``[q, w, h, x_c]``)."""
    order = list(_NAMING_ORDER[:Acl.shape[0]])
    lam, P = modes.participation(Acl[np.ix_(order, order)])
    G = modes.group_shares(P)
    out = []
    for z in poles:
        j = int(np.argmin(np.abs(lam - z)))
        momentum = P[order.index(6), j] > 0.5 and z.imag == 0
        out.append("momentum" if momentum else modes.name(z, G[j], omega_0, omega_nut))
    return out


def linear_model_trim(pf, h, eta, T, design, orbit_normal_torque=0.0, at=None):
    """``A, B`` of ``dynamics_full`` about the trim (CasADi AD) and the closed
    loop of the combined law about it (the law's realisation closed by
    :func:`derive.model.laws.close_loop`).

    Parameters
    ----------
    pf, h, eta, T, design, orbit_normal_torque
        As for :func:`trim`.
    at : Trim, optional
        A trim already computed for these inputs.

    Returns
    -------
    TrimLoop
    """
    tr = trim(pf, h, eta, T, design, orbit_normal_torque) if at is None else at
    A, B = (np.array(M) for M in _jacobians()(np.asarray(pf, float), tr.x, tr.u))
    real, _ = dc_gains(design)

    def closed(n):
        Cy = np.eye(8)[[2, 1], :n]             # theta, phi
        Cyd = A[[2, 1], :n]                    # their rates (kinematics: independent of u)
        return laws.close_loop(A[:n, :n], B[:n, 0], real, Cy, Cyd)[0]
    Acl = closed(7)                            # [q, w, h], then x_c
    poles = exact_poles(Acl)
    omega_nut = closed_loop.nutation_frequency(np.linalg.eigvals(A[:6, :6]))
    return TrimLoop(trim=tr, A=A, B=B, Acl=Acl, poles=poles,
                    names=_names(Acl, poles, float(pf[6]), omega_nut),
                    poles_h_held=sorted((complex(z) for z in np.linalg.eigvals(closed(6))),
                                        key=lambda z: (-abs(z), z.imag)))


def time_constant(z):
    """``-1 / Re z`` (s); None on the imaginary axis; negative when it grows."""
    return None if z.real == 0 else float(-1.0 / z.real)


def settles(z, horizon_years=HORIZON_YEARS):
    """Does the mode of pole ``z`` decay within ``horizon_years`` (to
    ``e^-4``, :data:`SETTLE_TIME_CONSTANTS` time constants)?"""
    tc = time_constant(z)
    return tc is not None and 0 < tc and SETTLE_TIME_CONSTANTS * tc <= horizon_years * YEAR_S


def pole_json(z, name):
    """The JSON of a slow pole in ``analyze``'s trim and pointing sections:
    the pole ``[re, im]``, its mode name, damping ratio, time constant (s and
    years) and whether it settles within the mission horizon."""
    m, tc = abs(z), time_constant(z)
    return {"pole": [float(z.real), float(z.imag)], "mode": name,
            "damping_ratio": None if m == 0 else float(-z.real / m) + 0.0,   # + 0.0: no -0.0
            "time_constant": tc, "time_constant_years": None if tc is None else tc / YEAR_S,
            "settles_within_horizon": settles(z)}
