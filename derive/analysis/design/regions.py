"""The sign regions of ``tune`` and the search box of each: the signs of
``k`` and ``K_nut`` that damp nutation flip with those of ``Ixz`` and ``h``
(:data:`REGIONS`, :func:`regions_of`); the bounds of every search variable
(:func:`search_bounds`); the configured and the paper's designs as baselines."""
import math
from dataclasses import dataclass

import numpy as np

from derive.model import closed_loop, stability
from derive.errors import InputError
from derive.model.symbols import k as K, knut as KNUT
from derive.analysis.loops import modes
from derive.analysis.design import tune_pointing
from derive.analysis.design.tune_box import (TILT_SIGN_PAIRS, TILT_VARIABLES, Objective,
                                             configured_designs, corners, evaluate, exact31,
                                             exact41, nominal_box)
from derive.analysis.plant.types import Design, design_rows, designs_of
from derive.analysis.design.records import Baseline, _tc


def baselines(sc, box=None, objective=None):
    """The configured designs, scored like the tuned one: (31) with the
    configured ``k``; (31) with ``k`` of the sign that damps nutation (when
    it differs); (41) with the configured network (``k = 0``). A list of
    :class:`Baseline`; with ``objective`` pointing each also carries the
    pointing keys (:func:`derive.analysis.design.tune_pointing.entry_extras`, no
    tilt loop: the configured designs have none)."""
    items = configured_designs(sc)
    D = designs_of([d for _, d in items])
    zw, ok, _, dec = evaluate(sc, D, box, return_decay=True)
    zn, okn, _ = evaluate(sc, D, box=nominal_box(sc))
    extras = [{}] * len(items)
    if objective is not None and objective.name != "nutation":
        bobj = Objective(objective.name, objective.metric, False)
        extras = [tune_pointing.entry_extras(sc, row, None, corners(sc) if box is None else box,
                                             bobj)[1] for row in D]
    return [Baseline(name, d, float(z), bool(o), float(z0), bool(o0), _tc(dc), ex)
            for (name, d), z, o, z0, o0, dc, ex in zip(items, zw, ok, zn, okn, dec, extras)]


def uncoupled_reason(sc):
    """Why nothing couples nutation to the wheel at ``sc`` (one clause, for
    ``analyze`` and ``tune`` alike): the products of inertia that would and
    the pivot angle are zero, or, failing that, the roll response is."""
    prods = "Ixz = Ixy = Iyz = 0" if getattr(sc, "general", False) else "Ixz = 0"
    if sc.Ixz == 0 and sc.eta == 0 and getattr(sc, "Ixy", 0) == 0 and getattr(sc, "Iyz", 0) == 0:
        why = (f"{prods} and eta = 0, so the wheel torque does not reach roll: B(s) = 0 "
               "in (24)")
    else:
        why = "the roll response to the wheel torque is identically zero"
    return f"nothing couples nutation to the wheel ({why})"


def uncoupled(sc):
    """The reason (:func:`uncoupled_reason`) when neither gain of the combined
    law acts at the nominal plant -- ``d CL/dk`` of (31) and ``d CL/dK_nut``
    of (41) vanish identically (:func:`derive.model.closed_loop.damping_sign`,
    the test ``analyze`` reports as ``k_damping_uncoupled``) -- else None.
    Then no design damps the nominal plant's nutation, and the box holds the
    nominal plant: no design can be certified over it."""
    om = modes.nutation_frequency(sc)
    for cl, g in ((exact31(sc, K), K), (exact41(sc, KNUT), KNUT)):
        if not closed_loop.damping_sign(cl, g, om).uncoupled:
            return None
    return uncoupled_reason(sc)


def check_coupled(sc):
    """Raise :class:`~derive.errors.InputError` (one line) when
    :func:`uncoupled` finds that no gain of the combined law acts."""
    why = uncoupled(sc)
    if why is not None:
        raise InputError(f"tune: {why}: d CL/dk = 0 and d CL/dK_nut = 0 identically at the "
                         "nominal plant, so no gain moves the nutation pair and no design is "
                         "stable over the box; nothing to tune (analyze shows the loops)")


def _gain_scale(sc, gain):
    """The plant's scale of a gain: ``omega_nut / |d Re(s_nut) / dg|`` at
    ``g = 0``, the gain at which the first-order shift of the nutation pair
    of (31) (``g = k``) or (41) (``g = K_nut``) equals the nutation
    frequency, i.e. where the loop stops being a small correction of the
    nutation mode. Both loops are affine in their gain, so
    ``dCL/dg = CL(1) - CL(0)`` and ``ds/dg = -(dCL/dg)/(dCL/ds)`` at the
    nutation root of ``CL(0)`` (implicit differentiation). None when the gain
    does not move the nutation pair (e.g. ``Ixz = 0``: nothing couples
    nutation to the wheel)."""
    om = modes.nutation_frequency(sc)
    if gain == "k":
        cl, g = exact31(sc, K), K
    else:
        cl, g = exact41(sc, KNUT), KNUT
    d = closed_loop.damping_sign(cl, g, om)
    if d.uncoupled:
        return None
    rate = abs(d.sensitivity.real)
    scale = om / rate if rate > 0 else math.inf
    return scale if math.isfinite(scale) and scale > 0 else None


