"""``analyze``'s pointing section: how far off the configured combined design
points under the configured environment (beyond the paper).

The paper's loops (31), (41) are analysed without external torque. Here the
torques of the ``[environment]`` table (:mod:`derive.analysis.plant.environment`)
act on the combined law (25)-(27) + (37)-(38):

* the **gains**: the closed-loop responses from ``Tx, Ty, Tz`` to ``psi,
  phi, theta`` of the linear model (8)-(10) (``linear_model_full`` for a
  general plant), from the emitted ``disturbance_polynomials``
  (:func:`derive.analysis.loops.pointing_tf.disturbance_response`): ``dc_gain``
  ``|G(0)|`` and ``gain_at_omega_0`` ``|G(i omega_0)|`` (rad per torque
  unit), and the gain at the open-loop nutation frequency;
* the **constant part** of the torques (the body torque, the orbit-normal
  part of the inertially fixed torque, the gravity gradient when on, the
  secular term of (9)): its steady state is the closed-loop equilibrium of
  the nonlinear model, the trim (:mod:`derive.analysis.loops.trim`, the configured
  case of ``analyze``'s trim section);
* the **orbit-periodic part**: the in-plane inertially fixed torque is the
  orbit-frame phasor ``P`` at ``omega_0``
  (:func:`derive.analysis.plant.environment.orbit_phasor`); its steady-state
  amplitude on each axis is ``|G(i omega_0) P|``;
* the **peak** over the configured duration (``[environment]
  pointing_duration``, default :data:`~derive.analysis.plant.types.POINTING_ORBITS`
  orbits) from the nonlinear simulation (:func:`derive.analysis.sim.simulate.simulate`,
  continuous law, started at the trim), only when a torque is configured;
* the **verdict**: a closed loop that is not asymptotically stable has no
  steady state; an orbit-rate pair (named by :mod:`derive.analysis.loops.modes`)
  whose time constant ``-1/Re s`` is so long that it does not settle within
  the mission horizon (:func:`derive.analysis.loops.trim.settles`) leaves the
  orbit-periodic steady state unreached: from rest the response to a torque
  at ``omega_0`` builds up at about ``|P G(i omega_0)| |s_o - i omega_0|`` per
  second (``s_o`` the pair's pole); a steady state beyond
  :data:`LINEAR_DOMAIN_RAD` is outside the small-angle model; a constant
  pitch torque leaves no equilibrium (the wheel momentum drifts). The pair
  is given as in the linear model (``h`` held, the poles of the gains) and
  about the trim with the wheel momentum a state (the trim section's).
"""
import dataclasses
import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
import sympy as sp

from derive.errors import InputError, NumericalError
from derive.analysis.plant import environment
from derive.analysis.loops import exact
from derive.analysis.loops import modes
from derive.analysis.loops import pointing_tf
from derive.analysis.sim import simulate
from derive.analysis.loops import trim as trims
from derive.analysis.plant.types import POINTING_ORBITS, Record
from derive.model import numeric
from derive.model.symbols import s as S

#: The small-angle linear model (8)-(10) is taken to hold while
#: ``sin a / a >= 1 - LINEAR_DOMAIN_REL_ERROR`` ...
LINEAR_DOMAIN_REL_ERROR = 0.01
#: ... i.e. ``|a| <= sqrt(6 * LINEAR_DOMAIN_REL_ERROR)`` rad (leading term of
#: ``1 - sin a / a = a^2 / 6 + ...``).
LINEAR_DOMAIN_RAD = math.sqrt(6.0 * LINEAR_DOMAIN_REL_ERROR)
#: Output spacing of the nonlinear run: this many points per period of the
#: fastest closed-loop pole ...
POINTS_PER_PERIOD = 8
#: ... and at most this many points.
MAX_POINTS = 200_001
#: The verdict codes, most severe first.
VERDICTS = ("unstable", "outside_linear_domain", "run_left_domain", "not_settled",
            "momentum_drift", "bounded", "no_torque")

AXES = pointing_tf.OUTPUTS


