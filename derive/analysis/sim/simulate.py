"""Nonlinear simulation of the closed loops (Figs. 6, 7 and the tuned design).

The plant is the generated ``dynamics(p, x, u)`` (exact kinematics and
Euler's equation (3)-(6)), or ``dynamics_full(pf, x, u)`` for a general
spacecraft (gravity gradient, products ``Ixy, Iyz``); the external torque
``u[2:5]`` is the configured environment's ``T_body(t, q)``
(:mod:`derive.analysis.plant.environment`: a constant body torque and an
inertially fixed one, beyond the paper). Two laws can fly (:data:`LAWS`):

* ``"continuous"`` -- the paper's ideal law

      h_dot = (KP + KD s) e + G_nut(s) phi,   e = theta + k phi - theta_ref    (25)-(27), (32), (38)

  in the one state-space realisation of :mod:`derive.model.laws`
  (``h_dot = D0 y + D1 y' + C x_c``, ``x_c' = A x_c + B y``, ``y = (theta,
  phi, theta_ref)``), the rates ``y'`` exact (the angle rates are the first
  outputs of ``dynamics``, which do not depend on ``u``). The closed loop is
  one CasADi SX expression integrated with CVODES.
* ``"sampled"`` -- the flight law as emitted: ``controller_coefficients``
  once and ``controller_step`` every ``dt`` (the CasADi twins of
  ``bm_ctrl_init``/``bm_ctrl_step``: Tustin sections of the same law with the
  derivative filter ``tau_d``, the network prewarped at ``omega_pw``), its
  command held over the sample (zero-order hold) while CVODES integrates
  ``dynamics`` (:func:`simulate_sampled`). :func:`check_sampled` compares the
  nutation decay it gives with the continuous law's prediction (``tune``
  reports it as ``sampled_law``).

Both fly the wheel-tilt loop too (beyond the paper) when the design has tilt
gains (``ktp``, ``ktd`` of :class:`~derive.analysis.plant.types.Design`): the
continuous law commands ``eta_dot = K_tp phi + K_td phi'`` (the ideal
:func:`derive.model.laws.tilt_section`, :func:`derive.model.laws.tilt_realisation`),
the sampled law the emitted ``controller_tilt_step`` (pivot rate clipped to
``etadot_max``, held over the sample). The pivot has a hard stop at
``|eta - eta_nominal| = eta_max`` (``sc.eta_max``): a command pushing past it
gives ``eta_dot = 0``; :class:`Simulation` reports whether and how long the
stop was hit (:class:`PivotStop`). Zero tilt gains fly exactly the loop without it.

The actuator limits of the file (:class:`~derive.analysis.plant.types.ControllerSettings`,
:class:`~derive.analysis.plant.types.WheelLimits`): the sampled law clips its
command at ``hdot_max`` (``[controller] hdot_max``, default ``BM_TORQUE_MAX``)
as ``bm_ctrl_step`` does; the continuous law clips its command at
``hdot_max`` only when the file gives it. The wheel momentum ``h = x[6]`` is
held in ``[h_min, h_max]`` (``[wheel] h_min, h_max``, default none): a command
pushing past a limit gives a wheel rate 0 there (:func:`wheel_rate`; the body
then receives no pitch torque from the wheel). :class:`Simulation` reports
both: ``saturation`` (:class:`Saturation`, the command at ``+-hdot_max``)
and ``wheel_stop`` (:class:`WheelStop`, the momentum at a limit). Without
these settings the closed loops are the expressions without the limits.

:func:`simulate_linear` runs the continuous law on the linear model (8)-(10)
(``generated.casadi_model.linear_model``, secular term included). All use the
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

from derive.analysis.plant import environment
from derive.analysis.plant import types
from derive.errors import InputError, NumericalError
from derive.model import laws, validity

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
#: The laws :func:`simulate` flies: the paper's ideal continuous law, or the
#: emitted sampled flight law (``controller_step``) with zero-order hold.
LAWS = ("continuous", "sampled")
#: Default sample period of the sampled law, as a fraction of the loop's
#: shortest period (:func:`default_dt`).
DT_PER_PERIOD = 1.0 / 20.0
#: Most samples of one sampled-law simulation.
MAX_SAMPLES = 2_000_000
#: The simulation's domain: the roll angle within this many degrees of 0. The
#: Euler angles (7) are singular at 90 deg; a run that gets there is stopped.
ROLL_LIMIT_DEG = 89.0


@dataclass(frozen=True)
class PivotStop:
    """The pivot's hard stop in a run (the tilt loop, beyond the paper):
    ``hit`` when ``|eta - eta_nominal|`` reached ``eta_max`` at an output
    point, ``first`` the first such time (s, None when never), ``duration``
    the time spent there (s, counted over the output intervals)."""
    eta_max: float
    hit: bool = False
    first: float = None
    duration: float = 0.0


@dataclass(frozen=True)
class WheelStop:
    """The wheel's momentum limits in a run: ``hit`` when ``h`` reached
    ``h_min`` or ``h_max`` (None: no limit) at an output point, ``first``
    the first such time (s), ``duration`` the time spent there (s)."""
    h_min: float = None
    h_max: float = None
    hit: bool = False
    first: float = None
    duration: float = 0.0


@dataclass(frozen=True)
class Saturation:
    """The wheel torque command at its limit ``+-hdot_max`` in a run (None:
    no limit): ``hit``, the ``first`` time (s) and the ``duration`` (s)."""
    hdot_max: float = None
    hit: bool = False
    first: float = None
    duration: float = 0.0


@dataclass
class Simulation:
    """Time ``t`` (N,) s; state ``x`` (N, 8) in the order of
    ``generated.casadi_model.X_NAMES`` (the pivot angle ``eta(t)`` is
    ``x[:, 7]``); the law's state ``xc``: (N, 2) network
    states of the continuous law, (N, 3) filter memory ``CTRL_MEM_NAMES`` of
    the sampled one (N, 4, ``CTRL_TILT_MEM_NAMES``, with the tilt loop); wheel
    torque command ``h_dot`` (N,), held over each sample of the sampled law;
    the pivot rate command ``eta_dot`` (N,, zeros without the tilt loop; the
    applied rate is 0 while it pushes against the stop) and the stop's
    report ``pivot_stop`` (:class:`PivotStop`). ``law`` is the law that flew
    (:data:`LAWS`), ``dt`` its sample period (None for the continuous law);
    ``saturation`` (:class:`Saturation`) and ``wheel_stop``
    (:class:`WheelStop`) report the wheel's limits."""
    t: np.ndarray
    x: np.ndarray
    xc: np.ndarray
    h_dot: np.ndarray
    law: str = "continuous"
    dt: float = None
    eta_dot: np.ndarray = None
    pivot_stop: PivotStop = None
    saturation: Saturation = None
    wheel_stop: WheelStop = None

    @property
    def law_label(self):
        """``"continuous law"`` or ``"sampled law, dt = 0.5 s"``: which law flew."""
        return "continuous law" if self.dt is None else f"sampled law, dt = {self.dt:.4g} s"

    @property
    def hdot_peak(self):
        """The largest ``|h_dot|`` commanded over the run."""
        return float(np.max(np.abs(self.h_dot)))

    @property
    def hdot_max(self):
        """The limit the command was clipped to (None: no limit)."""
        return None if self.saturation is None else self.saturation.hdot_max

    @property
    def saturated(self):
        """True when the command reached its limit ``hdot_max`` (the sampled
        step clips to it); None when the run had no limit."""
        if self.hdot_max is None:
            return None
        return bool(self.saturation.hit)

    @property
    def angles(self):
        """``(N, 3)``: yaw psi, roll phi, pitch theta (rad)."""
        return self.x[:, :3]


