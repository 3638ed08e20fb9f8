"""The emitted CasADi functions and C against each other and against
numeric linearization of the nonlinear model (CasADi AD and central finite
differences), closed-loop eigenvalues, Table I and every error code."""
import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from support.cbuild import ERROR_CODES, header_error_codes
from support.physical import random_spacecraft

CONTRACT = {
    "dynamics": (["p", "x", "u"], ["xdot"]),
    "linear_model": (["p", "h", "eta"], ["A", "B", "c"]),
    "transfer_polynomials": (["p", "h"], ["delta", "a", "b", "gamma"]),
    "charpoly_pd": (["p", "h", "eta", "kp", "kd", "k"], ["coeffs"]),
    "charpoly_nutation": (["p", "h", "eta", "kp", "kd", "knut", "tau1", "tau2"], ["coeffs"]),
    "charpoly_combined": (["p", "h", "eta", "kp", "kd", "k", "knut", "tau1", "tau2"],
                          ["coeffs"]),
}
SHAPES = {"xdot": (8, 1), "A": (6, 6), "B": (6, 5), "c": (6, 1), "delta": (5, 1), "a": (5, 1),
          "b": (4, 1), "gamma": (7, 1)}
PAPER_P = [17581.0, 16533.0, 3529.0, 482.0, 7.2722e-5]


def pvec(sc):
    return [sc["Ix"], sc["Iy"], sc["Iz"], sc["Ixz"], sc["omega_0"]]


def random_state(rng, sc):
    q = rng.uniform(-0.6, 0.6, 3)
    w = rng.uniform(-0.05, 0.05, 3)
    return np.r_[q, w, sc["h"], sc["eta"]]


def dm(v):
    return np.array(v, dtype=float)


# ---------------------------------------------------------------- contract

@pytest.mark.parametrize("name", sorted(CONTRACT))
def test_casadi_contract(cm, name):
    f = getattr(cm, name)
    assert isinstance(f, ca.Function) and f.name() == name
    ins, outs = CONTRACT[name]
    assert f.name_in() == ins and f.name_out() == outs
    for o in outs:
        if o in SHAPES:
            assert f.size_out(o) == SHAPES[o]
    f.expand()  # built from SX


def test_casadi_sizes_of_charpolys(cm):
    assert cm.charpoly_pd.size_out(0) == (7, 1)
    assert cm.charpoly_nutation.size_out(0) == (9, 1)
    assert cm.charpoly_combined.size_out(0) == (9, 1)


# ---------------------------------------------------------------- C == CasADi

def _rel_close(a, b, rtol):
    a, b = np.ravel(a), np.ravel(b)
    scale = np.maximum(np.abs(b), np.abs(b).max() * 1e-3)
    return np.all(np.abs(a - b) <= rtol * scale), np.max(np.abs(a - b) / scale)


@pytest.mark.parametrize("seed", range(5))
def test_c_equals_casadi_double(cm, clib, seed):
    rng = np.random.default_rng(100 + seed)
    sc = random_spacecraft(rng)
    p = pvec(sc)
    for _ in range(20):
        x = random_state(rng, sc)
        u = rng.normal(0, 1, 5) * [1.0, 0.01, 0.1, 0.1, 0.1]
        rc, xd = clib.dynamics(p, x, u)
        assert rc == 0
        ok, err = _rel_close(xd, dm(cm.dynamics(p, x, u)), 1e-12)
        assert ok, err
    h, eta = sc["h"], sc["eta"]
    rc, A, B, c = clib.linear_model(p, h, eta)
    assert rc == 0
    Ac, Bc, cc = cm.linear_model(p, h, eta)
    for a, b in ((A, Ac), (B, Bc), (c, cc)):
        assert _rel_close(a, dm(b), 1e-12)[0]
    rc, *polys = clib.transfer_polynomials(p, h)
    for a, b in zip(polys, cm.transfer_polynomials(p, h)):
        assert _rel_close(a, dm(b), 1e-12)[0]
    g = dict(kp=rng.uniform(1, 50), kd=rng.uniform(10, 300), k=rng.uniform(-2, 2))
    rc, c1 = clib.charpoly_pd(p, h, eta, g["kp"], g["kd"], g["k"])
    assert rc == 0 and _rel_close(c1, dm(cm.charpoly_pd(p, h, eta, g["kp"], g["kd"], g["k"])), 1e-12)[0]
    args = (p, h, eta, g["kp"], g["kd"], 1e3, 30.0, 40.0)
    rc, c2 = clib.charpoly_nutation(*args)
    assert rc == 0 and _rel_close(c2, dm(cm.charpoly_nutation(*args)), 1e-12)[0]
    args = (p, h, eta, g["kp"], g["kd"], g["k"], -2e3, 30.0, 40.0)
    rc, c3 = clib.charpoly_combined(*args)
    assert rc == 0 and _rel_close(c3, dm(cm.charpoly_combined(*args)), 1e-12)[0]


