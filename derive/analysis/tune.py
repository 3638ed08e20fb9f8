"""``python -m derive tune``: gains that maximize the worst-case damping ratio.

The design is the combined law (25)-(27) + (37)-(38),

    h_dot = (KP + KD s)(theta + k phi) + G_nut(s) phi,
    G_nut = K_nut s / ((1 + tau1 s)(1 + tau2 s)),

whose characteristic polynomial is ``CL41 + (1 + tau1 s)(1 + tau2 s)(CL31(k) - CL31(0))``
(:func:`derive.analysis.loops.combined`), evaluated for whole populations of
candidate designs at every corner of the uncertainty box at once with the
generated CasADi functions ``charpoly_pd`` and ``charpoly_nutation``
(``Function.map``) -- the "import the generated CasADi functions" use case.

Objective: the worst, over the ``2^5 = 32`` corners of the box (Ix, Iy, Iz
each +-5 %, Ixz +-20 %, h +-10 % by default), of the smallest damping ratio
``-Re(s)/|s|`` of the closed-loop poles, the orbit-rate pair (``|s| < 2 omega_0``)
excepted; constraint: every pole, the orbit-rate pair included, strictly in
the left half-plane at every corner beyond its a-posteriori error bound
(:func:`derive.analysis.locus.certified_stable`). Infeasible designs are ranked
by how far right their worst pole is, so the search is pulled back to stability.

Search: differential evolution (SciPy, seeded, whole generations vectorized)
on ``k``, ``log10 K_nut``, ``log10 tau1``, ``log10 tau2`` (and ``log10 KP``,
``log10 KD`` with ``tune_pd``), then a bounded Nelder-Mead polish. The result
is re-checked at every corner with the exact Routh-Hurwitz test on the
exactly evaluated polynomial, and at random interior points of the box.
"""
import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import stability
from ..errors import InputError
from ..symbols import k as K, knut as KNUT
from . import exact, locus, loops

BOX = ("Ix", "Iy", "Iz", "Ixz", "h")


def corners(sc):
    """Every corner of the uncertainty box around ``sc``: ``(P (32, 5), H (32,),
    signs (32, 5))``. Raises ValueError naming the corner when one is not a
    physical rigid body."""
    from .. import model
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=len(BOX))))
    base = {"Ix": sc.Ix, "Iy": sc.Iy, "Iz": sc.Iz, "Ixz": sc.Ixz, "h": sc.h}
    P, H = [], []
    for sg in signs:
        v = {n: base[n] * (1.0 + sg[i] * sc.uncertainty.get(n, 0.0)) for i, n in enumerate(BOX)}
        try:
            model.validate_parameters(v["Ix"], v["Iy"], v["Iz"], v["Ixz"], sc.omega_0)
        except ValueError as e:
            raise ValueError(f"uncertainty box corner {dict(zip(BOX, sg))} is not physical: "
                             f"{e}") from None
        P.append([v["Ix"], v["Iy"], v["Iz"], v["Ixz"], sc.omega_0])
        H.append(v["h"])
    return np.array(P), np.array(H), signs


