"""The flight controller in C: the PD law on pitch with weighted
roll (25)-(27) with a pitch reference (32), plus the nutation control network
(37)-(38), discretised by Tustin, emitted through the templates.

Checked here:

* the symbolic Tustin map (derive.model.discretize) against python-control;
* the C step against the CasADi twin (1e-12, double; float tracks it);
* the discrete transfer functions of the C coefficients and of the C step
  against python-control's ``sample_system(..., 'tustin')`` of the
  continuous law (the network also prewarped);
* saturation with both signs, reset mid-run, bad samples, bad parameters;
* closed loop with the nonlinear C dynamics (RK4 at a sub-step of dt): with
  k = 0 the nutation persists (Fig. 6); with roll feedback of the damping
  sign it decays (Fig. 7) at the rate the nutation roots of (31) predict, and
  likewise the network with (41).
"""
import math

import control as ct
import numpy as np
import pytest
import scipy.signal
import sympy as sp

from support import cbuild as cb
from support.cbuild import (BM_ERR_NONFINITE, BM_ERR_NULL, BM_ERR_OVERFLOW, BM_ERR_PARAM,
                        BM_ERR_RANGE, BM_OK)

# Paper's values (Table I, Sec. III); the test's inputs, not the code's.
P_PAPER = [17581.0, 16533.0, 3529.0, 482.0, 7.2722e-5]
H_PAPER = 475.0
KP, KD = 20.0, 150.0
DT = 0.5
TAU_D = DT / 2  # the Tustin-filtered derivative is then a backward difference


def random_params(rng, prewarp=None):
    """A valid, varied parameter set (dict in the header's field names)."""
    dt = float(rng.choice([0.05, 0.1, 0.25, 0.5, 1.0]))
    tau1, tau2 = rng.uniform(0.5, 80.0, size=2)
    w = float(rng.uniform(0.001, 0.8) / dt) if prewarp is None else prewarp
    return dict(kp=rng.uniform(0.1, 50.0), kd=rng.uniform(1.0, 300.0),
                k=rng.uniform(-2.0, 2.0), knut=rng.uniform(-2e4, 2e4), tau1=tau1,
                tau2=tau2, tau_d=rng.uniform(0.0, 3.0) * dt, dt=dt,
                hdot_max=rng.uniform(0.05, 5.0), omega_pw=w if rng.random() < 0.5 else 0.0)


def as_vector(cm, d):
    return [float(d[n]) for n in cm.CTRL_PARAM_NAMES]


# ---------------------------------------------------------------------------
# Symbolic discretisation
# ---------------------------------------------------------------------------

def _sym_tf(section, dt_val, values):
    """python-control discrete TF from a discretize.Section at numbers."""
    b = [float(sp.sympify(x).subs(values)) for x in section.b]
    a = [float(sp.sympify(x).subs(values)) for x in section.a]
    return ct.tf(b, a, dt_val)


@pytest.mark.slow
@pytest.mark.parametrize("prewarp", [False, True])
def test_tustin_matches_python_control(prewarp):
    from derive.model import discretize
    s, T, w = sp.symbols("s T omega", positive=True)
    a1, a2, b0, b1, b2 = sp.symbols("a1 a2 b0 b1 b2", real=True)
    num, den = b2 * s**2 + b1 * s + b0, a2 * s**2 + a1 * s + 1
    c = discretize.tustin_constant(T, w if prewarp else None)
    sec = discretize.tustin(num, den, s, c)
    rng = np.random.default_rng(4)
    for _ in range(5):
        vals = dict(zip((a1, a2, b0, b1, b2), rng.uniform(0.1, 5.0, size=5)))
        Tv, wv = float(rng.uniform(0.05, 1.0)), float(rng.uniform(0.1, 2.0))
        vals.update({T: Tv, w: wv})
        cont = ct.tf([vals[b2], vals[b1], vals[b0]], [vals[a2], vals[a1], 1.0])
        ref = ct.sample_system(cont, Tv, "tustin", prewarp_frequency=wv if prewarp else None)
        mine = _sym_tf(sec, Tv, vals)
        zs = np.exp(1j * np.array([0.01, 0.3, 1.0, 2.5]) * Tv)
        np.testing.assert_allclose([mine(z) for z in zs], [ref(z) for z in zs], rtol=1e-11)


def test_prewarped_response_exact_at_prewarp_frequency():
    from derive.model import discretize
    s, T, w, tau = sp.symbols("s T omega tau", positive=True)
    sec = discretize.tustin(s, (1 + tau * s)**2, s, discretize.tustin_constant(T, w))
    vals = {T: 0.5, w: 0.9, tau: 1.3}
    z = sp.exp(sp.I * vals[w] * vals[T])
    hd = complex(sec.transfer_function(sp.Symbol("z")).subs(vals).subs(sp.Symbol("z"), z).evalf())
    hc = complex((s / (1 + tau * s)**2).subs(vals).subs(s, sp.I * vals[w]).evalf())
    assert abs(hd - hc) < 1e-12 * abs(hc)


