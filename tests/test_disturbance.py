"""The closed-loop responses to the external torques: ``disturbance_polynomials``
(and ``_full``), :mod:`derive.model.disturbance` and
:mod:`derive.analysis.loops.pointing_tf`, against closed loops built here from the
AD linearization of the generated nonlinear ``dynamics`` (``dynamics_full``),
the linear model's steady state, exact rational arithmetic on ``P(s)``,
``charpoly_combined``, and the C library in double and float."""
import itertools
import random

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from derive.analysis.loops import modes
from derive.analysis.loops import pointing_tf
from derive.analysis.plant.types import Design, Plant
from derive.errors import InputError, NumericalError
from derive.model import disturbance, laws, validity
from derive.model.symbols import PAPER_CASE, PF, P, eta, h, k, kd, knut, kp, s, tau1, tau2
from support import cbuild
from support.physical import extreme_bodies, random_spacecraft

TABLE_I = dict(Ix=17581.0, Iy=16533.0, Iz=3529.0, Ixz=482.0, omega_0=7.2722e-5, h=475.0)
#: The paper's PD-plus-roll law with the damping sign of k, and the configured
#: combined design (paper.toml).
PAPER_DESIGN = Design(20.0, 150.0, 1.0, 0.0, 35.9712, 35.9712)
CONFIGURED = Design(20.0, 150.0, -1.0, 1.0e4, 35.9712, 35.9712)
#: A general spacecraft: the paper's with Ixy, Iyz and the gravity gradient on.
GENERAL = dict(Ixy=120.0, Iyz=-80.0, gravity_gradient=True)


def test_the_reports_paper_design_is_paper_toml():
    """The report's design cases (derive.model.paper, the emit layer reads no
    spacecraft file) are the bundled paper.toml's design."""
    from derive.analysis.plant import config
    from derive.model import paper
    dz = config.example("paper").design
    assert (dz.kp, dz.kd) == (paper.PAPER_GAINS["kp"], paper.PAPER_GAINS["kd"])
    assert dz.k == paper.PAPER_K == CONFIGURED.k
    assert (dz.knut, dz.tau1, dz.tau2) == tuple(float(paper.PAPER_NETWORK[n])
                                                for n in ("knut", "tau1", "tau2"))


def plant(eta_=0.0, **extra):
    return Plant(**TABLE_I, eta=eta_, **extra)


def dm(v):
    return np.array(v, dtype=float)


# ---------------------------------------------------------------- the truth

def ad_plant(cm, pl):
    """``(A, B)`` (6 x 6, 6 x 5) of the generated nonlinear dynamics
    linearized by CasADi AD in the attitude states ``(psi, phi, theta, wx,
    wy, wz)`` and ``u``, at the orbit-frame reference (zero attitude,
    inertial rates ``(0, 0, omega_0)``), with ``h`` and ``eta`` held as the
    linear model (8)-(10) holds them."""
    x, u = ca.SX.sym("x", 8), ca.SX.sym("u", 5)
    fn, p = (cm.dynamics_full, pl.pf) if pl.general else (cm.dynamics, pl.p)
    f = fn(p, x, u)[:6]
    jac = ca.Function("ad_jacobian", [x, u], [ca.jacobian(f, x[:6]), ca.jacobian(f, u)])
    x0 = [0, 0, 0, 0, 0, pl.omega_0, pl.h, pl.eta]
    A, B = (dm(m) for m in jac(x0, [0] * 5))
    assert np.all(B[:3] == 0)           # the angle rates are kinematic
    return A, B


def closed_loop_response(A, B, design, omega):
    """``q(j omega) / T(j omega)`` (3 x 3) of the plant ``z' = A z + B u``
    (``z`` begins with ``psi, phi, theta``, and ``A[:3]`` gives their rates)
    under the combined law, closed with numpy (:func:`laws.close_loop`)."""
    real = laws.realisation("combined", **design.as_dict())
    Cy, Cyd = np.eye(6)[[2, 1]], A[[2, 1]]
    Acl, _, _ = laws.close_loop(A, B[:, 0], real, Cy, Cyd)
    n = Acl.shape[0]
    Bd = np.zeros((n, 3))
    Bd[:6] = B[:, 2:5]
    return np.linalg.solve(1j * omega * np.eye(n) - Acl, Bd)[:3]