def _gain_extent(res, sc, gain):
    """Magnitude that sets the search range of a gain, and where it comes
    from: the largest finite non-zero end of an exact stable interval of the
    one-gain loop when there is one, else the plant's gain scale
    (:func:`_gain_scale`), else the configured value (or 1). On the general
    model (``sc.general``) an end where the orbit-rate pair crosses the axis
    (``|s| < 2 omega_0``) is not a scale of the gain: gravity gradient moves
    that crossing from ``g = 0`` (where it sits on the paper's model) to a
    tiny ``g`` of either sign, which would shrink the search to nothing."""
    orbit = set()
    if getattr(sc, "general", False):
        orbit = {float(b.value) for b in res.boundaries
                 if b.crossing_frequency is not None
                 and closed_loop.in_orbit_band(b.crossing_frequency, sc.omega_0)}
    ends = [abs(v) for iv in res.intervals for v in iv
            if math.isfinite(v) and v != 0 and float(v) not in orbit]
    if ends:
        return max(ends), "exact stability boundary"
    scale = _gain_scale(sc, gain)
    if scale is not None:
        return scale, "plant gain scale (stable range unbounded or empty)"
    return max(abs(getattr(sc, gain)), 1.0), "configured value (gain does not move nutation)"


#: Decades of |k| and |K_nut| searched below the top of their range.
DECADES = 4.5


def search_bounds(sc, tune_pd=False, detail=False):
    """Box of the search, scaled from the spacecraft.

    The magnitude of each loop gain, ``|k|`` and ``|K_nut|``, is searched on
    a log scale over ``DECADES`` decades below a top set from the model, the
    same for both signs (each sign is its own region, :data:`REGIONS`):

    * ``k``: 1.5 times the largest finite end of the exact stable ``k`` set
      of (31) at the nominal plant (``stability.stable_gain_set``), as
      before; ``K_nut``: 3 times that of (41) at the configured ``tau1, tau2``
      (the critical ``K_nut``).
    * When that stable set has no finite non-zero end (unbounded, e.g.
      ``0 < k < inf``, or empty), the end is replaced by the plant's gain
      scale ``omega_nut / |d Re(s_nut)/dg|`` at ``g = 0`` (:func:`_gain_scale`):
      the gain at which the loop's first-order effect on the nutation pair
      equals the nutation frequency. Beyond it the roll loop dominates the
      nutation mode; it is computed from the same loops, and for the paper's
      spacecraft, where both are defined, it is close to the exact ends
      (61.6 against 72.3 for ``k``, 9.3e4 against 6.5e4 for ``K_nut``). The
      exact boundaries of the combined law were not used: they depend on
      the very gains being searched, and are unbounded just as often.
    * ``tau1, tau2`` within a factor 30 of ``1/omega_nut``; ``KP, KD`` (with
      ``tune_pd``) within a factor 10 of the given (positive) values.

    Parameters
    ----------
    sc : Spacecraft
        Nominal plant and configured design.
    tune_pd : bool
        Add the ``KP, KD`` ranges.
    detail : bool
        Also return where the ``k`` and ``K_nut`` ranges came from.

    Returns
    -------
    dict
        ``{name: (lo, hi)}`` with the keys ``"k"`` (the interval of ``k``
        covered, ``(-top, top)``), ``"log10_abs_k"``, ``"log10_knut"`` (of
        ``|K_nut|``), ``"log10_tau1"``, ``"log10_tau2"`` (and ``"log10_kp"``,
        ``"log10_kd"``); with ``detail`` a pair ``(bounds, {gain: source})``.
    """
    res31 = stability.stable_gain_set(exact31(sc, K), K)
    kext, ksrc = _gain_extent(res31, sc, "k")
    res41 = stability.stable_gain_set(exact41(sc, KNUT), KNUT)
    next_, nsrc = _gain_extent(res41, sc, "knut")
    k_hi = math.log10(1.5 * kext)
    kn_hi = math.log10(3.0 * next_)
    tau_n = 1.0 / modes.nutation_frequency(sc)
    b = {"k": (-1.5 * kext, 1.5 * kext), "log10_abs_k": (k_hi - DECADES, k_hi),
         "log10_knut": (kn_hi - DECADES, kn_hi),
         "log10_tau1": (math.log10(tau_n / 30), math.log10(tau_n * 30)),
         "log10_tau2": (math.log10(tau_n / 30), math.log10(tau_n * 30))}
    if tune_pd:
        b["log10_kp"] = (math.log10(sc.kp) - 1, math.log10(sc.kp) + 1)
        b["log10_kd"] = (math.log10(sc.kd) - 1, math.log10(sc.kd) + 1)
    return (b, {"k": ksrc, "knut": nsrc}) if detail else b