def test_df2t_realises_the_difference_equation():
    from derive.model import discretize
    b = sp.symbols("b0:3")
    a = (sp.Integer(1),) + sp.symbols("a1:3")
    w = sp.symbols("w1:3")
    x = sp.Symbol("x")
    y, nxt = discretize.df2t(discretize.Section(tuple(b), a), x, w)
    f = sp.lambdify((b, a[1:], w, x), (y, nxt))
    rng = np.random.default_rng(7)
    bv, av = rng.normal(size=3), [0.3, -0.2]
    u = rng.normal(size=40)
    mem, out = [0.0, 0.0], []
    for v in u:
        yv, mem = f(bv, av, mem, v)
        out.append(yv)
    np.testing.assert_allclose(out, scipy.signal.lfilter(bv, [1.0, *av], u), rtol=1e-12,
                               atol=1e-14)


def test_sections_are_the_papers_laws():
    """At tau_d = 0 the PD section is (27); the network is (37) as the
    closed-loop derivation uses it; the error is (25) with the reference (32)."""
    from derive.model import closed_loop
    from derive.emit import controller
    from derive.model.symbols import k, phi, theta, theta_ref
    c_pd, g_nut = controller.continuous_law()
    assert sp.simplify(c_pd.subs(controller.tau_d, 0) - closed_loop.pd_law()) == 0
    num, den = closed_loop.nutation_network()
    assert sp.simplify(g_nut - num / den) == 0
    assert sp.expand(controller.error() - (theta - theta_ref + k * phi)) == 0


def test_network_b1_vanishes_and_coefficients_are_factored():
    from derive.emit import controller
    law = controller.discrete_law()
    names = [n for n, _ in law.coefficients]
    assert "nut_b1" not in names and sp.simplify(law.nut.b[1]) == 0
    # denominators normalised: a0 = 1 for both sections
    assert law.pd.a[0] == 1 and law.nut.a[0] == 1


# ---------------------------------------------------------------------------
# C against the CasADi twin
# ---------------------------------------------------------------------------

def test_header_struct_matches_the_issue(clib):
    fixed = ["kp", "kd", "k", "knut", "tau1", "tau2", "tau_d", "dt", "hdot_max"]
    assert clib.param_names[:len(fixed)] == fixed


def test_casadi_twin_names(cm, clib):
    """The C structures are those of the tilt law's CasADi twin; the zero-tilt
    law's names are their first part (the tilt loop's fields are appended)."""
    assert list(cm.CTRL_TILT_PARAM_NAMES) == clib.param_names
    assert len(cm.CTRL_TILT_COEF_NAMES) == clib.ncoef
    assert len(cm.CTRL_TILT_MEM_NAMES) == clib.nmem
    for base, tilt in ((cm.CTRL_PARAM_NAMES, cm.CTRL_TILT_PARAM_NAMES),
                       (cm.CTRL_COEF_NAMES, cm.CTRL_TILT_COEF_NAMES),
                       (cm.CTRL_MEM_NAMES, cm.CTRL_TILT_MEM_NAMES)):
        assert list(tilt[:len(base)]) == list(base)


def _scale(v):
    return np.maximum(1.0, np.abs(np.asarray(v, dtype=float)))


def test_c_coefficients_equal_casadi(clib, cm):
    rng = np.random.default_rng(11)
    for _ in range(40):
        d = random_params(rng)
        rc, st = clib.init(clib.params(**d))
        assert rc == BM_OK, d
        ref = np.array(cm.controller_coefficients(as_vector(cm, d))).ravel()
        got = np.array(st.coef[:len(cm.CTRL_COEF_NAMES)])
        assert np.all(np.abs(got - ref) <= 1e-12 * _scale(ref)), (d, got, ref)


