"""The pieces of the Basilisk cross-check (derive/analysis/sim/validate.py) that
need no Basilisk: the state mapping, the motor-torque mapping, the decay-rate
fit, the verdicts of the table. The comparison itself runs in make validate.

Truth here is built independently: rotations from the axis-angle formula and
the products of tests/physical.py, the gyrostat's Euler equation solved with
numpy, synthetic damped sinusoids."""
import math

import numpy as np
import pytest

from derive.analysis.plant import config
from derive.analysis.sim import validate as v
from derive.errors import InputError
from generated import casadi_model as cm
from support.physical import Rx, Ry, Rz

RNG = np.random.default_rng(20021)


def _axis_angle(e, angle):
    """Frame rotation by ``angle`` about the unit axis ``e`` (Rodrigues)."""
    e = np.asarray(e, float) / np.linalg.norm(e)
    ex = np.array([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])
    return math.cos(angle) * np.eye(3) + (1 - math.cos(angle)) * np.outer(e, e) \
        - math.sin(angle) * ex


def test_mrp_dcm_is_the_axis_angle_rotation():
    """sigma = tan(Phi / 4) e is the frame rotation by Phi about e."""
    for _ in range(50):
        e = RNG.normal(size=3)
        e /= np.linalg.norm(e)
        angle = RNG.uniform(-math.pi, math.pi)
        C = _axis_angle(e, angle)
        assert np.allclose(v.mrp_dcm(math.tan(angle / 4) * e), C, atol=1e-14)


def test_mrp_round_trip_and_shadow_set():
    for _ in range(50):
        s = RNG.normal(size=3)
        s *= RNG.uniform(0.0, 1.0) / np.linalg.norm(s)
        assert np.allclose(v.dcm_mrp(v.mrp_dcm(s)), s, atol=1e-13)
        # the shadow set -s / |s|^2 is the same attitude; the inverse gives |sigma| <= 1
        shadow = -s / float(s @ s)
        assert np.allclose(v.mrp_dcm(shadow), v.mrp_dcm(s), atol=1e-12)
        assert np.allclose(v.dcm_mrp(v.mrp_dcm(shadow)), s, atol=1e-12)


def test_euler_dcm_is_rx_ry_rz_and_inverts():
    """C_bo = R_x(psi) R_y(phi) R_z(theta), the frame rotations of the spec."""
    for _ in range(50):
        a = np.array([RNG.uniform(-3.1, 3.1), RNG.uniform(-1.5, 1.5), RNG.uniform(-3.1, 3.1)])
        C = Rx(a[0]) @ Ry(a[1]) @ Rz(a[2])
        assert np.allclose(v.euler_dcm(a), C, atol=1e-15)
        assert np.allclose(v.dcm_euler(C), a, atol=1e-12)


def test_orbit_frame_turns_at_omega_0_about_pitch():
    """Along a circular orbit the frame of orbit_dcm turns at +omega_0 about
    its own z axis (the model's orbit frame), yaw x along the radius."""
    w0, rad, dt = 1.1e-3, 6.9e6, 1e-3
    pos = lambda t: rad * np.array([math.cos(w0 * t), math.sin(w0 * t), 0.0])
    vel = lambda t: rad * w0 * np.array([-math.sin(w0 * t), math.cos(w0 * t), 0.0])
    t = 123.0
    C0, C1 = v.orbit_dcm(pos(t), vel(t)), v.orbit_dcm(pos(t + dt), vel(t + dt))
    W = (C0 - C1) @ C0.T / dt               # C' = -[w x] C for a frame rotation
    w = np.array([W[2, 1], W[0, 2], W[1, 0]])
    assert np.allclose(w, [0.0, 0.0, w0], rtol=1e-6, atol=1e-12)
    assert np.allclose(C0[0], pos(t) / rad)


def test_state_mapping_round_trip():
    """Project state -> Basilisk (MRP, inertial rate, wheel speed) -> project."""
    for _ in range(20):
        r = RNG.normal(size=3) * 7e6
        vel = np.cross(RNG.normal(size=3), r)
        x = np.array([RNG.uniform(-3, 3), RNG.uniform(-1.4, 1.4), RNG.uniform(-3, 3),
                      *RNG.normal(size=3) * 1e-3, RNG.uniform(-500, 500), RNG.uniform(-1, 1)])
        Js = RNG.uniform(0.01, 1.0)
        sigma, omega, Omega = v.model_to_basilisk(x, r, vel, Js)
        assert np.linalg.norm(sigma) <= 1.0 + 1e-12
        back = v.basilisk_to_model(sigma, omega, r, vel, Omega, Js, x[7])
        assert np.allclose(back, x, rtol=1e-12, atol=1e-12)


