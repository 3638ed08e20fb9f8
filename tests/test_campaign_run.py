"""One run of a Monte Carlo campaign (derive.campaign.spec, derive.campaign.runs):
the flight C in the loop, against independent truths.

* Statistically right: white measurement noise only on the paper's
  spacecraft with the damping sign k = +1; the ensemble variance over runs of
  ``psi_end`` and ``phi_end`` against the covariance recursion
  ``P_{k+1} = A P_k A^T + B_v R B_v^T`` of the sampled closed loop, written
  here: the ZOH-discretised linear model (generated ``linear_model_full``,
  ``scipy.linalg.expm``) and the controller's Tustin sections
  (python-control ``sample_system``). The variance estimate of N runs has a
  relative standard deviation sqrt(2 / (N - 1)); the test allows 4 of them.
* Dispersions applied: each column's sample mean and spread against the
  configuration (4 standard errors of the sample size), and dispersing h
  changes the nutation frequency seen in the history as |h| / sqrt(Ix Iy).
* No dispersion and no noise: the history equals ``simulate_sampled`` of
  the same design (CVODES at rtol 1e-12, atol 1e-17: its default atol 1e-13
  is 1e-3 of the first samples' angles) within 1e-8 of its peak.
* Reproducible: the same row twice and in a fresh process (the Flight
  pickled).
* Bad ``[montecarlo]`` input: one line naming the key.
"""
import dataclasses
import math
import pickle
import subprocess
import sys
from pathlib import Path

import control
import numpy as np
import pytest
import scipy.linalg

from derive.analysis.plant import config
from derive.analysis.sim import simulate
from derive.campaign import runs, spec
from derive.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
#: The sample period of the campaigns here (s).
DT = 0.5
#: Allowed sampling errors, in standard errors of the estimate.
SIGMAS = 4.0


def _sc(name="paper", montecarlo=None, **flat):
    sc = config.example(name)
    return dataclasses.replace(sc, montecarlo=montecarlo, **flat)


def _campaign(sc, **kw):
    """The campaign and its Flight: the loop is compiled once (the first
    build; the others find it by its hash) and carries the campaign's nominals."""
    camp = spec.load(sc, **kw)
    return camp, runs.Flight.build(sc, camp)


# --------------------------------------------------------------------------
# statistically right


def _controller_ss(prm):
    """The flight law as discrete state space from (theta, phi) to h_dot:
    the PD section kp + kd s / (1 + tau_d s) on theta + k phi (Tustin) plus
    the network knut s / ((1 + tau1 s)(1 + tau2 s)) on phi (Tustin prewarped
    at omega_pw)."""
    dt = prm["dt"]
    pd = control.tf([prm["kp"] * prm["tau_d"] + prm["kd"], prm["kp"]], [prm["tau_d"], 1.0])
    nut = control.tf([prm["knut"], 0.0], np.polymul([prm["tau1"], 1.0], [prm["tau2"], 1.0]))
    pd = control.ss(control.sample_system(pd, dt, "tustin"))
    nut = control.ss(control.sample_system(nut, dt, "tustin",
                                           prewarp_frequency=prm["omega_pw"]))
    k = prm["k"]
    A = scipy.linalg.block_diag(pd.A, nut.A)
    B = np.block([[pd.B, k * pd.B], [np.zeros((nut.A.shape[0], 1)), nut.B]])
    C = np.hstack([pd.C, nut.C])
    D = np.array([[pd.D[0, 0], k * pd.D[0, 0] + nut.D[0, 0]]])
    return A, B, C, D


