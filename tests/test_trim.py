"""The closed-loop equilibrium (derive.analysis.loops.trim) against independent truths:
the generated dynamics_full evaluated at the trim, the report's roll offset
of the secular term, the constant torques c of linear_model_full, central
finite differences, the physics of a pitch torque, a long nonlinear
simulation of the closed loop."""
import math

import casadi as ca
import numpy as np
import pytest

from derive.analysis.plant import config
from derive.analysis.loops import trim
from derive.errors import NumericalError

CASES = [("paper", 0.0, (0.0, 0.0, 0.0)), ("paper", 1.0, (0.0, 0.0, 0.0)),
         ("paper", 1.0, (1e-6, -2e-6, 0.0)), ("leo_small", 0.0, (0.0, 0.0, 0.0)),
         ("leo_small", 1.0, (0.0, 1e-7, 0.0))]


def _pf(sc, gg):
    return sc.pf[:7] + [gg]


@pytest.mark.parametrize("name, gg, T", CASES)
def test_trim_is_a_rest_of_dynamics_full(cm, name, gg, T):
    sc = config.example(name)
    tr = trim.trim(_pf(sc, gg), sc.h, sc.eta, T, sc.design)
    xdot = np.array(cm.dynamics_full(_pf(sc, gg), tr.x, tr.u)).ravel()
    w0 = sc.omega_0
    scaled = np.concatenate([xdot[:3] / w0, xdot[3:6] / w0**2])
    assert np.max(np.abs(scaled)) <= tr.tolerance
    # the command is the combined law (25)-(27) at rest, KP (theta + k phi) (no rates,
    # the network's DC gain is 0), and the body torque the one given
    # (theta + k phi nearly cancels: the rounding of the two terms, 16 units)
    cancel = 16 * np.finfo(float).eps * abs(sc.kp) * (abs(tr.x[2]) + abs(sc.k * tr.x[1]))
    assert tr.u[0] == pytest.approx(sc.kp * (tr.x[2] + sc.k * tr.x[1]), rel=1e-12, abs=cancel)
    assert tr.u[2:] == pytest.approx(T, abs=0)
    assert xdot[6] == tr.u[0] == tr.hdot


def test_paper_trim_is_the_reports_roll_offset():
    """gg = 0, no torque: the roll offset of the secular term the report names,
    phi = Ixz omega_0 / (h + (Iz - Ix) omega_0) (first order; the nonlinear
    trim differs by O(phi^2)), pitch -k phi (the wheel at rest), an equilibrium."""
    sc = config.example("paper")
    tr = trim.trim(_pf(sc, 0.0), sc.h, sc.eta, (0, 0, 0), sc.design)
    phi = sc.Ixz * sc.omega_0 / (sc.h + (sc.Iz - sc.Ix) * sc.omega_0)
    assert tr.x[1] == pytest.approx(phi, rel=10 * phi)
    assert tr.x[2] == pytest.approx(-sc.k * tr.x[1], rel=1e-12)
    assert tr.equilibrium and tr.hdot == 0.0


@pytest.mark.parametrize("name, gg", [("paper", 0.0), ("paper", 1.0), ("leo_small", 1.0)])
def test_torque_cancelling_c_holds_the_orbit_frame(cm, name, gg):
    """The body torque that cancels the constant term c of linear_model_full
    (symbolic) makes the orbit frame the trim; the poles about it (h held)
    are the roots of charpoly_combined_full."""
    sc = config.example(name)
    pf = _pf(sc, gg)
    A, B, c = (np.array(M) for M in cm.linear_model_full(pf, sc.h, sc.eta))
    T = -np.linalg.solve(B[3:6, 2:5], c.ravel()[3:6])
    loop = trim.linear_model_trim(pf, sc.h, sc.eta, T, sc.design)
    assert np.max(np.abs(loop.trim.attitude)) <= 1e-15
    assert loop.trim.equilibrium
    coeffs = np.array(cm.charpoly_combined_full(pf, sc.h, sc.eta, sc.kp, sc.kd, sc.k,
                                                sc.knut, sc.tau1, sc.tau2)).ravel()
    want = sorted(np.roots(coeffs), key=lambda z: (-abs(z), z.imag))
    got = loop.poles_h_held
    for z in want:
        assert min(abs(np.array(got) - z)) <= 1e-9 * abs(z)


@pytest.mark.parametrize("name, gg", [("paper", 1.0), ("leo_small", 1.0)])
def test_linear_model_trim_equals_finite_differences(cm, name, gg):
    sc = config.example(name)
    pf = _pf(sc, gg)
    loop = trim.linear_model_trim(pf, sc.h, sc.eta, sc.torque, sc.design)
    x0, u0 = np.array(loop.trim.x), np.array(loop.trim.u)
    f = lambda x, u: np.array(cm.dynamics_full(pf, x, u)).ravel()
    scale_x = np.array([1e-4] * 3 + [sc.omega_0] * 3 + [abs(sc.h), 0.1])
    scale_u = np.array([1e-3 * sc.kp, 1e-3] + [1e-3 * sc.kp] * 3)
    for M, x_or_u, scale in ((loop.A, 0, scale_x), (loop.B, 1, scale_u)):
        for j, sj in enumerate(scale):
            e = np.zeros(sj.size if np.ndim(sj) else len(scale))
            d = 1e-5 * sj
            e[j] = d
            if x_or_u == 0:
                col = (f(x0 + e, u0) - f(x0 - e, u0)) / (2 * d)
            else:
                col = (f(x0, u0 + e) - f(x0, u0 - e)) / (2 * d)
            tol = 1e-6 * np.max(np.abs(M[:, j])) + 1e-9 * np.max(np.abs(col)) + 1e-300
            assert np.max(np.abs(M[:, j] - col)) <= tol, (j, M[:, j], col)


