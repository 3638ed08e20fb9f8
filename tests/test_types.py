"""derive.analysis.plant.types and the typed results: one column order for a
design, the spacecraft as typed parts, and the JSON of ``analyze --json``
and ``tune --json`` unchanged (a contract) when it comes from the records.

Truth is independent of the code under test: the argument order of the
generated ``charpoly_combined``; the bundled TOML files read here with
``tomllib``; eigenvalues of the closed-loop state matrices (the stable
flags, the poles, the exact stable gain sets sampled inside and outside
each interval); the sign of ``k`` that damps nutation from finite
differences of the nutation root of (31); the key lists of both JSON
objects as the code before the records printed them (written below).
"""
import dataclasses
import json
import math
import tomllib

import numpy as np
import pytest

from derive.analysis import cli
from derive.analysis.report import analyze
from derive.analysis.plant import config
from derive.analysis.report import figures
from derive.analysis.loops import loops
from derive.analysis.loops import modes
from derive.analysis.design import tune
from derive.analysis.plant import types
from derive.analysis.plant.types import DESIGN_COLUMNS, Design
from derive.errors import ConfigError, InputError

EXAMPLES = ("paper", "si_example", "leo_small")

# --------------------------------------------------------------------------
# The JSON keys, in order, as ``analyze --json`` and ``tune --json`` printed
# them before the typed records (taken from the output of that code).
# --------------------------------------------------------------------------

ANALYZE_TOP = ["spacecraft", "design", "orbit_rate", "nutation_frequency", "nutation_period",
               "nutation_frequency_estimate", "open_loop_poles", "open_loop",
               "open_loop_mode_participation", "pd", "nutation_network", "stability_rule"]
#: The last keys, added with the closed-loop equilibrium and the pointing section.
ANALYZE_LAST = ["trim", "pointing", "controller", "margins"]
ANALYZE_SPACECRAFT = ["name", "source", "units", "Ix", "Iy", "Iz", "Ixz", "omega_0", "h", "eta",
                      "Ixy", "Iyz", "gravity_gradient", "h_min", "h_max"]
ANALYZE_PD = ["equation", "kp", "kd", "k", "poles", "damping_ratios", "modes",
              "mode_participation", "stable", "orbit_pair", "orbit_pair_on_axis_at_k0",
              "k_damping_sign", "k_damping_sensitivity", "k_damping_uncoupled",
              "k_damping_reason", "k_damping_sign_small_k_stable", "nutation_pole_at_k0",
              "k_stable_range", "k_stable_range_is_open", "k_stable_intervals", "k_boundaries"]
ANALYZE_NETWORK = ["equation", "knut", "tau1", "tau2", "kp", "kd", "poles", "damping_ratios",
                   "modes", "mode_participation", "stable", "orbit_pair",
                   "orbit_pair_on_axis_at_knut0", "knut_critical", "knut_critical_unbounded",
                   "knut_stable_range", "knut_stable_intervals", "knut_boundaries"]
ORBIT_PAIR = ["pole", "real_part", "time_constant"]
OPEN_LOOP_ROW = ["pole", "damping_ratio", "mode"]
PARTICIPATION = ["yaw_roll", "pitch", "network"]
BOUNDARY = ["conditions", "kind", "edge", "crossing_frequency", "mode"]   # after the gain
PAPER = ["table_I_Gamma", "table_I_Delta", "k_sign_stated"]
ORBIT_FRAME = ["roll_torque", "free_attitude", "residual"]

TUNE_TOP = ["kp", "kd", "k", "knut", "tau1", "tau2", "worst_case_damping_ratio",
            "nominal_damping_ratio", "stable_at_all_corners", "exact_hurwitz_all_corners",
            "corners", "uncertainty", "interior_check", "baselines", "evaluations", "seconds",
            "bounds", "tuned_pd", "slowest_time_constant", "at_search_bounds", "regions",
            "best_region", "corner_evaluations", "bound_sources", "sampled_law", "best_baseline",
            "improvement_over_best_baseline", "certified", "units"]
