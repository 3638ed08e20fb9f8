"""The pointing figures: the curves are the computed disturbance responses,
the marks sit at the orbit rate and the nutation frequency of the model, the
three designs are each computed and distinct, and the files are written."""
import dataclasses
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

from derive.analysis.plant import config
from derive.analysis.report import figures
from derive.analysis.report import figures_pointing as fp
from derive.analysis.loops import pointing_tf
from derive.analysis.loops import tilt
from derive.analysis.design import tune
from derive.analysis.plant.types import Design
from derive.model import closed_loop

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def geo():
    return config.example("geo_solar")


def _closed_loop_numpy(A, B, d, ktp, ktd):
    """Both laws around the 7-state tilt plant, written here: h_dot = (kp +
    kd s)(theta + k phi) + knut s / ((1 + t1 s)(1 + t2 s)) phi, eta_dot = ktp
    phi + ktd phi'; state [psi, phi, theta, rates, delta_eta, network (2)]."""
    t1, t2 = d.tau1, d.tau2
    K = np.array([[0, d.kp * d.k, d.kp, 0, d.kd * d.k, d.kd, 0]])
    T = np.array([[0, ktp, 0, 0, ktd, 0, 0]])
    An = np.array([[0, 1], [-1 / (t1 * t2), -(t1 + t2) / (t1 * t2)]])
    Cn = np.array([[0, d.knut / (t1 * t2)]])
    bh, be = B[:, [0]], B[:, [1]]
    phi_row = np.array([[0, 1, 0, 0, 0, 0, 0]])
    return np.block([[A + bh @ K + be @ T, bh @ Cn], [np.array([[0], [1]]) @ phi_row, An]])


def _numpy_response(cm, plant, d, ktp, ktd, w):
    fn, p = (cm.linear_model_tilt_full, plant.pf) if plant.general else \
        (cm.linear_model_tilt, plant.p)
    A, B, _ = (np.asarray(v, float) for v in fn(p, plant.h, plant.eta))
    Acl = _closed_loop_numpy(A, B, d, ktp, ktd)
    Bd = np.vstack([B[:, 2:5], np.zeros((2, 3))])
    return np.array([np.linalg.solve(1j * x * np.eye(9) - Acl, Bd)[:3] for x in w])


@pytest.mark.parametrize("name", ["paper", "geo_solar"])
def test_tilt_response_equals_a_closed_loop_built_here(cm, name):
    """The tilt design's curves: the tilt-state model closed by
    laws.close_loop_tilt equals the loop written out with numpy."""
    sc = config.example(name)
    d = Design.of(sc.design)
    w = np.array([0.3, 1.0, 1.0001, 2.0, 300.0]) * sc.omega_0
    for ktp, ktd in ((3e-9, -0.4), (1e-6, 0.2)):
        got = fp.tilt_response(sc.plant, dataclasses.replace(d, ktp=ktp, ktd=ktd), w)
        want = _numpy_response(cm, sc.plant, d, ktp, ktd, w)
        assert np.max(np.abs(got - want) / np.abs(want).max(axis=(1, 2))[:, None, None]) < 1e-9


@pytest.mark.parametrize("name", ["paper", "geo_solar"])
def test_tilt_response_without_tilt_gains_is_the_disturbance_polynomials(name):
    """Two independent routes to the same closed loop: the state space of the
    tilt-state model at zero tilt gains and the emitted polynomials."""
    sc = config.example(name)
    w = fp.frequency_grid(sc.omega_0, 0.03, 50)
    got = fp.tilt_response(sc.plant, sc.design, w)
    want = pointing_tf.disturbance_response(sc).at(w)
    scale = np.abs(want).max(axis=(1, 2))[:, None, None]
    assert np.max(np.abs(got - want) / scale) < 1e-7


def _designs(sc):
    """Three distinct designs (not the figure's search: the curves' check)."""
    d = Design.of(sc.design)
    return [fp.PointingDesign("configured", d, "C0", ""),
            fp.PointingDesign("other", dataclasses.replace(d, k=3 * d.k, knut=0.5 * d.knut),
                              "C3", ""),
            fp.PointingDesign("tilt loop", dataclasses.replace(d, ktp=3e-9, ktd=-0.4), "C2", "")]


def _line(ax, label):
    (ln,) = [ln for ln in ax.get_lines() if ln.get_label() == label]
    return np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)


