"""The configuration the flight code flies (issue 20, item 11).

* ``[controller]`` (``dt, tau_d, hdot_max, omega_pw, etadot_max``) and the
  wheel's momentum limits ``[wheel] h_min, h_max`` are read, checked (one
  line naming the file and the key) and flown: the sampled law's parameters
  and ``tune``'s sampled check take them; both laws clip at ``hdot_max`` and
  hold the momentum inside its limits, and say so.
* ``analyze --emit-params FILE.h`` writes the ``bm_ctrl_params`` initialiser;
  compiled with the generated C and flown on the examples' simulated
  spacecraft (RK4 on ``bm_dynamics``), it reads back the analysis's values
  exactly and flies the trajectory of the Python sampled simulation
  (CVODES, the CasADi twins of ``bm_ctrl_init`` / ``bm_ctrl_step``).
"""
import math
import re
import tomllib

import numpy as np
import pytest

from derive.__main__ import main
from derive.analysis.loops import modes
from derive.analysis.plant import config
from derive.analysis.report import flight_params
from derive.analysis.sim import simulate
from derive.errors import ConfigError
from derive.model import validity
from support import cbuild as cb

PAPER = config.example_path("paper").read_text()
#: The flight configuration of the flown case: a torque limit the run reaches.
CONTROLLER = {"dt": 0.5, "tau_d": 0.25, "hdot_max": 0.07, "omega_pw": 0.0275}
#: Samples flown (1000 s at dt = 0.5 s) and RK4 sub-steps per sample in C.
SAMPLES, SUBSTEPS = 2000, 10
#: Agreement of the C run (RK4) with the Python run (CVODES, rtol 1e-10),
#: relative to each signal's largest value.
FLY_RTOL = 1e-6
#: The same for the commands: the law's filtered derivative (kd / dt times a
#: difference of states) amplifies the states' difference.
CMD_RTOL = 1e-4


def _paper(tmp_path, extra="", k=1.0, name="flight.toml"):
    """The paper's file with the sign of k that damps nutation (+1, which
    analyze computes) and ``extra`` TOML appended."""
    text = re.sub(r"^k = -1\.0", f"k = {k!r}", PAPER, flags=re.M) + "\n" + extra
    path = tmp_path / name
    path.write_text(text)
    return path


def _table(name, d):
    return f"[{name}]\n" + "".join(f"{k} = {v!r}\n" for k, v in d.items())


def test_defaults_of_a_file_without_the_tables():
    """No [controller]: the computed defaults (dt 1/20 of the
    loop's shortest period, tau_d = dt / 2, hdot_max = BM_TORQUE_MAX,
    omega_pw = the open-loop nutation frequency from the eigenvalues)."""
    sc = config.load()
    assert sc.controller.configured() == {} and not sc.wheel_limits.limited
    prm = dict(zip(simulate.cm.CTRL_PARAM_NAMES, simulate.sampling_parameters(sc)))
    wn = float(np.max(np.abs(np.linalg.eigvals(modes.state_matrix(sc, "open")).imag)))
    assert prm["omega_pw"] == pytest.approx(wn, rel=1e-9)
    assert prm["dt"] == simulate.default_dt(sc) and prm["tau_d"] == prm["dt"] / 2
    assert prm["hdot_max"] == validity.constant("BM_TORQUE_MAX").value


@pytest.mark.slow
def test_controller_table_is_flown(tmp_path):
    """The [controller] values reach the sampled law, tune's sampled check
    (which reports the torque limit and that the run reached it) and the
    analysis's flight controller; an argument still overrides the file."""
    sc = config.load(_paper(tmp_path, _table("controller", CONTROLLER)))
    prm = dict(zip(simulate.cm.CTRL_PARAM_NAMES, simulate.sampling_parameters(sc)))
    assert {n: prm[n] for n in CONTROLLER} == CONTROLLER
    assert simulate.sampling_parameters(sc, dt=0.25)[simulate.cm.CTRL_PARAM_NAMES.index("dt")] \
        == 0.25
    fc = flight_params.flight_controller(sc)
    assert set(fc.configured) == set(CONTROLLER) and fc.step == "bm_ctrl_step"
    assert {n: fc.params[n] for n in CONTROLLER} == CONTROLLER
    r = simulate.check_sampled(sc)
    assert (r["dt"], r["tau_d"], r["omega_pw"], r["hdot_max"]) == (0.5, 0.25, 0.0275, 0.07)
    assert r["saturated"] is True