def steady_state(A, B, design):
    """``q / T`` at DC: ``Acl x = -Bd T`` (the linear model's steady state)."""
    real = laws.realisation("combined", **design.as_dict())
    Acl, _, _ = laws.close_loop(A, B[:, 0], real, np.eye(6)[[2, 1]], A[[2, 1]])
    Bd = np.zeros((Acl.shape[0], 3))
    Bd[:6] = B[:, 2:5]
    return np.linalg.solve(Acl, -Bd)[:3]


def rel_err(a, b):
    """Largest entrywise relative difference; entries below 1e-6 of the
    matrix's largest are measured against that floor (a numerator that
    vanishes at that frequency, as pitch per pitch torque at omega_0 does,
    has only rounding left, ~1e-16 of the largest entry, in either
    computation)."""
    a, b = np.asarray(a), np.asarray(b)
    scale = np.maximum(np.abs(b), 1e-6 * np.abs(b).max())
    return float(np.max(np.abs(a - b) / scale))


def omegas(pl):
    w0 = pl.omega_0
    wn = modes.nutation_frequency(pl)
    return [w0, wn, 0.2 * w0, 3.0 * w0, 0.5 * wn, 4.0 * wn]


# ---------------------------------------------------------------- against AD

CASES = [(0.0, PAPER_DESIGN), (0.0, CONFIGURED), (0.3, PAPER_DESIGN), (-0.2, CONFIGURED),
         (0.25, Design(35.0, 300.0, 0.5, -3e3, 20.0, 45.0))]


@pytest.mark.parametrize("eta_,design", CASES)
def test_polynomials_equal_the_ad_closed_loop(cm, eta_, design):
    pl = plant(eta_)
    A, B = ad_plant(cm, pl)
    r = pointing_tf.disturbance_response(pl, design)
    for w in omegas(pl):
        assert rel_err(r.at(w), closed_loop_response(A, B, design, w)) < 1e-9, w


@pytest.mark.parametrize("eta_,design", CASES[:3])
def test_full_polynomials_equal_the_ad_closed_loop_of_the_general_model(cm, eta_, design):
    pl = plant(eta_, **GENERAL)
    assert pl.general
    A, B = ad_plant(cm, pl)
    r = pointing_tf.disturbance_response(pl, design)
    got = r.at(np.array(omegas(pl)))
    for w, g in zip(omegas(pl), got):
        assert rel_err(g, closed_loop_response(A, B, design, w)) < 1e-9, w
    # the general model's responses are not the paper's
    paper_r = pointing_tf.disturbance_response(plant(eta_), design)
    assert rel_err(paper_r.at(3 * pl.omega_0), got[3]) > 1e-3


def test_dc_gain_is_the_linear_model_steady_state(cm):
    for eta_, design in CASES:
        pl = plant(eta_)
        A, B, _ = (dm(m) for m in cm.linear_model(pl.p, pl.h, pl.eta))
        ss = steady_state(A, B, design)
        g, ref = pointing_tf.disturbance_response(pl, design).dc_gain(), np.abs(ss)
        big = ref > 1e-9 * ref.max()     # the rest: zeros of the symbolic gain (below)
        assert np.all(np.abs(g[big] - ref[big]) <= 1e-9 * ref[big])
        assert np.all(g[~big] <= 1e-9 * ref.max())


def test_yaw_per_yaw_torque_is_the_classic_one_over_h_omega_0(cm):
    """At eta = 0 a constant yaw torque gives yaw ~ 1 / (h omega_0): the
    bias-momentum result, to the order (Iz - Iy) omega_0 / h (0.2 % here)."""
    pl = plant()
    g = pointing_tf.disturbance_response(pl, PAPER_DESIGN).dc_gain()
    assert abs(g[0, 0] * pl.h * pl.omega_0 - 1) < 5e-3
    assert g[0, 1] == g[1, 0] == 0.0


