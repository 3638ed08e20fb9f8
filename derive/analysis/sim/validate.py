"""``make validate``: the project's nonlinear model flown beside Basilisk.

The same spacecraft is flown twice, open loop and closed loop:

* in **Basilisk** (``bsk``, the ``[validate]`` extra): a spacecraft hub whose
  inertia is the whole spacecraft's (1) (a balanced reaction wheel adds
  none), one balanced reaction wheel along the pivoted wheel axis
  ``a = (sin eta, 0, cos eta)`` (body pitch at ``eta = 0``), point-mass
  gravity of the Earth, a circular equatorial orbit at the configured
  ``omega_0``, the ``GravityGradientEffector`` on or off;
* in the **project's model**: the generated ``dynamics`` (3)-(7) (gravity
  gradient off) or ``dynamics_full`` with ``gg = 1`` (gravity gradient on,
  when ``generated.casadi_model`` has it), integrated by a fixed-step RK4.

The closed loop is the emitted flight controller (``bm_ctrl_init`` /
``bm_ctrl_step`` of ``generated/c/bm_controller.c``, compiled with the C
compiler and called through ctypes): sampled every ``dt`` seconds, its
command ``h_dot`` (the rate of the wheel's momentum, (13)) held until the
next sample. A wheel motor produces a torque ``u_s``, not a momentum rate:
for a gyrostat ``u_s = h_dot + Js a . w'`` (:func:`motor_torque`), and the
body receives ``-u_s`` about ``a``. Both simulators hold ``u_s`` over the
sample interval (Basilisk applies a torque written at a control instant
over the following step); the project's model turns the held ``u_s`` back
into ``h_dot`` at every stage of the integrator (:func:`wheel_rate`).

States are compared at the samples: Basilisk's MRP ``sigma_BN`` and
inertial rates ``omega_BN_B`` against the project's orbit-frame Euler
angles ``C_bo = R_x(psi) R_y(phi) R_z(theta)`` (yaw, roll, pitch about body
x, y, z) and inertial body rates, the orbit frame built from Basilisk's
position and velocity (:func:`orbit_dcm`), the relative wheel speed
``Omega`` against ``h = Js Omega``.

Pass criteria, per case: the largest angle difference over the run at most
:data:`ANGLE_TOL` times the run's peak angle; in closed loop the nutation
decay rate fitted to each run (:func:`fit_damped`) within
:data:`DECAY_TOL` of the prediction, the real part of the nutation root of
the generated ``charpoly_combined`` (41)/(31) for the design flown. Cases
with gravity gradient on are compared only when ``dynamics_full`` exists;
until then they are flown in Basilisk alone and printed as not compared.

Run ``python -m derive.analysis.sim.validate`` (``make validate``); it prints
the table, writes it to ``docs/validate.md`` (``--out``) and exits 1 when a
compared case fails.
"""
import argparse
import math
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from derive.analysis.plant import config
from derive.analysis.loops import interop
from derive.analysis.loops import modes
from derive.analysis.sim.rk4 import rk4
from derive.flight import build
from derive.flight.clib import CLib
from derive.errors import InputError, NumericalError, ToolkitError
from derive.model import assumptions, validity

ROOT = Path(__file__).resolve().parents[3]
GEN_C = ROOT / "generated" / "c"

#: Largest angle difference accepted, relative to the run's peak angle.
ANGLE_TOL = 1e-4
#: Largest relative error accepted of a fitted nutation decay rate.
DECAY_TOL = 0.02
#: The international inch (m) and pound-force (N): in-lbf-s inertia,
#: momentum and torque become SI by the factor ``INCH_M * LBF_N``.
INCH_M = 0.0254
LBF_N = 4.4482216152605
#: RK4 substeps per controller sample, in both simulators.
SUBSTEPS = 10
#: Examples flown, with the controller's sample time (s): the paper's 0.5 s
#: (as in ``examples/flight_loop.c``); the LEO example's nutation is nine
#: times faster: sampled at 0.05 s (at 0.1 s the sampled law's nutation decay,
#: :func:`sampled_nutation`, is already close to :data:`DECAY_TOL` from the
#: continuous law's).
EXAMPLES = {"paper": 0.5, "leo_small": 0.05}
#: Fit window: it starts when the faster closed-loop modes (pitch, network)
#: have decayed by this many time constants, and lasts this many time
#: constants of the predicted nutation decay (at most to the end of the run).
FIT_SETTLE_TIME_CONSTANTS = 6.0
FIT_TIME_CONSTANTS = 4.0


# ---------------------------------------------------------------------------
# Rotations: the project's Euler angles, Basilisk's MRPs, the orbit frame
# ---------------------------------------------------------------------------

def _rot(axis, a):
    """Frame rotation ``R_i(a)`` about body axis ``axis`` (0, 1, 2), as in the
    spec: ``R_z(a) = [[c, s, 0], [-s, c, 0], [0, 0, 1]]``."""
    c, s = math.cos(a), math.sin(a)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = np.eye(3)
    R[i, i] = R[j, j] = c
    R[i, j], R[j, i] = s, -s
    return R


