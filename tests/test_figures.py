"""Figures for any sign and range, the output folder, and the simulation's
inputs and failures (issue 6, item 3 and the figures part of "no traceback")."""
import dataclasses
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

from derive.analysis import analyze, config, figures, interop, modes, simulate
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


@pytest.mark.parametrize("rate, match", [
    ((0.05, 0.0, 0.0), r"CV_TOO_MUCH_WORK.*initial_rate = \(0.05, 0, 0\).*nutation cone"),
    ((0.03, 0.0, 0.0), r"left its domain: the roll angle reached 89 deg.*initial_rate = "
                       r"\(0.03, 0, 0\)"),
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
