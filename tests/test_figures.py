"""Figures for any sign and range, the output folder, and the simulation's
inputs and failures (the figures part of "no traceback")."""
import dataclasses
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

from derive.analysis.report import analyze
from derive.analysis.plant import config
from derive.analysis.report import figures
from derive.analysis.loops import interop
from derive.analysis.loops import loops
from derive.analysis.loops import modes
from derive.analysis.sim import simulate
from derive.errors import InputError, NumericalError, OutputError

PNG = b"\x89PNG\r\n\x1a\n"


def _variant(name="paper", **kw):
    return dataclasses.replace(config.example(name), **kw)


@pytest.fixture(scope="module")
def cases():
    """Spacecraft derived from the bundled ones: the damping sign of k and
    K_nut flips with Ixz and with h; si_example's k range has no upper end."""
    scs = {"paper": config.example("paper"),
           "ixz_neg": _variant(Ixz=-482.0),
           "h_neg": _variant(h=-475.0),
           "si": config.example("si_example")}
    return {n: (sc, analyze.analyze(sc)) for n, sc in scs.items()}


def _png(p):
    return Path(p).read_bytes()[:8] == PNG and Path(p).stat().st_size > 10_000


# --------------------------------------------------------------------------
# sweeps and labels (computed apart from the plotting)
# --------------------------------------------------------------------------

@pytest.mark.slow
def test_k_sweep_paper(cases):
    sc, res = cases["paper"]
    sw = figures.k_sweep(sc, res)
    hi = res["pd"]["k_stable_range"][1]
    assert sw.lo == -sw.hi and sw.hi == pytest.approx(1.25 * hi)
    assert sw.stable_text == f"0 < k < {hi:.6g}" and not sw.unbounded
    assert [b for b in sw.boundaries if b != 0] == [pytest.approx(hi)]
    assert sw.damping_text == "nutation damped for k > 0"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ixz_neg", "h_neg"])
def test_k_sweep_negative_damping_sign(cases, name):
    """Ixz < 0 or h < 0: the stable k range is (-72.3, 0); the sweep covers
    it (the old code took its upper end 0 as the scale: an empty colour range)."""
    sc, res = cases[name]
    lo, hi = res["pd"]["k_stable_range"]
    assert lo < -70 and hi == 0.0                    # the exact analysis, for reference
    sw = figures.k_sweep(sc, res)
    assert sw.lo < lo < 0 < sw.hi and sw.lo == -sw.hi
    assert sw.stable_text == f"{lo:.6g} < k < 0"
    assert sw.damping_text == "nutation damped for k < 0"
    assert [b for b in sw.boundaries if b != 0] == [pytest.approx(lo)]


@pytest.mark.slow
def test_k_sweep_unbounded(cases):
    """si_example: stable for every k > 0. No boundary is invented, the label
    says "unbounded", and the sweep reaches the gain at which the roll term of
    (31) is as large as the pitch term at the nutation frequency."""
    sc, res = cases["si"]
    assert res["pd"]["k_stable_range"] == [0.0, None]
    sw = figures.k_sweep(sc, res)
    assert sw.unbounded and "unbounded" in sw.stable_text
    assert sw.stable_text == "k > 0 (unbounded above)"
    assert [b for b in sw.boundaries if b != 0] == []
    assert any("unbounded" in n for n in sw.notes)
    # independent: |(KP + KD s) Delta| / |(KP + KD s) B| from (19), (24), numpy only
    delta, _, b, _ = (np.asarray(x) for x in loops.transfer(sc.p, sc.h))
    wn = res["nutation_frequency"]
    gc = np.array([sc.kd, sc.kp])
    size = lambda c: np.sum(np.abs(c) * wn ** np.arange(c.size)[::-1])
    k_eq = size(np.convolve(gc, delta)) / size(np.convolve(gc, b))
    assert sw.hi == pytest.approx(1.25 * k_eq, rel=1e-9)
    assert sw.hi > 10 * abs(sc.k)


