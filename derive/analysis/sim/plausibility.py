"""Plausibility of a spacecraft and of a run: values the rules of
:mod:`derive.model.validity` accept but that are most likely a slip (a unit
typed wrong) or a design the flight law cannot fly as analysed. Each finding
is one line of text naming the value, the rule and the bound; the command
line prints them as warnings (``--strict``: an error).

* The orbit (:func:`orbit_warnings`): the circular Earth orbit of the rate
  ``omega_0``, radius ``(mu / omega_0^2)^(1/3)``, between
  :data:`MIN_ALTITUDE_KM` of altitude and :data:`MAX_RADIUS_KM` (GEO + 10 %).
* The sample time (:func:`frequency_warnings`): the open-loop nutation
  frequency and every closed-loop pole ``|s|`` of the configured design at
  most :data:`NYQUIST_FRACTION` of the Nyquist frequency ``pi / dt``.
* The wheel command (:func:`saturation_warnings`): a sampled run whose
  command reached its limit ``hdot_max`` (the analysis is linear, the
  clipped law is not).
"""
import math

import numpy as np

from derive.analysis.loops import locus, loops, modes
from derive.analysis.plant.config import MU_EARTH_KM3_S2, R_EARTH_KM
from derive.analysis.sim import simulate

#: Lowest altitude (km) without a warning: below it atmospheric drag decays a
#: circular orbit within days.
MIN_ALTITUDE_KM = 160.0
#: The sidereal day (s): the period of the geostationary orbit.
SIDEREAL_DAY_S = 86164.0905
#: Radius of the geostationary orbit (km), from the Earth's gravitational
#: parameter and the sidereal day (42164 km).
GEO_RADIUS_KM = (MU_EARTH_KM3_S2 * (SIDEREAL_DAY_S / (2.0 * math.pi)) ** 2) ** (1.0 / 3.0)
#: Largest orbit radius (km) without a warning: GEO + 10 %; beyond it no
#: Earth orbit of a bias-momentum mission (the Moon is at 384400 km: an
#: altitude typed in metres lands there).
MAX_RADIUS_KM = 1.10 * GEO_RADIUS_KM
#: A sampled law follows a mode as analysed (continuous) up to this fraction
#: of its Nyquist frequency ``pi / dt`` (a fifth: 10 samples per period).
NYQUIST_FRACTION = 0.2


def orbit_radius_km(omega_0):
    """Radius (km) of the circular Earth orbit of rate ``omega_0`` (rad/s)."""
    return (MU_EARTH_KM3_S2 / omega_0 ** 2) ** (1.0 / 3.0)


def orbit_warnings(sc):
    """The orbit of ``sc`` outside :data:`MIN_ALTITUDE_KM` altitude to
    :data:`MAX_RADIUS_KM` radius: a list of at most one line."""
    r = orbit_radius_km(sc.omega_0)
    alt = r - R_EARTH_KM
    if MIN_ALTITUDE_KM <= alt and r <= MAX_RADIUS_KM:
        return []
    orbit = (f"[orbit] omega_0 = {sc.omega_0:.6g} rad/s is a circular Earth orbit of "
             f"altitude {alt:.6g} km (radius {r:.6g} km)")
    if alt < MIN_ALTITUDE_KM:
        return [f"{orbit}, below the lowest altitude {MIN_ALTITUDE_KM:g} km (drag decays "
                "such an orbit within days)"]
    return [f"{orbit}, beyond {MAX_RADIUS_KM:.6g} km (the geostationary radius "
            f"{GEO_RADIUS_KM:.6g} km + 10 %); [orbit] altitude is in km"]


