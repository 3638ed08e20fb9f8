"""``python -m derive tune``: gains that maximize the worst-case damping ratio.

The design is the combined law (25)-(27) + (37)-(38),

    h_dot = (KP + KD s)(theta + k phi) + G_nut(s) phi,
    G_nut = K_nut s / ((1 + tau1 s)(1 + tau2 s)),

whose characteristic polynomial is the generated ``charpoly_combined``
(:func:`derive.analysis.loops.loops.combined`), evaluated for whole populations of
candidate designs at every corner of the uncertainty box at once
(``Function.map`` in :func:`evaluate`; in the search, the gain-free pieces
that function gives, :class:`derive.analysis.loops.loops.CombinedBasis`) -- the
"import the generated CasADi functions" use case. The result is flown on the
sampled flight law (:func:`derive.analysis.sim.simulate.check_sampled`,
``sampled_law``).

Objective: the worst, over the ``2^5 = 32`` corners of the box (Ix, Iy, Iz
each +-5 %, Ixz +-20 %, h +-10 % by default), of the smallest damping ratio
``-Re(s)/|s|`` of the closed-loop poles, the orbit-rate pair (``|s| < 2 omega_0``)
excepted; constraint: every pole, the orbit-rate pair included, strictly in
the left half-plane at every corner beyond its a-posteriori error bound
(:func:`derive.analysis.loops.locus.certified_stable`). Infeasible designs are ranked
by how far right their worst pole is, so the search is pulled back to stability.

Sign regions: the sign of ``k`` and of ``K_nut`` that damps nutation flips
with the sign of ``Ixz`` and of ``h`` (both reach the loop through ``B(s)``
of (19): ``k (KP + KD s) B`` in (31), ``K_nut s B`` in (41)). Each region of
:data:`REGIONS` -- ``k > 0`` or ``k < 0`` with ``K_nut > 0``, ``K_nut < 0``
or no network (``K_nut = 0``, the law (31)) -- is searched on its own over
``log10 |k|``, ``log10 |K_nut|``, ``log10 tau1``, ``log10 tau2`` (and
``log10 KP``, ``log10 KD`` with ``tune_pd``) in the box of
:func:`search_bounds`; every region's best is reported (``regions``) and the
best certified one is the answer.

Search: differential evolution (best/1/bin, dithered, seeded per region)
then a pattern search along random orthonormal directions, all regions
advanced in lockstep so that each generation of every region is one batched
evaluation: the loop polynomials of a population at all corners are one
matrix product (:class:`derive.analysis.loops.loops.CombinedBasis`, built from the
generated CasADi functions), their roots batched companion eigenvalues with
a-posteriori error bounds, and the corners are taken hardest first, the
rest only for designs that can still beat their target (:class:`_Scorer`;
exact: the search takes the steps it would take with every corner). Each
region's result is re-checked at every corner with the exact Routh-Hurwitz
test on the exactly evaluated polynomial (:class:`ExactCorners`), and the
reported design at random interior points of the box. ``single_region=True``
runs a single-box search (``k`` of either sign, ``K_nut > 0``, SciPy's
differential evolution and Nelder-Mead on :func:`evaluate`), the reference
``make bench`` times the sign regions against.
"""
import math
import time
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from derive.model import closed_loop, stability
from derive.errors import InputError
from derive.model.symbols import k as K, knut as KNUT
from derive.analysis.loops import exact
from derive.analysis.loops import loops
from derive.analysis.loops import modes
from derive.analysis.design import tune_pointing
# the box and the scoring live below this module and tune_pointing; tune's API keeps them
from derive.analysis.design.tune_box import (BOX, OBJECTIVES, POINTING_METRICS,  # noqa: F401
                                      PRODUCT_RELATIVE, TILT_SIGN_PAIRS, TILT_VARIABLES,
                                      Objective, _plants, _root_stats, box_names, box_widths,
                                      configured_designs, corners, evaluate, exact31, exact41,
                                      nominal_box)
from derive.analysis.plant.types import Design, Record, design_rows, designs_of

@dataclass(frozen=True)
class Baseline(Record):
    """A configured design scored like the tuned one (:func:`baselines`)."""
    name: str
    design: Design
    worst_case_damping_ratio: float
    stable_at_all_corners: bool
    nominal_damping_ratio: float
    stable_nominal: bool
    slowest_time_constant: Optional[float]
    extra: dict = field(default_factory=dict)

    def to_json(self):
        return {"name": self.name, **self.design.as_dict(),
                "worst_case_damping_ratio": self.worst_case_damping_ratio,
                "stable_at_all_corners": self.stable_at_all_corners,
                "nominal_damping_ratio": self.nominal_damping_ratio,
                "stable_nominal": self.stable_nominal,
                "slowest_time_constant": self.slowest_time_constant, **self.extra}


@dataclass(frozen=True)
class RegionResult(Record):
    """The best design of one sign region (:data:`REGIONS`) and its checks;
    ``violation`` (worst ``(Re s + bound)/|s|`` over the corners, not in the
    JSON) ranks regions without a stable design."""
    region: str
    k_sign: int
    knut_sign: int
    design: Design
    worst_case_damping_ratio: float
    nominal_damping_ratio: float
    stable_at_all_corners: bool
    exact_hurwitz_all_corners: bool
    slowest_time_constant: Optional[float]
    evaluations: int
    at_search_bounds: tuple
    violation: float
    score: Optional[float] = None
    extra: dict = field(default_factory=dict)

    @property
    def certified(self):
        """Eigenvalues certified and exact Routh-Hurwitz at every corner."""
        return bool(self.stable_at_all_corners and self.exact_hurwitz_all_corners)

    @property
    def objective_value(self):
        """What the region's search maximised: ``score`` (``--objective
        pointing``: the damping with the orbit pair, or minus the worst-case
        pointing error), else the worst-case damping."""
        return self.worst_case_damping_ratio if self.score is None else self.score

    def rank(self):
        """Certified first, then stable, then by the objective (stable; the
        worst-case damping unless ``score``) or by how little the worst pole
        is right of the axis (unstable)."""
        return (self.certified, self.stable_at_all_corners,
                self.objective_value if self.stable_at_all_corners
                else -self.violation)

    def to_json(self):
        return {"region": self.region, "k_sign": self.k_sign, "knut_sign": self.knut_sign,
                "design": self.design.as_dict(),
                "worst_case_damping_ratio": self.worst_case_damping_ratio,
                "nominal_damping_ratio": self.nominal_damping_ratio,
                "stable_at_all_corners": self.stable_at_all_corners,
                "exact_hurwitz_all_corners": self.exact_hurwitz_all_corners,
                "certified": self.certified, "slowest_time_constant": self.slowest_time_constant,
                "evaluations": self.evaluations, "at_search_bounds": list(self.at_search_bounds),
                **self.extra}


