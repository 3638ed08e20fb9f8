"""``tune --objective pointing``: today's objective unchanged, the pointing
objective's figures against an independent closed loop, the wheel-tilt gains
among the searched variables, bad options as one-line user errors; its
constraints (every mode but the orbit-rate pair damped at or above the floor,
the pitch per roll within the budget) kept by the design returned on the GEO
spacecraft, whose nonlinear run from rest points no worse than the
configured design's.

Truth is independent of the code under test: the closed loop is assembled
here with numpy from the AD Jacobian of the nonlinear ``dynamics`` (CasADi's
``jacobian`` of the emitted function, the wheel's tilt a state), the law
written out here by hand; the box corners enumerated here; the periodic
torque's phasor taken by a discrete Fourier transform of the torque seen in
the turning orbit frame; the nutation objective compared with its JSON and
text written by the code before the pointing objective existed
(``tests/golden/``); the peaks from nonlinear runs made here.
"""
import itertools
import json
import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from derive.analysis.plant import config
from derive.analysis.design import tune
from derive.analysis.design import tune_pointing
from derive.analysis.loops.pointing_tf import disturbance_response
from derive.analysis.plant.types import Design
from derive.errors import InputError
from support import approx

GOLDEN = Path(__file__).resolve().parent / "golden"
#: How many designs and corner evaluations a search made: its pruning compares
#: a design's bound with the best so far, a comparison the last bits decide.
WORK_COUNTERS = ("evaluations", "corner_evaluations")
WORK_RTOL = 0.05
EXAMPLES = ("paper", "si_example", "leo_small")


def _load(name):
    return config.load() if name == "paper" else config.example(name)


# --------------------------------------------------------------------------
# The nutation objective is today's, byte for byte
# --------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("name", EXAMPLES)
def test_nutation_objective_unchanged(name):
    """JSON (run time and the simulator's sampled-law figures aside) and
    text equal those of the code before the pointing objective, budget 100, seed 4, on every bundled example of
    then; the default objective on two, an explicit ``objective="nutation"``
    on the paper's (one run each)."""
    from derive.analysis.cli import _clean
    sc = _load(name)
    want = json.loads((GOLDEN / f"tune_nutation_{name}.json").read_text())
    text = (GOLDEN / f"tune_nutation_{name}.txt").read_text().rstrip("\n")
    kw = {"objective": "nutation"} if name == "paper" else {}
    r = tune.tune(sc, budget=100, seed=4, **kw)
    got = json.loads(json.dumps(_clean(r.to_json()), allow_nan=False))
    got.pop("seconds")
    # the sampled-law re-check's figures are the simulator's, whose model of a general
    # plant has changed since: its keys are compared, not its numbers
    sampled, want_sampled = got.pop("sampled_law"), want.pop("sampled_law")
    # floats within approx.RTOL (the search's last digits follow the BLAS kernel);
    # the pruned search's work counters within WORK_RTOL
    diff = approx.json_differences(got, want, rtol_of={k: WORK_RTOL for k in WORK_COUNTERS})
    assert not diff, diff[:10]
    assert sampled.keys() == want_sampled.keys()
    drop = lambda t: "\n".join(ln for ln in t.splitlines() if not ln.startswith("Sampled law"))
    lines = approx.text_differences(drop(re.sub(r"corners in [0-9.]+ s", "corners in <t> s",
                                                tune.format_result(r))), drop(text))
    assert not lines, lines


# --------------------------------------------------------------------------
# An independent closed loop: AD of the nonlinear model, the law by hand
# --------------------------------------------------------------------------

_JACOBIANS = {}