def _covariance(sc, prm, R, n):
    """``P_n`` of the sampled closed loop from ``P_0 = 0``: plant z (6)
    ZOH-discretised, controller states after it; measurement (theta, phi)
    plus white noise of covariance R at each sample."""
    from generated import casadi_model as cm
    A, B, _ = (np.asarray(m) for m in cm.linear_model_full(sc.pf, sc.h, sc.eta))
    dt = prm["dt"]
    M = np.zeros((7, 7))
    M[:6, :6], M[:6, 6] = A * dt, B[:, 0] * dt
    E = scipy.linalg.expm(M)
    Phi, Gam = E[:6, :6], E[:6, 6:7]
    Cm = np.zeros((2, 6))
    Cm[0, 2], Cm[1, 1] = 1.0, 1.0                     # measured theta, phi
    Ac, Bc, Cc, Dc = _controller_ss(prm)
    Acl = np.block([[Phi + Gam @ Dc @ Cm, Gam @ Cc], [Bc @ Cm, Ac]])
    Bv = np.vstack([Gam @ Dc, Bc])
    Q = Bv @ R @ Bv.T
    P = np.zeros_like(Acl)
    for _ in range(n):
        P = Acl @ P @ Acl.T + Q
    return P


@pytest.mark.slow
def test_noise_only_variance_matches_the_covariance_recursion():
    sigma = {"theta": 1e-4, "phi": 5e-5}
    mc = {"noise": {s: {"sigma": v} for s, v in sigma.items()}}
    sc = _sc(k=1.0, dt=DT, montecarlo=mc)
    N, duration = 200, 300.0
    camp, fl = _campaign(sc, runs=N, seed=7, duration=duration)
    rows = [runs.run_one(fl, camp, sc, i)[0] for i in range(N)]
    assert all(r["code"] == 0 for r in rows)
    prm = dict(zip(("kp", "kd", "k", "knut", "tau1", "tau2", "tau_d", "dt", "hdot_max",
                    "omega_pw"), simulate.sampling_parameters(sc)))
    P = _covariance(sc, prm, np.diag([sigma["theta"] ** 2, sigma["phi"] ** 2]),
                    math.ceil(duration / DT))
    bound = SIGMAS * math.sqrt(2.0 / (N - 1))
    for j, name in ((0, "psi_end"), (1, "phi_end")):
        var = np.var([r[name] for r in rows], ddof=1)
        assert P[j, j] > 0
        assert abs(var / P[j, j] - 1.0) < bound, (name, var, P[j, j], bound)


# --------------------------------------------------------------------------
# dispersions applied


DISPERSION = {"Ix": {"sigma": 0.03, "relative": True},
              "Ixz": {"half_width": 0.2, "relative": True},
              "h": {"sigma": 0.05, "relative": True},
              "phi0": {"sigma": 1e-3},
              "wz0": {"half_width": 2e-5},
              "solar_torque": {"sigma": 0.3, "relative": True},
              "kp": {"sigma": 1.0}}


def test_dispersed_columns_have_the_configured_mean_and_spread():
    sc = _sc("geo_solar", dt=DT, montecarlo={"dispersion": DISPERSION})
    N = 60
    camp, fl = _campaign(sc, runs=N, seed=3, duration=2.0)
    assert camp.columns() == tuple(DISPERSION)
    rows = [runs.run_one(fl, camp, sc, i)[0] for i in range(N)]
    for name, d in DISPERSION.items():
        nom = spec.nominal(sc, name)
        width = (d.get("sigma") or d["half_width"]) * (abs(nom) if d.get("relative") else 1)
        x = np.array([r[name] for r in rows])
        sd = width if "sigma" in d else width / math.sqrt(3.0)
        # the sample mean within 4 standard errors; the std within 4 of its own
        # (normal: relative 1/sqrt(2(N-1)); uniform: 0.447/sqrt(N))
        assert abs(x.mean() - nom) < SIGMAS * sd / math.sqrt(N), name
        rel = 1 / math.sqrt(2 * (N - 1)) if "sigma" in d else 0.447 / math.sqrt(N)
        assert abs(np.std(x, ddof=1) / sd - 1) < SIGMAS * rel, name
        if "half_width" in d:
            assert np.all(np.abs(x - nom) <= width)
    assert all(r["code"] == 0 for r in rows)


#: Absolute widths of the names whose nominal is 0 here (the rest: 1 % relative).
_ABSOLUTE = {"Ixy": 100.0, "Iyz": 100.0, "eta": 1e-3, "psi0": 1e-4, "phi0": 1e-4,
             "theta0": 1e-4, "wx0": 1e-5, "wy0": 1e-5, "wz0": 1e-5, "torque_x": 1e-5,
             "torque_y": 1e-5, "torque_z": 1e-5, "inertial_torque_y": 1e-5,
             "inertial_torque_z": 1e-5}