def _law_size():
    """``(states, packed length)`` of the combined law's realisation
    (:func:`derive.model.laws.realisation`)."""
    real = laws.realisation("combined", kp=1.0, kd=1.0, k=1.0, knut=1.0, tau1=1.0, tau2=2.0)
    return real.states, real.pack().size


#: Parameters the tilt loop appends to the closed loop's:
#: ``[D0 (3), D1 (3), eta_nominal, eta_max]`` (:func:`_closed_loop`).
TILT_PARAMETERS = 2 * len(laws.INPUTS) + 2


def pivot_rate(cmd, eta, eta_nominal, eta_max, if_else=None):
    """The applied pivot rate under the hard stop: ``cmd``, or 0 while
    ``|eta - eta_nominal| >= eta_max`` and ``cmd`` pushes further out.
    Works on CasADi symbols (``if_else=ca.if_else``) and on numbers."""
    dev = eta - eta_nominal
    if if_else is None:
        return 0.0 if ((dev >= eta_max and cmd > 0) or (dev <= -eta_max and cmd < 0)) else cmd
    blocked = ca.logic_or(ca.logic_and(dev >= eta_max, cmd > 0),
                          ca.logic_and(dev <= -eta_max, cmd < 0))
    return if_else(blocked, 0, cmd)


def wheel_rate(cmd, h, h_min, h_max, if_else=None):
    """The applied wheel rate under the momentum limits: ``cmd``, or 0 while
    ``h >= h_max`` and ``cmd > 0`` or ``h <= h_min`` and ``cmd < 0``. Works on
    CasADi symbols (``if_else=ca.if_else``) and on numbers."""
    if if_else is None:
        return 0.0 if ((h >= h_max and cmd > 0) or (h <= h_min and cmd < 0)) else cmd
    blocked = ca.logic_or(ca.logic_and(h >= h_max, cmd > 0), ca.logic_and(h <= h_min, cmd < 0))
    return if_else(blocked, 0, cmd)


def actuator_limits(sc):
    """``[hdot_max, h_min, h_max]`` of the continuous law (``+-inf`` for a
    limit not given), or None when the file gives none of them (the loop
    without limits)."""
    hmax, lo, hi = (getattr(sc, n, None) for n in ("hdot_max", "h_min", "h_max"))
    if hmax is None and lo is None and hi is None:
        return None
    inf = math.inf
    return [inf if hmax is None else hmax, -inf if lo is None else lo, inf if hi is None else hi]


def _time_at(t, at):
    """``(hit, first, duration)`` of the output points flagged ``at``: the
    first such time and the sum of the output intervals starting at one."""
    if not np.any(at):
        return False, None, 0.0
    steps = np.diff(np.asarray(t, float))
    return True, float(t[np.argmax(at)]), float(np.sum(steps[at[:-1]]))


def limit_reports(sc, t, h, hdot, hdot_max):
    """``(Saturation, WheelStop)`` of a run: the command ``hdot`` at
    ``+-hdot_max`` (within :data:`STOP_TOL`; None: no limit) and the momentum
    ``h`` within :data:`STOP_TOL` of its span to ``h_min`` or ``h_max``."""
    hdot = np.asarray(hdot, float)
    sat = (Saturation() if hdot_max is None else
           Saturation(hdot_max, *_time_at(t, np.abs(hdot) >= hdot_max * (1.0 - STOP_TOL))))
    lo, hi = getattr(sc, "h_min", None), getattr(sc, "h_max", None)
    h = np.asarray(h, float)
    at = np.zeros(h.shape, bool)
    if lo is not None:
        at |= h <= lo + STOP_TOL * (sc.h - lo)
    if hi is not None:
        at |= h >= hi - STOP_TOL * (hi - sc.h)
    return sat, WheelStop(lo, hi, *_time_at(t, at))


def _plant(general):
    """``(dynamics function, parameter count)``: the generated ``dynamics_full``
    (``pf``, 8 values) for a general plant (gravity gradient, products
    ``Ixy``, ``Iyz``), else the paper's ``dynamics`` (``p``, 5 values)."""
    return (cm.dynamics_full, 8) if general else (cm.dynamics, 5)


def _plant_params(sc):
    """The parameter vector of :func:`_plant` for ``sc``: ``pf`` or ``p``."""
    return np.asarray(sc.pf if sc.general else sc.p, float)


def _torque(forced, t, q, env):
    """The external torque ``u[2:5]`` of the integrators: the environment's
    ``T_body(t, q)`` when ``forced`` (a torque is configured), else zeros
    (then the expression is the one of the runs without an environment,
    bit for bit)."""
    return environment.body_torque_expr(t, q, env) if forced else ca.DM.zeros(3)