TUNE_REGION = ["region", "k_sign", "knut_sign", "design", "worst_case_damping_ratio",
               "nominal_damping_ratio", "stable_at_all_corners", "exact_hurwitz_all_corners",
               "certified", "slowest_time_constant", "evaluations", "at_search_bounds"]
TUNE_BASELINE = ["name", "kp", "kd", "k", "knut", "tau1", "tau2", "worst_case_damping_ratio",
                 "stable_at_all_corners", "nominal_damping_ratio", "stable_nominal",
                 "slowest_time_constant"]
TUNE_INTERIOR = ["samples", "worst_case_damping_ratio", "all_stable"]
TUNE_BOUNDS = ["k", "log10_abs_k", "log10_knut", "log10_tau1", "log10_tau2"]


def _toml(name):
    return tomllib.loads(config.example_path(name).read_text(encoding="utf-8"))


# --------------------------------------------------------------------------
# Design: one column order
# --------------------------------------------------------------------------

def test_design_columns_are_the_generated_argument_order(cm):
    """The column order of a design array is the order the generated
    ``charpoly_combined(p, h, eta, kp, kd, k, knut, tau1, tau2)`` takes the gains."""
    assert tuple(cm.charpoly_combined.name_in()[3:]) == DESIGN_COLUMNS


def test_design_array_round_trip_and_batch_forms():
    d = Design(kp=20.0, kd=150.0, k=1.5, knut=-1.2e4, tau1=8.3, tau2=8.5)
    a = d.to_array()
    assert a.tolist() == [getattr(d, n) for n in DESIGN_COLUMNS]
    assert Design.from_array(a) == d and Design.of(list(a)) == d and Design.of(dict(d)) == d
    assert dict(d) == {n: getattr(d, n) for n in DESIGN_COLUMNS} and d == dict(d)
    e = d.replace(k=-2.0)
    D = types.designs_of([d, e])
    assert D.shape == (2, 6) and Design.from_array(D[1]) == e
    assert np.array_equal(types.designs_of(d), a[None, :])
    assert np.array_equal(types.designs_of(D), D)
    cols = types.design_columns(D)
    assert list(cols) == list(DESIGN_COLUMNS) and cols["k"].tolist() == [1.5, -2.0]
    rows = types.design_rows(kp=20.0, kd=150.0, k=np.array([1.5, -2.0]), knut=-1.2e4,
                             tau1=8.3, tau2=8.5)
    assert np.array_equal(rows, D)
    assert types.design_rows(3, **dict(d)).shape == (3, 6)
    with pytest.raises(InputError, match="6 values"):
        Design.from_array([1.0, 2.0])
    with pytest.raises(InputError, match="missing"):
        types.design_rows(kp=1.0)


