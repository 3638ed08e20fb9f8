"""Finite-difference Jacobians of the nonlinear implicit equations (exact
kinematics, written independently in numpy) against the symbolic (8)-(10)."""
import numpy as np
import pytest

from derive.model.symbols import Ix, Iy, Iz, Ixz, eta, h, w0
from support.physical import central_jacobian as _fd, implicit_residual, random_spacecraft


def _num(m, sc):
    sub = {Ix: sc["Ix"], Iy: sc["Iy"], Iz: sc["Iz"], Ixz: sc["Ixz"], w0: sc["omega_0"],
           h: sc["h"], eta: sc["eta"]}
    return np.array(m.subs(sub).evalf(), dtype=float)


@pytest.mark.parametrize("seed", range(6))
def test_fd_jacobians_match_8_10(derivation, seed):
    rng = np.random.default_rng(seed)
    sc = random_spacecraft(rng)
    lin = derivation.lin
    z3, z5 = np.zeros(3), np.zeros(5)
    F = lambda q, qd, qdd, u: implicit_residual(sc, q, qd, qdd, u)
    J = {
        "K": _fd(lambda d: F(d, z3, z3, z5), 3, 1e-5),
        "D": _fd(lambda d: F(z3, d, z3, z5), 3, 1e-5),
        "M": _fd(lambda d: F(z3, z3, d, z5), 3, 1e-3),
        "G": _fd(lambda d: F(z3, z3, z3, d), 5, 1e-3),
    }
    c_fd = F(z3, z3, z3, z5)
    for name in ("M", "D", "K", "G"):
        sym = _num(getattr(lin, name), sc)
        scale = np.abs(sym).max()
        # entry-wise: central differences are exact for terms up to 2nd order;
        # the bound is truncation ~ step^2 and round-off ~ eps |F| / step
        assert np.allclose(J[name], sym, rtol=1e-6, atol=1e-8 * scale), (name, J[name], sym)
    assert np.allclose(c_fd, _num(lin.c, sc).ravel(), rtol=1e-8, atol=1e-12)
    # the secular term is what survives at eta = 0 in roll
    sc0 = dict(sc, eta=0.0)
    c0 = implicit_residual(sc0, z3, z3, z3, z5)
    assert c0[1] == pytest.approx(-sc["Ixz"] * sc["omega_0"] ** 2, rel=1e-9)
    assert abs(c0[0]) < 1e-15 and abs(c0[2]) < 1e-15