def _closed_loop(tilt=False, general=False, forced=False, limits=False):
    """CasADi closed-loop RHS of the ideal continuous law: state
    ``[x (8), x_c]``, parameters ``[p (5) or pf (8), realisation (packed),
    theta_ref]`` (with ``tilt``, :data:`TILT_PARAMETERS` more: the tilt law's
    gains and the stop), then ``[env (7), t_0]``; time ``t`` since ``t_0``.

    The law is the one realisation of :mod:`derive.model.laws`
    (``h_dot = D0 y + D1 y' + C x_c``, ``x_c' = A x_c + B y``,
    ``y = (theta, phi, theta_ref)``), its entries parameters of the one
    integrator; the rates ``y'`` are the exact angle rates of ``dynamics``.
    The tilt loop (beyond the paper) adds ``eta_dot = D0_t y + D1_t y'``
    (:func:`derive.model.laws.tilt_realisation`) under the stop
    (:func:`pivot_rate`). With ``limits``, three parameters more after
    those, ``hdot_max, h_min, h_max`` (:func:`actuator_limits`): the command
    clipped at ``+-hdot_max``, the wheel rate under :func:`wheel_rate`.
    The external torque ``u[2:5]`` is the
    environment's ``T_body(t_0 + t, q)`` (:mod:`derive.analysis.plant.environment`;
    ``env`` its :data:`~derive.analysis.plant.environment.ENV_NAMES`); the plant is
    ``dynamics_full`` when ``general`` (:func:`_plant`); without ``forced``
    the torque is zero (:func:`_torque`). Returns ``(ode dict, Function
    (state, par) -> (h_dot, eta_dot command))``."""
    key = ("f", bool(tilt), bool(general), bool(forced), bool(limits))
    if key in _CACHE:
        return _CACHE[key]
    dyn, n_p = _plant(general)
    nc, npk = _law_size()
    x = ca.SX.sym("x", 8)
    xc = ca.SX.sym("xc", nc)
    p = ca.SX.sym("p", n_p)
    g = ca.SX.sym("g", npk)
    ref = ca.SX.sym("theta_ref")
    env = ca.SX.sym("env", len(environment.ENV_NAMES))
    t0 = ca.SX.sym("t0")
    t = ca.SX.sym("t")
    D0, D1, Af, Bf, Cc = laws.unpack(g, nc)
    Ac = ca.reshape(Af, nc, nc).T                 # row-major packing
    Bc = ca.reshape(Bf, len(laws.INPUTS), nc).T
    rates = dyn(p, x, ca.DM.zeros(5))             # angle rates do not depend on u
    y = ca.vertcat(x[2], x[1], ref)
    yd = ca.vertcat(rates[2], rates[1], 0)
    hdot = ca.dot(D0, y) + ca.dot(D1, yd) + ca.dot(Cc, xc)
    extra, edot, applied = [], ca.SX(0), 0
    if tilt:
        tp = ca.SX.sym("tilt", TILT_PARAMETERS)
        n_in = len(laws.INPUTS)
        edot = ca.dot(tp[:n_in], y) + ca.dot(tp[n_in:2 * n_in], yd)
        applied = pivot_rate(edot, x[7], tp[2 * n_in], tp[2 * n_in + 1], ca.if_else)
        extra = [tp]
    wheel = hdot
    if limits:
        lim = ca.SX.sym("limits", 3)                # hdot_max, h_min, h_max
        hdot = ca.fmin(ca.fmax(hdot, -lim[0]), lim[0])
        wheel = wheel_rate(hdot, x[6], lim[1], lim[2], ca.if_else)
        extra.append(lim)
    u = ca.vertcat(wheel, applied, _torque(forced, t0 + t, x[0:3], env))
    xdot = dyn(p, x, u)
    xcdot = ca.mtimes(Ac, xc) + ca.mtimes(Bc, y)
    # Outside the domain |phi| <= ROLL_LIMIT_DEG time is slowed down (the factor is 1
    # inside it), so a run that heads for the singularity cos(phi) = 0 of (7)
    # stalls there cheaply instead of grinding; simulate() then reports it.
    c_min = math.cos(math.radians(ROLL_LIMIT_DEG))
    slow = ca.fmin(1.0, (ca.cos(x[1]) / c_min) ** 2)
    par = ca.vertcat(p, g, ref, *extra, env, t0)
    f = {"x": ca.vertcat(x, xc), "p": par, "ode": slow * ca.vertcat(xdot, xcdot)}
    if forced:
        f["t"] = t
    hfun = ca.Function("hdot", [ca.vertcat(x, xc), par], [hdot, edot])
    _CACHE[key] = (f, hfun)
    return _CACHE[key]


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


def _nutation_frequency(sc):
    from derive.analysis.loops import modes
    return modes.nutation_frequency(sc)


def _nutation_period(sc):
    return 2.0 * math.pi / _nutation_frequency(sc)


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
    from derive.analysis.loops import interop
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
    forced = environment.configured(sc.plant)
    if not why and forced:
        why = f"; {_why(sc)}"
    elif not why:
        why = (f"; the initial rate starts a nutation cone of about {_cone_deg(sc, w):.0f} deg "
               "(2 atan(|H transverse| / |H pitch|)), beyond the small-angle regime")
    work = (" (too many solver steps: far outside the small-angle regime)"
            if flag and flag.group(0) == "CV_TOO_MUCH_WORK" else "")
    return NumericalError(
        f"simulation stopped: CVODES {flag.group(0) if flag else 'failed'}{where} of "
        f"{T:g} s{work} ({inputs}){why}; reduce the "
        f"{'torque' if forced else 'initial rate'} or the duration")