@pytest.mark.slow
def test_knut_sweep_covers_the_sign_of_the_stable_set(cases):
    """Fig. 8 swept only K_nut > 0; with Ixz < 0 or h < 0 the stable set is
    at negative K_nut."""
    sc, res = cases["paper"]
    sw = figures.knut_sweep(sc, res)
    crit = res["nutation_network"]["knut_critical"]
    assert (sw.lo, sw.hi) == (0.0, pytest.approx(1.5 * crit))
    assert sw.stable_text == f"0 < K_nut < {crit:.6g}"
    for name in ("ixz_neg", "h_neg"):
        sc, res = cases[name]
        (lo, hi), = res["nutation_network"]["knut_stable_intervals"]
        assert lo < 0 and hi == 0.0
        sw = figures.knut_sweep(sc, res)
        assert sw.lo <= 1.5 * lo and sw.hi >= sc.knut     # the stable set and the design
        assert sw.stable_text == f"{lo:.6g} < K_nut < 0"
        assert [b for b in sw.boundaries if b != 0] == [pytest.approx(lo)]


def test_range_text():
    assert figures.range_text("k", []) == "no k"
    assert figures.range_text("k", [(None, None)]) == "every k (unbounded)"
    assert figures.range_text("k", [(None, -2.0)]) == "k < -2 (unbounded below)"
    assert figures.range_text("k", [(-3.0, -1.0), (0.0, None)]) == \
        "-3 < k < -1 or k > 0 (unbounded above)"


def test_bode_curves_use_the_configured_eta():
    """Fig. 2 at eta != 0: the responses of the linear model at that eta
    (python-control's evaluation of plant_ss), not (21)-(24) at eta = 0."""
    sc = _variant(eta=0.3)
    w = np.logspace(-4, -1, 7)
    curves, title = figures.bode_curves(sc, 1j * w)
    ss = interop.plant_ss(sc)
    ref = np.array([ss(1j * x)[:, 0] for x in w])          # rows: psi, phi, theta
    for (val, _), i in zip(curves, (2, 0, 1)):
        assert np.allclose(val, ref[:, i], rtol=1e-8)
    assert "eta = 0.3" in title


# --------------------------------------------------------------------------
# the figure files
# --------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("name", ["ixz_neg", "h_neg", "si"])
def test_root_locus_figures_written(cases, name, tmp_path):
    """Figs. 4 and 8 are drawn over the computed sweeps (the progress lines
    give the swept ranges) for either damping sign and an unbounded range."""
    import io
    sc, res = cases[name]
    log = io.StringIO()
    paths = figures.make_figures(sc, out=tmp_path, only=["fig4", "fig8"], quick=True,
                                 stream=log)
    assert [p.name for p in paths] == ["fig4_root_locus_k.png", "fig8_root_locus_knut.png"]
    assert all(_png(p) for p in paths)
    text = log.getvalue()
    for sw, gain in ((figures.k_sweep(sc, res), "k"), (figures.knut_sweep(sc, res), "K_nut")):
        assert f"values of {gain} in [{sw.lo:.4g}, {sw.hi:.4g}]" in text


# --------------------------------------------------------------------------
# the output folder
# --------------------------------------------------------------------------

def test_default_out_is_the_working_directory(tmp_path, monkeypatch):
    """Without --out nothing is written into the committed generated/figures/."""
    monkeypatch.chdir(tmp_path)
    assert figures.prepare_out(None) == Path("figures")
    assert (tmp_path / "figures").is_dir()
    import inspect
    assert inspect.signature(figures.make_figures).parameters["out"].default is None
    assert figures.DEFAULT_OUT == Path("figures")


