"""The wheel-tilt loop (beyond the paper): the linear model with the tilt
deviation as a state, the closed-loop polynomial of the combined law plus
``eta_dot = K_tp phi + K_td phi'``, and the exact stable ranges of the tilt
gains.

Truth is independent of the code under test: CasADi's algorithmic
derivatives of the nonlinear ``dynamics`` with the pivot angle as a state
(the kinematics written in CasADi here), central finite differences of the
C ``bm_dynamics``, closed-loop matrices with both laws built here in numpy,
and their eigenvalues.
"""
import casadi as ca
import numpy as np
import pytest
import sympy as sp

from support import cbuild
from support.physical import body_rate, random_spacecraft
from test_general_model import holding_torque, random_full
from test_generated_code import _match, _rel_close, kin_casadi

TABLE_I = dict(Ix=17581.0, Iy=16533.0, Iz=3529.0, Ixz=482.0, omega_0=7.2722e-5, h=475.0)
P_TABLE = [TABLE_I[n] for n in ("Ix", "Iy", "Iz", "Ixz", "omega_0")]
#: The paper's PD gains (Fig. 4), k = +1 (the computed sign), the network of paper.toml.
PAPER_DESIGN = (20.0, 150.0, 1.0, 1.0e4, 35.9712, 35.9712)


def dm(v):
    return np.array(v, dtype=float)


def as_pf(p):
    Ix, Iy, Iz, Ixz, w0 = p
    return [Ix, Iy, Iz, 0.0, Ixz, 0.0, w0, 0.0]


def zt_dynamics(cm, pf, h, eta0, full=True):
    """z_t' = g(z_t, u) of the nonlinear model with the pivot angle as a
    state, z_t = [q, q', delta_eta], eta = eta0 + delta_eta; returns a
    CasADi Function (z_t, u) -> (z_t', dg/dz_t, dg/du)."""
    z = ca.SX.sym("z", 7)
    u = ca.SX.sym("u", 5)
    q, qd, de = z[0:3], z[3:6], z[6]
    w = kin_casadi(pf[6], q, qd)
    x = ca.vertcat(q, w, h, eta0 + de)
    xdot = cm.dynamics_full(ca.DM(pf), x, u) if full else \
        cm.dynamics(ca.DM([pf[0], pf[1], pf[2], pf[4], pf[6]]), x, u)
    S = ca.jacobian(w, qd)
    qdd = ca.solve(S, xdot[3:6] - ca.jtimes(w, q, qd))
    zdot = ca.vertcat(xdot[0:3], qdd, xdot[7])
    return ca.Function("g", [z, u], [zdot, ca.jacobian(zdot, z), ca.jacobian(zdot, u)])


def ad_model(cm, pf, h, eta0, full=True):
    """AD A (7x7), B (7x5) about the orbit frame held by the holding torque."""
    u0 = np.r_[0.0, 0.0, holding_torque(pf, h, eta0)]
    zdot0, A, B = (dm(v) for v in zt_dynamics(cm, pf, h, eta0, full)(np.zeros(7), u0))
    assert np.abs(zdot0).max() < 1e-15            # an equilibrium, held by u0
    return A, B, u0


def closed_loop_numpy(A, B, kp, kd, k, knut, t1, t2, ktp, ktd):
    """Both laws closed around the 7-state plant, written here:
    h_dot = (kp + kd s)(theta + k phi) + knut s / ((1 + t1 s)(1 + t2 s)) phi,
    eta_dot = ktp phi + ktd phi'; state [z_t, network (2)]."""
    K = np.array([[0, kp * k, kp, 0, kd * k, kd, 0]])
    T = np.array([[0, ktp, 0, 0, ktd, 0, 0]])
    An = np.array([[0, 1], [-1 / (t1 * t2), -(t1 + t2) / (t1 * t2)]])
    Bn = np.array([[0], [1]])
    Cn = np.array([[0, knut / (t1 * t2)]])
    bh, be = B[:, [0]], B[:, [1]]
    phi_row = np.array([[0, 1, 0, 0, 0, 0, 0]])
    return np.block([[A + bh @ K + be @ T, bh @ Cn], [Bn @ phi_row, An]])


