"""``tune --objective pointing`` (beyond the paper): the pieces of the
search and of its report that the nutation objective does not have.

* The orbit-rate pair. The nutation objective excepts the closed-loop pair
  near the orbit rate (``|s| < 2 omega_0``) from its damping: the paper's
  laws (31), (41) barely move it (damping ratio about 4e-5 for the paper's
  design), and an inertially fixed torque (solar pressure), which turns once
  per orbit in the orbit frame, drives it at resonance. The pointing
  objective counts every pole (:func:`derive.analysis.design.tune.evaluate` with
  ``with_orbit``) and reports the orbit pair on its own (:func:`orbit_pair`).
* The pointing error under the configured ``[environment]`` torques, per
  axis (yaw ``psi``, roll ``phi``):
  ``|G(0) T_c| + |G(j omega_0) V|`` with ``G(s)`` the closed loop's
  transfer matrix from ``(Tx, Ty, Tz)`` to ``(psi, phi, theta)``, ``T_c``
  the constant torque in the orbit frame (the body torque and the
  orbit-normal part of the inertially fixed one) and ``V`` the phasor of the
  inertially fixed torque's in-plane part (:func:`disturbance`). ``G`` is
  the loop's frequency response at the two frequencies, from the emitted
  linear model (``linear_model``, ``linear_model_full``, with the wheel-tilt
  loop the tilt-state model ``linear_model_tilt``, ``linear_model_tilt_full``)
  closed with the law's sections of :mod:`derive.model.laws` evaluated at
  ``s`` (:class:`FrequencyResponse`), batched over designs and corners.
* The constraints every returned design meets (:func:`constraints`): the
  worst-case damping ratio of every mode but the orbit-rate pair at least
  :data:`NON_ORBIT_DAMPING_FLOOR`, and the pitch error a roll error costs
  (:func:`pitch_per_roll`) within :data:`PITCH_PER_ROLL`. Without them the
  search buys orbit-pair damping of (8)-(10) (which holds ``h`` fixed) with a
  large ``k``: the law (25) then holds ``theta + k phi`` near zero, so the
  roll the solar torque drives turns the body in pitch (hundreds of degrees
  at GEO), and the nutation mode is left barely damped. A design that breaks
  either is infeasible in the search; when no region's best meets them,
  :func:`~derive.analysis.design.tune.tune` raises
  :class:`~derive.errors.NumericalError` (the command line: one line, exit 2).
* The wheel-tilt loop ``eta_dot = K_tp phi + K_td phi'``
  (:func:`derive.model.laws.tilt_section`): the range and the signs of
  its gains in the search (:func:`tilt_bounds`).
"""
import math

import numpy as np
import sympy as sp

from derive.errors import InputError, NumericalError
from derive.model import closed_loop, laws
from derive.analysis.design import tune_box
from derive.analysis.plant.types import Design, designs_of
from derive.model.symbols import s as S_SYM

#: The angles whose error the pointing objective weighs: yaw and roll (the
#: pitch loop holds pitch against any torque; its error is reported only).
POINTING_AXES = ("psi", "phi")
#: Rows of the reported gains (outputs) and their columns (torque inputs).
OUTPUTS = ("psi", "phi", "theta")
TORQUES = ("Tx", "Ty", "Tz")

#: The search box of the tilt gains, log10 of the magnitudes (both those
#: of :func:`derive.model.tilt.choose_gains`): ``|K_tp|`` from 1e-4 to 1e2
#: times the orbit rate (the tilt rate per radian of roll, on the scale of
#: the pair it acts on), ``|K_td|`` (dimensionless) from 1e-3 to 10 (at 1 the
#: tilt's yaw torque ``h K_td phi'`` equals the wheel's gyroscopic coupling
#: ``h phi'``).
TILT_KTP_DECADES = (-4.0, 2.0)
TILT_KTD_LOG10 = (-3.0, 1.0)


#: The floor on the worst-case (over the box) damping ratio of every
#: closed-loop mode but the orbit-rate pair (``|s| < 2 omega_0``) that
#: ``--objective pointing`` requires of its design: the nutation, pitch and
#: network modes keep at most ``exp(-2 pi 0.05) = 0.73`` of their amplitude
#: per cycle. The orbit-rate pair is what the objective damps.
NON_ORBIT_DAMPING_FLOOR = 0.05

