"""``python -m derive analyze``: the design numbers of one spacecraft.

Open-loop modes (22), the closed-loop poles and damping of (31) and (41), the
sign of ``k`` that damps nutation (sensitivity of the nutation root at
``k = 0``, :func:`derive.model.closed_loop.damping_sign`), and the exact
stability ranges: the ``k`` interval of (31) at the given ``KP, KD`` and the
critical ``K_nut`` of (41) at the given ``tau1, tau2``, from the Hurwitz
determinants of the characteristic polynomials (:mod:`derive.model.stability`).

The polynomials are the generated CasADi functions replayed in exact
rational arithmetic (:mod:`derive.analysis.loops.exact`); poles are
:func:`derive.model.numeric.roots` of those exact polynomials (deterministic).
Every pole and every boundary crossing is named from its eigenvector
(:mod:`derive.analysis.loops.modes`: participation of the yaw/roll, pitch and
network states), and the nutation root whose sensitivity gives the sign of
``k`` is the one named "nutation" at ``k = 0``. When ``dCL/dk`` of (31)
vanishes identically (``Ixz = 0`` at ``eta = 0``: nothing couples nutation
to the wheel) no sign is reported, and the reason is (``k_damping_reason``).
"""
import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
import sympy as sp

from derive.errors import InputError, NumericalError
from derive.model import closed_loop, numeric, paper, stability
from derive.model.symbols import k as K, knut as KNUT, s as S
from derive.analysis.plant import equilibrium
from derive.analysis.loops import exact
from derive.analysis.loops import modes
from derive.analysis.report import flight_params
from derive.analysis.report import margins_section as msec
from derive.analysis.report import pointing as points
from derive.analysis.loops import trim as trims
from derive.analysis.sim import history as hist
from derive.analysis.plant.types import Design, Plant, Record
from derive.analysis.design import regions


def _pair(z):
    return [float(z.real), float(z.imag)]


def _zeta(z):
    m = abs(z)
    return None if m == 0 else float(-z.real / m) + 0.0   # + 0.0: no -0.0


def _finite(v):
    return None if v is None or not math.isfinite(v) else float(v)


def _interval(iv):
    return None if iv is None else [_finite(iv[0]) if math.isfinite(iv[0]) else None,
                                    _finite(iv[1]) if math.isfinite(iv[1]) else None]


# --------------------------------------------------------------------------
# The result: typed, frozen records; to_json() is the JSON of analyze --json
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class OrbitPair:
    """The upper pole of the orbit-rate pair of a closed loop."""
    pole: complex

    @property
    def real_part(self):
        return float(self.pole.real)

    @property
    def time_constant(self):
        """``-1 / Re s`` (s); None on the imaginary axis; negative when it grows."""
        return None if self.pole.real == 0 else float(-1.0 / self.pole.real)

    def to_json(self):
        return {"pole": _pair(self.pole), "real_part": self.real_part,
                "time_constant": self.time_constant}


@dataclass(frozen=True)
class GainBoundary:
    """A real root ``value`` of a stability condition of the loop in
    ``gain`` (:class:`derive.model.stability.Boundary`), with the name of the
    mode that crosses the imaginary axis there (from its eigenvector)."""
    gain: str
    value: float
    conditions: list
    kind: str
    edge: bool
    crossing_frequency: Optional[float] = None
    mode: Optional[str] = None

    def to_json(self):
        d = {self.gain: self.value, "conditions": self.conditions, "kind": self.kind,
             "edge": self.edge}
        if self.crossing_frequency is not None:
            d["crossing_frequency"] = self.crossing_frequency
            d["mode"] = self.mode
        return d


@dataclass(frozen=True)
class GainSet:
    """The exact stable set of a loop in one gain (Hurwitz, (31) in ``k``,
    (41) in ``K_nut``): open ``intervals`` (``+-inf`` for an unbounded end),
    the ``range`` containing the design's value (or
    :func:`derive.model.stability.pick_interval`'s choice; None when empty),
    every ``boundaries`` candidate."""
    gain: str
    intervals: tuple
    range: Optional[tuple]
    boundaries: tuple

    def interval_ends(self):
        """The intervals as ``[lo, hi]`` lists, None for an unbounded end."""
        return [_interval(iv) for iv in self.intervals]

    def edges(self):
        """Sorted finite ends of the stable set (boundaries with ``edge``)."""
        return sorted({b.value for b in self.boundaries if b.edge})