def random_design(rng, Iz):
    wn = rng.uniform(0.02, 0.1)
    return (Iz * wn**2, 2 * 0.7 * wn * Iz, rng.uniform(-2, 2), rng.uniform(-1e3, 1e3),
            rng.uniform(5, 50), rng.uniform(5, 50))


# ---------------------------------------------------------------- the tilt-state model

@pytest.mark.parametrize("case", ["paper-eta0", "paper-eta", "full-0", "full-1"])
def test_linear_model_tilt_equals_ad_linearization(cm, clib, case):
    rng = np.random.default_rng(["paper-eta0", "paper-eta", "full-0", "full-1"].index(case) + 40)
    if case.startswith("paper"):
        sc = random_spacecraft(rng)
        p = [sc["Ix"], sc["Iy"], sc["Iz"], sc["Ixz"], sc["omega_0"]]
        pf, h, eta = as_pf(p), sc["h"], 0.0 if case == "paper-eta0" else sc["eta"]
        got = [dm(v) for v in cm.linear_model_tilt(p, h, eta)]
        rc, *got_c = clib.linear_model_tilt(p, h, eta)
    else:
        pf, h, eta = random_full(rng)
        got = [dm(v) for v in cm.linear_model_tilt_full(pf, h, eta)]
        rc, *got_c = clib.linear_model_tilt_full(pf, h, eta)
    A_ad, B_ad, u0 = ad_model(cm, pf, h, eta, full=not case.startswith("paper"))
    A, B, c = got
    assert rc == 0
    assert np.allclose(A, A_ad, rtol=1e-9, atol=1e-12 * np.abs(A).max())
    assert np.allclose(B, B_ad, rtol=1e-9, atol=1e-12 * np.abs(B).max())
    assert np.allclose(B @ u0 + c.ravel(), 0.0, atol=1e-15)     # c: the constant torques
    assert np.abs(A[:, 6]).max() > 0                             # the tilt's own column
    for a, b in zip(got_c, got):
        assert _rel_close(a, b.reshape(a.shape), 1e-12)[0]


def test_linear_model_tilt_equals_finite_differences_of_c_dynamics(cm, clib):
    """A of linear_model_tilt against central differences of bm_dynamics in
    [q, q', eta] (the rates mapped by the numpy kinematics of support.physical),
    at a pivot angle eta != 0."""
    p, h, eta = P_TABLE, TABLE_I["h"], 0.2
    pf = as_pf(p)
    u0 = np.r_[0.0, 0.0, holding_torque(pf, h, eta)]
    orbit = {"omega_0": p[4]}

    def g_fd(z):
        q, qd = z[:3], z[3:6]
        rc, xd = clib.dynamics(p, np.r_[q, body_rate(orbit, q, qd), h, eta + z[6]], u0)
        assert rc == 0
        e = 1e-6
        dw = lambda dq, dqd: (body_rate(orbit, q + e * dq, qd + e * dqd)
                              - body_rate(orbit, q - e * dq, qd - e * dqd)) / (2 * e)
        S = np.column_stack([dw(0 * c, c) for c in np.eye(3)])
        return np.r_[xd[:3], np.linalg.solve(S, xd[3:6] - dw(qd, 0 * qd)), xd[7]]
    step = 1e-6
    A_fd = np.column_stack([(g_fd(step * c) - g_fd(-step * c)) / (2 * step) for c in np.eye(7)])
    A = dm(cm.linear_model_tilt(p, h, eta)[0])
    assert np.allclose(A_fd, A, rtol=1e-5, atol=1e-7 * np.abs(A).max())
    assert A[4, 6] == pytest.approx(A_fd[4, 6], rel=1e-5)        # d(roll accel)/d delta_eta


# ---------------------------------------------------------------- the closed loop