#: The pitch budget of ``--objective pointing``: the pitch error a roll error
#: may cost, ``|theta / phi|`` of the law's pitch axis (:func:`pitch_per_roll`),
#: at most this at the frequencies of the environmental torques (``0`` and
#: ``omega_0``). 1: the design does not turn a roll error into a larger pitch
#: error; the roll and yaw errors themselves are set by the torque (the total
#: momentum drifts by ``|T| t / h`` whatever an internal actuator does).
PITCH_PER_ROLL = 1.0

#: Relative margin by which the search keeps the design above
#: :data:`NON_ORBIT_DAMPING_FLOOR` (the report checks the floor itself, on
#: another evaluation of the same polynomials).
FLOOR_MARGIN = 1e-6


# --------------------------------------------------------------------------
# The constraints
# --------------------------------------------------------------------------

def pitch_per_roll(sc, designs):
    """The pitch error per unit roll error of each design (rows of
    :data:`~derive.analysis.plant.types.DESIGN_COLUMNS`, or of 8 with the tilt
    gains), the larger at ``s = 0`` and ``s = j omega_0``:
    ``|(KP + KD s) k + G_nut(s)| / |Iz s^2 + KD s + KP|``, the ratio
    ``|theta / phi|`` of the pitch axis ``Iz theta'' = -h_dot`` (10), (13)
    under the law (25)-(27), (38) (at ``s = 0`` it is ``|k|``). Beyond the
    paper; the pitch budget :data:`PITCH_PER_ROLL` bounds it."""
    D = np.atleast_2d(np.asarray(designs, float))
    kp, kd, k, knut, t1, t2 = D[:, :6].T
    s = 1j * sc.omega_0
    c_theta, c_phi, _ = _law_at()(kp, kd, k, knut, t1, t2, 0.0 * kp, 0.0 * kp, s)
    return np.maximum(np.abs(k), np.abs(c_phi) / np.abs(sc.Iz * s * s + c_theta))


def non_orbit_damping(R, omega_0):
    """Per row of roots ``R``: the smallest damping ratio of the roots outside
    the orbit band (:func:`derive.model.closed_loop.in_orbit_band`)."""
    R = np.atleast_2d(R)
    with np.errstate(invalid="ignore", divide="ignore"):
        z = np.where(closed_loop.in_orbit_band(R, omega_0), np.inf, -R.real / np.abs(R))
    return np.min(z, axis=1)


def constrain(scorer, designs, cols, R, z, ok, v):
    """The pointing objective's constraints on the search's pairs (rows of
    ``designs`` at the corners ``cols``): ``(z, ok, v)`` of the roots ``R``
    with ``ok`` false and the violation ``v`` raised where the non-orbit damping is below
    :data:`NON_ORBIT_DAMPING_FLOOR` (by ``floor - zeta``) or the pitch per
    roll above :data:`PITCH_PER_ROLL` (by ``ratio / budget - 1``); with the
    error metric also where the damping of every pole is below the
    configured designs' (:func:`damping_floor`), and ``z`` the pair's error
    score (:func:`pair_scores`). Both violations are maxima over pairs, so
    the search's bound over a subset of the corners stays a bound."""
    floor = NON_ORBIT_DAMPING_FLOOR * (1.0 + FLOOR_MARGIN)
    zn = non_orbit_damping(R, scorer.omega_0)
    over = pitch_per_roll(scorer.sc, designs) / PITCH_PER_ROLL - 1.0
    checks = [(zn < floor, floor - zn), (over > 0, over)]
    if scorer.objective.error:
        # every pole at least as damped as the configured designs (else infeasible)
        fl = damping_floor(scorer) * (1.0 - FLOOR_SLACK)
        checks.append((z < fl, fl - z))
    for bad, by in checks:
        v = np.where(bad, np.maximum(v, by), v)
        ok = ok & ~bad
    if scorer.objective.error:
        z = pair_scores(scorer, designs, cols)
    return z, ok, v