def test_state_mapping_against_an_independent_rotation():
    """The body attitude sigma_BN of Euler angles relative to the orbit frame
    is C_bo [ON], built here from Rx Ry Rz and the orbit axes."""
    r, vel = np.array([0.0, 4.2e7, 0.0]), np.array([-3.07e3, 0.0, 0.0])
    ON = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # x = r, z = r x v
    a = np.array([0.1, -0.2, 0.3])
    x = np.concatenate([a, [0.0, 0.0, 7.3e-5, 475.0, 0.0]])
    sigma = v.model_to_basilisk(x, r, vel, 0.75)[0]
    assert np.allclose(v.mrp_dcm(sigma), Rx(a[0]) @ Ry(a[1]) @ Rz(a[2]) @ ON, atol=1e-14)


def _gyrostat_wdot(sc, x, hdot, torque):
    """w' of the gyrostat's Euler equation I w' + h_dot a + w x (I w + h a) = T."""
    I = np.array([[sc.Ix, 0, -sc.Ixz], [0, sc.Iy, 0], [-sc.Ixz, 0, sc.Iz]])
    a = np.array([math.sin(x[7]), 0.0, math.cos(x[7])])
    w = x[3:6]
    return np.linalg.solve(I, torque - hdot * a - np.cross(w, I @ w + x[6] * a)), I, a


@pytest.mark.parametrize("name", ["paper", "leo_small"])
def test_motor_torque_mapping(name):
    """u_s = h_dot + Js a . w' (the wheel equation Js (Omega' + a . w') = u_s
    with h = Js Omega), and wheel_rate inverts it: checked against the Euler
    equation solved with numpy, at a nutating state with a pivot angle."""
    sc = config.example(name)
    Js = v.wheel_inertia(sc)
    x = np.array([0.01, -0.02, 0.03, 1e-3, -2e-3, sc.omega_0 + 5e-4, sc.h, 0.2])
    T = np.array([1e-3, -2e-3, 5e-4]) * sc.h
    hdot = 0.01 * sc.h
    wd, I, a = _gyrostat_wdot(sc, x, hdot, T)
    us = v.motor_torque(cm.dynamics, sc.p, x, hdot, Js, T)
    assert us == pytest.approx(hdot + Js * a @ wd, rel=1e-12)
    assert us != pytest.approx(hdot, rel=1e-9)        # the mapping is not the identity
    # the inverse: (I - Js a a^T) w' = T - u_s a - w x H, h_dot = u_s - Js a . w'
    w = x[3:6]
    wd2 = np.linalg.solve(I - Js * np.outer(a, a), T - us * a - np.cross(w, I @ w + x[6] * a))
    assert float(v.wheel_rate(cm.dynamics, sc.p, x, us, Js, T)) == pytest.approx(
        us - Js * a @ wd2, rel=1e-12)
    assert float(v.wheel_rate(cm.dynamics, sc.p, x, us, Js, T)) == pytest.approx(hdot, rel=1e-12)


def test_motor_torque_ratio_at_rest():
    """At rest in the orbit frame (eta = 0) only the wheel accelerates pitch:
    u_s / h_dot = 1 - Js (I^-1)_zz."""
    sc = config.example("paper")
    Js = v.wheel_inertia(sc)
    x = np.array([0, 0, 0, 0, 0, sc.omega_0, sc.h, 0.0])
    I = np.array([[sc.Ix, 0, -sc.Ixz], [0, sc.Iy, 0], [-sc.Ixz, 0, sc.Iz]])
    ratio = v.motor_torque(cm.dynamics, sc.p, x, 1.0, Js) - v.motor_torque(cm.dynamics, sc.p,
                                                                          x, 0.0, Js)
    assert ratio == pytest.approx(1 - Js * np.linalg.inv(I)[2, 2], rel=1e-13)


def test_fit_recovers_a_damped_sinusoid():
    """Two signals sharing a pole, with offsets, a drift and a second, faster
    decaying mode that has died out in the window: the pole comes back to 1e-7
    from a guess 10 % off."""
    sigma, omega = -3.1e-3, 2.85e-2
    t = np.arange(0.0, 1500.0, 0.5)
    y1 = 3e-3 * np.exp(sigma * t) * np.cos(omega * t + 0.3) + 1e-4 + 2e-8 * t
    y2 = 2e-3 * np.exp(sigma * t) * np.sin(omega * t - 0.2) - 5e-5 - 1e-11 * t ** 2 \
        + 1e-3 * np.exp(-0.05 * t) * np.cos(0.07 * t)
    sel = t > 300
    z = v.fit_damped(t[sel], np.vstack([y1, y2])[:, sel], complex(1.1 * sigma, 0.95 * omega))
    assert z.real == pytest.approx(sigma, rel=1e-7)
    assert z.imag == pytest.approx(omega, rel=1e-8)


def test_fit_needs_an_oscillating_guess():
    t = np.linspace(0, 10, 200)
    with pytest.raises(InputError, match="oscillate"):
        v.fit_damped(t, np.exp(-t), complex(-1.0, 0.0))


