"""Implausible input is not silent (issue 20, item 8): an orbit outside
160 km of altitude to GEO + 10 %, a nutation or closed-loop frequency above a
fifth of the Nyquist frequency of the sample time, a wheel command that
saturates at its limit each give one line ``warning: FILE: ...`` on stderr
(``--strict``: one ``error:`` line, exit status 2); the trial and bundled
spacecraft give none. The truths are computed here: the orbit radius from
the altitude typed, the closed-loop poles as eigenvalues of the state matrix,
the sampled run's unclipped peak command."""
import math
from argparse import Namespace
from pathlib import Path

import numpy as np
import pytest

from derive.analysis.loops import modes
from derive.analysis.plant import config
from derive.analysis.sim import plausibility as pl
from derive.analysis.sim import simulate
from derive.errors import InputError
from test_cli import run

TRIAL = Path(__file__).resolve().parent / "data" / "trial"
TRIALS = ("microsat", "microsat_ixz0", "geo_negative")


def _microsat_toml(tmp_path, old, new):
    text = (TRIAL / "microsat.toml").read_text()
    assert old in text
    path = tmp_path / "slip.toml"
    path.write_text(text.replace(old, new))
    return path


def _lines(stderr, word):
    return [ln for ln in stderr.splitlines() if ln.startswith(f"{word}:")]


@pytest.fixture(scope="module")
def far(tmp_path_factory):
    """The microsatellite with its altitude typed in metres (550000)."""
    return _microsat_toml(tmp_path_factory.mktemp("far"), "altitude = 550.0 ",
                          "altitude = 550000.0 ")


def test_altitude_in_metres_warns_once(far, monkeypatch):
    """analyze warns once and goes on (the analysis itself, not this test's,
    stubbed out)."""
    from derive.analysis.report import analyze
    monkeypatch.setattr(analyze, "analyze", lambda sc, progress=None, **kw: sc)
    monkeypatch.setattr(analyze, "format_table", lambda sc: f"analysed {sc.source}")
    r = run("analyze", "--config", str(far))
    assert r.returncode == 0 and r.stdout == f"analysed {far}\n", r.stderr
    w = _lines(r.stderr, "warning")
    assert len(w) == 1, r.stderr
    radius = config.R_EARTH_KM + 550000.0
    assert w[0].startswith(f"warning: {far}: [orbit] ")
    assert f"altitude {550000:.6g} km" in w[0] and f"radius {radius:.6g} km" in w[0]
    assert f"{1.1 * pl.GEO_RADIUS_KM:.6g} km" in w[0] and "GEO" not in w[0].split("(")[0]


@pytest.mark.parametrize("command", ["analyze", "tune", "figures"])
def test_strict_makes_the_warning_one_error_line(far, command, tmp_path):
    extra = ["--out", str(tmp_path)] if command == "figures" else []
    r = run(command, "--config", str(far), "--strict", *extra)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and r.stderr.startswith(f"error: {far}: [orbit] ")
    assert "--strict" in r.stderr


def test_the_bounds_of_the_orbit():
    """GEO from the sidereal day (42164 km), the warning just outside each bound."""
    assert pl.GEO_RADIUS_KM == pytest.approx(42164.17, abs=0.01)
    sc = config.load(TRIAL / "microsat.toml")

    def at_radius(r):
        return sc.with_overrides(omega_0=math.sqrt(config.MU_EARTH_KM3_S2 / r ** 3))
    low = config.R_EARTH_KM + pl.MIN_ALTITUDE_KM
    assert pl.orbit_warnings(at_radius(low * 1.0001)) == []
    assert "below the lowest altitude 160 km" in pl.orbit_warnings(at_radius(low * 0.9999))[0]
    assert pl.orbit_warnings(at_radius(pl.MAX_RADIUS_KM * 0.9999)) == []
    assert "+ 10 %" in pl.orbit_warnings(at_radius(pl.MAX_RADIUS_KM * 1.0001))[0]