def constraints(sc, design, worst_non_orbit, stable):
    """The constraints of ``design`` (``(6,)``) as the JSON object
    ``pointing_constraints``: the floor and the budget, the design's worst-case
    non-orbit damping and pitch per roll, and ``met`` (both within, and
    stable at every corner)."""
    ratio = float(pitch_per_roll(sc, design)[0])
    z = float(worst_non_orbit)
    return {"non_orbit_damping_floor": NON_ORBIT_DAMPING_FLOOR,
            "pitch_per_roll_budget": PITCH_PER_ROLL,
            "worst_case_non_orbit_damping_ratio": z, "pitch_per_roll": ratio,
            "met": bool(stable and z >= NON_ORBIT_DAMPING_FLOOR and ratio <= PITCH_PER_ROLL)}


def within_budget(sc, design):
    """``design`` with ``k`` scaled down until its pitch per roll is within
    :data:`PITCH_PER_ROLL` (the search's start from the configured design)."""
    d = design
    for _ in range(8):
        r = float(pitch_per_roll(sc, d.to_array())[0])
        if r <= PITCH_PER_ROLL or d.k == 0:
            return d
        d = d.replace(k=d.k * PITCH_PER_ROLL / r * (1.0 - 1e-9))
    return d


def pitch_bounds(bounds, sources):
    """Clip the search's ``|k|`` (``bounds``, ``sources`` of
    :func:`~derive.analysis.design.regions.search_bounds`, changed in place)
    to the pitch budget: ``|k|`` is the pitch per roll at ``s = 0``
    (:func:`pitch_per_roll`), so a larger one breaks the budget; the range
    keeps its width in decades."""
    lo, hi = bounds["log10_abs_k"]
    top = math.log10(PITCH_PER_ROLL)
    if hi > top:
        bounds["log10_abs_k"] = (top - (hi - lo), top)
        bounds["k"] = (-PITCH_PER_ROLL, PITCH_PER_ROLL)
        sources["k"] = (f"{sources['k']}; |k| <= {PITCH_PER_ROLL:g}, the pitch budget "
                        "(PITCH_PER_ROLL)")


def constraints_text():
    """The constraints in one line (``tune``'s header, the error)."""
    return (f"every mode but the orbit-rate pair damped >= {NON_ORBIT_DAMPING_FLOOR:g} "
            f"(NON_ORBIT_DAMPING_FLOOR) at every corner, pitch per roll "
            f"|theta/phi| <= {PITCH_PER_ROLL:g} at s = 0 and j omega_0 (PITCH_PER_ROLL)")


def check_met(best, objective):
    """Raise :class:`~derive.errors.NumericalError` (one line) when ``best``
    (the :class:`~derive.analysis.design.records.RegionResult` to be returned)
    breaks the constraints: no design of the search meets them."""
    c = best.extra["pointing_constraints"]
    if c["met"]:
        return
    more = ("" if not objective.error else
            f", every pole damped >= the configured designs' {best.extra['damping_floor']:.4g}")
    raise NumericalError(
        f"tune --objective pointing: no design of the search meets the constraints "
        f"({constraints_text()}{more}); the best (region {best.region}, k = "
        f"{best.design.k:.4g}, knut = {best.design.knut:.4g}) has non-orbit damping "
        f"{c['worst_case_non_orbit_damping_ratio']:.4g} and pitch per roll "
        f"{c['pitch_per_roll']:.4g}: try a larger --budget or --objective nutation")


# --------------------------------------------------------------------------
# The disturbance
# --------------------------------------------------------------------------

def disturbance(sc):
    """The configured torques in the orbit frame as ``(T_c, V)``: ``T_c``
    (3,) the constant part (the body torque plus the orbit-normal component
    of the inertially fixed torque), ``V`` (3,) complex the phasor of the
    in-plane part of the inertially fixed torque, ``Re(V e^{i omega_0 t})``
    (the one owner: :func:`derive.analysis.plant.environment.constant_body_part`,
    :func:`derive.analysis.plant.environment.orbit_phasor`). Beyond the paper."""
    from derive.analysis.plant import environment
    return environment.constant_body_part(sc.plant), environment.orbit_phasor(sc.plant)


