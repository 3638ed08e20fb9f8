"""derive.analysis.design.tune: every sign region of k and K_nut searched, a
meaningful range when the stable k range is unbounded, the fast evaluation
exact in what it decides, bad inputs as one-line user errors.

Truth is computed independently of the code under test: the nutation root's
slope by finite differences of (31) built from the transfer polynomials
(19), (22) (the spec formula, another generated function); closed-loop
eigenvalues of a state-space model assembled here from ``linear_model``;
the exact Routh-Hurwitz test on the polynomial rebuilt corner by corner;
the CasADi-evaluated loops of :func:`tune.evaluate`.
"""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from derive.model import stability
from derive.analysis.plant import config
from derive.analysis.loops import exact
from derive.analysis.loops import loops
from derive.analysis.design import tune
from derive.errors import InputError

ROOT = Path(__file__).resolve().parents[1]

#: Keys of ``tune --json`` before the sign regions (a contract: all kept).
OLD_KEYS = ("kp", "kd", "k", "knut", "tau1", "tau2", "worst_case_damping_ratio",
            "nominal_damping_ratio", "stable_at_all_corners", "exact_hurwitz_all_corners",
            "corners", "uncertainty", "interior_check", "baselines", "evaluations", "seconds",
            "bounds", "tuned_pd", "slowest_time_constant", "at_search_bounds", "best_baseline",
            "improvement_over_best_baseline")
SIGNS = {(1, 1), (1, -1), (-1, 1), (-1, -1), (1, 0), (-1, 0)}


@pytest.fixture(scope="module")
def paper():
    return config.load()


@pytest.fixture(scope="module")
def tuned(paper):
    return tune.tune(paper, budget=600, seed=0)


def _design(d):
    return [d[n] for n in ("kp", "kd", "k", "knut", "tau1", "tau2")]


# --------------------------------------------------------------------------
# Item 1: a meaningful k range when the stable range of (31) is unbounded
# --------------------------------------------------------------------------

def _nutation_slope_fd(sc, delta=1e-3):
    """d Re(s_nut)/dk at k = 0 by central differences of (31) written from
    the transfer polynomials: Gamma + (KP + KD s)(Delta + k B)."""
    dlt, _, b, gam = loops.transfer(sc.p, sc.h)
    om = np.max(np.abs(np.roots(gam).imag))

    def re_nut(k):
        cl = np.polyadd(gam, np.polymul([sc.kd, sc.kp], np.polyadd(dlt, k * b)))
        r = np.roots(cl)
        return r[np.argmin(np.abs(r - 1j * om))].real
    return om, (re_nut(delta) - re_nut(-delta)) / (2 * delta)


@pytest.mark.slow
def test_k_range_from_the_plant_when_unbounded(paper):
    """si_example: (31) is stable for every k > 0, and the search box was
    [0, 0] (the search held k at its bound). Now the top of |k| is 1.5 times
    the plant's gain scale omega_nut / |d Re s_nut/dk|, recomputed here by
    finite differences; where the exact range is finite (the paper's
    spacecraft) it sets the top as before."""
    si = config.example("si_example")
    cl = exact.charpoly_pd(si.p, si.h, si.eta, si.kp, si.kd)
    res = stability.stable_gain_set(cl, exact.K)
    assert res.intervals[-1][1] == math.inf              # the case of the issue
    b = tune.search_bounds(si)
    assert b["k"][1] > 0 and b["k"][0] < 0               # was (-0, 0)
    b, src = tune.search_bounds(si, detail=True)
    om, slope = _nutation_slope_fd(si)
    assert b["k"][1] == pytest.approx(1.5 * om / abs(slope), rel=1e-4)
    assert b["log10_abs_k"][1] == pytest.approx(math.log10(b["k"][1]))
    assert b["log10_abs_k"][0] < b["log10_abs_k"][1]
    assert "scale" in src["k"]
    # the paper: the exact end 72.2876509 of 0 < k < 72.2876509 sets it
    bp, srcp = tune.search_bounds(paper, detail=True)
    assert bp["k"][1] == pytest.approx(1.5 * 72.2876509, rel=1e-8)
    assert "exact" in srcp["k"]
    # and the search now moves k off its bound
    r = tune.tune(si, budget=300, regions=("k+,knut+", "k+,knut=0"))
    assert r.design["k"] > 0
    assert "log10_abs_k" not in r.at_bounds
    assert all(e["design"]["k"] < b["k"][1] * 0.99 for e in r.regions)