def simulate(sc, design=None, duration=None, n=2001, initial_rate=None, theta_ref=0.0,
             rtol=1e-10, atol=1e-13, progress=None, law="continuous", initial=None,
             **sampling):
    """Integrate the nonlinear closed loop: ``law="continuous"`` flies the
    paper's ideal law (the realisation of :mod:`derive.model.laws`),
    ``law="sampled"`` the emitted flight law (:func:`simulate_sampled`;
    ``sampling``: its ``dt, tau_d, omega_pw, hdot_max``). The continuous
    law's command is clipped at ``+-hdot_max`` when the file gives
    ``[controller] hdot_max``, and the wheel momentum held in ``[wheel]
    h_min, h_max`` (:func:`actuator_limits`, :func:`wheel_rate`).

    The plant is ``dynamics_full`` when ``sc`` is general (gravity gradient,
    products ``Ixy, Iyz``), else the paper's ``dynamics``; the external
    torque is the configured environment's ``T_body(t, q)``
    (:func:`derive.analysis.plant.environment.body_torque`).

    Parameters
    ----------
    sc : Spacecraft
        Plant and default design.
    design : dict or Design, optional
        Any of ``kp, kd, k, knut, tau1, tau2`` (and the tilt gains ``ktp,
        ktd``) overriding ``sc``'s.
    duration : float, optional
        Seconds (default ``sc.duration``); ``n`` output points.
    initial_rate : 3 floats, optional
        Initial body rate relative to the orbit frame (default ``sc.initial_rate``).
    theta_ref : float
        Pitch reference (32), rad.
    progress : callable, optional
        Called with one line of text per segment when the run is longer than
        :data:`LONG_NUTATION_PERIODS` nutation periods.
    initial : sequence, optional
        The whole initial state ``[x (8), x_c]`` (the law's states last),
        e.g. a trim (:func:`derive.analysis.loops.trim.trim`); replaces
        ``initial_rate``'s start at the orbit frame.

    Returns
    -------
    Simulation

    Raises
    ------
    InputError
        For inputs out of range (:func:`check_inputs`), or an ``initial``
        state of the wrong size or not finite.
    NumericalError
        When the integration cannot be completed (e.g. the roll angle reaches
        the Euler-angle singularity at 90 deg).
    """
    if law not in LAWS:
        raise InputError(f"law must be one of {', '.join(LAWS)}, got {law!r}")
    if law == "sampled":
        return simulate_sampled(sc, design, duration, initial_rate, theta_ref, rtol, atol,
                                **sampling)
    if sampling:
        raise InputError(f"{', '.join(sorted(sampling))}: only for law='sampled'")
    g = {n: v for n, v in {**sc.gains(), **(design or {})}.items()
         if n not in types.TILT_COLUMNS}
    tilt = tilt_gains(sc, design)
    T, w, n = check_inputs(sc, duration, initial_rate, n)
    inputs = _inputs_text(w, T, initial_rate is not None, duration is not None)
    tgrid = np.linspace(0.0, T, n)
    lim = actuator_limits(sc)
    _, hfun = _closed_loop(tilt is not None, sc.general, environment.configured(sc.plant),
                           lim is not None)
    F, nseg, m = _segment_integrator(sc, g, w, T, n, rtol, atol, tilt is not None,
                                     lim is not None)
    real = laws.realisation("combined", **{n: g[n] for n in laws.GAIN_NAMES})
    x0 = _initial(sc, w, real.states, initial)
    par = np.concatenate([_plant_params(sc), real.pack(), [theta_ref]] + (
        [] if tilt is None else [*laws.tilt_realisation(tilt["ktp"], tilt["ktd"]).over_inputs(),
                                 [sc.eta, sc.eta_max]])
        + ([] if lim is None else [lim]) + [environment.env_vector(sc.plant), [0.0]])
    long_run = progress is not None and T > LONG_NUTATION_PERIODS * _nutation_period(sc)
    X = _run_segments(F, x0, par, tgrid, nseg, m,
                      progress if long_run else None,
                      lambda e, X, done, t_end: _stopped(e, sc, T, w, X, tgrid, done, t_end,
                                                         inputs))
    _check_domain(X, tgrid, inputs, _why(sc))
    hd, ed = (np.asarray(v).ravel() for v in hfun.map(X.shape[0])(X.T, par))
    sat, stop = limit_reports(sc, tgrid, X[:, 6], hd, None if lim is None else
                              (None if math.isinf(lim[0]) else lim[0]))
    return Simulation(t=tgrid, x=X[:, :8], xc=X[:, 8:], h_dot=hd, eta_dot=ed,
                      pivot_stop=pivot_stop(tgrid, X[:, 7], sc.eta, sc.eta_max),
                      saturation=sat, wheel_stop=stop)


def tilt_gains(sc, design=None):
    """The tilt gains ``{"ktp", "ktd"}`` of ``design`` (a :class:`Design`, or
    a mapping that may hold them) over ``sc``'s, or None when both are 0
    (the loop off: the combined law alone flies)."""
    if isinstance(design, types.Design):
        out = design.tilt_gains()
    else:
        out = {n: float((design or {}).get(n, getattr(sc.design, n)))
               for n in types.TILT_COLUMNS}
    return out if any(v != 0 for v in out.values()) else None


#: A pivot angle within this fraction of ``eta_max`` of the stop counts as at it.
STOP_TOL = 1e-6


def pivot_stop(t, eta, eta_nominal, eta_max):
    """The :class:`PivotStop` of a run: output points with ``|eta -
    eta_nominal| >= eta_max (1 - STOP_TOL)``; the time there is the sum of
    the output intervals that start at such a point."""
    at = np.abs(np.asarray(eta, float) - eta_nominal) >= eta_max * (1.0 - STOP_TOL)
    return PivotStop(float(eta_max), *_time_at(t, at))


def _initial(sc, w, states, initial):
    """The initial state ``[x (8), x_c]``: ``initial`` when given (checked),
    else the orbit frame with relative rate ``w`` and the law at rest."""
    if initial is None:
        return np.concatenate([initial_state(sc, w), np.zeros(states)])
    x0 = np.asarray(initial, float).ravel()
    if x0.size != 8 + states or not np.all(np.isfinite(x0)):
        raise InputError(f"initial must be {8 + states} finite numbers (x (8), then the "
                         f"law's {states} states), got {list(x0)}")
    return x0


def _why(sc):
    """What to change when a run leaves its domain: the initial rate, or the
    environment's torque when one is configured."""
    if environment.configured(sc.plant):
        return ("the configured environmental torque drives the attitude there (see "
                "analyze's pointing section)")
    return "reduce the initial rate"


def _run_segments(F, x0, par, tgrid, nseg, m, progress, stopped):
    """States at ``tgrid`` from ``nseg`` calls of the segment integrator
    ``F`` (``m`` output intervals each; the last entry of ``par`` is set to
    each segment's start time, the environment's clock); ``progress`` (or
    None) gets a line per segment; a CVODES failure raises
    ``stopped(err, X, done, t_end)``."""
    n, T = len(tgrid), tgrid[-1]
    X = np.empty((n, x0.size))
    X[0] = x0
    par = np.array(par, float)
    t0 = time.perf_counter()
    for i in range(nseg):
        par[-1] = tgrid[i * m]
        try:
            seg = np.asarray(F(x0=X[i * m], p=par)["xf"]).T
        except RuntimeError as e:
            raise stopped(e, X, i * m + 1, tgrid[(i + 1) * m]) from None
        X[i * m + 1:(i + 1) * m + 1] = seg
        if progress is not None:
            progress(f"simulation {100 * (i + 1) // nseg:3d} %  (t = {tgrid[(i + 1) * m]:.4g} "
                     f"of {T:.4g} s, {time.perf_counter() - t0:.1f} s)")
    return X


