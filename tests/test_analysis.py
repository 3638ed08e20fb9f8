"""derive.analysis: configuration files, analyze, vectorized root loci, tune,
the nonlinear simulation and the figures."""
import math

import numpy as np
import pytest

from derive.model import paper as paper_model
from derive.analysis.report import analyze
from derive.analysis.plant import config
from derive.analysis.report import figures
from derive.analysis.loops import locus
from derive.analysis.loops import loops
from derive.analysis.sim import simulate
from derive.analysis.design import tune

PAPER_TOML = config.example_path("paper").read_text()


# --------------------------------------------------------------------------
# configuration
# --------------------------------------------------------------------------

def test_default_is_the_paper(paper):
    sc = config.load()
    assert sc == paper                  # the default is the session's fixture
    for n in ("Ix", "Iy", "Iz", "Ixz", "h", "omega_0"):
        assert getattr(sc, n) == float(paper_model.TABLE_I_PARAMETERS[n])
    assert (sc.kp, sc.kd) == (paper_model.PAPER_GAINS["kp"], paper_model.PAPER_GAINS["kd"])
    assert sc.units == "in-lbf-s"


def test_si_example_loads():
    si = config.example("si_example")
    assert si.units == "SI" and si.omega_0 == 7.2921e-5
    assert 20 <= si.h <= 60
    r = analyze.analyze(si)
    assert r["pd"]["stable"] and r["nutation_network"]["stable"]


def _write(tmp_path, text, name="paper.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("edit, match", [
    (lambda t: t.replace("Ixz = 482.0", "Ixz = 482.0\nIxx = 1.0"), r"unknown key 'Ixx' in \[inertia\]"),
    (lambda t: t.replace("Iz = 3529.0", ""), r"missing value \[inertia\] Iz"),
    (lambda t: t.replace("Ix = 17581.0", "Ix = 1.0"), r"\[inertia\].*(triangle|positive definite)"),
    (lambda t: t.replace("Ixz = 482.0", "Ixz = 9000.0"), r"\[inertia\].*positive definite"),
    (lambda t: t.replace("h = 475.0", 'h = "475"'), r"\[wheel\] h must be a number"),
    (lambda t: t.replace("h = 475.0", "h = 0.0"), r"\[wheel\] h = 0.0: must satisfy h != 0"),
    (lambda t: t.replace("omega_0 = 7.2722e-5", "omega_0 = 7.2722e-5\nperiod = 86164.0"),
     r"exactly one of omega_0"),
    (lambda t: t.replace('units = "in-lbf-s"', 'units = "furlongs"'), r"units must be one of"),
    (lambda t: t.replace("[pd]", "[pdd]"), r"unknown key 'pdd'"),
    (lambda t: t.replace("tau1 = 35.9712", "tau1 = 0.0"), r"\[nutation_network\] .*tau1 > 0"),
    (lambda t: t.replace("tau1 = 35.9712", "tau1 = 1e300"), r"\[nutation_network\] tau1 = 1e\+300: must satisfy tau1 = 0 or in \[1e-6, 1e6\] s"),
    (lambda t: t.replace("eta = 0.0", "eta = 100.0"), r"\[wheel\] eta = 100.0: must satisfy \|eta\| <= 1 rad"),
    (lambda t: t.replace("omega_0 = 7.2722e-5", "omega_0 = 1e300"), r"\[orbit\] omega_0 = 1e\+300: must satisfy omega_0 in \[1e-7, 1e-2\] rad/s"),
    (lambda t: t.replace("Ix = 17581.0", "Ix = 1e300"), r"\[inertia\] Ix = 1e\+300: must satisfy Ix in \[1e-4, 1e8\]"),
    (lambda t: t + "\nnonsense = [", r"not valid TOML"),
])
def test_bad_files_name_the_field(tmp_path, edit, match):
    p = _write(tmp_path, edit(PAPER_TOML))
    with pytest.raises(config.ConfigError, match=match) as e:
        config.load(p)
    assert str(p) in str(e.value)