# --------------------------------------------------------------------------
# Item 2: every sign region searched, the best reported
# --------------------------------------------------------------------------

@pytest.mark.slow
def test_every_sign_region_reported(tuned):
    d = tuned.as_dict()
    for key in OLD_KEYS:                                  # the JSON contract
        assert key in d
    regs = d["regions"]
    assert {(e["k_sign"], e["knut_sign"]) for e in regs} == SIGNS
    assert len(regs) == len(SIGNS)
    for e in regs:
        g = e["design"]
        assert np.sign(g["k"]) == e["k_sign"] and np.sign(g["knut"]) == e["knut_sign"]
        assert e["certified"] == (e["stable_at_all_corners"] and e["exact_hurwitz_all_corners"])
        for key in ("worst_case_damping_ratio", "stable_at_all_corners",
                    "exact_hurwitz_all_corners", "region"):
            assert key in e
    best = max((e for e in regs if e["certified"]), key=lambda e: e["worst_case_damping_ratio"])
    assert d["best_region"] == best["region"]
    assert _design(d) == _design(best["design"])
    assert d["worst_case_damping_ratio"] == best["worst_case_damping_ratio"]
    assert d["stable_at_all_corners"] and d["exact_hurwitz_all_corners"]
    # some region has no stable design at all (k < 0 without the network): still listed
    assert any(not e["stable_at_all_corners"] for e in regs)


@pytest.mark.slow
def test_region_results_independent_of_the_others(paper, tuned):
    one = tune.tune(paper, budget=600, seed=0, regions=("k+,knut-",))
    e = [x for x in tuned.regions if x["region"] == "k+,knut-"][0]
    assert one.design == e["design"]
    assert one.worst_case_damping_ratio == e["worst_case_damping_ratio"]


def _closed_loop_poles(sc, p, h, design, linear=loops.linear_model):
    """Eigenvalues of the closed loop assembled from the generated
    ``linear_model`` (or ``linear``, e.g. ``linear_model_full`` with ``p`` a
    ``pf``): z' = A z + B u with u = [h_dot, 0, 0, 0, 0],
    h_dot = (KP + KD s)(theta + k phi) + K_nut s x2, the network states
    x1 = phi/(1 + tau1 s), x2 = x1/(1 + tau2 s)."""
    kp, kd, k, knut, t1, t2 = design
    A, B, _ = linear(p, h, sc.eta)
    # z = [psi, phi, theta, psi', phi', theta']; network states x1, x2
    M = np.zeros((8, 8))
    M[:6, :6] = A
    M[6, 1], M[6, 6] = 1 / t1, -1 / t1
    M[7, 6], M[7, 7] = 1 / t2, -1 / t2
    row = np.zeros(8)                       # h_dot as a function of the state
    row[2], row[1], row[5], row[4] = kp, kp * k, kd, kd * k
    row[6], row[7] = knut / t2, -knut / t2
    M[:6, :] += np.outer(B[:, 0], row)
    ev = np.linalg.eigvals(M if knut else M[:6, :6])
    return ev


def _stable_damping(sc, ev):
    """Assert every pole in the open left half-plane; the smallest damping
    of the poles outside the orbit-rate pair (|s| < 2 omega_0)."""
    assert ev.real.max() < 0
    ev = ev[np.abs(ev) >= 2 * sc.omega_0]
    return (-ev.real / np.abs(ev)).min()


@pytest.mark.slow
def test_negative_knut_design_checked_independently(paper, tuned):
    """The best K_nut < 0 design: closed-loop eigenvalues at every corner
    give the reported worst-case damping, and the exact Routh-Hurwitz test
    of the polynomial rebuilt at every corner holds."""
    e = max((x for x in tuned.regions if x["knut_sign"] < 0),
            key=lambda x: x["worst_case_damping_ratio"])
    d = _design(e["design"])
    P, H, _ = tune.corners(paper)
    worst = np.inf
    for p, h in zip(P, H):
        worst = min(worst, _stable_damping(paper, _closed_loop_poles(paper, p, h, d)))
        cl = exact.charpoly_combined(list(p), float(h), paper.eta, *d)
        assert stability.is_hurwitz(exact.coefficients(cl))
    assert worst == pytest.approx(e["worst_case_damping_ratio"], rel=1e-6)