def _jacobians(sc, p, h, eta=None):
    """``A (8x8), B (8x5)`` of ``dynamics`` (or ``dynamics_full``) by AD at
    rest in the orbit frame (inertial wz = omega_0), x = [psi, phi, theta,
    wx, wy, wz, h, eta], the pivot at ``eta`` (default ``sc.eta``)."""
    from generated import casadi_model as cm
    if sc.general not in _JACOBIANS:
        fn = cm.dynamics_full if sc.general else cm.dynamics
        P = ca.SX.sym("p", 8 if sc.general else 5)
        X, U = ca.SX.sym("x", 8), ca.SX.sym("u", 5)
        f = fn(P, X, U)
        _JACOBIANS[sc.general] = ca.Function("J", [P, X, U],
                                             [ca.jacobian(f, X), ca.jacobian(f, U)])
    x0 = [0.0, 0.0, 0.0, 0.0, 0.0, sc.omega_0, h, sc.eta if eta is None else eta]
    A, B = _JACOBIANS[sc.general](p, x0, [0.0] * 5)
    return np.array(A), np.array(B)


def _closed_loop(sc, p, h, d, tilt=None, eta=None):
    """``(Acl, B_T)`` of the linearized nonlinear model under the combined
    law ``h_dot = KP (theta + k phi) + KD (theta' + k phi') + G_nut(s) phi``
    (network in controllable form) and, with ``tilt = (K_tp, K_td)``, the
    tilt law ``eta_dot = K_tp phi + K_td phi'`` with the tilt a state.
    State: angles, rates (, eta), the network's two states."""
    A, B = _jacobians(sc, p, h, eta)
    keep = [0, 1, 2, 3, 4, 5] + ([7] if tilt is not None else [])
    if eta is None:
        assert np.allclose(A[keep, 6], 0.0, atol=1e-12)   # h feeds nothing back at rest: dropped
    A, B = A[np.ix_(keep, keep)], B[keep]
    n = len(keep)
    rates = A[:3]                                      # psi', phi', theta' as rows in the state
    e = np.eye(n)
    kp, kd, k, knut, t1, t2 = (d[c] for c in ("kp", "kd", "k", "knut", "tau1", "tau2"))
    kh = kp * (e[2] + k * e[1]) + kd * (rates[2] + k * rates[1])
    Acl = np.zeros((n + 2, n + 2))
    Acl[:n, :n] = A + np.outer(B[:, 0], kh)
    if tilt is not None:
        Acl[:n, :n] += np.outer(B[:, 1], tilt[0] * e[1] + tilt[1] * rates[1])
    Acl[:n, n + 1] = B[:, 0] * knut                    # G_nut = knut s / ((1+t1 s)(1+t2 s))
    Acl[n, n + 1] = 1.0
    Acl[n + 1, :n] = e[1] / (t1 * t2)
    Acl[n + 1, n] = -1.0 / (t1 * t2)
    Acl[n + 1, n + 1] = -(t1 + t2) / (t1 * t2)
    BT = np.zeros((n + 2, 3))
    BT[:n] = B[:, 2:5]
    return Acl, BT


def _corners(sc):
    """Every corner of the paper's box (Ix, Iy, Iz, Ixz, h), enumerated here."""
    names = ("Ix", "Iy", "Iz", "Ixz", "h")
    for sg in itertools.product((-1.0, 1.0), repeat=5):
        v = {n: getattr(sc, n) * (1 + s * sc.uncertainty[n]) for n, s in zip(names, sg)}
        if sc.general:
            p = [v["Ix"], v["Iy"], v["Iz"], sc.Ixy, v["Ixz"], sc.Iyz, sc.omega_0, sc.gg]
        else:
            p = [v["Ix"], v["Iy"], v["Iz"], v["Ixz"], sc.omega_0]
        yield p, v["h"]


def _eigs(sc, d, tilt=None):
    return [np.linalg.eigvals(_closed_loop(sc, p, h, d, tilt)[0]) for p, h in _corners(sc)]


def _zeta(ev):
    return -ev.real / np.abs(ev)


def _orbit(sc, ev):
    return ev[np.abs(ev) < 2 * sc.omega_0]


@pytest.fixture(scope="module")
def paper():
    return config.load()


@pytest.fixture(scope="module")
def pointed(paper):
    return tune.tune(paper, budget=100, seed=0, objective="pointing")


@pytest.fixture(scope="module")
def tilted(paper):
    # one k region (its four tilt sign pairs): a budget at which the search meets
    # the constraints and still costs what all regions at 100 did
    return tune.tune(paper, budget=300, seed=0, objective="pointing", tilt=True,
                     regions=["k+,knut=0"])


