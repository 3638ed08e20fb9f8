"""The environment of the spacecraft files (products of inertia, gravity
gradient, torques) and analyze's trim section."""
import dataclasses
import tomllib

import numpy as np
import pytest
import sympy as sp

from derive.analysis.report import analyze
from derive.analysis.plant import config
from derive.analysis.loops import exact
from derive.analysis.loops import interop
from derive.analysis.loops import loops
from derive.model import laws, stability
from derive.model.symbols import k as K

PAPER_TOML = config.example_path("paper").read_text()

#: The keys of analyze --json before the trim section (the contract), typed here.
OLD_KEYS = {"spacecraft", "design", "orbit_rate", "nutation_frequency", "nutation_period",
            "nutation_frequency_estimate", "open_loop_poles", "open_loop",
            "open_loop_mode_participation", "pd", "nutation_network", "stability_rule",
            "paper"}


def _write(tmp_path, text):
    p = tmp_path / "sc.toml"
    p.write_text(text)
    return p


def _without_environment(text):
    head, _, tail = text.partition("[environment]")
    rest = tail.split("\n[", 1)
    return head + ("[" + rest[1] if len(rest) > 1 else "")


def test_the_examples_state_their_environment():
    pa, si, leo = (config.example(n) for n in ("paper", "si_example", "leo_small"))
    assert not pa.gravity_gradient and not pa.general
    assert not si.gravity_gradient and leo.gravity_gradient and leo.general
    assert pa.pf == [pa.Ix, pa.Iy, pa.Iz, 0.0, pa.Ixz, 0.0, pa.omega_0, 0.0]
    assert leo.pf[-1] == 1.0 and leo.torque == (0.0, 0.0, 0.0)


def test_a_file_without_the_key_gets_gravity_gradient(tmp_path):
    sc = config.load(_write(tmp_path, _without_environment(PAPER_TOML)))
    assert sc.gravity_gradient and sc.general and sc.pf[-1] == 1.0
    assert (sc.Ixy, sc.Iyz) == (0.0, 0.0)


def test_products_and_torques_are_read(tmp_path):
    text = PAPER_TOML.replace("Ixz = 482.0", "Ixz = 482.0\nIxy = 30.0\nIyz = -20.0").replace(
        "torque = [0.0, 0.0, 0.0]", "torque = [1e-6, 2e-6, 0.0]\ninertial_torque = [0, 0, 3e-6]")
    sc = config.load(_write(tmp_path, text))
    assert sc.pf == [17581.0, 16533.0, 3529.0, 30.0, 482.0, -20.0, 7.2722e-5, 0.0]
    assert sc.general and not sc.gravity_gradient
    assert sc.torque == (1e-6, 2e-6, 0.0) and sc.plant.orbit_normal_torque == 3e-6


_T0 = "torque = [0.0, 0.0, 0.0]"
_IXZ = "Ixz = 482.0"


@pytest.mark.parametrize("old, new, match", [
    ("gravity_gradient = false", "gravity_gradient = 1",
     r"\[environment\] gravity_gradient must be true or false"),
    (_T0, "torque = [0.0, 0.0]", r"\[environment\] torque must be a list of 3 numbers"),
    (_T0, "torque = [0.0, 2e4, 0.0]", r"\[environment\] torque\[1\] = 20000.0: .*\|Ty\| <= 1e4"),
    (_T0, _T0 + "\ninertial_torque = [0.0, 0.0, 'x']",
     r"\[environment\] inertial_torque\[2\] must be a number"),
    (_T0, "wind = 1.0", r"unknown key 'wind' in \[environment\]"),
    (_IXZ, _IXZ + "\nIxy = 1e9", r"\[inertia\] Ixy = 1000000000.0: must satisfy \|Ixy\| <= 1e8"),
    (_IXZ, _IXZ + "\nIyz = 8000.0",
     r"\[inertia\] .*Iyz = 8000.0: must satisfy full inertia tensor positive definite"),
    (_IXZ, _IXZ + "\nIxy = 17000.0",
     r"\[inertia\] .*triangle inequality of the principal moments of the full tensor"),
])
def test_bad_environment_names_the_field(tmp_path, old, new, match):
    p = _write(tmp_path, PAPER_TOML.replace(old, new))
    with pytest.raises(config.ConfigError, match=match) as e:
        config.load(p)
    assert str(p) in str(e.value) and "\n" not in str(e.value)