def _pole_json(z, name, duration):
    """``analyze``'s JSON of a pole (its damping ratio, time constant, whether
    it settles within the mission horizon) and whether it settles within the
    run's ``duration``."""
    tc = trims.time_constant(z)
    return {**trims.pole_json(z, name),
            "settles_within_duration": bool(tc is not None and tc > 0 and
                                            trims.SETTLE_TIME_CONSTANTS * tc <= duration)}


@dataclass(frozen=True)
class PointingAxis(Record):
    """One axis of the pointing budget (rad; None where there is no number,
    and the verdict says why).

    Attributes
    ----------
    constant : float or None
        The steady state of the constant part: the trim's angle.
    periodic_amplitude : float
        Steady-state amplitude of the orbit-periodic part, ``|G(i omega_0) P|``.
    steady_state_bound : float or None
        ``|constant| + periodic_amplitude``: the largest steady-state angle.
    peak : float or None
        ``max |angle|`` of the nonlinear run (None when not run or stopped).
    """
    constant: Optional[float]
    periodic_amplitude: float
    steady_state_bound: Optional[float]
    peak: Optional[float]

    def to_json(self):
        deg = (lambda v: None if v is None else math.degrees(v))
        return {"constant": self.constant, "periodic_amplitude": self.periodic_amplitude,
                "steady_state_bound": self.steady_state_bound, "peak": self.peak,
                "constant_deg": deg(self.constant),
                "periodic_amplitude_deg": deg(self.periodic_amplitude),
                "steady_state_bound_deg": deg(self.steady_state_bound),
                "peak_deg": deg(self.peak)}


@dataclass(frozen=True)
class Peak(Record):
    """The nonlinear run of the pointing section.

    Attributes
    ----------
    computed : bool
    note : str
        What was run (law, start, points), or why not.
    duration : float
        Seconds.
    left_linear_domain_at : float or None
        First time an angle exceeded :data:`LINEAR_DOMAIN_RAD` (None: never).
    left_linear_domain_axis : str or None
        The angle (psi, phi or theta) that exceeded it first.
    growth_per_orbit : list of float or None
        Per axis, the largest ``|angle|`` in the last orbit of the run minus
        that in the first, over the orbits between them (rad per orbit; None
        when the run is shorter than two orbits).
    """
    computed: bool
    note: str
    duration: float
    left_linear_domain_at: Optional[float] = None
    growth_per_orbit: Optional[tuple] = None
    left_linear_domain_axis: Optional[str] = None


@dataclass(frozen=True)
class PointingSection(Record):
    """The ``pointing`` object of ``analyze --json`` (see the module text).

    ``dc_gain``, ``gain_at_omega_0``, ``gain_at_nutation``: 3 x 3 lists of
    ``|angle / torque|`` (rad per torque unit), rows psi, phi, theta, columns
    Tx, Ty, Tz (None for an entry that is not finite: a pole at ``s = 0``, or
    at the nutation frequency a closed-loop pole exactly there,
    :func:`nutation_gain`; the text says "unbounded").
    """
    configured: bool
    model: str
    outputs: tuple
    inputs: tuple
    dc_gain: tuple
    gain_at_omega_0: tuple
    gain_at_nutation: tuple
    environment: dict
    stable: bool
    orbit_pair: Optional[dict]
    orbit_pair_trim: Optional[dict]
    slowest_mode: dict
    buildup_rate: Optional[tuple]
    momentum_drift_rate: Optional[float]
    duration: float
    duration_orbits: float
    axes: dict
    peak: Peak
    verdict: dict
    linear_domain_rad: float
    tilt: Optional[str] = None

    def to_json(self):
        out = super().to_json()
        out["axes"] = {a: v.to_json() for a, v in self.axes.items()}
        return out


def _matrix(G):
    return tuple(tuple(float(v) if math.isfinite(v) else None for v in row) for row in G)


def duration_of(sc):
    """The pointing run's length (s): ``[environment] pointing_duration``, or
    :data:`~derive.analysis.plant.types.POINTING_ORBITS` orbits."""
    d = getattr(sc, "pointing_duration", None)
    return float(POINTING_ORBITS * 2.0 * math.pi / sc.omega_0 if d is None else d)


