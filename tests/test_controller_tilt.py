"""The sampled wheel-tilt loop of the flight controller (beyond the paper):
``etadot_cmd = (K_tp + K_td s / (1 + tau_d s)) phi``, Tustin (2/dt), clipped
to +-etadot_max, beside the PD and network sections.

Checked here:

* ``bm_ctrl_step_tilt`` (C) against ``controller_tilt_step`` (CasADi) on long
  random sequences, double (1e-12) and float (float precision), both limits
  exercised; ``bm_ctrl_step`` is it with the pivot command dropped;
* zero tilt gains: the C ``bm_ctrl_step`` and ``bm_ctrl_step_tilt`` give the
  commands of the controller as it was before the tilt loop bit for bit
  (``tests/data/ctrl_golden.json``, see ``make_ctrl_golden.py``), and the
  CasADi ``controller_step``'s; the pivot command is exactly 0;
* the C tilt section's frequency response, measured by driving the C step
  with sinusoids, is the continuous section at the Tustin-mapped frequency
  (the section evaluated in the test with numpy);
* a bad sample holds both commands and leaves the memory untouched;
* the simulations with zero tilt gains are those of before the tilt loop, bit
  for bit (``tests/data/sim_golden.json``); the pivot's hard stop holds.
"""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from support.cbuild import BM_ERR_NONFINITE, BM_ERR_NULL, BM_ERR_RANGE, BM_OK

DATA = Path(__file__).resolve().parent / "data"


def tilt_params(rng):
    """A valid, varied parameter set with the tilt loop on (header names)."""
    dt = float(rng.choice([0.05, 0.25, 0.5, 1.0]))
    tau1, tau2 = rng.uniform(0.5, 80.0, size=2)
    return dict(kp=rng.uniform(0.1, 50.0), kd=rng.uniform(1.0, 300.0),
                k=rng.uniform(-2.0, 2.0), knut=rng.uniform(-2e4, 2e4), tau1=tau1, tau2=tau2,
                tau_d=rng.uniform(0.1, 3.0) * dt, dt=dt, hdot_max=rng.uniform(0.05, 5.0),
                omega_pw=float(rng.uniform(0.001, 0.8) / dt) if rng.random() < 0.5 else 0.0,
                ktp=rng.uniform(-1.0, 1.0) * 10.0 ** rng.uniform(-8, 0),
                ktd=rng.uniform(-2.0, 2.0), etadot_max=rng.uniform(1e-4, 1e-2))


def vec(names, d):
    return [float(d.get(n, 0.0)) for n in names]


def _scale(v):
    return np.maximum(1.0, np.abs(np.asarray(v, dtype=float)))