@pytest.mark.slow
def test_pointing_and_tilt_results_follow_the_schema(pointed, tilted):
    """``tune --json`` of the pointing objective, with and without the tilt
    loop, validates against its schema (nulls where a tilt design has no
    sampled re-check or orbit pair at rest)."""
    import json
    from importlib import resources
    import jsonschema
    schema = json.loads(resources.files("derive").joinpath("schemas", "tune.schema.json")
                        .read_text())
    v = jsonschema.Draft202012Validator(schema)
    for r in (pointed, tilted):
        d = json.loads(json.dumps(r.to_json(), default=float))
        errors = [f"{'/'.join(map(str, e.path))}: {e.message}" for e in v.iter_errors(d)]
        assert not errors, errors[:5]


@pytest.mark.slow
def test_pointing_damping_counts_every_pole(paper, pointed):
    """The reported worst-case damping with the orbit pair is the minimum
    over the corners of the damping of every eigenvalue of the AD closed
    loop, and it is the orbit pair's (it is the smallest); the design is
    stable at every corner by those eigenvalues, and certified."""
    r = pointed.to_json()
    assert r["objective"] == "pointing" and r["pointing_metric"] == "damping"
    ev = _eigs(paper, r)
    assert all(np.all(e.real < 0) for e in ev)
    assert r["stable_at_all_corners"] and r["exact_hurwitz_all_corners"]
    want = min(float(_zeta(e).min()) for e in ev)
    assert r["worst_case_damping_ratio_with_orbit_pair"] == pytest.approx(want, rel=1e-6)
    orbit = min(float(_zeta(_orbit(paper, e)).min()) for e in ev)
    assert r["orbit_pair"]["worst_case_damping_ratio"] == pytest.approx(orbit, rel=1e-6)
    # the nutation objective's figure keeps its meaning: the orbit pair excepted
    rest = min(float(_zeta(e[np.abs(e) >= 2 * paper.omega_0]).min()) for e in ev)
    assert r["worst_case_damping_ratio"] == pytest.approx(rest, rel=1e-6)


@pytest.mark.slow
def test_orbit_pair_at_rest_is_undamped_without_external_torque(paper, pointed, tilted):
    """Without external torques (the paper's spacecraft: gravity gradient off,
    no torque) the angular momentum is conserved, so about the rest point,
    with the wheel momentum a state, the orbit-rate pair of any design is on
    the imaginary axis: the tuned design's h-held damping (8)-(10) is not
    physical, and the output says so beside it. Truth: the conservation of
    angular momentum, which the code under test does not assume."""
    r = pointed.to_json()
    rest = r["orbit_pair_at_rest"]
    assert r["orbit_pair"]["worst_case_damping_ratio"] > 1e-5      # the h-held figure
    assert rest is not None and abs(rest["damping_ratio"]) < 1e-9
    assert rest["root"][1] == pytest.approx(paper.omega_0, rel=1e-3)
    assert "does not conserve angular momentum" in tune.format_result(pointed)
    assert tilted.to_json()["orbit_pair_at_rest"] is None


@pytest.mark.slow
def test_pointing_gains_against_the_ad_loop(paper, pointed):
    """The reported worst-case gains per unit torque (DC and at omega_0) are
    the maxima over the corners of |G(s)| of the AD closed loop, and the
    emitted disturbance polynomials (pointing_tf.disturbance_response) agree at the nominal
    plant."""
    r = pointed.to_json()
    g0, gw = [], []
    for p, h in _corners(paper):
        Acl, BT = _closed_loop(paper, p, h, r)
        n = Acl.shape[0]
        g0.append(np.abs(np.linalg.solve(-Acl, BT)[:3]))
        gw.append(np.abs(np.linalg.solve(1j * paper.omega_0 * np.eye(n) - Acl, BT)[:3]))
    for got, want in ((r["pointing"]["worst_case_dc_gain"], np.max(g0, axis=0)),
                      (r["pointing"]["worst_case_gain_at_omega_0"], np.max(gw, axis=0))):
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-9 * want.max())
    fr = tune_pointing.FrequencyResponse(np.array([paper.p]), np.array([paper.h]), paper.eta)
    row = Design.of(r).to_array()[None, :]
    dr = disturbance_response(paper.plant, Design.of(r))
    np.testing.assert_allclose(np.abs(fr.at(row, [0], 0.0)[0]), dr.dc_gain(), rtol=1e-7,
                               atol=1e-9 * dr.dc_gain().max())
    np.testing.assert_allclose(fr.at(row, [0], 1j * paper.omega_0)[0], dr.at(paper.omega_0),
                               rtol=1e-7, atol=1e-9 * np.abs(dr.at(paper.omega_0)).max())