def test_every_dispersible_parameter_reaches_the_loop():
    """Each accepted name, dispersed alone, changes the flown history (a
    dispersion silently never applied is the failure this catches): the GEO
    solar case with a tilt loop and both command limits active, so that
    hdot_max and etadot_max act too."""
    base = dict(dt=DT, ktp=0.5, ktd=20.0, etadot_max=1e-7, eta_max=0.1, hdot_max=1e-5)
    sc0 = config.validate(_sc("geo_solar", **base))
    camp, fl = _campaign(sc0, runs=1, duration=60.0)
    ref = runs.run_one(fl, camp, sc0, 0, history=True)[1]
    for name in spec.PARAMETERS:
        d = ({"sigma": _ABSOLUTE[name]} if name in _ABSOLUTE
             else {"sigma": 0.01, "relative": True})
        sc = dataclasses.replace(sc0, montecarlo={"dispersion": {name: d}})
        camp, fl = _campaign(sc, runs=1, duration=60.0)
        row, hist = runs.run_one(fl, camp, sc, 0, history=True)
        assert row["code"] == 0 and row[name] != spec.nominal(sc0, name), name
        n = min(len(hist["t"]), len(ref["t"]))
        assert any(np.any(hist[a][1:n] != ref[a][1:n]) for a in ("psi", "phi", "theta")), name


def _crossing_frequency(t, y):
    """Angular frequency from the zero crossings of ``y`` (linear interpolation)."""
    y = y - np.mean(y)
    i = np.nonzero(np.sign(y[:-1]) != np.sign(y[1:]))[0]
    tc = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    return math.pi * (len(tc) - 1) / (tc[-1] - tc[0])


def test_dispersed_h_sets_the_nutation_frequency_of_the_history():
    """Open loop (zero gains): the nutation excited by a roll-rate deviation
    turns at |h| / sqrt(Ix Iy) of the drawn h (within 1 %: the product Ixz
    and the orbit rate shift it by less), h drawn with 20 % spread."""
    mc = {"dispersion": {"h": {"sigma": 0.2, "relative": True}, "wy0": {"sigma": 1e-4}}}
    sc = _sc(dt=DT, kp=0.0, kd=0.0, knut=0.0, montecarlo=mc)
    camp, fl = _campaign(sc, runs=5, seed=11, duration=2000.0)
    seen, drawn = [], []
    for i in range(camp.runs):
        row, hist = runs.run_one(fl, camp, sc, i, history=True)
        assert set(hist) == set(runs.HISTORY) and row["code"] == 0
        seen.append(_crossing_frequency(hist["t"], hist["phi"]))
        drawn.append(abs(row["h"]) / math.sqrt(sc.Ix * sc.Iy))
    np.testing.assert_allclose(seen, drawn, rtol=0.01)
    assert np.ptp(drawn) / np.mean(drawn) > 0.1


# --------------------------------------------------------------------------
# the C loop against simulate_sampled


#: Designs flown against simulate_sampled: (spacecraft, its changes, the
#: allowed difference relative to the peak of each angle). A run that holds
#: a stop switches the plant's right-hand side inside an RK4 step, where the
#: fixed step is first-order accurate: 5e-3 there (10 RK4 steps a sample).
_VS_SAMPLED = {
    "gravity gradient, solar torque": ("geo_solar", {}, 1e-8),
    "a nutation": ("paper", {}, 1e-8),
    "hdot_max clipping": ("paper", {"k": 1.0, "hdot_max": 1e-3}, 1e-8),
    "wheel momentum stop": ("paper", {"k": 1.0, "h_min": 474.9999, "h_max": 475.00005,
                                      "hdot_max": 2e-3}, 5e-3),
    "tilt loop at its pivot stop": ("paper", {"k": 1.0, "ktp": 0.5, "ktd": 20.0,
                                              "etadot_max": 1e-4, "eta_max": 2e-4}, 5e-3),
}