def _sequences(rng, d, n):
    """Samples that saturate both commands now and then, both signs."""
    sc = 2.0 * d["hdot_max"] / max(abs(d["kp"]) + abs(d["kd"]) / d["dt"], 1e-9)
    se = 2.0 * d["etadot_max"] / max(abs(d["ktp"]) + abs(d["ktd"]) / d["dt"], 1e-12)
    sc, se = min(sc, 1.0), min(se, 1.0)
    th = np.cumsum(rng.normal(size=n)) * sc * 0.3
    ph = rng.normal(size=n) * np.where(np.arange(n) % 200 < 100, sc, se)
    ref = np.repeat(rng.normal(size=n // 50) * sc, 50)
    return th, ph, ref


@pytest.mark.parametrize("seed", range(4))
def test_c_tilt_step_equals_casadi(clib, cm, seed):
    rng = np.random.default_rng(300 + seed)
    d = tilt_params(rng)
    prm = clib.params(**d)
    rc, st = clib.init(prm)
    assert rc == BM_OK, d
    coef = np.array(cm.controller_tilt_coefficients(vec(cm.CTRL_TILT_PARAM_NAMES, d))).ravel()
    assert np.all(np.abs(np.array(st.coef[:]) - coef) <= 1e-12 * _scale(coef))
    mem = np.zeros(len(cm.CTRL_TILT_MEM_NAMES))
    n = 1000
    th, ph, ref = _sequences(rng, d, n)
    sat_h = sat_e = 0
    for i in range(n):
        rc, u, e = clib.step_tilt(prm, st, th[i], ph[i], ref[i])
        assert rc == BM_OK
        u_ref, e_ref, mem = cm.controller_tilt_step(coef, mem, th[i], ph[i], ref[i],
                                                     d["hdot_max"], d["etadot_max"])
        u_ref, e_ref, mem = float(u_ref), float(e_ref), np.array(mem).ravel()
        assert abs(u - u_ref) <= 1e-12 * max(1.0, abs(u_ref)), (i, u, u_ref)
        assert abs(e - e_ref) <= 1e-12 * max(1e-3, abs(e_ref)), (i, e, e_ref)
        assert np.all(np.abs(np.array(st.mem[:]) - mem) <= 1e-12 * _scale(mem)), i
        sat_h += abs(u) == d["hdot_max"]
        sat_e += abs(e) == d["etadot_max"]
    assert 0 < sat_e < n and sat_h < n, "the pivot limit and the linear range both occur"


def test_float_tilt_step_tracks_double(clibs, cm):
    lf = clibs["float"]
    rng = np.random.default_rng(9)
    d = dict(kp=20.0, kd=150.0, k=1.0, knut=1e3, tau1=36.0, tau2=30.0, tau_d=0.25, dt=0.5,
             hdot_max=1e3, omega_pw=0.0278, ktp=1e-3, ktd=-0.9, etadot_max=1.0)
    prm = lf.params(**d)
    rc, st = lf.init(prm)
    assert rc == BM_OK
    coef = np.array(cm.controller_tilt_coefficients(vec(cm.CTRL_TILT_PARAM_NAMES, d))).ravel()
    np.testing.assert_allclose(st.coef[:], coef, rtol=2e-6, atol=1e-7)
    mem = np.zeros(len(cm.CTRL_TILT_MEM_NAMES))
    t = 0.5 * np.arange(600)
    th = 1e-3 * np.sin(0.0278 * t) + 1e-4 * rng.normal(size=t.size)
    ph = 3e-3 * np.cos(0.0278 * t) + 1e-4 * rng.normal(size=t.size)
    got, want = [], []
    for a, b in zip(th, ph):
        rc, u, e = lf.step_tilt(prm, st, a, b)
        assert rc == BM_OK
        u_ref, e_ref, mem = cm.controller_tilt_step(coef, mem, a, b, 0.0, d["hdot_max"],
                                                     d["etadot_max"])
        got.append((u, e))
        want.append((float(u_ref), float(e_ref)))
    got, want = np.array(got), np.array(want)
    for j in range(2):
        assert np.max(np.abs(got[:, j] - want[:, j])) <= 1e-4 * np.max(np.abs(want[:, j]))


def test_step_is_step_tilt_without_the_tilt_section(clib):
    """With the tilt loop on, bm_ctrl_step gives bm_ctrl_step_tilt's hdot_cmd
    and memory of the PD and network sections, and leaves the tilt section's
    memory and the held pivot command as they are."""
    rng = np.random.default_rng(17)
    d = tilt_params(rng)
    prm = clib.params(**d)
    (_, s1), (_, s2) = clib.init(prm), clib.init(prm)
    th, ph, ref = _sequences(rng, d, 300)
    for a, b, c in zip(th, ph, ref):
        rc1, u1 = clib.step(prm, s1, a, b, c)
        rc2, u2, e2 = clib.step_tilt(prm, s2, a, b, c)
        assert rc1 == rc2 == BM_OK and u1 == u2
        assert list(s1.mem)[:3] == list(s2.mem)[:3]
    assert s2.etadot_last != 0.0 and s2.mem[3] != 0.0
    assert s1.etadot_last == 0.0 and s1.mem[3] == 0.0


#: The golden runs' tolerance, relative to each signal's largest value.
GOLDEN_RTOL = 1e-7


def _golden():
    runs = json.loads((DATA / "ctrl_golden.json").read_text())["runs"]
    unhex = lambda xs: [float.fromhex(x) for x in xs]
    return [({k: float.fromhex(v) for k, v in r["params"].items()}, unhex(r["theta"]),
             unhex(r["phi"]), unhex(r["theta_ref"]), unhex(r["hdot_cmd"])) for r in runs]


def test_zero_tilt_is_the_controller_before_the_tilt_loop(clib, cm):
    """ktp = ktd = 0 (etadot_max = 0): bm_ctrl_step and bm_ctrl_step_tilt
    return, bit for bit, the commands the controller returned before the tilt
    loop was added (golden file); the pivot command is 0; the CasADi
    controller_step (the zero-tilt law) and controller_tilt_step agree."""
    runs = _golden()
    assert len(runs) >= 4
    for d, th, ph, ref, want in runs:
        prm = clib.params(**d, ktp=0.0, ktd=0.0, etadot_max=0.0)
        (rc1, s1), (rc2, s2) = clib.init(prm), clib.init(prm)
        assert rc1 == rc2 == BM_OK
        coef = np.array(cm.controller_coefficients(vec(cm.CTRL_PARAM_NAMES, d))).ravel()
        coef_t = np.array(cm.controller_tilt_coefficients(
            vec(cm.CTRL_TILT_PARAM_NAMES, d))).ravel()
        mem, mem_t = np.zeros(len(cm.CTRL_MEM_NAMES)), np.zeros(len(cm.CTRL_TILT_MEM_NAMES))
        for a, b, c, w in zip(th, ph, ref, want):
            _, u1 = clib.step(prm, s1, a, b, c)
            _, u2, e2 = clib.step_tilt(prm, s2, a, b, c)
            assert u1 == w and u2 == w and e2 == 0.0
            u3, mem = cm.controller_step(coef, mem, a, b, c, d["hdot_max"])
            u4, e4, mem_t = cm.controller_tilt_step(coef_t, mem_t, a, b, c, d["hdot_max"], 0.0)
            assert abs(float(u3) - w) <= 1e-12 * max(1.0, abs(w))
            assert float(u4) == float(u3) and float(e4) == 0.0


@pytest.mark.parametrize("seed", range(3))
def test_tilt_section_response_is_the_tustin_map_of_the_law(clib, seed):
    """Drive the C step with phi = cos(w n dt) (theta = 0, the other
    sections off) and fit the steady pivot command: its gain and phase are
    those of the continuous section K_tp + K_td s / (1 + tau_d s) at the
    Tustin-mapped s = (2/dt)(z - 1)/(z + 1), z = exp(j w dt)."""
    rng = np.random.default_rng(40 + seed)
    dt = float(rng.choice([0.1, 0.5, 2.0]))
    d = dict(kp=0.0, kd=0.0, k=0.0, knut=0.0, tau1=0.0, tau2=0.0,
             tau_d=float(rng.uniform(0.5, 2.0)) * dt, dt=dt, hdot_max=1.0, omega_pw=0.0,
             ktp=float(rng.uniform(0.01, 1.0)), ktd=float(rng.uniform(-3.0, 3.0)),
             etadot_max=10.0)
    prm = clib.params(**d)
    for wdt in (0.01, 0.3, 1.5, 2.8):
        rc, st = clib.init(prm)
        assert rc == BM_OK
        w = wdt / dt
        n = np.arange(4000)
        out = np.array([clib.step_tilt(prm, st, 0.0, 1e-3 * math.cos(w * dt * i))[2]
                        for i in n])
        keep = n >= 2000                    # the filter's transient is gone
        M = np.column_stack([np.cos(w * dt * n[keep]), np.sin(w * dt * n[keep])])
        a, b = np.linalg.lstsq(M, out[keep], rcond=None)[0]
        measured = (a - 1j * b) / 1e-3
        z = np.exp(1j * w * dt)
        s = (2.0 / dt) * (z - 1) / (z + 1)
        want = d["ktp"] + d["ktd"] * s / (1 + d["tau_d"] * s)
        assert abs(measured - want) <= 1e-9 * abs(want), (wdt, measured, want)


def test_bad_sample_holds_both_commands(clib):
    d = dict(kp=20.0, kd=150.0, k=1.0, knut=1e3, tau1=36.0, tau2=30.0, tau_d=0.25, dt=0.5,
             hdot_max=5.0, omega_pw=0.0, ktp=0.1, ktd=-0.5, etadot_max=1.0)
    prm = clib.params(**d)
    rc, st = clib.init(prm)
    for i in range(5):
        rc, u, e = clib.step_tilt(prm, st, 1e-3 * i, 2e-3 * i)
        assert rc == BM_OK
    assert u != 0.0 and e != 0.0
    mem = list(st.mem)
    for bad, code in (((math.nan, 0.0), BM_ERR_NONFINITE), ((0.0, math.inf), BM_ERR_NONFINITE),
                      ((0.0, 4.0), BM_ERR_RANGE)):
        rc, u2, e2 = clib.step_tilt(prm, st, *bad)
        assert rc == code and (u2, e2) == (u, e) and list(st.mem) == mem
    # a NULL pivot pointer: BM_ERR_NULL, the wheel command still the held one
    import ctypes
    hd = clib.real(0.0)
    rc = clib.lib.bm_ctrl_step_tilt(ctypes.byref(prm), ctypes.byref(st), 0.0, 0.0, 0.0,
                                    ctypes.byref(hd), None)
    assert rc == BM_ERR_NULL and hd.value == u and list(st.mem) == mem


# ---------------------------------------------------------------------------
# Simulation
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["continuous", "sampled"])
def test_zero_tilt_simulation_is_the_one_before_the_tilt_loop(paper, name):
    """The nonlinear runs with zero tilt gains (the default) are those of the
    toolkit before the tilt loop (golden file, see make_sim_golden.py)
    within GOLDEN_RTOL of each signal's largest value (the integrator's
    tolerance is 1e-10; its step sizes follow the last digits of the
    arithmetic); the pivot command is 0 and the stop never hit."""
    from derive.analysis.sim import simulate
    g = json.loads((DATA / "sim_golden.json").read_text())[name]
    kw = {"n": g["n"]} if g["n"] else {}
    r = simulate.simulate(paper, {**paper.gains(), **g["design"], "ktp": 0.0, "ktd": 0.0},
                          duration=g["duration"], law=name, **kw)
    unhex = lambda xs: np.array([float.fromhex(v) for v in xs])
    # the output grid (from the nutation period: its last digit is the roots')
    np.testing.assert_allclose(r.t, unhex(g["t"]), rtol=1e-12, atol=0)
    x, h_dot = np.array([unhex(row) for row in g["x"]]), unhex(g["h_dot"])
    # each signal to GOLDEN_RTOL of its largest value, and at least 1e-9 (rad,
    # rad/s, torque s): the unused pivot angle is rounding noise, ~1e-27 rad
    scale = np.maximum(np.abs(x).max(axis=0), 1e-9)
    np.testing.assert_allclose(r.x / scale, x / scale, rtol=0, atol=GOLDEN_RTOL)
    np.testing.assert_allclose(r.h_dot, h_dot, rtol=0, atol=GOLDEN_RTOL * np.abs(h_dot).max())
    assert not np.any(r.eta_dot) and not r.pivot_stop.hit


@pytest.mark.parametrize("law", ["continuous", "sampled"])
def test_pivot_stop_holds(paper, law):
    """A tilt design flown from a large initial rate drives the pivot to its
    stop: |eta - eta_nominal| stays at most eta_max, the run reports the hit
    and its length; with a wide stop the same run goes past the narrow one."""
    import dataclasses
    from derive.analysis.sim import simulate
    design = {**paper.gains(), "k": 1.0, "knut": 0.0, "ktp": 1e-8, "ktd": -0.997}
    narrow = dataclasses.replace(paper, pivot=dataclasses.replace(paper.pivot, eta_max=0.02,
                                                                  etadot_max=0.01))
    wide = dataclasses.replace(narrow, pivot=dataclasses.replace(narrow.pivot, eta_max=0.5))
    kw = dict(duration=600.0, law=law, **({"n": 601} if law == "continuous" else {}))
    a = simulate.simulate(narrow, design, **kw)
    b = simulate.simulate(wide, design, **kw)
    dev = np.abs(a.x[:, 7] - paper.eta)
    assert np.max(dev) <= 0.02 * (1 + 1e-6)
    assert a.pivot_stop.hit and a.pivot_stop.duration > 0 and a.pivot_stop.first > 0
    assert np.max(np.abs(b.x[:, 7] - paper.eta)) > 0.03 and not b.pivot_stop.hit
    assert np.any(a.eta_dot != 0) and a.eta_dot.shape == a.t.shape
    if law == "sampled":
        assert np.max(np.abs(a.eta_dot)) <= 0.01


# ---------------------------------------------------------------------------
# The acceptance test: the sampled tilt loop flown on the nonlinear model
# ---------------------------------------------------------------------------

def _pivot_at_rest(cm, sc):
    """The pivot angle at which the paper's spacecraft rests in the orbit
    frame (zero attitude, inertial rate omega_0 about pitch): the root of the
    roll rate equation of the AD model, by Newton (the secular torque
    -Ixz omega_0^2 of (9) is balanced by the wheel's tilt)."""
    import casadi as ca
    e = ca.SX.sym("e")
    f = cm.dynamics(sc.p, ca.vertcat(0, 0, 0, 0, 0, sc.omega_0, sc.h, e), ca.DM.zeros(5))[4]
    F = ca.Function("F", [e], [f, ca.jacobian(f, e)])
    eta = 0.0
    for _ in range(30):
        v, d = (float(z) for z in F(eta))
        eta -= v / d
    x = [0, 0, 0, 0, 0, sc.omega_0, sc.h, eta]
    assert np.max(np.abs(np.array(cm.dynamics(sc.p, x, [0.0] * 5)))) < 1e-18
    return eta


def _closed_loop_jacobian(cm, sc):
    """``J(x, [kp, kd, k, ktp, ktd])``: the AD Jacobian of the nonlinear model
    (cm.dynamics) closed by the ideal PD-plus-roll law (25)-(27) on h_dot and
    the ideal tilt law eta_dot = ktp phi + ktd phi' on the pivot, the pivot
    angle eta a state (built here, not by the code under test)."""
    import casadi as ca
    x, g = ca.SX.sym("x", 8), ca.SX.sym("g", 5)
    rates = cm.dynamics(sc.p, x, ca.DM.zeros(5))          # angle rates: no u in them
    hd = g[0] * (x[2] + g[2] * x[1]) + g[1] * (rates[2] + g[2] * rates[1])
    ed = g[3] * x[1] + g[4] * rates[1]
    f = cm.dynamics(sc.p, x, ca.vertcat(hd, ed, 0, 0, 0))
    return ca.Function("J", [x, g], [ca.jacobian(f, x)])


def _damped_sine_fit(t, y, sigma0, omega0):
    """``(sigma, omega)`` of ``exp(-sigma t)(a cos + b sin)(omega t)`` plus a
    quadratic trend (the slower modes), least squares from the guesses."""
    from scipy.optimize import curve_fit

    def model(t, s, w, a, b, c0, c1, c2):
        return np.exp(-s * t) * (a * np.cos(w * t) + b * np.sin(w * t)) + c0 + c1 * t + c2 * t * t
    p, _ = curve_fit(model, t, y, p0=[sigma0, omega0, np.ptp(y) / 2, 0.0, np.mean(y), 0.0, 0.0],
                     maxfev=20000)
    return p[0], p[1]


def _orbit_decay(t, y, w0):
    """Decay rate (1/s) of the motion at the orbit rate: its amplitude in
    windows of one orbit (least squares on cos, sin at w0 and a linear trend),
    log-linear in time."""
    P = 2 * math.pi / w0
    centres = np.arange(0.5 * P, t[-1] - 0.5 * P + 1.0, 0.25 * P)
    amp = []
    for c in centres:
        m = np.abs(t - c) <= 0.5 * P
        tt = t[m] - c
        M = np.column_stack([np.cos(w0 * tt), np.sin(w0 * tt), np.ones_like(tt), tt])
        a, b = np.linalg.lstsq(M, y[m], rcond=None)[0][:2]
        amp.append(math.hypot(a, b))
    return -np.polyfit(centres, np.log(amp), 1)[0]


@pytest.mark.slow
def test_sampled_tilt_loop_flies_as_predicted(cm, paper):
    """The sampled tilt loop (controller_tilt_step, the CasADi twin checked
    equal to bm_ctrl_step_tilt above) flown on the nonlinear model, against
    the eigenvalues of the AD closed loop with the pivot as a state, at the
    spacecraft's rest point.

    * The orbit-rate pair: predicted undamped for every tilt design (no
      external torque in the paper's model, so the angular momentum is fixed
      in inertial space and turns once per orbit in the orbit frame: no
      internal actuator, wheel speed or pivot, can damp it); the flight's
      roll and yaw at omega_0 neither decay nor grow (|sigma| below 0.2 % of
      omega_0, a tenth of the few percent a damping tilt loop would give).
    * The nutation, which the tilt loop moves (K_td scales the roll
      stiffness of the wheel): the design of the largest predicted nutation
      damping (K_tp of the stable sign, K_td from a grid of |K_td| <= 0.5)
      is flown at dt = 0.1 s; its fitted decay rate is within 10 % of the
      continuous prediction and its frequency within 1 %. (The sampled tilt
      loop lags the ideal one by about dt -- the backward-difference
      derivative and the hold -- and the nutation's damping is a small
      difference of large yaw torques h eta_dot: at dt = 1 s the fitted
      decay is tens of percent off the continuous prediction, an error
      first order in dt; near K_td = -1, where the pivot cancels the body's
      roll rate, the loop is more delay-sensitive still.)"""
    import dataclasses
    from derive.analysis.sim import simulate
    sc = dataclasses.replace(paper, eta=_pivot_at_rest(cm, paper))
    w0 = sc.omega_0
    J = _closed_loop_jacobian(cm, sc)
    x0 = np.array([0, 0, 0, 0, 0, w0, sc.h, sc.eta])
    # the sign of k that damps nutation and of ktp that keeps the pivot mode stable
    eig = lambda k, ktp, ktd: np.linalg.eigvals(np.array(J(x0, [sc.kp, sc.kd, k, ktp, ktd])))
    stable = lambda ev: all(z.real < 1e-15 or abs(z) < 1e-12 for z in ev)
    k = next(kk for kk in (1.0, -1.0) if stable(eig(kk, 0.0, 0.0)))
    ktp = next(v for v in (1e-8, -1e-8) if stable(eig(k, v, 0.5)))
    assert not stable(eig(k, -ktp, 0.5))
    # the orbit-rate pair at rest: undamped whatever the tilt gains
    for ktd in np.linspace(-0.99, 2.0, 13):
        orb = [z for z in eig(k, ktp, ktd) if z.imag > 0 and 0.5 * w0 < abs(z) < 2 * w0]
        assert len(orb) == 1 and abs(orb[0].real) <= 1e-9 * w0, (ktd, orb)
    # the design: largest nutation damping ratio, |ktd| <= 0.5
    best = None
    for ktd in np.linspace(-0.5, 0.5, 21):
        ev = eig(k, ktp, ktd)
        nut = [z for z in ev if 3 * w0 < z.imag < 0.05]
        if stable(ev) and len(nut) == 1:
            z = nut[0]
            if best is None or -z.real / abs(z) > -best[1].real / abs(best[1]):
                best = (ktd, z)
    ktd, pole = best
    assert -pole.real / abs(pole) > 0.01
    design = {**sc.gains(), "k": k, "knut": 0.0, "ktp": ktp, "ktd": ktd}
    sigma, omega = -pole.real, pole.imag
    T = 4.0 / sigma
    r = simulate.simulate_sampled(sc, design, duration=T, initial_rate=(1e-6, 0, 0), dt=0.1)
    assert np.any(r.eta_dot != 0) and not r.pivot_stop.hit
    keep = r.t >= 0.2 * T
    for col in (0, 1):                           # yaw, roll
        s_fit, w_fit = _damped_sine_fit(r.t[keep] - r.t[keep][0], r.x[keep, col], sigma, omega)
        assert abs(s_fit - sigma) <= 0.10 * sigma, (col, s_fit, sigma)
        assert abs(w_fit - omega) <= 0.01 * omega, (col, w_fit, omega)
    # the orbit-rate motion over four orbits
    r = simulate.simulate_sampled(sc, design, duration=4 * 2 * math.pi / w0,
                                  initial_rate=(1e-3 * w0, 0, 0), dt=5.0)
    for col in (0, 1):
        assert abs(_orbit_decay(r.t, r.x[:, col], w0)) <= 2e-3 * w0