def check_disturbance(sc):
    """Raise :class:`InputError` when no torque is configured (the error
    metric has nothing to minimise)."""
    from derive.analysis.plant import environment
    if not environment.configured(sc.plant):
        raise InputError("--pointing-metric error needs a disturbance: set [environment] "
                         "torque, inertial_torque or solar_torque (non-zero) in the --config file")


# --------------------------------------------------------------------------
# Frequency responses of the closed loop, batched
# --------------------------------------------------------------------------

_LAW = []


def _law_at():
    """``f(kp, kd, k, knut, tau1, tau2, ktp, ktd, s) -> (C_theta, C_phi,
    T_phi)``: the combined law's ``h_dot`` sections on ``theta`` and ``phi``
    (:func:`derive.model.laws.law`, ideal) and the tilt law's section on
    ``phi`` (:func:`derive.model.laws.tilt_section`, ideal), lambdified once
    (numpy, vectorised over designs)."""
    if not _LAW:
        L = laws.law("combined")
        tn, td = laws.tilt_section(filtered=False)
        gains = laws.GAINS + laws.TILT_GAINS + (S_SYM,)
        exprs = [L.channel("theta") / L.den, L.channel("phi") / L.den, tn / td]
        _LAW.append(sp.lambdify(gains, [sp.together(e) for e in exprs], "numpy"))
    return _LAW[0]


def _plant_matrices(P, H, eta, tilt):
    """``A (C, n, n), B (C, n, 5)`` of the emitted linear model at the plant
    rows ``P`` (``p`` or ``pf``) and momenta ``H``: with ``tilt`` the
    tilt-state model (``n = 7``), else (8)-(10) (``n = 6``)."""
    from generated import casadi_model as cm
    full = np.shape(P)[-1] == 8
    if tilt:
        fn = cm.linear_model_tilt_full if full else cm.linear_model_tilt
    else:
        fn = cm.linear_model_full if full else cm.linear_model
    As, Bs = [], []
    for p, h in zip(np.atleast_2d(P), np.atleast_1d(H)):
        A, B, _ = fn(np.asarray(p, float), float(h), float(eta))
        As.append(np.asarray(A, float))
        Bs.append(np.asarray(B, float))
    return np.array(As), np.array(Bs)


class FrequencyResponse:
    """The closed loop's transfer matrix from ``(Tx, Ty, Tz)`` to ``(psi,
    phi, theta)`` at given frequencies, for designs at the plants of a box.

    At a complex frequency ``s`` the law is the gain row ``u = K(s) z`` on
    the angles (``h_dot = C_theta(s) theta + C_phi(s) phi``, and with the
    tilt loop ``eta_dot = (K_tp + K_td s) phi``), so that
    ``G(s) = E (s I - A - B K(s))^{-1} B_T`` with ``E`` picking the angles,
    ``B_T`` the torque columns of ``B`` -- the frequency response of the
    closed loop of :func:`derive.model.laws.close_loop` (and
    ``close_loop_tilt``) without its network states, exactly. Beyond the paper.

    Parameters
    ----------
    P, H : arrays
        The box's plant rows and momenta (:func:`derive.analysis.design.tune.corners`).
    eta : float
    tilt : bool
        The tilt-state model and the tilt loop.
    """

    def __init__(self, P, H, eta, tilt=False):
        self.A, self.B = _plant_matrices(P, H, eta, tilt)
        self.tilt = bool(tilt)
        self.n = self.A.shape[1]

    def at(self, designs, cols, s):
        """``G(s)`` (N, 3, 3) of the designs (rows of 6, or of 8 with the tilt
        gains) at the corners ``cols`` (N,), one complex ``s`` for all."""
        D = np.atleast_2d(np.asarray(designs, float))
        N = D.shape[0]
        tl = D[:, 6:8] if self.tilt else np.zeros((N, 2))
        ct, cp, tp = (np.broadcast_to(np.asarray(x, complex), (N,))
                      for x in _law_at()(*D[:, :6].T, *tl.T, s))
        A, B = self.A[cols].astype(complex), self.B[cols]
        M = s * np.eye(self.n) - A
        M[:, :, 1] -= B[:, :, 0] * cp[:, None]
        M[:, :, 2] -= B[:, :, 0] * ct[:, None]
        if self.tilt:
            M[:, :, 1] -= B[:, :, 1] * tp[:, None]
        try:
            X = np.linalg.solve(M, B[:, :, 2:5].astype(complex))
        except np.linalg.LinAlgError:
            X = np.full((N, self.n, 3), np.inf + 0j)
            for i in range(N):
                try:
                    X[i] = np.linalg.solve(M[i], B[i, :, 2:5])
                except np.linalg.LinAlgError:
                    pass                       # a closed-loop pole at s: unbounded
        return X[:, :3, :]