@dataclass(frozen=True)
class InteriorCheck(Record):
    """Worst damping and stability at ``samples`` random points inside the box."""
    samples: int
    worst_case_damping_ratio: float
    all_stable: bool


@dataclass(frozen=True)
class TuneResult(Record):
    """Outcome of :func:`tune`: the reported design (the best region's),
    its checks, every region's best, the configured designs scored alike.
    ``to_json()`` is the object ``tune --json`` prints (a contract);
    ``history`` (per region, the best energy per generation) is not in it."""
    design: Design
    worst_case_damping_ratio: float
    nominal_damping_ratio: float
    stable_at_all_corners: bool
    exact_hurwitz_all_corners: bool
    interior_check: InteriorCheck
    baselines: tuple
    evaluations: int
    seconds: float
    bounds: dict
    tuned_pd: bool
    uncertainty: dict
    history: dict = field(default_factory=dict)
    slowest_time_constant: Optional[float] = None
    at_bounds: tuple = ()
    regions: tuple = ()
    best_region: Optional[str] = None
    corner_evaluations: Optional[int] = None
    bound_sources: dict = field(default_factory=dict)
    sampled_law: dict = None
    general: bool = False
    uncertainty_absolute: dict = field(default_factory=dict)
    box: tuple = BOX
    objective: Optional[Objective] = None
    best_extra: dict = field(default_factory=dict)

    @property
    def pointing(self):
        """True for ``--objective pointing`` (its keys are in the JSON)."""
        return self.objective is not None and self.objective.name != "nutation"

    @property
    def best_baseline(self):
        """The configured design stable at every corner with the largest
        worst-case damping (None when there is none)."""
        return max((b for b in self.baselines if b.stable_at_all_corners),
                   key=lambda b: b.worst_case_damping_ratio, default=None)

    @property
    def improvement(self):
        """Worst-case damping over that of :attr:`best_baseline` (None when
        there is none or it does not damp)."""
        best = self.best_baseline
        if best is None or best.worst_case_damping_ratio <= 0:
            return None
        return self.worst_case_damping_ratio / best.worst_case_damping_ratio

    def to_json(self):
        best = self.best_baseline
        return {
            **self.design.as_dict(),
            "worst_case_damping_ratio": self.worst_case_damping_ratio,
            "nominal_damping_ratio": self.nominal_damping_ratio,
            "stable_at_all_corners": self.stable_at_all_corners,
            "exact_hurwitz_all_corners": self.exact_hurwitz_all_corners,
            "corners": 2 ** len(self.box),
            "uncertainty": dict(self.uncertainty),
            "interior_check": self.interior_check.to_json(),
            "baselines": [b.to_json() for b in self.baselines],
            "evaluations": self.evaluations,
            "seconds": self.seconds,
            "bounds": {n: list(b) for n, b in self.bounds.items()},
            "tuned_pd": self.tuned_pd,
            "slowest_time_constant": self.slowest_time_constant,
            "at_search_bounds": list(self.at_bounds),
            "regions": [e.to_json() for e in self.regions],
            "best_region": self.best_region,
            "corner_evaluations": self.corner_evaluations,
            "bound_sources": dict(self.bound_sources),
            "sampled_law": self.sampled_law,
            "best_baseline": None if best is None else best.name,
            "improvement_over_best_baseline": self.improvement,
            **({"model": "general", "box": list(self.box),
                "uncertainty_absolute": dict(self.uncertainty_absolute)} if self.general else {}),
            **({"objective": self.objective.name, "pointing_metric": self.objective.metric,
                "tilt_loop": self.objective.tilt, **self.best_extra} if self.pointing else {}),
        }

    def as_dict(self):
        """:meth:`to_json` (the name of the earlier API)."""
        return self.to_json()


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


def _tc(decay):
    """Time constant 1/decay (s); None when not decaying."""
    return float(1.0 / decay) if decay > 0 and math.isfinite(decay) else None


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
                 if b.crossing_frequency is not None and b.crossing_frequency < 2 * sc.omega_0}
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


# --------------------------------------------------------------------------
# Sign regions
# --------------------------------------------------------------------------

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