@dataclass(frozen=True)
class KDamping:
    """The sign of ``k`` that damps nutation: sensitivity ``d s_nut / dk`` of
    the nutation root of (31) at ``k = 0``
    (:func:`derive.model.closed_loop.k_damping_sensitivity`), its sign (0 when
    none), whether ``k`` acts at all (``uncoupled``: ``dCL/dk = 0``
    identically) and why, whether small ``k`` of that sign is stable."""
    sign: int
    sensitivity: complex
    uncoupled: bool
    reason: str
    small_k_stable: bool
    nutation_pole_at_k0: complex


@dataclass(frozen=True, kw_only=True)
class _Loop:
    """A closed loop at the design: its poles named from their eigenvectors
    (:class:`derive.analysis.loops.modes.Mode`), exact stability, the orbit-rate
    pair, whether ``s^2 + omega_0^2`` divides the polynomial at gain 0."""
    modes: tuple
    stable: bool
    orbit_pair: Optional[OrbitPair]
    orbit_pair_on_axis_at_gain0: bool
    stable_set: GainSet

    @property
    def poles(self):
        return [m.pole for m in self.modes]

    def _poles_json(self):
        return {"poles": [_pair(m.pole) for m in self.modes],
                "damping_ratios": [_zeta(m.pole) for m in self.modes],
                "modes": [m.name for m in self.modes],
                "mode_participation": _shares(self.modes)}


@dataclass(frozen=True, kw_only=True)
class PDLoop(_Loop):
    """The PD + roll law (25)-(27), closed loop (31), at the design's ``k``."""
    kp: float
    kd: float
    k: float
    damping: KDamping

    def to_json(self):
        g, dmp = self.stable_set, self.damping
        return {"equation": "(31)", "kp": self.kp, "kd": self.kd, "k": self.k,
                **self._poles_json(),
                "stable": bool(self.stable),
                "orbit_pair": self.orbit_pair and self.orbit_pair.to_json(),
                "orbit_pair_on_axis_at_k0": self.orbit_pair_on_axis_at_gain0,
                "k_damping_sign": dmp.sign,
                "k_damping_sensitivity": _pair(dmp.sensitivity),
                "k_damping_uncoupled": bool(dmp.uncoupled),
                "k_damping_reason": dmp.reason,
                "k_damping_sign_small_k_stable": dmp.small_k_stable,
                "nutation_pole_at_k0": _pair(dmp.nutation_pole_at_k0),
                "k_stable_range": _interval(g.range),
                "k_stable_range_is_open": True,
                "k_stable_intervals": g.interval_ends(),
                "k_boundaries": [b.to_json() for b in g.boundaries]}


@dataclass(frozen=True, kw_only=True)
class NetworkLoop(_Loop):
    """The nutation network (37) with the PD law, closed loop (41), at the
    design's ``K_nut``; ``critical``: the critical ``K_nut`` (upper end of
    the stable interval grown from 0; ``inf`` when unbounded, None when there
    is none)."""
    knut: float
    tau1: float
    tau2: float
    kp: float
    kd: float
    critical: Optional[float]

    @property
    def critical_unbounded(self):
        return self.critical is not None and not math.isfinite(self.critical)

    def to_json(self):
        g = self.stable_set
        return {"equation": "(41)", "knut": self.knut, "tau1": self.tau1, "tau2": self.tau2,
                "kp": self.kp, "kd": self.kd,
                **self._poles_json(),
                "stable": bool(self.stable),
                "orbit_pair": self.orbit_pair and self.orbit_pair.to_json(),
                "orbit_pair_on_axis_at_knut0": self.orbit_pair_on_axis_at_gain0,
                "knut_critical": _finite(self.critical),
                "knut_critical_unbounded": self.critical_unbounded,
                "knut_stable_range": _interval(g.range),
                "knut_stable_intervals": g.interval_ends(),
                "knut_boundaries": [b.to_json() for b in g.boundaries]}


@dataclass(frozen=True)
class PaperNote(Record):
    """For the paper's spacecraft: its Table I nutation roots and its sign of ``k``."""
    table_I_Gamma: str
    table_I_Delta: str
    k_sign_stated: int