def _segment_integrator(sc, g, w, T, n, rtol, atol, tilt=False, limits=False):
    """``(F, segments, intervals per segment)``: the CVODES integrator of the
    continuous closed loop (with ``tilt``, the tilt loop's) over one of the
    equal segments of ``[0, T]`` (cached; the start time is a parameter), with
    the step budget of :func:`_step_budget`."""
    forced = environment.configured(sc.plant)
    f, _ = _closed_loop(tilt, sc.general, forced, limits)
    nseg = _segments(n)
    m = (n - 1) // nseg                            # output intervals per segment
    Tseg = T / nseg
    budget = _step_budget(sc, g, w, Tseg / m)
    key = ("F", sc.general, forced, Tseg, m, rtol, atol, budget) + (("tilt",) if tilt else ()) \
        + (("limits",) if limits else ())
    if key not in _CACHE:
        grid = np.linspace(0.0, Tseg, m + 1)[1:]
        _CACHE[key] = ca.integrator("closed_loop", "cvodes", f, 0.0, grid,
                                    {"abstol": atol, "reltol": rtol,
                                     "max_num_steps": budget,
                                     "disable_internal_warnings": True})
    return _CACHE[key], nseg, m


def _check_domain(X, tgrid, inputs, why="reduce the initial rate"):
    """NumericalError when the run left ``|phi| <= ROLL_LIMIT_DEG`` or is not
    finite; ``why`` says what drove it there."""
    out = np.nonzero(np.abs(X[:, 1]) > math.radians(ROLL_LIMIT_DEG))[0]
    if out.size:
        raise NumericalError(
            f"simulation left its domain: the roll angle reached {ROLL_LIMIT_DEG:g} deg at "
            f"t = {tgrid[out[0]]:.6g} s ({inputs}); the Euler angles (7) are singular at 90 deg, "
            f"so a motion this large cannot be simulated: {why}")
    if not np.all(np.isfinite(X)):
        raise NumericalError(f"simulation produced non-finite states ({inputs})")


# --------------------------------------------------------------------------
# The sampled law: the emitted controller_step in the loop, zero-order hold
# --------------------------------------------------------------------------

def default_dt(sc, design=None):
    """Default sample period of the sampled law: :data:`DT_PER_PERIOD` (1/20)
    of the shortest period of the loop, ``2 pi / max(omega_nut, |s|_max)``
    with ``omega_nut`` the open-loop nutation frequency
    (:func:`derive.analysis.loops.modes.nutation_frequency`) and ``|s|_max`` the
    largest closed-loop pole of the continuous combined law (the generated
    ``charpoly_combined``): 1/20 of the nutation period unless a faster
    closed-loop mode (the pitch loop's) sets it."""
    fastest = max(_nutation_frequency(sc), _fastest(sc, design))
    return DT_PER_PERIOD * 2.0 * math.pi / fastest


def _fastest(sc, design=None):
    """Largest ``|s|`` of the continuous combined law's closed-loop poles
    (roots of the generated ``charpoly_combined``)."""
    from derive.analysis.loops import loops
    from derive.analysis.loops import locus
    g = {**sc.gains(), **(design or {})}
    roots = locus.batch_roots(loops.combined(sc.p, sc.h, sc.eta,
                                             *[g[n] for n in laws.GAIN_NAMES]))[0]
    return float(np.max(np.abs(roots)))


def sampling_parameters(sc, design=None, dt=None, tau_d=None, omega_pw=None, hdot_max=None):
    """The flight controller's parameters ``CTRL_PARAM_NAMES`` for a design.

    An argument given replaces the file's ``[controller]`` value
    (:class:`~derive.analysis.plant.types.ControllerSettings`), which
    replaces the default. Defaults: ``dt`` from :func:`default_dt`; ``tau_d = dt / 2``, the
    derivative filter whose Tustin form is the backward difference
    ``KD (e[n] - e[n-1]) / dt`` (its pole at ``z = 0``); ``omega_pw`` the
    open-loop nutation frequency (the network prewarped where it acts);
    ``hdot_max`` the largest accepted, ``BM_TORQUE_MAX`` (no saturation in a
    small-angle run).

    Raises
    ------
    InputError
        For parameters the flight code rejects (the ``controller`` rules of
        :mod:`derive.model.validity`, the same table as ``bm_ctrl_init``'s).
    """
    g = {**sc.gains(), **(design or {})}
    dt, tau_d, omega_pw, hdot_max = (getattr(sc, n, None) if v is None else v for n, v in (
        ("dt", dt), ("tau_d", tau_d), ("omega_pw", omega_pw), ("hdot_max", hdot_max)))
    dt = default_dt(sc, design) if dt is None else dt
    dt = validity.check({"dt": dt}, ("controller",), where="sampled law")["dt"]
    prm = {"kp": g["kp"], "kd": g["kd"], "k": g["k"], "knut": g["knut"], "tau1": g["tau1"],
           "tau2": g["tau2"], "dt": dt,
           "tau_d": 0.5 * float(dt) if tau_d is None else tau_d,
           "hdot_max": validity.constant("BM_TORQUE_MAX").value if hdot_max is None
           else hdot_max,
           "omega_pw": _nutation_frequency(sc) if omega_pw is None else omega_pw}
    vals = validity.check(prm, ("controller",), where="sampled law")
    return [vals[n] for n in cm.CTRL_PARAM_NAMES]