@pytest.mark.parametrize("case", ["paper-eta0", "paper-eta", "full-0", "full-1"])
def test_charpoly_tilt_roots_equal_ad_closed_loop_eigenvalues(cm, clib, case):
    rng = np.random.default_rng(["paper-eta0", "paper-eta", "full-0", "full-1"].index(case) + 60)
    if case.startswith("paper"):
        sc = random_spacecraft(rng, (5e-4, 2e-3))
        p = [sc["Ix"], sc["Iy"], sc["Iz"], sc["Ixz"], sc["omega_0"]]
        pf, h, eta = as_pf(p), sc["h"], 0.0 if case == "paper-eta0" else sc["eta"]
        fn, cfn, pv = cm.charpoly_tilt, clib.charpoly_tilt, p
    else:
        pf, h, eta = random_full(rng, omega_range=(5e-4, 2e-3))
        fn, cfn, pv = cm.charpoly_tilt_full, clib.charpoly_tilt_full, pf
    gains = random_design(rng, pf[2])
    ktp, ktd = rng.uniform(-3, 3) * pf[6], rng.uniform(-0.5, 0.5)
    A, B, _ = ad_model(cm, pf, h, eta, full=not case.startswith("paper"))
    Acl = closed_loop_numpy(A, B, *gains, ktp, ktd)
    coeffs = dm(fn(pv, h, eta, *gains, ktp, ktd)).ravel()
    assert coeffs.size == 10
    assert _match(np.roots(coeffs), np.linalg.eigvals(Acl)) < 1e-6
    Ifull = np.array([[pf[0], -pf[3], -pf[4]], [-pf[3], pf[1], -pf[5]], [-pf[4], -pf[5], pf[2]]])
    assert coeffs[0] == pytest.approx(np.linalg.det(Ifull) * gains[4] * gains[5], rel=1e-12)
    rc, cc = cfn(pv, h, eta, *gains, ktp, ktd)
    assert rc == 0 and _rel_close(cc, coeffs, 1e-10)[0]


def test_close_loop_tilt_is_the_same_closed_loop(cm):
    """laws.close_loop_tilt (the numeric realisation simulate and modes use)
    on linear_model_tilt gives the eigenvalues of the loop built here."""
    from derive.model import laws
    p, h, eta = P_TABLE, TABLE_I["h"], 0.1
    A, B, _ = (dm(v) for v in cm.linear_model_tilt(p, h, eta))
    ktp, ktd = 2e-4, 0.3
    real = laws.realisation("combined", **dict(zip(laws.GAIN_NAMES, PAPER_DESIGN)))
    Cy = np.eye(7)[[2, 1]]
    Cyd = np.eye(7)[[5, 4]]
    Acl, _, _ = laws.close_loop_tilt(A, B, real, laws.tilt_realisation(ktp, ktd), Cy, Cyd)
    want = np.linalg.eigvals(closed_loop_numpy(A, B, *PAPER_DESIGN, ktp, ktd))
    assert _match(np.linalg.eigvals(Acl), want) < 1e-9
    off, _, _ = laws.close_loop_tilt(A, B, real, laws.tilt_realisation(0.0, 0.0), Cy, Cyd)
    base, _, _ = laws.close_loop(A[:6, :6], B[:6, 0], real, Cy[:, :6], Cyd[:, :6])
    assert _match(np.linalg.eigvals(off), np.r_[np.linalg.eigvals(base), 0.0]) < 1e-9


@pytest.mark.parametrize("eta", [0.0, 0.3])
def test_zero_tilt_gains_give_s_times_charpoly_combined(cm, clib, eta):
    rng = np.random.default_rng(80)
    sc = random_spacecraft(rng)
    p = [sc["Ix"], sc["Iy"], sc["Iz"], sc["Ixz"], sc["omega_0"]]
    pf = as_pf(p)
    gains = random_design(rng, p[2])
    for tilt_fn, comb_fn, pv in ((cm.charpoly_tilt, cm.charpoly_combined, p),
                                 (cm.charpoly_tilt_full, cm.charpoly_combined_full, pf)):
        t = dm(tilt_fn(pv, sc["h"], eta, *gains, 0.0, 0.0)).ravel()
        c = dm(comb_fn(pv, sc["h"], eta, *gains)).ravel()
        assert t[-1] == 0.0
        assert _rel_close(t[:-1], c, 1e-12)[0]
    rc, t = clib.charpoly_tilt(p, sc["h"], eta, *gains, 0.0, 0.0)
    rc2, c = clib.charpoly_combined(p, sc["h"], eta, *gains)
    assert rc == rc2 == 0 and t[-1] == 0.0 and _rel_close(t[:-1], c, 1e-12)[0]