@pytest.mark.slow
def test_config_accepts_negative_knut(paper):
    sc = paper.with_overrides(knut=-1e4)
    assert sc.knut == -1e4
    r = tune.tune(sc, budget=120, regions=("k+,knut-",))
    assert r.design["knut"] < 0


# --------------------------------------------------------------------------
# The fast evaluation decides exactly what the CasADi-evaluated loops decide
# --------------------------------------------------------------------------

def _random_designs(sc, n, rng):
    return np.column_stack([
        sc.kp * 10 ** rng.uniform(-0.5, 0.5, n), sc.kd * 10 ** rng.uniform(-0.5, 0.5, n),
        rng.choice([-1, 1], n) * 10 ** rng.uniform(-3, 2, n),
        rng.choice([-1, 1], n) * 10 ** rng.uniform(0, 5, n),
        10 ** rng.uniform(0, 3, n), 10 ** rng.uniform(0, 3, n)])


def test_combined_basis_matches_the_generated_functions(paper):
    rng = np.random.default_rng(3)
    P, H, _ = tune.corners(paper)
    B = loops.CombinedBasis(P, H, paper.eta, paper.kp, paper.kd, paper.knut)
    D = _random_designs(paper, 20, rng)
    got, got31 = B.coefficients(D), B.coefficients(D, network=False)
    for i, d in enumerate(D):
        ref = loops.combined(P, H, paper.eta, *d)
        ref31 = loops.pd(P, H, paper.eta, *d[:3])
        assert np.all(np.abs(got[i] - ref) <= 1e-12 * np.abs(ref).max(axis=1, keepdims=True))
        assert np.all(np.abs(got31[i] - ref31)
                      <= 1e-12 * np.abs(ref31).max(axis=1, keepdims=True))


@pytest.mark.slow
def test_scorer_two_stages_decide_as_all_corners(paper):
    """Energies with a target: designs evaluated at every corner get the
    energy of :func:`tune.evaluate`; those stopped after the hardest corners
    could not have beaten their target."""
    rng = np.random.default_rng(5)
    box = tune.corners(paper)
    sc = tune._Scorer(paper, box)
    D = _random_designs(paper, 200, rng)
    D[:100, 2] = np.abs(D[:100, 2])
    D[:100, 3] = -np.abs(D[:100, 3]) / 10
    z, ok, v = tune.evaluate(paper, D, box)
    true = np.where(ok, -z, 1.0 + np.maximum(v, 0.0))
    order = np.tile(rng.permutation(32), (len(D), 1))
    e, full, _ = sc.energies(D, True, order)
    assert full.all() and np.allclose(e, true, rtol=1e-9, atol=1e-12)
    target = true + rng.normal(0, 0.05, len(D))
    for strict in (False, True):
        e, full, _ = sc.energies(D, True, order, target, strict)
        assert np.allclose(e[full], true[full], rtol=1e-9, atol=1e-12)
        assert np.all(e[~full] <= true[~full] + 1e-12)                # a lower bound
        assert np.all(true[~full] >= target[~full] - 1e-12)           # could not win
        assert (~full).any() and full.any()
    assert sc.corner_evaluations < 3 * 32 * len(D)


@pytest.mark.slow
def test_exact_corners_match_the_direct_exact_check(paper):
    P, H, S = tune.corners(paper)
    box = (P[::4], H[::4], S[::4])                       # 8 of the 32 corners
    ec = tune.ExactCorners(paper, box)
    designs = [[20, 150, 1.5, 2e4, 36.0, 37.0], [20, 150, 33.6, -1.05e4, 8.3, 8.5],
               [20, 150, -1.0, 0.0, 36.0, 36.0], [20, 150, 75.0, 0.0, 36.0, 36.0],
               [20, 150, 1.5, 7e4, 36.0, 37.0]]
    seen = set()
    for d in designs:
        got = ec.hurwitz(d)
        for (p, h), g in zip(zip(*box[:2]), got):
            cl = (exact.charpoly_combined(list(p), float(h), paper.eta, *d) if d[3] else
                  exact.charpoly_pd(list(p), float(h), paper.eta, *d[:3]))
            assert g == stability.is_hurwitz(exact.coefficients(cl))
            seen.add(g)
        assert tune.exact_check(paper, d, box, exact_corners=ec) == all(got)
    assert seen == {True, False}


