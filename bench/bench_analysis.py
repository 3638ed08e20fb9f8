"""Benchmarks of the analysis tools (`make bench` picks up ``run()``).

Rows (name, seconds, note): one ``analyze`` in process and as a fresh
``python -m derive analyze --json``; a root-locus sweep of 10,000 values of k
(CasADi ``map`` + batched companion eigenvalues, target < 1 s) and of K_nut;
the exact Hurwitz k range; ``tune`` at its default budget, every sign region
against the single-box search it replaced (same process, same run; the
ratio rows are ratios, not seconds), and ``--objective pointing`` (with and
without the wheel-tilt loop) as a ratio against the nutation objective of
the same run.
"""
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))      # bench/single_box.py


def _median(fn, repeats):
    ts = []
    out = None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), out


def run():
    import numpy as np

    from derive.model import stability
    from derive.analysis.report import analyze
    from derive.analysis.plant import config
    from derive.analysis.loops import exact
    from derive.analysis.loops import locus
    from derive.model.symbols import k as K
    sc = config.load()
    rows = []
    analyze.analyze(sc)                                   # warm imports and caches
    t, _ = _median(lambda: analyze.analyze(sc), 5)
    rows.append(("analyze (in process)", t, "median of 5; exact Hurwitz ranges of (31), (41)"))
    t, _ = _median(lambda: subprocess.run([sys.executable, "-m", "derive", "analyze", "--json"],
                                          cwd=ROOT, check=True, capture_output=True), 3)
    rows.append(("python -m derive analyze --json", t, "median of 3, fresh interpreter"))
    ks = np.linspace(-100.0, 100.0, 10_000)
    locus.in_k(sc, ks[:10])
    t, L = _median(lambda: locus.in_k(sc, ks), 5)
    rows.append(("root locus of (31), 10,000 k", t, f"median of 5; target < 1 s; "
                 f"{L.roots.size} roots"))
    kn = np.linspace(0.0, 1e5, 10_000)
    t, L = _median(lambda: locus.in_knut(sc, kn), 5)
    rows.append(("root locus of (41), 10,000 K_nut", t, f"median of 5; {L.roots.size} roots"))
    t, ok = _median(lambda: locus.certified_stable(L.coeffs, L.roots), 5)
    rows.append(("certified stability, 10,000 cases", t, "error bounds on every root"))
    cl = exact.charpoly_pd(sc.p, sc.h, sc.eta, sc.kp, sc.kd, K)
    t, res = _median(lambda: stability.stable_gain_set(cl, K), 3)
    rows.append(("exact k range of (31) (Hurwitz)", t,
                 f"0 < k < {res.intervals[0][1]:.9g}"))
    rows += bench_tune(sc)
    return rows


def bench_tune(sc, budget=6000):
    """``tune`` at the default budget, in this process and run: the single-box
    search it replaced (``bench/single_box.py``: one box, k of either sign,
    K_nut > 0, SciPy DE + Nelder-Mead on the CasADi-evaluated loops), one
    region, and every sign region (the default)."""
    from derive.analysis.design import tune
    import single_box
    tune.tune(sc, budget=120)                             # warm imports and caches
    out = {"single": (None, single_box.run(sc, budget))}
    out["single"] = (out["single"][1].seconds, out["single"][1])
    for key, kw in (("one", {"regions": ("k+,knut+",)}),
                    ("all", {}), ("pointing", {"objective": "pointing"}),
                    ("tilt", {"objective": "pointing", "tilt": True})):
        t = time.perf_counter()
        r = tune.tune(sc, budget=budget, **kw)
        out[key] = (time.perf_counter() - t, r)
    ts, rs = out["single"]
    to, ro = out["one"]
    ta, ra = out["all"]
    tp, rp = out["pointing"]
    tt, rt = out["tilt"]
    note = lambda r: (f"worst-case damping {r.worst_case_damping_ratio:.4f} ({r.best_region}); "
                      f"{r.evaluations} designs, {r.corner_evaluations} corner evaluations")
    return [(f"tune, single box (before regions), {budget}", ts, note(rs)),
            (f"tune, region k+,knut+ only, {budget}", to, note(ro)),
            (f"tune, all {len(ra.regions)} sign regions, {budget}", ta, note(ra)),
            ("tune, all regions / single box", ta / ts,
             "ratio of the two times above (target <= 1)"),
            (f"tune --objective pointing, {budget}", tp,
             f"worst-case damping with the orbit pair "
             f"{rp.best_extra['worst_case_damping_ratio_with_orbit_pair']:.4g} ({rp.best_region})"),
            ("tune, pointing / nutation objective", tp / ta,
             "ratio of the pointing and the all-regions (nutation) times above"),
            (f"tune --objective pointing --tilt, {budget}", tt,
             f"worst-case damping with the orbit pair "
             f"{rt.best_extra['worst_case_damping_ratio_with_orbit_pair']:.4g} ({rt.best_region}; "
             f"{len(rt.regions)} regions)"),
            ("tune, pointing with tilt / nutation objective", tt / ta,
             "ratio of the tilt-loop and the all-regions (nutation) times above")]


if __name__ == "__main__":
    for name, secs, note in run():
        print(f"  {name:<42}{secs:10.4f}{'  ' if 'ratio' in note else ' s'}   {note}")