@pytest.mark.slow
def test_zero_tilt_gains_relation_is_exact(derivation):
    """Symbolically: the paper's and the general polynomial at K_tp = K_td = 0
    are s times the combined law's, and the general model at Ixy = Iyz = gg = 0
    is the paper's (the tilt-state model too)."""
    from derive.model.symbols import PAPER_CASE, ktd, ktp, s
    d = derivation
    poly = lambda cs: sum(c * s**(len(cs) - 1 - i) for i, c in enumerate(cs))
    zero = {ktp: 0, ktd: 0}
    assert sp.expand(poly(d.cl_tilt).xreplace(zero) - s * d.cl_comb_eta) == 0
    assert sp.expand(poly(d.cl_tilt_full).xreplace(zero) - s * poly(d.cl_comb_full)) == 0
    assert sp.expand(poly(d.cl_tilt_full).xreplace(PAPER_CASE) - poly(d.cl_tilt)) == 0
    for a, b in zip(d.state_space_tilt_full, d.state_space_tilt):
        diff = (a.xreplace(PAPER_CASE) - b).applyfunc(sp.cancel)
        assert diff.is_zero_matrix


# ---------------------------------------------------------------- C, float, guards

def test_c_equals_casadi_double_and_float(cm, clib, clib_float):
    rng = np.random.default_rng(90)
    for _ in range(3):
        sc = random_spacecraft(rng)
        p = [sc["Ix"], sc["Iy"], sc["Iz"], sc["Ixz"], sc["omega_0"]]
        h, eta = sc["h"], sc["eta"]
        args = (*random_design(rng, p[2]), rng.uniform(-1e-3, 1e-3), rng.uniform(-1, 1))
        want = dm(cm.charpoly_tilt(p, h, eta, *args)).ravel()
        rc, got = clib.charpoly_tilt(p, h, eta, *args)
        assert rc == 0 and _rel_close(got, want, 1e-12)[0]
        f32 = lambda v: np.float32(v).astype(float)
        want32 = dm(cm.charpoly_tilt(f32(p), f32(h), f32(eta), *map(f32, args))).ravel()
        rc, got = clib_float.charpoly_tilt(np.float32(p), np.float32(h), np.float32(eta),
                                           *map(np.float32, args))
        assert rc == 0
        assert np.max(np.abs(got - want32)) / np.abs(want32).max() < 1e-4
        want = [dm(v) for v in cm.linear_model_tilt(p, h, eta)]
        rc, *got = clib_float.linear_model_tilt(np.float32(p), np.float32(h), np.float32(eta))
        assert rc == 0
        for a, b in zip(got, want):
            assert np.max(np.abs(a - b.reshape(a.shape))) <= 1e-5 * np.abs(b).max()


def test_guards_reject_bad_tilt_gains_in_c_and_python(cm, clib):
    from derive.errors import InputError
    from derive.model import validity
    E = cbuild.ERROR_CODES
    p, h = P_TABLE, TABLE_I["h"]
    good = (*PAPER_DESIGN, 1e-4, 0.1)
    assert clib.charpoly_tilt(p, h, 0.0, *good)[0] == E["BM_OK"]
    for ktp, ktd, code in ((20.0, 0.1, "BM_ERR_RANGE"), (1e-4, -2e3, "BM_ERR_RANGE"),
                           (float("nan"), 0.1, "BM_ERR_NONFINITE"),
                           (1e-4, float("inf"), "BM_ERR_NONFINITE")):
        args = (*PAPER_DESIGN, ktp, ktd)
        rc, c = clib.charpoly_tilt(p, h, 0.0, *args)
        assert rc == E[code] and np.all(c == 0.0), (ktp, ktd)
        rc, c = clib.charpoly_tilt_full(as_pf(p), h, 0.0, *args)
        assert rc == E[code] and np.all(c == 0.0)
        assert validity.call_code(cm.charpoly_tilt, (p, h, 0.0, *args)) == code
        with pytest.raises(InputError):
            validity.check_call(cm.charpoly_tilt, p, h, 0.0, *args)
    rc, A, B, c = clib.linear_model_tilt(p, h, 2.0)          # |eta| > 1 rad
    assert rc == E["BM_ERR_RANGE"] and not A.any()
    rc, *_ = clib.linear_model_tilt_full([*as_pf(p)[:7], 2.0], h, 0.0)   # gg > 1
    assert rc == E["BM_ERR_RANGE"]


