"""The margins of the loop broken at the wheel command (and at the pivot
command of a tilt design), :mod:`derive.analysis.loops.margins`, against an
independent truth written here: the loop transfer function built from the
generated linear model and the law's transfer functions typed in this file
(``C_theta = KP + KD s``, ``C_phi = k (KP + KD s) + K_nut s / ((1 + tau1
s)(1 + tau2 s))``, ``L = -(C_theta P_theta + C_phi P_phi)``), the closed-loop
eigenvalues of a state space assembled here (a closed-loop pole on the
imaginary axis at each margin), and python-control's ``stability_margins``."""
import dataclasses
import json
from pathlib import Path
from importlib import resources

import jsonschema
import numpy as np
import pytest

from derive.analysis.loops import margins as mg
from derive.analysis.plant import config
from derive.errors import InputError


@pytest.fixture(scope="module")
def paper_k1():
    """The paper's spacecraft with k of the sign that damps (+1): every loop stable."""
    return config.example("paper").with_overrides(k=1.0)


@pytest.fixture(scope="module")
def geo():
    """The GEO case: gravity gradient on, the general model."""
    return config.example("geo_solar")


TRIAL = Path(__file__).parent / "data" / "trial"


def _plant_matrices(cm, pl, tilt=False):
    if tilt:
        fn, p = ((cm.linear_model_tilt_full, pl.pf) if pl.general else
                 (cm.linear_model_tilt, pl.p))
    else:
        fn, p = (cm.linear_model_full, pl.pf) if pl.general else (cm.linear_model, pl.p)
    A, B, _ = fn(p, pl.h, pl.eta)
    return np.asarray(A, float), np.asarray(B, float)


def _loop_here(cm, pl, d, w, loop="combined"):
    """``L(j w)`` of the ``h_dot`` loop from the transfer functions typed here."""
    A, B = _plant_matrices(cm, pl)
    s = 1j * np.asarray(w, float)
    P = np.linalg.solve(s[:, None, None] * np.eye(6) - A, np.broadcast_to(B[:, :1], (s.size, 6, 1)))
    theta, phi = P[:, 2, 0], P[:, 1, 0]
    pd = d.kp + d.kd * s
    k = 0.0 if loop == "nutation" else d.k
    net = 0.0 if loop == "pd" else d.knut * s / ((1 + d.tau1 * s) * (1 + d.tau2 * s))
    return -(pd * theta + (k * pd + net) * phi)


def _closed_loop_here(cm, pl, d, g_h=1.0, g_t=1.0, loop="combined"):
    """The closed loop's state matrix, assembled here: plant (the tilt-state
    model when the design tilts), the network as ``tau1 tau2 x'' + (tau1 +
    tau2) x' + x = phi``, ``h_dot = g_h (KP theta + KD theta' + k (KP phi +
    KD phi') + K_nut x')``, ``eta_dot = g_t (K_tp phi + K_td phi')``."""
    tilt = d.tilt and loop in ("combined", "tilt")
    A, B = _plant_matrices(cm, pl, tilt)
    n = A.shape[0]
    k = 0.0 if loop == "nutation" else d.k
    kn = 0.0 if loop == "pd" else d.knut
    Kz = np.zeros(n)
    Kz[2], Kz[5], Kz[1], Kz[4] = d.kp, d.kd, k * d.kp, k * d.kd
    M = np.zeros((n + 2, n + 2))
    M[:n, :n] = A + g_h * np.outer(B[:, 0], Kz)
    M[:n, n + 1] = g_h * kn * B[:, 0]
    M[n, n + 1] = 1.0
    M[n + 1, 1] = 1.0 / (d.tau1 * d.tau2)
    M[n + 1, n] = -1.0 / (d.tau1 * d.tau2)
    M[n + 1, n + 1] = -(d.tau1 + d.tau2) / (d.tau1 * d.tau2)
    if tilt:
        Kt = np.zeros(n)
        Kt[1], Kt[4] = d.ktp, d.ktd
        M[:n, :n] += g_t * np.outer(B[:, 1], Kt)
    return M


def _deg_apart(a, b):
    """``|a - b|`` in degrees, modulo 360."""
    return abs((a - b + 180.0) % 360.0 - 180.0)