@dataclass(frozen=True)
class AnalysisResult(Record):
    """What :func:`analyze` returns.

    Attributes
    ----------
    plant : Plant
    source : str
        Where the spacecraft was read from.
    design : Design
    nutation_frequency : float
        Of the open loop (22) (rad/s), from its poles.
    nutation_frequency_estimate : float
        ``|h| / sqrt(Ix Iy)``.
    open_loop : tuple of Mode
        Poles of ``det P(s)`` (22), named.
    pd : PDLoop
        (31) at the design's ``k``, its stable ``k`` set, the damping sign.
    network : NetworkLoop
        (41) at the design's ``K_nut``, its stable set, the critical ``K_nut``.
    stability_rule : str
    paper : PaperNote or None
        For the paper's spacecraft only.
    orbit_frame : derive.analysis.plant.equilibrium.OrbitFrameHold or None
        For ``eta != 0`` only: what holds the orbit frame.
    controller : derive.analysis.report.flight_params.FlightController or None
        The ``bm_ctrl_params`` the flight code flies for this design, and
        the wheel's momentum limits.
    margins : derive.analysis.report.margins_section.MarginsSection or None
        Gain, phase and delay margins, nominal and over the box.

    ``to_json()`` is the object ``analyze --json`` prints (a contract);
    ``result["pd"]`` reads it.
    """
    plant: Plant
    source: str
    design: Design
    nutation_frequency: float
    nutation_frequency_estimate: float
    open_loop: tuple
    pd: PDLoop
    network: NetworkLoop
    stability_rule: str
    paper: Optional[PaperNote] = None
    orbit_frame: Optional[equilibrium.OrbitFrameHold] = None
    trim: Optional["TrimSection"] = None
    pointing: Optional[points.PointingSection] = None
    controller: Optional[flight_params.FlightController] = None
    margins: Optional[msec.MarginsSection] = None

    @property
    def orbit_rate(self):
        return float(self.plant.omega_0)

    @property
    def nutation_period(self):
        return float(2 * math.pi / self.nutation_frequency)

    def to_json(self):
        pl = self.plant
        out = {
            "spacecraft": {"name": pl.name, "source": self.source, "units": pl.units,
                           "Ix": pl.Ix, "Iy": pl.Iy, "Iz": pl.Iz, "Ixz": pl.Ixz,
                           "omega_0": pl.omega_0, "h": pl.h, "eta": pl.eta,
                           "Ixy": pl.Ixy, "Iyz": pl.Iyz,
                           "gravity_gradient": bool(pl.gravity_gradient)},
            "design": self.design.as_dict(),
            "orbit_rate": self.orbit_rate,
            "nutation_frequency": float(self.nutation_frequency),
            "nutation_period": self.nutation_period,
            "nutation_frequency_estimate": float(self.nutation_frequency_estimate),
            "open_loop_poles": [_pair(m.pole) for m in self.open_loop],
            "open_loop": _pole_rows(self.open_loop),
            "open_loop_mode_participation": _shares(self.open_loop),
            "pd": self.pd.to_json(),
            "nutation_network": self.network.to_json(),
            "stability_rule": self.stability_rule,
        }
        if self.paper is not None:
            out["paper"] = self.paper.to_json()
        if self.orbit_frame is not None:
            out["orbit_frame"] = self.orbit_frame.to_json()
        if self.trim is not None:
            out["trim"] = self.trim.to_json()
        if self.pointing is not None:
            out["pointing"] = self.pointing.to_json()
        if self.controller is not None:
            out["spacecraft"].update(h_min=self.controller.h_min, h_max=self.controller.h_max)
            out["controller"] = self.controller.to_json()
        if self.margins is not None:
            out["margins"] = self.margins.to_json()
        return out


@dataclass(frozen=True)
class TrimCase:
    """The combined law's closed-loop equilibrium (:func:`derive.analysis.loops.trim.trim`)
    with the gravity gradient on or off and the configured torques, the loop
    about it (:func:`~derive.analysis.loops.trim.linear_model_trim`) and, beside it,
    the poles about the orbit frame (roots of the exact
    ``charpoly_combined_full``)."""
    gravity_gradient: bool
    configured: bool
    loop: Optional[trims.TrimLoop]
    orbit_frame_poles: tuple
    error: Optional[str] = None

    def to_json(self):
        lp = self.loop
        if lp is None:
            return {"gravity_gradient": self.gravity_gradient, "configured": self.configured,
                    "error": self.error,
                    "orbit_frame_poles": [_pair(z) for z in self.orbit_frame_poles]}
        op = lp.orbit_pair
        slow = lp.slowest
        return {"gravity_gradient": self.gravity_gradient, "configured": self.configured,
                **lp.trim.to_json(),
                "poles": [_pair(z) for z in lp.poles], "modes": list(lp.names),
                "damping_ratios": [_zeta(z) for z in lp.poles],
                "orbit_frame_poles": [_pair(z) for z in self.orbit_frame_poles],
                "poles_h_held": [_pair(z) for z in lp.poles_h_held],
                "slowest_mode": trims.pole_json(slow, lp.names[lp.poles.index(slow)]),
                "orbit_pair": None if op is None else trims.pole_json(op, "orbit-rate")}


@dataclass(frozen=True)
class TrimSection(Record):
    """The ``trim`` object of ``analyze --json``: the environment as
    configured, the mission horizon of "settles", and a :class:`TrimCase`
    without and with the gravity gradient."""
    gravity_gradient: bool
    torque: tuple
    inertial_torque: tuple
    orbit_normal_torque: float
    horizon_years: float
    settle_time_constants: float
    cases: tuple


