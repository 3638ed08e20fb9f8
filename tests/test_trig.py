"""The C library's own sine and cosine (``bm_sin_bounded``, ``bm_cos_bounded``
of ``bias_momentum.h``; the numbers of :mod:`derive.codegen.trig`).

* Their error, measured by a C harness against mpmath at 130 bits, is within
  :data:`derive.codegen.trig.ERROR_BOUND_ULP` ulp over the whole domain, in
  both precisions, and within 1 ulp below the fast path's bound; exact
  values where correct rounding is exact.
* Every sine and cosine the generated functions call takes an input the
  validity table bounds inside the domain, tested before the call.
* The objects call no libm ``sin`` or ``cos`` (unless built with
  ``-DBM_TRIG_LIBM``, which then agrees with them).
"""
import os
import re
import subprocess

import mpmath
import numpy as np
import pytest

from derive.codegen import trig
from support import cbuild

TYPES = {"double": np.float64, "float": np.float32}


def _harness(tmp_path, precision, extra=()):
    exe = tmp_path / f"trig_{precision}{'_libm' if extra else ''}"
    cbuild.run(cbuild.compile_command(exe, precision, [str(cbuild.TESTS / "trig_harness.c")],
                                      extra=extra))
    return exe


def _run(exe, x, tmp_path):
    src, dst = tmp_path / "in.bin", tmp_path / "out.bin"
    x.tofile(src)
    subprocess.run([str(exe), str(src), str(dst)], check=True)
    return np.fromfile(dst, dtype=x.dtype).reshape(-1, 2)


def _points(t):
    """Uniform draws over the callers' range (4 pi) and the whole domain,
    the neighbourhood of every multiple of pi/4 up to the domain, of the fast
    path's bound, and tiny values."""
    rng = np.random.default_rng(20021)
    x = [rng.uniform(-4 * np.pi, 4 * np.pi, 30000), rng.uniform(-trig.FAST, trig.FAST, 8000),
         rng.uniform(-trig.DOMAIN, trig.DOMAIN, 8000)]
    centres = [k * np.pi / 4 for k in range(-int(trig.DOMAIN / (np.pi / 4)),
                                           int(trig.DOMAIN / (np.pi / 4)) + 1)]
    centres += [trig.FAST, -trig.FAST]
    for c in centres:
        v = t(c)
        for _ in range(4):
            x.append([v])
            v = np.nextafter(v, t(np.inf))
        v = t(c)
        for _ in range(4):
            v = np.nextafter(v, t(-np.inf))
            x.append([v])
    x.append([1e-30, -1e-30, 1e-8, -1e-8, 1e-3, np.finfo(t).tiny, trig.DOMAIN, -trig.DOMAIN])
    x = np.concatenate([np.asarray(a, dtype=t) for a in x])
    return x[np.abs(x) <= trig.DOMAIN]


def _ulp_errors(x, y, f, t):
    """|y - f(x)| in units in the last place of f(x) in type ``t`` (mpmath truth)."""
    out = np.empty(len(x))
    with mpmath.workprec(130):
        for i, (xi, yi) in enumerate(zip(x, y)):
            truth = f(mpmath.mpf(float(xi)))
            ulp = float(np.spacing(t(abs(float(truth))))) if truth != 0 else float(
                np.finfo(t).smallest_subnormal)
            out[i] = float(abs(mpmath.mpf(float(yi)) - truth)) / ulp
    return out


@pytest.mark.slow
@pytest.mark.parametrize("precision", ["double", "float"])
def test_error_within_the_stated_bound(tmp_path, precision):
    t = TYPES[precision]
    x = _points(t)
    y = _run(_harness(tmp_path, precision), x, tmp_path)
    assert np.all(np.isfinite(y))
    fast = np.abs(x) <= t(trig.FAST)
    for j, f in enumerate((mpmath.sin, mpmath.cos)):
        e = _ulp_errors(x, y[:, j], f, t)
        worst = int(np.argmax(e))
        assert e.max() <= trig.ERROR_BOUND_ULP, (precision, f.__name__, x[worst], e.max())
        assert e[fast].max() <= trig.FAST_ERROR_BOUND_ULP, (precision, f.__name__)