def _group_eval(P, H, eta, kp, kd, k, knut, tau1, tau2, omega_0):
    """Rows of (design x corner): worst non-orbit damping, certified stability,
    worst (Re + bound)/|s|."""
    if np.all(knut == 0):
        C = loops.pd(P, H, eta, kp, kd, k)
    else:
        C = loops.combined(P, H, eta, kp, kd, k, knut, tau1, tau2)
    R = locus.batch_roots(C)
    bound = locus.root_error_bound(C, R)
    mag = np.abs(R)
    ok = np.all(R.real + bound < 0, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        viol = np.max((R.real + bound) / np.where(mag > 0, mag, 1.0), axis=1)
    z = loops.damping(R)
    orbit = mag < 2 * omega_0
    z = np.where(orbit, np.inf, z)
    decay = np.min(np.where(orbit, np.inf, -R.real), axis=1)
    return np.min(z, axis=1), ok, viol, R, decay


def evaluate(sc, designs, box=None, return_roots=False, return_decay=False):
    """Worst-case damping of each design over the box corners.

    ``designs`` is an ``(S, 6)`` array of ``[kp, kd, k, knut, tau1, tau2]``.
    Returns ``(worst_zeta (S,), stable (S,), violation (S,))``, then with
    ``return_decay`` the slowest decay rate ``min(-Re s)`` over the non-orbit
    poles of every corner (S,), and with ``return_roots`` the roots
    (per design, a list of the corners' root arrays). ``stable`` means every
    pole of every corner certified in the open left half-plane.
    """
    P, H, _ = corners(sc) if box is None else box
    D = np.atleast_2d(np.asarray(designs, float))
    S, C = D.shape[0], P.shape[0]
    Pr = np.tile(P, (S, 1))
    Hr = np.tile(H, S)
    cols = [np.repeat(D[:, j], C) for j in range(6)]
    net = cols[3] != 0
    zeta = np.empty(S * C)
    ok = np.empty(S * C, bool)
    viol = np.empty(S * C)
    dec = np.empty(S * C)
    roots = [None] * (S * C)
    for mask in (net, ~net):
        if not mask.any():
            continue
        z, o, v, R, dc = _group_eval(Pr[mask], Hr[mask], sc.eta, *(c[mask] for c in cols),
                                     sc.omega_0)
        zeta[mask], ok[mask], viol[mask], dec[mask] = z, o, v, dc
        if return_roots:
            for i, r in zip(np.nonzero(mask)[0], R):
                roots[i] = r
    zeta = zeta.reshape(S, C).min(axis=1)
    ok = ok.reshape(S, C).all(axis=1)
    viol = viol.reshape(S, C).max(axis=1)
    out = (zeta, ok, viol)
    if return_decay:
        out += (dec.reshape(S, C).min(axis=1),)
    if return_roots:
        out += ([roots[i * C:(i + 1) * C] for i in range(S)],)
    return out


@dataclass
class TuneResult:
    """Outcome of :func:`tune` (``as_dict`` for JSON)."""
    design: dict
    worst_case_damping_ratio: float
    nominal_damping_ratio: float
    stable_at_all_corners: bool
    exact_hurwitz_all_corners: bool
    interior_check: dict
    baselines: list
    evaluations: int
    seconds: float
    bounds: dict
    tuned_pd: bool
    uncertainty: dict
    history: list = field(default_factory=list)
    slowest_time_constant: float = None
    at_bounds: list = field(default_factory=list)

    def as_dict(self):
        d = dict(self.design)
        d.update({
            "worst_case_damping_ratio": self.worst_case_damping_ratio,
            "nominal_damping_ratio": self.nominal_damping_ratio,
            "stable_at_all_corners": self.stable_at_all_corners,
            "exact_hurwitz_all_corners": self.exact_hurwitz_all_corners,
            "corners": 2 ** len(BOX),
            "uncertainty": self.uncertainty,
            "interior_check": self.interior_check,
            "baselines": self.baselines,
            "evaluations": self.evaluations,
            "seconds": self.seconds,
            "bounds": self.bounds,
            "tuned_pd": self.tuned_pd,
            "slowest_time_constant": self.slowest_time_constant,
            "at_search_bounds": self.at_bounds,
        })
        best = max((b for b in self.baselines if b["stable_at_all_corners"]),
                   key=lambda b: b["worst_case_damping_ratio"], default=None)
        d["best_baseline"] = None if best is None else best["name"]
        d["improvement_over_best_baseline"] = (
            None if best is None or best["worst_case_damping_ratio"] <= 0 else
            self.worst_case_damping_ratio / best["worst_case_damping_ratio"])
        return d


def _row(kp, kd, k, knut, tau1, tau2):
    return [kp, kd, k, knut, tau1, tau2]


def baselines(sc, box=None):
    """The configured designs, scored like the tuned one: (31) with the
    configured ``k``; (31) with ``k`` of the sign that damps nutation (when
    it differs); (41) with the configured network (``k = 0``)."""
    cl31 = exact.charpoly_pd(sc.p, sc.h, sc.eta, sc.kp, sc.kd, K)
    from .. import closed_loop
    om = _nutation_frequency(sc)
    sens, _ = closed_loop.k_damping_sensitivity(cl31, {}, om)
    sign = -1.0 if sens.real > 0 else 1.0
    items = [(f"(31) PD + roll, k = {sc.k:g} (configured)",
              _row(sc.kp, sc.kd, sc.k, 0.0, sc.tau1, sc.tau2))]
    if sc.k != 0 and math.copysign(1.0, sc.k) != sign:
        items.append((f"(31) PD + roll, k = {sign * abs(sc.k):g} (damping sign)",
                      _row(sc.kp, sc.kd, sign * abs(sc.k), 0.0, sc.tau1, sc.tau2)))
    items.append((f"(41) network, knut = {sc.knut:g}, tau = {sc.tau1:.4g}/{sc.tau2:.4g} s, "
                  "k = 0", _row(sc.kp, sc.kd, 0.0, sc.knut, sc.tau1, sc.tau2)))
    D = np.array([r for _, r in items])
    zw, ok, _, dec = evaluate(sc, D, box, return_decay=True)
    zn, okn, _ = evaluate(sc, D, box=(np.array([sc.p]), np.array([sc.h]), None))
    out = []
    for (name, r), z, o, z0, o0, dc in zip(items, zw, ok, zn, okn, dec):
        out.append({"name": name, "kp": r[0], "kd": r[1], "k": r[2], "knut": r[3],
                    "tau1": r[4], "tau2": r[5], "worst_case_damping_ratio": float(z),
                    "stable_at_all_corners": bool(o), "nominal_damping_ratio": float(z0),
                    "stable_nominal": bool(o0),
                    "slowest_time_constant": _tc(dc)})
    return out


def _tc(decay):
    """Time constant 1/decay (s); None when not decaying."""
    return float(1.0 / decay) if decay > 0 and math.isfinite(decay) else None


def _nutation_frequency(sc):
    r = locus.batch_roots(loops.open_loop(sc.p, sc.h, sc.eta))[0]
    return float(np.max(np.abs(r.imag)))


def search_bounds(sc, tune_pd=False):
    """Box of the search, scaled from the spacecraft: ``k`` within 1.5 times
    the exact stable ``k`` range of (31) at the nominal plant, ``K_nut`` from
    1e-4 to 3 times the exact critical ``K_nut`` of (41), ``tau`` within a
    factor 30 of ``1/omega_nut``, ``KP, KD`` within a factor 10 of the given ones."""
    res31 = stability.stable_gain_set(exact.charpoly_pd(sc.p, sc.h, sc.eta, sc.kp, sc.kd, K), K)
    ends = [abs(v) for iv in res31.intervals for v in iv if math.isfinite(v)]
    kmax = 1.5 * max(ends) if ends else 100.0
    res41 = stability.stable_gain_set(
        exact.charpoly_nutation(sc.p, sc.h, sc.eta, sc.kp, sc.kd, KNUT, sc.tau1, sc.tau2), KNUT)
    crit = stability.critical_from(res41)
    kn_hi = 3.0 * crit if crit and math.isfinite(crit) else max(sc.knut, 1.0) * 100.0
    tau_n = 1.0 / _nutation_frequency(sc)
    b = {"k": (-kmax, kmax), "log10_knut": (math.log10(kn_hi) - 4.5, math.log10(kn_hi)),
         "log10_tau1": (math.log10(tau_n / 30), math.log10(tau_n * 30)),
         "log10_tau2": (math.log10(tau_n / 30), math.log10(tau_n * 30))}
    if tune_pd:
        b["log10_kp"] = (math.log10(sc.kp) - 1, math.log10(sc.kp) + 1)
        b["log10_kd"] = (math.log10(sc.kd) - 1, math.log10(sc.kd) + 1)
    return b


def _decode(X, sc, tune_pd):
    """(d, S) search vectors -> (S, 6) designs."""
    X = np.atleast_2d(X)
    S = X.shape[1]
    kp = 10 ** X[4] if tune_pd else np.full(S, sc.kp)
    kd = 10 ** X[5] if tune_pd else np.full(S, sc.kd)
    return np.stack([kp, kd, X[0], 10 ** X[1], 10 ** X[2], 10 ** X[3]], axis=1)


def _encode(design, tune_pd):
    kp, kd, k, knut, t1, t2 = design
    x = [k, math.log10(max(knut, 1e-300)), math.log10(t1), math.log10(t2)]
    if tune_pd:
        x += [math.log10(kp), math.log10(kd)]
    return np.array(x)


def exact_check(sc, design, box=None):
    """Exact Routh-Hurwitz test of the combined loop at every corner (the
    polynomial evaluated exactly from the generated CasADi functions)."""
    P, H, _ = corners(sc) if box is None else box
    kp, kd, k, knut, t1, t2 = design
    for p, h in zip(P, H):
        if knut == 0:
            cl = exact.charpoly_pd(list(p), float(h), sc.eta, kp, kd, k)
        else:
            cl = exact.charpoly_combined(list(p), float(h), sc.eta, kp, kd, k, knut, t1, t2)
        if not stability.is_hurwitz(exact.coefficients(cl)):
            return False
    return True


def interior_check(sc, design, n=512, seed=1):
    """Worst damping and stability at ``n`` random points inside the box."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(-1, 1, size=(n, len(BOX)))
    base = np.array([sc.Ix, sc.Iy, sc.Iz, sc.Ixz, sc.h])
    rel = np.array([sc.uncertainty.get(nm, 0.0) for nm in BOX])
    V = base * (1 + u * rel)
    P = np.column_stack([V[:, :4], np.full(n, sc.omega_0)])
    z, ok, _ = evaluate(sc, [design], box=(P, V[:, 4], None))
    # evaluate() reduces over the "corners" it is given: here the random points
    return {"samples": n, "worst_case_damping_ratio": float(z[0]), "all_stable": bool(ok[0])}


def tune(sc, budget=6000, seed=0, tune_pd=False, progress=None):
    """Maximize the worst-case damping ratio over the box corners.

    Parameters
    ----------
    sc : Spacecraft
        Nominal plant, starting design and uncertainty box.
    budget : int
        Designs evaluated (each at all 32 corners), split 2:1 between
        differential evolution and the Nelder-Mead polish.
    seed : int
        Seed of the search (results are reproducible).
    tune_pd : bool
        Also tune ``KP, KD``.
    progress : file or None
        Stream for progress lines (``None``: silent).

    Returns
    -------
    TuneResult
    """
    from scipy.optimize import differential_evolution, minimize
    if budget < 20:
        raise InputError(f"budget must be >= 20 design evaluations, got {budget}")
    t0 = time.perf_counter()
    box = corners(sc)
    bounds = search_bounds(sc, tune_pd)
    names = list(bounds)
    lo = np.array([bounds[n][0] for n in names])
    hi = np.array([bounds[n][1] for n in names])
    d = len(names)
    count = [0]
    history = []

    def score(X):
        D = _decode(X, sc, tune_pd)
        z, ok, v = evaluate(sc, D, box)
        count[0] += D.shape[0]
        return np.where(ok, -z, 1.0 + np.maximum(v, 0.0))

    popsize = 10
    npop = popsize * d
    de_budget = max(npop * 2, (2 * budget) // 3)
    maxiter = max(1, de_budget // npop - 1)      # + 1 for the initial population
    say = (lambda msg: print(msg, file=progress, flush=True)) if progress else (lambda msg: None)
    say(f"tune: {2 ** len(BOX)} corners, search over {', '.join(names)}; "
        f"differential evolution {maxiter} generations x {npop}, then Nelder-Mead")
    gen = [0]

    def cb(intermediate_result):
        gen[0] += 1
        f = float(intermediate_result.fun)
        history.append(f)
        if gen[0] % 10 == 0 or gen[0] == maxiter:
            best = -f if f <= 0 else float("nan")
            say(f"  generation {gen[0]:4d}/{maxiter}: best worst-case damping "
                f"{best:.4f}  ({count[0]} designs, {time.perf_counter() - t0:.1f} s)")

    start = np.clip(_encode(_row(sc.kp, sc.kd, max(sc.k, 0.0) if sc.k else 0.0,
                                 max(sc.knut, 1.0), sc.tau1, sc.tau2), tune_pd), lo, hi)
    de = differential_evolution(lambda X: score(X), list(zip(lo, hi)), maxiter=maxiter,
                                popsize=popsize, seed=seed, tol=0.0, atol=0.0, polish=False,
                                vectorized=True, updating="deferred", init="latinhypercube",
                                x0=start, callback=cb)
    x = de.x
    nm_budget = max(0, budget - count[0])
    if nm_budget > 0:
        say(f"  Nelder-Mead polish ({nm_budget} designs)")
        nm = minimize(lambda xx: float(score(xx[:, None])[0]), x, method="Nelder-Mead",
                      bounds=list(zip(lo, hi)),
                      options={"maxfev": nm_budget, "xatol": 1e-10, "fatol": 1e-12})
        if nm.fun <= float(score(x[:, None])[0]):
            x = nm.x
    design = _decode(x[:, None], sc, tune_pd)[0]
    z, ok, _, dec = evaluate(sc, [design], box, return_decay=True)
    at_bounds = [n for n, v, a, b in zip(names, x, lo, hi)
                 if min(v - a, b - v) <= 1e-6 * (b - a)]
    zn, _, _ = evaluate(sc, [design], box=(np.array([sc.p]), np.array([sc.h]), None))
    say("  exact Routh-Hurwitz check at every corner")
    exact_ok = exact_check(sc, design, box) if ok[0] else False
    inside = interior_check(sc, design)
    base = baselines(sc, box)
    secs = time.perf_counter() - t0
    kp, kd, k, knut, t1, t2 = (float(v) for v in design)
    say(f"tune: worst-case damping {float(z[0]):.4f} in {secs:.1f} s ({count[0]} designs)")
    return TuneResult(
        design={"kp": kp, "kd": kd, "k": k, "knut": knut, "tau1": t1, "tau2": t2},
        worst_case_damping_ratio=float(z[0]), nominal_damping_ratio=float(zn[0]),
        stable_at_all_corners=bool(ok[0]), exact_hurwitz_all_corners=bool(exact_ok),
        interior_check=inside, baselines=base, evaluations=count[0], seconds=secs,
        bounds={n: list(b) for n, b in bounds.items()}, tuned_pd=tune_pd,
        uncertainty={n: sc.uncertainty.get(n, 0.0) for n in BOX}, history=history,
        slowest_time_constant=_tc(dec[0]), at_bounds=at_bounds)


def _fmt_tc(tc):
    return "-" if tc is None else f"{tc:.4g} s"


def format_result(r):
    """Readable text of a :class:`TuneResult`."""
    d = r.as_dict()
    unc = ", ".join(f"{n} ±{100 * v:g}%" for n, v in r.uncertainty.items())
    L = [f"Tuned design (worst case over the {d['corners']} corners of {unc}; "
         "orbit-rate pair excluded from the damping, required stable)",
         f"  kp {d['kp']:.6g}  kd {d['kd']:.6g}  k {d['k']:.6g}  knut {d['knut']:.6g}  "
         f"tau1 {d['tau1']:.6g} s  tau2 {d['tau2']:.6g} s"
         + ("" if r.tuned_pd else "   (kp, kd as given)"),
         f"  worst-case damping ratio {d['worst_case_damping_ratio']:.4f}   "
         f"(nominal {d['nominal_damping_ratio']:.4f})",
         f"  slowest time constant over the corners (orbit pair excepted) "
         f"{_fmt_tc(d['slowest_time_constant'])}"
         + (f"; at the search bounds: {', '.join(d['at_search_bounds'])}"
            if d['at_search_bounds'] else ""),
         f"  stable at every corner: {'yes' if d['stable_at_all_corners'] else 'NO'} "
         f"(certified eigenvalues), exact Routh-Hurwitz: "
         f"{'yes' if d['exact_hurwitz_all_corners'] else 'NO'}",
         f"  {d['interior_check']['samples']} random interior points: worst damping "
         f"{d['interior_check']['worst_case_damping_ratio']:.4f}, all stable: "
         f"{'yes' if d['interior_check']['all_stable'] else 'NO'}",
         f"  {d['evaluations']} designs x {d['corners']} corners in {d['seconds']:.1f} s", "",
         "Compared with the configured (paper) designs, same box:",
         f"  {'design':<56}{'worst-case':>11}{'nominal':>10}{'slowest tc':>12}  stable"]
    for b in r.baselines:
        L.append(f"  {b['name']:<56}{b['worst_case_damping_ratio']:>11.4f}"
                 f"{b['nominal_damping_ratio']:>10.4f}{_fmt_tc(b['slowest_time_constant']):>12}  "
                 f"{'yes' if b['stable_at_all_corners'] else 'NO'}")
    L.append(f"  {'tuned':<56}{d['worst_case_damping_ratio']:>11.4f}"
             f"{d['nominal_damping_ratio']:>10.4f}{_fmt_tc(d['slowest_time_constant']):>12}  "
             f"{'yes' if d['stable_at_all_corners'] else 'NO'}")
    if d["improvement_over_best_baseline"]:
        L.append(f"  tuned / best stable configured design ({d['best_baseline']}): "
                 f"{d['improvement_over_best_baseline']:.2f} x the worst-case damping")
    return "\n".join(L)
