"""The emitted ``env_torque`` (derive/model/torque.py; C ``bm_env_torque``
and its CasADi twin): the environment's body torque ``T + C_bo(q) R_z(nu)
T_i`` against the analysis layer's own CasADi expression
(derive/analysis/plant/environment.py, ``nu = omega_0 t``), and its guards."""
import math

import numpy as np
import pytest

from derive.analysis.plant import environment
from derive.codegen import c_header

CASES = [  # (t, attitude, T, T_i, omega_0)
    (0.0, (0.0, 0.0, 0.0), (1e-3, -2e-3, 5e-4), (0.0, 0.0, 0.0), 7.2722e-5),
    (3000.0, (0.1, -0.2, 0.3), (0.0, 0.0, 0.0), (8.85e-5, 0.0, 0.0), 7.2722e-5),
    (4.2e4, (-1.0, 0.7, 2.5), (1e-3, 0.0, -1e-3), (3e-4, -2e-4, 1e-4), 1.1e-3),
]


@pytest.mark.parametrize("t, q, T, Ti, w0", CASES)
def test_c_and_casadi_equal_the_environment_torque(clib, cm, t, q, T, Ti, w0):
    truth = np.asarray(environment.torque_function()(t, q, [*T, *Ti, w0])).ravel()
    x = [*q, 1e-4, -2e-5, w0, 475.0, 0.0]
    nu = math.fmod(w0 * t, 2 * math.pi)
    rc, got = clib.env_torque(x, nu, T, Ti)
    assert rc == 0
    scale = max(np.max(np.abs(T)), np.max(np.abs(Ti)))
    np.testing.assert_allclose(got, truth, rtol=0, atol=1e-14 * scale)
    twin = np.asarray(cm.env_torque(x, nu, *T, *Ti)).ravel()
    np.testing.assert_allclose(twin, truth, rtol=0, atol=1e-14 * scale)


def test_an_orbit_angle_beyond_its_range_is_refused(clib):
    codes = c_header.error_codes()
    x = [0.0] * 5 + [7e-5, 475.0, 0.0]
    rc, out = clib.env_torque(x, 13.0, (0.0, 0.0, 0.0), (1e-4, 0.0, 0.0))
    assert rc == codes["BM_ERR_RANGE"] and not np.any(out)
    rc, out = clib.env_torque(x, float("nan"), (0.0, 0.0, 0.0), (1e-4, 0.0, 0.0))
    assert rc == codes["BM_ERR_NONFINITE"]