def _check_against_here(cm, pl, d, m, loop="combined"):
    """Every crossover of ``m`` on the loop typed here; a closed-loop pole on
    the axis at each end of the gain margin."""
    pc = [c for c in m.phase_crossovers if c.frequency > 0]
    gc = list(m.gain_crossovers)
    L = _loop_here(cm, pl, d, [c.frequency for c in pc + gc], loop)
    for c, v in zip(pc, L[:len(pc)]):
        assert abs(v.imag) <= 1e-6 * abs(v)
        assert c.gain_factor == pytest.approx(-1.0 / v.real, rel=1e-6)
    for c, v in zip(gc, L[len(pc):]):
        assert abs(v) == pytest.approx(1.0, rel=1e-8)
        assert _deg_apart(c.phase_margin_deg, 180.0 + np.degrees(np.angle(v))) <= 1e-6
        # the delay margin: 1 + L e^{-j w tau} = 0, with no smaller tau doing it
        assert abs(1 + v * np.exp(-1j * c.frequency * c.delay_margin)) <= 1e-7
        assert 0 <= c.frequency * c.delay_margin < 2 * np.pi
    for g, w in zip(m.gain_range, (m.lower_frequency, m.upper_frequency)):
        if g:
            lam = np.linalg.eigvals(_closed_loop_here(cm, pl, d, g_h=g, loop=loop))
            assert np.min(np.abs(lam - 1j * w)) <= 1e-6 * w
    assert np.max(np.linalg.eigvals(_closed_loop_here(cm, pl, d, loop=loop)).real) < 0


@pytest.mark.parametrize("loop", ["pd", "nutation", "combined"])
def test_margins_of_the_paper_spacecraft_against_the_loop_and_poles_built_here(cm, paper_k1,
                                                                               loop):
    m = mg.margins(paper_k1.plant, paper_k1.design, loop)
    assert m.stable and m.gain_range[0] > 0 and m.phase_margin is not None
    _check_against_here(cm, paper_k1.plant, paper_k1.design, m, loop)


@pytest.mark.parametrize("where", ["geo_solar", "geo_negative.toml"])
def test_margins_on_the_general_model_against_the_loop_and_poles_built_here(cm, where):
    """The general model, and the trial's GEO spacecraft with Ixz < 0, h < 0."""
    sc = config.load(TRIAL / where) if where.endswith(".toml") else config.example(where)
    m = mg.margins(sc.plant, sc.design, "combined")
    assert m.stable and m.gain_range[0] > 0
    _check_against_here(cm, sc.plant, sc.design, m)


def test_margins_agree_with_python_control(paper_k1):
    """python-control's ``stability_margins`` on the open loop assembled here
    (plant, network states, the law's output row with its sign)."""
    import control
    from generated import casadi_model as cm
    d = paper_k1.design
    Acl = _closed_loop_here(cm, paper_k1.plant, d, g_h=0.0)          # the loop opened
    A, B = _plant_matrices(cm, paper_k1.plant)
    b = np.concatenate([B[:, 0], [0.0, 0.0]])
    K = np.zeros(8)
    K[2], K[5], K[1], K[4], K[7] = d.kp, d.kd, d.k * d.kp, d.k * d.kd, d.knut
    gm, pm, _, wpc, wgc, _ = control.stability_margins(control.ss(Acl, b[:, None], -K[None, :], 0),
                                                       returnall=True)
    m = mg.margins(paper_k1.plant, d, "combined")
    assert m.phase_margin.phase_margin_deg == pytest.approx(pm[0], rel=1e-6)
    assert m.phase_margin.frequency == pytest.approx(wgc[0], rel=1e-6)
    i = np.argmin(np.abs(np.asarray(wpc) - m.lower_frequency))
    assert m.gain_range[0] == pytest.approx(gm[i], rel=1e-6)
    assert m.lower_frequency == pytest.approx(wpc[i], rel=1e-6)


@pytest.mark.slow
def test_tilt_loop_margins_put_a_pole_on_the_axis(cm, geo):
    """The tilt loop broken at eta_dot (and the h_dot loop with the tilt loop
    closed): at each phase crossover the closed loop assembled here, the
    broken loop's law scaled by the crossover's factor, has a pole at ``+- j w``."""
    from derive.analysis.loops import tilt
    ch = tilt.choose(geo.plant, geo.design)
    d = dataclasses.replace(geo.design, ktp=ch.ktp, ktd=ch.ktd)
    assert d.tilt
    for loop in ("tilt", "combined"):
        m = mg.margins(geo.plant, d, loop)
        assert m.broken_at == ("eta_dot" if loop == "tilt" else "h_dot")
        assert m.stable
        assert np.max(np.linalg.eigvals(_closed_loop_here(cm, geo.plant, d)).real) < 0
        pcs = [c for c in m.phase_crossovers if 0 < c.gain_factor and c.frequency > 0]
        assert pcs
        for c in pcs:
            g = {"g_t" if loop == "tilt" else "g_h": c.gain_factor}
            lam = np.linalg.eigvals(_closed_loop_here(cm, geo.plant, d, **g))
            assert np.min(np.abs(lam - 1j * c.frequency)) <= 1e-6 * c.frequency, (loop, c)
    # the tilt loop opened here: L = -K_t (sI - M)^-1 b_eta at the gain crossovers
    M = _closed_loop_here(cm, geo.plant, d, g_t=0.0)
    _, B = _plant_matrices(cm, geo.plant, tilt=True)
    b = np.concatenate([B[:, 1], [0.0, 0.0]])
    Kt = np.zeros(M.shape[0])
    Kt[1], Kt[4] = d.ktp, d.ktd
    for c in mg.margins(geo.plant, d, "tilt").gain_crossovers:
        v = -Kt @ np.linalg.solve(1j * c.frequency * np.eye(M.shape[0]) - M, b)
        assert abs(v) == pytest.approx(1.0, rel=1e-8)
        assert _deg_apart(c.phase_margin_deg, 180.0 + np.degrees(np.angle(v))) <= 1e-6


