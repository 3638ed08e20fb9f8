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
(``generated.casadi_model.linear_model``, secular term included). Both use the
configured pivot angle ``sc.eta``.

Inputs are checked first (:func:`check_inputs`): the duration is limited to
:data:`MAX_NUTATION_PERIODS` periods of the open-loop nutation (the integrator
resolves every nutation cycle; beyond that the run takes minutes to hours).
An integration that cannot be completed -- typically a nutation so large
that the roll angle reaches the singularity of the Euler angles (7) at
``phi = +-90 deg`` -- raises :class:`~derive.errors.NumericalError` naming the
initial rate and the duration, never a solver traceback. Runs longer than
:data:`LONG_NUTATION_PERIODS` nutation periods report their progress.
"""
import math
import re
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from generated import casadi_model as cm

from derive.errors import InputError, NumericalError
from derive.model import laws

_CACHE = {}

#: Longest simulation accepted, in periods of the open-loop nutation.
MAX_NUTATION_PERIODS = 100_000
#: Simulations longer than this many nutation periods print progress lines.
LONG_NUTATION_PERIODS = 1_000
#: The integration is done in at most this many segments (progress, and the
#: last good state when the solver stops).
SEGMENTS = 10
#: CVODES step budget per output interval: this many steps per cycle of the
#: fastest motion (closed-loop pole or initial rate) in the interval ...
STEPS_PER_CYCLE = 20_000
#: ... and at least this many. A normal run needs a few hundred per cycle.
MIN_NUM_STEPS = 2_000
#: The simulation's domain: the roll angle within this many degrees of 0. The
#: Euler angles (7) are singular at 90 deg; a run that gets there is stopped.
ROLL_LIMIT_DEG = 89.0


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


def _law_size():
    """``(states, packed length)`` of the combined law's realisation
    (:func:`derive.model.laws.realisation`)."""
    real = laws.realisation("combined", kp=1.0, kd=1.0, k=1.0, knut=1.0, tau1=1.0, tau2=2.0)
    return real.states, real.pack().size


def _closed_loop():
    """CasADi closed-loop RHS of the ideal continuous law: state
    ``[x (8), x_c]``, parameters ``[p (5), realisation (packed), theta_ref]``.

    The law is the one realisation of :mod:`derive.model.laws`
    (``h_dot = D0 y + D1 y' + C x_c``, ``x_c' = A x_c + B y``,
    ``y = (theta, phi, theta_ref)``), its entries parameters of the one
    integrator; the rates ``y'`` are the exact angle rates of ``dynamics``."""
    if "f" in _CACHE:
        return _CACHE["f"]
    nc, npk = _law_size()
    x = ca.SX.sym("x", 8)
    xc = ca.SX.sym("xc", nc)
    p = ca.SX.sym("p", 5)
    g = ca.SX.sym("g", npk)
    ref = ca.SX.sym("theta_ref")
    D0, D1, Af, Bf, Cc = laws.unpack(g, nc)
    Ac = ca.reshape(Af, nc, nc).T                 # row-major packing
    Bc = ca.reshape(Bf, len(laws.INPUTS), nc).T
    rates = cm.dynamics(p, x, ca.DM.zeros(5))          # angle rates do not depend on u
    y = ca.vertcat(x[2], x[1], ref)
    yd = ca.vertcat(rates[2], rates[1], 0)
    hdot = ca.dot(D0, y) + ca.dot(D1, yd) + ca.dot(Cc, xc)
    u = ca.vertcat(hdot, 0, 0, 0, 0)
    xdot = cm.dynamics(p, x, u)
    xcdot = ca.mtimes(Ac, xc) + ca.mtimes(Bc, y)
    # Outside the domain |phi| <= ROLL_LIMIT_DEG time is slowed down (the factor is 1
    # inside it), so a run that heads for the singularity cos(phi) = 0 of (7)
    # stalls there cheaply instead of grinding; simulate() then reports it.
    c_min = math.cos(math.radians(ROLL_LIMIT_DEG))
    slow = ca.fmin(1.0, (ca.cos(x[1]) / c_min) ** 2)
    f = {"x": ca.vertcat(x, xc), "p": ca.vertcat(p, g, ref),
         "ode": slow * ca.vertcat(xdot, xcdot)}
    hfun = ca.Function("hdot", [ca.vertcat(x, xc), ca.vertcat(p, g, ref)], [hdot])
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


def _nutation_period(sc):
    from derive.analysis import modes
    return 2.0 * math.pi / modes.nutation_frequency(sc)