# --------------------------------------------------------------------------
# Item 4: bad inputs are one-line user errors
# --------------------------------------------------------------------------

@pytest.mark.parametrize("kw, needle", [
    ({"budget": 50}, "--budget"), ({"budget": 2.5e3}, "--budget"), ({"seed": -1}, "--seed"),
    ({"tune_pd": True, "kp": 0.0}, "--kp"), ({"tune_pd": True, "kd": -3.0}, "--kd"),
    ({"regions": ("k+,knut*",)}, "region")])
def test_bad_inputs_raise_input_error(paper, kw, needle):
    sc = paper.with_overrides(**{n: kw.pop(n) for n in ("kp", "kd") if n in kw})
    with pytest.raises(InputError, match=needle) as ei:
        tune.tune(sc, **{"budget": 120, **kw})
    assert "\n" not in str(ei.value)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "derive", "tune", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.slow
def test_cli_bad_tune_inputs_one_line():
    for args, needle in ((("--kp", "0", "--tune-pd"), "--kp"), (("--seed", "-1"), "--seed")):
        r = _cli(*args, "--quiet")
        assert r.returncode == 2 and "Traceback" not in r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error:") and needle in lines[0]


@pytest.mark.slow
def test_json_keeps_keys_and_lists_regions(tuned):
    """What ``tune --json`` prints: every earlier key, and ``regions``."""
    from derive.analysis import cli
    d = json.loads(json.dumps(cli._clean(tuned.as_dict()), allow_nan=False))
    for key in OLD_KEYS:
        assert key in d
    assert {(e["k_sign"], e["knut_sign"]) for e in d["regions"]} == SIGNS


# --------------------------------------------------------------------------
# Issue 10: tune on the general model (gravity gradient, Ixy, Iyz)
# --------------------------------------------------------------------------

def _closed_loop_poles_full(sc, pf, h, design):
    """:func:`_closed_loop_poles` on the general model's ``linear_model_full``
    (about the orbit frame; the constant torque ``c`` does not move the poles)."""
    return _closed_loop_poles(sc, pf, h, design, linear=loops.linear_model_full)


def _largest_principal_moment(sc):
    """Independent: the largest root of det(I - lambda 1) of the full tensor."""
    I = np.array([[sc.Ix, -sc.Ixy, -sc.Ixz], [-sc.Ixy, sc.Iy, -sc.Iyz],
                  [-sc.Ixz, -sc.Iyz, sc.Iz]])
    return max(np.roots(np.poly(I)).real)


@pytest.fixture(scope="module")
def leo():
    return config.example("leo_small")


@pytest.fixture(scope="module")
def leo_tuned(leo):
    return tune.tune(leo, budget=300, seed=0, regions=("k+,knut-", "k+,knut=0"))


def test_general_box_extends_to_the_products(leo):
    """leo_small (gravity gradient on, Ixy = Iyz = 0): the corners are pf rows
    with gg = 1 and Ixy, Iyz at +- 1 % of the largest principal moment
    (absolute); a non-zero Ixy gets a relative half-width instead."""
    P, H, signs = tune.corners(leo)
    assert P.shape == (128, 8) and signs.shape == (128, 7)
    assert np.all(P[:, 7] == 1.0) and np.all(P[:, 6] == leo.omega_0)
    w = 0.01 * _largest_principal_moment(leo)
    for col in (3, 5):                                   # Ixy, Iyz
        assert sorted(set(P[:, col])) == pytest.approx([-w, w], rel=1e-12)
    assert sorted(set(P[:, 4])) == pytest.approx([0.05 * 0.8, 0.05 * 1.2], rel=1e-12)
    rel, ab = tune.box_widths(leo.with_overrides(Ixy=0.03))
    assert rel["Ixy"] == tune.PRODUCT_RELATIVE and set(ab) == {"Iyz"}
    P2, _, _ = tune.corners(leo.with_overrides(Ixy=0.03))
    assert sorted(set(P2[:, 3])) == pytest.approx([0.03 * 0.8, 0.03 * 1.2], rel=1e-12)