def trim_section(sc):
    """The :class:`TrimSection` of ``sc``: its trim (combined law, pitch
    reference 0, the configured torques) with gravity gradient off and on,
    the poles about each beside those about the orbit frame."""
    cases = []
    for gg in (False, True):
        pf = sc.pf[:7] + [1.0 if gg else 0.0]
        try:
            loop, err = trims.linear_model_trim(pf, sc.h, sc.eta, sc.torque, sc.design,
                                                sc.plant.orbit_normal_torque), None
        except NumericalError as e:
            loop, err = None, str(e)
        cl = exact.charpoly_combined_full(pf, sc.h, sc.eta, sc.kp, sc.kd, sc.k, sc.knut,
                                          sc.tau1, sc.tau2)
        cases.append(TrimCase(gg, gg == sc.gravity_gradient, loop, tuple(_poles(cl)), err))
    return TrimSection(bool(sc.gravity_gradient), tuple(sc.torque), tuple(sc.inertial_torque),
                       sc.plant.orbit_normal_torque, trims.HORIZON_YEARS,
                       trims.SETTLE_TIME_CONSTANTS, tuple(cases))


# --------------------------------------------------------------------------
# The computation
# --------------------------------------------------------------------------

def _crossing_mode(sc, loop, gain, value, freq, omega_nut):
    """Name (from the eigenvector, :mod:`modes`) of the pole that crosses the
    imaginary axis at ``+- i freq`` when the gain ``gain`` of ``loop`` is ``value``."""
    A = modes.state_matrix(sc, loop, **{gain: float(value)})
    lam = np.linalg.eigvals(A)
    z = lam[np.argmin(np.abs(lam - 1j * abs(freq)))]
    return modes.label(sc, [z], loop, omega_nut, **{gain: float(value)})[0].name


def _boundaries(sc, res, gain, loop, omega_nut):
    out = []
    for b in res.boundaries:
        mode = None
        if b.crossing_frequency is not None:
            mode = ("real root through s = 0" if b.kind == "zero root" else
                    _crossing_mode(sc, loop, gain, b.value, b.crossing_frequency, omega_nut))
        out.append(GainBoundary(gain, b.value, b.conditions, b.kind, b.edge,
                                b.crossing_frequency, mode))
    return tuple(out)


def _gain_set(sc, res, gain, loop, omega_nut, value):
    """The :class:`GainSet` of the exact stable set ``res`` of ``loop`` in ``gain``."""
    return GainSet(gain, tuple(res.intervals), stability.pick_interval(res, value),
                   _boundaries(sc, res, gain, loop, omega_nut))


def _poles(expr):
    rs = numeric.roots(expr, {})
    return sorted(rs, key=lambda z: (-abs(z), z.imag))


def _pole_rows(ms):
    return [{"pole": _pair(m.pole), "damping_ratio": _zeta(m.pole), "mode": m.name}
            for m in ms]


def _shares(ms):
    return [dict(zip(("yaw_roll", "pitch", "network"), m.shares)) for m in ms]


def _orbit_pair(ms):
    o = [m.pole for m in ms if m.name == "orbit-rate" and m.pole.imag > 0]
    return OrbitPair(o[0]) if o else None


def _on_axis(sc, expr):
    """Exact: does ``s^2 + omega_0^2`` divide the polynomial ``expr``?"""
    w0 = exact.exact_number(sc.omega_0)
    return bool(sp.rem(sp.Poly(sp.expand(expr), S), sp.Poly(S**2 + w0**2, S)).is_zero)


def _sign_reason(sc, sign, uncoupled):
    """Why the sign of ``k`` that damps nutation is what it is (one line)."""
    if uncoupled:
        if sc.kp == 0 and sc.kd == 0:
            return ("k does not act on (31): it multiplies KP + KD s = 0, so no sign of k "
                    "damps nutation")
        return (f"{regions.uncoupled_reason(sc)}; d CL/dk = 0 identically in "
                "(31), so k moves no pole and no sign of k damps nutation")
    if sign == 0:
        return "d Re s_nut / dk = 0 at k = 0 (to double precision): no sign is preferred"
    return (f"d Re s_nut / dk {'<' if sign > 0 else '>'} 0 at k = 0: small k of sign "
            f"{sign:+d} moves the nutation pair left")


def _is_paper_spacecraft(sc):
    ref = paper.TABLE_I_PARAMETERS
    return all(math.isclose(float(getattr(sc, n)), float(ref[n]), rel_tol=1e-12)
               for n in ("Ix", "Iy", "Iz", "Ixz", "h", "omega_0")) and sc.eta == 0