def test_orbit_from_altitude(tmp_path):
    p = _write(tmp_path, PAPER_TOML.replace("omega_0 = 7.2722e-5", "altitude = 35786.0"))
    assert config.load(p).omega_0 == pytest.approx(7.2921e-5, rel=1e-4)
    p = _write(tmp_path, PAPER_TOML.replace("omega_0 = 7.2722e-5", "period = 86164.1"))
    assert config.load(p).omega_0 == pytest.approx(2 * math.pi / 86164.1)


def test_overrides_validated(paper):
    assert paper.with_overrides(kp=30.0, k=None).kp == 30.0
    with pytest.raises(config.ConfigError, match="--kp"):
        paper.with_overrides(kp=float("nan"))
    with pytest.raises(config.ConfigError, match="tau2"):
        paper.with_overrides(tau2=-1.0)


# --------------------------------------------------------------------------
# analyze
# --------------------------------------------------------------------------

def test_analyze_keys(paper_result):
    for key in ("nutation_frequency", "open_loop_poles"):
        assert key in paper_result
    for key in ("poles", "k_damping_sign", "k_stable_range"):
        assert key in paper_result["pd"]
    for key in ("poles", "knut_critical"):
        assert key in paper_result["nutation_network"]
    assert all(len(p) == 2 for p in paper_result["pd"]["poles"])


def test_analyze_numbers(paper_result):
    # spec, Table I "what (19), (22) give": Gamma's nutation root 2.78559e-2
    assert paper_result["nutation_frequency"] == pytest.approx(2.78559e-2, rel=1e-5)
    ol = sorted(abs(complex(*p)) for p in paper_result["open_loop_poles"])
    assert ol[:2] == [0.0, 0.0]
    assert ol[2] == pytest.approx(7.2722e-5, rel=1e-9)
    assert paper_result["pd"]["k_damping_sign"] == 1          # spec: k > 0 damps nutation
    assert not paper_result["pd"]["stable"]                   # the configured k = -1
    lo, hi = paper_result["pd"]["k_stable_range"]
    assert lo == 0.0 and 72 < hi < 72.6
    assert paper_result["pd"]["orbit_pair_on_axis_at_k0"]
    crit = paper_result["nutation_network"]["knut_critical"]
    assert 1e4 < crit < 1e5 and paper_result["nutation_network"]["stable"]


@pytest.mark.slow
def test_analyze_eta(paper):
    """With a pivot angle the poles of (31) are those of the linear model
    (8)-(10) closed by the same law (python-control), and k of the computed
    damping sign is stable (at eta = 0.2 rad the sign flips: the wheel torque
    then also acts on yaw through sin eta)."""
    from derive.analysis.loops import interop
    e = 0.2
    r = analyze.analyze(paper.with_overrides(eta=e))
    sign = r["pd"]["k_damping_sign"]
    r2 = analyze.analyze(paper.with_overrides(eta=e, k=float(sign)))
    assert r2["pd"]["stable"]
    ev = np.sort_complex(interop.closed_loop_pd_ss(paper.with_overrides(eta=e), k=float(sign)).poles())
    got = np.sort_complex(np.array([complex(*p) for p in r2["pd"]["poles"]]))
    assert np.allclose(got, ev, rtol=1e-9, atol=1e-12)
    lo, hi = r2["pd"]["k_stable_range"]
    assert (lo if sign < 0 else hi) not in (None, 0.0) and 0.0 in (lo, hi)


def test_format_table_runs(paper_result):
    text = analyze.format_table(paper_result)
    assert "k range for asymptotic stability" in text and "critical knut" in text


# --------------------------------------------------------------------------
# vectorized root loci
# --------------------------------------------------------------------------

def test_batch_roots_match_numpy_roots(paper):
    ks = np.linspace(-50, 50, 37)
    L = locus.in_k(paper, ks)
    for c, r in zip(L.coeffs, L.roots):
        want = np.sort_complex(np.roots(c))
        got = np.sort_complex(r)
        assert np.allclose(got, want, rtol=1e-9, atol=1e-12 * np.abs(want).max())


