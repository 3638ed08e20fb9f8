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

Objective: the worst, over the ``2^n`` corners of the box
(:mod:`.tune_box`: Ix, Iy, Iz each +-5 %, Ixz +-20 %, h +-10 % by default,
``2^5 = 32`` corners; on the general model Ixy and Iyz too, ``2^7 = 128``;
each width set by ``[uncertainty]``), of the smallest damping ratio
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
reported design at random interior points of the box.

The pieces: the records (:mod:`.records`), the regions and their bounds
(:mod:`.regions`), the search (:mod:`.search`), the certificate
(:mod:`.certify`), the box and its scoring (:mod:`.tune_box`); this module
runs them and formats the result.
"""
import math
import time
from dataclasses import dataclass

import numpy as np

from derive.errors import InputError
from derive.analysis.design import tune_pointing
# the box and the scoring live below this module and tune_pointing; tune's API keeps them
from derive.analysis.design.tune_box import (BOX, OBJECTIVES, POINTING_METRICS,  # noqa: F401
                                      PRODUCT_RELATIVE, TILT_SIGN_PAIRS, TILT_VARIABLES,
                                      Objective, _plants, _root_stats, box_defaults,
                                      box_names, box_text, box_widths, configured_designs,
                                      corner_count, corners, evaluate, exact31, exact41,
                                      nominal_box)
from derive.analysis.plant.types import Design
from derive.analysis.design.records import (Baseline, InteriorCheck,  # noqa: F401
                                            RegionResult, TuneResult, _tc)
from derive.analysis.design.regions import (DECADES, REGIONS, Region,  # noqa: F401
                                            baselines, check_coupled, regions_of,
                                            search_bounds)
from derive.analysis.design.search import (CONVERGED, HARD_CORNERS, POPSIZE,  # noqa: F401
                                           _Scorer, _search_regions)
from derive.analysis.design.certify import (ExactCorners, exact_check,  # noqa: F401
                                            interior_check)


#: Smallest accepted ``budget`` (designs per region).
MIN_BUDGET = 100
#: Exit status of ``tune`` when no design was certified (the result is
#: still printed); 0: the reported design is certified; 2: bad input.
NOT_CERTIFIED_STATUS = 1


def _check_inputs(sc, budget, seed, tune_pd):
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


def _starts(sc, regs, objective=None):
    """The configured design as a starting point of the regions whose signs it
    has (``--objective pointing``: its ``k`` within the pitch budget,
    :func:`derive.analysis.design.tune_pointing.within_budget`)."""
    ksign = 0 if sc.k == 0 else (1 if sc.k > 0 else -1)
    nsign = 0 if sc.knut == 0 else (1 if sc.knut > 0 else -1)
    start = sc.design
    if objective is not None and objective.name == "pointing":
        start = tune_pointing.within_budget(sc, start)
    return {r.name: [start] for r in regs
            if ksign in (0, r.k_sign) and (nsign == r.knut_sign or not r.network)}


def _search_every_region(sc, box, bounds, budget, seed, regions, say, t0, objective=None,
                         tilt_signs=None):
    """Every sign region searched in lockstep (:func:`_search_regions`),
    each region's best checked exactly at every corner (:class:`ExactCorners`)."""
    objective = objective or Objective()
    regs = regions_of(bounds, regions, tilt_signs if objective.tilt else None)
    S, scorer = _search_regions(sc, box, regs, budget, seed, _starts(sc, regs, objective),
                                say, t0, objective)
    say("  exact Routh-Hurwitz check at every corner of each region's best")
    ec = ExactCorners(sc, box, tilt=objective.tilt)
    entries = [_region_entry(sc, s.r.name, s.r.k_sign, s.r.knut_sign,
                             s.r.decode(s.x[None, :], sc)[0], box,
                             lambda d: all(ec.hurwitz(d)), s.r.names, s.x, s.count, objective)
               for s in S]
    return _Searched(entries, {s.r.name: s.history for s in S}, scorer.designs,
                     scorer.corner_evaluations)