def test_dc_gain_is_inf_where_den_vanishes_at_zero():
    num = np.zeros((3, 3, 9))
    num[0, 0, -1] = 2.0
    r = pointing_tf.DisturbanceResponse(np.r_[np.ones(8), 0.0], num, 1.0, 2.0)
    g = r.dc_gain()
    assert g[0, 0] == np.inf and np.all(g.ravel()[1:] == 0)


def test_at_takes_arrays_and_refuses_a_pole_on_the_axis():
    num = np.zeros((3, 3, 9))
    num[:, :, -1] = np.arange(9.0).reshape(3, 3)
    den = np.zeros(9)
    den[-3:] = (1.0, 0.0, 4.0)                       # s^2 + 4: poles at +-2j
    r = pointing_tf.DisturbanceResponse(den, num, 1.0, 3.0)
    w = np.array([0.0, 1.0, 3.0])
    g = r.at(w)
    assert g.shape == (3, 3, 3) and r.at(1.0).shape == (3, 3)
    for wk, gk in zip(w, g):
        assert np.allclose(gk, np.arange(9.0).reshape(3, 3) / (4.0 - wk**2), rtol=1e-15)
    assert np.allclose(r.gain_at_nutation(), np.abs(g[2]), rtol=1e-15)
    with pytest.raises(NumericalError, match="omega = 2"):
        r.at(2.0)


def test_a_spacecraft_gives_its_plant_and_design(paper):
    r = pointing_tf.disturbance_response(paper)
    ref = pointing_tf.disturbance_response(paper.plant, paper.design)
    assert np.array_equal(r.num, ref.num) and np.array_equal(r.den, ref.den)
    other = pointing_tf.disturbance_response(paper, PAPER_DESIGN)
    assert not np.array_equal(other.den, r.den)
    with pytest.raises(InputError, match="design"):
        pointing_tf.disturbance_response(paper.plant)


def test_bad_plant_is_an_input_error_naming_it():
    with pytest.raises(InputError, match="omega_0"):
        pointing_tf.disturbance_response(Plant(**{**TABLE_I, "omega_0": 0.0}, eta=0.0),
                                         PAPER_DESIGN)
    with pytest.raises(InputError, match="Iyz"):
        pointing_tf.disturbance_response(plant(0.0, Ixy=0.0, Iyz=1e5, gravity_gradient=True),
                                         PAPER_DESIGN)


@pytest.mark.slow
def test_symbolic_dc_gains_equal_the_numeric_ones(cm, derivation):
    G = disturbance.dc_gains(derivation.dist["combined"])
    for eta_, design in CASES:
        pl = plant(eta_)
        vals = dict(zip(P, pl.p))
        vals.update({h: pl.h, eta: pl.eta, kp: design.kp, kd: design.kd, k: design.k,
                     knut: design.knut, tau1: design.tau1, tau2: design.tau2})
        exact = np.abs(dm(G.xreplace(vals).evalf(30)))
        got = pointing_tf.disturbance_response(pl, design).dc_gain()
        assert np.max(np.abs(got - exact)) <= 1e-12 * exact.max()


# ---------------------------------------------------------------- the denominator

def test_den_is_charpoly_combined(cm):
    rng = np.random.default_rng(7)
    for _ in range(20):
        sc = random_spacecraft(rng)
        p = [sc[n] for n in ("Ix", "Iy", "Iz", "Ixz", "omega_0")]
        g = [rng.uniform(1, 100), rng.uniform(10, 500), rng.uniform(-2, 2),
             rng.uniform(-1e4, 1e4), rng.uniform(1, 100), rng.uniform(1, 100)]
        den, _ = cm.disturbance_polynomials(p, sc["h"], sc["eta"], *g)
        ref = dm(cm.charpoly_combined(p, sc["h"], sc["eta"], *g)).ravel()
        assert np.max(np.abs(dm(den).ravel() - ref)) <= 1e-13 * np.abs(ref).max()
        pf = p[:3] + [rng.uniform(-300, 300), p[3], rng.uniform(-300, 300), p[4], 1.0]
        den, _ = cm.disturbance_polynomials_full(pf, sc["h"], sc["eta"], *g)
        ref = dm(cm.charpoly_combined_full(pf, sc["h"], sc["eta"], *g)).ravel()
        assert np.max(np.abs(dm(den).ravel() - ref)) <= 1e-13 * np.abs(ref).max()


