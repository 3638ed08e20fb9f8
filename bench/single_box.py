"""The single-box search ``tune`` replaced, kept as ``make bench``'s
reference: one box over ``k`` (either sign, linear), ``log10 K_nut`` (``K_nut >
0`` only), ``log10 tau1``, ``log10 tau2``, SciPy's differential evolution on
the CasADi-evaluated loops (:func:`derive.analysis.design.tune_box.evaluate`),
then Nelder-Mead. ``bench_analysis`` times the sign regions of ``tune``
against it."""
import math
import time
from types import SimpleNamespace

import numpy as np

from derive.analysis.design import tune
from derive.analysis.design.tune_box import corners, evaluate
from derive.analysis.design.search import POPSIZE
from derive.analysis.plant.types import design_rows

#: The name the bench prints for it.
SINGLE_BOX = "k any sign, knut+ (single box)"


def _search(sc, box, bounds, budget, seed, tune_pd, start, say):
    """The single-box search: one box, ``k`` linear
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


def run(sc, budget=6000, seed=0):
    """The search at ``budget`` designs: a namespace with the fields the
    bench prints (``worst_case_damping_ratio``, ``best_region``,
    ``evaluations``, ``corner_evaluations``) and ``seconds``."""
    t0 = time.perf_counter()
    box = corners(sc)
    bounds = tune.search_bounds(sc, False)
    start = sc.design.replace(k=max(sc.k, 0.0) if sc.k else 0.0, knut=max(sc.knut, 1.0))
    design, _, _, _, _, n = _search(sc, box, bounds, budget, seed, False, start,
                                    lambda msg: None)
    z, _, _ = evaluate(sc, [design], box)
    return SimpleNamespace(worst_case_damping_ratio=float(z[0]), best_region=SINGLE_BOX,
                           evaluations=n, corner_evaluations=n * len(box[0]),
                           seconds=time.perf_counter() - t0)