def _k_damping(sc, cl31, res31, omega_nut):
    """The :class:`KDamping` of (31) (``cl31``, ``k`` free; ``res31`` its
    stable ``k`` set): the nutation root at ``k = 0`` is the one named
    "nutation" from its eigenvector. When ``dCL/dk = (KP + KD s)`` (roll
    numerator) vanishes identically, nothing couples nutation to the wheel
    and no sign is reported."""
    uncoupled = sp.expand(sp.diff(cl31, K)) == 0
    nut0 = modes.find(sc, _poles(cl31.subs(K, 0)), "pd", "nutation", omega_nut, k=0.0)
    dsign = closed_loop.damping_sign(cl31, K, omega_nut if nut0 is None else abs(nut0.imag))
    sens, root0, sign = dsign.sensitivity, dsign.root, dsign.sign
    nz = [abs(b.value) for b in res31.boundaries if b.value != 0]
    tiny = sp.Rational(min(nz) / 1000 if nz else 1e-6).limit_denominator(10**12)
    sign_ok = bool(sign != 0 and res31.contains(sign * tiny))
    return KDamping(sign, sens, bool(uncoupled), _sign_reason(sc, sign, uncoupled), sign_ok,
                    root0)


def pd_loop(sc, omega_nut):
    """(31) of ``sc`` with ``k`` free: exact stable ``k`` set, the damping
    sign of ``k``, the poles at the design's ``k`` (a :class:`PDLoop`)."""
    cl31 = (exact.pd_full(sc.pf, sc.h, sc.eta, sc.kp, sc.kd, K, sc.tau1, sc.tau2)
            if sc.general else exact.charpoly_pd(sc.p, sc.h, sc.eta, sc.kp, sc.kd, K))
    res31 = stability.stable_gain_set(cl31, K)
    damping = _k_damping(sc, cl31, res31, omega_nut)
    k_val = exact.exact_number(sc.k)
    ms = tuple(modes.label(sc, _poles(cl31.subs(K, k_val)), "pd", omega_nut))
    return PDLoop(modes=ms, stable=bool(res31.contains(k_val)), orbit_pair=_orbit_pair(ms),
                  orbit_pair_on_axis_at_gain0=_on_axis(sc, cl31.subs(K, 0)),
                  stable_set=_gain_set(sc, res31, "k", "pd", omega_nut, sc.k),
                  kp=sc.kp, kd=sc.kd, k=sc.k, damping=damping)


def network_loop(sc, omega_nut):
    """(41) of ``sc`` with ``K_nut`` free: exact stable set, the critical
    ``K_nut``, the poles at the design's ``K_nut`` (a :class:`NetworkLoop`)."""
    cl41 = (exact.charpoly_combined_full(sc.pf, sc.h, sc.eta, sc.kp, sc.kd, 0, KNUT, sc.tau1,
                                         sc.tau2) if sc.general else
            exact.charpoly_nutation(sc.p, sc.h, sc.eta, sc.kp, sc.kd, KNUT, sc.tau1, sc.tau2))
    res41 = stability.stable_gain_set(cl41, KNUT)
    kn_val = exact.exact_number(sc.knut)
    ms = tuple(modes.label(sc, _poles(cl41.subs(KNUT, kn_val)), "nutation", omega_nut))
    return NetworkLoop(modes=ms, stable=bool(res41.contains(kn_val)),
                       orbit_pair=_orbit_pair(ms),
                       orbit_pair_on_axis_at_gain0=_on_axis(sc, cl41.subs(KNUT, 0)),
                       stable_set=_gain_set(sc, res41, "knut", "nutation", omega_nut, sc.knut),
                       knut=sc.knut, tau1=sc.tau1, tau2=sc.tau2, kp=sc.kp, kd=sc.kd,
                       critical=stability.critical_from(res41))


def stability_rule(pd, nn):
    """The rule text (:data:`derive.model.stability.RULE_HURWITZ`) and what
    the exact division found at zero gain for these loops: whether
    ``s^2 + omega_0^2`` divides (31) at ``k = 0`` and (41) at ``K_nut = 0``
    (:func:`_on_axis`; the paper's model: both, gravity gradient or
    ``Ixy``, ``Iyz``: in general neither)."""
    on = [g for g, hit in (("k = 0 in (31)", pd.orbit_pair_on_axis_at_gain0),
                           ("K_nut = 0 in (41)", nn.orbit_pair_on_axis_at_gain0)) if hit]
    off = [g for g, hit in (("k = 0 in (31)", pd.orbit_pair_on_axis_at_gain0),
                            ("K_nut = 0 in (41)", nn.orbit_pair_on_axis_at_gain0)) if not hit]
    L = [stability.RULE_HURWITZ]
    if on:
        L.append(f"At {' and '.join(on)} s^2 + omega_0^2 divides the characteristic polynomial "
                 "exactly (checked by exact division): the orbit-rate pair is on the imaginary "
                 "axis (marginal, not asymptotically stable), so 0 is an open end of the range.")
    if off:
        L.append(f"At {' and '.join(off)} s^2 + omega_0^2 does not divide the characteristic "
                 "polynomial (checked by exact division): the orbit-rate pair is not at "
                 "+-i omega_0 there, and 0 is an end of the range only where a boundary "
                 "listed above says so.")
    return " ".join(L)


