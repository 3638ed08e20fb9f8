"""Exact stability boundaries (derive/model/stability.py) against eigenvalue bisection,
the exact replay of the generated CasADi against the symbolic derivation, and
the orbit-rate pair at k = 0 / K_nut = 0."""
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from derive.model import numeric, stability
from derive.analysis.loops import exact
from derive.model.symbols import k, knut, kp, s, w0

P = [17581, 16533, 3529, 482, 7.2722e-5]
H = 475
PAPER = {"Ix": 17581, "Iy": 16533, "Iz": 3529, "Ixz": 482, "h": 475, "omega_0": 7.2722e-5,
         "kp": 20, "kd": 150}
TAU_Q = 1 / sp.Rational("0.0278")   # the spec's tau1 = tau2 = 1/2.78e-2 s, exactly
TAU = float(TAU_Q)


# --------------------------------------------------------------------------
# eigenvalue bisection: independent of the Hurwitz code (numpy.roots on the
# double-precision coefficients of the generated CasADi functions)
# --------------------------------------------------------------------------

def _max_re(coeffs, exclude_orbit=False):
    r = np.roots(np.asarray(coeffs, float).ravel())
    if exclude_orbit:
        r = r[np.abs(r) >= 2 * P[4]]
    return r.real.max()


def _orbit_re(coeffs):
    r = np.roots(np.asarray(coeffs, float).ravel())
    return r[np.argmin(np.abs(r - 1j * P[4]))].real


def _bisect(f, lo, hi, n=80):
    """f(lo) and f(hi) of opposite signs -> the crossing."""
    flo = f(lo)
    assert flo * f(hi) < 0
    for _ in range(n):
        mid = 0.5 * (lo + hi)
        if f(mid) * flo > 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@pytest.fixture(scope="module")
def res31():
    return stability.stable_gain_set(exact.charpoly_pd(P, H, 0, 20, 150, k), k)


@pytest.fixture(scope="module")
def res41():
    return stability.stable_gain_set(
        exact.charpoly_nutation(P, H, 0, 20, 150, knut, TAU_Q, TAU_Q), knut)


# --------------------------------------------------------------------------
# the exact replay of the generated CasADi is the derivation's polynomial
# --------------------------------------------------------------------------

def test_exact_replay_equals_symbolic_31_41(derivation):
    sub = numeric.substitution({**PAPER, "tau1": TAU_Q, "tau2": TAU_Q})
    want31 = sp.expand(derivation.cl_pd.xreplace(sub))
    want41 = sp.expand(derivation.cl_nut.xreplace(sub))
    got31 = exact.charpoly_pd(P, H, 0, 20, 150, k)
    got41 = exact.charpoly_nutation(P, H, 0, 20, 150, knut, TAU_Q, TAU_Q)
    assert sp.expand(got31 - want31) == 0
    assert sp.expand(got41 - want41) == 0


def test_exact_replay_any_eta(derivation):
    e = 0.3
    sub = numeric.substitution({**PAPER, "eta": e})
    want = sp.expand(derivation.cl_pd_eta.xreplace(sub))
    want = want.xreplace({f: sp.Rational(str(sp.N(f, 50))) for f in want.atoms(sp.sin, sp.cos)})
    got = exact.charpoly_pd(P, H, e, 20, 150, k)
    diff = sp.Poly(sp.expand(got - want), s, k).coeffs()
    scale = max(abs(c) for c in sp.Poly(want, s, k).coeffs())
    assert max(abs(c) for c in diff) < scale * sp.Rational(1, 10**35)


@pytest.mark.slow
def test_stability_from_derivation_equals_from_replay(derivation, res31, res41):
    """The k range and critical K_nut computed on the symbolic (31), (41) of the
    derivation (derive.model.pipeline) equal those from the generated functions."""
    a = stability.k_stability(derivation.cl_pd, PAPER)
    assert a.intervals == res31.intervals
    b = stability.knut_stability(derivation.cl_nut, {**PAPER, "tau1": TAU_Q, "tau2": TAU_Q})
    assert b.intervals == res41.intervals


# --------------------------------------------------------------------------
# Hurwitz machinery
# --------------------------------------------------------------------------

@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(-9, 9), min_size=3, max_size=9))
def test_hurwitz_determinants_are_leading_minors(c):
    c = [abs(c[0]) + 1] + c[1:]
    H = stability.hurwitz_matrix(c)
    want = [H[:m, :m].det() for m in range(1, len(c))]
    assert stability.hurwitz_determinants(c) == want


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(st.lists(st.integers(-6, 12), min_size=2, max_size=9))
def test_is_hurwitz_matches_roots(c):
    c = [abs(c[0]) + 1] + c[1:]
    r = np.roots(c)
    m = r.real.max()
    if abs(m) < 1e-6 * max(1.0, np.abs(r).max()):
        return                                     # (near) the axis: roots do not decide
    assert stability.is_hurwitz(c) == (m < 0)