#: Float build: relative to the largest output, the single-precision dynamics
#: are within FLOAT_BOUND of double evaluated at the same (float-rounded)
#: inputs: 16 float epsilons (1.19e-7). Measured worst case over 2,000 random
#: states of 20 spacecraft: 1.6e-7. The same bound is stated in
#: generated/c/README.md.
FLOAT_BOUND = 16 * 1.1920929e-7


@pytest.mark.parametrize("seed", range(3))
def test_float_build_within_bound(clib, clib_float, seed):
    rng = np.random.default_rng(200 + seed)
    sc = random_spacecraft(rng)
    p = pvec(sc)
    worst = 0.0
    for _ in range(50):
        x = random_state(rng, sc)
        u = rng.normal(0, 1, 5) * [1.0, 0.01, 0.1, 0.1, 0.1]
        rc_d, d = clib.dynamics(p, x, u)
        rc_f, f = clib_float.dynamics(np.float32(p), np.float32(x), np.float32(u))
        assert rc_d == rc_f == 0
        # compare against double evaluated at the float-rounded inputs
        _, d32 = clib.dynamics(np.float32(p).astype(float), np.float32(x).astype(float),
                                 np.float32(u).astype(float))
        worst = max(worst, float(np.max(np.abs(f - d32) / (np.abs(d32).max()))))
    assert worst < FLOAT_BOUND


# ---------------------------------------------------------------- numeric linearization

def kin_casadi(w0, q, qd):
    """The spec's exact kinematics written directly in CasADi (independent
    of the code under test): w = e_x psi' + Rx e_y phi' + Rx Ry e_z theta' + C_bo w0 e_z."""
    def Rx(a):
        return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, ca.cos(a), ca.sin(a)),
                          ca.horzcat(0, -ca.sin(a), ca.cos(a)))

    def Ry(a):
        return ca.vertcat(ca.horzcat(ca.cos(a), 0, -ca.sin(a)), ca.horzcat(0, 1, 0),
                          ca.horzcat(ca.sin(a), 0, ca.cos(a)))

    def Rz(a):
        return ca.vertcat(ca.horzcat(ca.cos(a), ca.sin(a), 0), ca.horzcat(-ca.sin(a), ca.cos(a), 0),
                          ca.horzcat(0, 0, 1))
    ex, ey, ez = ca.DM([1, 0, 0]), ca.DM([0, 1, 0]), ca.DM([0, 0, 1])
    C = Rx(q[0]) @ Ry(q[1]) @ Rz(q[2])
    return ex * qd[0] + Rx(q[0]) @ ey * qd[1] + Rx(q[0]) @ Ry(q[1]) @ ez * qd[2] + C @ (w0 * ez)


