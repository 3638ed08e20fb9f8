"""The environmental torques (derive.analysis.plant.environment), their part in the
nonlinear simulations, the [environment] keys of the spacecraft files, and
analyze's pointing section, against independent truths: scipy's rotations,
the kinematics of an inertially fixed vector, the linear model's steady state
solved here with numpy, a long nonlinear simulation."""
import dataclasses
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from derive.analysis.report import analyze
from derive.analysis.plant import config
from derive.analysis.plant import environment
from derive.analysis.report import pointing
from derive.analysis.sim import simulate
from derive.errors import ConfigError
from derive.model import laws
from generated import casadi_model as cm

PAPER_TOML = config.example_path("paper").read_text()


def _plant(T=(0.0, 0.0, 0.0), Ti=(0.0, 0.0, 0.0), omega_0=7.2722e-5):
    return dataclasses.replace(config.example("paper").plant, torque=tuple(T),
                               inertial_torque=tuple(Ti), omega_0=omega_0)


def _c_bo(q):
    """Orbit-to-body components, C_bo = R_x(psi) R_y(phi) R_z(theta) of frame
    rotations: the transpose of scipy's intrinsic z-y-x rotation by theta, phi, psi."""
    psi, phi, theta = q
    return Rotation.from_euler("ZYX", [theta, phi, psi]).as_matrix().T


ATTITUDES = [(0.0, 0.0, 0.0), (0.3, -0.2, 1.1), (-1.0, 0.7, -2.5)]


@pytest.mark.parametrize("q", ATTITUDES)
@pytest.mark.parametrize("t", [0.0, 1234.5, 5.0e4])
def test_inertial_torque_rotated_into_the_body(q, t):
    """The orbit frame has turned by omega_0 t about its z axis (the orbit
    normal) since t = 0: an inertially fixed vector has there the orbit-frame
    components R^T T_i, with R scipy's rotation by omega_0 t about z."""
    T, Ti, w0 = (1e-3, -2e-3, 5e-4), (3e-3, 1e-3, -2e-3), 7.2722e-5
    got = environment.body_torque(_plant(T, Ti, w0), t, q)
    in_orbit = Rotation.from_euler("z", w0 * t).as_matrix().T @ np.array(Ti)
    want = np.array(T) + _c_bo(q) @ in_orbit
    assert got == pytest.approx(want, rel=1e-12, abs=1e-18)


@pytest.mark.parametrize("q", ATTITUDES)
def test_inertial_torque_turns_against_the_body_rate(q):
    """At rest in the orbit frame the body turns at w = C_bo (0, 0, omega_0)
    (inertially), so the body components of an inertially fixed vector obey
    dT/dt = -w x T (central differences)."""
    w0 = 1.0e-3
    pl = _plant(Ti=(0.4, -0.3, 0.2), omega_0=w0)
    t, dt = 700.0, 1e-2
    d = (environment.body_torque(pl, t + dt, q) - environment.body_torque(pl, t - dt, q)) / (2 * dt)
    w = _c_bo(q) @ np.array([0.0, 0.0, w0])
    assert d == pytest.approx(-np.cross(w, environment.body_torque(pl, t, q)), rel=1e-7)


def test_orbit_phasor_is_the_in_plane_part():
    """Re(P e^{i omega_0 t}) + (0, 0, T_iz) is the orbit-frame torque at zero attitude."""
    pl = _plant(Ti=(2e-3, -1e-3, 4e-4))
    P = environment.orbit_phasor(pl)
    for t in (0.0, 3.0e3, 4.1e4):
        want = environment.body_torque(pl, t, (0.0, 0.0, 0.0))
        got = np.real(P * np.exp(1j * pl.omega_0 * t)) + np.array([0, 0, 4e-4])
        assert got == pytest.approx(want, rel=1e-12, abs=1e-18)


# --------------------------------------------------------------------------
# The [environment] keys
# --------------------------------------------------------------------------

_T0 = "torque = [0.0, 0.0, 0.0]"


def _load(tmp_path, extra):
    p = tmp_path / "sc.toml"
    p.write_text(PAPER_TOML.replace(_T0, _T0 + "\n" + extra))
    return config.load(p)


def test_solar_torque_is_a_magnitude_and_a_direction(tmp_path):
    sc = _load(tmp_path, "solar_torque = 5e-5\nsolar_direction = [3.0, 0.0, 4.0]\n"
                         "pointing_duration = 1e5")
    assert sc.inertial_torque == pytest.approx((3e-5, 0.0, 4e-5), rel=1e-15)
    assert sc.plant.orbit_normal_torque == pytest.approx(4e-5, rel=1e-15)
    assert sc.pointing_duration == 1e5
    assert config.example("paper").pointing_duration is None