def _zoh_step(dt, rtol, atol, tilt=False, general=False, forced=False, wheel=False):
    """CasADi ``(x, mem, p, coef, theta_ref, hdot_max, env, t_0) -> (x', mem',
    hdot)``: one sample of the emitted ``controller_step`` on the measured
    ``theta, phi`` (Euler angles (7) of the state), its command held over
    ``dt`` while CVODES integrates ``dynamics`` (``dynamics_full`` when
    ``general``, ``p`` then ``pf``: :func:`_plant`) under the environment's
    ``T_body(t_0 + t, q)`` (zero without ``forced``: :func:`_torque`). With
    ``tilt`` (beyond the paper):
    ``controller_tilt_step``, inputs ``etadot_max, eta_nominal, eta_max``
    before ``env`` and the pivot command an output after ``hdot``, held too
    and applied under the stop (:func:`pivot_rate`) during the integration.
    With ``wheel``, an input ``[h_min, h_max]`` before ``env``: the held
    command applied under the momentum limits (:func:`wheel_rate`)."""
    key = ("zoh", dt, rtol, atol, general, forced, wheel) + (("tilt",) if tilt else ())
    if key in _CACHE:
        return _CACHE[key]
    dyn, n_p = _plant(general)
    n_env = len(environment.ENV_NAMES)
    x = ca.SX.sym("x", 8)
    p = ca.SX.sym("p", n_p)
    u = ca.SX.sym("u")
    stop = ca.SX.sym("stop", 3 if tilt else 0)      # eta_dot command, eta_nominal, eta_max
    env = ca.SX.sym("env", n_env)
    t0 = ca.SX.sym("t0")
    t = ca.SX.sym("t")
    e = pivot_rate(stop[0], x[7], stop[1], stop[2], ca.if_else) if tilt else 0
    hl = ca.SX.sym("h_limits", 2 if wheel else 0)
    uw = wheel_rate(u, x[6], hl[0], hl[1], ca.if_else) if wheel else u
    ode = dyn(p, x, ca.vertcat(uw, e, _torque(forced, t0 + t, x[0:3], env)))
    dae = {"x": x, "p": ca.vertcat(p, u, stop, hl, env, t0), "ode": ode}
    if forced:
        dae["t"] = t
    plant = ca.integrator("plant_zoh", "cvodes", dae,
                          0.0, float(dt), {"abstol": atol, "reltol": rtol,
                                           "disable_internal_warnings": True})
    names = (cm.CTRL_TILT_COEF_NAMES, cm.CTRL_TILT_MEM_NAMES) if tilt else (
        cm.CTRL_COEF_NAMES, cm.CTRL_MEM_NAMES)
    X = ca.MX.sym("x", 8)
    M = ca.MX.sym("mem", len(names[1]))
    P = ca.MX.sym("p", n_p)
    C = ca.MX.sym("coef", len(names[0]))
    ref = ca.MX.sym("theta_ref")
    hmax = ca.MX.sym("hdot_max")
    E = ca.MX.sym("env", n_env)
    T0 = ca.MX.sym("t0")
    HL = ca.MX.sym("h_limits", 2 if wheel else 0)
    wl = [HL] if wheel else []
    if not tilt:
        hd, mem = cm.controller_step(C, M, X[2], X[1], ref, hmax)
        xn = plant(x0=X, p=ca.vertcat(P, hd, HL, E, T0))["xf"]
        _CACHE[key] = ca.Function("zoh_step", [X, M, P, C, ref, hmax, *wl, E, T0],
                                  [xn, mem, hd])
        return _CACHE[key]
    lim = ca.MX.sym("limits", 3)                    # etadot_max, eta_nominal, eta_max
    hd, ed, mem = cm.controller_tilt_step(C, M, X[2], X[1], ref, hmax, lim[0])
    xn = plant(x0=X, p=ca.vertcat(P, hd, ed, lim[1], lim[2], HL, E, T0))["xf"]
    _CACHE[key] = ca.Function("zoh_step_tilt", [X, M, P, C, ref, hmax, lim, *wl, E, T0],
                              [xn, mem, hd, ed])
    return _CACHE[key]


def simulate_sampled(sc, design=None, duration=None, initial_rate=None, theta_ref=0.0,
                     rtol=1e-10, atol=1e-13, dt=None, tau_d=None, omega_pw=None,
                     hdot_max=None, etadot_max=None):
    """Fly the emitted sampled law: ``controller_coefficients`` once, then
    ``controller_step`` (the CasADi twins of ``bm_ctrl_init`` / ``bm_ctrl_step``)
    every ``dt`` on the measured pitch and roll, the command held (zero-order
    hold) while the nonlinear plant ``dynamics`` (3)-(6) is integrated. A
    design with tilt gains flies ``controller_tilt_coefficients`` /
    ``controller_tilt_step`` (``bm_ctrl_step_tilt``), both commands held, the
    pivot's under its stop (beyond the paper).

    Parameters are those of :func:`simulate` and of :func:`sampling_parameters`
    (``dt, tau_d, omega_pw, hdot_max``, each by default the file's
    ``[controller]`` value, else computed; ``etadot_max`` of
    :func:`tilt_parameters`). The command is clipped at ``+-hdot_max`` by
    ``controller_step`` itself; with ``[wheel] h_min, h_max`` the held
    command is applied under :func:`wheel_rate` during the integration. The output is at the sample instants
    ``t = 0, dt, 2 dt, ...`` up to the duration (rounded up to whole samples).

    Returns
    -------
    Simulation
        ``law = "sampled"``, ``xc`` the filter memory, ``h_dot`` (and
        ``eta_dot``) the command applied from each instant on.

    Raises
    ------
    InputError, NumericalError
        As :func:`simulate`; InputError for sampling parameters the flight
        code rejects or more than :data:`MAX_SAMPLES` samples.
    """
    T, w, _ = check_inputs(sc, duration, initial_rate)
    tilt = tilt_gains(sc, design)
    prm = sampling_parameters(sc, design, dt, tau_d, omega_pw, hdot_max)
    if tilt is not None:
        prm = tilt_parameters(sc, prm, tilt, etadot_max)
    elif etadot_max is not None:
        raise InputError("etadot_max: only for a design with tilt gains (ktp, ktd)")
    dt = prm[cm.CTRL_PARAM_NAMES.index("dt")]
    N = int(math.ceil(T / dt - 1e-9))
    if N > MAX_SAMPLES:
        raise InputError(f"duration / dt = {T:g} / {dt:g} s is {N} samples, more than "
                         f"{MAX_SAMPLES}: choose a longer dt or a shorter duration")
    coefficients = cm.controller_coefficients if tilt is None else cm.controller_tilt_coefficients
    coef = np.asarray(coefficients(prm)).ravel()
    forced = environment.configured(sc.plant)
    lim = actuator_limits(sc)
    wl = [] if lim is None or not getattr(sc.wheel_limits, "limited", False) else [lim[1:]]
    F = _zoh_step(dt, rtol, atol, tilt is not None, sc.general, forced, bool(wl))
    fkey = ("zoh_acc", dt, rtol, atol, N, sc.general, forced, bool(wl)) + (
        () if tilt is None else ("tilt",))
    if fkey not in _CACHE:
        _CACHE[fkey] = F.mapaccum("zoh_loop", N, 2)
    x0 = initial_state(sc, w)
    pv, env = _plant_params(sc), environment.env_vector(sc.plant)
    tgrid = dt * np.arange(N + 1)
    m0 = np.zeros(len(cm.CTRL_MEM_NAMES if tilt is None else cm.CTRL_TILT_MEM_NAMES))
    hmax = prm[cm.CTRL_PARAM_NAMES.index("hdot_max")]
    extra = [] if tilt is None else [[prm[-1], sc.eta, sc.eta_max]]
    inputs = _inputs_text(w, T, initial_rate is not None, duration is not None)
    try:
        outs = _CACHE[fkey](x0, m0, pv, coef, theta_ref, hmax, *extra, *wl, env,
                            tgrid[None, :-1])
    except RuntimeError as e:
        raise NumericalError(f"sampled-law simulation stopped: CVODES failed ({inputs}, "
                             f"dt = {dt:g} s): {str(e).splitlines()[-1][:120]}") from None
    X = np.vstack([x0, np.asarray(outs[0]).T])
    mem = np.vstack([m0, np.asarray(outs[1]).T])
    last = [float(v) for v in F(X[-1], mem[-1], pv, coef, theta_ref, hmax, *extra, *wl, env,
                                tgrid[-1])[2:]]
    hd = np.append(np.asarray(outs[2]).ravel(), last[0])
    ed = (np.zeros(N + 1) if tilt is None
          else np.append(np.asarray(outs[3]).ravel(), last[1]))
    _check_domain(X, tgrid, f"{inputs}, sampled law dt = {dt:g} s", _why(sc))
    sat, stop = limit_reports(sc, tgrid, X[:, 6], hd, hmax)
    return Simulation(t=tgrid, x=X, xc=mem, h_dot=hd, law="sampled", dt=dt, eta_dot=ed,
                      pivot_stop=pivot_stop(tgrid, X[:, 7], sc.eta, sc.eta_max),
                      saturation=sat, wheel_stop=stop)