@pytest.mark.parametrize("extra,needle", [
    (_table("controller", {"dt": 0.0}), r"\[controller\] dt = 0\.0: must satisfy dt in"),
    (_table("controller", {"hdot_max": 2e4}), r"\[controller\] hdot_max = 20000\.0"),
    (_table("controller", {"tau_d": 0.0}), r"\[controller\] kd = 150\.0, tau_d = 0\.0"),
    (_table("controller", {"dt": 0.5, "omega_pw": 7.0}), r"\[controller\] omega_pw = 7\.0, dt"),
    (_table("controller", {"dt": "fast"}), r"\[controller\] dt must be a number"),
    (_table("controller", {"period": 1.0}), r"unknown key 'period' in \[controller\]"),
    (_table("controller", {"etadot_max": 1e-3}) + _table("tilt", {"etadot_max": 2e-3}),
     r"\[controller\] etadot_max = 0\.001 and \[tilt\] etadot_max = 0\.002 differ"),
])
def test_bad_controller_values_one_line(tmp_path, extra, needle):
    with pytest.raises(ConfigError) as e:
        config.load(_paper(tmp_path, extra))
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(str(tmp_path / "flight.toml")), msg
    assert re.search(needle, msg), msg


@pytest.mark.parametrize("limits,needle", [({"h_max": 400.0}, r"\[wheel\] h_max = 400\.0: must be > h"),
                                           ({"h_min": 475.0}, r"\[wheel\] h_min = 475\.0: must be < h"),
                                           ({"h_max": 2e5}, r"\[wheel\] h_max = 200000\.0")])
def test_bad_wheel_limits_one_line(tmp_path, limits, needle):
    data = tomllib.loads(PAPER)
    data["wheel"].update(limits)
    with pytest.raises(ConfigError, match=needle):
        config.from_dict(data, source="w.toml")


def test_etadot_max_has_one_owner(tmp_path):
    """[controller] etadot_max owns the pivot rate limit; [tilt] etadot_max
    is read as the same value (both: only when equal)."""
    for extra in (_table("controller", {"etadot_max": 2e-3}), _table("tilt", {"etadot_max": 2e-3}),
                  _table("controller", {"etadot_max": 2e-3}) + _table("tilt", {"etadot_max": 2e-3})):
        assert config.load(_paper(tmp_path, extra)).etadot_max == 2e-3


@pytest.mark.slow
@pytest.mark.parametrize("law", simulate.LAWS)
def test_limits_are_flown_and_reported(tmp_path, law):
    """Both laws: the command never exceeds hdot_max and the momentum never
    leaves [h_min, h_max] (to the integrator's tolerance); while it sits at
    h_max the wheel holds it; the run reports both. The stop is internal: the
    magnitude of the total angular momentum ``I w + h e_z`` (inertia (1),
    inertial rates, no external torque in the paper's model) stays constant."""
    hmax = 475.0 + 0.2
    path = _paper(tmp_path, _table("controller", {"hdot_max": 0.03, "dt": 0.5}))
    text = path.read_text().replace("eta = 0.0 ", f"h_max = {hmax!r}\nh_min = 474.0\neta = 0.0 ")
    path.write_text(text)
    sc = config.load(path)
    S = simulate.simulate(sc, duration=1500.0, law=law)
    h = S.x[:, 6]
    assert np.max(np.abs(S.h_dot)) <= 0.03 * (1 + 1e-12)
    assert S.saturation.hit and S.saturation.hdot_max == 0.03
    assert np.max(h) <= hmax + 1e-6 and np.min(h) >= 474.0 - 1e-6
    assert S.wheel_stop.hit and S.wheel_stop.h_max == hmax and S.wheel_stop.duration > 0
    at = h >= hmax - 1e-6
    i = int(np.argmax(at))
    j = i + int(np.argmin(at[i:]))                  # the first stay at the limit
    assert j - i >= 3 and np.ptp(h[i:j]) < 1e-6
    inertia = np.array([[sc.Ix, 0.0, -sc.Ixz], [0.0, sc.Iy, 0.0], [-sc.Ixz, 0.0, sc.Iz]])
    H = S.x[:, 3:6] @ inertia.T + np.outer(h, [0.0, 0.0, 1.0])
    norm = np.linalg.norm(H, axis=1)
    assert np.ptp(norm) <= 1e-9 * norm[0]