def z_dynamics_casadi(cm, p, h, eta):
    """z' = g(z, u) in z = [q, q'] from the nonlinear `dynamics`: w from the
    kinematics, w' from dynamics, q'' = S(q)^-1 (w' - dw/dq q')."""
    z = ca.SX.sym("z", 6)
    u = ca.SX.sym("u", 5)
    q, qd = z[0:3], z[3:6]
    w = kin_casadi(p[4], q, qd)
    x = ca.vertcat(q, w, h, eta)
    xdot = cm.dynamics(ca.DM(p), x, u)
    wdot = xdot[3:6]
    S = ca.jacobian(w, qd)
    qdd = ca.solve(S, wdot - ca.jtimes(w, q, qd))
    zdot = ca.vertcat(xdot[0:3], qdd)
    return ca.Function("g", [z, u], [zdot, ca.jacobian(zdot, z), ca.jacobian(zdot, u)])


def balancing_torque(sc):
    """Constant roll torque that makes z = 0 an equilibrium: it cancels the
    constant generalised torque (secular term and h omega_0 sin eta)."""
    return np.array([0.0, 0.0, 0.0, sc["h"] * sc["omega_0"] * math.sin(sc["eta"])
                     - sc["Ixz"] * sc["omega_0"] ** 2, 0.0])


@pytest.mark.parametrize("seed", range(6))
def test_ad_and_fd_linearization_match_linear_model(cm, clib, seed):
    rng = np.random.default_rng(300 + seed)
    sc = random_spacecraft(rng)
    if seed == 0:
        sc["eta"] = 0.0
    p, h, eta = pvec(sc), sc["h"], sc["eta"]
    g = z_dynamics_casadi(cm, p, h, eta)
    u0 = balancing_torque(sc)
    zdot0, A_ad, B_ad = (dm(v) for v in g(np.zeros(6), u0))
    assert np.abs(zdot0).max() < 1e-15          # an equilibrium, with the balancing torque
    A_l, B_l, c_l = (dm(v) for v in cm.linear_model(p, h, eta))
    assert np.allclose(A_ad, A_l, rtol=1e-9, atol=1e-12 * np.abs(A_l).max())
    assert np.allclose(B_ad, B_l, rtol=1e-9, atol=1e-12 * np.abs(B_l).max())
    # c is the constant the balancing torque cancels: B u0 + c = 0
    assert np.allclose(B_l @ u0 + c_l.ravel(), 0.0, atol=1e-15)

    # central finite differences of the C bm_dynamics, through the same map
    def g_fd(z, u):
        q, qd = z[:3], z[3:]
        def w_of(qq, qqd):
            return dm(ca.Function("w", [], [kin_casadi(p[4], ca.DM(qq), ca.DM(qqd))])()["o0"]).ravel()
        w = w_of(q, qd)
        rc, xd = clib.dynamics(p, np.r_[q, w, h, eta], u)
        assert rc == 0
        e = 1e-6
        dwdq = (w_of(q + e * qd, qd) - w_of(q - e * qd, qd)) / (2 * e)
        S = np.column_stack([(w_of(q, qd + e * c) - w_of(q, qd - e * c)) / (2 * e)
                             for c in np.eye(3)])
        return np.r_[xd[:3], np.linalg.solve(S, xd[3:6] - dwdq)]
    step = 1e-6
    A_fd = np.column_stack([(g_fd(step * c, u0) - g_fd(-step * c, u0)) / (2 * step)
                            for c in np.eye(6)])
    assert np.allclose(A_fd, A_l, rtol=1e-5, atol=1e-7 * np.abs(A_l).max())