class _Scorer:
    """Energies (to minimize) of designs over the box corners, fast and exact
    in what it decides: ``-worst damping`` when every pole of every corner is
    certified stable, else ``1 + max((Re s + bound)/|s|)``.

    Coefficients come from :class:`derive.analysis.loops.loops.CombinedBasis` (one
    matrix product per population); roots from batched companion
    eigenvalues with their a-posteriori error bounds (:mod:`locus`).
    Given a target energy per design (the one it must beat), the corners
    are evaluated in two stages: first the ``hard`` corners (those most
    often the worst so far), then the others only for the designs that
    still can beat their target. The energy over a subset of the corners is
    a lower bound of the energy over all of them (a minimum over fewer
    corners is larger, a maximum smaller), so a design rejected after the
    first stage would have been rejected after all 32: the search takes
    exactly the same steps as with every corner evaluated.
    """

    def __init__(self, sc, box, objective=None):
        P, H, _ = box
        self.objective = objective or Objective()
        self.sc = sc
        self.omega_0 = sc.omega_0
        self.C = P.shape[0]
        self.P, self.H, self.eta = P, H, sc.eta
        ref = lambda v: abs(v) if v != 0 and math.isfinite(v) else 1.0
        # the tilt loop has two inputs (h_dot, eta_dot): its polynomial is not
        # affine in one feedback row, so it is evaluated pair by pair instead
        self.basis = None if self.objective.tilt else loops.CombinedBasis(
            P, H, sc.eta, ref(sc.kp), ref(sc.kd), ref(sc.knut))
        self.designs = 0
        self.corner_evaluations = 0

    def _pairs(self, coeffs, rows, cols, D=None):
        """Root statistics of design ``rows`` at corners ``cols`` (flat pairs):
        from the basis' ``coeffs``, or with the tilt loop from the generated
        ``charpoly_tilt`` at the pairs of ``D`` (rows of 8: the design's 6
        columns, then ``K_tp, K_td``)."""
        if coeffs is None:
            d = D[rows]
            C = loops.tilt_any(self.P[cols], self.H[cols], self.eta, *d.T)
        else:
            C = coeffs[rows, cols]
        z, ok, v, _, _ = _root_stats(C, self.omega_0, self.objective.with_orbit)
        if self.objective.error:
            # the worst-case pointing error, as a "damping" in (0, 1] (larger is
            # better), every pole at least as damped as the floor (else infeasible)
            floor = tune_pointing.damping_floor(self) * (1.0 - tune_pointing.FLOOR_SLACK)
            v = np.where(z < floor, np.maximum(v, floor - z), v)
            ok = ok & (z >= floor)
            z = tune_pointing.pair_scores(self, D[rows], cols)
        self.corner_evaluations += rows.size
        return z, ok, v

    @staticmethod
    def _energy(z, ok, v):
        return np.where(ok, -z, 1.0 + np.maximum(v, 0.0))

    def describe(self, energy):
        """The best energy as the progress lines show it."""
        if energy > 0:
            return f"{'worst-case damping'} nan"
        if self.objective.error:
            return f"worst-case pointing error {tune_pointing.error_of(-energy, self):.4g} rad"
        return f"worst-case damping {-energy:.4f}"

    def energies(self, designs, network, order, target=None, strict=False):
        """Energies of ``designs`` (N, 6); ``order`` (N, C) gives each
        design's corners, hardest first. Returns ``(energy (N,), full (N,)
        bool, worst corner (N,))``: with a ``target``, designs that cannot
        beat it (``<=``, or ``<`` when ``strict``) keep their first-stage
        lower bound and ``full = False``."""
        D = np.atleast_2d(designs)
        N = D.shape[0]
        self.designs += N
        coeffs = None if self.basis is None else self.basis.coefficients(D, network)
        m = self.C if target is None else min(HARD_CORNERS, self.C)
        rows = np.repeat(np.arange(N), m)
        z, ok, v = self._pairs(coeffs, rows, order[:, :m].ravel(), D)
        z, ok, v = z.reshape(N, m), ok.reshape(N, m), v.reshape(N, m)
        energy = self._energy(z.min(axis=1), ok.all(axis=1), v.max(axis=1))
        full = np.full(N, m == self.C)
        if m < self.C:
            alive = energy < target if strict else energy <= target
            idx = np.nonzero(alive)[0]
            if idx.size:
                r = self.C - m
                rows = np.repeat(idx, r)
                z2, ok2, v2 = self._pairs(coeffs, rows, order[idx, m:].ravel(), D)
                z = np.concatenate([z[idx], z2.reshape(idx.size, r)], axis=1)
                ok = np.concatenate([ok[idx], ok2.reshape(idx.size, r)], axis=1)
                v = np.concatenate([v[idx], v2.reshape(idx.size, r)], axis=1)
                e = self._energy(z.min(axis=1), ok.all(axis=1), v.max(axis=1))
                energy[idx] = e
                full[idx] = True
                cols = np.where(ok.all(axis=1), z.argmin(axis=1), v.argmax(axis=1))
                worst = np.full(N, -1)
                worst[idx] = order[idx][np.arange(idx.size), cols]
                return energy, full, worst
            return energy, full, np.full(N, -1)
        cols = np.where(ok.all(axis=1), z.argmin(axis=1), v.argmax(axis=1))
        return energy, full, order[np.arange(N), cols]


#: Corners of the first stage of :class:`_Scorer` (the hardest so far).
HARD_CORNERS = 4
#: Differential evolution: population per search dimension, crossover
#: probability, range of the (per generation dithered) mutation factor.
POPSIZE, CR, MUTATION = 10, 0.7, (0.5, 1.0)
#: Spread of a population's energies at which its evolution stops.
CONVERGED = 1e-10