def _paper_note(sc):
    if not _is_paper_spacecraft(sc):
        return None
    text = lambda v: v[0] if isinstance(v, tuple) else v
    return PaperNote(text(paper.TABLE_I["Gamma"]), text(paper.TABLE_I["Delta"]),
                     paper.PAPER_K_SIGN)


def _history(sc, path, progress):
    """``analyze --history``: ``(on_run, written)`` -- the pointing run's
    writer (:mod:`derive.analysis.sim.history`) and the list of the paths it
    wrote; ``(None, [])`` without ``path``. The path is checked, and that
    there is a run to write (a configured torque), before any work."""
    if path is None:
        return None, []
    path, _ = hist.check_path(path, "--history")
    if not points.runs_simulation(sc):
        raise InputError(f"--history {path}: analyze flies no simulation for this spacecraft "
                         "(no [environment] torque configured); `python -m derive simulate` "
                         "writes the history of a run")
    written = []

    def on_run(run):
        written.append(hist.write(path, run, sc.units, title=f"{sc.name}, analyze pointing run"))
        if progress is not None:
            progress(f"history: wrote {path} ({hist.info(run, sc.units)})")
    return on_run, written


def analyze(sc, progress=None, history=None):
    """All numbers of ``analyze`` for the :class:`~derive.analysis.plant.config.Spacecraft` ``sc``.

    ``progress`` (a callable taking one line of text, or None) hears from the
    pointing section's long nonlinear run (:mod:`derive.analysis.report.pointing`).
    ``history`` (a ``.csv`` or ``.mat`` path, or None) receives that run's
    time history (:func:`derive.analysis.sim.history.write`); InputError up
    front when no run is flown (no torque), NumericalError when it stopped.

    Returns
    -------
    AnalysisResult
        Open loop (22), the loops (31) and (41) at the design with their
        exact stable gain sets; ``.to_json()`` is the JSON of ``analyze
        --json`` (poles as ``[re, im]`` pairs, rad/s).
    """
    on_run, written = _history(sc, history, progress)
    ol_poles = modes.open_loop_poles(sc)
    omega_nut = modes.nutation_frequency(poles=ol_poles)
    tr = trim_section(sc)
    configured = next(c for c in tr.cases if c.configured)
    pointing = points.pointing_section(sc, configured, progress, on_run)
    if history is not None and not written:
        raise NumericalError(f"--history {history}: not written: {pointing.peak.note}")
    pd, nn = pd_loop(sc, omega_nut), network_loop(sc, omega_nut)
    return AnalysisResult(
        plant=sc.plant, source=sc.source, design=sc.design,
        nutation_frequency=float(omega_nut),
        nutation_frequency_estimate=float(abs(sc.h) / math.sqrt(sc.Ix * sc.Iy)),
        open_loop=tuple(modes.label(sc, ol_poles, "open", omega_nut)),
        pd=pd, network=nn, stability_rule=stability_rule(pd, nn), paper=_paper_note(sc),
        # the eta-general loops are about the orbit frame held by the roll torque of c
        orbit_frame=equilibrium.orbit_frame_hold(sc) if sc.eta != 0 else None,
        trim=tr, pointing=pointing, controller=flight_params.flight_controller(sc),
        margins=msec.margins_section(sc))


# --------------------------------------------------------------------------
# Text table
# --------------------------------------------------------------------------

def _c(re, im, d=6):
    if im == 0:
        return f"{re: .{d}e}"
    return f"{re: .{d}e} ± {abs(im):.{d}e} i"


def _pole_table(ms, indent="    "):
    """Rows of the named poles ``ms`` (one row per conjugate pair)."""
    lines = [f"{indent}{'pole (1/s)':<34}{'damping':>10}   mode"]
    seen = set()
    for m in ms:
        re, im = _pair(m.pole)
        key = (re, abs(im))
        if key in seen and im != 0:
            continue
        seen.add(key)
        z = _zeta(m.pole)
        zs = "-" if z is None else f"{z:.4g}"
        lines.append(f"{indent}{_c(re, im):<34}{zs:>10}   {m.name}")
    return lines