def test_symbolic_determinants_in_gain():
    """H_i(g) as polynomials in the gain evaluate to the determinants at a number."""
    cl = exact.charpoly_pd(P, H, 0, 20, 150, k)
    coeffs = sp.Poly(cl, s).all_coeffs()
    dets = stability.hurwitz_determinants(coeffs, k)
    at = sp.Rational(7, 3)
    direct = stability.hurwitz_determinants([sp.expand(c.subs(k, at)) for c in coeffs])
    assert [sp.expand(d.subs(k, at)) for d in dets] == direct


# --------------------------------------------------------------------------
# (31): the k range at the paper's KP, KD, against eigenvalue bisection
# --------------------------------------------------------------------------

def test_k_range_upper_end_matches_eigenvalue_bisection(cm, res31):
    assert len(res31.intervals) == 1
    lo, hi = res31.intervals[0]
    kb = _bisect(lambda kv: _max_re(cm.charpoly_pd(P, H, 0, 20, 150, kv), True), 1.0, 200.0)
    assert hi == pytest.approx(kb, rel=1e-9)
    assert 72.0 < hi < 72.6


def test_k_range_lower_end_is_the_orbit_pair_at_zero(cm, res31):
    """The lower end is k = 0 exactly, where the orbit-rate pair crosses the
    imaginary axis; bisection on that pair's real part finds the same."""
    lo, _ = res31.intervals[0]
    assert lo == 0.0
    edge = [b for b in res31.boundaries if b.edge and b.value == 0.0]
    assert edge and edge[0].exact == 0
    assert edge[0].crossing_frequency == pytest.approx(P[4], rel=1e-9)
    kb = _bisect(lambda kv: _orbit_re(cm.charpoly_pd(P, H, 0, 20, 150, kv)), -1.0, 1.0)
    assert abs(kb) < 1e-8


def test_orbit_pair_decides_small_negative_k(cm, res31):
    """For -0.0041 < k < 0 the nutation pair is still damped: only the
    orbit-rate pair (real part ~ -2.7e-9 k) makes the loop unstable."""
    kv = -2e-3
    assert not res31.contains(kv)
    assert _max_re(cm.charpoly_pd(P, H, 0, 20, 150, kv), exclude_orbit=True) < 0
    assert _orbit_re(cm.charpoly_pd(P, H, 0, 20, 150, kv)) > 0
    assert res31.contains(1e-6) and not res31.contains(-1e-6) and not res31.contains(0)


def test_k0_orbit_factor_symbolic(derivation):
    """s^2 + omega_0^2 divides Gamma and Delta for every parameter value, so
    (31) at k = 0 and (41) at K_nut = 0 have the orbit-rate pair on the axis."""
    q = sp.Poly(s**2 + w0**2, s)
    for e in (derivation.tp_phys.Gamma, derivation.tp_phys.Delta):
        assert sp.rem(sp.Poly(e, s), q).is_zero
    assert not sp.rem(sp.Poly(derivation.tp_phys.B, s), q).is_zero


def test_k_damping_sign_agrees_with_spec_roots(res31):
    """Spec: at k = +1 the nutation roots have real part -4.55e-4, at k = -1 +4.49e-4."""
    for kv, want in ((1, -4.55e-4), (-1, 4.49e-4)):
        rs = numeric.roots(exact.charpoly_pd(P, H, 0, 20, 150, kv), {})
        nut = min(rs, key=lambda z: abs(z - 0.0278j))
        assert nut.real == pytest.approx(want, rel=0.01)
    assert res31.contains(1) and not res31.contains(-1)


# --------------------------------------------------------------------------
# (41): critical K_nut
# --------------------------------------------------------------------------

def test_knut_critical_spec_anchor(res41):
    """Spec: with tau1 = tau2 = 1/2.78e-2 s, stable at K_nut = 1e4, unstable at 1e5."""
    crit = stability.critical_from(res41)
    assert 1e4 < crit < 1e5
    assert res41.contains(1e4) and not res41.contains(1e5)


def test_knut_critical_matches_eigenvalue_bisection(cm, res41):
    crit = stability.critical_from(res41)
    kb = _bisect(lambda kv: _max_re(cm.charpoly_nutation(P, H, 0, 20, 150, kv, TAU, TAU), True),
                 1e4, 1e5)
    assert crit == pytest.approx(kb, rel=1e-9)
    assert res41.intervals[0][0] == 0.0
    kb0 = _bisect(lambda kv: _orbit_re(cm.charpoly_nutation(P, H, 0, 20, 150, kv, TAU, TAU)),
                  -100.0, 100.0)
    assert abs(kb0) < 1e-2


def test_bad_inputs_named():
    with pytest.raises(ValueError, match="symbols"):
        stability.stable_gain_set(s**2 + kp * s + k, k)
    with pytest.raises(ValueError, match="Ixz"):
        stability.k_stability(sp.Integer(1), {**PAPER, "Ixz": 1e6})