def test_a_huge_wheel_momentum_warns_of_the_nutation(tmp_path):
    """h = 800 N m s on the microsatellite (Ix Iy ~ 4 kg m^2): nutation at
    ~208 rad/s against the sample time of the controller of the body as
    designed (h = 0.8 N m s, the default dt of its design)."""
    dt = simulate.default_dt(config.load(TRIAL / "microsat.toml"))
    sc = config.load(_microsat_toml(tmp_path, "h = 0.8 ", "h = 800.0 "))
    w = pl.check(sc, dt)
    assert len(w) == 1 and w[0].startswith(f"{sc.source}: the open-loop nutation frequency")
    w_nut = modes.nutation_frequency(sc)
    assert w_nut == pytest.approx(800.0 / math.sqrt(sc.Ix * sc.Iy), rel=0.01)
    assert f"{w_nut:.4g} rad/s" in w[0] and f"{math.pi / dt / 5:.4g} rad/s" in w[0]
    assert f"dt = {dt:.4g} s" in w[0]


@pytest.mark.slow
def test_a_configured_sample_time_warns_from_the_command_line(tmp_path):
    """The same slip with the flight code's ``[controller] dt`` in the file:
    ``analyze`` warns of the nutation once, and ``--strict`` stops it."""
    path = _microsat_toml(tmp_path, "h = 0.8 ", "h = 800.0 ")
    path.write_text(path.read_text() + "\n[controller]\ndt = 0.5\n")
    sc = config.load(path)
    assert sc.dt == 0.5
    r = run("analyze", "--config", str(path))
    warned = _lines(r.stderr, "warning")
    assert len(warned) == 1 and "nutation frequency" in warned[0], r.stderr
    assert f"{math.pi / 0.5 / 5:.4g} rad/s" in warned[0]
    strict = run("analyze", "--config", str(path), "--strict")
    assert strict.returncode == 2 and len(_lines(strict.stderr, "error")) == 1


def test_a_fast_closed_loop_pole_warns():
    """The paper's design at a sample time between the two bounds: its
    fastest closed-loop pole (eigenvalues of the combined law's state
    matrix) is above a fifth of Nyquist, the nutation below."""
    sc = config.example("paper")
    g = sc.gains()
    fast = np.max(np.abs(np.linalg.eigvals(modes.state_matrix(sc, "combined", **g))))
    w_nut = modes.nutation_frequency(sc)
    assert w_nut < fast
    dt = math.pi / 5 / math.sqrt(w_nut * fast)          # w_nut < pi / (5 dt) < fast
    w = pl.check(sc, dt)
    assert len(w) == 1 and "nutation" not in w[0]
    assert f"|s| = {fast:.4g} rad/s" in w[0]


@pytest.mark.parametrize("name", TRIALS + config.EXAMPLES)
def test_the_trial_and_bundled_files_give_no_warning(name):
    sc = config.load(TRIAL / f"{name}.toml") if name in TRIALS else config.example(name)
    assert pl.check(sc) == []


def test_a_saturated_wheel_command_warns():
    """The sampled law's command clipped at half its unclipped peak: the run
    says saturated, the warning names the limit; unclipped and continuous
    runs give none; check_sampled (tune's re-check) reports the same."""
    sc = config.example("paper")
    free = simulate.simulate(sc, duration=200.0, law="sampled", dt=2.0)
    peak = float(np.max(np.abs(free.h_dot)))
    assert free.saturated is False and pl.saturation_warnings(sc, free) == []
    clipped = simulate.simulate(sc, duration=200.0, law="sampled", dt=2.0, hdot_max=peak / 2)
    assert clipped.saturated and clipped.hdot_max == peak / 2
    w = pl.saturation_warnings(sc, clipped, "the tuned design")
    assert len(w) == 1 and f"hdot_max = {peak / 2:.4g} in-lbf" in w[0]
    assert w[0].startswith(f"{sc.source}: the tuned design's wheel command saturates")
    assert pl.saturation_warnings(sc, simulate.simulate(sc, duration=50.0, n=51)) == []
    r = simulate.check_sampled(sc, dt=2.0, hdot_max=peak / 2)
    assert r["saturated"] and r["hdot_max"] == peak / 2 and r["hdot_peak"] == peak / 2
    assert len(pl.saturation_warnings(sc, r)) == 1
    assert "the command reached its limit hdot_max" in simulate.format_sampled_check(r)


def test_each_warning_is_printed_once_and_strict_raises(capsys):
    from derive.analysis import cli
    args = Namespace(strict=False)
    cli.warn(args, ["f.toml: a", "f.toml: b"])
    cli.warn(args, ["f.toml: a"])
    assert capsys.readouterr().err.splitlines() == ["warning: f.toml: a", "warning: f.toml: b"]
    with pytest.raises(InputError, match=r"^f.toml: a; f.toml: b \(--strict"):
        cli.warn(Namespace(strict=True), ["f.toml: a", "f.toml: b"])