def errors(fr, designs, cols, omega_0, Tc, V):
    """Per (design, corner) pair: the yaw and roll pointing errors
    ``|G(0) T_c| + |G(j omega_0) V|`` (N, 2) and the gains ``|G(0)|``,
    ``|G(j omega_0)|`` (N, 3, 3) (:func:`disturbance`)."""
    G0 = fr.at(designs, cols, 0.0)
    Gw = fr.at(designs, cols, 1j * omega_0)
    e = np.abs(G0 @ Tc.astype(complex)) + np.abs(Gw @ V)
    with np.errstate(invalid="ignore"):
        return e[:, :2], np.abs(G0), np.abs(Gw)


# --------------------------------------------------------------------------
# The search's score of the error metric
# --------------------------------------------------------------------------

def error_scale(sc):
    """The error unit of the score: the classic yaw offset of a bias-momentum
    satellite, ``|T| / (|h| omega_0)``, with ``|T|`` the size of the
    configured torques (constant and periodic)."""
    Tc, V = disturbance(sc)
    return float((np.linalg.norm(Tc) + np.linalg.norm(V)) / (abs(sc.h) * sc.omega_0))


def pair_scores(scorer, designs, cols):
    """The error metric as a "damping" of each (design, corner) pair, in
    ``(0, 1]`` and larger for a smaller error: ``1 / (1 + e / e_ref)`` with
    ``e`` the larger of the yaw and roll errors and ``e_ref``
    :func:`error_scale` (monotone, so the worst corner is the smallest, as
    for the damping; non-finite errors score 0)."""
    st = getattr(scorer, "_pointing", None)
    if st is None:
        sc = scorer.sc
        Tc, V = disturbance(sc)
        st = scorer._pointing = (FrequencyResponse(scorer.P, scorer.H, scorer.eta,
                                                   scorer.objective.tilt),
                                 Tc, V, error_scale(sc))
    fr, Tc, V, ref = st
    e, _, _ = errors(fr, designs, cols, scorer.omega_0, Tc, V)
    worst = e.max(axis=1)
    return np.where(np.isfinite(worst), 1.0 / (1.0 + worst / ref), 0.0)


#: Relative slack of the damping floor (:func:`damping_floor`): the
#: configured design that sets it, evaluated on another path, meets it.
FLOOR_SLACK = 1e-6


def damping_floor(scorer):
    """The error metric's floor on the damping ratio of every pole: that of
    the best configured design (:func:`derive.analysis.design.tune.baselines`)
    that meets the constraints once its ``k`` is within the pitch budget
    (:func:`within_budget`: stable at every corner, every mode but the
    orbit-rate pair damped at least :data:`NON_ORBIT_DAMPING_FLOOR`), 0 when
    none does. Without it the search buys a slightly smaller error with a
    mode that barely decays; a floor set by a design outside the constraints
    could not be met inside them."""
    st = getattr(scorer, "_floor", None)
    if st is None:
        st = scorer._floor = configured_floor(scorer.sc, (scorer.P, scorer.H, None))
    return st


def configured_floor(sc, box):
    """:func:`damping_floor` of ``sc`` over ``box``."""
    D = designs_of([within_budget(sc, d) for _, d in tune_box.configured_designs(sc)])
    z, ok, _ = tune_box.evaluate(sc, D, box, with_orbit=True)
    zn, _, _ = tune_box.evaluate(sc, D, box)
    return max([0.0] + [float(v) for v, o, w in zip(z, ok, zn)
                        if o and v > 0 and w >= NON_ORBIT_DAMPING_FLOOR])