class _RegionSearch:
    """State of one region's search (differential evolution, then a
    pattern search), advanced in lockstep with the other regions."""

    def __init__(self, region, sc, budget, seed, starts):
        self.r = region
        self.rng = np.random.default_rng([seed, region.index])
        d = len(region.names)
        self.npop = POPSIZE * d
        de_budget = max(2 * self.npop, (2 * budget) // 3)
        self.gens = max(1, de_budget // self.npop - 1)
        self.budget = budget
        # Latin hypercube initial population, the configured design(s) first
        U = (self.rng.permuted(np.tile(np.arange(self.npop), (d, 1)), axis=1).T
             + self.rng.random((self.npop, d))) / self.npop
        for i, s in enumerate(starts[:self.npop]):
            U[i] = region.encode(s)
        self.U = U
        self.E = None
        self.gen = 0
        self.count = 0
        self.hits = np.zeros(0)
        self.history = []
        self.step = None

    def order(self, n):
        """Corner order for ``n`` designs: most often worst first."""
        o = np.argsort(-self.hits, kind="stable")
        return np.tile(o, (n, 1))

    def note(self, worst):
        w = worst[worst >= 0]
        np.add.at(self.hits, w, 1)

    def trials(self):
        """One generation of best/1/bin trial vectors (SciPy's default
        strategy, with dithering; out-of-box entries redrawn uniformly)."""
        n, d = self.U.shape
        F = self.rng.uniform(*MUTATION)
        best = self.U[np.argmin(self.E)]
        pick = np.argsort(self.rng.random((n, n)) + 2.0 * np.eye(n), axis=1)[:, :2]
        mutant = best + F * (self.U[pick[:, 0]] - self.U[pick[:, 1]])
        cross = self.rng.random((n, d)) < CR
        cross[np.arange(n), self.rng.integers(0, d, n)] = True
        T = np.where(cross, mutant, self.U)
        bad = (T < 0) | (T > 1)
        T[bad] = self.rng.random(np.count_nonzero(bad))
        return T

    def probes(self):
        """Pattern search: +-step along a random orthonormal basis."""
        d = self.U.shape[1]
        Q, _ = np.linalg.qr(self.rng.standard_normal((d, d)))
        T = np.concatenate([self.x + self.step * Q.T, self.x - self.step * Q.T])
        return np.clip(T, 0.0, 1.0)


def _evaluate_batch(scorer, sc, jobs):
    """Evaluate ``jobs`` = [(search, unit rows, targets or None, strict)] in
    as few batched calls as possible (one per law and stage)."""
    out = [None] * len(jobs)
    for network in (True, False):
        idx = [i for i, (s, *_) in enumerate(jobs) if s.r.network == network]
        if not idx:
            continue
        groups = {}
        for i in idx:
            s, U, target, strict = jobs[i]
            groups.setdefault((target is None, strict), []).append(i)
        for (untargeted, strict), ids in groups.items():
            D = np.concatenate([jobs[i][0].r.decode(jobs[i][1], sc) for i in ids])
            order = np.concatenate([jobs[i][0].order(len(jobs[i][1])) for i in ids])
            target = None if untargeted else np.concatenate([jobs[i][2] for i in ids])
            e, full, worst = scorer.energies(D, network, order, target, strict)
            at = 0
            for i in ids:
                n = len(jobs[i][1])
                jobs[i][0].count += n
                jobs[i][0].note(worst[at:at + n])
                out[i] = (e[at:at + n], full[at:at + n])
                at += n
    return out


def _search_regions(sc, box, regs, budget, seed, starts, say, t0, objective=None):
    """Differential evolution and a pattern-search polish of every region,
    all regions advanced together so that each generation is one batch."""
    scorer = _Scorer(sc, box, objective)
    S = [_RegionSearch(r, sc, budget, seed, starts.get(r.name, [])) for r in regs]
    for s in S:
        s.hits = np.zeros(scorer.C)
    for s, (e, _) in zip(S, _evaluate_batch(scorer, sc, [(s, s.U, None, False) for s in S])):
        s.E = e
    G = max(s.gens for s in S)
    say(f"tune: {scorer.C} corners, {len(S)} sign regions ({', '.join(s.r.name for s in S)}); "
        f"differential evolution up to {G} generations, then a pattern search")
    for g in range(1, G + 1):
        act = [s for s in S if s.gen < s.gens]
        if not act:
            break
        jobs = [(s, s.trials(), s.E, False) for s in act]
        for (s, T, _, _), (e, _) in zip(jobs, _evaluate_batch(scorer, sc, jobs)):
            win = e <= s.E
            s.U[win], s.E[win] = T[win], e[win]
            s.gen += 1
            s.history.append(float(s.E.min()))
            if np.ptp(s.E) <= CONVERGED:      # population collapsed: go on to the polish
                s.gens = s.gen
        if g % 10 == 0 or g == G:
            best = min(float(s.E.min()) for s in S)
            say(f"  generation {g:4d}/{G}: best {scorer.describe(best)}  ({scorer.designs} designs, "
                f"{scorer.corner_evaluations} corner evaluations, "
                f"{time.perf_counter() - t0:.1f} s)")
    for s in S:
        i = int(np.argmin(s.E))
        s.x, s.e, s.step = s.U[i].copy(), float(s.E[i]), 0.05
    say(f"  pattern search polish (up to {budget} designs per region in all)")
    while True:
        act = [s for s in S if s.step > 1e-9 and s.count + 2 * len(s.x) <= s.budget]
        if not act:
            break
        jobs = [(s, s.probes(), np.full(2 * len(s.x), s.e), True) for s in act]
        for (s, T, _, _), (e, full) in zip(jobs, _evaluate_batch(scorer, sc, jobs)):
            j = int(np.argmin(np.where(full, e, np.inf)))
            if full[j] and e[j] < s.e:
                s.x, s.e = T[j], float(e[j])
                s.step = min(2.0 * s.step, 0.25)
            else:
                s.step *= 0.5
    return S, scorer


# --------------------------------------------------------------------------
# Exact check
# --------------------------------------------------------------------------

class ExactCorners:
    """The closed loops at every corner in exact rational arithmetic, with
    the gains left symbolic: the generated CasADi functions ``charpoly_pd``
    (free ``kp, kd, k``) and ``charpoly_combined`` (free ``kp, kd, k, K_nut,
    tau1, tau2``) replayed once per corner (:func:`derive.analysis.loops.exact.evaluate`);
    a design is then checked by substituting its (exact) gains and running
    the exact Routh-Hurwitz test, in milliseconds per corner.

    ``tilt=True`` (the wheel-tilt loop, beyond the paper): the one loop is the
    generated ``charpoly_tilt`` (``charpoly_tilt_full`` on the general
    model) with free ``kp, kd, k, K_nut, tau1, tau2, K_tp, K_td``, and a
    design is a row of 8 (the six gains, then ``K_tp, K_td``)."""

    def __init__(self, sc, box, tilt=False):
        import sympy as sp
        from fractions import Fraction
        from generated import casadi_model as cm
        P, H, _ = box
        self.eta = sc.eta
        self.tilt = bool(tilt)
        g31 = sp.symbols("kp kd k")
        gcomb = sp.symbols("kp kd k knut tau1 tau2" + (" ktp ktd" if tilt else ""))

        def terms(polys, gens):
            # each output, a ring element in gens over QQ: (exponents, Fraction) pairs
            QQ = sp.QQ
            return [[(tuple(int(e) for e in m), Fraction(int(QQ.numer(c)), int(QQ.denom(c))))
                     for m, c in poly.terms()] for poly in polys]
        self.c31, self.ccomb = [], []
        full = loops.is_full(P)
        for p, h in zip(P, H):
            p, h = [float(v) for v in p], float(h)
            if tilt:
                fn = cm.charpoly_tilt_full if full else cm.charpoly_tilt
                (b,) = exact.evaluate(fn, [p, h, sc.eta, *gcomb], gcomb, ring=True)
                self.c31.append(None)
                self.ccomb.append(terms(b, gcomb))
                continue
            if full:
                # (31) of the general model: its combined law at K_nut = tau1 = tau2 = 0
                a = exact.evaluate(cm.charpoly_combined_full, [p, h, sc.eta, *g31, 0, 0, 0],
                                   g31, ring=True)[0]
                if any(e != 0 for e in a[:2]):
                    raise ArithmeticError("charpoly_combined_full at tau1 = tau2 = 0 is not of "
                                          "degree 6 (generated functions changed?)")
                a = a[2:]
                (b,) = exact.evaluate(cm.charpoly_combined_full, [p, h, sc.eta, *gcomb], gcomb,
                                      ring=True)
            else:
                (a,) = exact.evaluate(cm.charpoly_pd, [p, h, sc.eta, *g31], g31, ring=True)
                (b,) = exact.evaluate(cm.charpoly_combined, [p, h, sc.eta, *gcomb], gcomb,
                                      ring=True)
            self.c31.append(terms(a, g31))
            self.ccomb.append(terms(b, gcomb))

    @staticmethod
    def _at(poly, vals):
        out = []
        for tl in poly:
            acc = 0
            for m, c in tl:
                t = c
                for v, e in zip(vals, m):
                    if e:
                        t = t * v ** e
                acc += t
            out.append(acc)
        return out

    def hurwitz(self, design):
        """Exact Routh-Hurwitz verdict at every corner (list of bool)."""
        import sympy as sp
        from fractions import Fraction
        q = []
        row = (np.asarray(design, float).ravel() if self.tilt else designs_of(design)[0])
        if row.size != (8 if self.tilt else 6):
            raise InputError(f"a design of the {'tilt ' if self.tilt else ''}loop has "
                             f"{8 if self.tilt else 6} gains, got {row.size}")
        for v in row:
            r = exact.exact_number(float(v))
            q.append(Fraction(int(r.p), int(r.q)))
        kp, kd, k, knut, t1, t2 = q[:6]
        out = []
        for c31, ccomb in zip(self.c31, self.ccomb):
            cl = (self._at(ccomb, q) if self.tilt else
                  self._at(c31, (kp, kd, k)) if knut == 0 else
                  self._at(ccomb, (kp, kd, k, knut, t1, t2)))
            out.append(stability.is_hurwitz([sp.Rational(x.numerator, x.denominator)
                                             for x in cl]))
        return out


def _exact_check_direct(sc, design, box):
    """The exact check as the single-box search always did it: the loop
    polynomial rebuilt exactly for each corner (:func:`exact.charpoly_combined`)."""
    kp, kd, k, knut, t1, t2 = design
    full = loops.is_full(box[0])
    for p, h in zip(*box[:2]):
        if full and knut == 0:
            cl = exact.pd_full(list(p), float(h), sc.eta, kp, kd, k, 0, 0)
        elif full:
            cl = exact.charpoly_combined_full(list(p), float(h), sc.eta, kp, kd, k, knut, t1, t2)
        elif knut == 0:
            cl = exact.charpoly_pd(list(p), float(h), sc.eta, kp, kd, k)
        else:
            cl = exact.charpoly_combined(list(p), float(h), sc.eta, kp, kd, k, knut, t1, t2)
        if not stability.is_hurwitz(exact.coefficients(cl)):
            return False
    return True


def exact_check(sc, design, box=None, exact_corners=None):
    """Exact Routh-Hurwitz test of the loop of ``design`` at every corner.

    Parameters
    ----------
    sc : Spacecraft
    design : sequence
        ``[kp, kd, k, knut, tau1, tau2]``.
    box : tuple or None
        Corners as :func:`corners` returns them (default: ``corners(sc)``).
    exact_corners : ExactCorners or None
        The exact loops of ``box``, when already built.

    Returns
    -------
    bool
        True when the characteristic polynomial -- (31) for ``knut = 0``,
        else the generated ``charpoly_combined`` -- is Hurwitz at every corner, decided in
        exact rational arithmetic (:class:`ExactCorners`).
    """
    ec = exact_corners or ExactCorners(sc, corners(sc) if box is None else box)
    return all(ec.hurwitz(design))


def interior_check(sc, design, n=512, seed=1, tilt=None):
    """Worst damping and stability of ``design`` at ``n`` random points
    inside the box (an :class:`InteriorCheck`); ``tilt``: ``(1, 2)`` gains
    ``K_tp, K_td`` of the wheel-tilt loop closed too (None: no tilt loop)."""
    rng = np.random.default_rng(seed)
    if getattr(sc, "general", False):
        P, H = _plants(sc, box_names(sc), rng.uniform(-1, 1, size=(n, len(box_names(sc)))))
    else:
        u = rng.uniform(-1, 1, size=(n, len(BOX)))
        base = np.array([getattr(sc, nm) for nm in BOX])
        V = base * (1 + u * sc.uncertainty.widths())
        P, H = np.column_stack([V[:, :4], np.full(n, sc.omega_0)]), V[:, 4]
    z, ok, _ = evaluate(sc, designs_of(design), box=(P, H, None), tilt=tilt)
    # evaluate() reduces over the "corners" it is given: here the random points
    return InteriorCheck(n, float(z[0]), bool(ok[0]))


# --------------------------------------------------------------------------
# Today's single-box search (kept as the reference of the benchmark)
# --------------------------------------------------------------------------

SINGLE_BOX = "k any sign, knut+ (single box)"


def _single_box_search(sc, box, bounds, budget, seed, tune_pd, start, say, t0):
    """The single-box search (``make bench``'s reference): one box, ``k`` linear
    in ``bounds["k"]`` (both signs), ``log10 K_nut`` (``K_nut > 0`` only),
    SciPy's differential evolution on the CasADi-evaluated loops
    (:func:`evaluate`), then Nelder-Mead. Returns ``(design, names, x, lo,
    hi, evaluations)``."""
    from scipy.optimize import differential_evolution, minimize
    names = ["k", "log10_knut", "log10_tau1", "log10_tau2"] + (
        ["log10_kp", "log10_kd"] if tune_pd else [])
    lo = np.array([bounds[n][0] for n in names])
    hi = np.array([bounds[n][1] for n in names])
    d = len(names)
    count = [0]

    def decode(X):
        X = np.atleast_2d(X)
        return design_rows(X.shape[1], kp=10 ** X[4] if tune_pd else sc.kp,
                           kd=10 ** X[5] if tune_pd else sc.kd, k=X[0], knut=10 ** X[1],
                           tau1=10 ** X[2], tau2=10 ** X[3])

    def score(X):
        D = decode(X)
        z, ok, v = evaluate(sc, D, box)
        count[0] += D.shape[0]
        return np.where(ok, -z, 1.0 + np.maximum(v, 0.0))

    npop = POPSIZE * d
    maxiter = max(1, max(npop * 2, (2 * budget) // 3) // npop - 1)
    say(f"tune: {len(box[0])} corners, one box over {', '.join(names)}; "
        f"differential evolution {maxiter} generations x {npop}, then Nelder-Mead")
    x0 = [start.k, math.log10(max(start.knut, 1e-300)), math.log10(start.tau1),
          math.log10(start.tau2)]
    if tune_pd:
        x0 += [math.log10(start.kp), math.log10(start.kd)]
    de = differential_evolution(score, list(zip(lo, hi)), maxiter=maxiter,
                                popsize=POPSIZE, seed=seed, tol=0.0, atol=0.0, polish=False,
                                vectorized=True, updating="deferred", init="latinhypercube",
                                x0=np.clip(x0, lo, hi))
    x = de.x
    nm_budget = max(0, budget - count[0])
    if nm_budget > 0:
        say(f"  Nelder-Mead polish ({nm_budget} designs)")
        nm = minimize(lambda xx: float(score(xx[:, None])[0]), x, method="Nelder-Mead",
                      bounds=list(zip(lo, hi)),
                      options={"maxfev": nm_budget, "xatol": 1e-10, "fatol": 1e-12})
        if nm.fun <= float(score(x[:, None])[0]):
            x = nm.x
    return decode(x[:, None])[0], names, x, lo, hi, count[0]


# --------------------------------------------------------------------------
# tune
# --------------------------------------------------------------------------

#: Smallest accepted ``budget`` (designs per region).
MIN_BUDGET = 100


def _check_inputs(sc, budget, seed, tune_pd, regions=None, single_region=False):
    if single_region and regions is not None:
        raise InputError("tune: give either regions or single_region, not both")
    if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) \
            or budget < MIN_BUDGET:
        raise InputError(f"--budget must be an integer >= {MIN_BUDGET} (designs evaluated per "
                         f"sign region, each at every corner), got {budget!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"--seed must be an integer >= 0, got {seed!r}")
    if tune_pd:
        for name in ("kp", "kd"):
            v = getattr(sc, name)
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"--{name} must be > 0 with --tune-pd (the search spans "
                                 f"log10 {name} +-1 around it), got {v!r}")


def _region_entry(sc, name, k_sign, knut_sign, design, box, check, names, u, evaluations,
                  objective=None):
    """The :class:`RegionResult` of the row ``design`` (``(6,)``, or ``(8,)``
    with the tilt gains): scored at the corners and at the nominal plant,
    exactly checked by ``check`` (only when the eigenvalues say stable), the
    search variables ``names`` at the unit-cube point ``u`` on the box's
    faces listed; with ``objective`` pointing, its score and JSON keys
    (:func:`derive.analysis.design.tune_pointing.entry_extras`)."""
    objective = objective or Objective()
    row = np.asarray(design, float).ravel()
    d6, tl = row[:6], (row[None, 6:8] if objective.tilt else None)
    z, ok, viol, dec = evaluate(sc, [d6], box, return_decay=True, tilt=tl)
    zn, _, _ = evaluate(sc, [d6], box=nominal_box(sc), tilt=tl)
    exact_ok = bool(check(row if objective.tilt else d6)) if ok[0] else False
    score, extra = None, {}
    if objective.name != "nutation":
        score, extra = tune_pointing.entry_extras(sc, d6, tl, box, objective)
    return RegionResult(
        region=name, k_sign=k_sign, knut_sign=knut_sign, design=Design.from_array(d6),
        worst_case_damping_ratio=float(z[0]), nominal_damping_ratio=float(zn[0]),
        stable_at_all_corners=bool(ok[0]), exact_hurwitz_all_corners=bool(exact_ok),
        slowest_time_constant=_tc(dec[0]), evaluations=int(evaluations),
        at_search_bounds=tuple(n for n, v in zip(names, u) if min(v, 1.0 - v) <= 1e-6),
        violation=float(viol[0]), score=score, extra=extra)


@dataclass(frozen=True)
class _Searched:
    """What a search returns to :func:`tune`: every region's best
    (:class:`RegionResult`), the per-region history, the designs and corner
    evaluations it took."""
    entries: list
    history: dict
    evaluations: int
    corner_evaluations: int


def _search_single_box(sc, box, bounds, budget, seed, tune_pd, say, t0):
    """The single-box search (:func:`_single_box_search`) as one region."""
    start = sc.design.replace(k=max(sc.k, 0.0) if sc.k else 0.0, knut=max(sc.knut, 1.0))
    design, names, x, lo, hi, n = _single_box_search(sc, box, bounds, budget, seed,
                                                      tune_pd, start, say, t0)
    entry = _region_entry(sc, SINGLE_BOX, 0, 1, design, box,
                          lambda d: _exact_check_direct(sc, d, box), names,
                          (x - lo) / (hi - lo), n)
    return _Searched([entry], {}, n, n * len(box[0]))


def _starts(sc, regs):
    """The configured design as a starting point of the regions whose signs it has."""
    ksign = 0 if sc.k == 0 else (1 if sc.k > 0 else -1)
    nsign = 0 if sc.knut == 0 else (1 if sc.knut > 0 else -1)
    return {r.name: [sc.design] for r in regs
            if ksign in (0, r.k_sign) and (nsign == r.knut_sign or not r.network)}


def _search_every_region(sc, box, bounds, budget, seed, regions, say, t0, objective=None,
                         tilt_signs=None):
    """Every sign region searched in lockstep (:func:`_search_regions`),
    each region's best checked exactly at every corner (:class:`ExactCorners`)."""
    objective = objective or Objective()
    regs = regions_of(bounds, regions, tilt_signs if objective.tilt else None)
    S, scorer = _search_regions(sc, box, regs, budget, seed, _starts(sc, regs), say, t0,
                                objective)
    say("  exact Routh-Hurwitz check at every corner of each region's best")
    ec = ExactCorners(sc, box, tilt=objective.tilt)
    entries = [_region_entry(sc, s.r.name, s.r.k_sign, s.r.knut_sign,
                             s.r.decode(s.x[None, :], sc)[0], box,
                             lambda d: all(ec.hurwitz(d)), s.r.names, s.x, s.count, objective)
               for s in S]
    return _Searched(entries, {s.r.name: s.history for s in S}, scorer.designs,
                     scorer.corner_evaluations)


def tune(sc, budget=6000, seed=0, tune_pd=False, progress=None, regions=None,
         single_region=False, sampled_dt=None, objective="nutation", pointing_metric=None,
         tilt=False):
    """Maximize the worst-case damping ratio over the box corners in every
    sign region of ``k`` and ``K_nut`` (:data:`REGIONS`; the module's text
    says why and how), magnitudes on a log scale (:func:`search_bounds`);
    then fly the best design on the sampled flight law.

    ``objective="pointing"`` (beyond the paper) maximises instead the
    worst-case damping ratio of every closed-loop pole, the orbit-rate pair
    included (``pointing_metric="damping"``, the default), or minimises the
    worst-case roll and yaw error under the configured ``[environment]``
    torques (``"error"``; :mod:`derive.analysis.design.tune_pointing`); ``tilt``
    adds the wheel-tilt gains ``K_tp, K_td`` to the searched variables. The
    certificate is the same: eigenvalues certified and exact Routh-Hurwitz
    at every corner, on the tilt loop's polynomial with ``tilt``.

    Parameters
    ----------
    sc : Spacecraft
        Nominal plant, starting design and uncertainty box.
    budget : int
        Designs per region (each at every corner, or until rejected), 2/3
        differential evolution, 1/3 pattern search; at least :data:`MIN_BUDGET`.
    seed : int
        >= 0; a region's result does not depend on the other regions searched.
    tune_pd : bool
        Also tune ``KP, KD`` (both must then be > 0).
    progress : file or None
        Stream for progress lines (``None``: silent).
    regions : sequence of str or None
        Names from :data:`REGIONS` (default: all; not with ``single_region``).
    single_region : bool
        The single-box search instead (``make bench``'s reference).
    sampled_dt : float, optional
        Sample period (s) of the sampled-law re-check of the result
        (:func:`derive.analysis.sim.simulate.check_sampled`, reported as
        ``sampled_law``); default :func:`derive.analysis.sim.simulate.default_dt`.
    objective : str
        One of :data:`OBJECTIVES` (default ``"nutation"``: the worst-case
        damping, the orbit-rate pair excepted).
    pointing_metric : str or None
        With ``objective="pointing"``: one of :data:`POINTING_METRICS`
        (default ``"damping"``); not with ``"nutation"``.
    tilt : bool
        Search the wheel-tilt gains too (``objective="pointing"`` only).

    Returns
    -------
    TuneResult
        The best region's design (:meth:`RegionResult.rank`) and every region's best.

    Raises
    ------
    InputError
        A budget below :data:`MIN_BUDGET`, a negative seed, ``kp`` or ``kd``
        not > 0 with ``tune_pd``, an unknown region, an unknown objective or
        metric, a metric or ``tilt`` without ``objective="pointing"``, the
        error metric without a configured torque, ``single_region`` with
        ``objective="pointing"``.
    """
    _check_inputs(sc, budget, seed, tune_pd, regions, single_region)
    obj = _objective_of(sc, objective, pointing_metric, tilt, single_region)
    t0 = time.perf_counter()
    box = corners(sc)
    bounds, sources = search_bounds(sc, tune_pd, detail=True)
    say = (lambda msg: print(msg, file=progress, flush=True)) if progress else (lambda msg: None)
    tilt_signs = None
    if obj.tilt:
        tb, tilt_signs, tsrc = tune_pointing.tilt_bounds(sc)
        bounds.update(tb)
        sources.update(tsrc)
    found = (_search_single_box(sc, box, bounds, budget, seed, tune_pd, say, t0) if single_region
             else _search_every_region(sc, box, bounds, budget, seed, regions, say, t0, obj,
                                       tilt_signs))
    best = max(found.entries, key=RegionResult.rank)
    tl = best.extra["tilt"] if obj.tilt else None
    tl = None if tl is None else np.array([[tl["ktp"], tl["ktd"]]])
    inside = interior_check(sc, best.design, tilt=tl)
    base = baselines(sc, box, obj)
    sampled = None
    if not obj.tilt:
        say("  the design flown on the sampled flight law (nutation decay vs the continuous law)")
        from derive.analysis.sim import simulate
        sampled = simulate.check_sampled(sc, dict(best.design), sampled_dt)
    secs = time.perf_counter() - t0
    say(f"tune: worst-case damping {best.worst_case_damping_ratio:.4f} (region "
        f"{best.region}) in {secs:.1f} s ({found.evaluations} designs)")
    return TuneResult(
        design=best.design, worst_case_damping_ratio=best.worst_case_damping_ratio,
        nominal_damping_ratio=best.nominal_damping_ratio,
        stable_at_all_corners=best.stable_at_all_corners,
        exact_hurwitz_all_corners=best.exact_hurwitz_all_corners,
        interior_check=inside, baselines=tuple(base), evaluations=found.evaluations,
        seconds=secs, bounds={n: tuple(b) for n, b in bounds.items()}, tuned_pd=tune_pd,
        uncertainty=box_widths(sc)[0], history=found.history,
        slowest_time_constant=best.slowest_time_constant,
        at_bounds=best.at_search_bounds, regions=tuple(found.entries),
        best_region=best.region, corner_evaluations=found.corner_evaluations,
        bound_sources=sources, sampled_law=sampled, general=bool(getattr(sc, "general", False)),
        uncertainty_absolute=box_widths(sc)[1], box=box_names(sc), objective=obj,
        best_extra=dict(best.extra))


def _objective_of(sc, objective, metric, tilt, single_region):
    """The :class:`Objective` of :func:`tune`'s options, checked."""
    if objective not in OBJECTIVES:
        raise InputError(f"--objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    if objective == "nutation":
        if metric is not None:
            raise InputError("--pointing-metric needs --objective pointing")
        if tilt:
            raise InputError("--tilt needs --objective pointing (the nutation objective is "
                             "the paper's combined law)")
        return Objective()
    metric = "damping" if metric is None else metric
    if metric not in POINTING_METRICS:
        raise InputError(f"--pointing-metric must be one of {', '.join(POINTING_METRICS)}, "
                         f"got {metric!r}")
    if single_region:
        raise InputError("tune: single_region searches the nutation objective only")
    obj = Objective("pointing", metric, bool(tilt))
    if obj.error:
        tune_pointing.check_disturbance(sc)
    return obj


def _fmt_tc(tc):
    return "-" if tc is None else f"{tc:.4g} s"


def _summary_lines(r):
    g, ic = r.design, r.interior_check
    unc = ", ".join([f"{n} ±{100 * v:g}%" for n, v in r.uncertainty.items()]
                    + [f"{n} ±{v:.4g} (absolute)" for n, v in r.uncertainty_absolute.items()])
    corners_ = 2 ** len(r.box)
    return [f"Tuned design (worst case over the {corners_} corners of {unc}; "
            "orbit-rate pair excluded from the damping, required stable)",
            f"  kp {g.kp:.6g}  kd {g.kd:.6g}  k {g.k:.6g}  knut {g.knut:.6g}  "
            f"tau1 {g.tau1:.6g} s  tau2 {g.tau2:.6g} s"
            + ("" if r.tuned_pd else "   (kp, kd as given)"),
            f"  worst-case damping ratio {r.worst_case_damping_ratio:.4f}   "
            f"(nominal {r.nominal_damping_ratio:.4f})",
            f"  slowest time constant over the corners (orbit pair excepted) "
            f"{_fmt_tc(r.slowest_time_constant)}"
            + (f"; at the search bounds: {', '.join(r.at_bounds)}" if r.at_bounds else ""),
            f"  stable at every corner: {'yes' if r.stable_at_all_corners else 'NO'} "
            f"(certified eigenvalues), exact Routh-Hurwitz: "
            f"{'yes' if r.exact_hurwitz_all_corners else 'NO'}",
            f"  {ic.samples} random interior points: worst damping "
            f"{ic.worst_case_damping_ratio:.4f}, all stable: "
            f"{'yes' if ic.all_stable else 'NO'}",
            f"  {r.evaluations} designs x {corners_} corners in {r.seconds:.1f} s "
            f"({r.corner_evaluations} corner evaluations)"]


def _region_lines(r):
    L = [f"Sign regions (best design of each; region {r.best_region} reported above; "
         "certified = eigenvalues certified and exact Routh-Hurwitz at every corner):",
         f"  {'region':<32}{'k':>11}{'knut':>12}{'tau1':>9}{'tau2':>9}{'worst-case':>12}"
         + (f"{'objective':>12}" if r.pointing else "") + "  certified"]
    for e in r.regions:
        g = e.design
        L.append(f"  {e.region:<32}{g.k:>11.4g}{g.knut:>12.4g}"
                 + (f"{g.tau1:>9.4g}{g.tau2:>9.4g}" if g.knut else f"{'-':>9}{'-':>9}")
                 + f"{e.worst_case_damping_ratio:>12.4f}"
                 + (f"{e.objective_value:>12.4g}" if r.pointing else "") + "  "
                 + ("yes" if e.certified else
                    "NO (no design stable at every corner)" if not e.stable_at_all_corners
                    else "NO (exact Routh-Hurwitz fails)"))
    return L


def _baseline_lines(r):
    L = ["Compared with the configured (paper) designs, same box:",
         f"  {'design':<56}{'worst-case':>11}{'nominal':>10}{'slowest tc':>12}  stable"]
    for b in r.baselines:
        L.append(f"  {b.name:<56}{b.worst_case_damping_ratio:>11.4f}"
                 f"{b.nominal_damping_ratio:>10.4f}{_fmt_tc(b.slowest_time_constant):>12}  "
                 f"{'yes' if b.stable_at_all_corners else 'NO'}")
    L.append(f"  {'tuned':<56}{r.worst_case_damping_ratio:>11.4f}"
             f"{r.nominal_damping_ratio:>10.4f}{_fmt_tc(r.slowest_time_constant):>12}  "
             f"{'yes' if r.stable_at_all_corners else 'NO'}")
    if r.improvement:
        L.append(f"  tuned / best stable configured design ({r.best_baseline.name}): "
                 f"{r.improvement:.2f} x the worst-case damping")
    if r.sampled_law:
        from derive.analysis.sim import simulate
        L += ["", simulate.format_sampled_check(r.sampled_law)]
    return L


def format_result(r):
    """Readable text of a :class:`TuneResult`."""
    if r.pointing:
        return tune_pointing.format_result(r, _summary_lines(r), _region_lines(r),
                                           _baseline_lines(r))
    return "\n".join(_summary_lines(r) + [""] + _region_lines(r) + [""] + _baseline_lines(r))