def test_batch_roots_exact_zeros():
    C = np.array([[1.0, 3.0, 2.0, 0.0, 0.0], [1.0, -1.0, 0.5, 2.0, 1.0]])
    r = locus.batch_roots(C)
    assert np.count_nonzero(r[0] == 0) == 2
    assert np.allclose(np.sort_complex(r[1]), np.sort_complex(np.roots(C[1])))


def test_certified_stable_orbit_pair():
    """A pair at -1e-12 +- 7e-5 i is certified; at +1e-12 it is not; at
    -1e-24 (below what double precision resolves) it is not either: the
    error bound, not the sign of a rounded real part, decides."""
    w = 7.2722e-5
    for re, want in ((-1e-12, True), (1e-12, False), (-1e-24, False)):
        pair = np.poly([re + 1j * w, re - 1j * w, -0.02 + 0.07j, -0.02 - 0.07j]).real
        assert locus.certified_stable(pair)[0] == want


def test_locus_10000_matches_exact_range(paper, paper_result):
    ks = np.linspace(-100, 100, 10_000)
    L = locus.in_k(paper, ks)
    ok = locus.certified_stable(L.coeffs, L.roots)
    lo, hi = paper_result["pd"]["k_stable_range"]
    inside = (ks > lo) & (ks < hi)
    assert np.array_equal(ok, inside)


def test_combined_law_reduces(paper):
    # loops.combined is the generated charpoly_combined: equal to (41) at k = 0
    # to the rounding of a different evaluation order (a few ulp)
    c41 = loops.nutation(paper.p, paper.h, 0, paper.kp, paper.kd, 1e4, 30.0, 40.0)[0]
    cc = loops.combined(paper.p, paper.h, 0, paper.kp, paper.kd, 0.0, 1e4, 30.0, 40.0)[0]
    assert np.allclose(cc, c41, rtol=1e-14, atol=0)
    c31 = loops.pd(paper.p, paper.h, 0, paper.kp, paper.kd, 2.0)[0]
    cc = loops.combined(paper.p, paper.h, 0, paper.kp, paper.kd, 2.0, 0.0, 30.0, 40.0)[0]
    assert np.allclose(cc, np.convolve([1200.0, 70.0, 1.0], c31), rtol=1e-12)


# --------------------------------------------------------------------------
# tune (small budget)
# --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def tuned(paper):
    return tune.tune(paper, budget=300, seed=0)


@pytest.mark.slow
def test_tune_result(tuned):
    d = tuned.as_dict()
    for key in ("k", "knut", "tau1", "tau2", "kp", "kd", "worst_case_damping_ratio"):
        assert key in d
    assert d["stable_at_all_corners"] and d["exact_hurwitz_all_corners"]
    net = [b for b in tuned.baselines if b["knut"] > 0][0]
    # the configured network design is in the initial population: never worse
    assert d["worst_case_damping_ratio"] >= net["worst_case_damping_ratio"]
    assert d["worst_case_damping_ratio"] > 0.1
    paper_k = [b for b in tuned.baselines if b["k"] == -1.0][0]
    assert not paper_k["stable_at_all_corners"]       # k = -1 as printed: unstable


@pytest.mark.slow
def test_tune_worst_case_recomputed_independently(paper, tuned):
    """Worst-case damping from the closed-loop state-space eigenvalues
    (python-control interop, linear_model) at every corner."""
    from derive.analysis.loops import interop
    d = tuned.design
    P, H, _ = tune.corners(paper)
    worst = np.inf
    for p, hh in zip(P, H):
        c = config.Spacecraft(**{**paper.__dict__, "Ix": p[0], "Iy": p[1], "Iz": p[2],
                                 "Ixz": p[3], "h": hh})
        ev = interop.closed_loop_ss(c, **d).poles()
        assert ev.real.max() < 0
        ev = ev[np.abs(ev) >= 2 * paper.omega_0]
        worst = min(worst, (-ev.real / np.abs(ev)).min())
    assert worst == pytest.approx(tuned.worst_case_damping_ratio, rel=1e-6)