def test_records_are_frozen():
    d = Design(1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.k = 0.0
    sc = config.example("paper")
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.plant = None


def test_evaluate_takes_designs_in_any_form():
    """tune.evaluate of a Design, of mappings and of the array: the same
    numbers, and swapping two columns changes them (the order is used)."""
    sc = config.example("paper")
    d = Design(20.0, 150.0, 1.5, 2.0e4, 36.0, 37.0)
    box = tune.corners(sc)
    ref = tune.evaluate(sc, d.to_array()[None, :], box)
    for form in (d, [d], [dict(d)]):
        got = tune.evaluate(sc, form, box)
        assert all(np.array_equal(g, r) for g, r in zip(got, ref))
    swapped = tune.evaluate(sc, d.replace(kp=d.kd, kd=d.kp), box)
    assert swapped[0][0] != ref[0][0]


def test_region_decode_encode_round_trip():
    """A sign region's unit-cube point decodes to a design of the region's
    signs and back (search variables in their box)."""
    sc = config.example("paper")
    bounds = tune.search_bounds(sc)
    rng = np.random.default_rng(3)
    for reg in tune.regions_of(bounds):
        U = rng.uniform(0.05, 0.95, size=(5, len(reg.names)))
        D = reg.decode(U, sc)
        for u, row in zip(U, D):
            g = Design.from_array(row)
            assert np.sign(g.k) == reg.k_sign and np.sign(g.knut) == reg.knut_sign
            assert (g.kp, g.kd) == (sc.kp, sc.kd)
            assert np.allclose(reg.encode(g), u, rtol=0, atol=1e-12)


# --------------------------------------------------------------------------
# Spacecraft: typed parts
# --------------------------------------------------------------------------

@pytest.mark.parametrize("name", EXAMPLES)
def test_spacecraft_parts_are_the_file(name):
    sc = config.example(name)
    t = _toml(name)
    assert isinstance(sc.plant, types.Plant) and isinstance(sc.design, Design)
    for n, v in t["inertia"].items():
        assert getattr(sc.plant, n) == v == getattr(sc, n)
    assert (sc.plant.h, sc.plant.eta) == (t["wheel"]["h"], t["wheel"]["eta"])
    assert (sc.plant.name, sc.plant.units) == (t["name"], t["units"])
    gains = {**t["pd"], **t["nutation_network"]}
    assert dict(sc.design) == gains == sc.gains()
    assert dict(sc.uncertainty) == {**types.DEFAULT_UNCERTAINTY, **t.get("uncertainty", {})}
    sim = {**types.DEFAULT_SIMULATION, **t.get("simulation", {})}
    assert sc.simulation.duration == sim["duration"] == sc.duration
    assert list(sc.simulation.initial_rate) == list(sim["initial_rate"])
    assert sc.p == [sc.Ix, sc.Iy, sc.Iz, sc.Ixz, sc.omega_0] == sc.plant.p


def test_spacecraft_replace_and_overrides():
    sc = config.example("paper")
    v = dataclasses.replace(sc, Ixz=-482.0, duration=10.0)
    assert v.plant == dataclasses.replace(sc.plant, Ixz=-482.0)
    assert v.design == sc.design and v.simulation.duration == 10.0
    c = config.Spacecraft(**{**sc.__dict__, "Ix": 1.0e4})
    assert c.Ix == 1.0e4 and c.Iy == sc.Iy
    o = sc.with_overrides(kp=30, uncertainty={"Ix": 0.1})
    assert o.design == sc.design.replace(kp=30.0)
    assert dict(o.uncertainty) == {**sc.uncertainty, "Ix": 0.1}
    with pytest.raises(ConfigError, match="unknown parameter 'Ixx'"):
        sc.with_overrides(Ixx=1.0)
    with pytest.raises(TypeError, match="Ixx"):
        config.Spacecraft(**sc.__dict__, Ixx=1.0)


# --------------------------------------------------------------------------
# analyze: the record and the JSON it gives
# --------------------------------------------------------------------------

class _Analyses(dict):
    """``(spacecraft, analyze result)`` per bundled example, computed when first asked for."""

    def __missing__(self, name):
        sc = config.example(name)
        self[name] = (sc, analyze.analyze(sc))
        return self[name]


@pytest.fixture(scope="module")
def analyzed():
    return _Analyses()


def _keys_ok(d, want):
    assert list(d) == want


def _analyze_keys(j, paper_case):
    _keys_ok(j, ANALYZE_TOP + (["paper"] if paper_case else []) + ANALYZE_LAST)
    _keys_ok(j["spacecraft"], ANALYZE_SPACECRAFT)
    _keys_ok(j["design"], list(DESIGN_COLUMNS))
    for row in j["open_loop"]:
        _keys_ok(row, OPEN_LOOP_ROW)
    for key, want, gain in (("pd", ANALYZE_PD, "k"), ("nutation_network", ANALYZE_NETWORK,
                                                      "knut")):
        loop = j[key]
        _keys_ok(loop, want)
        for sh in loop["mode_participation"] + j["open_loop_mode_participation"]:
            _keys_ok(sh, PARTICIPATION)
        if loop["orbit_pair"] is not None:
            _keys_ok(loop["orbit_pair"], ORBIT_PAIR)
        for b in loop[f"{gain}_boundaries"]:
            assert list(b) in ([gain] + BOUNDARY, [gain] + BOUNDARY[:3])
    if paper_case:
        _keys_ok(j["paper"], PAPER)


def _near(got, want, tol):
    """Every pole of ``got`` (``[re, im]`` pairs) within ``tol`` of one of ``want``."""
    z = np.array([complex(*p) for p in got])
    assert z.size == len(want)
    assert np.all(np.min(np.abs(z[:, None] - np.asarray(want)[None, :]), axis=1) < tol)


def _hurwitz_eig(A):
    return bool(np.max(np.linalg.eigvals(A).real) < 0)


def _samples(iv):
    """Gain values inside an open interval ``[lo, hi]`` (None = unbounded)."""
    lo, hi = iv
    if lo is None and hi is None:
        return [0.0, 1.0]
    if lo is None:
        return [hi - 1.0 - abs(hi), hi - 10.0 * (1.0 + abs(hi))]
    if hi is None:
        return [lo + 1e-3 * (1.0 + abs(lo)), lo + 10.0 * (1.0 + abs(lo))]
    return [lo + 0.5 * (hi - lo), lo + 0.01 * (hi - lo), hi - 0.01 * (hi - lo)]


def _check_stable_set(sc, loop, gain, intervals):
    """The exact stable intervals against eigenvalues of the closed loop:
    stable at points inside each, unstable just outside its finite ends."""
    mat = lambda v: modes.state_matrix(sc, loop, **{gain: v})
    for iv in intervals:
        for v in _samples(iv):
            assert _hurwitz_eig(mat(v)), (gain, v, iv)
        width = (iv[1] - iv[0]) if None not in iv else None
        for end, out in ((iv[0], -1), (iv[1], +1)):
            if end is not None:
                v = end + out * 0.05 * (width or max(abs(end), 1.0))
                if not any(lo is not None and hi is not None and lo < v < hi or
                           lo is None and hi is not None and v < hi or
                           hi is None and lo is not None and v > lo or
                           lo is None and hi is None for lo, hi in intervals):
                    assert not _hurwitz_eig(mat(v)), (gain, v, iv)


def _nutation_slope(sc, delta=1e-4):
    """d Re(s_nut)/dk at k = 0, central differences of the roots of (31);
    the nutation root at k = 0 is the least damped one above the orbit rate
    (the PD law damps pitch; at k = 0 nothing damps nutation but the coupling)."""
    c0 = loops.pd(sc.p, sc.h, sc.eta, sc.kp, sc.kd, 0.0)[0]
    r0 = np.roots(c0)
    fast = r0[(np.abs(r0) > 2 * sc.omega_0) & (r0.imag > 0)]
    s0 = fast[np.argmax(fast.real / np.abs(fast))]
    re = []
    for k in (delta, -delta):
        r = np.roots(loops.pd(sc.p, sc.h, sc.eta, sc.kp, sc.kd, k)[0])
        re.append(r[np.argmin(np.abs(r - s0))].real)
    return (re[0] - re[1]) / (2 * delta)


@pytest.mark.slow
@pytest.mark.parametrize("name", EXAMPLES)
def test_analyze_json_keys_unchanged(analyzed, name):
    sc, r = analyzed[name]
    assert isinstance(r, analyze.AnalysisResult)
    j = r.to_json()
    _analyze_keys(j, name == "paper")
    assert set(r) == set(j) and r["pd"] == j["pd"]          # the read-only dict view


@pytest.mark.slow
def test_analyze_json_keys_with_orbit_frame():
    sc = config.example("leo_small").with_overrides(eta=-0.2)
    j = analyze.analyze(sc).to_json()
    _keys_ok(j, ANALYZE_TOP + ["orbit_frame"] + ANALYZE_LAST)
    _keys_ok(j["orbit_frame"], ORBIT_FRAME)


@pytest.mark.parametrize("name", [n if n == "paper" else pytest.param(n, marks=pytest.mark.slow)
                                  for n in EXAMPLES])
def test_analyze_json_values(analyzed, name):
    """The values of the JSON against independent computations: the file,
    eigenvalues of the closed-loop matrices, finite differences."""
    sc, r = analyzed[name]
    j = r.to_json()
    t = _toml(name)
    s = j["spacecraft"]
    assert {n: s[n] for n in t["inertia"]} == t["inertia"]
    assert (s["h"], s["eta"], s["units"], s["name"]) == (t["wheel"]["h"], t["wheel"]["eta"],
                                                         t["units"], t["name"])
    assert j["design"] == {**t["pd"], **t["nutation_network"]}
    assert j["orbit_rate"] == s["omega_0"] == sc.omega_0
    lam_ol = np.linalg.eigvals(modes.state_matrix(sc, "open"))
    wn = float(np.max(np.abs(lam_ol.imag)))
    assert j["nutation_frequency"] == pytest.approx(wn, rel=1e-9)
    assert j["nutation_period"] == pytest.approx(2 * math.pi / wn, rel=1e-9)
    assert j["nutation_frequency_estimate"] == abs(sc.h) / math.sqrt(sc.Ix * sc.Iy)
    _near(j["open_loop_poles"], lam_ol, 1e-9 * wn)
    for key, loop, gain in (("pd", "pd", "k"), ("nutation_network", "nutation", "knut")):
        lp = j[key]
        A = modes.state_matrix(sc, loop)
        lam = np.linalg.eigvals(A)
        _near(lp["poles"], lam, 1e-9 * np.max(np.abs(lam)))
        assert lp["stable"] == _hurwitz_eig(A)
        assert lp["damping_ratios"] == pytest.approx(
            [-re / math.hypot(re, im) for re, im in lp["poles"]], rel=1e-12)
        assert lp["modes"] == modes.names(sc, [complex(*p) for p in lp["poles"]], loop)
        _check_stable_set(sc, loop, gain, lp[f"{gain}_stable_intervals"])
        edges = sorted({b[gain] for b in lp[f"{gain}_boundaries"] if b["edge"]})
        ends = sorted({e for iv in lp[f"{gain}_stable_intervals"] for e in iv if e is not None})
        assert edges == pytest.approx(ends)
    slope = _nutation_slope(sc)
    assert j["pd"]["k_damping_sign"] == -int(np.sign(slope))
    assert j["pd"]["k_damping_sensitivity"][0] == pytest.approx(slope, rel=1e-4)
    crit = j["nutation_network"]["knut_critical"]
    stable_from_0 = [iv for iv in j["nutation_network"]["knut_stable_intervals"]
                     if iv[0] is not None and iv[0] <= 0 and (iv[1] is None or iv[1] > 0)]
    assert crit == (stable_from_0[0][1] if stable_from_0 else None)


@pytest.mark.slow
@pytest.mark.parametrize("name", EXAMPLES)
def test_analyze_cli_prints_the_record(analyzed, name, capsys):
    """``analyze --json`` prints to_json() of the record, and the table is
    made from the record."""
    from derive.__main__ import main
    sc, r = analyzed[name]
    assert main(["analyze", "--json", "--config", str(config.example_path(name))]) == 0
    printed = json.loads(capsys.readouterr().out)
    want = cli._clean(r.to_json())
    want["spacecraft"]["source"] = printed["spacecraft"]["source"]   # the path given
    assert printed == want
    assert analyze.format_table(r).splitlines()[0].startswith(sc.name)


# --------------------------------------------------------------------------
# tune: the record and the JSON it gives
# --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def tuned():
    sc = config.example("paper")
    return sc, tune.tune(sc, budget=120, seed=0)


@pytest.mark.slow
def test_tune_json_keys_unchanged(tuned):
    sc, r = tuned
    assert isinstance(r, tune.TuneResult)
    j = r.to_json()
    _keys_ok(j, TUNE_TOP)
    _keys_ok(j["uncertainty"], list(types.UNCERTAIN))
    _keys_ok(j["interior_check"], TUNE_INTERIOR)
    _keys_ok(j["bounds"], TUNE_BOUNDS)
    _keys_ok(j["bound_sources"], ["k", "knut"])
    for b in j["baselines"]:
        _keys_ok(b, TUNE_BASELINE)
    for e in j["regions"]:
        _keys_ok(e, TUNE_REGION)
        _keys_ok(e["design"], list(DESIGN_COLUMNS))
    assert r.as_dict() == j
    json.dumps(cli._clean(j), allow_nan=False)


@pytest.mark.slow
def test_tune_json_values(tuned):
    """The JSON values against the record's fields and computations made
    here: the best baseline and the improvement, the corner count, the
    region reported (certified first, then worst-case damping)."""
    sc, r = tuned
    j = r.to_json()
    assert {n: j[n] for n in DESIGN_COLUMNS} == dict(r.design)
    assert j["corners"] == len(tune.corners(sc)[0]) == 32
    assert j["uncertainty"] == dict(sc.uncertainty)
    stable = [b for b in j["baselines"] if b["stable_at_all_corners"]]
    best = max(stable, key=lambda b: b["worst_case_damping_ratio"])
    assert j["best_baseline"] == best["name"]
    assert j["improvement_over_best_baseline"] == pytest.approx(
        j["worst_case_damping_ratio"] / best["worst_case_damping_ratio"], rel=1e-15)
    cert = [e for e in j["regions"] if e["stable_at_all_corners"]
            and e["exact_hurwitz_all_corners"]]
    top = max(cert, key=lambda e: e["worst_case_damping_ratio"])
    assert j["best_region"] == top["region"] and {n: j[n] for n in DESIGN_COLUMNS} == \
        top["design"]
    for e, rec in zip(j["regions"], r.regions):
        assert e["certified"] == (e["stable_at_all_corners"] and e["exact_hurwitz_all_corners"])
        assert e["design"] == dict(rec.design)
    for b, rec in zip(j["baselines"], r.baselines):
        assert {n: b[n] for n in DESIGN_COLUMNS} == dict(rec.design)
    # the interior check recomputed from its own (seeded) points
    ic = tune.interior_check(sc, r.design)
    assert j["interior_check"] == ic.to_json()


# --------------------------------------------------------------------------
# figures: computed apart from the drawing
# --------------------------------------------------------------------------

def test_k_locus_is_computed_without_drawing(analyzed):
    """Fig. 4's data: a root of (31) on the imaginary axis at each finite
    stability boundary (eigenvalues of the closed loop there), the nutation
    pole at k = 0 at the open loop's nutation frequency, the orbit pair's
    slope by finite differences."""
    sc, r = analyzed["paper"]
    d = figures.k_locus(sc, r, n=200)
    assert [b for b, _ in d.boundaries] == [b for b in r.pd.stable_set.edges() if b != 0]
    for b, _ in d.boundaries:
        lam = np.linalg.eigvals(modes.state_matrix(sc, "pd", k=b))
        assert np.min(np.abs(lam.real)) < 1e-9 * np.max(np.abs(lam))
    lam0 = np.linalg.eigvals(modes.state_matrix(sc, "pd", k=0.0))
    assert np.min(np.abs(lam0 - d.nut0)) < 1e-9 * abs(d.nut0)
    assert np.min(np.abs(lam0 - d.orb0)) < 1e-9 * abs(d.nut0)
    orb = lambda k: min(np.linalg.eigvals(modes.state_matrix(sc, "pd", k=k)),
                        key=lambda z: abs(z - d.orb0)).real
    # the panel's title: Re s of the orbit pair moved by k = 1
    assert d.orbit_slope == pytest.approx(orb(1.0) - orb(0.0), rel=1e-6)
    assert d.locus.values.size == 200 and d.sweep.lo == -d.sweep.hi