@pytest.mark.slow
def test_bode_curves_and_marks_are_the_models(cm, geo):
    """The plotted magnitudes at omega_0 are |disturbance_response.at(omega_0)|
    (the configured design, yaw and roll from Tx and Tz) and the tilt loop's
    the numpy loop's; the marks are at omega_0 and at the nutation frequency
    of the open-loop linear model's eigenvalues."""
    ds = _designs(geo)
    data = fp.bode_data(geo, ds, n=200)
    fig = fp.draw_bode(geo, ds, data, "test")
    try:
        yaw, roll = fig.axes[:2]
        G0 = pointing_tf.disturbance_response(geo.plant, ds[0].design).at(geo.omega_0)
        Gt = _numpy_response(cm, geo.plant, ds[0].design, 3e-9, -0.4, [geo.omega_0])[0]
        for ax, i in ((yaw, 0), (roll, 1)):
            for j, tq in ((0, "Tx"), (2, "Tz")):
                x, y = _line(ax, f"configured: {tq}")
                assert y[x == geo.omega_0][0] == pytest.approx(abs(G0[i, j]), rel=1e-12)
                x, y = _line(ax, f"tilt loop: {tq}")
                assert y[x == geo.omega_0][0] == pytest.approx(abs(Gt[i, j]), rel=1e-9)
        A, _, _ = cm.linear_model_full(geo.plant.pf, geo.h, geo.eta)
        wn = closed_loop.nutation_frequency(np.linalg.eigvals(np.asarray(A, float)))
        marks = sorted(ln.get_xdata()[0] for ln in yaw.get_lines()
                       if ln.get_label().startswith(("orbit rate", "nutation")))
        assert marks == [pytest.approx(geo.omega_0, rel=1e-15), pytest.approx(wn, rel=1e-9)]
        curves = [_line(yaw, f"{d.name}: Tx")[1] for d in ds]
        assert all(np.max(np.abs(a / b - 1)) > 1e-3 for a, b in
                   ((curves[0], curves[1]), (curves[0], curves[2]), (curves[1], curves[2])))
    finally:
        figures._plt().close(fig)


def test_momentum_drift_is_torque_times_time_over_h(geo):
    ti = geo.plant.inertial_torque
    t = np.array([0.0, 1e5, 4e5])
    want = math.sqrt(ti[0] ** 2 + ti[1] ** 2) * t / abs(geo.h)
    assert np.allclose(fp.momentum_drift(geo, t), want, rtol=1e-14, atol=0)
    assert want[-1] > 0


def test_a_spacecraft_without_torque_falls_back_on_the_solar_example(paper, geo):
    sp, note = fp.pointing_spacecraft(paper)
    assert sp.plant == geo.plant and "geo_solar" in note
    assert fp.pointing_spacecraft(geo)[0] is geo
    assert "pointing" in figures.NAMES


@pytest.mark.slow
def test_pointing_figures_are_written_from_three_computed_designs(geo, monkeypatch):
    """figures --only pointing (quick): both PNGs; the tuned design is
    tune --objective pointing's, the tilt design's gains tilt.choose's, and the
    three differ. One search serves the figure and the check (cached here)."""
    real, runs = tune.tune, {}

    def once(sc, **kw):
        key = (sc.plant, kw.get("budget"), kw.get("objective"))
        if key not in runs:
            runs[key] = real(sc, **kw)
        return runs[key]

    monkeypatch.setattr(tune, "tune", once)
    ds = fp.pointing_designs(geo, 300, None, lambda m: None)
    assert list(runs) == [(geo.plant, 300, "pointing")]
    assert ds[1].design == runs[geo.plant, 300, "pointing"].design
    ch = tilt.choose(geo.plant, ds[0].design)
    assert (ds[2].design.ktp, ds[2].design.ktd) == (ch.ktp, ch.ktd) and ds[2].design.tilt
    assert len({d.design for d in ds}) == 3
    with tempfile.TemporaryDirectory() as tmp:
        paths = figures.make_figures(config.example("paper"), out=tmp, only=["pointing"],
                                     quick=True, stream=None)
        assert [Path(p).name for p in paths] == ["pointing_bode.png", "pointing_simulation.png"]
        for p in paths:
            assert Path(p).read_bytes()[:8] == PNG and Path(p).stat().st_size > 10_000
    assert len(runs) == 1


@pytest.mark.slow
def test_a_stopped_simulation_is_said_on_the_figure(geo):
    """A run that raised NumericalError is not drawn, and the figure says why."""
    ds = _designs(geo)[:2]
    (S,) = fp.simulations(geo, ds[:1], 0.05, lambda m: None, n=51)
    fig = fp.draw_simulation(geo, ds, [S, "simulation stopped: CVODES gave up (details)"], "t")
    try:
        title = fig._suptitle.get_text()
        assert "other: not drawn, simulation stopped: CVODES gave up" in title
        assert "details" not in title
        labels = [ln.get_label() for ln in fig.axes[0].get_lines()]
        assert any(lb.startswith("configured: peak") for lb in labels)
        assert not any(lb.startswith("other") for lb in labels)
    finally:
        figures._plt().close(fig)