def _g(v, d=6):
    return "unbounded" if v is None else f"{v:.{d}g}"


def _orbit_line(o):
    tc = o.time_constant
    if tc is None:
        what = "on the imaginary axis"
    elif tc > 0:
        what = f"decay time constant {points.span_text(tc)}"
    else:
        what = f"GROWS, e-folding time {points.span_text(-tc)}"
    return f"  orbit-rate pair real part {o.real_part:.4e} 1/s ({what})"


def _range(name, iv):
    lo, hi = _interval(iv)
    if lo is None and hi is None:
        return f"every {name}"
    if lo is None:
        return f"{name} < {hi:.9g}"
    if hi is None:
        return f"{name} > {lo:.9g}"
    return f"{lo:.9g} < {name} < {hi:.9g}"


def _boundary_lines(name, g):
    """The edges of the stable set ``g`` with the mode that crosses there."""
    return [f"    {name} = {b.value:<14.9g} {b.kind}: crossing at ±{b.crossing_frequency:.6e} i "
            f"({b.mode}; {', '.join(b.conditions)} = 0)" for b in g.boundaries if b.edge]


def _header_lines(r, ul):
    pl = r.plant
    model = ("general (full inertia tensor; the _full functions)" if pl.general
             else "the paper's (8)-(10)")
    return [f"{pl.name}  ({r.source})",
            f"  Ix {pl.Ix:g}  Iy {pl.Iy:g}  Iz {pl.Iz:g}  Ixz {pl.Ixz:g}  Ixy {pl.Ixy:g}"
            f"  Iyz {pl.Iyz:g} {ul['inertia']}"
            f"   omega_0 {pl.omega_0:.6g} rad/s   h {pl.h:g} {ul['momentum']}"
            f"   eta {pl.eta:g} rad",
            f"  gravity gradient {'on' if pl.gravity_gradient else 'off'}   model {model}",
            ""]


def _open_loop_lines(r):
    L = ["Open loop, Gamma (22) / det P(s)",
         f"  nutation frequency  {r.nutation_frequency:.6e} rad/s   period "
         f"{r.nutation_period:.1f} s   (|h|/sqrt(Ix Iy) = {r.nutation_frequency_estimate:.4e})"]
    if r.paper is not None:
        L.append(f"  paper, Table I: Gamma {r.paper.table_I_Gamma}; "
                 f"Delta {r.paper.table_I_Delta}")
    return L + _pole_table(r.open_loop)


def _k_sign_lines(r):
    """The sign of ``k`` that damps nutation, and what keeps it from working."""
    d = r.pd.damping
    if d.uncoupled:
        L = ["  sign of k that damps nutation: none   (d Re s_nut / dk = 0 exactly)",
             f"    {d.reason}"]
    else:
        L = [f"  sign of k that damps nutation: {d.sign:+d}   (d Re s_nut / dk = "
             f"{float(d.sensitivity.real):.4e} 1/s at k = 0)"]
        if not d.small_k_stable:
            L.append("    but small k of that sign is NOT asymptotically stable: another mode "
                     "(see the boundaries below) needs the other sign")
    if r.paper is not None and r.paper.k_sign_stated != d.sign:
        L.append(f"    the paper states {r.paper.k_sign_stated:+d}: with the equations as "
                 "printed (I13 = -Ixz, Ixz > 0) the opposite sign damps")
    return L


def _pd_lines(r, ul):
    pd = r.pd
    L = ["", f"PD + roll (31): kp {pd.kp:g} {ul['kp']}, kd {pd.kd:g} {ul['kd']}, k {pd.k:g}"]
    L += _pole_table(pd.modes)
    L.append(f"  asymptotically stable at k = {pd.k:g}: {'yes' if pd.stable else 'NO'}")
    if pd.orbit_pair:
        L.append(_orbit_line(pd.orbit_pair))
    L += _k_sign_lines(r)
    g = pd.stable_set
    if g.range is None:
        L.append("  no k makes (31) asymptotically stable at these kp, kd")
    else:
        L.append(f"  k range for asymptotic stability (exact, Hurwitz): {_range('k', g.range)}")
        if len(g.intervals) > 1:
            L.append(f"    all stable intervals: {g.interval_ends()}")
    return L + _boundary_lines("k", g)