def test_fit_window_starts_after_the_fast_modes():
    t = np.arange(0.0, 6000.0, 0.5)
    nut = complex(-3e-3, 2.8e-2)
    roots = [nut, nut.conjugate(), complex(-0.02, 0.07), complex(-0.02, -0.07),
             complex(1e-9, 7e-5)]
    sel = v.fit_window(t, roots, nut)
    assert t[sel[0]] == pytest.approx(v.FIT_SETTLE_TIME_CONSTANTS / 0.02, abs=0.5)
    assert t[sel[-1]] == pytest.approx(t[sel[0]] + v.FIT_TIME_CONSTANTS / 3e-3, abs=0.5)


def test_predicted_nutation_is_the_nutation_root():
    """For the LEO example the pitch pair lies near the nutation frequency;
    the root picked is the closed loop's eigenvalue whose mode is yaw/roll."""
    import dataclasses
    sc = dataclasses.replace(config.example("leo_small"), gravity_gradient=False)
    z, roots = v.predicted_nutation(sc)
    from derive.analysis.loops import interop
    A = interop.closed_loop_matrices(sc, network=True)[0]
    lam, vec = np.linalg.eig(A)
    j = int(np.argmin(np.abs(lam - z)))
    assert abs(lam[j] - z) < 1e-9 * abs(z)
    shares = np.abs(vec[:, j]) / np.linalg.norm(vec[:, j])
    # yaw/roll angles and rates carry the mode; pitch less (energy of the eigenvector
    # in units where angles and rates are comparable: scale rates by 1/|z|)
    s = np.abs(vec[:6, j]) * np.array([1, 1, 1, 1 / abs(z), 1 / abs(z), 1 / abs(z)])
    assert s[[0, 1, 3, 4]].sum() > s[[2, 5]].sum()
    assert z in set(complex(r) for r in roots)


def test_sampled_loop_tends_to_the_continuous_one():
    """The nutation pole of the sampled loop (zero-order hold, the emitted C
    law) tends to the root of charpoly_combined as dt -> 0, error ~ dt."""
    sc = config.example("paper")
    z, _ = v.predicted_nutation(sc)
    e1 = abs(v.sampled_nutation(sc, 0.2, z) - z)
    e2 = abs(v.sampled_nutation(sc, 0.1, z) - z)
    assert e2 < 0.6 * e1
    assert e2 < 1e-3 * abs(z)


def _result(compared, failures=()):
    case = v.Case("paper", config.example("paper"), True, True, 0.5)
    r = v.Result(case, peak=0.02, compared=compared, failures=list(failures))
    if compared:
        r.diff = 1e-15
    return r


def test_table_never_passes_a_case_not_compared():
    rows = v.table([_result(False)]).splitlines()
    assert "not compared: dynamics_full not available" in rows[-1]
    assert "pass" not in rows[-1]
    assert v.table([_result(True)]).splitlines()[-1].rstrip(" |").endswith("pass")
    assert "FAIL: x" in v.table([_result(True, ["x"])]).splitlines()[-1]


def test_main_without_basilisk_is_one_error_line(monkeypatch, capsys, tmp_path):
    from derive.errors import ToolkitError

    def missing():
        raise ToolkitError("validate: Basilisk is not installed")
    monkeypatch.setattr(v, "_basilisk", missing)
    assert v.main(["--out", str(tmp_path / "t.md")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: validate: Basilisk is not installed"]
    assert not (tmp_path / "t.md").exists()


def test_controller_structs_match_the_header():
    """The ctypes structures of validate.Controller have the header's fields."""
    from support.cbuild import header_struct_fields
    ctl = v.Controller(v.controller_params(config.example("paper"), 0.5))
    assert [f[0] for f in type(ctl.prm)._fields_] == header_struct_fields("bm_ctrl_params")
    state = [f.split("[")[0] for f in header_struct_fields("bm_ctrl_state")]
    assert [f[0] for f in type(ctl.st)._fields_] == state


def test_controller_steps_like_the_casadi_law():
    """The C law through ctypes gives the commands of the generated
    controller_coefficients / controller_step (CasADi) on the same samples."""
    sc = config.example("leo_small")
    prm = v.controller_params(sc, 0.05)
    ctl = v.Controller(prm)
    coef = cm.controller_coefficients([prm[n] for n in cm.CTRL_PARAM_NAMES])
    mem = np.zeros(len(cm.CTRL_MEM_NAMES))
    t = np.arange(40) * 0.05
    for th, ph in zip(1e-2 * np.sin(0.3 * t), 2e-2 * np.cos(0.24 * t)):
        out, mem = cm.controller_step(coef, mem, th, ph, 0.0, prm["hdot_max"])
        assert ctl.step(th, ph) == pytest.approx(float(out), rel=1e-12, abs=1e-18)
    assert abs(float(out)) > 0
