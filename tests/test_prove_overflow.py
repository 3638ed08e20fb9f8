"""The float-overflow facts behind the polynomial alarms of ``make prove``
(prove/overflow.py, beyond the paper).

* the module reads the emitted C statements and evaluates them as the C
  library does: its double evaluation equals the double library's output;
* a true overflow: the float general-model polynomials
  (``bm_charpoly_combined_full``, ``bm_charpoly_tilt_full``,
  ``bm_disturbance_polynomials_full``) return ``BM_ERR_OVERFLOW`` (outputs
  cleared) at a legal corner of the documented box where the double library
  returns a coefficient beyond FLT_MAX (so no float result exists), and
  ``BM_OK`` with finite outputs just inside it;
* the artefacts: on every legal corner of the box the module's grid holds,
  float ``bm_charpoly_combined``, ``bm_charpoly_tilt`` and
  ``bm_disturbance_polynomials`` return
  ``BM_OK`` with finite outputs (the EVA alarms there are interval bounds).
"""
import importlib.util

import numpy as np
import pytest

from derive.model import validity
from support import cbuild as cb

_spec = importlib.util.spec_from_file_location("prove_overflow",
                                               cb.ROOT / "prove" / "overflow.py")
overflow = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(overflow)

FLT_MAX = float(np.finfo(np.float32).max)
CODES = cb.header_error_codes()


def _v(name):
    return validity.constant(name).value


def _gains_at_max():
    """h, eta, kp, kd, k, knut, tau1, tau2 at their documented maxima."""
    return (_v("BM_H_MAX"), _v("BM_ETA_MAX"), _v("BM_KP_MAX"), _v("BM_KD_MAX"),
            _v("BM_K_MAX"), _v("BM_KNUT_MAX"), _v("BM_TAU_MAX"), _v("BM_TAU_MAX"))


def _general_body(product):
    """A general body: every moment at its range's upper end, the product of
    inertia Ixy at ``product`` times it (legal: the triangle inequality
    holds), the fastest orbit, gravity gradient on."""
    i = _v("BM_I_MAX")
    return [i, i, i, product * i, 0.0, 0.0, _v("BM_OMEGA0_MAX"), 1.0]


@pytest.mark.parametrize("fn", ["bm_charpoly_combined", "bm_disturbance_polynomials_full"])
def test_statements_evaluate_as_the_double_library(fn, clib):
    names = [e for a, el in overflow.arguments(fn) for e in (el if el else [a])]
    rng = np.random.default_rng(3)
    pts = []
    while len(pts) < 20:
        sc = dict(Ix=rng.uniform(800, 1200), Iy=rng.uniform(800, 1200),
                  Iz=rng.uniform(800, 1200), Ixy=rng.uniform(-50, 50),
                  Ixz=rng.uniform(-50, 50), Iyz=rng.uniform(-50, 50),
                  omega_0=rng.uniform(5e-4, 2e-3), gg=1.0, h=rng.uniform(-50, 50),
                  eta=rng.uniform(-0.5, 0.5), kp=rng.uniform(-1, 1), kd=rng.uniform(-20, 20),
                  k=rng.uniform(-2, 2), knut=rng.uniform(-50, 50),
                  tau1=rng.uniform(1, 10), tau2=rng.uniform(1, 10))
        pts.append([sc[n] for n in names])
    pts = np.array(pts)
    assert overflow.legal(fn, names, [pts[:, i] for i in range(len(names))]).all()
    _, values = overflow.evaluate(overflow.statements(fn),
                                  overflow._inputs(fn, names, pts))
    vec = names[:len(names) - 8]
    for j, x in enumerate(pts):
        scal = x[len(vec):]
        if fn == "bm_charpoly_combined":
            rc, *outs = clib.charpoly_combined(x[:len(vec)], *scal)
            arrays = {"coeffs": outs[0]}
        else:
            rc, den, num = clib.disturbance_polynomials_full(x[:len(vec)], *scal)
            arrays = {"den": den, "num": num.ravel()}
        assert rc == CODES["BM_OK"]
        for target, v in values.items():
            arr, i = target[:-1].split("[")
            ref = arrays[arr][int(i)]
            scale = max(abs(ref), 1e-300)
            assert abs(v[j] - ref) <= 1e-9 * scale, (target, v[j], ref)


@pytest.mark.parametrize("fn", ["charpoly_combined_full", "charpoly_tilt_full",
                                "disturbance_polynomials_full"])
@pytest.mark.parametrize("product", [0.03, 0.5])
def test_general_float_overflow_is_true(fn, product, clib, clib_float):
    """The float library returns BM_ERR_OVERFLOW (outputs cleared) exactly
    where the double result passes FLT_MAX: at Ixy = I/2 (a coefficient of
    about 4e39), not at 0.03 I (about 2.5e38)."""
    pf = _general_body(product)
    args = _gains_at_max() + ((_v("BM_KTP_MAX"), _v("BM_KTD_MAX")) if "tilt" in fn else ())
    names = list(overflow.VECTORS["pf"]) + [n for n, _ in overflow.arguments("bm_" + fn)[1:]]
    assert overflow.legal("bm_" + fn, names, [np.array([v]) for v in pf + list(args)]).all()
    rc, *outs = getattr(clib, fn)(pf, *args)
    assert rc == CODES["BM_OK"] and all(np.isfinite(o).all() for o in outs)
    beyond = max(float(np.abs(o).max()) for o in outs) > FLT_MAX
    assert beyond == (product == 0.5)
    rc_f, *outs_f = getattr(clib_float, fn)(pf, *args)
    if beyond:
        assert rc_f == CODES["BM_ERR_OVERFLOW"] and not any(o.any() for o in outs_f)
    else:
        assert rc_f == CODES["BM_OK"] and all(np.isfinite(o).all() for o in outs_f)


@pytest.mark.slow
@pytest.mark.parametrize("fn", ["bm_charpoly_combined", "bm_charpoly_tilt",
                                "bm_disturbance_polynomials"])
def test_float_finite_on_every_legal_corner(fn, clib_float):
    names, pts = overflow.grid(fn)
    assert len(pts) > 1000
    call = getattr(clib_float, fn[len("bm_"):])
    bad = []
    for x in pts:
        rc, *outs = call(x[:5], *x[5:])
        if rc != CODES["BM_OK"] or not all(np.isfinite(o).all() for o in outs):
            bad.append((rc, dict(zip(names, x))))
    assert not bad, bad[:3]