def _solar(sc, T):
    """``sc`` with an inertially fixed torque ``T`` (orbit frame at t = 0)."""
    from dataclasses import replace
    return replace(sc, plant=replace(sc.plant, inertial_torque=tuple(T)))


@pytest.mark.slow
def test_error_metric_against_the_ad_loop():
    """The error metric on the GEO example under a solar torque: the reported
    worst-case yaw and roll errors are the maxima over the corners of the
    AD loop's steady-state constant offset plus the amplitude of its
    orbit-periodic response, the torque's phasor taken here by a DFT of the
    torque seen in the orbit frame (turning at +omega_0 about the normal)."""
    base = config.example("si_example")
    T = (1e-5, 4e-6, 2e-6)
    sc = _solar(base, T)
    r = tune.tune(sc, budget=100, seed=1, objective="pointing", pointing_metric="error").to_json()
    assert r["pointing_metric"] == "error" and r["exact_hurwitz_all_corners"]
    w = sc.omega_0
    t = np.arange(64) * (2 * np.pi / w) / 64
    v = np.array(T)
    Tt = np.stack([np.cos(w * t) * v[0] + np.sin(w * t) * v[1],
                   -np.sin(w * t) * v[0] + np.cos(w * t) * v[1], np.full_like(t, v[2])])
    Tc = Tt.mean(axis=1)
    V = 2 * (Tt * np.exp(-1j * w * t)).mean(axis=1)       # T(t) - Tc = Re(V e^{i w t})
    worst = np.zeros(2)
    for p, h in _corners(sc):
        Acl, BT = _closed_loop(sc, p, h, r)
        n = Acl.shape[0]
        dc = np.linalg.solve(-Acl, BT)[:3] @ Tc
        ph = np.linalg.solve(1j * w * np.eye(n) - Acl, BT)[:3] @ V
        y = np.real(ph[:, None] * np.exp(1j * w * t))      # the periodic part, sampled
        amp = np.abs(ph)
        assert np.all(np.abs(y).max(axis=1) <= amp * (1 + 1e-12))
        worst = np.maximum(worst, np.abs(dc[:2]) + amp[:2])
    got = [r["pointing"]["worst_case_error"][a] for a in ("psi", "phi")]
    np.testing.assert_allclose(got, worst, rtol=1e-6)
    # and the search minimised it within the constraints: no worse than the configured
    # designs that meet them; every pole at least as damped as the best configured design
    # within the pitch budget that meets the non-orbit floor (by the AD loop's eigenvalues)
    floor = 0.0
    for b in r["baselines"]:
        if b["pointing_constraints"]["met"]:
            assert max(got) <= max(b["pointing"]["worst_case_error"].values()) * (1 + 1e-9)
        d = dict(b)
        d["k"] *= min(1.0, tune_pointing.PITCH_PER_ROLL / _pitch_per_roll(sc, d) * (1 - 1e-9))
        ev = _eigs(sc, d)
        if all(np.all(e.real < 0) for e in ev) and _non_orbit(sc, ev) >= NON_ORBIT:
            floor = max(floor, min(float(_zeta(e).min()) for e in ev))
    assert r["damping_floor"] == pytest.approx(floor, rel=1e-6, abs=1e-15)
    ev = _eigs(sc, r)
    assert min(float(_zeta(e).min()) for e in ev) >= floor * (1 - 1e-9)
    assert _non_orbit(sc, ev) >= NON_ORBIT * (1 - 1e-9)
    assert _pitch_per_roll(sc, r) <= tune_pointing.PITCH_PER_ROLL