def error_of(score, scorer):
    """The error (rad) of a score of :func:`pair_scores`."""
    return error_scale(scorer.sc) * (1.0 / score - 1.0) if score > 0 else math.inf


# --------------------------------------------------------------------------
# The reported design and the baselines
# --------------------------------------------------------------------------

def orbit_pair(sc, roots):
    """Worst damping ratio and slowest time constant of the orbit-rate pair
    (``|s| < 2 omega_0``) over the corners' ``roots`` (a list of arrays):
    ``(zeta or None, tau or None)``."""
    zs, decay = [], []
    for r in roots:
        r = np.asarray(r)
        o = r[closed_loop.in_orbit_band(r, sc.omega_0)]
        if o.size:
            zs.append(float(np.min(-o.real / np.abs(o))))
            decay.append(float(np.min(-o.real)))
    if not zs:
        return None, None
    d = min(decay)
    return min(zs), (1.0 / d if d > 0 else None)


#: Damping ratios below this are reported as undamped (rounding of the
#: eigenvalues of a loop whose pair is on the imaginary axis).
UNDAMPED = 1e-9


def orbit_pair_at_rest(sc, design, tilt):
    """The orbit-rate pair of ``design`` (``(6,)``) at the nominal plant about
    the trim, with the wheel momentum ``h`` a state
    (:func:`derive.analysis.loops.trim.linear_model_trim`): the model that conserves
    angular momentum, unlike (8)-(10), which hold ``h`` fixed and are taken
    about the orbit frame. Without external torques (gravity gradient off) the
    pair is undamped there whatever the law; what damps it is the gravity
    gradient. ``{"damping_ratio", "time_constant", "root"}``, or None for a
    tilt design (the trim holds the pivot; the tilt's rest-point model is the
    flight controller's test) or when the trim fails."""
    if tilt is not None:
        return None
    from derive.analysis.loops import trim as trims
    try:
        loop = trims.linear_model_trim(sc.pf, sc.h, sc.eta, sc.torque,
                                       Design.from_array(np.asarray(design, float)),
                                       sc.plant.orbit_normal_torque)
    except NumericalError:
        return None
    # the pair as derive.analysis.loops.modes names it (one definition of the modes)
    pair = [complex(z) for z, n in zip(loop.poles, loop.names) if n == "orbit-rate"]
    if not pair:
        return None
    z = min(pair, key=lambda v: -v.real / abs(v))
    return {"damping_ratio": float(-z.real / abs(z)),
            "time_constant": float(-1.0 / z.real) if z.real < 0 else None,
            "root": [z.real, abs(z.imag)]}


def pointing_section(sc, design, tilt, box):
    """The worst case over the corners of ``box`` of the pointing errors and
    of the gains per unit torque of ``design`` (``(6,)``; ``tilt`` ``(1, 2)``
    or None): the JSON object under ``pointing``."""
    P, H, _ = box
    fr = FrequencyResponse(P, H, sc.eta, tilt is not None)
    C = P.shape[0]
    row = np.asarray(design, float).ravel()
    if tilt is not None:
        row = np.concatenate([row, np.ravel(tilt)])
    Tc, V = disturbance(sc)
    e, g0, gw = errors(fr, np.tile(row, (C, 1)), np.arange(C), sc.omega_0, Tc, V)
    for what, a in (("error", e), ("DC gain", g0), ("gain at omega_0", gw)):
        if not np.all(np.isfinite(a)):
            raise NumericalError(f"tune: the pointing {what} of the design {row.tolist()} is "
                                 "not finite at a corner (a closed-loop pole at 0 or j omega_0)")
    worst = e.max(axis=0)
    return {"torque_constant": Tc.tolist(),
            "torque_periodic_amplitude": float(np.linalg.norm(V) / math.sqrt(2)),
            "worst_case_error": dict(zip(POINTING_AXES, worst.tolist())),
            "worst_case_dc_gain": g0.max(axis=0).tolist(),
            "worst_case_gain_at_omega_0": gw.max(axis=0).tolist(),
            "rows": list(OUTPUTS), "columns": list(TORQUES)}