def test_out_is_a_file(tmp_path, monkeypatch):
    f = tmp_path / "taken"
    f.write_text("x")
    monkeypatch.setattr(analyze, "analyze", lambda *a: pytest.fail("work before the check"))
    with pytest.raises(OutputError, match="taken.*is a file"):
        figures.make_figures(config.example("paper"), out=f, stream=None)
    with pytest.raises(OutputError, match="taken.*is a file"):
        figures.prepare_out(f / "sub")


def test_out_not_writable(tmp_path, monkeypatch):
    """A folder that cannot be written (as for a non-root user in a read-only
    folder; simulated, since the tests may run as root)."""
    def refuse(*a, **k):
        raise PermissionError(13, "Permission denied")
    monkeypatch.setattr(tempfile, "TemporaryFile", refuse)
    with pytest.raises(OutputError, match=r"ro.*not writable.*Permission denied"):
        figures.prepare_out(tmp_path / "ro")


@pytest.mark.slow
def test_png_write_failure_is_an_output_error(tmp_path, monkeypatch):
    import matplotlib.figure

    def full(*a, **k):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", full)
    with pytest.raises(OutputError, match="fig2_bode.png.*No space left"):
        figures.make_figures(config.example("paper"), out=tmp_path, only=["fig2"],
                             stream=None)


# --------------------------------------------------------------------------
# the simulation: inputs checked first, failures as NumericalError
# --------------------------------------------------------------------------

def test_duration_out_of_range_is_an_input_error(monkeypatch, tmp_path):
    """duration = 1e9 s (4.4 million nutation periods) ran into CVODES'
    CV_TOO_MUCH_WORK; now it is refused first, with the accepted range."""
    sc = _variant(duration=1e9)
    period = 2 * math.pi / modes.nutation_frequency(sc)
    tmax = simulate.MAX_NUTATION_PERIODS * period
    import re
    with pytest.raises(InputError, match=re.escape(f"[simulation] duration must be in "
                                                   f"(0, {tmax:.4g}] s") + ".*got 1000000000.0"):
        simulate.simulate(sc)
    monkeypatch.setattr(analyze, "analyze", lambda *a: pytest.fail("work before the check"))
    with pytest.raises(InputError, match="duration"):
        figures.make_figures(sc, out=tmp_path, only=["fig6"], stream=None)


@pytest.mark.parametrize("rate, match", [
    ((0.05, 0.0, 0.0), r"CV_TOO_MUCH_WORK.*\[simulation\] initial_rate = \(0.05, 0, 0\)"
                       r".*nutation cone"),
    ((0.03, 0.0, 0.0), r"left its domain: the roll angle reached 89 deg.*\[simulation\] "
                       r"initial_rate = \(0.03, 0, 0\)"),
])
def test_large_initial_rate_is_a_numerical_error(rate, match):
    """initial_rate = [0.05, 0, 0] ended in a CVODES traceback (after 6 s);
    now one NumericalError naming the initial rate, within a second."""
    import time
    sc = _variant(initial_rate=rate)
    t = time.perf_counter()
    with pytest.raises(NumericalError, match=match):
        simulate.simulate(sc, {"k": 0.0, "knut": 0.0})
    assert time.perf_counter() - t < 3.0


def test_bad_initial_rate_shape():
    with pytest.raises(InputError, match=r"initial_rate must be 3 finite numbers"):
        simulate.simulate(config.example("paper"), initial_rate=(1e-4, 0.0))
    with pytest.raises(InputError, match=r"initial_rate must be 3 finite numbers"):
        simulate.simulate_linear(config.example("paper"), initial_rate=(math.nan, 0, 0))


def test_long_simulation_reports_progress():
    sc = config.example("leo_small")
    period = 2 * math.pi / modes.nutation_frequency(sc)
    lines = []
    S = simulate.simulate(sc, duration=1.2 * simulate.LONG_NUTATION_PERIODS * period,
                          progress=lines.append)
    assert len(lines) == simulate.SEGMENTS and "100 %" in lines[-1]
    assert np.all(np.isfinite(S.x))
    short = []
    simulate.simulate(sc, progress=short.append)
    assert short == []