def tune(sc, budget=6000, seed=0, tune_pd=False, progress=None, regions=None,
         sampled_dt=None, objective="nutation", pointing_metric=None,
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
    adds the wheel-tilt gains ``K_tp, K_td`` to the searched variables. Either
    metric is subject to the constraints of
    :func:`derive.analysis.design.tune_pointing.constrain` (every mode but the
    orbit-rate pair damped at least ``NON_ORBIT_DAMPING_FLOOR``, the pitch per
    roll within ``PITCH_PER_ROLL``; ``|k|`` is searched within that budget). The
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
        Names from :data:`REGIONS` (default: all).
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
        error metric without a configured torque.
    NumericalError
        ``objective="pointing"`` and no region's best meets the constraints
        (one line: the constraints and how near the best came).
    """
    _check_inputs(sc, budget, seed, tune_pd)
    obj = _objective_of(sc, objective, pointing_metric, tilt)
    if not obj.tilt:                   # the tilt gains act on roll whatever Ixz is
        check_coupled(sc)
    t0 = time.perf_counter()
    box = corners(sc)
    bounds, sources = search_bounds(sc, tune_pd, detail=True)
    say = (lambda msg: print(msg, file=progress, flush=True)) if progress else (lambda msg: None)
    tilt_signs = None
    if obj.name == "pointing":
        tune_pointing.pitch_bounds(bounds, sources)
    if obj.tilt:
        tb, tilt_signs, tsrc = tune_pointing.tilt_bounds(sc)
        bounds.update(tb)
        sources.update(tsrc)
    found = _search_every_region(sc, box, bounds, budget, seed, regions, say, t0, obj,
                                 tilt_signs)
    best = max(found.entries, key=RegionResult.rank)
    if obj.name == "pointing":
        tune_pointing.check_met(best, obj)
    tl = best.extra["tilt"] if obj.tilt else None
    tl = None if tl is None else np.array([[tl["ktp"], tl["ktd"]]])
    inside = interior_check(sc, best.design, tilt=tl)
    base = baselines(sc, box, obj)
    sampled = None
    from derive.analysis.sim import simulate
    if not obj.tilt and not best.certified:
        sampled = {**dict.fromkeys(simulate.SAMPLED_CHECK_KEYS), "law": "sampled",
                   "rel_tol": simulate.DECAY_REL_TOL, "within_tolerance": False,
                   "note": "not compared: no certified design (the best found is not stable "
                           "at every corner)"}
    elif not obj.tilt:
        say("  the design flown on the sampled flight law (nutation decay vs the continuous law)")
        sampled = simulate.check_sampled(sc, dict(best.design), sampled_dt)
    secs = time.perf_counter() - t0
    say(f"tune: worst-case damping {best.worst_case_damping_ratio:.4f} (region "
        f"{best.region}) in {secs:.1f} s ({found.evaluations} designs)"
        + ("" if best.certified else "; NO certified design"))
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
        box_defaults=box_defaults(sc),
        best_extra=dict(best.extra), units=sc.units)


def _objective_of(sc, objective, metric, tilt):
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
    obj = Objective("pointing", metric, bool(tilt))
    if obj.error:
        tune_pointing.check_disturbance(sc)
    return obj


def _fmt_tc(tc):
    return "-" if tc is None else f"{tc:.4g} s"


def _summary_lines(r):
    g, ic = r.design, r.interior_check
    unc = box_text(r.uncertainty, r.uncertainty_absolute, r.box_defaults)
    corners_ = corner_count(r.box)
    what = ("orbit-rate pair excluded from the damping, required stable" if not r.pointing else
            "the damping ratio below excepts the orbit-rate pair, held at the floor or above; "
            "the pointing lines count every pole")
    head = [] if r.certified else [
        f"NO CERTIFIED DESIGN: no design searched is stable at every corner of the box "
        f"(eigenvalues certified and exact Routh-Hurwitz); the best found, below, is not a "
        f"design to fly (exit status {NOT_CERTIFIED_STATUS})"]
    return head + [f"{'Tuned' if r.certified else 'Best (NOT certified)'} design (worst case "
                   f"over the {corners_} corners of {unc}; {what})",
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


def _objective_text(v):
    """A region's objective column: its value, or ``outside`` (the pointing
    constraints broken, :func:`derive.analysis.design.tune_pointing.constrain`)."""
    return f"{v:>12.4g}" if math.isfinite(v) else f"{'outside':>12}"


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
                 + (_objective_text(e.objective_value) if r.pointing else "") + "  "
                 + ("yes" if e.certified else
                    "NO (no design stable at every corner)" if not e.stable_at_all_corners
                    else "NO (exact Routh-Hurwitz fails)"))
    return L


def _baseline_lines(r):
    L = ["Compared with the configured designs, same box:",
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