#: Every sign region: name -> (sign of k, sign of K_nut; 0 = no network).
REGIONS = {"k+,knut+": (1, 1), "k+,knut-": (1, -1), "k-,knut+": (-1, 1),
           "k-,knut-": (-1, -1), "k+,knut=0": (1, 0), "k-,knut=0": (-1, 0)}


@dataclass
class Region:
    """One sign region of the search: ``k`` of sign ``k_sign``, ``K_nut`` of
    sign ``knut_sign`` (0: the network-free law (31)); the search runs over
    ``names`` (log10 of magnitudes) in the unit cube mapped to ``lo, hi``.
    ``tilt_signs``: the signs of ``K_tp, K_td`` of the wheel-tilt loop (beyond
    the paper; empty: no tilt loop), whose designs are rows of 8."""
    name: str
    index: int
    k_sign: int
    knut_sign: int
    names: list
    lo: np.ndarray
    hi: np.ndarray
    tilt_signs: tuple = ()

    @property
    def network(self):
        return self.knut_sign != 0

    @property
    def tilt(self):
        return bool(self.tilt_signs)

    def decode(self, U, sc):
        """Unit-cube rows ``(N, d)`` -> designs ``(N, 6)`` (:data:`DESIGN_COLUMNS`)."""
        X = self.lo + np.atleast_2d(U) * (self.hi - self.lo)
        v = dict(zip(self.names, X.T))
        g = {"kp": 10 ** v["log10_kp"] if "log10_kp" in v else sc.kp,
             "kd": 10 ** v["log10_kd"] if "log10_kd" in v else sc.kd,
             "k": self.k_sign * 10 ** v["log10_abs_k"]}
        if self.network:
            g.update(knut=self.knut_sign * 10 ** v["log10_knut"], tau1=10 ** v["log10_tau1"],
                     tau2=10 ** v["log10_tau2"])
        else:
            g.update(knut=0.0, tau1=sc.tau1, tau2=sc.tau2)
        D = design_rows(X.shape[0], **g)
        if not self.tilt:
            return D
        ts = [sg * 10 ** v[n] for sg, n in zip(self.tilt_signs, TILT_VARIABLES)]
        return np.column_stack([D] + ts)

    def encode(self, design):
        """A design (or a row of 8 with the tilt gains) -> unit-cube point
        (clipped into the box)."""
        row = np.asarray(design, float).ravel() if not isinstance(design, Design) else None
        g = Design.of(design if row is None or row.size == 6 else row[:6])
        tl = row[6:8] if row is not None and row.size == 8 else (0.0, 0.0)
        v = {"log10_abs_k": math.log10(max(abs(g.k), 1e-300)),
             "log10_knut": math.log10(max(abs(g.knut), 1e-300)),
             "log10_tau1": math.log10(g.tau1), "log10_tau2": math.log10(g.tau2),
             "log10_kp": math.log10(g.kp) if g.kp > 0 else -300.0,
             "log10_kd": math.log10(g.kd) if g.kd > 0 else -300.0,
             **{n: math.log10(max(abs(t), 1e-300)) for n, t in zip(TILT_VARIABLES, tl)}}
        x = np.array([v[n] for n in self.names])
        return np.clip((x - self.lo) / (self.hi - self.lo), 0.0, 1.0)


def _sign_text(sg):
    return "+" if sg > 0 else "-"


def regions_of(bounds, names=None, tilt_signs=None):
    """The :class:`Region` objects of ``names`` (default: all of :data:`REGIONS`).

    ``tilt_signs``: with the wheel-tilt loop, the sign pairs ``(sign K_tp,
    sign K_td)`` searched (each region of ``names`` once per pair, named
    e.g. ``"k+,knut-,ktp+,ktd-"``; ``bounds`` then holds
    :data:`TILT_VARIABLES`); None: no tilt loop."""
    names = list(REGIONS) if names is None else list(names)
    out = []
    pd_names = [n for n in ("log10_kp", "log10_kd") if n in bounds]
    for name in names:
        if name not in REGIONS:
            raise InputError(f"unknown tune region {name!r}; accepted: {', '.join(REGIONS)}")
        ks, ns = REGIONS[name]
        vs = (["log10_abs_k", "log10_knut", "log10_tau1", "log10_tau2"] if ns
              else ["log10_abs_k"]) + pd_names
        for ts in (tilt_signs or [()]):
            full = name + "".join(f",{g}{_sign_text(sg)}" for g, sg in zip(("ktp", "ktd"), ts))
            v2 = vs + (list(TILT_VARIABLES) if ts else [])
            # the seed of a region depends on its name only
            index = list(REGIONS).index(name) + (
                len(REGIONS) * (1 + TILT_SIGN_PAIRS.index(tuple(ts))) if ts else 0)
            out.append(Region(full, index,
                              ks, ns, v2, np.array([bounds[v][0] for v in v2]),
                              np.array([bounds[v][1] for v in v2]), tuple(ts)))
    if len({r.name for r in out}) != len(out):
        raise InputError("tune regions must not repeat")
    return out