def test_full_equals_the_paper_function_at_the_paper_case(cm):
    rng = np.random.default_rng(9)
    for _ in range(10):
        sc = random_spacecraft(rng)
        p = [sc[n] for n in ("Ix", "Iy", "Iz", "Ixz", "omega_0")]
        pf = p[:3] + [0.0, p[3], 0.0, p[4], 0.0]
        g = [rng.uniform(1, 100), rng.uniform(10, 500), rng.uniform(-2, 2),
             rng.uniform(-1e4, 1e4), rng.uniform(1, 100), rng.uniform(1, 100)]
        a = [dm(o) for o in cm.disturbance_polynomials(p, sc["h"], sc["eta"], *g)]
        b = [dm(o) for o in cm.disturbance_polynomials_full(pf, sc["h"], sc["eta"], *g)]
        for x, y in zip(a, b):
            assert np.all(np.abs(x - y) <= 1e-12 * np.abs(y).max(axis=-1, keepdims=True))


@pytest.mark.slow
def test_symbolic_den_is_the_closed_loop_polynomial(derivation):
    """Each law's denominator is its characteristic polynomial of
    :mod:`derive.model.closed_loop`, exactly."""
    d = derivation
    for name, cl in (("pd", d.cl_pd_eta), ("nutation", d.cl_nut_eta),
                     ("combined", d.cl_comb_eta)):
        assert sp.expand(d.dist[name].characteristic() - cl) == 0, name


def _rational_point(rng, symbols):
    return {x: sp.Rational(rng.randint(1, 97), rng.randint(1, 13)) * rng.choice((1, -1))
            if x not in (P[4], PF[6]) else sp.Rational(rng.randint(1, 9), 1000)
            for x in symbols}


@pytest.mark.slow
def test_full_den_and_paper_case_exactly(derivation):
    """The general denominator is charpoly_combined_full's polynomial and
    the general numerators at Ixy = Iyz = gg = 0 are the paper's, exactly at
    random rational points (eta = 0, pi/6, pi/4: sin and cos algebraic)."""
    d = derivation
    rng = random.Random(3)
    full = d.dist_full
    for e in (sp.Integer(0), sp.pi / 6, sp.pi / 4):
        pt = _rational_point(rng, set(PF) | {h, kp, kd, k, knut, tau1, tau2, s})
        pt[eta] = e
        den = full.characteristic().xreplace(pt)
        ref = sum(c * s**(8 - n) for n, c in enumerate(d.cl_comb_full)).xreplace(pt)
        assert sp.expand(den - ref) == 0
        pp = {**pt, **PAPER_CASE}
        for i, j in itertools.product(range(3), range(3)):
            a = full.polynomial(i, j).xreplace(pp)
            b = d.dist["combined"].polynomial(i, j).xreplace(pp)
            assert sp.expand(a - b) == 0, (i, j)


@pytest.mark.slow
@pytest.mark.parametrize("name", laws.LAWS)
def test_num_over_den_is_the_inverse_of_the_closed_loop_matrix(derivation, name):
    """``num / den = -(den_law P + g row)^-1 den_law G_T`` at rational points,
    with the inverse taken here by exact linear algebra (the paper's model;
    the law (31), (41), or the combined one)."""
    d = derivation
    dp = d.dist[name]
    row, lden = laws.feedback_row(name)
    GT = d.lin.G[:, 2:5]
    rng = random.Random(11)
    for e in (sp.Integer(0), sp.pi / 6):
        pt = _rational_point(rng, set(P) | {h, kp, kd, k, knut, tau1, tau2, s})
        pt[eta] = e
        Q = (lden * d.P + d.g * row).xreplace(pt)
        ref = -(Q.inv() * GT.xreplace(pt)) * lden.xreplace(pt)
        den = dp.characteristic().xreplace(pt)
        for i, j in itertools.product(range(3), range(3)):
            got = dp.polynomial(i, j).xreplace(pt) / den
            assert sp.radsimp(sp.expand(got - ref[i, j])) == 0, (name, i, j)