def _fly(exe, sc):
    out = cb.run([exe, *(repr(float(v)) for v in (*sc.p, sc.h, sc.eta, *sc.initial_rate,
                                                     SAMPLES, SUBSTEPS))]).stdout.split("\n")
    params = [float(v) for v in out[0].split()[1:]]
    return params, np.array([ln.split() for ln in out[1:] if ln], float)


#: The designs flown: the paper's network, and the wheel-tilt loop of the
#: example flight loop (``bm_ctrl_step_tilt``, beyond the paper).
DESIGNS = {"network": "", "tilt": "[tilt]\nktp = 1e-8\nktd = -0.5\n"}


@pytest.mark.slow
@pytest.mark.parametrize("design", DESIGNS)
def test_emitted_params_compiled_and_flown(tmp_path, design):
    """``analyze --emit-params`` on a file with [controller]; the header
    compiled with generated/c into tests/params_flight.c in both precisions:
    the values C reads are the analysis's exactly (float: each rounded to
    float), and the double build's run matches the Python sampled
    simulation of the same design (states within FLY_RTOL, commands within
    CMD_RTOL, the saturation at hdot_max included)."""
    path = _paper(tmp_path, _table("controller", CONTROLLER) + DESIGNS[design])
    if design == "tilt":
        path.write_text(path.read_text().replace("knut = 1.0e4", "knut = 0.0"))
    header = tmp_path / "inc" / "flight_params.h"
    assert main(["analyze", "--config", str(path), "--emit-params", str(header)]) == 0
    text = header.read_text()
    assert "BM_CTRL_PARAMS_INIT" in text and "[controller] dt" in text
    sc = config.load(path)
    want = flight_params.flight_controller(sc).params
    assert list(want) == cb.header_struct_fields("bm_ctrl_params")
    assert f"#define BM_CTRL_PARAMS_TILT {int(design == 'tilt')}" in text
    runs = {}
    for precision in ("double", "float") if design == "network" else ("double",):
        exe = cb.build_program(tmp_path, "params_flight", [cb.TESTS / "params_flight.c",
                                                           cb.EXAMPLES / "spacecraft_sim.c"],
                               precision, extra=[f"-I{header.parent}", f"-I{cb.EXAMPLES}"],
                               functions="objects")
        params, runs[precision] = _fly(exe, sc)
        cast = float if precision == "double" else (lambda v: float(np.float32(v)))
        assert params == [cast(v) for v in want.values()], precision
    C = runs["double"]
    S = simulate.simulate_sampled(sc, duration=SAMPLES * sc.dt)
    assert np.array_equal(C[:, 0], S.t)
    assert np.any(np.abs(C[:, 9]) == CONTROLLER["hdot_max"]) or design == "tilt"  # reached
    assert (np.ptp(S.x[:, 7]) > 1e-3) == (design == "tilt")         # the pivot moves
    for got, ref, tol in ((C[:, 1:9], S.x, FLY_RTOL), (C[:, 9], S.h_dot, CMD_RTOL),
                          (C[:, 10], S.eta_dot, CMD_RTOL)):
        scale = np.max(np.abs(ref - ref[0]), axis=0)
        assert np.all(np.abs(got - ref) <= tol * scale + 1e-15), \
            np.max(np.abs(got - ref) / np.where(scale > 0, scale, 1.0))
    if design == "tilt":
        return
    F = runs["float"]                                   # float: the same flight, coarsely
    assert np.max(np.abs(F[:, 2] - C[:, 2])) <= 1e-3 * np.max(np.abs(C[:, 2]))