def tilt_parameters(sc, prm, tilt, etadot_max=None):
    """The flight controller's parameters ``CTRL_TILT_PARAM_NAMES``: ``prm``
    (``CTRL_PARAM_NAMES``, :func:`sampling_parameters`) with the tilt gains
    ``tilt`` and the pivot rate limit (default ``sc.etadot_max``) appended.

    Raises
    ------
    InputError
        For parameters the flight code rejects (the ``controller`` rules of
        :mod:`derive.model.validity` on the tilt loop, ``bm_ctrl_validate``'s).
    """
    vals = dict(zip(cm.CTRL_PARAM_NAMES, prm), **tilt,
                etadot_max=sc.etadot_max if etadot_max is None else etadot_max)
    vals = validity.check(vals, ("controller",), where="sampled law")
    return [vals[n] for n in cm.CTRL_TILT_PARAM_NAMES]


# --------------------------------------------------------------------------
# Nutation decay: fitted from a run, predicted by the continuous law
# --------------------------------------------------------------------------

#: Runs of :func:`check_sampled` last this many predicted nutation time
#: constants ``1 / sigma`` ...
DECAY_TIME_CONSTANTS = 4.0
#: ... at least this many and at most that many open-loop nutation periods.
DECAY_PERIODS = (8, 400)
#: Envelope points below this fraction of the largest are left out of the fit
#: (the integration's error floor).
DECAY_FLOOR = 1e-5
#: The first fraction of a run is left out of the fit (the faster modes die out).
DECAY_SKIP = 0.2
#: Agreement asked of the sampled law's fitted nutation decay rate, relative
#: to the continuous law's prediction (within 10 %).
DECAY_REL_TOL = 0.10
#: Keys of a :func:`check_sampled` result (``tune --json``'s ``sampled_law``).
SAMPLED_CHECK_KEYS = ("law", "dt", "tau_d", "omega_pw", "rel_tol", "duration",
                      "decay_predicted", "decay_sampled", "decay_continuous",
                      "relative_error", "within_tolerance", "note", "hdot_max", "hdot_peak",
                      "saturated")


def nutation_decay(sim, omega_nut, skip=DECAY_SKIP):
    """Fitted decay rate ``sigma`` (1/s, positive when damped) of the nutation
    in a simulation: the transverse body rates ``wx, wy`` (the nutation
    dominates them), less their running mean over one nutation period
    ``2 pi / omega_nut`` (the slow orbit-rate and pitch motion), their local
    extremes of ``|w|`` taken as the envelope, and ``log`` of the envelope fitted
    by a straight line over the run after its first ``skip`` fraction (points
    below :data:`DECAY_FLOOR` of the largest left out).

    Returns
    -------
    (sigma, n_peaks) : (float, int)
        ``sigma`` is NaN when fewer than 4 extremes are left to fit.
    """
    t = np.asarray(sim.t, float)
    step = t[1] - t[0]
    win = max(1, int(round(2 * math.pi / omega_nut / step)))
    tt, amp = [], []
    for col in (3, 4):
        y = np.asarray(sim.x[:, col], float)
        if y.size <= win:
            continue
        mean = np.convolve(y, np.ones(win) / win, mode="same")
        r = (y - mean)[win:-win]
        ts = t[win:-win]
        a = np.abs(r)
        i = np.nonzero((a[1:-1] >= a[:-2]) & (a[1:-1] > a[2:]))[0] + 1
        tt.append(ts[i])
        amp.append(a[i])
    tt = np.concatenate(tt) if tt else np.array([])
    amp = np.concatenate(amp) if amp else np.array([])
    top = amp.max() if amp.size else 0.0
    keep = (tt >= t[0] + skip * (t[-1] - t[0])) & (amp > DECAY_FLOOR * top)
    if np.count_nonzero(keep) < 4:
        return float("nan"), int(np.count_nonzero(keep))
    slope = np.polyfit(tt[keep], np.log(amp[keep]), 1)[0]
    return float(-slope), int(np.count_nonzero(keep))


def nutation_pole(sc, design=None):
    """The nutation pole (upper one) of the ideal continuous combined law:
    a root of the generated ``charpoly_combined`` named ``"nutation"`` by its
    eigenvector (:func:`derive.analysis.loops.modes.label`), else one of a hybrid
    such as ``"nutation/pitch"``; the highest such; None when no mode is
    named so."""
    from derive.analysis.loops import loops
    from derive.analysis.loops import locus
    from derive.analysis.loops import modes
    g = {**sc.gains(), **(design or {})}
    args = [g[n] for n in laws.GAIN_NAMES]
    roots = locus.batch_roots(loops.combined(sc.p, sc.h, sc.eta, *args))[0]
    ms = modes.label(sc, roots, "combined", **{n: g[n] for n in laws.GAIN_NAMES})
    for named in (lambda m: m.name == "nutation", lambda m: "nutation" in m.name.split("/")):
        up = [m.pole for m in ms if named(m) and m.pole.imag > 0]
        if up:
            return max(up, key=lambda z: z.imag)
    return None