def entry_extras(sc, design, tilt, box, objective):
    """``(score, keys)`` of a design for ``--objective pointing``: ``score``
    what the search maximised (the worst-case damping of every pole, or minus
    the worst-case pointing error; ``-inf`` when the design breaks the
    constraints), ``keys`` the JSON keys it adds (``pointing_constraints``
    (:func:`constraints`), ``worst_case_damping_ratio_with_orbit_pair``, its
    nominal, ``orbit_pair``, ``pointing``, ``tilt``)."""
    z, ok, _, roots = tune_box.evaluate(sc, [design], box, with_orbit=True, tilt=tilt,
                                    return_roots=True)
    zn, _, _ = tune_box.evaluate(sc, [design], tune_box.nominal_box(sc), with_orbit=True, tilt=tilt)
    oz, otc = orbit_pair(sc, roots[0])
    section = pointing_section(sc, design, tilt, box) if ok[0] else None
    worst = min(float(non_orbit_damping(r, sc.omega_0)[0]) for r in roots[0])
    cons = constraints(sc, design, worst, ok[0])
    keys = {"pointing_constraints": cons,
            "worst_case_damping_ratio_with_orbit_pair": float(z[0]),
            "nominal_damping_ratio_with_orbit_pair": float(zn[0]),
            "orbit_pair": {"worst_case_damping_ratio": oz, "slowest_time_constant": otc},
            "orbit_pair_at_rest": orbit_pair_at_rest(sc, design, tilt),
            "pointing": section,
            "tilt": None if tilt is None else dict(zip(laws.TILT_GAIN_NAMES,
                                                       map(float, np.ravel(tilt))))}
    if objective.error:
        floor = configured_floor(sc, box)
        keys["damping_floor"] = floor
        cons["met"] = bool(cons["met"] and section and z[0] >= floor * (1.0 - FLOOR_SLACK))
        score = -max(section["worst_case_error"].values()) if cons["met"] else -math.inf
    else:
        score = float(z[0]) if cons["met"] else -math.inf
    return score, keys


# --------------------------------------------------------------------------
# The tilt gains in the search
# --------------------------------------------------------------------------

def tilt_bounds(sc):
    """The search box of the tilt gains, their sign pairs and where they come
    from: ``({"log10_abs_ktp": (lo, hi), "log10_abs_ktd": (lo, hi)},
    [(sign K_tp, sign K_td), ...], {gain: source})``. The box:
    :data:`TILT_KTP_DECADES`, :data:`TILT_KTD_LOG10`.

    Every sign pair is searched. The toolkit's damping-sign rule
    (:func:`derive.analysis.loops.tilt.analyze_tilt`) gives the sign of each gain
    that damps the orbit-rate pair to first order, but it does not decide
    stability: the uncontrolled tilt is a free integrator (a root at
    ``s = 0`` at zero tilt gains) that ``K_tp`` moves off the axis, to the
    left for one sign only, and that sign depends on the design (for the
    paper's spacecraft at ``k = +1`` the rule says ``K_tp < 0`` while the
    stable ``K_tp`` are positive). The rule's signs at the configured design
    are reported in ``bound_sources``."""
    from derive.analysis.loops import tilt
    lo, hi = TILT_KTP_DECADES
    w = math.log10(sc.omega_0)
    b = {"log10_abs_ktp": (w + lo, w + hi), "log10_abs_ktd": TILT_KTD_LOG10}
    a = tilt.analyze_tilt(sc.plant, sc.design, 0.0, 0.0)
    src = {name: f"both signs searched (orbit-pair damping sign at the configured design: "
                 f"{'none' if d.uncoupled or d.sign == 0 else format(d.sign, '+d')})"
           for name, d in (("ktp", a.ktp_sign), ("ktd", a.ktd_sign))}
    return b, list(tune_box.TILT_SIGN_PAIRS), src


# --------------------------------------------------------------------------
# Text
# --------------------------------------------------------------------------

def _fmt(v, spec=".4g"):
    return "-" if v is None else format(v, spec)