@pytest.mark.parametrize("precision", ["double", "float"])
def test_exact_values(tmp_path, precision):
    """sin 0 = 0 and cos 0 = 1 exactly (the sign of a zero sine is not
    kept: -0 gives +0); below the square root of the precision's epsilon,
    sin x = x and cos x = 1 exactly, as correct rounding gives."""
    t = TYPES[precision]
    tiny = float(np.sqrt(np.finfo(t).eps)) / 4
    x = np.array([0.0, -0.0, tiny, -tiny, 1e-30, -1e-30], dtype=t)
    y = _run(_harness(tmp_path, precision), x, tmp_path)
    assert np.all(y[:2, 0] == 0) and np.all(y[:, 1] == 1)
    assert np.array_equal(y[2:, 0], x[2:])


@pytest.mark.parametrize("precision", ["double", "float"])
def test_libm_switch_agrees(tmp_path, precision):
    """``-DBM_TRIG_LIBM`` maps BM_SIN and BM_COS to libm; both agree within
    the bound plus libm's own ulp."""
    t = TYPES[precision]
    x = _points(t)
    own = _run(_harness(tmp_path, precision), x, tmp_path)
    libm = _run(_harness(tmp_path, precision, ("-DBM_TRIG_LIBM",)), x, tmp_path)
    ref = np.stack([np.sin(x.astype(np.float64)), np.cos(x.astype(np.float64))], axis=1)
    assert np.array_equal(libm.astype(np.float64), ref.astype(t).astype(np.float64)) or \
        np.max(np.abs(libm - ref) / np.spacing(np.abs(ref).astype(t))) <= 1.0
    gap = np.abs(own.astype(np.float64) - libm) / np.spacing(np.abs(libm))
    assert gap.max() <= trig.ERROR_BOUND_ULP + 1.0
    assert np.any(own != libm), "the switch changed nothing: BM_TRIG_LIBM is not read"


def test_every_argument_is_range_checked_inside_the_domain():
    """The argument of every BM_SIN and BM_COS of the generated sources is an
    input whose header bound is inside the domain, and its range test comes
    before the first call in the same source."""
    header = cbuild.header_text()
    bounds = {"psi": "BM_ANGLE_MAX", "phi": "BM_ANGLE_MAX", "theta": "BM_ANGLE_MAX",
              "eta": "BM_ETA_MAX", "nu": "BM_ANGLE_MAX"}
    seen = set()
    for src in cbuild.sources():
        text = src.read_text()
        for m in re.finditer(r"BM_(?:SIN|COS)\(([^()]*)\)", text):
            arg = m.group(1)
            assert arg in bounds, f"{src.name}: BM_SIN/BM_COS of {arg!r}, not a bounded input"
            bound = bounds[arg]
            value = float(re.search(rf"^#define {bound} BM_R\(([-0-9.e+]+)\)", header,
                                    re.M).group(1))
            assert value <= trig.DOMAIN, (bound, value)
            test = re.search(rf"BM_FABS\({arg}\)\)?,? *(?:<=)? *{bound}", text)
            assert test and test.start() < m.start(), f"{src.name}: {arg} used before its test"
            seen.add(arg)
    assert seen == set(bounds)


def test_objects_call_no_libm_sine_or_cosine(tmp_path):
    """The whole library in both precisions (the tests' shared objects)
    imports no sin, cos or sincos of either precision; ``bm_dynamics.c``
    built with -DBM_TRIG_LIBM does import them (the check can fail)."""
    names = {"sin", "cos", "sincos", "sinf", "cosf", "sincosf"}

    def imported(path, dynamic):
        out = subprocess.run(["nm", "-u", *(["-D"] if dynamic else []), str(path)],
                             check=True, capture_output=True, text=True).stdout
        return names & {w.split("@")[0] for w in out.split()}

    for precision, so in cbuild.build_shared_all(tmp_path).items():
        assert imported(so, True) == set(), precision
        obj = tmp_path / f"libm_{precision}.o"
        cbuild.run(cbuild.compile_command(obj, precision, [str(cbuild.GEN_C / "bm_dynamics.c")],
                                          extra=("-DBM_TRIG_LIBM",), link=False))
        assert imported(obj, False), precision