@pytest.mark.parametrize("extra, match", [
    ("solar_torque = 1e-5", r"solar_torque needs solar_torque .* and solar_direction"),
    ("solar_direction = [1, 0, 0]", r"solar_direction needs solar_torque"),
    ("solar_torque = -1e-5\nsolar_direction = [1, 0, 0]", r"solar_torque must be >= 0"),
    ("solar_torque = 1e-5\nsolar_direction = [0, 0, 0]", r"solar_direction must not be zero"),
    ("solar_torque = 1e-5\nsolar_direction = [1, 0]", r"solar_direction must be a list of 3"),
    ("solar_torque = 1e-5\nsolar_direction = [1, 0, 0]\ninertial_torque = [0, 0, 1e-6]",
     r"inertial_torque or solar_torque .* not both"),
    ("solar_torque = 2e4\nsolar_direction = [1, 0, 0]", r"inertial_torque\[0\] = 20000.0"),
    ("pointing_duration = 0", r"pointing_duration must be > 0 s"),
    ("pointing_duration = 'long'", r"pointing_duration must be a number"),
])
def test_bad_solar_keys_name_the_field(tmp_path, extra, match):
    with pytest.raises(ConfigError, match=match) as e:
        _load(tmp_path, extra)
    assert "[environment]" in str(e.value) and "\n" not in str(e.value)


# --------------------------------------------------------------------------
# The simulations apply it
# --------------------------------------------------------------------------

def _leo_with(Ti, T=(0.0, 0.0, 0.0)):
    sc = config.example("leo_small")
    return dataclasses.replace(sc, inertial_torque=tuple(Ti), torque=tuple(T),
                               initial_rate=(0.0, 0.0, 0.0))


@pytest.mark.slow
def test_both_laws_fly_under_the_environment():
    """An inertially fixed torque on leo_small: the continuous and the sampled
    law (dt small against every mode) end at the same attitude, and that
    attitude is the torque's doing (it differs from the run without it by far
    more than the two laws differ)."""
    sc = _leo_with((2e-5, 1e-5, 0.0), T=(0.0, 3e-6, 0.0))
    T = 400.0
    c = simulate.simulate(sc, duration=T, n=401)
    s = simulate.simulate(sc, duration=T, law="sampled", dt=0.05)
    free = simulate.simulate(_leo_with((0.0, 0.0, 0.0)), duration=T, n=401)
    gap = np.abs(c.angles[-1] - s.angles[-1])
    effect = np.abs(c.angles[-1] - free.angles[-1])
    assert np.all(effect[:2] > 1e-5)
    assert np.all(gap[:2] < 0.02 * effect[:2])


def test_a_run_driven_out_of_its_domain_says_why():
    """A torque that tips the spacecraft over ends in an error naming the
    environment, not the initial rate."""
    sc = _leo_with((0.0, 0.0, 0.0), T=(0.0, 0.5, 0.0))
    with pytest.raises(simulate.NumericalError, match="environmental torque"):
        simulate.simulate(sc, duration=600.0, n=601)


# --------------------------------------------------------------------------
# analyze's pointing section
# --------------------------------------------------------------------------

GEO_SOLAR_N_M = 1e-5            # the solar torque of geo_solar.toml, N m ...
N_M_PER_IN_LBF = 0.112984829    # ... in in-lbf (1 in-lbf = 0.112984829 N m)


def _numbers(v):
    if isinstance(v, dict):
        for x in v.values():
            yield from _numbers(x)
    elif isinstance(v, (list, tuple)):
        for x in v:
            yield from _numbers(x)
    elif isinstance(v, float):
        yield v


def test_pointing_json_keys_and_shapes(paper_result):
    j = paper_result.to_json()["pointing"]
    for key in ("dc_gain", "gain_at_omega_0", "gain_at_nutation"):
        assert len(j[key]) == 3 and all(len(row) == 3 for row in j[key])
        assert all(isinstance(v, float) and v >= 0 for row in j[key] for v in row)
    assert (j["outputs"], j["inputs"]) == (["psi", "phi", "theta"], ["Tx", "Ty", "Tz"])
    assert set(j["axes"]) == {"psi", "phi", "theta"}
    assert set(j["axes"]["phi"]) >= {"constant", "periodic_amplitude", "peak",
                                     "steady_state_bound"}
    assert all(math.isfinite(v) for v in _numbers(j))
    # the paper's example: no torque, the loop (k = -1) unstable: said, and no run
    assert not j["configured"] and not j["peak"]["computed"]
    assert j["verdict"]["findings"] == ["unstable", "no_torque"]
    assert j["axes"]["phi"]["steady_state_bound"] is None and j["axes"]["phi"]["peak"] is None
    assert len(j["verdict"]["text"]) == 2
    text = analyze.format_table(paper_result)
    assert "Pointing under the environment" in text and "verdict: no environmental torque" in text