@pytest.mark.parametrize("case", list(_VS_SAMPLED))
def test_a_run_without_noise_equals_simulate_sampled(case):
    name, changes, tol = _VS_SAMPLED[case]
    mc = {"dispersion": {"wx0": {"sigma": 1e-4}}} if name == "paper" else None
    sc = config.validate(_sc(name, dt=DT, montecarlo=mc, **changes))
    camp, fl = _campaign(sc, runs=1, seed=5, duration=300.0)
    assert fl.tilt == ("ktp" in changes)
    row, hist = runs.run_one(fl, camp, sc, 0, history=True)
    w = (row.get("wx0", 0.0), 0.0, 0.0)
    sim = simulate.simulate_sampled(sc, duration=camp.duration, initial_rate=w, rtol=1e-12,
                                    atol=1e-17)
    np.testing.assert_array_equal(hist["t"], sim.t)
    for j, n in enumerate(("psi", "phi", "theta")):
        peak = np.max(np.abs(sim.x[:, j]))
        assert peak > 0
        np.testing.assert_allclose(hist[n], sim.x[:, j], rtol=0, atol=tol * peak)
    assert row["hdot_peak"] == pytest.approx(np.max(np.abs(sim.h_dot)), rel=max(tol, 1e-6))
    hmax = sim.saturation.hdot_max
    frac = np.mean(np.abs(sim.h_dot) >= hmax * (1 - simulate.STOP_TOL))
    assert row["saturated_fraction"] == pytest.approx(frac, abs=2.0 / len(sim.t))
    assert (row["saturated_fraction"] > 0.5) == ("hdot_max" in changes)
    assert sim.pivot_stop.hit == ("eta_max" in changes)
    assert sim.wheel_stop.hit == ("h_min" in changes)
    assert row["phi_end"] == hist["phi"][-1] and row["code"] == 0
    win = sim.t >= camp.settle
    for j, n in enumerate(("psi", "phi", "theta")):
        peak = np.max(np.abs(sim.x[:, j]))
        assert row[f"{n}_std"] == pytest.approx(np.std(sim.x[win, j]), abs=2 * tol * peak)
        assert row[f"{n}_peak"] == pytest.approx(np.max(np.abs(sim.x[win, j])), abs=tol * peak)


# --------------------------------------------------------------------------
# reproducible


REPLAY = """
import pickle, sys
from derive.campaign import runs
fl, camp, sc = pickle.loads(sys.stdin.buffer.read())
sys.stdout.buffer.write(pickle.dumps(runs.run_one(fl, camp, sc, 3)[0]))
"""


@pytest.mark.slow
def test_a_row_is_the_same_bits_twice_and_in_a_fresh_process():
    mc = {"dispersion": {"h": {"sigma": 0.05, "relative": True}, "phi0": {"sigma": 1e-3}},
          "noise": {"theta": {"sigma": 1e-4, "bias_sigma": 5e-5}}}
    sc = _sc(dt=DT, montecarlo=mc)
    camp, fl = _campaign(sc, runs=4, seed=2, duration=50.0)
    a, b = runs.run_one(fl, camp, sc, 3)[0], runs.run_one(fl, camp, sc, 3)[0]
    assert pickle.dumps(a) == pickle.dumps(b)
    assert runs.run_one(fl, camp, sc, 2)[0]["h"] != a["h"]
    out = subprocess.run([sys.executable, "-c", REPLAY], input=pickle.dumps((fl, camp, sc)),
                         capture_output=True, cwd=ROOT, check=True)
    assert pickle.loads(out.stdout) == a
    assert list(a) == ["run", *camp.columns(), *runs.OUTCOMES]