def sample_time(sc):
    """The sample time (s) of the flight law for ``sc``: the configured one
    (``sc.dt``, when the spacecraft carries one) or the default
    :func:`derive.analysis.sim.simulate.default_dt` of the configured design;
    None when that cannot be computed in double precision. The default is
    1/20 of the loop's shortest period, twice as fine as the bound of
    :func:`frequency_warnings` at the design it comes from: that rule bites
    on a sample time configured or given, not on the default."""
    dt = getattr(sc, "dt", None)
    if dt is not None:
        return float(dt)
    with np.errstate(all="ignore"):
        try:
            return simulate.default_dt(sc)
        except (ValueError, np.linalg.LinAlgError):
            return None


def closed_loop_poles(sc):
    """The closed-loop poles of the configured design on the nominal plant
    (the general model's ``pf`` when ``sc.general``; the tilt loop's
    polynomial when the design has tilt gains); None when they cannot be
    computed in double precision (gains at the ends of the accepted range)."""
    p = [sc.pf if sc.general else sc.p]
    g = [sc.design[n] for n in ("kp", "kd", "k", "knut", "tau1", "tau2")]
    c = (loops.tilt_any(p, sc.h, sc.eta, *g, sc.ktp, sc.ktd) if sc.design.tilt
         else loops.combined_any(p, sc.h, sc.eta, *g))
    with np.errstate(all="ignore"):
        try:
            r = locus.batch_roots(c)[0]
        except (ValueError, np.linalg.LinAlgError):
            return None
    return r if np.all(np.isfinite(r)) else None


def frequency_warnings(sc, dt):
    """The open-loop nutation frequency and the fastest closed-loop pole of
    the configured design above :data:`NYQUIST_FRACTION` of ``pi / dt``: a
    list of at most one line naming each value above the bound."""
    bound = NYQUIST_FRACTION * math.pi / dt
    above = []
    w_nut = modes.nutation_frequency(sc)
    if w_nut > bound:
        above.append(f"the open-loop nutation frequency {w_nut:.4g} rad/s (|h| = "
                     f"{abs(sc.h):g} {sc.unit_labels['momentum']}, |h| / sqrt(Ix Iy) = "
                     f"{abs(sc.h) / math.sqrt(sc.Ix * sc.Iy):.4g} rad/s)")
    poles = closed_loop_poles(sc)
    fast = 0.0 if poles is None or not poles.size else float(np.max(np.abs(poles)))
    if fast > bound:
        above.append(f"the fastest closed-loop pole of the configured design, |s| = "
                     f"{fast:.4g} rad/s,")
    if not above:
        return []
    return [f"{' and '.join(above)} {'is' if len(above) == 1 else 'are'} above a fifth of "
            f"the Nyquist frequency of the sample time dt = {dt:.4g} s (pi / dt / 5 = "
            f"{bound:.4g} rad/s): the sampled law cannot follow "
            f"{'it' if len(above) == 1 else 'them'} as analysed"]


def check(sc, dt=None):
    """Every warning about ``sc`` before a run: the orbit and, at the sample
    time ``dt`` (default :func:`sample_time`; none when it has none), the
    frequencies; each line
    ``"SOURCE: ..."`` (``sc.source``, the file)."""
    dt = sample_time(sc) if dt is None else dt
    lines = orbit_warnings(sc) + ([] if dt is None else frequency_warnings(sc, dt))
    return [f"{sc.source}: {line}" for line in lines]


def saturation_warnings(sc, run, what="the design"):
    """A sampled run whose wheel command reached its limit: ``run`` a
    :class:`~derive.analysis.sim.simulate.Simulation` or a
    :func:`~derive.analysis.sim.simulate.check_sampled` result (None: not
    flown); ``what`` names the design. A list of at most one line."""
    get = run.get if isinstance(run, dict) else (lambda n: getattr(run, n, None))
    if run is None or not get("saturated"):
        return []
    unit = sc.unit_labels["torque"]
    return [f"{sc.source}: {what}'s wheel command saturates on the sampled law: |h_dot| "
            f"reaches the limit hdot_max = {get('hdot_max'):.4g} {unit}, where the linear "
            "analysis does not hold"]