def _steady_state(sc, torque):
    """The linear model's constant-torque steady state, solved here: at rest
    the rates vanish, the network's state is -A^-1 B y and the command is
    (D0 - C A^-1 B) y; the three acceleration rows of z' = A z + B u give q."""
    fn, p = (cm.linear_model_full, sc.pf) if sc.general else (cm.linear_model, sc.p)
    A, B, _ = (np.array(M) for M in fn(p, sc.h, sc.eta))
    r = laws.realisation("combined", **sc.gains())
    K = r.D0 - r.C @ np.linalg.solve(r.A, r.B)          # on (theta, phi, theta_ref)
    M = A[3:6, :3].copy()
    M[:, 2] += B[3:6, 0] * K[0]
    M[:, 1] += B[3:6, 0] * K[1]
    return np.linalg.solve(M, -B[3:6, 2:5] @ np.asarray(torque, float))


def _quiet(name):
    sc = config.example(name)
    return dataclasses.replace(sc, inertial_torque=(0.0, 0.0, 0.0))


@pytest.mark.parametrize("name", ["paper", "leo_small", "geo_solar"])
def test_dc_gain_is_the_linear_steady_state(name):
    sc = _quiet(name)
    sec = pointing.pointing_section(sc)
    for j in range(3):
        want = np.abs(_steady_state(sc, np.eye(3)[j]))
        got = np.array([sec.dc_gain[i][j] for i in range(3)])
        assert got == pytest.approx(want, rel=1e-7, abs=1e-9 * np.max(want))


#: A LEO spacecraft whose orbit-rate pair the combined law damps well (damping
#: ratio ~0.5) in the linear model (8)-(10), where the wheel momentum is held:
#: Ixz large, h small, k large.
STRONG = dict(Ixz=0.4, h=0.05, k=30.0, torque=(0.0, 0.0, 0.0))


def _held_run(sc, T_in, orbits):
    """The nonlinear model ``dynamics_full`` with the wheel momentum held at
    ``h`` (as the linear model (8)-(10) holds it), the combined law from its
    realisation, and an inertially fixed torque rotated here (R_z(-omega_0 t)
    into the orbit frame, then C_bo): CVODES from the orbit frame at rest."""
    import casadi as ca
    x = ca.SX.sym("x", 8)
    xc = ca.SX.sym("xc", 2)
    t = ca.SX.sym("t")
    r = laws.realisation("combined", **sc.gains())
    rates = cm.dynamics_full(sc.pf, x, ca.DM.zeros(5))
    y = ca.vertcat(x[2], x[1], 0)
    yd = ca.vertcat(rates[2], rates[1], 0)
    hdot = ca.dot(ca.DM(r.D0), y) + ca.dot(ca.DM(r.D1), yd) + ca.dot(ca.DM(r.C), xc)
    c, s = ca.cos(sc.omega_0 * t), ca.sin(sc.omega_0 * t)
    T_orbit = ca.vertcat(c * T_in[0] + s * T_in[1], -s * T_in[0] + c * T_in[1], T_in[2])
    cx, sx, cy, sy, cz, sz = (f(a) for a in (x[0], x[1], x[2]) for f in (ca.cos, ca.sin))
    Rx = ca.blockcat([[1, 0, 0], [0, cx, sx], [0, -sx, cx]])
    Ry = ca.blockcat([[cy, 0, -sy], [0, 1, 0], [sy, 0, cy]])
    Rz = ca.blockcat([[cz, sz, 0], [-sz, cz, 0], [0, 0, 1]])
    u = ca.vertcat(hdot, 0, ca.DM(sc.torque) + Rx @ Ry @ Rz @ T_orbit)
    xdot = cm.dynamics_full(sc.pf, x, u)
    xdot[6] = 0                                  # h held
    ode = ca.vertcat(xdot, ca.DM(r.A) @ xc + ca.DM(r.B) @ y)
    orbit = 2 * math.pi / sc.omega_0
    grid = np.linspace(0, orbits * orbit, 40 * orbits + 1)
    F = ca.integrator("held", "cvodes", {"x": ca.vertcat(x, xc), "t": t, "ode": ode}, 0.0,
                      grid[1:], {"abstol": 1e-14, "reltol": 1e-10, "max_num_steps": 100000})
    x0 = np.concatenate([[0, 0, 0, 0, 0, sc.omega_0, sc.h, 0], [0, 0]])
    X = np.asarray(F(x0=x0)["xf"]).T
    return grid[1:], X