@pytest.mark.parametrize("seed", range(6))
def test_c_step_equals_casadi_over_random_sequences(clib, cm, seed):
    rng = np.random.default_rng(100 + seed)
    d = random_params(rng)
    if seed == 0:
        d.update(knut=0.0)          # network off
    if seed == 1:
        d.update(k=0.0)             # roll weight off
    prm = clib.params(**d)
    rc, st = clib.init(prm)
    assert rc == BM_OK
    coef = np.array(st.coef[:len(cm.CTRL_COEF_NAMES)])
    mem = np.zeros(len(cm.CTRL_MEM_NAMES))
    n = 400
    # the error scale makes a fair share of samples saturate, both signs
    sc = 2.0 * d["hdot_max"] / max(abs(d["kp"]) + abs(d["kd"]) / d["dt"], 1e-9)
    th = np.cumsum(rng.normal(size=n)) * sc * 0.3
    ph = rng.normal(size=n) * sc
    ref = np.repeat(rng.normal(size=n // 50) * sc, 50)
    sat = 0
    for i in range(n):
        rc, u = clib.step(prm, st, th[i], ph[i], ref[i])
        assert rc == BM_OK
        u_ref, mem = cm.controller_step(coef, mem, th[i], ph[i], ref[i], d["hdot_max"])
        u_ref, mem = float(u_ref), np.array(mem).ravel()
        assert abs(u - u_ref) <= 1e-12 * max(1.0, abs(u_ref)), (i, u, u_ref)
        assert np.all(np.abs(np.array(st.mem[:len(cm.CTRL_MEM_NAMES)]) - mem) <= 1e-12 * _scale(mem)), i
        sat += abs(u) == d["hdot_max"]
    assert 0 < sat < n, "the sequence should exercise the limiter and the linear range"


def test_float_build_tracks_double(clibs, cm):
    lf = clibs["float"]
    rng = np.random.default_rng(5)
    d = dict(kp=KP, kd=KD, k=1.0, knut=1e3, tau1=36.0, tau2=30.0, tau_d=TAU_D, dt=DT,
             hdot_max=1e3, omega_pw=0.0278)
    prm = lf.params(**d)
    rc, st = lf.init(prm)
    assert rc == BM_OK
    coef = np.array(cm.controller_coefficients(as_vector(cm, d))).ravel()
    np.testing.assert_allclose(st.coef[:len(coef)], coef, rtol=2e-6, atol=1e-7)
    mem = np.zeros(len(cm.CTRL_MEM_NAMES))
    th = 1e-3 * np.sin(0.0278 * DT * np.arange(600)) + 1e-4 * rng.normal(size=600)
    ph = 3e-3 * np.cos(0.0278 * DT * np.arange(600))
    got, want = [], []
    for a, b in zip(th, ph):
        rc, u = lf.step(prm, st, a, b)
        assert rc == BM_OK
        u_ref, mem = cm.controller_step(coef, mem, a, b, 0.0, d["hdot_max"])
        got.append(u)
        want.append(float(u_ref))
    want = np.array(want)
    assert np.max(np.abs(np.array(got) - want)) <= 1e-4 * np.max(np.abs(want))


# ---------------------------------------------------------------------------
# Against python-control's sampling of the continuous law
# ---------------------------------------------------------------------------

def _continuous(d):
    s = ct.tf("s")
    c_pd = d["kp"] + d["kd"] * s / (1 + d["tau_d"] * s)
    g_nut = d["knut"] * s / ((1 + d["tau1"] * s) * (1 + d["tau2"] * s))
    return c_pd, g_nut


def _sampled(d):
    c_pd, g_nut = _continuous(d)
    pd = ct.sample_system(c_pd, d["dt"], "tustin")
    w = d["omega_pw"] if d["omega_pw"] > 0 else None
    nut = ct.sample_system(g_nut, d["dt"], "tustin", prewarp_frequency=w)
    return pd, nut


def _c_sections(clib, st):
    c = dict(zip(header_coef_names(), st.coef[:]))
    pd = ct.tf([c["pd_b0"], c["pd_b1"]], [1.0, c["pd_a1"]], True)
    nut = ct.tf([c["nut_b0"], 0.0, c["nut_b2"]], [1.0, c["nut_a1"], c["nut_a2"]], True)
    return c["k"], pd, nut


def header_coef_names():
    import re
    m = re.search(r"bm_real coef\[BM_CTRL_NCOEF\]; /\* (.*?) \*/", cb.header_text())
    return [n.strip() for n in m.group(1).split(",")]


@pytest.mark.parametrize("seed", range(8))
def test_c_transfer_functions_equal_sample_system(clib, seed):
    rng = np.random.default_rng(300 + seed)
    d = random_params(rng)
    if seed % 2:
        d["omega_pw"] = float(rng.uniform(0.01, 2.5) / d["dt"])
    rc, st = clib.init(clib.params(**d))
    assert rc == BM_OK
    k, pd_c, nut_c = _c_sections(clib, st)
    pd_ref, nut_ref = _sampled(d)
    assert k == d["k"]
    w = np.array([1e-3, 0.03, 0.3, 1.0, 2.0, 3.0]) / d["dt"]
    z = np.exp(1j * w * d["dt"])
    for mine, ref in ((pd_c, pd_ref), (nut_c, nut_ref)):
        a = np.array([complex(mine(zz)) for zz in z])
        b = np.array([complex(ref(zz)) for zz in z])
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12 * np.max(np.abs(b)))


@pytest.mark.parametrize("prewarp", [False, True])
def test_c_step_is_the_sampled_law_in_time(clib, prewarp):
    """Drive the C step (limits out of reach) and python-control's Tustin
    sampling of the continuous law with the same sequences."""
    rng = np.random.default_rng(21)
    wn = 0.0278
    d = dict(kp=KP, kd=KD, k=-0.7, knut=3e3, tau1=1 / wn, tau2=20.0, tau_d=TAU_D, dt=DT,
             hdot_max=1e4, omega_pw=wn if prewarp else 0.0)
    prm = clib.params(**d)
    rc, st = clib.init(prm)
    assert rc == BM_OK
    n = 500
    th, ph, rf = rng.normal(size=(3, n)) * 1e-3
    _, u = clib.run(prm, st, th, ph, rf)
    pd, nut = _sampled(d)
    e = th - rf + d["k"] * ph
    _, y_pd = ct.forced_response(pd, U=e)
    _, y_nut = ct.forced_response(nut, U=ph)
    ref = y_pd + y_nut
    assert np.max(np.abs(np.array(u) - ref)) <= 1e-10 * np.max(np.abs(ref))


# ---------------------------------------------------------------------------
# Limiter, reset, bad samples, bad parameters
# ---------------------------------------------------------------------------

def paper_params(**over):
    d = dict(kp=KP, kd=KD, k=1.0, knut=0.0, tau1=0.0, tau2=0.0, tau_d=TAU_D, dt=DT,
             hdot_max=0.5, omega_pw=0.0)
    d.update(over)
    return d


def test_saturation_both_signs_and_linear_memory(clib, cm):
    d = paper_params(knut=2e3, tau1=36.0, tau2=36.0)
    prm = clib.params(**d)
    rc, st = clib.init(prm)
    coef = np.array(st.coef[:len(cm.CTRL_COEF_NAMES)])
    t = np.arange(400)
    th = 0.05 * np.sin(2 * np.pi * t / 120.0)     # drives +-hdot_max in turn
    ph = 0.01 * np.cos(2 * np.pi * t / 90.0)
    codes, u = clib.run(prm, st, th, ph)
    assert set(codes) == {BM_OK}
    u = np.array(u)
    assert np.sum(u == d["hdot_max"]) > 10 and np.sum(u == -d["hdot_max"]) > 10
    assert np.all(np.abs(u) <= d["hdot_max"])
    # the sections run linearly underneath: the output is the clipped linear law
    mem, lin = np.zeros(len(cm.CTRL_MEM_NAMES)), []
    for a, b in zip(th, ph):
        v, mem = cm.controller_step(coef, mem, a, b, 0.0, 1e300)
        lin.append(float(v))
    lin = np.array(lin)
    inside = np.abs(lin) < d["hdot_max"]
    assert inside.sum() > 20 and (~inside).sum() > 20
    np.testing.assert_allclose(u, np.clip(lin, -d["hdot_max"], d["hdot_max"]), rtol=1e-12,
                               atol=1e-15)


def test_reset_mid_run(clib):
    d = paper_params(knut=1e3, tau1=36.0, tau2=30.0)
    prm = clib.params(**d)
    rng = np.random.default_rng(3)
    th, ph = rng.normal(size=(2, 200)) * 2e-3
    rc, st = clib.init(prm)
    coef = st.coef[:]
    _, first = clib.run(prm, st, th[:80], ph[:80])
    assert any(m != 0.0 for m in st.mem[:]) and st.hdot_last != 0.0
    assert clib.lib.bm_ctrl_reset(st) == BM_OK
    assert all(m == 0.0 for m in st.mem[:]) and st.hdot_last == 0.0
    assert st.coef[:] == coef
    _, after = clib.run(prm, st, th[80:], ph[80:])
    rc, fresh = clib.init(prm)
    _, ref = clib.run(prm, fresh, th[80:], ph[80:])
    assert after == ref                      # bit for bit: reset == fresh init
    assert clib.lib.bm_ctrl_reset(None) == BM_ERR_NULL


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("where", [0, 1, 2])
def test_nonfinite_measurement_holds_and_keeps_memory(clib, bad, where):
    d = paper_params(knut=1e3, tau1=36.0, tau2=30.0, hdot_max=10.0)
    prm = clib.params(**d)
    rng = np.random.default_rng(9)
    th, ph, rf = rng.normal(size=(3, 60)) * 1e-3
    rc, st = clib.init(prm)
    _, u1 = clib.run(prm, st, th[:30], ph[:30], rf[:30])
    before = bytes(st)
    args = [th[30], ph[30], rf[30]]
    args[where] = bad
    rc, held = clib.step(prm, st, *args)
    assert rc == BM_ERR_NONFINITE
    assert held == u1[-1] and math.isfinite(held)
    assert bytes(st) == before
    _, u2 = clib.run(prm, st, th[31:], ph[31:], rf[31:])
    rc, ref_st = clib.init(prm)
    _, ref = clib.run(prm, ref_st, np.r_[th[:30], th[31:]], np.r_[ph[:30], ph[31:]],
                     np.r_[rf[:30], rf[31:]])
    assert u1 + u2 == ref                    # as if the bad sample had not come
    # right after init there is nothing to hold: zero
    rc, st2 = clib.init(prm)
    rc, held = clib.step(prm, st2, math.nan, 0.0)
    assert rc == BM_ERR_NONFINITE and held == 0.0


@pytest.mark.parametrize("theta,phi", [(1e307, 1e307), (1e300, 0.0), (0.0, 1e300),
                                       (0.0, -3.2), (3.15, 0.0)])
def test_out_of_range_sample_holds(clib, theta, phi):
    """A finite but absurd sample (|angle| > BM_MEAS_MAX = pi) is held like a
    NaN one: the command repeats and the filter memory is byte-identical, so
    it cannot poison the memory (phi = 1e300 used to, for hours)."""
    d = paper_params(hdot_max=10.0, knut=1e3, tau1=36.0, tau2=36.0)
    prm = clib.params(**d)
    rc, st = clib.init(prm)
    rc, u = clib.step(prm, st, 1e-3, 0.0)
    before = bytes(st)
    rc, held = clib.step(prm, st, theta, phi)
    assert rc == BM_ERR_RANGE and held == u and bytes(st) == before


INVALID = [("dt", 0.0, BM_ERR_PARAM), ("dt", -0.5, BM_ERR_PARAM),
           ("tau1", -1.0, BM_ERR_PARAM), ("tau2", -1e-9, BM_ERR_PARAM),
           ("tau_d", -0.1, BM_ERR_PARAM), ("hdot_max", 0.0, BM_ERR_PARAM),
           ("hdot_max", -1.0, BM_ERR_PARAM), ("omega_pw", -0.1, BM_ERR_PARAM),
           ("omega_pw", 6.0 / DT, BM_ERR_PARAM), ("dt", 1e-5, BM_ERR_PARAM),
           ("dt", 2e4, BM_ERR_PARAM), ("kp", 2e6, BM_ERR_PARAM), ("kd", -2e8, BM_ERR_PARAM),
           ("k", 1e5, BM_ERR_PARAM), ("knut", 1e11, BM_ERR_PARAM),
           ("tau1", 1e-7, BM_ERR_PARAM), ("tau2", 2e6, BM_ERR_PARAM),
           ("tau_d", 1e-9, BM_ERR_PARAM), ("hdot_max", 2e4, BM_ERR_PARAM)]


@pytest.mark.parametrize("field,value,code", INVALID)
def test_invalid_parameters(clib, field, value, code):
    prm = clib.params(**paper_params(**{field: value}))
    assert clib.lib.bm_ctrl_validate(prm) == code
    st = clib.State()
    st.hdot_last = 3.0
    st.coef[1] = 7.0
    assert clib.lib.bm_ctrl_init(prm, st) == code
    assert all(v == 0.0 for v in st.coef[:] + st.mem[:]) and st.hdot_last == 0.0
    # the step checks the limit it reads (hdot_max); the other parameters are
    # init's to validate, and after a refused init the step commands 0
    rc, u = clib.step(prm, st, 0.01, 0.01)
    assert rc == (code if field == "hdot_max" else BM_OK) and u == 0.0


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nonfinite_parameters(clib, bad):
    for name in clib.param_names:
        prm = clib.params(**paper_params(**{name: bad}))
        assert clib.lib.bm_ctrl_validate(prm) == BM_ERR_NONFINITE, name
        rc, _ = clib.init(prm)
        assert rc == BM_ERR_NONFINITE, name


@pytest.mark.parametrize("over", [dict(knut=5.0, tau1=0.0, tau2=0.0),
                                  dict(knut=5.0, tau1=36.0, tau2=0.0),
                                  dict(knut=-5.0, tau1=0.0, tau2=36.0),
                                  dict(kd=150.0, tau_d=0.0)])
def test_unsettling_sections_rejected(clib, over):
    """A network (knut != 0) with a zero time constant, or a derivative
    (kd != 0) with tau_d = 0, has its Tustin pole at z = -1: it never settles
    (a held roll step gives a constant or alternating command). Rejected with
    BM_ERR_PARAM, the same rule the config applies."""
    prm = clib.params(**paper_params(**over))
    rc, st = clib.init(prm)
    assert rc == BM_ERR_PARAM and all(v == 0.0 for v in st.coef[:])


def test_unsettling_network_would_never_settle(clib):
    """Why the rule exists: Tustin maps the network's pole at s = -1/tau to
    z = (2 tau/dt - 1)/(2 tau/dt + 1), which tends to -1 (a mode that never
    decays) as tau -> 0 (computed here independently of the C by
    python-control); with time constants of a sample period the C network
    settles (a held roll step's command decays to zero)."""
    for tau in (1e-3, 1e-6, 1e-9):
        g = ct.sample_system(ct.tf([5.0, 0.0], [tau, 1.0]), DT, "tustin")
        pole = complex(np.asarray(ct.poles(g))[0])
        a = 2 * tau / DT
        assert abs(pole + 1.0) == pytest.approx(2 * a / (1 + a), rel=1e-6)
    prm = clib.params(**paper_params(knut=5.0, tau1=DT, tau2=DT, k=0.0))
    rc, st = clib.init(prm)
    assert rc == BM_OK
    _, u = clib.run(prm, st, np.zeros(400), np.full(400, 1e-3), np.zeros(400))
    assert abs(u[0]) > 1e-3 and abs(u[-1]) < 1e-9 * abs(u[0])


def test_edge_parameters_accepted(clib):
    # zero time constants where their section is off: all finite
    prm = clib.params(**paper_params(knut=0.0, tau1=0.0, tau2=0.0, kd=0.0, tau_d=0.0))
    rc, st = clib.init(prm)
    assert rc == BM_OK and all(math.isfinite(v) for v in st.coef[:])
    # a sample period so short its coefficients would overflow: out of range
    rc, st = clib.init(clib.params(**paper_params(dt=1e-310)))
    assert rc == BM_ERR_PARAM and all(v == 0.0 for v in st.coef[:])


def test_null_pointers(clib):
    import ctypes
    prm = clib.params(**paper_params())
    rc, st = clib.init(prm)
    rc, u = clib.step(prm, st, 0.01, 0.0)
    assert rc == BM_OK and u != 0.0
    assert clib.lib.bm_ctrl_validate(None) == BM_ERR_NULL
    assert clib.lib.bm_ctrl_init(prm, None) == BM_ERR_NULL
    out = clib.real(5.0)
    assert clib.lib.bm_ctrl_step(None, st, 0.0, 0.0, 0.0, ctypes.byref(out)) == BM_ERR_NULL
    assert out.value == u                  # held
    assert clib.lib.bm_ctrl_step(prm, None, 0.0, 0.0, 0.0, ctypes.byref(out)) == BM_ERR_NULL
    assert out.value == 0.0
    before = bytes(st)
    assert clib.lib.bm_ctrl_step(prm, st, 0.0, 0.0, 0.0, None) == BM_ERR_NULL
    assert bytes(st) == before
    # init with no parameters refuses and clears the state (a step then commands 0)
    assert clib.lib.bm_ctrl_init(None, st) == BM_ERR_NULL
    assert all(v == 0.0 for v in st.coef[:] + st.mem[:]) and st.hdot_last == 0.0


def test_header_documents_conventions():
    text = cb.header_text()
    for phrase in ("-hdot_cmd about pitch", "zero-order hold", "last good command",
                   "every dt seconds", "+-hdot_max", "prewarp"):
        assert phrase in text, phrase


# ---------------------------------------------------------------------------
# Closed loop with the nonlinear C dynamics (Figs. 6 and 7)
# ---------------------------------------------------------------------------

T_END = 6000.0      # about 27 nutation periods
SUBSTEPS = 5        # RK4 at dt / 5 = 0.1 s
WX0 = 1e-4          # initial yaw body rate [rad/s] (spec: a fair start)


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    d = tmp_path_factory.mktemp("ctrl_sim")
    exe = cb.build_program(d, "ctrl_sim", [cb.TESTS / "ctrl_sim.c", cb.EXAMPLES / "spacecraft_sim.c"],
                           extra=[f"-I{cb.EXAMPLES}"], functions="objects")

    def run(k=0.0, knut=0.0, tau1=0.0, tau2=0.0, omega_pw=0.0, theta0=0.0, t_end=T_END,
            hdot_max=1e3, wx0=WX0):
        args = [*P_PAPER, H_PAPER, KP, KD, k, knut, tau1, tau2, TAU_D, DT, hdot_max,
                omega_pw, t_end, SUBSTEPS, wx0, theta0]
        out = cb.run([exe, *(repr(float(a)) for a in args)]).stdout
        return np.array(out.split(), dtype=float).reshape(-1, 6)
    return run


def _upper_roots(coeffs):
    r = np.roots(np.asarray(coeffs, dtype=float).ravel())
    return r[r.imag > 0]


@pytest.fixture(scope="module")
def omega_nut(cm):
    """Open-loop nutation frequency: the largest root of Gamma (22)."""
    gamma = np.array(cm.transfer_polynomials(P_PAPER, H_PAPER)[3]).ravel()
    return float(max(np.roots(gamma).imag))


def _nutation_root(coeffs, w):
    up = _upper_roots(coeffs)
    return up[np.argmin(np.abs(up.imag - w))]


def root_31(cm, k, w):
    return _nutation_root(cm.charpoly_pd(P_PAPER, H_PAPER, 0.0, KP, KD, k), w)


def root_41(cm, knut, tau1, tau2, w):
    return _nutation_root(cm.charpoly_nutation(P_PAPER, H_PAPER, 0.0, KP, KD, knut, tau1,
                                               tau2), w)


def envelope_rate(data, w, skip=2):
    """Decay rate of the roll nutation: in each nutation period fit
    ``phi = c0 + c1 t + A cos(w t) + B sin(w t)``, then fit the log of the
    amplitudes ``hypot(A, B)`` against time (slope, 1/s). Also returns the
    amplitudes."""
    t, roll = data[:, 0], data[:, 2]
    period = 2 * np.pi / w
    n = int((t[-1] - t[0]) // period)
    tc, amp = [], []
    for i in range(skip, n):
        m = (t >= i * period) & (t < (i + 1) * period)
        tt = t[m]
        c = tt.mean()
        A = np.c_[np.ones_like(tt), tt - c, np.cos(w * tt), np.sin(w * tt)]
        sol = np.linalg.lstsq(A, roll[m], rcond=None)[0]
        tc.append(c)
        amp.append(math.hypot(sol[2], sol[3]))
    slope = np.polyfit(tc, np.log(amp), 1)[0]
    return float(slope), np.array(amp)


def damping_sign(f):
    """+1 or -1: the sign of the gain whose nutation root has Re < 0 (exactly
    one of the two must)."""
    re = {sg: f(sg).real for sg in (1.0, -1.0)}
    good = [sg for sg, r in re.items() if r < 0]
    assert len(good) == 1, re
    return good[0]


@pytest.mark.slow
def test_pitch_offset_is_removed_sign_convention(sim):
    """The body receives -hdot_cmd about pitch: with kp, kd > 0 a pitch offset
    is driven to zero (a wrong sign would drive it away)."""
    data = sim(theta0=0.02, t_end=600.0, wx0=0.0)
    theta = data[:, 3]
    assert abs(theta[0] - 0.02) < 1e-12
    assert np.max(np.abs(theta[-200:])) < 0.02 * 0.02


@pytest.mark.slow
def test_fig6_nutation_persists_without_roll_feedback(sim, cm, omega_nut):
    r0 = root_31(cm, 0.0, omega_nut)
    rate, amp = envelope_rate(sim(k=0.0), r0.imag)
    k_damp = damping_sign(lambda sg: root_31(cm, sg, omega_nut))
    r1 = root_31(cm, k_damp, omega_nut)
    assert amp[-1] / amp[0] > 0.95
    assert abs(rate) < 0.02 * abs(r1.real)


@pytest.mark.slow
@pytest.mark.parametrize("which", ["damping", "opposite"])
def test_fig7_roll_feedback_decay_rate_matches_31(sim, cm, omega_nut, which):
    """Roll weight |k| = 1 with the sign computed from (31): the damping sign
    decays at Re of the nutation root of (31), the opposite sign grows at it;
    within 10 % at dt = 0.5 s (tau_d = dt/2)."""
    k_damp = damping_sign(lambda sg: root_31(cm, sg, omega_nut))
    k = k_damp if which == "damping" else -k_damp
    r = root_31(cm, k, omega_nut)
    rate, amp = envelope_rate(sim(k=k), r.imag)
    assert (rate < 0) == (which == "damping")
    assert abs(rate - r.real) <= 0.10 * abs(r.real), (rate, r.real)
    if which == "damping":
        assert amp[-1] / amp[0] < 0.2


@pytest.mark.slow
@pytest.mark.parametrize("prewarp", [False, True])
def test_network_decay_rate_matches_41(sim, cm, omega_nut, prewarp):
    """Nutation network (37)-(38), k = 0, tau1 = tau2 = 1/omega_nut, K_nut of
    the damping sign (computed from (41)), |K_nut| = 1e3: the roll envelope
    decays at Re of the nutation root of (41), within 10 %."""
    tau = 1.0 / omega_nut
    sg = damping_sign(lambda s: root_41(cm, s * 1e3, tau, tau, omega_nut))
    knut = sg * 1e3
    r = root_41(cm, knut, tau, tau, omega_nut)
    data = sim(knut=knut, tau1=tau, tau2=tau, omega_pw=omega_nut if prewarp else 0.0)
    rate, amp = envelope_rate(data, r.imag)
    assert rate < 0
    assert abs(rate - r.real) <= 0.10 * abs(r.real), (rate, r.real)


@pytest.mark.slow
def test_closed_loop_with_saturation_stays_bounded(sim, cm, omega_nut):
    """A limit the transient hits (both signs) does not upset the loop: the
    error theta + k phi of (25) is driven to zero (pitch follows -k phi: the
    wheel cannot point roll, which keeps its offset)."""
    k = damping_sign(lambda sg: root_31(cm, sg, omega_nut))
    data = sim(k=k, theta0=0.05, t_end=3000.0, hdot_max=0.2)
    u = data[:, 4]
    assert np.sum(u == 0.2) > 10 and np.sum(u == -0.2) > 10
    err = data[:, 3] + k * data[:, 2]
    assert np.max(np.abs(err[-400:])) < 5e-4


def _edge_parameter_sets():
    """Parameters at the edges of the controller's rules: denormal and tiny
    prewarp frequencies (double's and float's subnormals, the smallest
    normals), the shortest and longest sample periods, omega_pw dt just
    below and above the prewarp limit, the extreme gains and time constants."""
    from derive.model.validity import constant
    pw_max = constant("BM_CTRL_PREWARP_MAX").value
    dts = (constant("BM_DT_MIN").value, 1e-3, DT, constant("BM_DT_MAX").value)
    tiny = (5e-324, 1e-310, 2.2250738585072014e-308, 1e-300, 1.4e-45, 1e-40,
            1.1754944e-38, 1e-30, 1e-20, 1e-12, 1e-9, 1e-6)
    out = []
    for dt in dts:
        for w in tiny:
            out.append(paper_params(dt=dt, tau_d=dt / 2, omega_pw=w, knut=1e3, tau1=36.0,
                                    tau2=36.0))
        for x in (pw_max * (1 - 1e-15), pw_max * (1 - 1e-7), pw_max * (1 - 1e-3), pw_max):
            out.append(paper_params(dt=dt, tau_d=dt / 2, omega_pw=x / dt, knut=1e3,
                                    tau1=36.0, tau2=36.0))
        for tau in (1e-6, 1e6):
            out.append(paper_params(dt=dt, tau_d=tau, omega_pw=1e-300, knut=-1e10, tau1=tau,
                                    tau2=tau, kp=1e6, kd=1e8, k=1e4, hdot_max=1e4))
    return out


@pytest.mark.parametrize("precision", ["double", "float"])
def test_validate_agrees_with_init(clibs, precision):
    """One rule for the parameters: ``bm_ctrl_validate(p) == BM_OK`` exactly
    when ``bm_ctrl_init(p) == BM_OK``, at every edge of the rules (a
    denormal omega_pw used to pass validation and then make init fail with
    BM_ERR_OVERFLOW), in both precisions."""
    lib = clibs[precision]
    bad = []
    for d in _edge_parameter_sets():
        prm = lib.params(**d)
        v = lib.lib.bm_ctrl_validate(prm)
        rc, _ = lib.init(prm)
        if (v == BM_OK) != (rc == BM_OK):
            bad.append(f"dt = {d['dt']!r}, omega_pw = {d['omega_pw']!r}: validate {v}, init {rc}")
    assert not bad, "\n".join(bad)


def _corner_parameter_sets():
    """Every corner of the controller's ranges (the validity table's
    constants): each gain at its negative and positive limit, each time
    constant at its smallest and largest nonzero value, dt at both ends,
    omega_pw 0, at the smallest and just below the largest omega_pw dt."""
    import itertools
    from derive.model.validity import constant
    c = lambda n: constant(n).value
    taus = (c("BM_TAU_MIN"), c("BM_TAU_MAX"))
    for kp, kd, kn, tau1, tau2, tau_d, dt, x, ktd in itertools.product(
            (-c("BM_KP_MAX"), c("BM_KP_MAX")), (-c("BM_KD_MAX"), c("BM_KD_MAX")),
            (-c("BM_KNUT_MAX"), c("BM_KNUT_MAX")), taus, taus, taus,
            (c("BM_DT_MIN"), c("BM_DT_MAX")),
            (0.0, c("BM_CTRL_PREWARP_MIN"), c("BM_CTRL_PREWARP_MAX") * (1 - 1e-7)),
            (-c("BM_KTD_MAX"), c("BM_KTD_MAX"))):
        yield dict(kp=kp, kd=kd, k=c("BM_K_MAX"), knut=kn, tau1=tau1, tau2=tau2, tau_d=tau_d,
                   dt=dt, hdot_max=c("BM_TORQUE_MAX"), omega_pw=x / dt, ktp=c("BM_KTP_MAX"),
                   ktd=ktd, etadot_max=c("BM_ETADOT_MAX_MAX"))


@pytest.mark.parametrize("precision", ["double", "float"])
def test_coefficient_and_memory_bounds_reject_nothing_valid(clibs, precision):
    """The bounds init and the step check (beyond the paper) reject no valid
    parameter set: at every corner of the ranges init succeeds, its
    coefficients stay within BM_CTRL_COEF_A_MAX (denominators) and
    BM_CTRL_COEF_B_MAX (the rest), and steps driven by the largest samples
    (constant, then alternating at the Nyquist rate) all succeed."""
    from derive.emit import controller
    from derive.model.validity import constant
    lib = clibs[precision]
    bounds = [constant(str(b)).value for b in
              controller.coefficient_bounds(lib_coef_names(lib))]
    meas = constant("BM_MEAS_MAX").value * (1 - 1e-6)
    bad, worst = [], 0.0
    for d in _corner_parameter_sets():
        prm = lib.params(**d)
        assert lib.lib.bm_ctrl_validate(prm) == BM_OK, d
        rc, st = lib.init(prm)
        coef = list(st.coef)
        if rc != BM_OK or any(abs(a) > b for a, b in zip(coef, bounds)):
            bad.append(f"{d}: init {rc}")
            continue
        worst = max([worst] + [abs(a) / b for a, b in zip(coef, bounds)])
        for n in range(40):
            s = meas if n < 20 else meas * (-1) ** n
            rc, _, _ = lib.step_tilt(prm, st, s, s, -s)
            if rc != BM_OK:
                bad.append(f"{d}: step {n}: {rc}")
                break
    assert not bad, "\n".join(bad[:5])
    assert 0.0 < worst <= 1.0


def lib_coef_names(lib):
    """The coefficient names in storage order (the emitted law's)."""
    from derive.emit import controller
    spec = controller.tilt_spec()
    names = [n for n, _ in spec.coefficients]
    assert len(names) == len(lib.State().coef)
    return names


def test_init_bounds_tans_argument_where_it_uses_it():
    """Init computes omega_pw dt once, bounds that very value to
    [BM_CTRL_PREWARP_MIN, BM_CTRL_PREWARP_MAX) and bounds tan of its half
    from below before dividing by it (bounds a static analyser reads; the
    product validate checks is not related to a recomputed one)."""
    import re
    src = (cb.GEN_C / "bm_controller.c").read_text()
    init = src[src.index("int bm_ctrl_init("):src.index("int bm_ctrl_reset(")]
    m = re.search(r"BM_TAN\(\(\(BM_R\(1\.0\)/BM_R\(2\.0\)\)\)\*(\w+)\)", init)
    assert m, "tan's argument is not a named local"
    arg = m.group(1)
    guard = re.search(r"if \(!\(\(" + arg + r" >= BM_CTRL_PREWARP_MIN\) && \(" + arg
                      + r" < BM_CTRL_PREWARP_MAX\)\)\)", init)
    assert guard and guard.start() < m.start()
    tm = re.search(r"const bm_real (\w+) = BM_TAN\(", init)
    div = re.search(r"c_nut = omega_pw/" + tm.group(1) + ";", init)
    assert div and re.search(r"if \(!\(" + tm.group(1) + r" >= ", init[tm.end():div.start()])