def test_the_worst_corner_is_a_corner_of_the_box(cm, paper_k1):
    """The box's worst phase margin is at a corner built here from the
    ``[uncertainty]`` half-widths, where the loop typed here has ``|L| = 1``
    and that phase margin, and it is no larger than the nominal one."""
    from derive.analysis.report import margins_section as msec
    sec = msec.margins_section(paper_k1)
    lm = next(x for x in sec.loops if x.loop == "combined")
    worst = lm.box.phase
    assert lm.box.corners == 32 and lm.box.unstable == 0
    u = paper_k1.uncertainty
    pl = dataclasses.replace(paper_k1.plant, **{n: getattr(paper_k1, n) * (1 + s * u[n])
                                                 for n, s in worst.corner.items()})
    v = _loop_here(cm, pl, paper_k1.design, [worst.frequency])[0]
    assert abs(v) == pytest.approx(1.0, rel=1e-8)
    assert _deg_apart(worst.value, 180.0 + np.degrees(np.angle(v))) <= 1e-6
    assert abs(worst.value) <= abs(lm.nominal.phase_margin.phase_margin_deg)
    assert lm.box.gain_lower.value >= lm.nominal.gain_range[0]


def test_analyze_reports_the_margins(paper_result):
    """``analyze``: the JSON's ``margins`` follows its schema, the text prints them."""
    from derive.analysis.report import analyze
    schema = json.loads(resources.files("derive").joinpath("schemas", "analyze.schema.json")
                        .read_text())
    js = paper_result.to_json()["margins"]
    jsonschema.validate(js, schema["properties"]["margins"])
    loops = {x["loop"]: x for x in js["loops"]}
    assert set(loops) == {"pd", "nutation", "combined"}
    assert loops["combined"]["nominal"]["stable"] is False      # k = -1 as the paper runs it
    net = loops["nutation"]["nominal"]
    text = analyze.format_table(paper_result)
    assert "Margins" in text
    assert f"phase margin {net['phase_margin']['deg']:.2f} deg" in text
    assert f"delay margin {net['delay_margin']['s']:.4g} s" in text


def test_no_margin_where_nothing_couples_nutation_to_the_wheel():
    """Ixz = 0: the nutation pair stays on the axis for every gain factor."""
    sc = config.load(TRIAL / "microsat_ixz0.toml")
    m = mg.margins(sc.plant, sc.design, "combined")
    assert not m.stable and m.gain_range is None and m.stable_gain_factors == ()
    assert m.to_json()["phase_margin"] is None


def test_the_tilt_loop_needs_tilt_gains(paper_k1):
    with pytest.raises(InputError, match="tilt gains"):
        mg.loop_transfer(paper_k1.plant, paper_k1.design, "tilt")


@pytest.mark.slow
def test_loop_bode_figure_marks_the_margins(tmp_path, paper_k1):
    """``figures --only loop``: magnitude and phase, its CSV beside it with the
    crossovers and margins ``analyze`` reports."""
    from types import SimpleNamespace
    from derive.analysis.report import figures, figures_margins, margins_section
    assert "loop" in figures.NAMES
    res = SimpleNamespace(margins=margins_section.margins_section(paper_k1))
    path = figures_margins.loop_bode(paper_k1, res, tmp_path, lambda msg: None)
    assert path.name == "loop_bode.png" and path.is_file()
    lines = path.with_suffix(".csv").read_text().splitlines()
    head = lines[0].split(",")
    col = head.index("combined at h_dot nominal: phase_margin_deg")
    pm = float(lines[1].split(",")[col])
    m = mg.margins(paper_k1.plant, paper_k1.design, "combined")
    assert pm == pytest.approx(m.phase_margin.phase_margin_deg, rel=1e-9)
    assert any(h.endswith(": phase_deg") for h in head) and any("corner" in h for h in head)