def _tc_text(tc, zeta=None):
    """A time constant (s) as text, or why there is none: the mode grows
    (``zeta < 0``) or does not decay (on the axis, or somewhere not at all)."""
    if tc is not None:
        return f"{tc:.4g} s"
    if zeta is not None and zeta < 0:
        return "none (it grows)"
    return "none (not decaying)"


def _pointing_lines(keys, units):
    sec = keys.get("pointing")
    op = keys["orbit_pair"]
    L = [f"  worst-case damping ratio, every pole (orbit-rate pair included) "
         f"{keys['worst_case_damping_ratio_with_orbit_pair']:.4g}   (nominal "
         f"{keys['nominal_damping_ratio_with_orbit_pair']:.4g})",
         f"  orbit-rate pair: worst-case damping ratio "
         f"{_fmt(op['worst_case_damping_ratio'])}, slowest time constant "
         f"{_tc_text(op['slowest_time_constant'], op['worst_case_damping_ratio'])}"]
    rest = keys.get("orbit_pair_at_rest")
    L.append("  (these hold the wheel momentum fixed, as (8)-(10) do, which does not conserve "
             "angular momentum)")
    if rest is not None:
        zr = rest["damping_ratio"]
        what = (f"damping ratio {zr:.4g}, time constant {_tc_text(rest['time_constant'], zr)}"
                if abs(zr) > UNDAMPED else f"undamped (damping ratio {zr:.1e})")
        L.append(f"  orbit-rate pair about the trim, wheel momentum a state (nominal plant): "
                 + what)
    elif keys.get("tilt"):
        L.append("  orbit-rate pair about the rest point, pivot and wheel momentum states: "
                 "undamped without external torques (internal actuators only)")
    if keys.get("tilt"):
        L.append(f"  wheel-tilt loop: ktp {keys['tilt']['ktp']:.6g} 1/s  ktd "
                 f"{keys['tilt']['ktd']:.6g}")
    if sec is None:
        return L + ["  pointing: - (not stable at every corner)"]
    tu = units.get("torque", "torque")
    L.append(f"  worst-case gain per unit torque [rad/{tu}], rows psi, phi "
             f"(columns Tx, Ty, Tz):  DC | at omega_0")
    for i, n in enumerate(("psi", "phi")):
        L.append(f"    {n:<4}" + "".join(f"{v:>11.4g}" for v in sec["worst_case_dc_gain"][i])
                 + "  |" + "".join(f"{v:>11.4g}" for v in sec["worst_case_gain_at_omega_0"][i]))
    L.append(f"  worst-case pointing error under the configured torques [rad]: "
             f"yaw {sec['worst_case_error']['psi']:.4g}, roll {sec['worst_case_error']['phi']:.4g}")
    return L


def format_result(r, summary, regions, baselines):
    """The text of a pointing :class:`~derive.analysis.design.tune.TuneResult`: the
    nutation objective's blocks with the pointing figures beside them."""
    from derive.analysis.plant.config import UNITS
    units = UNITS.get(getattr(r, "units", "in-lbf-s"), {})
    c = r.best_extra["pointing_constraints"]
    head = [f"Objective: pointing ({r.objective.metric}"
            + (", wheel-tilt loop" if r.objective.tilt else "") + "; beyond the paper)",
            f"Constraints: {constraints_text()}"
            + (f", every pole damped >= the configured designs' "
               f"{r.best_extra['damping_floor']:.4g}" if r.objective.error else ""),
            f"  met: worst-case non-orbit damping {c['worst_case_non_orbit_damping_ratio']:.4g}, "
            f"pitch per roll {c['pitch_per_roll']:.6g}"]
    L = head + summary + _pointing_lines(r.best_extra, units) + [""] + regions + [""]
    L += baselines
    L += ["", "Configured designs, every pole (orbit-rate pair included):"]
    for b in r.baselines:
        ex = b.extra
        err = (ex.get("pointing") or {}).get("worst_case_error")
        L.append(f"  {b.name:<56}{ex['worst_case_damping_ratio_with_orbit_pair']:>11.4g}"
                 + (f"   yaw {err['psi']:.4g}, roll {err['phi']:.4g} rad" if err else "")
                 + ("" if ex["pointing_constraints"]["met"] else "   (outside the constraints)"))
    return "\n".join(L)