# ---------------------------------------------------------------- C and CasADi

def test_casadi_contract(cm):
    for f, first in ((cm.disturbance_polynomials, "p"), (cm.disturbance_polynomials_full, "pf")):
        assert f.name_in() == [first, "h", "eta", "kp", "kd", "k", "knut", "tau1", "tau2"]
        assert f.name_out() == ["den", "num"]
        assert f.size_out(0) == (9, 1) and f.size_out(1) == (9, 9)
    assert cm.describe("disturbance_polynomials")


@pytest.mark.parametrize("seed", range(4))
def test_c_equals_casadi_and_float(cm, clib, clib_float, seed):
    rng = np.random.default_rng(40 + seed)
    sc = random_spacecraft(rng)
    p = [sc[n] for n in ("Ix", "Iy", "Iz", "Ixz", "omega_0")]
    pf = p[:3] + [rng.uniform(-300, 300), p[3], rng.uniform(-300, 300), p[4], 1.0]
    g = [rng.uniform(1, 100), rng.uniform(10, 500), rng.uniform(-2, 2), rng.uniform(-1e4, 1e4),
         rng.uniform(1, 100), rng.uniform(1, 100)]
    for name, par in (("disturbance_polynomials", p), ("disturbance_polynomials_full", pf)):
        args = (par, sc["h"], sc["eta"], *g)
        den, num = (dm(o) for o in getattr(cm, name)(*args))
        rc, cden, cnum = getattr(clib, name)(*args)
        assert rc == 0
        assert np.max(np.abs(cden - den.ravel())) <= 1e-12 * np.abs(den).max()
        for r in range(9):
            assert np.max(np.abs(cnum[r] - num[r])) <= 1e-12 * np.abs(num[r]).max(), r
        f32 = [np.float32(par), *(float(np.float32(v)) for v in args[1:])]
        rc, fden, fnum = getattr(clib_float, name)(*f32)
        _, dden, dnum = getattr(clib, name)(np.float32(par).astype(float), *f32[1:])
        assert rc == 0
        assert np.max(np.abs(fden - dden)) <= 1e-4 * np.abs(dden).max()
        for r in range(9):
            scale = np.abs(dnum[r]).max()
            assert np.max(np.abs(fnum[r] - dnum[r])) <= 1e-4 * scale, (name, r)


GUARD_CASES = [({}, "BM_OK"), ({"Ix": -1.0}, "BM_ERR_RANGE"), ({"Iy": 40000.0}, None),
               ({"omega_0": 0.0}, "BM_ERR_RANGE"), ({"h": float("nan")}, "BM_ERR_NONFINITE"),
               ({"kp": 1e30}, "BM_ERR_RANGE"), ({"tau1": -1e9}, "BM_ERR_RANGE"),
               ({"knut": float("inf")}, "BM_ERR_NONFINITE"), ({"k": 1e6}, "BM_ERR_RANGE")]


@pytest.mark.parametrize("change,code", GUARD_CASES)
def test_guards_reject_what_charpoly_combined_rejects(cm, clib, change, code):
    E = {v: n for n, v in cbuild.ERROR_CODES.items()}
    v = {**TABLE_I, "eta": 0.1, **CONFIGURED.as_dict(), **change}
    p = [v[n] for n in ("Ix", "Iy", "Iz", "Ixz", "omega_0")]
    gains = [v[n] for n in laws.GAIN_NAMES]
    pf = p[:3] + [0.0, p[3], 0.0, p[4], 0.0]
    want = E[clib.charpoly_combined(p, v["h"], v["eta"], *gains)[0]]
    assert code is None or want == code
    rc, den, num = clib.disturbance_polynomials(p, v["h"], v["eta"], *gains)
    assert E[rc] == want
    assert E[clib.disturbance_polynomials_full(pf, v["h"], v["eta"], *gains)[0]] == \
        E[clib.charpoly_combined_full(pf, v["h"], v["eta"], *gains)[0]]
    assert np.all(np.isfinite(den)) and np.all(np.isfinite(num))
    assert validity.call_code(cm.disturbance_polynomials, (p, v["h"], v["eta"], *gains)) == want
    if want != "BM_OK":
        assert np.all(den == 0) and np.all(num == 0)
        with pytest.raises(InputError):
            validity.check_call(cm.disturbance_polynomials, p, v["h"], v["eta"], *gains)