def test_analyze_json_has_trim_and_every_old_key(paper_result):
    js = paper_result.to_json()
    assert set(js) == OLD_KEYS | {"trim", "pointing", "controller", "margins"}
    t = js["trim"]
    assert [c["gravity_gradient"] for c in t["cases"]] == [False, True]
    assert [c["configured"] for c in t["cases"]] == [True, False]
    for c in t["cases"]:
        for key in ("attitude_rad", "attitude_deg", "equilibrium", "momentum_drift_rate",
                    "poles", "modes", "orbit_frame_poles", "slowest_mode", "orbit_pair"):
            assert key in c
        assert np.degrees(c["attitude_rad"]) == pytest.approx(c["attitude_deg"], rel=1e-15)


def test_paper_output_is_todays_apart_from_the_trim_section(paper, paper_result):
    """paper.toml keeps the paper's model: the loops are on (31), (41) (the
    paper's equations), and the trim, pointing, flight controller and margins sections
    only add."""
    bare = dataclasses.replace(paper_result, trim=None, pointing=None, controller=None,
                               margins=None)
    text, before = analyze.format_table(paper_result), analyze.format_table(bare)
    start = text.index("\nTrim: ")
    end = text.index("\nRule: ")
    assert text[:start] + text[end:] == before
    js = paper_result.to_json()
    del js["trim"], js["pointing"], js["controller"], js["margins"]
    del js["spacecraft"]["h_min"], js["spacecraft"]["h_max"]     # the controller's limits
    assert js == bare.to_json()
    cl31 = exact.charpoly_pd(paper.p, paper.h, paper.eta, paper.kp, paper.kd, K)
    assert paper_result.pd.stable_set.intervals == tuple(
        stability.stable_gain_set(cl31, K).intervals)


@pytest.mark.slow
def test_general_ranges_on_charpoly_combined_full():
    """With gravity gradient the k range of (31) comes from the general model:
    across each finite edge where a pair other than the orbit-rate one crosses
    (that one moves by ~1e-12 1/s, below what eigenvalues resolve), the
    eigenvalues of the closed loop built here from linear_model_full change
    stability; the paper's model puts the edge elsewhere."""
    data = tomllib.loads(PAPER_TOML.replace("gravity_gradient = false",
                                            "gravity_gradient = true"))
    sc = config.from_dict(data)
    r = analyze.analyze(sc)
    edges = [b.value for b in r.pd.stable_set.boundaries if b.edge and b.mode != "orbit-rate"]
    assert edges
    paper_edges = analyze.analyze(config.example("paper")).pd.stable_set.edges()
    for e in edges:
        real = [max(_general_eigs(sc, e * f).real) for f in (1 - 1e-9, 1 + 1e-9)]
        assert real[0] * real[1] < 0, (e, real)
        assert min(abs(np.array(paper_edges) - e)) > 1e-7 * abs(e)


def _general_eigs(sc, k):
    A, B, _ = (np.array(M) for M in loops.cm.linear_model_full(sc.pf, sc.h, sc.eta))
    real = laws.realisation("pd", kp=sc.kp, kd=sc.kd, k=k)
    Acl = laws.close_loop(A, B[:, 0], real, interop.Z_ANGLES, interop.Z_RATES)[0]
    lam = np.linalg.eigvals(Acl)
    return lam[np.abs(lam) > 10 * sc.omega_0]          # the orbit-rate pair aside
