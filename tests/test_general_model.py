"""The general model: full inertia tensor, gravity gradient.

Truth here is independent of the code under test: a numpy model of the
rigid body with its pivoted wheel written in this file (exact Euler-angle
kinematics, the full tensor, 3 omega_0^2 r x (I r)), CasADi's algorithmic
derivatives and central finite differences of the emitted C, eigenvalues of
closed-loop matrices, eigenvalues of the inertia tensor, exact arithmetic.
"""
import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from support import cbuild
from support.physical import Rx, Ry, Rz, body_rate, extreme_bodies, random_spacecraft
from test_generated_code import _match, _rel_close, kin_casadi

TABLE_I = dict(Ix=17581.0, Iy=16533.0, Iz=3529.0, Ixz=482.0, omega_0=7.2722e-5, h=475.0)


def dm(v):
    return np.array(v, dtype=float)


def full_tensor(Ix, Iy, Iz, Ixy, Ixz, Iyz):
    return np.array([[Ix, -Ixy, -Ixz], [-Ixy, Iy, -Iyz], [-Ixz, -Iyz, Iz]])


def random_full(rng, omega_range=(1e-4, 2e-3), gg=1.0):
    """A spacecraft with all three products of inertia: principal moments
    that satisfy the triangle inequality, turned by a random rotation."""
    sc = random_spacecraft(rng, omega_range)
    lam = np.linalg.eigvalsh(full_tensor(sc["Ix"], sc["Iy"], sc["Iz"], 0, sc["Ixz"], 0))
    # a moderate turn keeps yaw, roll, pitch recognisable
    ang = rng.uniform(-0.3, 0.3, 3)
    R = Rx(ang[0]) @ Ry(ang[1]) @ Rz(ang[2])
    I = R @ np.diag(lam) @ R.T
    pf = [I[0, 0], I[1, 1], I[2, 2], -I[0, 1], -I[0, 2], -I[1, 2], sc["omega_0"], gg]
    return pf, sc["h"], sc["eta"]


def numpy_xdot(pf, x, u):
    """The general model written independently: exact kinematics
    w = e_x psi' + Rx e_y phi' + Rx Ry e_z theta' + C_bo (0, 0, w0), Euler's
    equation I w' + d(h a)/dt + w x (I w + h a) = T + gg 3 w0^2 r x (I r),
    a = (sin eta, 0, cos eta), r = C_bo e_x."""
    Ix, Iy, Iz, Ixy, Ixz, Iyz, w0, gg = pf
    psi, phi, theta, wx, wy, wz, h, eta = x
    hdot, etadot, Tx, Ty, Tz = u
    I = full_tensor(Ix, Iy, Iz, Ixy, Ixz, Iyz)
    C = Rx(psi) @ Ry(phi) @ Rz(theta)
    e = np.eye(3)
    S = np.column_stack([e[0], Rx(psi) @ e[1], Rx(psi) @ Ry(phi) @ e[2]])
    w = np.array([wx, wy, wz])
    qd = np.linalg.solve(S, w - C @ (w0 * e[2]))
    a = np.array([math.sin(eta), 0.0, math.cos(eta)])
    da = np.array([math.cos(eta), 0.0, -math.sin(eta)])
    r = C @ e[0]
    T = np.array([Tx, Ty, Tz]) + gg * 3 * w0**2 * np.cross(r, I @ r)
    wd = np.linalg.solve(I, T - hdot * a - h * etadot * da - np.cross(w, I @ w + h * a))
    return np.r_[qd, wd, hdot, etadot]


def holding_torque(pf, h, eta):
    """Body torque that makes the orbit frame an equilibrium (numpy): at rest
    in the orbit frame w = (0, 0, w0), w' = 0, so T = w x (I w + h a) minus
    the gravity-gradient torque at zero attitude."""
    Ix, Iy, Iz, Ixy, Ixz, Iyz, w0, gg = pf
    I = full_tensor(Ix, Iy, Iz, Ixy, Ixz, Iyz)
    w = np.array([0.0, 0.0, w0])
    a = np.array([math.sin(eta), 0.0, math.cos(eta)])
    e = np.eye(3)
    return np.cross(w, I @ w + h * a) - gg * 3 * w0**2 * np.cross(e[0], I @ e[0])