@pytest.mark.slow
def test_periodic_amplitude_against_a_long_nonlinear_run():
    """Where the loop (h held) is asymptotically stable and its orbit-rate
    pair settles within the run, the nonlinear model's last-orbit swing is
    the section's orbit-periodic amplitude (within 5 %)."""
    T_in = (2e-8, -1e-8, 0.0)
    sc = dataclasses.replace(config.example("leo_small"), inertial_torque=T_in, **STRONG)
    # a body torque cancelling the constant torques (secular term, gravity
    # gradient) of linear_model_full: the run stays near the orbit frame
    A, B, c = (np.array(M) for M in cm.linear_model_full(sc.pf, sc.h, sc.eta))
    hold = -np.linalg.solve(B[3:6, 2:5], np.ravel(c)[3:6])
    sc = dataclasses.replace(sc, torque=tuple(float(v) for v in hold))
    sec = pointing.pointing_section(sc)
    tc = sec.orbit_pair["time_constant"]
    assert sec.stable and 0 < tc
    orbits = int(math.ceil(10 * tc * sc.omega_0 / (2 * math.pi))) + 1
    t, X = _held_run(sc, T_in, orbits)
    last = t >= t[-1] - 2 * math.pi / sc.omega_0
    for i, a in enumerate(("psi", "phi", "theta")):
        swing = (X[last, i].max() - X[last, i].min()) / 2
        want = sec.axes[a].periodic_amplitude
        assert swing == pytest.approx(want, rel=0.05), a
    assert sec.axes["phi"].periodic_amplitude > 1e-5      # a real response, not noise


def _geo_paper_design(**env):
    sc = config.example("geo_solar")
    return dataclasses.replace(sc, **env)


@pytest.mark.slow
def test_geo_solar_verdict_is_the_resonance():
    """The paper's design at GEO under the 1e-5 N m solar torque: the
    orbit-rate pair's damping is ~1e-4 or less and its time constant longer
    than the mission, so the orbit-periodic steady state is not reached; the
    build-up rate is the transverse momentum the pitch wheel cannot remove,
    |T_in-plane| / h rad/s (angular momentum); the linear steady state is
    outside the linear model's domain."""
    sc = config.example("geo_solar")
    assert sc.inertial_torque[0] == pytest.approx(GEO_SOLAR_N_M / N_M_PER_IN_LBF, rel=1e-4)
    r = analyze.analyze(sc)
    j = r.to_json()["pointing"]
    assert all(math.isfinite(v) for v in _numbers(j))
    f = j["verdict"]["findings"]
    assert "not_settled" in f and "outside_linear_domain" in f
    pairs = [j["orbit_pair"], j["orbit_pair_trim"]]
    assert min(p["damping_ratio"] for p in pairs) <= 1e-4
    assert all(p["time_constant"] > j["duration"] for p in pairs)
    assert not j["orbit_pair_trim"]["settles_within_horizon"]
    rate = math.hypot(*sc.inertial_torque[:2]) / sc.h
    assert j["buildup_rate"][0] == pytest.approx(rate, rel=0.05)
    assert j["buildup_rate"][1] == pytest.approx(rate, rel=0.05)
    assert j["peak"]["computed"] and j["duration_orbits"] == pytest.approx(10.0)
    assert any("time constant" in line for line in j["verdict"]["text"])


@pytest.mark.slow
def test_without_gravity_gradient_roll_and_yaw_grow_as_the_momentum():
    """Gravity gradient off, an in-plane inertially fixed torque: the
    inertial angular momentum grows by |T| t and the wheel keeps only its
    pitch part, so the pitch axis tilts away from the orbit normal by
    |T| t / h: the nonlinear run's sqrt(psi^2 + phi^2) after two orbits is
    that (within 5 %), the section's build-up rate is |T| / h and its peak
    per axis is bounded by that tilt."""
    T = 8.8507e-5
    sc = _geo_paper_design(gravity_gradient=False, inertial_torque=(T, 0.0, 0.0))
    sc = dataclasses.replace(sc, pointing_duration=2 * 2 * math.pi / sc.omega_0)
    tr = analyze.trim_section(sc)
    case = next(c for c in tr.cases if c.configured)
    sim = simulate.simulate(sc, duration=sc.pointing_duration, n=2001,
                            initial=np.concatenate([case.loop.trim.x, case.loop.trim.xc]))
    tilt = T / sc.h * sim.t[-1]
    assert math.hypot(sim.angles[-1, 0], sim.angles[-1, 1]) == pytest.approx(tilt, rel=0.05)
    sec = pointing.pointing_section(sc, case)
    assert sec.peak.computed and "not_settled" in sec.verdict["findings"]
    assert sec.buildup_rate[0] == pytest.approx(T / sc.h, rel=0.05)
    for a in ("psi", "phi"):
        assert 0.75 * tilt < sec.axes[a].peak < 1.05 * tilt, a