def test_tune_budget_error(paper):
    with pytest.raises(ValueError, match="budget"):
        tune.tune(paper, budget=3)


# --------------------------------------------------------------------------
# simulation
# --------------------------------------------------------------------------

def test_nonlinear_matches_linear(paper):
    g = {"k": 1.0, "knut": 0.0}
    S = simulate.simulate(paper, g, duration=3000)
    t, z = simulate.simulate_linear(paper, g, duration=3000)
    amp = np.abs(z[:, :3]).max(axis=0)
    err = np.abs(S.angles - z[:, :3]).max(axis=0)
    assert np.all(err < 0.02 * amp.max())


def test_simulated_nutation_decays_with_damping_sign(paper, paper_result):
    """Roll-rate envelope: decays at about -Re of (31)'s nutation root for
    k = +1, grows for k = -1 (the paper's printed sign)."""
    for kv in (1.0, -1.0):
        S = simulate.simulate(paper, {"k": kv, "knut": 0.0}, duration=4000, n=8001)
        wy = S.x[:, 4]                          # roll body rate: nutation dominates
        first = np.abs(wy[S.t < 500]).max()
        last = np.abs(wy[S.t > 3500]).max()
        rate = math.log(last / first) / 3500.0
        from derive.model import numeric
        from derive.analysis.loops import exact
        rs = numeric.roots(exact.charpoly_pd(paper.p, paper.h, 0, paper.kp, paper.kd, kv), {})
        nut = min(rs, key=lambda z: abs(z - 1j * paper_result["nutation_frequency"]))
        assert rate == pytest.approx(nut.real, rel=0.15)
        assert (rate < 0) == (kv > 0)


def test_simulated_nutation_period(paper, paper_result):
    """Nonlinear nutation period at k = 0 = 2 pi / Im of (31)'s nutation root
    at k = 0 (the closed pitch loop shifts it from the open-loop 2.78559e-2)."""
    S = simulate.simulate(paper, {"k": 0.0, "knut": 0.0}, duration=2000, n=20001)
    wy = S.x[:, 4] - S.x[:, 4].mean()
    up = np.nonzero((wy[:-1] < 0) & (wy[1:] >= 0))[0]
    period = np.mean(np.diff(S.t[up]))
    w_cl = paper_result["pd"]["nutation_pole_at_k0"][1]
    assert period == pytest.approx(2 * math.pi / w_cl, rel=2e-4)
    assert abs(period - 2 * math.pi / paper_result["nutation_frequency"]) > 0.3


# --------------------------------------------------------------------------
# figures (quick mode, two of them)
# --------------------------------------------------------------------------

@pytest.mark.slow
def test_figures_quick(paper, tmp_path):
    paths = figures.make_figures(paper, out=tmp_path, only=["fig4", "fig8"], quick=True, stream=None)
    assert [p.name for p in paths] == ["fig4_root_locus_k.png", "fig8_root_locus_knut.png"]
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000
    with pytest.raises(ValueError, match="fig9"):
        figures.make_figures(paper, out=tmp_path, only=["fig9"], stream=None)


@pytest.mark.slow
def test_negative_h_is_a_wheel_spinning_the_other_way():
    """h < 0 is physical: the sign of k that damps nutation flips with it."""
    from derive.analysis.report import analyze
    from derive.analysis.plant import config
    sc = config.load().with_overrides(h=-475.0, k=1.0)
    r = analyze.analyze(sc)
    assert r["nutation_frequency"] > 0
    assert r["pd"]["k_damping_sign"] == -1
    assert analyze.analyze(config.load().with_overrides(k=1.0))["pd"]["k_damping_sign"] == +1