def euler_dcm(angles):
    """``C_bo = R_x(psi) R_y(phi) R_z(theta)`` (the kinematics of (7)): the
    rotation from the orbit frame to the body frame for ``angles = (psi,
    phi, theta)`` (yaw about x, roll about y, pitch about z), rad."""
    psi, phi, theta = (float(a) for a in angles)
    return _rot(0, psi) @ _rot(1, phi) @ _rot(2, theta)


def dcm_euler(C):
    """Inverse of :func:`euler_dcm`: ``(psi, phi, theta)``, ``|phi| <= pi/2``.

    From ``C[0] = (cos phi cos theta, cos phi sin theta, -sin phi)`` and
    ``C[1, 2] = sin psi cos phi``, ``C[2, 2] = cos psi cos phi``."""
    C = np.asarray(C, float)
    phi = -math.asin(max(-1.0, min(1.0, C[0, 2])))
    theta = math.atan2(C[0, 1], C[0, 0])
    psi = math.atan2(C[1, 2], C[2, 2])
    return np.array([psi, phi, theta])


def _tilde(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def mrp_dcm(sigma):
    """Direction cosine matrix ``[BN]`` of the modified Rodrigues parameters
    ``sigma = sigma_BN`` (Basilisk's attitude; Schaub and Junkins):
    ``[BN] = I + (8 S^2 - 4 (1 - |sigma|^2) S) / (1 + |sigma|^2)^2``,
    ``S = [sigma x]``."""
    s = np.asarray(sigma, float).reshape(3)
    q = float(s @ s)
    S = _tilde(s)
    return np.eye(3) + (8.0 * S @ S - 4.0 * (1.0 - q) * S) / (1.0 + q) ** 2


def dcm_mrp(C):
    """Inverse of :func:`mrp_dcm`: the MRPs ``|sigma| <= 1`` of ``[BN]``
    (through the quaternion, Shepperd's choice of its largest component)."""
    C = np.asarray(C, float)
    tr = np.trace(C)
    b2 = np.array([1.0 + tr, 1 + 2 * C[0, 0] - tr, 1 + 2 * C[1, 1] - tr,
                   1 + 2 * C[2, 2] - tr]) / 4.0
    i = int(np.argmax(b2))
    b = np.empty(4)
    b[i] = math.sqrt(b2[i])
    d23, d31, d12 = C[1, 2] - C[2, 1], C[2, 0] - C[0, 2], C[0, 1] - C[1, 0]
    s23, s31, s12 = C[1, 2] + C[2, 1], C[2, 0] + C[0, 2], C[0, 1] + C[1, 0]
    if i == 0:
        b[1:] = np.array([d23, d31, d12]) / (4 * b[0])
    elif i == 1:
        b[0], b[2], b[3] = d23 / (4 * b[1]), s12 / (4 * b[1]), s31 / (4 * b[1])
    elif i == 2:
        b[0], b[1], b[3] = d31 / (4 * b[2]), s12 / (4 * b[2]), s23 / (4 * b[2])
    else:
        b[0], b[1], b[2] = d12 / (4 * b[3]), s31 / (4 * b[3]), s23 / (4 * b[3])
    if b[0] < 0:
        b = -b
    return b[1:] / (1.0 + b[0])


def orbit_dcm(r, v):
    """``[ON]``: rows are the orbit frame's axes in inertial components, the
    yaw axis ``x`` along the local vertical (radially out), the pitch axis
    ``z`` along the orbit normal ``r x v``, roll ``y = z x x`` (along the
    velocity of a circular orbit); the frame turns at ``+omega_0`` about
    ``z``, as the model's does. (The model is the same with ``x`` to nadir:
    only the frame's rate and, for gravity gradient, ``r`` up to sign enter.)"""
    r, v = np.asarray(r, float).reshape(3), np.asarray(v, float).reshape(3)
    x = r / np.linalg.norm(r)
    z = np.cross(r, v)
    z /= np.linalg.norm(z)
    return np.vstack([x, np.cross(z, x), z])


def basilisk_to_model(sigma, omega, r, v, Omega, Js, eta):
    """Project state ``x = [psi, phi, theta, wx, wy, wz, h, eta]`` of a
    Basilisk state: MRP ``sigma_BN``, inertial body rate ``omega_BN_B``,
    position and velocity ``r, v`` (inertial), wheel speed ``Omega``
    relative to the body (``h = Js Omega``), pivot angle ``eta``."""
    C_bo = mrp_dcm(sigma) @ orbit_dcm(r, v).T
    return np.concatenate([dcm_euler(C_bo), np.asarray(omega, float).reshape(3),
                           [Js * float(Omega), eta]])


def model_to_basilisk(x, r, v, Js):
    """``(sigma_BN, omega_BN_B, Omega)`` of the project state ``x`` at the
    orbital position ``r, v`` (inverse of :func:`basilisk_to_model`)."""
    x = np.asarray(x, float)
    C_bn = euler_dcm(x[:3]) @ orbit_dcm(r, v)
    return dcm_mrp(C_bn), x[3:6].copy(), float(x[6]) / Js


# ---------------------------------------------------------------------------
# The wheel: motor torque and momentum rate
# ---------------------------------------------------------------------------

def wheel_axis(eta):
    """The spin axis ``a = (sin eta, 0, cos eta)`` in body axes."""
    return np.array([math.sin(eta), 0.0, math.cos(eta)])


def _wdot(dyn, p, x, hdot, torque):
    u = np.concatenate([[hdot, 0.0], np.asarray(torque, float).reshape(3)])
    return np.asarray(dyn(p, x, u), float).ravel()[3:6]


def motor_torque(dyn, p, x, hdot, Js, torque=(0.0, 0.0, 0.0)):
    """The motor torque ``u_s = h_dot + Js a . w'`` that gives the momentum
    rate ``hdot`` (the wheel equation ``Js (Omega' + a . w') = u_s`` with
    ``h = Js Omega``), ``w'`` from the dynamics ``dyn(p, x, u)`` (3)-(6) at
    that ``h_dot`` and the body torque ``torque``."""
    a = wheel_axis(float(np.asarray(x).ravel()[7]))
    return float(hdot) + Js * float(a @ _wdot(dyn, p, x, hdot, torque))


def wheel_rate(dyn, p, x, us, Js, torque=(0.0, 0.0, 0.0)):
    """Inverse of :func:`motor_torque`: the ``h_dot`` a motor torque ``us``
    gives. ``w'`` of (3)-(6) is affine in ``h_dot``, so two evaluations of
    ``dyn`` solve ``h_dot = us - Js a . w'(h_dot)`` exactly. Works on numbers
    and on CasADi expressions alike."""
    a0, a2 = _axis_parts(x)
    zero = dyn(p, x, _u(0.0, torque))
    one = dyn(p, x, _u(1.0, torque))
    aw0 = a0 * zero[3] + a2 * zero[5]
    daw = a0 * (one[3] - zero[3]) + a2 * (one[5] - zero[5])
    return (us - Js * aw0) / (1.0 + Js * daw)


def _axis_parts(x):
    import casadi as ca
    eta = x[7]
    if isinstance(eta, (ca.SX, ca.MX)):
        return ca.sin(eta), ca.cos(eta)
    eta = float(np.asarray(x).ravel()[7])
    return math.sin(eta), math.cos(eta)


def _u(hdot, torque):
    import casadi as ca
    return ca.vertcat(hdot, 0.0, *[torque[i] for i in range(3)])


# ---------------------------------------------------------------------------
# The nutation decay rate: a damped sinusoid fitted by variable projection
# ---------------------------------------------------------------------------

#: Degree of the polynomial in time that absorbs the slow motion (offsets,
#: the orbit-rate pair) in the fit window.
FIT_POLY_DEGREE = 3


def _fit_basis(t, sigma, omega):
    """Columns ``e^(sigma t) cos(omega t)``, ``e^(sigma t) sin(omega t)`` and
    the Legendre polynomials of degree <= :data:`FIT_POLY_DEGREE` on the window."""
    tau = t - t[0]
    env = np.exp(sigma * tau)
    u = 2.0 * tau / tau[-1] - 1.0 if tau[-1] > 0 else tau
    poly = np.polynomial.legendre.legvander(u, FIT_POLY_DEGREE)
    return np.column_stack([env * np.cos(omega * tau), env * np.sin(omega * tau), poly])


def fit_damped(t, signals, guess):
    """Fit one damped sinusoid ``A e^(sigma t) cos(omega t + phase)`` plus a
    polynomial (:data:`FIT_POLY_DEGREE`, for the slow motion) to each row of
    ``signals``, ``sigma`` and ``omega`` common to the rows (variable
    projection: the amplitudes are solved linearly for each trial ``sigma,
    omega``; Golub and Pereyra, 1973).

    Parameters
    ----------
    t : (N,) array_like
        Sample times, s.
    signals : (m, N) or (N,) array_like
    guess : complex
        Starting pole ``sigma + i omega`` (1/s, ``omega != 0``), e.g. the
        predicted one.

    Returns
    -------
    complex
        The fitted pole ``sigma + i omega``.

    Raises
    ------
    NumericalError
        When the fit does not converge.
    """
    from scipy.optimize import least_squares
    t = np.asarray(t, float)
    Y = np.atleast_2d(np.asarray(signals, float))
    scale = np.max(np.abs(Y), axis=1, keepdims=True)
    Y = Y / np.where(scale > 0, scale, 1.0)
    w0 = abs(complex(guess).imag)
    if not w0 > 0:
        raise InputError(f"fit_damped: the guess must oscillate (omega != 0), got {guess!r}")

    def resid(q):
        B = _fit_basis(t, q[0] * w0, q[1] * w0)
        coef = np.linalg.lstsq(B, Y.T, rcond=None)[0]
        return (Y.T - B @ coef).ravel()

    sol = least_squares(resid, [complex(guess).real / w0, 1.0], x_scale=[1e-3, 1e-3],
                        xtol=1e-15, ftol=1e-15, gtol=1e-15, method="lm")
    if not sol.success:
        raise NumericalError(f"decay-rate fit did not converge: {sol.message}")
    return complex(sol.x[0] * w0, sol.x[1] * w0)


# ---------------------------------------------------------------------------
# Cases
# ---------------------------------------------------------------------------

@dataclass
class Case:
    """One flight: a spacecraft, open or closed loop, gravity gradient."""
    name: str
    sc: object
    closed: bool
    gg: bool
    dt: float

    @property
    def label(self):
        return (f"{self.name:<9} {'closed' if self.closed else 'open':<6} "
                f"gg {'on' if self.gg else 'off'}")


def si_factor(sc):
    """Factor from the spacecraft's units of inertia, momentum and torque to
    SI (1 for SI, ``INCH_M * LBF_N`` for in-lbf-s)."""
    return 1.0 if sc.units == "SI" else INCH_M * LBF_N


def wheel_inertia(sc):
    """``Js = |h| / Omega`` at the assumed wheel speed
    (:data:`derive.model.assumptions.WHEEL_SPEED_RPM`), in the spacecraft's units."""
    return abs(sc.h) / (assumptions.WHEEL_SPEED_RPM * 2.0 * math.pi / 60.0)


def controller_params(sc, dt):
    """The flight controller's parameters (``CTRL_PARAM_NAMES``): the
    configured design, derivative filter ``tau_d = dt / 2``, the largest
    accepted torque limit (no saturation), the network prewarped at the
    open-loop nutation frequency."""
    omega_nut = modes.nutation_frequency(sc)
    return {**sc.gains(), "tau_d": dt / 2.0, "dt": dt,
            "hdot_max": validity.constant("BM_TORQUE_MAX").value,
            "omega_pw": omega_nut if omega_nut * dt < validity.constant(
                "BM_CTRL_PREWARP_MAX").value else 0.0}


def predicted_nutation(sc, gg=False):
    """The nutation root of the closed loop's characteristic polynomial:
    ``charpoly_combined`` (the PD law with roll weight (25)-(27) and the
    network (37)-(38); (31) and (41) are its special cases) of the design,
    or ``charpoly_combined_full`` with ``gg = 1`` when gravity gradient is on
    and the general model exists. The root is named by its eigenvector
    (:mod:`derive.analysis.loops.modes`), not by its frequency alone.

    Returns
    -------
    (complex, ndarray)
        The nutation root (upper half-plane) and all the roots.
    """
    import dataclasses
    from generated import casadi_model as cm
    sc = dataclasses.replace(sc, gravity_gradient=bool(gg))   # the plant of this case
    g = sc.gains()
    args = (sc.h, sc.eta, g["kp"], g["kd"], g["k"], g["knut"], g["tau1"], g["tau2"])
    if gg and hasattr(cm, "charpoly_combined_full"):
        coeffs = cm.charpoly_combined_full(full_parameters(sc, 1.0), *args)
    else:
        coeffs = cm.charpoly_combined(sc.p, *args)
    roots = np.roots(np.asarray(coeffs, float).ravel())
    A = interop.closed_loop_matrices(sc, network=True)[0]
    lam, P = modes.participation(A)
    shares = modes.group_shares(P)
    omega_nut = modes.nutation_frequency(sc)
    best = None
    for z in roots[roots.imag > 0]:
        j = int(np.argmin(np.abs(lam - z)))
        if modes.name(z, shares[j], sc.omega_0, omega_nut).startswith("nutation"):
            if best is None or shares[j][0] > best[1]:
                best = (complex(z), shares[j][0])
    if best is None:
        raise NumericalError(f"{sc.name}: no nutation root in charpoly_combined")
    return best[0], roots


def full_parameters(sc, gg):
    """``pf = [Ix, Iy, Iz, Ixy, Ixz, Iyz, omega_0, gg]`` of the general model."""
    return [sc.Ix, sc.Iy, sc.Iz, 0.0, sc.Ixz, 0.0, sc.omega_0, gg]


def model_function(gg):
    """``(dyn, p)`` for the case: ``dynamics`` with ``p`` (gravity gradient
    off), ``dynamics_full`` with ``gg = 1`` (on), or None when it does not
    exist yet."""
    from generated import casadi_model as cm
    if not gg:
        return cm.dynamics, None
    return getattr(cm, "dynamics_full", None), 1.0


# ---------------------------------------------------------------------------
# The flight controller through ctypes
# ---------------------------------------------------------------------------

class Controller:
    """``bm_ctrl_init`` / ``bm_ctrl_step`` of the generated C (double),
    compiled into a temporary shared library."""

    def __init__(self, params):
        self._dir = tempfile.TemporaryDirectory(prefix="bm_validate_")
        try:            # the library's strict flags, as every other build
            so = build.shared_library(self._dir.name, "double", functions=("bm_controller",))
        except ToolkitError as e:
            raise ToolkitError(f"validate: {e}") from None
        self.clib = CLib(so, "double")
        self.lib = self.clib.lib
        # the tilt loop's fields (0: off) default to 0
        self.prm = self.clib.params(**{n: float(params.get(n, 0.0))
                                       for n in self.clib.param_names})
        rc, self.st = self.clib.init(self.prm)
        if rc != 0:
            raise InputError(f"validate: bm_ctrl_init rejected the design {params} (code {rc})")

    def step(self, theta, phi, theta_ref=0.0):
        """One sample: ``h_dot`` command."""
        rc, out = self.clib.step(self.prm, self.st, float(theta), float(phi), float(theta_ref))
        if rc != 0:
            raise NumericalError(f"validate: bm_ctrl_step returned {rc} at theta = {theta!r}, "
                                 f"phi = {phi!r}")
        return out

    def linear_map(self):
        """The law's state-space form ``(A, B, C, D)`` at the samples, read off
        the C by probing (memory ``m``, measurements ``(theta, phi)``):
        ``m+ = A m + B y``, ``h_dot = C m + D y``; ``m`` the zero-tilt law's
        memory (``CTRL_MEM_NAMES``; the tilt section's is left at 0). The
        memory is cleared after."""
        from generated import casadi_model as cm
        nm = len(cm.CTRL_MEM_NAMES)
        A, B = np.zeros((nm, nm)), np.zeros((nm, 2))
        C, D = np.zeros(nm), np.zeros(2)

        def probe(m, y):
            for i in range(nm):
                self.st.mem[i] = m[i]
            out = self.step(*y)
            return out, np.array(self.st.mem[:nm])
        for i in range(nm):
            C[i], A[:, i] = probe(np.eye(nm)[i], (0.0, 0.0))
        for j in range(2):
            D[j], B[:, j] = probe(np.zeros(nm), np.eye(2)[j])
        for i in range(nm):
            self.st.mem[i] = 0.0
        self.st.hdot_last = 0.0
        return A, B, C, D


def sampled_nutation(sc, dt, guess):
    """The nutation pole of the loop as flown, linearized: the plant
    ``linear_model`` (8)-(10) under a zero-order hold of ``dt`` and the
    emitted C law (:meth:`Controller.linear_map`); ``s = log(z) / dt`` of
    the eigenvalue ``z`` of the sampled closed loop nearest ``guess``."""
    from scipy.linalg import expm
    from generated import casadi_model as cm
    Ac, Bc, Cc, Dc = Controller(controller_params(sc, dt)).linear_map()
    A, B, _ = (np.asarray(a, float) for a in cm.linear_model(sc.p, sc.h, sc.eta))
    M = expm(np.block([[A, B[:, :1]], [np.zeros((1, 7))]]) * dt)
    Ad, Bd = M[:6, :6], M[:6, 6]
    E = np.zeros((2, 6))
    E[0, 2] = E[1, 1] = 1.0                     # the measurements theta, phi
    top = np.hstack([Ad + np.outer(Bd, Dc @ E), np.outer(Bd, Cc)])
    s = np.log(np.linalg.eigvals(np.vstack([top, np.hstack([Bc @ E, Ac])])).astype(complex)) / dt
    return complex(s[np.argmin(np.abs(s - guess))])


# ---------------------------------------------------------------------------
# The project's model
# ---------------------------------------------------------------------------

def _rk4_step(dyn, npar, h, n):
    """CasADi function ``(x, par, us) -> x`` after ``n`` RK4 steps of ``h``
    with the motor torque ``us`` held; ``par`` the parameters of ``dyn``."""
    import casadi as ca
    x = ca.SX.sym("x", 8)
    par = ca.SX.sym("par", npar)
    us = ca.SX.sym("us")
    Js = ca.SX.sym("Js")
    zero = ca.DM.zeros(3)

    def f(y):
        hd = wheel_rate(dyn, par, y, us, Js, zero)
        return dyn(par, y, _u(hd, zero))
    return ca.Function("rk4", [x, par, us, Js], [rk4(f, x, h, n)])


def fly_model(case, dyn, par, x0, Js, steps):
    """The project's model: ``steps`` samples of ``case.dt``; returns the
    states at the samples ``(steps + 1, 8)`` and the ``h_dot`` commands."""
    F = _rk4_step(dyn, len(par), case.dt / SUBSTEPS, SUBSTEPS)
    ctrl = Controller(controller_params(case.sc, case.dt)) if case.closed else None
    X = np.empty((steps + 1, 8))
    X[0] = x0
    cmd = np.zeros(steps)
    for k in range(steps):
        us = 0.0
        if ctrl is not None:
            cmd[k] = ctrl.step(X[k, 2], X[k, 1])
            us = motor_torque(dyn, par, X[k], cmd[k], Js)
        X[k + 1] = np.asarray(F(X[k], par, us, Js)).ravel()
    return X, cmd


# ---------------------------------------------------------------------------
# Basilisk
# ---------------------------------------------------------------------------

def _basilisk():
    try:
        from Basilisk.architecture import messaging
        from Basilisk.simulation import (GravityGradientEffector, reactionWheelStateEffector,
                                         spacecraft)
        from Basilisk.utilities import SimulationBaseClass, macros, simIncludeGravBody
    except ImportError as e:
        raise ToolkitError(f"validate: Basilisk is not installed ({e}); run make validate, "
                           "which installs the [validate] extra") from None
    return (messaging, GravityGradientEffector, reactionWheelStateEffector, spacecraft,
            SimulationBaseClass, macros, simIncludeGravBody)


def _hub(spacecraft, sc, f, state):
    """The spacecraft hub: the whole spacecraft's inertia (1) in SI (a
    balanced wheel adds none), its centre of mass at the body origin, the
    initial orbit and attitude ``state = (r, v, sigma, omega)``. The mass
    does not enter the attitude motion (point-mass gravity, the wheel at the
    centre of mass)."""
    hub = spacecraft.Spacecraft()
    hub.ModelTag = "bm"
    hub.hub.mHub = 100.0
    hub.hub.r_BcB_B = [[0.0], [0.0], [0.0]]
    I = np.array([[sc.Ix, 0.0, -sc.Ixz], [0.0, sc.Iy, 0.0], [-sc.Ixz, 0.0, sc.Iz]]) * f
    hub.hub.IHubPntBc_B = I.tolist()
    r0, v0, sigma, omega = ([[c] for c in vec] for vec in state)
    hub.hub.r_CN_NInit, hub.hub.v_CN_NInit = r0, v0
    hub.hub.sigma_BNInit, hub.hub.omega_BN_BInit = sigma, omega
    return hub


def _wheel(RWE, messaging, eta, Js, Omega):
    """One balanced reaction wheel along ``a = (sin eta, 0, cos eta)``: spin
    inertia ``Js`` (SI), relative speed ``Omega``; no torque or speed limit,
    no friction."""
    a = wheel_axis(eta)
    rw = RWE.RWConfigPayload()
    rw.gsHat_B = [[c] for c in a]
    rw.w2Hat0_B = [[0.0], [1.0], [0.0]]
    rw.w3Hat0_B = [[c] for c in np.cross(a, [0.0, 1.0, 0.0])]
    rw.Js = Js
    rw.Jt = rw.Jg = Js / 2.0
    rw.Omega = Omega
    rw.mass = 1.0
    rw.RWModel = messaging.BalancedWheels
    rw.u_max, rw.u_min, rw.Omega_max, rw.fCoulomb = -1.0, 0.0, -1.0, 0.0
    return rw


class BasiliskFlight:
    """The case's spacecraft in Basilisk, stepped sample by sample: RK4 at
    ``dt / SUBSTEPS``, a circular equatorial orbit of point-mass Earth at
    ``omega_0`` (radius ``(mu / omega_0^2)^(1/3)``), the
    ``GravityGradientEffector`` when ``case.gg``."""

    def __init__(self, case, x0, Js):
        (messaging, GG, RWE, spacecraft, SBC, macros, grav) = _basilisk()
        sc, f = case.sc, si_factor(case.sc)
        self.f, self.Js, self.eta = f, Js, sc.eta
        self.sim = SBC.SimBaseClass()
        self.ns = macros.sec2nano(case.dt / SUBSTEPS)
        self.sim.CreateNewProcess("dyn").addTask(self.sim.CreateNewTask("task", self.ns))
        factory = grav.gravBodyFactory()
        earth = factory.createEarth()
        earth.isCentralBody = True
        rad = (earth.mu / sc.omega_0 ** 2) ** (1.0 / 3.0)
        r0, v0 = np.array([rad, 0.0, 0.0]), np.array([0.0, rad * sc.omega_0, 0.0])
        sigma, omega, Omega = model_to_basilisk(x0, r0, v0, Js)
        hub = _hub(spacecraft, sc, f, (r0, v0, sigma, omega))
        factory.addBodiesTo(hub)
        self.rwe = RWE.ReactionWheelStateEffector()
        self.rwe.ModelTag = "wheel"
        self.rwe.addReactionWheel(_wheel(RWE, messaging, sc.eta, Js * f, Omega))
        hub.addStateEffector(self.rwe)
        self.cmd = messaging.ArrayMotorTorqueMsgPayload()
        self.cmd.motorTorque = [0.0]
        self.cmd_msg = messaging.ArrayMotorTorqueMsg().write(self.cmd)
        self.rwe.rwMotorCmdInMsg.subscribeTo(self.cmd_msg)
        self.sim.AddModelToTask("task", hub, 1)
        self.sim.AddModelToTask("task", self.rwe, 2)
        if case.gg:
            self.gg = GG.GravityGradientEffector()
            self.gg.ModelTag = hub.ModelTag
            self.gg.addPlanetName(earth.planetName)
            hub.addDynamicEffector(self.gg)
            self.sim.AddModelToTask("task", self.gg, 3)
        self.hub, self.factory = hub, factory
        self.sim.InitializeSimulation()
        self.k = 0

    def state(self):
        """The project state ``x`` of the current Basilisk state."""
        s = self.hub.scStateOutMsg.read()
        Omega = self.rwe.rwSpeedOutMsg.read().wheelSpeeds[0]
        return basilisk_to_model(s.sigma_BN, s.omega_BN_B, s.r_BN_N, s.v_BN_N, Omega,
                                 self.Js, self.eta)

    def advance(self, us):
        """Hold the motor torque ``us`` (spacecraft units) for one sample."""
        self.cmd.motorTorque = [us * self.f]
        self.cmd_msg.write(self.cmd, self.sim.TotalSim.CurrentNanos)
        self.k += 1
        self.sim.ConfigureStopTime(self.k * SUBSTEPS * self.ns)
        self.sim.ExecuteSimulation()


def fly_basilisk(case, dyn, par, x0, Js, steps):
    """Basilisk: states at the samples ``(steps + 1, 8)`` (mapped to the
    project's ``x``) and the ``h_dot`` commands. The motor torque comes from
    :func:`motor_torque` at the measured state (with ``dynamics`` when the
    case's model does not exist: the gravity-gradient part of ``w'`` is then
    left out of the mapping, a change of the command of order
    ``Js / I`` times that torque)."""
    fl = BasiliskFlight(case, x0, Js)
    ctrl = Controller(controller_params(case.sc, case.dt)) if case.closed else None
    X = np.empty((steps + 1, 8))
    cmd = np.zeros(steps)
    X[0] = fl.state()
    for k in range(steps):
        us = 0.0
        if ctrl is not None:
            cmd[k] = ctrl.step(X[k, 2], X[k, 1])
            us = motor_torque(dyn, par, X[k], cmd[k], Js)
        fl.advance(us)
        X[k + 1] = fl.state()
    return X, cmd


# ---------------------------------------------------------------------------
# Comparison
# ---------------------------------------------------------------------------

@dataclass
class Result:
    """What the table shows for one case."""
    case: Case
    peak: float                      # largest |angle| of the Basilisk run, rad
    diff: float = math.nan           # largest angle difference, rad (nan: not compared)
    rate_bsk: float = math.nan       # fitted nutation decay rate, Basilisk, 1/s
    rate_model: float = math.nan     # fitted, project's model
    rate_pred: float = math.nan      # predicted (charpoly_combined)
    rate_sampled: float = math.nan   # the sampled loop's (sampled_nutation)
    compared: bool = True
    failures: list = field(default_factory=list)
    seconds: float = 0.0

    @property
    def rel(self):
        return self.diff / self.peak if self.peak > 0 else math.nan


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def fit_window(t, roots, nutation):
    """Indices of the fit: from :data:`FIT_SETTLE_TIME_CONSTANTS` time
    constants of the slowest closed-loop mode that decays faster than the
    nutation (pitch, network), for :data:`FIT_TIME_CONSTANTS` time constants
    of the nutation, at most to the end of the run."""
    faster = [abs(z.real) for z in roots if abs(z.real) > abs(nutation.real)]
    ta = FIT_SETTLE_TIME_CONSTANTS / min(faster) if faster else 0.0
    tb = ta + FIT_TIME_CONSTANTS / abs(nutation.real) if nutation.real != 0 else t[-1]
    sel = np.nonzero((t >= ta) & (t <= tb))[0]
    if sel.size < 50:
        raise NumericalError(f"decay-rate fit: only {sel.size} samples between {ta:.4g} s and "
                             f"{min(tb, t[-1]):.4g} s; a longer run is needed")
    return sel


def decay_rate(t, X, roots, nutation):
    """Real part (1/s) of the nutation pole fitted (:func:`fit_damped`) to
    a run's yaw and roll angles ``X[:, :2]`` in the :func:`fit_window`."""
    sel = fit_window(t, roots, nutation)
    return fit_damped(t[sel], X[sel, :2].T, nutation).real


def run_case(case, steps=None):
    """Fly one case in both simulators (Basilisk alone when the model of a
    gravity-gradient case is missing) and compare."""
    from derive.analysis.sim import simulate
    t0 = time.perf_counter()
    sc = case.sc
    steps = int(round(sc.duration / case.dt)) if steps is None else steps
    t = np.arange(steps + 1) * case.dt
    dyn, gg = model_function(case.gg)
    x0 = simulate.initial_state(sc)
    Js = wheel_inertia(sc)
    from generated import casadi_model as cm
    map_dyn, map_par = (dyn, full_parameters(sc, gg)) if dyn is not None and gg else (
        cm.dynamics, sc.p)
    Xb, _ = fly_basilisk(case, map_dyn, map_par, x0, Js, steps)
    res = Result(case, peak=float(np.max(np.abs(Xb[:, :3]))))
    if dyn is None:
        res.compared = False
    else:
        Xm, _ = fly_model(case, map_dyn, map_par, x0, Js, steps)
        res.diff = float(np.max(np.abs(_wrap(Xb[:, :3] - Xm[:, :3]))))
        if not res.rel <= ANGLE_TOL:
            res.failures.append(f"angle difference {res.rel:.2e} of the peak > {ANGLE_TOL:g}")
    if case.closed:
        pred, roots = predicted_nutation(sc, case.gg)
        res.rate_pred = pred.real
        res.rate_sampled = sampled_nutation(sc, case.dt, pred).real
        res.rate_bsk = decay_rate(t, Xb, roots, pred)
        if res.compared:
            res.rate_model = decay_rate(t, Xm, roots, pred)
            for who, r in (("Basilisk", res.rate_bsk), ("model", res.rate_model)):
                if not abs(r - pred.real) <= DECAY_TOL * abs(pred.real):
                    res.failures.append(f"{who} decay rate {r:.6e} vs predicted "
                                        f"{pred.real:.6e} (> {DECAY_TOL:.0%})")
    res.seconds = time.perf_counter() - t0
    return res


def cases():
    """Every case: each example of :data:`EXAMPLES`, open and closed loop,
    gravity gradient off and on."""
    out = []
    for name, dt in EXAMPLES.items():
        sc = config.example(name)
        for gg in (False, True):
            for closed in (False, True):
                out.append(Case(name, sc, closed, gg, dt))
    return out


# ---------------------------------------------------------------------------
# The table
# ---------------------------------------------------------------------------

def _num(v, fmt):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def table(results):
    """Markdown table of the results."""
    rows = ["| case | duration (s) | dt (s) | peak angle (rad) | max angle diff (rad) | "
            "relative | decay Basilisk (1/s) | decay model (1/s) | decay predicted (1/s) | "
            "off by | sampled loop (1/s) | result |",
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
    for r in results:
        c = r.case
        worst = max((abs(x - r.rate_pred) for x in (r.rate_bsk, r.rate_model)
                     if not math.isnan(x)), default=math.nan)
        off = _num(worst / abs(r.rate_pred) * 100 if r.rate_pred else math.nan, '.2f')
        off = off if off == "-" else off + " %"
        verdict = ("not compared: dynamics_full not available" if not r.compared else
                   "FAIL: " + "; ".join(r.failures) if r.failures else "pass")
        rows.append(
            f"| {c.name} {'closed' if c.closed else 'open'} loop, gravity gradient "
            f"{'on' if c.gg else 'off'} | {c.sc.duration:g} | {c.dt:g} | {r.peak:.4e} | "
            f"{_num(r.diff, '.3e')} | {_num(r.rel, '.2e')} | {_num(r.rate_bsk, '.6e')} | "
            f"{_num(r.rate_model, '.6e')} | {_num(r.rate_pred, '.6e')} | {off} | "
            f"{_num(r.rate_sampled, '.6e')} | {verdict} |")
    return "\n".join(rows)


def document(results, wall, cpu):
    """``docs/validate.md``: what was flown, the criteria and the table."""
    return f"""# Cross-check against Basilisk (`make validate`)

`make validate` flies each bundled example (`paper`, `leo_small`) open and
closed loop, gravity gradient off and on, in Basilisk 2.12.1 and in the
project's nonlinear model, from the configured initial rate (relative to the
orbit frame, zero attitude) for the configured duration, and compares them
at every controller sample (`derive/analysis/sim/validate.py` says how).

- Basilisk: hub inertia = the whole spacecraft's inertia (1) (in-lbf-s
  values converted to SI), one balanced reaction wheel along the wheel axis,
  `Js = |h| / Omega` at {assumptions.WHEEL_SPEED_RPM} rpm, point-mass Earth,
  circular equatorial orbit at `omega_0`, `GravityGradientEffector` on or
  off; RK4 at `dt / {SUBSTEPS}`.
- Model: the generated `dynamics` (gravity gradient off) or `dynamics_full`
  with `gg = 1` (on), RK4 at `dt / {SUBSTEPS}`.
- Closed loop: the emitted C controller (`bm_ctrl_step`, ctypes) at its
  sample time `dt` with zero-order hold, `tau_d = dt / 2`, no torque limit,
  the network prewarped at the open-loop nutation frequency; the wheel's
  motor torque `u_s = h_dot + Js a . w'` is held over the sample.
- Angles: Basilisk's MRPs mapped to the orbit-frame Euler angles
  `C_bo = R_x(psi) R_y(phi) R_z(theta)`, the orbit frame from Basilisk's
  position and velocity. "relative" is the largest angle difference over the
  run divided by the run's peak |angle|; it must be at most {ANGLE_TOL:.0e}.
- Decay rates: the real part of the nutation pole fitted to each
  closed-loop run (one damped sinusoid plus a polynomial of degree {FIT_POLY_DEGREE} in time, common to yaw
  and roll, by variable projection, from {FIT_SETTLE_TIME_CONSTANTS:g} time constants of the
  faster pitch and network modes for {FIT_TIME_CONSTANTS:g} time constants of the
  nutation), beside the real part of the nutation root of the generated
  `charpoly_combined` for the design flown; each must be within
  {DECAY_TOL:.0%} of it.
  "off by" is the larger of the two fits' relative distance from the
  prediction. "sampled loop" is the nutation pole of the loop as flown,
  linearized (the plant under the zero-order hold and the C law read off by
  probing): most of the distance is the sampling; the fits sit a few tenths
  of a percent from it, about the spread of the fit when its window moves.
- Gravity gradient on is compared only when `generated.casadi_model` has
  `dynamics_full`; until then those cases are flown in Basilisk alone and
  marked "not compared" (never "pass").

{table(results)}

Wall time {wall:.1f} s, CPU time {cpu:.1f} s (`make validate`, Basilisk
already installed, on a 2-core machine shared with other jobs).
"""


def main(argv=None):
    """Entry point of ``python -m derive.analysis.sim.validate``; returns the exit
    status (0 pass, 1 a compared case failed, 2 an error)."""
    ap = argparse.ArgumentParser(prog="python -m derive.analysis.sim.validate",
                                 description="Cross-check the nonlinear model against Basilisk.")
    ap.add_argument("--out", default=str(ROOT / "docs" / "validate.md"),
                    help="where to write the table (markdown); '-' for none")
    args = ap.parse_args(argv)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        _basilisk()
        results = []
        for c in cases():
            r = run_case(c)
            results.append(r)
            print(f"validate: {c.label:<24} {r.seconds:6.1f} s", flush=True)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        print(table(results))
        print(f"validate: wall time {wall:.1f} s, CPU time {cpu:.1f} s")
        if args.out != "-":
            out = Path(args.out)
            try:
                out.parent.mkdir(parents=True, exist_ok=True)
                out.write_text(document(results, wall, cpu), encoding="utf-8")
            except OSError as e:
                raise ToolkitError(f"validate: cannot write {out}: {e.strerror}") from None
    except ToolkitError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    failed = [r for r in results if r.failures]
    for r in failed:
        print(f"validate: FAIL {r.case.label}: {'; '.join(r.failures)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