def test_pitch_torque_has_no_equilibrium_and_the_wheel_takes_it():
    """Without gravity gradient nothing but the wheel takes up a torque about
    the orbit normal: at rest, the momentum balance along the body rate w gives
    h_dot (e_z . w) = T . w, so the momentum drifts at T . w / wz."""
    sc = config.example("paper")
    T = np.array([0.0, 0.0, 1e-3])
    tr = trim.trim(_pf(sc, 0.0), sc.h, sc.eta, T, sc.design)
    w = np.array(tr.x[3:6])
    assert not tr.equilibrium
    assert tr.hdot == pytest.approx(T @ w / w[2], rel=1e-9)


def test_orbit_normal_torque_enters_as_an_orbit_frame_torque():
    """An orbit-normal torque Tn in the orbit frame is Tn C_bo e_z in the body:
    the same trim as the body torque Tn w / omega_0 at that trim."""
    sc = config.example("paper")
    tn = 1e-4
    a = trim.trim(_pf(sc, 1.0), sc.h, sc.eta, (0, 0, 0), sc.design, orbit_normal_torque=tn)
    b = trim.trim(_pf(sc, 1.0), sc.h, sc.eta, tuple(tn * np.array(a.x[3:6]) / sc.omega_0),
                  sc.design)
    assert a.attitude == pytest.approx(b.attitude, rel=1e-9, abs=1e-20)


def test_no_trim_raises_numerical_error():
    """A roll torque the gyroscopic stiffness h omega_0 cannot hold near the
    orbit frame (it would need a roll of ~30 rad)."""
    sc = config.example("paper")
    with pytest.raises(NumericalError, match="trim: no equilibrium found"):
        trim.trim(_pf(sc, 0.0), sc.h, sc.eta, (0.0, 1.0, 0.0), sc.design)


def test_momentum_conserved_without_gravity_gradient():
    """With h a state, gg = 0 and no torque, the inertial angular momentum is
    conserved: the momentum mode is at s = 0 and the orbit-rate pair at
    +-i omega_0 exactly (roots of the exact characteristic polynomial)."""
    sc = config.example("paper")
    loop = trim.linear_model_trim(_pf(sc, 0.0), sc.h, sc.eta, (0, 0, 0), sc.design)
    slow = [z for z in loop.poles if abs(z) < 2 * sc.omega_0]
    assert sorted(loop.names[loop.poles.index(z)] for z in slow) == \
        ["momentum", "orbit-rate", "orbit-rate"]
    for z in slow:
        assert abs(z.real) <= 1e-20
        assert abs(abs(z.imag) - (sc.omega_0 if z.imag else 0)) <= 1e-15


def _closed_loop_integrator(cm, pf, design, t_end, n):
    """CVODES over the closed loop of dynamics_full and the combined law
    (25)-(27) + (37)-(38), the law written here independently of
    derive.model.laws: the network (37) as tau1 tau2 a'' + (tau1 + tau2) a' + a
    = phi with output K_nut a', the PD on the exact angle rates."""
    x = ca.SX.sym("x", 8)
    a = ca.SX.sym("a", 2)                       # a, a'
    rates = cm.dynamics_full(pf, x, ca.DM.zeros(5))
    th, ph = x[2], x[1]
    thd, phd = rates[2], rates[1]
    t1, t2 = design.tau1, design.tau2
    add = (ph - (t1 + t2) * a[1] - a[0]) / (t1 * t2)
    hdot = design.kp * (th + design.k * ph) + design.kd * (thd + design.k * phd) \
        + design.knut * a[1]
    xdot = cm.dynamics_full(pf, x, ca.vertcat(hdot, 0, 0, 0, 0))
    ode = ca.vertcat(xdot, a[1], add)
    grid = np.linspace(0, t_end, n)[1:]
    return ca.integrator("cl", "cvodes", {"x": ca.vertcat(x, a), "ode": ode}, 0.0, grid,
                         {"abstol": 1e-14, "reltol": 1e-10, "max_num_steps": 200000})


def test_long_simulation_settles_at_the_trim(cm):
    """Fly the closed loop (dynamics_full, the law realised independently here)
    from the orbit frame for ten orbit-rate periods. The nutation, pitch and
    network modes die out; the orbit-rate pair is undamped (about the trim it
    sits on the imaginary axis), so the attitude oscillates about the trim at
    the orbit rate with an amplitude of the offset: its mean over the last
    eight whole periods is the trim (to the second-order size of the motion,
    offset^2)."""
    sc = config.example("leo_small")
    pf = _pf(sc, 0.0)
    tr = trim.trim(pf, sc.h, sc.eta, (0, 0, 0), sc.design)
    period = 2 * math.pi / sc.omega_0
    per = 200
    F = _closed_loop_integrator(cm, pf, sc.design, 10 * period, 10 * per + 1)
    x0 = np.concatenate([[0, 0, 0, 0, 0, sc.omega_0, sc.h, sc.eta], [0, 0]])
    X = np.array(F(x0=x0)["xf"]).T
    last = X[-8 * per:, :3]
    mean = last.mean(axis=0)
    size = np.max(np.abs(tr.attitude))
    assert np.max(np.abs(mean - np.array(tr.attitude))) <= size**2
    # and it does not settle: the orbit-rate oscillation keeps the offset's amplitude
    assert np.max(np.abs(last[:, 1] - tr.x[1])) >= 0.1 * size