def z_dynamics_full(cm, pf, h, eta):
    """z' = g(z, u) from dynamics_full (as test_generated_code does for dynamics)."""
    z = ca.SX.sym("z", 6)
    u = ca.SX.sym("u", 5)
    q, qd = z[0:3], z[3:6]
    w = kin_casadi(pf[6], q, qd)
    xdot = cm.dynamics_full(ca.DM(pf), ca.vertcat(q, w, h, eta), u)
    S = ca.jacobian(w, qd)
    qdd = ca.solve(S, xdot[3:6] - ca.jtimes(w, q, qd))
    zdot = ca.vertcat(xdot[0:3], qdd)
    return ca.Function("g", [z, u], [zdot, ca.jacobian(zdot, z), ca.jacobian(zdot, u)])


# ---------------------------------------------------------------- the model

@pytest.mark.parametrize("seed", range(4))
def test_dynamics_full_equals_independent_numpy_model(cm, clib, seed):
    rng = np.random.default_rng(1000 + seed)
    pf, h, eta = random_full(rng, gg=[1.0, 0.0, 0.37, 1.0][seed])
    worst = 0.0
    for _ in range(20):
        x = np.r_[rng.uniform(-0.8, 0.8, 3), rng.uniform(-0.05, 0.05, 3), h, eta]
        u = rng.normal(0, 1, 5) * [1.0, 0.01, 0.1, 0.1, 0.1]
        want = numpy_xdot(pf, x, u)
        got = dm(cm.dynamics_full(pf, x, u)).ravel()
        worst = max(worst, np.max(np.abs(got - want)) / np.max(np.abs(want)))
        rc, xc = clib.dynamics_full(pf, x, u)
        assert rc == 0
        ok, err = _rel_close(xc, got, 1e-12)
        assert ok, err
    assert worst < 1e-12