@pytest.mark.slow
def test_tilt_loop_among_the_searched_gains(paper, tilted):
    """With the tilt loop: the reported tilt gains and damping are those of
    the AD closed loop with the tilt a state (eigenvalues here), stable at
    every corner and certified; the orbit pair's worst-case damping is far
    above that of the paper's PD-plus-roll design (k = +1, ~4e-5, computed
    here)."""
    r = tilted.to_json()
    tl = (r["tilt"]["ktp"], r["tilt"]["ktd"])
    assert r["tilt_loop"] and tl[0] != 0 and tl[1] != 0
    ev = _eigs(paper, r, tl)
    assert all(e.size == 9 and np.all(e.real < 0) for e in ev)
    assert r["stable_at_all_corners"] and r["exact_hurwitz_all_corners"]
    want = min(float(_zeta(e).min()) for e in ev)
    assert r["worst_case_damping_ratio_with_orbit_pair"] == pytest.approx(want, rel=1e-6)
    orbit = min(float(_zeta(_orbit(paper, e)).min()) for e in ev)
    assert r["orbit_pair"]["worst_case_damping_ratio"] == pytest.approx(orbit, rel=1e-6)
    ref = paper.design.replace(k=1.0, knut=0.0)
    ev0 = np.linalg.eigvals(_closed_loop(paper, paper.p, paper.h, ref)[0])
    z0 = float(_zeta(_orbit(paper, ev0)).min())
    assert 1e-5 < z0 < 1e-4                          # the stated ~4e-5
    assert orbit > 100 * z0
    assert {e["region"].split(",", 2)[2] for e in r["regions"]} == {
        "ktp+,ktd+", "ktp+,ktd-", "ktp-,ktd+", "ktp-,ktd-"}


@pytest.mark.slow
def test_tilt_exact_corners_match_eigenvalues(paper):
    """The exact certificate of the tilt loop (charpoly_tilt in rational
    arithmetic at every corner) agrees with the AD loop's eigenvalues on a
    stable and an unstable tilt design."""
    box = tune.corners(paper)
    ec = tune.ExactCorners(paper, box, tilt=True)
    d = paper.design.replace(k=20.0, knut=0.0)
    for tl in ((3e-6, -0.9), (-3e-6, -0.9)):
        row = np.concatenate([d.to_array(), tl])
        exact = ec.hurwitz(row)
        eig = [bool(np.all(e.real < 0)) for e in _eigs(paper, d, tl)]
        assert exact == eig
    assert all(ec.hurwitz(np.concatenate([d.to_array(), (3e-6, -0.9)])))
    assert not any(ec.hurwitz(np.concatenate([d.to_array(), (-3e-6, -0.9)])))


@pytest.mark.parametrize("kw, needle", [
    ({"objective": "pointng"}, "--objective"),
    ({"pointing_metric": "error"}, "--pointing-metric"),
    ({"objective": "pointing", "pointing_metric": "speed"}, "--pointing-metric"),
    ({"tilt": True}, "--tilt"),
    ({"objective": "pointing", "pointing_metric": "error"}, "torque"),
])
def test_bad_options_are_input_errors(paper, kw, needle):
    with pytest.raises(InputError, match=needle) as e:
        tune.tune(paper, budget=100, **kw)
    assert "\n" not in str(e.value)


