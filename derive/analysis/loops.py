"""Closed-loop characteristic polynomials from the generated CasADi functions,
in double precision and batched (``Function.map``).

Every function takes scalars or equal-length 1-D arrays (broadcast) and
returns coefficients in descending powers of s, one row per case:

* :func:`open_loop` -- ``det P(s)`` of (8)-(10) at any pivot angle; ``Gamma`` (22)
  at ``eta = 0`` (``charpoly_pd`` with ``KP = KD = 0``);
* :func:`pd` -- (31), ``Gamma + (KP + KD s)(Delta + k B)`` (any ``eta``);
* :func:`nutation` -- (41) (any ``eta``);
* :func:`combined` -- both laws at once, ``h_dot = (KP + KD s)(theta + k phi) +
  G_nut(s) phi``: ``CL41 + (1 + tau1 s)(1 + tau2 s)(CL31(k) - CL31(0))`` (the
  feedback row is linear in the gains and the loop is rank one, so the
  determinant is affine in the row).

The parameter vector ``p = [Ix, Iy, Iz, Ixz, omega_0]`` is a 5-vector or an
``(N, 5)`` array.
"""
import numpy as np

from generated import casadi_model as cm

_MAPPED = {}


def _fn(f, n):
    if n == 1:
        return f
    key = (f.name(), n)
    if key not in _MAPPED:
        _MAPPED[key] = f.map(n)
    return _MAPPED[key]


def _batch(f, p, *args):
    """Evaluate CasADi ``f(p, *args)`` over broadcast arguments; rows = cases."""
    P = np.atleast_2d(np.asarray(p, dtype=float))
    if P.shape[-1] != 5:
        raise ValueError(f"p must have 5 entries [Ix, Iy, Iz, Ixz, omega_0], got shape {P.shape}")
    arrs = [np.atleast_1d(np.asarray(a, dtype=float)) for a in args]
    n = max([P.shape[0]] + [a.size for a in arrs])
    for a, name in zip([P[:, 0]] + arrs, ["p"] + [f.name_in(i + 1) for i in range(len(arrs))]):
        if a.size not in (1, n):
            raise ValueError(f"{name}: length {a.size} does not broadcast to {n}")
    F = _fn(f, n)
    out = F(P.T, *[a.reshape(1, -1) for a in arrs])
    return np.asarray(out, dtype=float).T.reshape(n, -1)


def open_loop(p, h, eta=0.0):
    """``det P(s)`` (degree 6, leading ``det I``): the open-loop poles; equals
    ``Gamma`` (22) at ``eta = 0``."""
    return _batch(cm.charpoly_pd, p, h, eta, 0.0, 0.0, 0.0)


def pd(p, h, eta, kp, kd, k):
    """(31) (degree 6) at any pivot angle."""
    return _batch(cm.charpoly_pd, p, h, eta, kp, kd, k)


def nutation(p, h, eta, kp, kd, knut, tau1, tau2):
    """(41) (degree 8) at any pivot angle."""
    return _batch(cm.charpoly_nutation, p, h, eta, kp, kd, knut, tau1, tau2)


def network_denominator(tau1, tau2):
    """Rows ``[tau1 tau2, tau1 + tau2, 1]`` of ``(1 + tau1 s)(1 + tau2 s)``."""
    t1 = np.atleast_1d(np.asarray(tau1, dtype=float))
    t2 = np.atleast_1d(np.asarray(tau2, dtype=float))
    t1, t2 = np.broadcast_arrays(t1, t2)
    return np.stack([t1 * t2, t1 + t2, np.ones_like(t1)], axis=1)


def combined(p, h, eta, kp, kd, k, knut, tau1, tau2):
    """Characteristic polynomial (degree 8) of the combined law (25)-(27) +
    (37)-(38): ``CL41 + (1 + tau1 s)(1 + tau2 s)(CL31(k) - CL31(0))``."""
    c41 = nutation(p, h, eta, kp, kd, knut, tau1, tau2)
    d31 = pd(p, h, eta, kp, kd, k) - pd(p, h, eta, kp, kd, 0.0)
    den = network_denominator(tau1, tau2)
    n = max(c41.shape[0], d31.shape[0], den.shape[0])
    c41, d31, den = (np.broadcast_to(a, (n, a.shape[1])) for a in (c41, d31, den))
    out = c41.copy()
    for j in range(3):          # (N, 3) x (N, 7) row-wise convolution
        out[:, j:j + 7] += den[:, j:j + 1] * d31
    return out


def design(p, h, eta, kp, kd, k=0.0, knut=0.0, tau1=1.0, tau2=1.0):
    """The loop of a design: (31) when ``knut == 0`` (no network), else the
    combined law (degree 8). Scalars only."""
    if knut == 0.0:
        return pd(p, h, eta, kp, kd, k)[0]
    return combined(p, h, eta, kp, kd, k, knut, tau1, tau2)[0]


def transfer(p, h):
    """``Delta (5), A (5), B (4), Gamma (7)`` of (19), (22) at ``eta = 0``."""
    out = cm.transfer_polynomials(np.asarray(p, dtype=float), float(h))
    return tuple(np.asarray(o, dtype=float).ravel() for o in out)


def linear_model(p, h, eta=0.0):
    """``A (6x6), B (6x5), c (6)`` of the linear model (8)-(10)."""
    A, B, c = cm.linear_model(np.asarray(p, dtype=float), float(h), float(eta))
    return np.asarray(A), np.asarray(B), np.asarray(c).ravel()


# --------------------------------------------------------------------------
# Poles
# --------------------------------------------------------------------------

def damping(roots):
    """Damping ratio ``-Re(s)/|s|`` (NaN at ``s = 0``)."""
    r = np.asarray(roots)
    mag = np.abs(r)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(mag > 0, -r.real / np.where(mag > 0, mag, 1.0), np.nan)