def test_gravity_gradient_roll_torque_at_zero_attitude(cm):
    """Paper's spacecraft, orbit frame: gg = 1 adds the torque 3 w0^2 e_x x (I e_x)
    = 3 w0^2 Ixz about roll (independent cross product), seen through I w'."""
    t = TABLE_I
    I = full_tensor(t["Ix"], t["Iy"], t["Iz"], 0.0, t["Ixz"], 0.0)
    gg_torque = 3 * t["omega_0"]**2 * np.cross([1.0, 0, 0], I @ [1.0, 0, 0])
    assert np.allclose(gg_torque, [0.0, 3 * t["omega_0"]**2 * t["Ixz"], 0.0], rtol=1e-15,
                       atol=0)
    x = [0, 0, 0, 0, 0, t["omega_0"], t["h"], 0.0]
    pf = lambda gg: [t["Ix"], t["Iy"], t["Iz"], 0.0, t["Ixz"], 0.0, t["omega_0"], gg]
    dw = dm(cm.dynamics_full(pf(1.0), x, [0] * 5)).ravel()[3:6] - \
        dm(cm.dynamics_full(pf(0.0), x, [0] * 5)).ravel()[3:6]
    torque = I @ dw
    assert np.allclose(torque, gg_torque, rtol=1e-9, atol=1e-12 * abs(gg_torque[1]))
    assert torque[1] == pytest.approx(3 * t["omega_0"]**2 * t["Ixz"], rel=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_paper_case_reduces_to_the_paper_functions(cm, clib, seed):
    """At Ixy = Iyz = gg = 0 each general function equals the paper's."""
    rng = np.random.default_rng(1100 + seed)
    sc = random_spacecraft(rng)
    p = [sc["Ix"], sc["Iy"], sc["Iz"], sc["Ixz"], sc["omega_0"]]
    pf = [sc["Ix"], sc["Iy"], sc["Iz"], 0.0, sc["Ixz"], 0.0, sc["omega_0"], 0.0]
    h, eta = sc["h"], sc["eta"]
    for _ in range(10):
        x = np.r_[rng.uniform(-0.8, 0.8, 3), rng.uniform(-0.05, 0.05, 3), h, eta]
        u = rng.normal(0, 1, 5)
        assert _rel_close(dm(cm.dynamics_full(pf, x, u)), dm(cm.dynamics(p, x, u)), 1e-13)[0]
        assert _rel_close(clib.dynamics_full(pf, x, u)[1], clib.dynamics(p, x, u)[1],
                          1e-13)[0]
    for a, b in zip(cm.linear_model_full(pf, h, eta), cm.linear_model(p, h, eta)):
        assert _rel_close(dm(a), dm(b), 1e-12)[0]
    gains = (20.0, 150.0, rng.uniform(-2, 2), rng.uniform(-1e3, 1e3), 30.0, 40.0)
    a = dm(cm.charpoly_combined_full(pf, h, eta, *gains))
    b = dm(cm.charpoly_combined(p, h, eta, *gains))
    assert _rel_close(a, b, 1e-11)[0]


# ---------------------------------------------------------------- linearization

@pytest.mark.parametrize("seed", range(4))
def test_ad_and_fd_linearization_match_linear_model_full(cm, clib, seed):
    rng = np.random.default_rng(1200 + seed)
    pf, h, eta = random_full(rng)
    if seed == 0:
        eta = 0.0
    u0 = np.r_[0.0, 0.0, holding_torque(pf, h, eta)]
    g = z_dynamics_full(cm, pf, h, eta)
    zdot0, A_ad, B_ad = (dm(v) for v in g(np.zeros(6), u0))
    assert np.abs(zdot0).max() < 1e-15           # the orbit frame, held by u0
    A_l, B_l, c_l = (dm(v) for v in cm.linear_model_full(pf, h, eta))
    assert np.allclose(A_ad, A_l, rtol=1e-9, atol=1e-12 * np.abs(A_l).max())
    assert np.allclose(B_ad, B_l, rtol=1e-9, atol=1e-12 * np.abs(B_l).max())
    assert np.allclose(B_l @ u0 + c_l.ravel(), 0.0, atol=1e-15)   # c: the constant torques
    assert np.abs(c_l).max() > 0

    orbit = {"omega_0": pf[6]}

    def g_fd(z):
        """z' from the C bm_dynamics_full, the rates mapped by the numpy
        kinematics of tests/physical.py: q'' = S^-1 (w' - (dw/dq) q')."""
        q, qd = z[:3], z[3:]
        rc, xd = clib.dynamics_full(pf, np.r_[q, body_rate(orbit, q, qd), h, eta], u0)
        assert rc == 0
        e = 1e-6
        dw = lambda dq, dqd: (body_rate(orbit, q + e * dq, qd + e * dqd)
                              - body_rate(orbit, q - e * dq, qd - e * dqd)) / (2 * e)
        S = np.column_stack([dw(0 * c, c) for c in np.eye(3)])
        return np.r_[xd[:3], np.linalg.solve(S, xd[3:6] - dw(qd, 0 * qd))]
    step = 1e-6
    A_fd = np.column_stack([(g_fd(step * c) - g_fd(-step * c)) / (2 * step) for c in np.eye(6)])
    assert np.allclose(A_fd, A_l, rtol=1e-5, atol=1e-7 * np.abs(A_l).max())


@pytest.mark.parametrize("seed", range(4))
def test_charpoly_combined_full_roots_equal_closed_loop_eigenvalues(cm, clib, seed):
    rng = np.random.default_rng(1300 + seed)
    pf, h, eta = random_full(rng, omega_range=(5e-4, 2e-3))
    g = z_dynamics_full(cm, pf, h, eta)
    _, A, B = (dm(v) for v in g(np.zeros(6), np.r_[0.0, 0.0, holding_torque(pf, h, eta)]))
    wn = rng.uniform(0.02, 0.1)
    kp, kd, k = pf[2] * wn**2, 2 * 0.7 * wn * pf[2], rng.uniform(-2, 2)
    knut, t1, t2 = rng.uniform(-1e3, 1e3), rng.uniform(5, 50), rng.uniform(5, 50)
    K = np.array([[0, kp * k, kp, 0, kd * k, kd]])
    An = np.array([[0, 1], [-1 / (t1 * t2), -(t1 + t2) / (t1 * t2)]])
    Bn = np.array([[0], [1]])
    Cn = np.array([[0, knut / (t1 * t2)]])
    Acl = np.block([[A + B[:, [0]] @ K, B[:, [0]] @ Cn],
                    [Bn @ np.array([[0, 1, 0, 0, 0, 0]]), An]])
    coeffs = dm(cm.charpoly_combined_full(pf, h, eta, kp, kd, k, knut, t1, t2)).ravel()
    assert _match(np.roots(coeffs), np.linalg.eigvals(Acl)) < 1e-6
    assert coeffs[0] == pytest.approx(np.linalg.det(full_tensor(*pf[:6])) * t1 * t2, rel=1e-12)
    rc, cc = clib.charpoly_combined_full(pf, h, eta, kp, kd, k, knut, t1, t2)
    assert rc == 0 and _rel_close(cc, coeffs, 1e-10)[0]
    rc, *lm = clib.linear_model_full(pf, h, eta)
    assert rc == 0
    for a, b in zip(lm, cm.linear_model_full(pf, h, eta)):
        assert _rel_close(a, dm(b), 1e-12)[0]


@pytest.mark.slow
def test_emitted_charpoly_is_the_closed_loop_determinant(derivation):
    """The emitted (unexpanded) coefficients of charpoly_combined_full equal
    ``den det(P + g row / den)`` of the law's feedback row, SymPy's own
    determinant, in exact arithmetic at a rational point."""
    from derive.model import laws
    from derive.model.symbols import s
    d = derivation
    rng = np.random.default_rng(7)
    syms = sorted(set().union(*(c.free_symbols for c in d.cl_comb_full)), key=str)
    vals = {v: sp.Rational(int(rng.integers(1, 400)), int(rng.integers(1, 9))) for v in syms}
    row, den = (x.xreplace(vals) for x in laws.feedback_row("combined"))
    closed = d.P_full.xreplace(vals) * den + d.g_full.xreplace(vals) * row
    want = sp.Poly(sp.cancel(closed.det(method="berkowitz") / den**2), s).all_coeffs()
    got = [sp.expand(c.xreplace(vals)) for c in d.cl_comb_full]
    assert [sp.simplify(a - b) for a, b in zip(got, want)] == [0] * 9


# ---------------------------------------------------------------- symbolic reduction

@pytest.mark.slow
def test_general_derivation_reduces_exactly_to_the_paper_model(derivation):
    """Derived once in general and substituted, the residual of (3) and the
    linear model (8)-(10) equal the paper's model derived directly (the
    paper's inertia (1), no gravity gradient): symbolic subtraction is 0."""
    from derive.model import euler, linearize
    from derive.model.symbols import PAPER_CASE
    d = derivation
    direct = euler.euler_residual()
    assert (d.residual_full.xreplace(PAPER_CASE) - direct).applyfunc(sp.expand).is_zero_matrix
    lin = linearize.linearize(linearize.implicit_equations())
    for name in ("M", "D", "K", "G", "c"):
        diff = getattr(d.lin_full, name).xreplace(PAPER_CASE) - getattr(lin, name)
        assert diff.applyfunc(sp.expand).is_zero_matrix, name
    assert (d.lin_full.K - lin.K).applyfunc(sp.expand) != sp.zeros(3)   # gg, Ixy, Iyz enter


# ---------------------------------------------------------------- validity

def _eig_verdict(I):
    lam = np.linalg.eigvalsh(I)
    definite = lam[0] > 0
    triangle = all(lam[i] <= lam[j] + lam[k] for i, j, k in ((0, 1, 2), (1, 0, 2), (2, 0, 1)))
    return definite, triangle


def test_full_tensor_rules_equal_eigenvalue_conditions():
    """The eigenvalue-free rules (characteristic-polynomial coefficients of I
    and of (tr I / 2) E - I) give the same verdict as the eigenvalues, on
    sampled tensors on both sides of each boundary."""
    from derive.model import validity
    from derive.model.symbols import Ix, Iy, Iz, Ixy, Ixz, Iyz
    definite, triangle, _ = validity.full_tensor_rules()
    f_def = sp.lambdify((Ix, Iy, Iz, Ixy, Ixz, Iyz), definite)
    f_tri = sp.lambdify((Ix, Iy, Iz, Ixy, Ixz, Iyz), triangle)
    rng = np.random.default_rng(11)
    seen = {(a, b): 0 for a in (True, False) for b in (True, False)}
    for _ in range(4000):
        lam = rng.uniform(-0.3, 1.0, 3) * rng.uniform(1, 1e4)
        if rng.uniform() < 0.5:
            lam = np.abs(lam)
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        I = Q @ np.diag(lam) @ Q.T
        I = (I + I.T) / 2
        lam = np.linalg.eigvalsh(I)
        if min(abs(lam[0]), abs(lam[2] - lam[0] - lam[1])) < 1e-6 * np.abs(lam).max():
            continue                            # too close to a boundary for floats
        args = (I[0, 0], I[1, 1], I[2, 2], -I[0, 1], -I[0, 2], -I[1, 2])
        want_def, want_tri = _eig_verdict(I)
        assert bool(f_def(*args)) == want_def
        if want_def:
            assert bool(f_tri(*args)) == want_tri
            seen[(want_def, want_tri)] += 1
        else:
            seen[(False, want_tri)] += 1
    assert seen[(True, True)] > 100 and seen[(True, False)] > 100 and \
        seen[(False, True)] + seen[(False, False)] > 100


def test_full_guards_in_c_and_python(cm, clib):
    from derive.errors import InputError
    from derive.model import validity
    E = cbuild.ERROR_CODES
    t = TABLE_I
    good = [t["Ix"], t["Iy"], t["Iz"], 10.0, t["Ixz"], -5.0, t["omega_0"], 1.0]
    x = [0, 0, 0, 0, 0, t["omega_0"], t["h"], 0.0]
    assert clib.dynamics_full(good, x, [0] * 5)[0] == E["BM_OK"]
    cases = [  # (change, code)
        ({5: 1e4}, "BM_ERR_INERTIA"),       # Iyz: not positive definite (Iy Iz < Iyz^2)
        ({1: 25000.0}, "BM_ERR_INERTIA"),   # Iy > Ix + Iz: breaks the triangle inequality
        ({7: 2.0}, "BM_ERR_RANGE"),         # gg outside [0, 1]
        ({3: 2e8}, "BM_ERR_RANGE"),         # |Ixy| > BM_I_MAX
    ]
    for change, code in cases:
        pf = list(good)
        for i, v in change.items():
            pf[i] = v
        assert clib.dynamics_full(pf, x, [0] * 5)[0] == E[code], change
        assert clib.linear_model_full(pf, t["h"], 0.0)[0] == E[code], change
        assert validity.call_code(cm.dynamics_full, (pf, x, [0] * 5)) == code
        with pytest.raises(InputError, match="dynamics_full"):
            validity.check_call(cm.dynamics_full, pf, x, [0] * 5)
    # the product of inertia that breaks the triangle inequality of the full tensor
    # while its diagonal alone satisfies Iy <= Ix + Iz
    pf = [10.0, 10.0, 10.0, 0.0, 0.0, 9.9, 1e-3, 0.0]
    lam = np.linalg.eigvalsh(full_tensor(*pf[:6]))
    assert lam[2] > lam[0] + lam[1]
    assert clib.dynamics_full(pf, x, [0] * 5)[0] == E["BM_ERR_INERTIA"]


@pytest.mark.slow
@pytest.mark.parametrize("precision", ["double", "float"])
def test_full_functions_never_overflow_at_the_corners(clibs, precision):
    """The general functions at extreme legal bodies (principal moments from
    BM_I_MIN to BM_I_MAX, turned about all three axes), both orbit-rate ends,
    gg = 1, and every other input at +-its bound: BM_OK with finite outputs
    (float may refuse, as BM_ERR_INERTIA, bodies whose principal moments it
    cannot resolve)."""
    from derive.model import validity
    C = {c.name: c.value for c in validity.CONSTANTS}
    m = clibs[precision]
    E = cbuild.ERROR_CODES
    H, T, R, A = C["BM_H_MAX"], C["BM_TORQUE_MAX"], C["BM_RATE_MAX"], C["BM_ANGLE_MAX"]
    n = 0
    for tensor, ill, _ in extreme_bodies(C["BM_I_MIN"], C["BM_I_MAX"], ((1.0, 1.0, 1.5),)):
        allowed = {E["BM_OK"]} | ({E["BM_ERR_INERTIA"], E["BM_ERR_RANGE"]}
                                  if precision == "float" and ill else set())
        for w0 in (C["BM_OMEGA0_MIN"], C["BM_OMEGA0_MAX"]):
            pf = [*tensor, w0, 1.0]
            for h, eta in ((-H, -1.0), (H, 1.0), (1e-9 * H, 0.0)):
                rc, *outs = m.linear_model_full(pf, h, eta)
                assert rc in allowed and all(np.all(np.isfinite(o)) for o in outs), (pf, h)
                for g in ((1e6, 1e8, 1e4, 1e10, 1e-6, 1e6), (-1e6, -1e8, -1e4, -1e10, 1e6,
                                                             1e-6)):
                    rc, c = m.charpoly_combined_full(pf, h, eta, *g)
                    assert rc in allowed and np.all(np.isfinite(c)), (pf, h, g)
                    n += 1
            for sg in ((1, 1, 1, 1, 1, 1), (-1, 1, -1, 1, -1, 1), (1, -1, -1, -1, 1, 1)):
                x = [A * sg[0], 1.0 * sg[1], A * sg[2], R * sg[3], R * sg[4], R * sg[5],
                     H * sg[0], sg[1]]
                u = [T * sg[5], R * sg[4], T * sg[3], T * sg[2], T * sg[1]]
                rc, xd = m.dynamics_full(pf, x, u)
                assert rc in allowed and np.all(np.isfinite(xd)), (pf, x, u)
    assert n == 4 * 2 * 2 * 3 * 2