def test_general_path_reduces_to_the_paper_path(paper):
    """At Ixy = Iyz = gg = 0 the general path (pf rows, charpoly_combined_full)
    scores and certifies the paper's corners exactly as the paper's path."""
    P, H, s = tune.corners(paper)
    Pf = np.column_stack([P[:, :3], np.zeros(len(P)), P[:, 3], np.zeros(len(P)), P[:, 4],
                          np.zeros(len(P))])
    D = np.array([[paper.kp, paper.kd, paper.k, 0.0, 1.0, 1.0],
                  [paper.kp, paper.kd, 0.0, paper.knut, paper.tau1, paper.tau2]])
    for d in D:
        ca = loops.combined_any(P, H, paper.eta, *d)
        cb = loops.combined_any(Pf, H, paper.eta, *d)
        assert np.all(np.abs(ca - cb) <= 1e-12 * np.abs(ca).max(axis=1, keepdims=True))
    (za, oka, va), (zb, okb, vb) = (tune.evaluate(paper, D, box=(P, H, s)),
                                    tune.evaluate(paper, D, box=(Pf, H, s)))
    assert np.allclose(za, zb, rtol=1e-9, atol=0) and np.array_equal(oka, okb)
    # the violation (Re s + bound)/|s| is a rounding-sized number near 0 here
    assert np.allclose(va, vb, rtol=0, atol=1e-12)
    ea, eb = tune.ExactCorners(paper, (P[:4], H[:4], s[:4])), tune.ExactCorners(
        paper, (Pf[:4], H[:4], s[:4]))
    for d in D:
        assert ea.hurwitz(d) == eb.hurwitz(d)


@pytest.mark.slow
def test_general_tune_certified_on_the_full_model(leo, leo_tuned):
    """tune on leo_small runs on the general model: its certified design's
    closed loop, built here from linear_model_full at every corner, is
    stable with the reported worst damping (orbit-rate pair excepted); the
    JSON says which model and box were used."""
    r = leo_tuned
    j = r.to_json()
    assert j["model"] == "general" and j["corners"] == 128
    assert j["box"] == ["Ix", "Iy", "Iz", "Ixz", "h", "Ixy", "Iyz"]
    assert set(j["uncertainty_absolute"]) == {"Ixy", "Iyz"}
    assert r.stable_at_all_corners and r.exact_hurwitz_all_corners
    d = [r.design[n] for n in ("kp", "kd", "k", "knut", "tau1", "tau2")]
    P, H, _ = tune.corners(leo)
    worst = np.inf
    for pf, h in zip(P, H):
        worst = min(worst, _stable_damping(leo, _closed_loop_poles_full(leo, pf, h, d)))
    assert worst == pytest.approx(r.worst_case_damping_ratio, rel=1e-6)


@pytest.mark.slow
def test_general_design_stable_inside_the_extended_box(leo, leo_tuned):
    """The certified design is stable at random interior points of the
    extended box (Ixy, Iyz included), drawn and built here."""
    d = [leo_tuned.design[n] for n in ("kp", "kd", "k", "knut", "tau1", "tau2")]
    w = 0.01 * _largest_principal_moment(leo)
    rng = np.random.default_rng(7)
    worst = np.inf
    for u in rng.uniform(-1, 1, size=(20, 7)):
        pf = [leo.Ix * (1 + 0.05 * u[0]), leo.Iy * (1 + 0.05 * u[1]),
              leo.Iz * (1 + 0.05 * u[2]), w * u[5], leo.Ixz * (1 + 0.2 * u[3]), w * u[6],
              leo.omega_0, 1.0]
        ev = _closed_loop_poles_full(leo, pf, leo.h * (1 + 0.1 * u[4]), d)
        worst = min(worst, _stable_damping(leo, ev))
    # the corners of the box the design was certified on bound its interior
    assert worst >= leo_tuned.worst_case_damping_ratio
    assert leo_tuned.interior_check.all_stable
    assert leo_tuned.interior_check.worst_case_damping_ratio >= leo_tuned.worst_case_damping_ratio