@pytest.mark.slow
@pytest.mark.parametrize("precision", ["double", "float"])
def test_at_the_corners_exactly_what_charpoly_combined_returns(clibs, precision):
    """Extreme legal bodies (principal moments from BM_I_MIN to BM_I_MAX,
    turned), both orbit-rate ends, h and the gains at +-their bounds: the
    same code as charpoly_combined(_full), and finite outputs with BM_OK. In
    double every case is BM_OK; float may refuse, as BM_ERR_INERTIA or
    BM_ERR_RANGE, bodies it cannot resolve, and gives BM_ERR_OVERFLOW where
    the characteristic polynomial itself leaves float's range (|k kd| tau1
    tau2 det-sized terms above 3e38: the denominator both functions share)."""
    C = {c.name: c.value for c in validity.CONSTANTS}
    m = clibs[precision]
    E = cbuild.ERROR_CODES
    H = C["BM_H_MAX"]
    big = (C["BM_KP_MAX"], C["BM_KD_MAX"], C["BM_K_MAX"], C["BM_KNUT_MAX"], C["BM_TAU_MAX"],
           C["BM_TAU_MAX"])
    small = (-C["BM_KP_MAX"], -C["BM_KD_MAX"], -C["BM_K_MAX"], -C["BM_KNUT_MAX"],
             C["BM_TAU_MIN"], C["BM_TAU_MIN"])
    n = 0
    for tensor, ill, turned in extreme_bodies(C["BM_I_MIN"], C["BM_I_MAX"]):
        allowed = {E["BM_OK"]} | ({E["BM_ERR_INERTIA"], E["BM_ERR_RANGE"]}
                                  if precision == "float" and ill else set())
        if precision == "float":
            allowed.add(E["BM_ERR_OVERFLOW"])
        for w0 in (C["BM_OMEGA0_MIN"], C["BM_OMEGA0_MAX"]):
            pf = [*tensor, w0, 1.0]
            p = [pf[0], pf[1], pf[2], 0.0, w0]
            for (h_, e_), g in itertools.product(((-H, -1.0), (H, 1.0), (1e-9 * H, 0.0)),
                                                 (big, small, big[:3] + small[3:])):
                calls = [(m.disturbance_polynomials_full, m.charpoly_combined_full, pf)]
                if not turned:
                    calls.append((m.disturbance_polynomials, m.charpoly_combined, p))
                for fn, twin, par in calls:
                    rc, den, num = fn(par, h_, e_, *g)
                    assert rc == twin(par, h_, e_, *g)[0] and rc in allowed, (par, h_, g)
                    assert np.all(np.isfinite(num)) and np.all(np.isfinite(den))
                    assert rc != E["BM_OK"] or np.any(num != 0)
                    n += 1
    assert n == 3 * 2 * 9 * 3


# ---------------------------------------------------------------- the report

@pytest.mark.slow
def test_report_has_the_disturbance_section():
    """The committed report (tests/test_generated_fresh.py keeps it what the
    derivation writes) quotes the computed disturbance gains."""
    from pathlib import Path
    text = (Path(__file__).resolve().parents[1] / "generated" / "DERIVATION.md").read_text()
    sec = text[text.index("## Disturbance responses"):]
    sec = sec[:sec.index("\n## ", 4)] if "\n## " in sec[4:] else sec
    r = pointing_tf.disturbance_response(plant(), PAPER_DESIGN)
    assert f"{r.dc_gain()[0, 0]:.4g}" in sec
    assert f"{r.gain_at_omega_0()[1, 0]:.4g}" in sec
    rc = pointing_tf.disturbance_response(plant(), CONFIGURED)
    assert f"{rc.gain_at_nutation()[1, 1]:.4g}" in sec