@pytest.mark.parametrize("seed", range(4))
def test_without_balancing_torque_the_explicit_jacobian_differs_by_the_mass_term(cm, seed):
    """About z = 0 with no input, z = 0 is not an equilibrium when the constant
    torque c is nonzero (eta != 0, or the secular term). The Jacobian of the
    explicit model then differs from the implicit-form linearization (8)-(10),
    which the paper uses, by exactly -M^-1 (dM(q)/dq_j) q''_0: the mass matrix
    I S(q) of the exact kinematics varies with attitude and multiplies the
    constant acceleration q''_0 = -M^-1 c. This test predicts that term
    independently and checks it."""
    rng = np.random.default_rng(400 + seed)
    sc = random_spacecraft(rng)
    sc["eta"] = rng.uniform(0.2, 0.5)
    p, h, eta = pvec(sc), sc["h"], sc["eta"]
    g = z_dynamics_casadi(cm, p, h, eta)
    zdot0, A_ad, _ = (dm(v) for v in g(np.zeros(6), np.zeros(5)))
    A_l, B_l, c_l = (dm(v) for v in cm.linear_model(p, h, eta))
    qdd0 = zdot0.ravel()[3:]
    assert np.allclose(qdd0, c_l.ravel()[3:], rtol=1e-12, atol=0)     # c is the constant acceleration
    I = np.array([[p[0], 0, -p[3]], [0, p[1], 0], [-p[3], 0, p[2]]])
    qs = ca.SX.sym("q", 3)
    v = ca.SX.sym("v", 3)
    S_of = ca.Function("S", [qs], [ca.jacobian(kin_casadi(p[4], qs, v), v)])
    e = 1e-6
    corr = np.zeros((6, 6))
    Minv = np.linalg.inv(I)
    for j in range(3):
        dq = np.zeros(3)
        dq[j] = e
        dS = (dm(S_of(dq)) - dm(S_of(-dq))) / (2 * e)
        corr[3:, j] = -Minv @ (I @ dS) @ qdd0
    diff = A_ad - A_l
    assert np.abs(diff).max() > 0                               # it does differ
    assert np.allclose(diff, corr, rtol=1e-5, atol=1e-9 * np.abs(corr).max())


# ---------------------------------------------------------------- closed loops

def _match(roots, eigs):
    roots, eigs = list(roots), list(eigs)
    worst = 0.0
    for r in roots:
        i = int(np.argmin([abs(r - e) for e in eigs]))
        worst = max(worst, abs(r - eigs[i]) / max(abs(r), 1e-300))
        eigs.pop(i)
    return worst


@pytest.mark.parametrize("seed", range(6))
def test_charpoly_roots_equal_closed_loop_eigenvalues(cm, seed):
    rng = np.random.default_rng(500 + seed)
    sc = random_spacecraft(rng, omega_range=(5e-4, 2e-3))
    p, h, eta = pvec(sc), sc["h"], sc["eta"]
    g = z_dynamics_casadi(cm, p, h, eta)
    _, A, B = (dm(v) for v in g(np.zeros(6), balancing_torque(sc)))   # numeric, not linear_model
    wn = rng.uniform(0.02, 0.1)
    kp, kd, k = sc["Iz"] * wn**2, 2 * 0.7 * wn * sc["Iz"], rng.uniform(-2, 2)
    K = np.array([[0, kp * k, kp, 0, kd * k, kd]])
    eig = np.linalg.eigvals(A + B[:, [0]] @ K)
    roots = np.roots(dm(cm.charpoly_pd(p, h, eta, kp, kd, k)).ravel())
    assert _match(roots, eig) < 1e-6
    # the nutation network (37)-(38), realised in controllable canonical form
    knut, t1, t2 = rng.uniform(10, 1e3), rng.uniform(5, 50), rng.uniform(5, 50)
    An = np.array([[0, 1], [-1 / (t1 * t2), -(t1 + t2) / (t1 * t2)]])
    Bn = np.array([[0], [1]])
    Cn = np.array([[0, knut / (t1 * t2)]])
    Kpd = np.array([[0, 0, kp, 0, 0, kd]])
    Acl = np.block([[A + B[:, [0]] @ Kpd, B[:, [0]] @ Cn],
                    [Bn @ np.array([[0, 1, 0, 0, 0, 0]]), An]])
    eig = np.linalg.eigvals(Acl)
    roots = np.roots(dm(cm.charpoly_nutation(p, h, eta, kp, kd, knut, t1, t2)).ravel())
    assert _match(roots, eig) < 1e-6
    # the combined law: PD on theta + k phi, and the network on phi, at once
    knut = -knut if seed % 2 else knut
    Cn = np.array([[0, knut / (t1 * t2)]])
    Acl = np.block([[A + B[:, [0]] @ K, B[:, [0]] @ Cn],
                    [Bn @ np.array([[0, 1, 0, 0, 0, 0]]), An]])
    eig = np.linalg.eigvals(Acl)
    roots = np.roots(dm(cm.charpoly_combined(p, h, eta, kp, kd, k, knut, t1, t2)).ravel())
    assert _match(roots, eig) < 1e-6