def _network_lines(r, ul):
    nn = r.network
    L = ["", f"Nutation network (41): knut {nn.knut:g} {ul['knut']}, tau1 {nn.tau1:g} s, "
             f"tau2 {nn.tau2:g} s (kp, kd as above)"]
    L += _pole_table(nn.modes)
    L.append(f"  asymptotically stable at knut = {nn.knut:g}: {'yes' if nn.stable else 'NO'}")
    if nn.orbit_pair:
        L.append(_orbit_line(nn.orbit_pair))
    crit = _finite(nn.critical)
    if crit is None:
        L.append("  critical knut: " + ("none (stable for every knut > 0)"
                                        if nn.critical_unbounded else
                                        "none (small knut > 0 is not stable)"))
    else:
        L.append(f"  critical knut (exact, Hurwitz): {crit:.9g}   "
                 f"(stable for {_range('knut', nn.stable_set.range)})")
    return L + _boundary_lines("knut", nn.stable_set)


def _orbit_frame_lines(r, ul):
    of = r.orbit_frame
    if of is None:
        return []
    fa = of.free_attitude
    rest = ("no rest attitude found" if fa is None else
            f"rests at roll {fa[1]:.6g} rad, yaw {fa[0]:.6g} rad")
    return ["", "eta != 0: the loops above are about the orbit frame, held there by the constant",
            f"  roll torque {of.roll_torque:.6g} {ul['torque']} of c in (9); without it the "
            f"spacecraft {rest}"]


def _mode_line(label, z, name):
    tc = trims.time_constant(z)
    if tc is None:
        what = "on the imaginary axis: never settles"
    elif tc < 0:
        what = f"GROWS, e-folding time {points.span_text(-tc)}"
    else:
        yes = "settles" if trims.settles(z) else "does NOT settle"
        what = (f"time constant {points.span_text(tc)}: {yes} within "
                f"{trims.HORIZON_YEARS:g} years")
    return f"    {label} ({name}) {_c(z.real, z.imag, 4)}: {what}"


def _trim_case_lines(c, ul):
    tag = "with gravity gradient" if c.gravity_gradient else "without gravity gradient"
    head = f"  {tag}{' (configured)' if c.configured else ''}:"
    if c.loop is None:
        return [head, f"    {c.error}"]
    tr = c.loop.trim
    psi, phi, th = tr.attitude
    dg = tr.attitude_deg
    L = [head,
         f"    attitude  psi {psi: .6e}  phi {phi: .6e}  theta {th: .6e} rad",
         f"              psi {dg[0]: .6e}  phi {dg[1]: .6e}  theta {dg[2]: .6e} deg",
         f"    wheel command h_dot {tr.hdot:.4e} {ul['torque']}: " +
         ("an equilibrium (the momentum is constant)" if tr.equilibrium else
          "NO equilibrium at this h: the wheel momentum drifts at that rate"),
         f"    residual {tr.residual:.2e} (scaled |x'|; accepted {tr.tolerance:.2e})",
         f"    {'poles about the trim':<34}{'poles about the orbit frame':<34}mode"]
    left = [zo for zo in c.orbit_frame_poles if zo.imag >= 0]
    for z, n in zip(c.loop.poles, c.loop.names):
        if z.imag < 0:
            continue
        if n == "momentum" or not left:
            other = "-  (h held there)" if n == "momentum" else "-"
        else:
            zo = left.pop(int(np.argmin([abs(o - z) for o in left])))
            other = _c(zo.real, zo.imag, 4)
        L.append(f"    {_c(z.real, z.imag, 4):<34}{other:<34}{n}")
    slow = c.loop.slowest
    L.append(_mode_line("slowest mode", slow, c.loop.names[c.loop.poles.index(slow)]))
    return L


def _trim_lines(r, ul):
    t = r.trim
    if t is None:
        return []
    L = ["", "Trim: the closed-loop equilibrium of the combined law (pitch reference 0), "
             "dynamics_full;",
         "  the poles about it with the wheel momentum h a state (about the orbit frame: "
         "h held, as in (8)-(10))",
         f"  gravity gradient {'on' if t.gravity_gradient else 'off'} (configured); body torque "
         f"{list(t.torque)} {ul['torque']}; inertially fixed torque {list(t.inertial_torque)} "
         f"(constant orbit-normal part {t.orbit_normal_torque:g})"]
    for c in t.cases:
        L += _trim_case_lines(c, ul)
    return L


def format_table(r):
    """Readable text of an :class:`AnalysisResult` (:func:`analyze`)."""
    from derive.analysis.plant.config import UNITS
    ul = UNITS[r.plant.units]
    L = (_header_lines(r, ul) + _open_loop_lines(r) + _pd_lines(r, ul) + _network_lines(r, ul)
         + _orbit_frame_lines(r, ul) + _trim_lines(r, ul) + points.format_lines(r.pointing, ul)
         + (flight_params.format_lines(r.controller, ul) if r.controller else [])
         + msec.format_lines(r.margins) + ["", "Rule: " + r.stability_rule])
    return "\n".join(L)
