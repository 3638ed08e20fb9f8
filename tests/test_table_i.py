"""Table I: roots of the derived Delta, A, B, Gamma at the paper's parameters
against the spec's values (what (19), (22) give), and the sign of k."""
import numpy as np
import pytest
import sympy as sp

from support import spec_forms as S
from derive.model import closed_loop, numeric
from derive.model.symbols import Ix, Iy, Iz, Ixz, h, k, kd, kp, s, w0

VALS = {Ix: 17581, Iy: 16533, Iz: 3529, Ixz: 482, h: 475, w0: sp.Rational(72722, 10**9)}


def _roots(expr):
    coeffs = [float(c) for c in sp.Poly(sp.expand(expr.subs(VALS)), s).all_coeffs()]
    return np.roots(coeffs)


@pytest.mark.parametrize("name", ["Gamma", "Delta", "A", "B"])
def test_table_i_roots(derivation, name):
    expr = {"Gamma": derivation.tp_phys.Gamma, "Delta": derivation.tp_phys.Delta,
            "A": derivation.tp_phys.A, "B": derivation.tp_phys.B}[name]
    want, nzero, digits = S.TABLE_I[name]
    got = _roots(expr)
    scale = max(abs(got))
    zeros = got[abs(got) < 1e-9 * scale]
    assert len(zeros) == nzero
    rest = got[abs(got) >= 1e-9 * scale]
    assert len(rest) == 2 * len(want)
    for re, im in want:
        target = complex(re, im)
        # half a unit in the last printed significant digit
        tol = 0.5 * 10.0 ** (np.floor(np.log10(abs(target))) - (digits - 1))
        for sign in (1, -1):
            z = target * sign if im == 0 else complex(0, sign * im)
            best = rest[np.argmin(abs(rest - z))]
            assert abs(best.imag - z.imag) <= tol and abs(best.real - z.real) <= tol + 1e-12 * abs(z), (name, best, z)


def test_paper_nutation_entries_do_not_follow_from_the_equations(derivation):
    """The paper prints ±2.805e-2 i (Gamma) and ±2.785e-2 i (Delta); the
    equations give 2.78559e-2 and 2.78033e-2: the report must show both."""
    g = _roots(derivation.tp_phys.Gamma)
    d = _roots(derivation.tp_phys.Delta)
    # the paper prints four digits: the computed roots round elsewhere
    assert float(f"{max(abs(g)):.3e}") == 2.786e-2 != 2.805e-2
    assert float(f"{max(abs(d)):.3e}") == 2.780e-2 != 2.785e-2


def test_sign_of_k_from_the_model(derivation):
    """Spec: at k = +1 the nutation roots of (31) have real part -4.55e-4,
    at k = -1 +4.49e-4 (KP = 20, KD = 150)."""
    vals = {**VALS, kp: 20, kd: 150}
    om = 475 / np.sqrt(17581 * 16533)
    sens, root0 = closed_loop.k_damping_sensitivity(derivation.cl_pd, vals, om)
    assert sens.real < 0          # so k > 0 damps nutation
    for kv, want in ((1, -4.55e-4), (-1, 4.49e-4)):
        r = _roots(derivation.cl_pd.subs({**vals, k: kv}))
        nut = r[np.argmin(abs(abs(r.imag) - om))]
        assert nut.real == pytest.approx(want, abs=0.005e-4)
    # first-order prediction agrees with the k = +1 root to a few percent
    assert sens.real == pytest.approx(-4.55e-4, rel=0.05)


def test_report_numbers_are_deterministic_roots(derivation):
    r = numeric.roots(derivation.tp_phys.Gamma, {**S.PAPER, "eta": 0})
    assert sum(1 for z in r if z == 0) == 2
    assert max(abs(z) for z in r) == pytest.approx(2.78559e-2, rel=2e-6)