def test_the_search_rejects_designs_outside_the_constraints():
    """Both pointing metrics count as infeasible (energy >= 1) a design stable
    at every corner whose nutation is damped below the floor, and one whose
    pitch per roll is above the budget, and as feasible (energy < 0) one
    within both: by the AD loop's eigenvalues and the pitch axis written
    here, on the SI example under a solar torque."""
    sc = _solar(config.example("si_example"), (1e-5, 0.0, 0.0))
    designs = {"low damping": sc.design.replace(k=0.9, knut=500.0),
               "pitch": sc.design.replace(k=1.5, tau1=30.0, tau2=30.0),
               "within": sc.design.replace(k=0.9, tau1=30.0, tau2=30.0)}
    for name, d in designs.items():
        ev = _eigs(sc, d)
        assert all(np.all(e.real < 0) for e in ev), name          # all stable
        low = _non_orbit(sc, ev) < NON_ORBIT
        over = _pitch_per_roll(sc, d) > tune_pointing.PITCH_PER_ROLL
        assert (low, over) == {"low damping": (True, False), "pitch": (False, True),
                               "within": (False, False)}[name]
    box = tune.corners(sc)
    D = np.array([d.to_array() for d in designs.values()])
    order = np.tile(np.arange(len(box[0])), (len(D), 1))
    for metric in tune.POINTING_METRICS:
        scorer = tune._Scorer(sc, box, tune.Objective("pointing", metric))
        e, full, _ = scorer.energies(D, True, order)
        assert e[0] >= 1.0 and e[1] >= 1.0 and e[2] < 0.0, metric


# --------------------------------------------------------------------------
# The pointing design on the GEO spacecraft: pitch kept, every other mode damped
# --------------------------------------------------------------------------

NON_ORBIT = tune_pointing.NON_ORBIT_DAMPING_FLOOR
TRIAL = Path(__file__).resolve().parent / "data" / "trial"
GEO_CASES = {"geo_solar": config.example_path("geo_solar"),
             "geo_negative": TRIAL / "geo_negative.toml"}
#: Orbits of the nonlinear runs from rest of the done-when check.
ORBITS = 3


def _pitch_per_roll(sc, d):
    """``|theta / phi|`` of the pitch axis ``Iz theta'' = -h_dot`` under the
    combined law, written here: the larger at s = 0 and s = j omega_0."""
    def ratio(s):
        net = d["knut"] * s / ((1 + d["tau1"] * s) * (1 + d["tau2"] * s))
        return abs((d["kp"] + d["kd"] * s) * d["k"] + net) / abs(
            sc.Iz * s * s + d["kd"] * s + d["kp"])
    return max(ratio(0.0), ratio(1j * sc.omega_0))


def _non_orbit(sc, ev):
    """The smallest damping ratio over the corners' eigenvalues ``ev`` outside
    ``|s| < 2 omega_0``."""
    return min(float(_zeta(e[np.abs(e) >= 2 * sc.omega_0]).min()) for e in ev)


def _box_corners(sc, r):
    """Every corner of the box the result reports (``box``, ``uncertainty``,
    ``uncertainty_absolute``), enumerated here: rows ``pf`` and momenta."""
    rel, ab = r["uncertainty"], r.get("uncertainty_absolute", {})
    names = r.get("box", list(rel))
    for sg in itertools.product((-1.0, 1.0), repeat=len(names)):
        v = {n: getattr(sc, n) for n in ("Ix", "Iy", "Iz", "Ixy", "Ixz", "Iyz", "h")}
        for n, g in zip(names, sg):
            v[n] = v[n] + g * ab[n] if n in ab else v[n] * (1 + g * rel[n])
        yield ([v["Ix"], v["Iy"], v["Iz"], v["Ixy"], v["Ixz"], v["Iyz"], sc.omega_0, sc.plant.gg],
               v["h"])


def _peaks(sc, d):
    """Peak |psi|, |phi|, |theta| (rad) of the nonlinear run from rest over
    :data:`ORBITS` orbits under the configured environment."""
    from derive.analysis.sim import simulate
    S = simulate.simulate(sc, d, duration=ORBITS * 2 * np.pi / sc.omega_0, n=3001,
                          initial_rate=(0.0, 0.0, 0.0))
    return np.abs(S.angles).max(axis=0)


@pytest.fixture(scope="module", params=sorted(GEO_CASES))
def geo_pointed(request):
    sc = config.load(GEO_CASES[request.param])
    return sc, tune.tune(sc, budget=100, seed=0, objective="pointing")