def check_sampled(sc, design=None, dt=None, initial_rate=None, hdot_max=None):
    """Fly ``design`` on the sampled law at ``dt`` and compare its fitted
    nutation decay rate with the continuous law's prediction ``-Re`` of
    :func:`nutation_pole`.

    The run lasts :data:`DECAY_TIME_CONSTANTS` predicted time constants
    (within :data:`DECAY_PERIODS` nutation periods); the fit is
    :func:`nutation_decay`; the same fit on the continuous law's run is
    reported beside it (what the fit itself gives on the ideal law).

    Returns
    -------
    dict
        ``law`` ("sampled"), ``dt`` (s), ``tau_d`` (s), ``omega_pw`` (rad/s),
        ``duration`` (s), ``decay_predicted`` (1/s), ``decay_sampled`` (1/s),
        ``decay_continuous`` (1/s, the fit on the continuous run),
        ``relative_error`` (sampled vs predicted), ``within_tolerance``
        (bool, :data:`DECAY_REL_TOL`), ``note`` (why not, when not: no
        damped nutation, a fit that cannot isolate the nutation even on the
        continuous run, or the sampled law's lag); ``hdot_max`` (the law's
        torque limit, ``[controller] hdot_max`` or its default), ``hdot_peak``
        (the largest ``|h_dot|`` of the sampled run) and ``saturated`` (it
        reached the limit), None when not flown.

    ``dt`` (default the file's ``[controller] dt``, else
    :func:`default_dt`), ``tau_d``, ``omega_pw``, ``hdot_max`` and the wheel
    limits are those of the file (:func:`sampling_parameters`).
    """
    om = _nutation_frequency(sc)
    out = dict.fromkeys(SAMPLED_CHECK_KEYS)
    out.update(law="sampled", dt=dt, rel_tol=DECAY_REL_TOL, within_tolerance=False)
    try:
        prm = sampling_parameters(sc, design, dt, hdot_max=hdot_max)
    except InputError as e:
        return {**out, "note": f"not compared: {e}"}
    dt = prm[cm.CTRL_PARAM_NAMES.index("dt")]
    hdot_max = prm[cm.CTRL_PARAM_NAMES.index("hdot_max")]
    out.update(dt=dt, tau_d=prm[cm.CTRL_PARAM_NAMES.index("tau_d")],
               omega_pw=prm[cm.CTRL_PARAM_NAMES.index("omega_pw")],
               hdot_max=prm[cm.CTRL_PARAM_NAMES.index("hdot_max")])
    pole = nutation_pole(sc, design)
    if pole is None or not pole.real < 0:
        what = "no mode is named nutation" if pole is None else "the nutation is not damped"
        return {**out, "note": f"not compared: in the continuous law {what}"}
    sigma = -pole.real
    period = 2 * math.pi / om
    T = min(max(DECAY_TIME_CONSTANTS / sigma, DECAY_PERIODS[0] * period),
            DECAY_PERIODS[1] * period)
    w = sc.initial_rate if initial_rate is None else initial_rate
    try:
        S = simulate_sampled(sc, design, T, w, dt=dt, hdot_max=hdot_max)
        C = simulate(sc, design, T, n=len(S.t), initial_rate=w)
    except (InputError, NumericalError) as e:
        return {**out, "duration": T, "decay_predicted": sigma, "note": f"not compared: {e}"}
    fs, ns = nutation_decay(S, om)
    fc, _ = nutation_decay(C, om)
    rel = abs(fs - sigma) / sigma if math.isfinite(fs) else None
    ok = rel is not None and rel <= DECAY_REL_TOL
    note = _sampled_note(sc, design, out, om, dt, sigma, fs, fc, ns, ok)
    out.update(duration=T, decay_predicted=sigma, decay_sampled=fs, decay_continuous=fc,
               relative_error=rel, within_tolerance=bool(ok), note=note,
               hdot_peak=S.hdot_peak, saturated=S.saturated)
    return out


def _sampled_note(sc, design, out, om, dt, sigma, fs, fc, ns, ok):
    """Why :func:`check_sampled` did not find the decay rates within
    :data:`DECAY_REL_TOL` ("" when it did): too few extremes, a fit that
    misses even on the continuous run, or the sampled law itself."""
    note = ""
    if ok:
        return note
    if not math.isfinite(fs):
        note = f"the fit found only {ns} nutation extremes (too few to fit a decay)"
    elif abs(fc - sigma) > DECAY_REL_TOL * sigma:
        note = (f"the fit cannot isolate the nutation: on the continuous law's own run it "
                f"gives {fc:.4g} 1/s, {100 * abs(fc - sigma) / sigma:.0f} % from the "
                f"prediction (another mode of similar frequency and decay mixes in); the "
                f"sampled run fits {fs:.4g} 1/s, {100 * abs(fs - fc) / fc:.0f} % from the "
                "continuous run's fit")
    else:
        note = (f"the sampled law decays {'faster' if fs > sigma else 'slower'} than the "
                f"continuous law predicts (the fit on the continuous run agrees with the "
                f"prediction): the hold and the derivative filter (tau_d = {out['tau_d']:.3g} s) "
                f"change the loop at this dt (omega dt = {om * dt:.3g} rad at the open-loop "
                f"nutation, {_fastest(sc, design) * dt:.3g} rad at the fastest closed-loop "
                "pole); a shorter dt brings them together")
    return note


def format_sampled_check(r):
    """One line of text for a :func:`check_sampled` result."""
    if r.get("relative_error") is None:
        dt = r["dt"]
        return (f"Sampled law (dt = {dt:.4g} s): {r['note']}" if isinstance(dt, float) else
                f"Sampled law: {r['note']}")
    return (f"Sampled law, dt = {r['dt']:.4g} s: nutation decay {r['decay_sampled']:.4g} 1/s, "
            f"continuous prediction {r['decay_predicted']:.4g} 1/s "
            f"({100 * r['relative_error']:.1f} % apart, "
            f"{'within' if r['within_tolerance'] else 'NOT within'} "
            f"{100 * r['rel_tol']:g} %)" + (f": {r['note']}" if r["note"] else "")
            + (f"; the command reached its limit hdot_max = {r['hdot_max']:.4g}"
               if r.get("saturated") else ""))


def simulate_linear(sc, design=None, duration=None, n=2001, initial_rate=None,
                    theta_ref=0.0):
    """The same law on the linear model ``z' = A z + B u + c`` (8)-(10).

    Returns ``(t, z)`` with ``z = [psi, phi, theta, psi', phi', theta']``;
    the initial ``z`` follows from (7) at zero attitude.
    """
    from scipy.integrate import solve_ivp
    from derive.analysis.loops import interop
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
