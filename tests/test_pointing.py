"""The environmental torques (derive.analysis.environment), their part in the
nonlinear simulations, the [environment] keys of the spacecraft files, and
analyze's pointing section, against independent truths: scipy's rotations,
the kinematics of an inertially fixed vector, the linear model's steady state
solved here with numpy, a long nonlinear simulation."""
import dataclasses
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from derive.analysis import config, environment, simulate
from derive.errors import ConfigError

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