# ---------------------------------------------------------------- exact boundaries

@pytest.fixture(scope="module")
def paper_tilt(paper):
    """The exact analysis of the paper's spacecraft, its design with the
    computed sign k = +1, at a tilt design inside the stable set."""
    from derive.analysis.loops import tilt
    design = paper.design.replace(k=1.0)
    return paper.plant, design, tilt.analyze_tilt(paper.plant, design, 1e-4, -0.3)


def _max_real(cm, plant, design, ktp, ktd):
    """Largest real part of the eigenvalues of the AD closed loop (numpy)."""
    pf = as_pf(plant.p)
    A, B, _ = ad_model(cm, pf, plant.h, plant.eta, full=False)
    return np.linalg.eigvals(closed_loop_numpy(A, B, *design.to_array(), ktp, ktd)).real.max()


#: The accepted ranges of the tilt gains (the validity table's, 10 and 1e3):
#: beyond them the eigenvalues of the closed-loop matrix are not resolved.
LIMIT = {"ktp": 10.0, "ktd": 1.0e3}


@pytest.mark.slow
def test_exact_tilt_boundaries_against_eigenvalues(cm, paper_tilt):
    plant, design, res = paper_tilt
    assert res.stable
    assert _max_real(cm, plant, design, res.ktp, res.ktd) < 0
    checked = 0
    for st, fixed in ((res.ktp_stability, "ktp"), (res.ktd_stability, "ktd")):
        assert st.intervals
        for lo, hi in st.intervals:
            for end, inward in ((lo, 1), (hi, -1)):
                if not np.isfinite(end) or abs(end) > LIMIT[fixed]:
                    continue            # beyond the accepted range of the gain
                width = min(hi - lo, LIMIT[fixed])
                step = 1e-3 * (abs(end) if end != 0 else width)
                for off, stable in ((inward * step, True), (-inward * step, False)):
                    g = end + off
                    args = (g, res.ktd) if fixed == "ktp" else (res.ktp, g)
                    mr = _max_real(cm, plant, design, *args)
                    assert (mr < 0) == stable, (fixed, end, off, mr)
                    assert st.contains(g) == stable
                    checked += 1
    assert checked >= 8


@pytest.mark.slow
def test_orbit_pair_damping_sign_against_eigenvalues(cm, paper_tilt):
    """A small gain of the sign damping_sign names moves the orbit-rate pair
    left, the opposite sign right (eigenvalues of the AD closed loop)."""
    plant, design, res = paper_tilt
    pf = as_pf(plant.p)
    A, B, _ = ad_model(cm, pf, plant.h, plant.eta, full=False)
    w0 = plant.omega_0

    def orbit_re(ktp, ktd):
        ev = np.linalg.eigvals(closed_loop_numpy(A, B, *design.to_array(), ktp, ktd))
        up = ev[ev.imag > 0]
        return up[np.argmin(np.abs(up.imag - w0))].real
    base = orbit_re(0.0, 0.0)
    for sign, dg in ((res.ktp_sign, lambda g: (g, 0.0)), (res.ktd_sign, lambda g: (0.0, g))):
        assert sign.sign in (-1, 1)
        g = 1e-4 * abs(base / sign.sensitivity.real)     # first order: small gains
        assert orbit_re(*dg(sign.sign * g)) < base < orbit_re(*dg(-sign.sign * g))
        predicted = sign.sensitivity.real * sign.sign * g
        assert orbit_re(*dg(sign.sign * g)) - base == pytest.approx(predicted, rel=0.1)