def _exact_loop(sc, design=None):
    """The combined law's exact ``charpoly_combined(_full)`` of ``sc`` at
    ``design`` (default: its own; all gains 0: the open loop times the
    network's real roots)."""
    d = sc.design if design is None else design
    args = (sc.h, sc.eta, d.kp, d.kd, d.k, d.knut, d.tau1, d.tau2)
    return (exact.charpoly_combined_full(sc.pf, *args) if sc.general
            else exact.charpoly_combined(sc.p, *args))


def _closed_loop_modes(sc, cl=None):
    """The combined law's closed-loop poles (``h`` held: the loop of the
    gains), roots of the exact ``charpoly_combined(_full)`` (``cl``), named
    (:func:`derive.analysis.loops.modes.label`)."""
    cl = _exact_loop(sc) if cl is None else cl
    poles = sorted(numeric.roots(cl, {}), key=lambda z: (-abs(z), z.imag))
    return modes.label(sc, poles, "combined")


#: Relative distance within which a computed frequency is taken to be the
#: root ``y0`` of an exact factor (the float rounding of a root, not a model
#: tolerance: which factor is meant is then checked exactly).
AXIS_MATCH_REL = 1e-9
_Y = sp.Symbol("y", real=True)


def _axis_parts(expr):
    """``(Re P(i y), Im P(i y))`` of the exact polynomial ``P(s)`` as
    polynomials in real ``y``: ``P(i y) = 0`` iff both vanish."""
    c = sp.Poly(sp.expand(expr), S).all_coeffs()[::-1]
    re = sum((ck * (-1) ** (k // 2) * _Y ** k for k, ck in enumerate(c) if k % 2 == 0),
             sp.Integer(0))
    im = sum((ck * (-1) ** (k // 2) * _Y ** k for k, ck in enumerate(c) if k % 2 == 1),
             sp.Integer(0))
    return sp.Poly(re, _Y), sp.Poly(im, _Y)


def _divides(f, expr):
    """Exact: the irreducible ``f(y)`` divides both parts of ``expr(i y)``,
    i.e. ``expr`` vanishes at ``s = i y0`` for a root ``y0`` of ``f``."""
    return all(sp.rem(q, f).is_zero for q in _axis_parts(expr))


def axis_factor(expr, w):
    """The irreducible factor ``f(y)`` over the rationals of ``gcd(Re P(i y),
    Im P(i y))`` with a real root within :data:`AXIS_MATCH_REL` of ``w``:
    ``P`` has the pole ``i y0`` exactly on the imaginary axis, ``y0`` the
    root of ``f`` that ``w`` rounds; None when there is none."""
    re, im = _axis_parts(expr)
    g = re if im.is_zero else (im if re.is_zero else sp.gcd(re, im))
    if g.is_zero or g.degree() <= 0:
        return None
    for f, _ in g.factor_list()[1]:
        if any(abs(float(r) - w) <= AXIS_MATCH_REL * abs(w) for r in f.real_roots()):
            return f
    return None


def _numerators_exact(sc):
    """The exact numerators of ``disturbance_polynomials(_full)`` at the
    design, ``[[num psi/Tx, ...], ...]`` (3 x 3 exact polynomials in ``s``)."""
    from generated import casadi_model as cm
    d = sc.design
    fn, p = ((cm.disturbance_polynomials_full, sc.pf) if sc.general
             else (cm.disturbance_polynomials, sc.p))
    _, num = exact.evaluate(fn, [list(p), sc.h, sc.eta, d.kp, d.kd, d.k, d.knut, d.tau1,
                                 d.tau2])
    n = len(num) // 9                     # column-major: coefficient c of row r at c*9 + r
    rows = [[num[c * 9 + r] for c in range(n)] for r in range(9)]
    poly = lambda cs: sum((v * S ** (n - 1 - i) for i, v in enumerate(cs)), sp.Integer(0))
    return [[poly(rows[3 * i + j]) for j in range(3)] for i in range(3)]


def nutation_gain(sc, resp, cl):
    """``|G(i omega_nut)|`` (3 x 3) at the open-loop nutation frequency, with
    ``inf`` where it is unbounded: the closed loop (``cl``) keeps the open
    loop's undamped nutation pole ``i y0`` exactly (one irreducible factor
    divides both, :func:`axis_factor`) and that entry's numerator does not
    vanish there (e.g. ``Ixz = Ixy = Iyz = 0``: nothing couples nutation to
    the wheel, yet the controller's roll feedback carries it into pitch)."""
    G = np.array(resp.gain_at_nutation(), float)
    f = axis_factor(cl, resp.omega_nut)
    if f is None or not _divides(f, _exact_loop(sc, dataclasses.replace(
            sc.design, kp=0.0, kd=0.0, k=0.0, knut=0.0))):
        return G
    num = _numerators_exact(sc)
    for i in range(3):
        for j in range(3):
            if not _divides(f, num[i][j]):
                G[i, j] = math.inf
    return G


def marginal(cl, z):
    """Exact: is the pole ``z`` of the exact polynomial ``cl`` on the
    imaginary axis (a root ``y0`` of :func:`axis_factor` that ``Im z`` rounds,
    with ``Re z`` at rounding size)?"""
    return (abs(z.real) <= AXIS_MATCH_REL * abs(z) and
            axis_factor(cl, abs(z.imag)) is not None)


def _upper(ms, name="orbit-rate"):
    up = [m.pole for m in ms if m.name == name and m.pole.imag > 0]
    return up[0] if up else None


def _environment_json(sc):
    Ti = np.asarray(sc.inertial_torque, float)
    return {"torque": [float(v) for v in sc.torque], "inertial_torque": [float(v) for v in Ti],
            "orbit_normal_torque": float(sc.plant.orbit_normal_torque),
            "in_plane_torque": float(math.hypot(Ti[0], Ti[1])),
            "gravity_gradient": bool(sc.gravity_gradient),
            "configured": environment.configured(sc.plant)}


def _tilt_note(sc):
    """The hook for the wheel-tilt loop: None when it is off (or the design
    has no tilt gains)."""
    ktp, ktd = (float(getattr(sc.design, n, 0.0) or 0.0) for n in ("ktp", "ktd"))
    if ktp == 0 and ktd == 0:
        return None
    return (f"the tilt loop is configured (ktp {ktp:g}, ktd {ktd:g}): the nonlinear run flies "
            "it; the gains, the orbit-rate pairs, the constant part and the amplitudes above "
            "are of the combined law without it")


def _initial(case):
    """The nonlinear run's start: the trim (state and law state; the
    quasi-steady one when the wheel momentum drifts), else None (the orbit
    frame at rest)."""
    if case is None or case.loop is None:
        return None
    tr = case.loop.trim
    return np.concatenate([tr.x, tr.xc])


def runs_simulation(sc):
    """Whether :func:`pointing_section` flies a nonlinear run: a torque is
    configured (``[environment]``)."""
    return environment.configured(sc.plant)


def _peak(sc, case, duration, fastest, progress, on_run=None):
    """``(Peak, per-axis peak or None)``: the nonlinear run (continuous law)
    under the configured torques, from the trim; ``on_run`` (or None) is
    called with its Simulation."""
    if not runs_simulation(sc):
        return Peak(False, "not run: no torque configured", duration), None
    spacing = 2.0 * math.pi / fastest / POINTS_PER_PERIOD
    n = int(min(MAX_POINTS, max(2001, math.ceil(duration / spacing) + 1)))
    n += (1 - n) % simulate.SEGMENTS                # whole segments: progress lines
    x0 = _initial(case)
    start = "the orbit frame at rest" if x0 is None else "the trim"
    try:
        S = simulate.simulate(sc, duration=duration, n=n, initial=x0,
                              initial_rate=None if x0 is not None else (0.0, 0.0, 0.0),
                              progress=progress)
    except (InputError, NumericalError) as e:
        return Peak(False, f"the nonlinear run stopped: {e}", duration), None
    if on_run is not None:
        on_run(S)
    a = np.abs(S.angles)
    out = np.nonzero(np.max(a, axis=1) > LINEAR_DOMAIN_RAD)[0]
    orbit = 2.0 * math.pi / sc.omega_0
    growth = None
    if S.t[-1] >= 2 * orbit:
        first, last = a[S.t <= orbit], a[S.t >= S.t[-1] - orbit]
        growth = tuple(float(v) for v in (last.max(axis=0) - first.max(axis=0))
                       / (S.t[-1] / orbit - 1.0))
    note = (f"continuous law on {'dynamics_full' if sc.general else 'dynamics'}, from "
            f"{start}, {n} points")
    first_out = (None, None) if not out.size else (
        float(S.t[out[0]]), AXES[int(np.argmax(a[out[0]]))])
    return (Peak(True, note, duration, first_out[0], growth, first_out[1]), a.max(axis=0))


def _constant(case):
    """The trim's attitude (the constant part's steady state), or None."""
    if case is None or case.loop is None:
        return None
    return np.asarray(case.loop.trim.attitude, float)


def _findings(sc, stable, pairs, case, bound, periodic, peak):
    """The verdict codes that apply (:data:`VERDICTS` order)."""
    f = []
    if not stable:
        f.append("unstable")
    if bound is not None and np.max(bound) > LINEAR_DOMAIN_RAD:
        f.append("outside_linear_domain")
    if peak.left_linear_domain_at is not None:
        f.append("run_left_domain")
    if periodic and (not pairs or not all(trims.settles(z) for z in pairs)):
        f.append("not_settled")
    if case is not None and case.loop is not None and not case.loop.trim.equilibrium:
        f.append("momentum_drift")
    if not environment.configured(sc.plant) and not sc.gravity_gradient:
        f.append("no_torque")
    elif not f:
        f.append("bounded")
    return sorted(f, key=VERDICTS.index)


def pointing_section(sc, trim_case=None, progress=None, on_run=None):
    """The :class:`PointingSection` of the spacecraft ``sc``.

    Parameters
    ----------
    sc : Spacecraft
    trim_case : derive.analysis.report.analyze.TrimCase, optional
        The configured case of ``analyze``'s trim section (the constant
        part's steady state); None: no trim (the constant part unknown).
    progress : callable, optional
        One line of text per segment of a long nonlinear run.
    on_run : callable, optional
        Called with the nonlinear run's Simulation (when one is flown:
        :func:`runs_simulation`).
    """
    resp = pointing_tf.disturbance_response(sc.plant, sc.design)
    Gw = resp.at(sc.omega_0)
    cl = _exact_loop(sc)
    ms = _closed_loop_modes(sc, cl)
    stable = all(m.pole.real < 0 for m in ms)
    slow = max(ms, key=lambda m: (m.pole.real, m.pole.imag))
    pair = _upper(ms)
    duration = duration_of(sc)
    P = environment.orbit_phasor(sc.plant)
    periodic = np.abs(Gw @ P)
    has_periodic = bool(np.any(P != 0))
    constant = _constant(trim_case)
    bound = None if constant is None or not stable else np.abs(constant) + periodic
    fastest = max(abs(m.pole) for m in ms)
    peak, peaks = _peak(sc, trim_case, duration, fastest, progress, on_run)
    axes = {a: PointingAxis(None if constant is None else float(constant[i]),
                            float(periodic[i]),
                            None if bound is None else float(bound[i]),
                            None if peaks is None else float(peaks[i]))
            for i, a in enumerate(AXES)}
    buildup = (None if pair is None or not has_periodic else
               tuple(float(v) * abs(pair - 1j * sc.omega_0) for v in periodic))
    tpair = None if trim_case is None or trim_case.loop is None else trim_case.loop.orbit_pair
    pairs = [z for z in (pair, tpair) if z is not None]
    found = _findings(sc, stable, pairs, trim_case, bound, has_periodic, peak)
    sec = dict(configured=environment.configured(sc.plant),
               model="linear_model_full" if sc.general else "linear_model",
               outputs=tuple(AXES), inputs=tuple(pointing_tf.INPUTS),
               dc_gain=_matrix(resp.dc_gain()), gain_at_omega_0=_matrix(np.abs(Gw)),
               gain_at_nutation=_matrix(nutation_gain(sc, resp, cl)),
               environment=_environment_json(sc), stable=bool(stable),
               orbit_pair=None if pair is None else _pole_json(pair, "orbit-rate", duration),
               orbit_pair_trim=None if tpair is None else _pole_json(tpair, "orbit-rate",
                                                                     duration),
               slowest_mode={**_pole_json(slow.pole, slow.name, duration),
                             "marginal": bool(not stable and marginal(cl, slow.pole))},
               buildup_rate=buildup,
               momentum_drift_rate=None if trim_case is None or trim_case.loop is None
               else float(trim_case.loop.trim.hdot),
               duration=duration,
               duration_orbits=duration * sc.omega_0 / (2.0 * math.pi), axes=axes, peak=peak,
               linear_domain_rad=LINEAR_DOMAIN_RAD, tilt=_tilt_note(sc))
    sec["verdict"] = {"code": found[0], "findings": found,
                      "text": verdict_lines(sc, found, sec, pairs, bound)}
    return PointingSection(**sec)


# --------------------------------------------------------------------------
# Text
# --------------------------------------------------------------------------

#: ``(seconds, unit)`` of :func:`span_text`, largest first: a span is also
#: given in the largest unit of which it is at least one (years from a year).
SPAN_UNITS = ((trims.YEAR_S, "years"), (86400.0, "days"), (3600.0, "hours"),
              (60.0, "minutes"))


def span_text(t):
    """A time span ``t`` (s) as text: seconds, and beside them the span in
    the largest unit of :data:`SPAN_UNITS` it reaches (none below a minute):
    ``"3.48e+03 s (58 minutes)"``, ``"1.49e+07 s (172 days)"``."""
    for size, unit in SPAN_UNITS:
        if abs(t) >= size:
            return f"{t:.3g} s ({t / size:.3g} {unit})"
    return f"{t:.3g} s"


def _pair_text(z, duration):
    tc = trims.time_constant(z)
    zeta = -z.real / abs(z)
    if tc is None:
        return f"{z.imag:.6e} rad/s, on the imaginary axis: it never settles"
    if tc < 0:
        return f"{z.imag:.6e} rad/s, GROWING, e-folding time {span_text(-tc)}"
    where = ("settles" if trims.settles(z) else "does NOT settle")
    return (f"{z.imag:.6e} rad/s, damping ratio {zeta:.3g}, time constant {span_text(tc)}: "
            f"{where} within {trims.HORIZON_YEARS:g} years")


def verdict_lines(sc, found, sec, pairs, bound):
    """One sentence per verdict code in ``found`` (:data:`VERDICTS`);
    ``pairs``: the orbit-rate pair's upper pole with ``h`` held, then about
    the trim (either may be missing)."""
    pair = pairs[0] if pairs else None
    u = sc.unit_labels["torque"]
    orbit = 2.0 * math.pi / sc.omega_0
    L = []
    for code in found:
        if code == "unstable":
            z = complex(*sec["slowest_mode"]["pole"])
            how = ("is marginal (exactly on the imaginary axis: it neither decays nor grows)"
                   if sec["slowest_mode"]["marginal"] else "grows")
            L.append("the combined closed loop (the linear model, h held) is NOT asymptotically "
                     f"stable: its {sec['slowest_mode']['mode']} mode {z.real:.4g} "
                     f"{'+' if z.imag >= 0 else '-'} {abs(z.imag):.4g} i 1/s {how}, so the "
                     "response to a torque has no steady state")
        elif code == "outside_linear_domain":
            i = int(np.argmax(bound))
            L.append(f"the steady state (constant + orbit-periodic amplitude) reaches "
                     f"{bound[i]:.3g} rad ({math.degrees(bound[i]):.3g} deg) in {AXES[i]}: "
                     f"outside the linear model's domain ({LINEAR_DOMAIN_RAD:.3g} rad), where "
                     "these linear numbers do not hold")
        elif code == "run_left_domain":
            t = sec["peak"].left_linear_domain_at
            L.append(f"the nonlinear run leaves the linear model's domain in "
                     f"{sec['peak'].left_linear_domain_axis} at t = {t:.6g} s "
                     f"({t / orbit:.3g} orbits): its peak is not what the linear numbers predict")
        elif code == "not_settled":
            if pair is None:
                L.append("no closed-loop mode is named orbit-rate: the orbit-periodic response "
                         "is not resolved")
                continue
            slow = max(pairs, key=lambda z: z.real)
            tc = trims.time_constant(slow)
            rate = sec["buildup_rate"]
            L.append(f"the orbit-periodic torque drives the orbit-rate pair, "
                     f"{abs(pair.imag - sc.omega_0):.3g} rad/s from omega_0, whose time constant "
                     + ("is infinite (on the imaginary axis)" if tc is None else
                        f"is {span_text(tc)}" if tc > 0 else f"is negative (it grows: "
                        f"{span_text(-tc)})")
                     + f": its steady amplitude is not reached within {trims.HORIZON_YEARS:g} "
                     f"years; from rest the response builds up at about "
                     f"{rate[0] * orbit:.3g} (psi), {rate[1] * orbit:.3g} (phi) rad per orbit")
        elif code == "momentum_drift":
            hd = sec["momentum_drift_rate"]
            L.append(f"no equilibrium at constant wheel momentum (the pitch torque at the trim): "
                     f"the momentum drifts at {hd:.3g} {u}, {hd * trims.YEAR_S:.3g} "
                     f"{sc.unit_labels['momentum']} per year (to be unloaded)")
        elif code == "bounded":
            L.append("bounded: the steady state is reached within the mission"
                     + ("" if pair is None else f" (orbit-rate pair time constant "
                                                f"{span_text(trims.time_constant(pair))})"))
        elif code == "no_torque":
            L.append(f"no environmental torque configured (gravity gradient off): the gains per "
                     f"unit torque ({u}) only")
    return L


def _gain_rows(label, G, width=12):
    rows = []
    for i, a in enumerate(AXES):
        vals = "".join(f"{'unbounded' if v is None else f'{v:.4e}':>{width}}" for v in G[i])
        rows.append(f"    {label if i == 0 else '':<14}{a:<7}{vals}")
    return rows


def format_lines(sec, ul):
    """The text of a :class:`PointingSection` (``ul``: the unit labels)."""
    if sec is None:
        return []
    env = sec.environment
    u = ul["torque"]
    L = ["", f"Pointing under the environment (beyond the paper): the combined law on {sec.model}",
         f"  gravity gradient {'on' if env['gravity_gradient'] else 'off'}; body torque "
         f"{env['torque']} {u}; inertially fixed torque {env['inertial_torque']} {u} "
         f"(orbit-normal {env['orbit_normal_torque']:g}, in-plane {env['in_plane_torque']:g})",
         f"  |angle / torque| (rad per {u}){'Tx':>{12 + 0}}{'Ty':>12}{'Tz':>12}"]
    L += _gain_rows("DC", sec.dc_gain) + _gain_rows("at omega_0", sec.gain_at_omega_0)
    L += _gain_rows("at nutation", sec.gain_at_nutation)
    if sec.orbit_pair is not None:
        z = complex(*sec.orbit_pair["pole"])
        L.append(f"  orbit-rate pair (linear model, h held): {_pair_text(z, sec.duration)}")
    if sec.orbit_pair_trim is not None:
        z = complex(*sec.orbit_pair_trim["pole"])
        L.append(f"  orbit-rate pair about the trim (wheel momentum a state): "
                 f"{_pair_text(z, sec.duration)}")
    L.append(f"  per axis (rad)   {'constant':>12}{'orbit-periodic':>16}{'steady bound':>14}"
             f"{'peak':>12}   (peak: nonlinear, {sec.duration_orbits:.3g} orbits)")
    g = (lambda v: "-" if v is None else f"{v:.4e}")
    for a, ax in sec.axes.items():
        L.append(f"    {a:<14}{g(ax.constant):>12}{g(ax.periodic_amplitude):>16}"
                 f"{g(ax.steady_state_bound):>14}{g(ax.peak):>12}")
    pk = sec.peak
    L.append(f"  nonlinear run ({sec.duration:.6g} s): {pk.note}")
    if pk.left_linear_domain_at is not None:
        L.append(f"    it left the linear model's domain ({LINEAR_DOMAIN_RAD:.3g} rad) in "
                 f"{pk.left_linear_domain_axis} at t = {pk.left_linear_domain_at:.6g} s")
    if pk.growth_per_orbit is not None and sec.peak.computed:
        gr = pk.growth_per_orbit
        L.append(f"    growth of the largest |angle| from its first orbit to its last: "
                 f"psi {gr[0]:.3g}, phi {gr[1]:.3g}, theta {gr[2]:.3g} rad per orbit")
    if sec.tilt:
        L.append(f"  {sec.tilt}")
    L += [f"  verdict: {line}" for line in sec.verdict["text"]]
    return L
