"""The wheel-tilt gains of a spacecraft with Ixz < 0 and h < 0 (the trial
GEO file): the search's orbit-rate pair is the oscillatory root nearest
j omega_0, never the free tilt's real root s = 0 (which once divided by zero)."""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from derive.analysis.loops import tilt as atilt
from derive.analysis.plant import config
from derive.analysis.plant.types import Design
from derive.model import closed_loop

TRIAL = Path(__file__).resolve().parent / "data" / "trial"


def test_orbit_root_is_oscillatory():
    w0 = 7.2722e-05
    roots = np.array([-2.84e-2 + 1.88e-2j, -2.84e-2 - 1.88e-2j, -1.236e-6 + 1.4674e-4j,
                      -1.236e-6 - 1.4674e-4j, 0.0])
    assert closed_loop.orbit_root(roots, w0) == roots[2]
    assert closed_loop.orbit_root(np.array([-1.0, 0.0]), w0) == 0.0


@pytest.mark.slow
def test_tilt_gains_of_the_negative_geo_spacecraft():
    sc = config.load(TRIAL / "geo_negative.toml")
    base = dataclasses.replace(Design.of(sc.design), ktp=0.0, ktd=0.0)
    ch = atilt.choose(sc.plant, base)
    assert np.isfinite(ch.with_tilt.zeta_orbit) and np.isfinite(ch.without.zeta_orbit)
    assert ch.without.orbit.imag > 0 and ch.with_tilt.orbit.imag > 0