def test_a_non_physical_draw_is_a_code_not_a_crash():
    """Ix dispersed by up to 50 %: a draw whose principal moments (numpy
    here) break the triangle inequality is not a rigid body; bm_dynamics_full's BM_ERR_INERTIA
    ends those runs and is recorded, the others run."""
    from derive.codegen import c_header
    mc = {"dispersion": {"Ix": {"half_width": 0.5, "relative": True}}}
    sc = _sc(dt=DT, montecarlo=mc)
    camp, fl = _campaign(sc, runs=16, seed=1, duration=10.0)
    rows = [runs.run_one(fl, camp, sc, i)[0] for i in range(camp.runs)]

    def not_rigid(ix):
        lam = np.linalg.eigvalsh([[ix, 0, -sc.Ixz], [0, sc.Iy, 0], [-sc.Ixz, 0, sc.Iz]])
        return lam[2] >= lam[0] + lam[1]

    broken = [not_rigid(r["Ix"]) for r in rows]
    assert any(broken) and not all(broken)
    codes = c_header.error_codes()
    for r, b in zip(rows, broken):
        assert r["code"] == (codes["BM_ERR_INERTIA"] if b else codes["BM_OK"])
        assert isinstance(r["code"], int)


# --------------------------------------------------------------------------
# the [montecarlo] table


def test_a_file_keeps_its_montecarlo_table_raw(tmp_path):
    text = config.example_path("paper").read_text() + (
        "\n[montecarlo]\nruns = 12\nseed = 4\nduration = 100.0\nsettle = 40.0\n"
        "[montecarlo.dispersion]\nIx = { sigma = 0.03, relative = true }\n"
        "[montecarlo.noise]\ntheta = { sigma = 1e-4, bias_sigma = 5e-5 }\n")
    p = tmp_path / "mc.toml"
    p.write_text(text)
    sc = config.load(p)
    assert sc.montecarlo["runs"] == 12
    camp = spec.load(sc)
    assert (camp.runs, camp.seed, camp.duration, camp.settle) == (12, 4, 100.0, 40.0)
    assert camp.dispersions == (spec.Dispersion("Ix", "normal", 0.03, True),)
    assert camp.noise == (spec.Noise("theta", 1e-4, 5e-5),)
    assert spec.load(sc, runs=3, seed=9, duration=50.0).runs == 3
    assert camp.fingerprint(sc) == spec.load(sc, runs=3).fingerprint(sc)
    assert camp.fingerprint(sc) != spec.load(sc, seed=5).fingerprint(sc)
    assert spec.load(config.example("paper")).dispersions == ()


@pytest.mark.parametrize("mc, kw, match", [
    ({"dispersion": {"Ix": {"sigma": -0.1}}}, {}, r"dispersion\.Ix\.sigma must be >= 0"),
    ({"dispersion": {"Ixx": {"sigma": 0.1}}}, {},
     r"unknown parameter 'Ixx'; accepted: Ix, Iy, .*wz0"),
    ({"dispersion": {"h": {"sigma": 0.1, "half_width": 0.1}}}, {}, r"exactly one of sigma"),
    ({"dispersion": {"h": {"sigma": 0.1, "rel": True}}}, {}, r"unknown key 'rel'"),
    ({"dispersion": {"phi0": {"sigma": 0.1, "relative": True}}}, {}, r"nonzero nominal"),
    ({"dispersion": {"solar_torque": {"sigma": 0.1}}}, {}, r"no inertially fixed torque"),
    ({"noise": {"psi": {"sigma": 1e-4}}}, {}, r"unknown signal 'psi'; measured: theta, phi"),
    ({"noise": {"phi": {"bias_sigma": -1.0}}}, {}, r"noise\.phi\.bias_sigma must be >= 0"),
    ({"runs": 0}, {}, r"runs must be at least 1"),
    ({}, {"runs": 0}, r"runs must be at least 1"),
    ({"runs": 2.5}, {}, r"runs must be an integer"),
    ({"seed": -1}, {}, r"seed must be >= 0"),
    ({"duration": 100.0, "settle": 100.0}, {}, r"settle must be in \[0, duration"),
    ({"duration": -1.0}, {}, r"duration must be > 0"),
    ({"sample": 1}, {}, r"unknown key 'sample'"),
    ({"duration": 1e9}, {}, r"samples, more than"),
])
def test_bad_montecarlo_input_is_one_line(mc, kw, match):
    sc = _sc(montecarlo=mc)
    with pytest.raises(ConfigError, match=match) as e:
        spec.load(sc, **kw)
    assert "\n" not in str(e.value) and "[montecarlo]" in str(e.value)