@pytest.mark.slow
def test_pointing_design_keeps_pitch_and_damps_every_other_mode(geo_pointed):
    """On the bundled GEO solar case and on the trial GEO spacecraft (Ixz < 0,
    h < 0, solar torque): the nonlinear run from rest over three orbits of
    the design ``tune --objective pointing`` returns has peak |psi|, |phi|,
    |theta| each no larger than the largest of the configured design's three
    (runs here), and every mode but the orbit-rate pair of the AD loop is
    damped at or above the stated floor at every corner of the reported box
    (eigenvalues here); the floor and the pitch budget are in the JSON and
    the header."""
    sc, res = geo_pointed
    r = res.to_json()
    assert sc.general and r["corners"] == 2 ** len(r["box"])
    mine, configured = _peaks(sc, res.design), _peaks(sc, sc.design)
    assert np.all(mine <= configured.max()), (np.degrees(mine), np.degrees(configured))
    ev = [np.linalg.eigvals(_closed_loop(sc, p, h, r)[0]) for p, h in _box_corners(sc, r)]
    assert len(ev) == r["corners"] and all(np.all(e.real < 0) for e in ev)
    assert _non_orbit(sc, ev) >= NON_ORBIT
    assert _pitch_per_roll(sc, r) <= tune_pointing.PITCH_PER_ROLL
    c = r["pointing_constraints"]
    assert c["met"] and c["non_orbit_damping_floor"] == NON_ORBIT
    assert c["pitch_per_roll_budget"] == tune_pointing.PITCH_PER_ROLL
    assert c["worst_case_non_orbit_damping_ratio"] == pytest.approx(_non_orbit(sc, ev), rel=1e-6)
    head = tune.format_result(res).splitlines()[1]
    assert f">= {NON_ORBIT:g}" in head and f"<= {tune_pointing.PITCH_PER_ROLL:g}" in head


@pytest.mark.slow
def test_no_design_within_the_constraints_is_one_line_and_exit_2(monkeypatch):
    """When no design of the search meets the constraints (a floor no design
    reaches), ``tune --objective pointing`` returns none: one line naming the
    constraints, exit status 2."""
    from test_cli import run
    monkeypatch.setattr(tune_pointing, "NON_ORBIT_DAMPING_FLOOR", 0.99)
    res = run("tune", "--objective", "pointing", "--budget", "100", "--quiet")
    assert res.returncode == 2 and res.stdout == ""
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "no design of the search meets the constraints" in lines[0]
    assert ">= 0.99" in lines[0]


@pytest.mark.slow
def test_the_pivot_where_the_tilt_loop_loses_nutation():
    """The pivot deviation the pointing figure marks as the start of the tilt
    design's nutation bursts: the AD loop linearized at the tilted pivot
    (eigenvalues here) has a mode outside the orbit band in the right
    half-plane just beyond it and none just inside, on the GEO solar case."""
    import dataclasses
    from derive.analysis.report import figures_pointing as fp
    from derive.analysis.loops import tilt as tilts
    sc = config.example("geo_solar")
    base = dataclasses.replace(Design.of(sc.design), ktp=0.0, ktd=0.0)
    ch = tilts.choose(sc.plant, base)
    d = dataclasses.replace(base, ktp=ch.ktp, ktd=ch.ktd)
    edges = fp.unstable_pivot(sc, d)
    assert any(e is not None for e in edges)
    for e in edges:
        if e is None:
            continue
        for f, unstable in ((1 - 1e-3, False), (1 + 1e-3, True)):
            ev = np.linalg.eigvals(_closed_loop(sc, sc.pf, sc.h, base.as_dict(),
                                                (d.ktp, d.ktd), sc.eta + f * e)[0])
            out = ev[np.abs(ev) >= 2 * sc.omega_0]
            assert bool(np.any(out.real > 0)) == unstable, (e, f)
    n = fp.output_points(sc, 5 * 2 * np.pi / sc.omega_0, 3001)
    from derive.analysis.loops import modes
    step = 5 * 2 * np.pi / sc.omega_0 / (n - 1)
    assert step <= 2 * np.pi / modes.nutation_frequency(sc.plant) / fp.POINTS_PER_NUTATION