@pytest.mark.parametrize("seed", range(3))
def test_combined_reduces_to_31_and_41(cm, seed):
    """At K_nut = 0 the combined polynomial is (1 + tau1 s)(1 + tau2 s) times
    charpoly_pd; at k = 0 it is charpoly_nutation (any eta)."""
    rng = np.random.default_rng(700 + seed)
    sc = random_spacecraft(rng)
    p, h, eta = pvec(sc), sc["h"], sc["eta"]
    kp, kd, k, knut, t1, t2 = 20.0, 150.0, rng.uniform(-2, 2), rng.uniform(-1e3, 1e3), 30.0, 40.0
    c0 = dm(cm.charpoly_combined(p, h, eta, kp, kd, k, 0.0, t1, t2)).ravel()
    want = np.convolve([t1 * t2, t1 + t2, 1.0], dm(cm.charpoly_pd(p, h, eta, kp, kd, k)).ravel())
    assert _rel_close(c0, want, 1e-12)[0]
    ck = dm(cm.charpoly_combined(p, h, eta, kp, kd, 0.0, knut, t1, t2)).ravel()
    assert _rel_close(ck, dm(cm.charpoly_nutation(p, h, eta, kp, kd, knut, t1, t2)).ravel(),
                      1e-12)[0]


# ---------------------------------------------------------------- Table I

@pytest.mark.parametrize("which", ["casadi", "c"])
def test_table_i_through_generated_functions(cm, clib, which):
    if which == "casadi":
        delta, a, b, gamma = (dm(v).ravel() for v in cm.transfer_polynomials(PAPER_P, 475.0))
    else:
        rc, delta, a, b, gamma = clib.transfer_polynomials(PAPER_P, 475.0)
        assert rc == 0
    top = lambda c: np.sort(np.abs(np.roots(np.trim_zeros(c, "b"))))[::-1]
    assert top(gamma)[0] == pytest.approx(2.78559e-2, abs=5e-8)
    assert top(gamma)[2] == pytest.approx(7.2722e-5, abs=5e-10)
    assert top(delta)[0] == pytest.approx(2.78033e-2, abs=5e-8)
    assert top(a)[0] == pytest.approx(1.44023e-3, abs=5e-9)
    assert top(b)[0] == pytest.approx(1.0271e-4, abs=5e-9)
    assert gamma[-1] == gamma[-2] == 0.0 and a[-1] == a[-2] == 0.0 and b[-1] == 0.0


# ---------------------------------------------------------------- property-based

@st.composite
def spacecraft(draw):
    a = draw(st.floats(10.0, 1e5))
    b = draw(st.floats(10.0, 1e5))
    t = draw(st.floats(0.001, 0.999))
    c = abs(a - b) + t * (a + b - abs(a - b))      # triangle inequality holds
    ang = draw(st.floats(-1.5, 1.5))
    ca_, sa = math.cos(ang), math.sin(ang)
    Ix = ca_**2 * a + sa**2 * c
    Iz = sa**2 * a + ca_**2 * c
    Ixz = -(ca_ * sa * (c - a))
    w0 = draw(st.floats(1e-5, 2e-3))
    h = draw(st.floats(-1e3, 1e3))
    eta = draw(st.floats(-1.0, 1.0))
    return [Ix, b, Iz, Ixz, w0], h, eta


@settings(max_examples=60, deadline=None)
@given(sc=spacecraft(), ang=st.lists(st.floats(-1.2, 1.2), min_size=3, max_size=3),
       w=st.lists(st.floats(-0.1, 0.1), min_size=3, max_size=3))