def check_inputs(sc, duration=None, initial_rate=None, n=2001):
    """Check a simulation's inputs before any work; returns ``(T, w, n)``.

    Parameters
    ----------
    sc : Spacecraft
    duration : float, optional
        Seconds (default ``sc.duration``): finite, ``> 0`` and at most
        :data:`MAX_NUTATION_PERIODS` open-loop nutation periods.
    initial_rate : 3 floats, optional
        Rate relative to the orbit frame, rad/s (default ``sc.initial_rate``):
        three finite numbers.
    n : int
        Output points, ``>= 2``.

    Raises
    ------
    InputError
        Naming the input and its accepted range.
    """
    given_T = duration is not None
    label_T = "duration" if given_T else "[simulation] duration"
    try:
        T = float(sc.duration if duration is None else duration)
    except (TypeError, ValueError):
        raise InputError(f"{label_T} must be a number of seconds, got {duration!r}") from None
    Tmax = MAX_NUTATION_PERIODS * _nutation_period(sc)
    if not (math.isfinite(T) and 0 < T <= Tmax):
        raise InputError(f"{label_T} must be in (0, {Tmax:.4g}] s (at most "
                         f"{MAX_NUTATION_PERIODS} nutation periods of this spacecraft), "
                         f"got {T!r}")
    label_w = "initial_rate" if initial_rate is not None else "[simulation] initial_rate"
    raw = sc.initial_rate if initial_rate is None else initial_rate
    try:
        w = np.asarray(raw, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        w = np.array([])
    if w.size != 3 or not np.all(np.isfinite(w)):
        raise InputError(f"{label_w} must be 3 finite numbers (rad/s about yaw, roll, "
                         f"pitch), got {raw!r}")
    if isinstance(n, bool) or int(n) != n or n < 2:
        raise InputError(f"n (output points) must be an integer >= 2, got {n!r}")
    return T, w, int(n)


def _step_budget(sc, g, w, dt):
    """CVODES steps allowed per output interval ``dt`` (:data:`STEPS_PER_CYCLE`
    per cycle of the fastest of the linearized closed loop's poles and the
    initial rate, at least :data:`MIN_NUM_STEPS`): a run far outside that
    regime is stopped with an error instead of grinding on for minutes."""
    from derive.analysis import interop
    A = interop.closed_loop_matrices(sc, **g, network=True)[0]
    fastest = max(float(np.max(np.abs(np.linalg.eigvals(A)))), float(np.linalg.norm(w)))
    return int(min(max(MIN_NUM_STEPS, STEPS_PER_CYCLE * dt * fastest / (2 * math.pi)), 1e7))


def _segments(n):
    """Number of equal segments of the ``n - 1`` output intervals (<= SEGMENTS)."""
    return max(d for d in range(1, SEGMENTS + 1) if (n - 1) % d == 0)


def _cone_deg(sc, w):
    """Full angle (deg) of the nutation cone an initial rate ``w`` (relative to
    the orbit frame) starts: ``2 atan(|H_t| / |H_z|)`` with ``H = I w_body +
    h e_z`` (inertia (1), ``I13 = -Ixz``); a rough size of the attitude motion."""
    I = np.array([[sc.Ix, 0.0, -sc.Ixz], [0.0, sc.Iy, 0.0], [-sc.Ixz, 0.0, sc.Iz]])
    H = I @ initial_state(sc, w)[3:6] + np.array([0.0, 0.0, sc.h])
    return math.degrees(2.0 * math.atan2(math.hypot(H[0], H[1]), abs(H[2])))


def _inputs_text(w, T, given_w, given_T):
    """``[simulation] initial_rate = (...) rad/s, [simulation] duration = ... s``
    (the option names when they were given as arguments)."""
    lw = "initial_rate" if given_w else "[simulation] initial_rate"
    lT = "duration" if given_T else "[simulation] duration"
    return f"{lw} = ({w[0]:g}, {w[1]:g}, {w[2]:g}) rad/s, {lT} = {T:g} s"


def _stopped(err, sc, T, w, X, tgrid, done, t_end, inputs):
    """NumericalError for a CVODES failure ``err`` after ``done`` good output
    points, in the segment that was to end at ``t_end``; ``inputs`` names them."""
    flag = re.search(r"CV_[A-Z_]+", str(err))
    where = f" between t = {tgrid[done - 1]:.6g} s and {t_end:.6g} s"
    roll = float(np.degrees(np.max(np.abs(X[:done, 1])))) if done else 0.0
    why = (f"; the roll angle had reached {roll:.1f} deg by t = {tgrid[done - 1]:.6g} s: "
           "the Euler angles (7) are singular at 90 deg, so a nutation this large cannot be "
           "simulated" if roll > 45.0 else "")
    if not why:
        why = (f"; the initial rate starts a nutation cone of about {_cone_deg(sc, w):.0f} deg "
               "(2 atan(|H transverse| / |H pitch|)), beyond the small-angle regime")
    work = (" (too many solver steps: far outside the small-angle regime)"
            if flag and flag.group(0) == "CV_TOO_MUCH_WORK" else "")
    return NumericalError(
        f"simulation stopped: CVODES {flag.group(0) if flag else 'failed'}{where} of "
        f"{T:g} s{work} ({inputs}){why}; reduce the initial rate or the duration")


def simulate(sc, design=None, duration=None, n=2001, initial_rate=None, theta_ref=0.0,
             rtol=1e-10, atol=1e-13, progress=None):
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
    progress : callable, optional
        Called with one line of text per segment when the run is longer than
        :data:`LONG_NUTATION_PERIODS` nutation periods.

    Returns
    -------
    Simulation

    Raises
    ------
    InputError
        For inputs out of range (:func:`check_inputs`).
    NumericalError
        When the integration cannot be completed (e.g. the roll angle reaches
        the Euler-angle singularity at 90 deg).
    """
    g = {**sc.gains(), **(design or {})}
    T, w, n = check_inputs(sc, duration, initial_rate, n)
    inputs = _inputs_text(w, T, initial_rate is not None, duration is not None)
    tgrid = np.linspace(0.0, T, n)
    f, hfun = _closed_loop()
    nseg = _segments(n)
    m = (n - 1) // nseg                            # output intervals per segment
    Tseg = T / nseg
    budget = _step_budget(sc, g, w, Tseg / m)
    key = ("F", Tseg, m, rtol, atol, budget)
    if key not in _CACHE:                          # autonomous: one integrator per segment
        grid = np.linspace(0.0, Tseg, m + 1)[1:]
        _CACHE[key] = ca.integrator("closed_loop", "cvodes", f, 0.0, grid,
                                    {"abstol": atol, "reltol": rtol,
                                     "max_num_steps": budget,
                                     "disable_internal_warnings": True})
    F = _CACHE[key]
    real = laws.realisation("combined", **{n: g[n] for n in laws.GAIN_NAMES})
    x0 = np.concatenate([initial_state(sc, w), np.zeros(real.states)])
    par = np.concatenate([sc.p, real.pack(), [theta_ref]])
    X = np.empty((n, x0.size))
    X[0] = x0
    long_run = progress is not None and T > LONG_NUTATION_PERIODS * _nutation_period(sc)
    t0 = time.perf_counter()
    for i in range(nseg):
        try:
            seg = np.asarray(F(x0=X[i * m], p=par)["xf"]).T
        except RuntimeError as e:
            raise _stopped(e, sc, T, w, X, tgrid, i * m + 1, tgrid[(i + 1) * m],
                           inputs) from None
        X[i * m + 1:(i + 1) * m + 1] = seg
        if long_run:
            progress(f"simulation {100 * (i + 1) // nseg:3d} %  (t = {tgrid[(i + 1) * m]:.4g} "
                     f"of {T:.4g} s, {time.perf_counter() - t0:.1f} s)")
    out = np.nonzero(np.abs(X[:, 1]) > math.radians(ROLL_LIMIT_DEG))[0]
    if out.size:
        raise NumericalError(
            f"simulation left its domain: the roll angle reached {ROLL_LIMIT_DEG:g} deg at "
            f"t = {tgrid[out[0]]:.6g} s ({inputs}); the Euler angles (7) are singular at 90 deg, "
            "so a nutation this large cannot be simulated: reduce the initial rate")
    if not np.all(np.isfinite(X)):
        raise NumericalError(f"simulation produced non-finite states ({inputs})")
    hd = np.asarray(hfun.map(X.shape[0])(X.T, par)).ravel()
    return Simulation(t=tgrid, x=X[:, :8], xc=X[:, 8:], h_dot=hd)


def simulate_linear(sc, design=None, duration=None, n=2001, initial_rate=None,
                    theta_ref=0.0):
    """The same law on the linear model ``z' = A z + B u + c`` (8)-(10).

    Returns ``(t, z)`` with ``z = [psi, phi, theta, psi', phi', theta']``;
    the initial ``z`` follows from (7) at zero attitude.
    """
    from scipy.integrate import solve_ivp
    from derive.analysis import interop
    g = {**sc.gains(), **(design or {})}
    A, B, c = (np.asarray(a) for a in cm.linear_model(sc.p, sc.h, sc.eta))
    T, w, n = check_inputs(sc, duration, initial_rate, n)
    t = np.linspace(0.0, T, n)
    real = laws.realisation("combined", **{x: g[x] for x in laws.GAIN_NAMES})
    Acl, bref, _ = laws.close_loop(A, B[:, 0], real, interop.Z_ANGLES, interop.Z_RATES)
    off = np.concatenate([np.ravel(c), np.zeros(real.states)]) + bref * theta_ref

    def rhs(_, y):
        return Acl @ y + off

    y0 = np.concatenate([[0, 0, 0], w, np.zeros(real.states)])
    sol = solve_ivp(rhs, (0, T), y0, t_eval=t, rtol=1e-10, atol=1e-14, method="DOP853")
    if not sol.success:
        raise NumericalError(f"linear simulation stopped: {sol.message} ("
                             f"{_inputs_text(w, T, initial_rate is not None, duration is not None)})")
    return sol.t, sol.y[:6].T