def test_property_physical_spacecraft_c_equals_casadi(cm, clib, sc, ang, w):
    p, h, eta = sc
    x = np.r_[ang, w, h, eta]
    u = np.array([0.1, 0.01, 0.01, -0.02, 0.03])
    rc, xd = clib.dynamics(p, x, u)
    assert rc == 0
    assert _rel_close(xd, dm(cm.dynamics(p, x, u)), 1e-10)[0]
    rc, A, B, c = clib.linear_model(p, h, eta)
    assert rc == 0 and np.all(np.isfinite(A))
    # the upper half of A is [0 I]
    assert np.array_equal(A[:3], np.hstack([np.zeros((3, 3)), np.eye(3)]))
    rc, coeffs = clib.charpoly_pd(p, h, eta, 10.0, 100.0, 0.5)
    # leading coefficient det(I)
    detI = p[1] * (p[0] * p[2] - p[3] ** 2)
    assert rc == 0 and coeffs[0] == pytest.approx(detI, rel=1e-9)


# ---------------------------------------------------------------- error codes

def test_every_error_code_is_reached(clib):
    E = ERROR_CODES
    assert header_error_codes() == E      # the header defines the contract's codes
    assert E["BM_OK"] == 0 and all(v < 0 for n, v in E.items() if n != "BM_OK")
    p, x, u = list(PAPER_P), [0.1, 0.2, 0.3, 1e-4, 0.0, 7e-5, 475.0, 0.0], [0.0] * 5
    assert clib.dynamics(p, x, u)[0] == E["BM_OK"]
    # NULL pointer
    import ctypes
    out = (ctypes.c_double * 8)(*([1.0] * 8))
    pa = (ctypes.c_double * 5)(*p)
    rc = clib.lib.bm_dynamics(pa, None, pa, out)
    assert rc == E["BM_ERR_NULL"] and list(out) == [0.0] * 8
    # non-finite input, in each argument
    for which in range(3):
        args = [list(p), list(x), list(u)]
        args[which][0] = math.nan
        rc, xd = clib.dynamics(*args)
        assert rc == E["BM_ERR_NONFINITE"] and np.all(xd == 0.0)
    rc, _ = clib.charpoly_pd(p, math.inf, 0.0, 20.0, 150.0, 1.0)
    assert rc == E["BM_ERR_NONFINITE"]
    # inertia: not positive definite, and triangle inequality
    rc, xd = clib.dynamics([1.0, 1.0, 1.0, 2.0, 1e-4], x, u)
    assert rc == E["BM_ERR_INERTIA"] and np.all(xd == 0.0)
    rc, xd = clib.dynamics([1.0, 3.0, 1.0, 0.0, 1e-4], x, u)
    assert rc == E["BM_ERR_INERTIA"]
    # outside the documented ranges (derive/model/validity.py)
    rc, xd = clib.dynamics([-1.0, 1.0, 1.0, 0.0, 1e-4], x, u)
    assert rc == E["BM_ERR_RANGE"] and np.all(xd == 0.0)
    rc, xd = clib.dynamics([1e154, 1e154, 1e154, 0.0, 1e-4], x, u)
    assert rc == E["BM_ERR_RANGE"] and np.all(xd == 0.0)
    rc, A, B, c = clib.linear_model([1.0, 1.0, 5.0, 0.0, 1e-4], 1.0, 0.0)
    assert rc == E["BM_ERR_INERTIA"] and not A.any() and not B.any() and not c.any()
    # Euler-angle singularity
    xs = list(x)
    xs[1] = math.pi / 2
    rc, xd = clib.dynamics(p, xs, u)
    assert rc == E["BM_ERR_SINGULAR"] and np.all(xd == 0.0)
    # finite inputs whose result would overflow are outside the ranges now;
    # BM_ERR_OVERFLOW stays as a defensive check (tests/test_validity.py shows
    # it is not reached inside the ranges)
    xo = list(x)
    xo[3], xo[4], xo[5] = 1e200, 1e200, 1e200
    rc, xd = clib.dynamics(p, xo, u)
    assert rc == E["BM_ERR_RANGE"] and np.all(xd == 0.0)
