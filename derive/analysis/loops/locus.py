"""Vectorized root loci.

The characteristic polynomials of a whole sweep are evaluated at once by the
generated CasADi functions (``Function.map``, :mod:`derive.analysis.loops.loops`),
and their roots are the eigenvalues of a stack of companion matrices
(``numpy.linalg.eigvals`` on an ``(N, n, n)`` array), after scaling ``s`` by
``(|an/a0|)^(1/n)`` so the companion matrices are well balanced.

:func:`root_error_bound` gives an a-posteriori bound on each computed root,
and :func:`certified_stable` uses it: a case counts as stable only when
every root satisfies ``Re(s) + bound < 0``. That is what makes the orbit-rate
pair, whose real part is ~1e-9 (per unit k) or ~1e-17 (per unit K_nut) 1/s,
decided rather than guessed.
"""
from dataclasses import dataclass

import numpy as np

from derive.analysis.loops import loops

EPS = np.finfo(float).eps


def batch_roots(coeffs):
    """Roots of each row of ``coeffs`` (descending; shape ``(N, n+1)``).

    Exactly-zero trailing coefficients give exact zero roots; rows are grouped
    by their number. Returns an ``(N, n)`` complex array (rows with a zero
    leading coefficient raise ValueError).
    """
    C = np.atleast_2d(np.asarray(coeffs, dtype=float))
    N, m = C.shape
    n = m - 1
    if n < 1:
        return np.zeros((N, 0), complex)
    if np.any(C[:, 0] == 0):
        raise ValueError("leading coefficient is zero in some rows")
    out = np.zeros((N, n), complex)
    nz = np.zeros(N, int)
    for j in range(n, 0, -1):           # trailing exact zeros
        still = nz == (n - j)
        nz[still & (C[:, j] == 0)] += 1
    for z in np.unique(nz):
        rows = np.nonzero(nz == z)[0]
        d = n - z
        if d == 0:
            continue
        Cr = C[rows, :d + 1]
        scale = (np.abs(Cr[:, d] / Cr[:, 0])) ** (1.0 / d)
        pw = scale[:, None] ** -np.arange(d + 1)[None, :]
        Q = Cr * pw / Cr[:, :1]         # monic in sigma = s / scale
        M = np.zeros((rows.size, d, d))
        M[:, 0, :] = -Q[:, 1:]
        if d > 1:
            M[:, np.arange(1, d), np.arange(0, d - 1)] = 1.0
        out[rows, :d] = np.linalg.eigvals(M) * scale[:, None]
    return out


def _horner(C, r, der=0):
    """p^(der)(r) row-wise; C (N, n+1), r (N, n)."""
    n = C.shape[1] - 1
    c = C.astype(complex)
    for _ in range(der):
        c = c[:, :-1] * np.arange(c.shape[1] - 1, 0, -1)[None, :]
    acc = np.zeros(r.shape, complex)
    for j in range(c.shape[1]):
        acc = acc * r + c[:, j:j + 1]
    return acc


def root_error_bound(coeffs, roots):
    """A-posteriori bound on each computed root: the Newton correction
    ``|p(r)/p'(r)|`` plus the first-order effect of rounding every
    coefficient, ``8 n eps sum |a_j| |r|^j / |p'(r)|``; for a (near-)double
    root, where ``p'`` vanishes, the second-order ``sqrt(2 delta / |p''|)``
    is used when smaller. Shape as ``roots``."""
    C = np.atleast_2d(np.asarray(coeffs, dtype=float))
    r = np.atleast_2d(roots)
    n = C.shape[1] - 1
    absr = np.abs(r)
    mag = np.zeros(r.shape)
    for j in range(C.shape[1]):
        mag = mag * absr + np.abs(C[:, j:j + 1])
    p0 = np.abs(_horner(C, r))
    p1 = np.abs(_horner(C, r, 1))
    p2 = np.abs(_horner(C, r, 2)) if n >= 2 else np.zeros(r.shape)
    delta = p0 + 8 * n * EPS * mag
    with np.errstate(divide="ignore", invalid="ignore"):
        first = np.where(p1 > 0, delta / p1, np.inf)
        second = np.where(p2 > 0, np.sqrt(2 * delta / np.where(p2 > 0, p2, 1)), np.inf)
    return np.minimum(first, second)


def certified_stable(coeffs, roots=None):
    """Per row: True when every root is in the open left half-plane beyond
    its error bound (``Re(s) + root_error_bound < 0``)."""
    C = np.atleast_2d(np.asarray(coeffs, dtype=float))
    r = batch_roots(C) if roots is None else np.atleast_2d(roots)
    return np.all(r.real + root_error_bound(C, r) < 0, axis=1)


@dataclass
class RootLocus:
    """Roots ``(N, n)`` of the loop for each swept ``values`` (N)."""
    name: str
    values: np.ndarray
    roots: np.ndarray
    coeffs: np.ndarray

    def max_real(self, exclude_below=0.0):
        """Largest real part per value, over roots with ``|s| >= exclude_below``
        (e.g. ``2 omega_0`` to leave out the orbit-rate pair)."""
        r = np.where(np.abs(self.roots) >= exclude_below, self.roots.real, -np.inf)
        return r.max(axis=1)


def _locus(name, values, coeffs):
    return RootLocus(name, np.asarray(values, float), batch_roots(coeffs), coeffs)


def in_k(sc, ks, kp=None, kd=None):
    """Root locus of (31) in the roll weighting ``k`` (Fig. 4), on the
    spacecraft's general model (``pf``: its products of inertia and gravity
    gradient; the paper's at ``Ixy = Iyz = gg = 0``), as ``analyze`` sees it."""
    kp = sc.kp if kp is None else kp
    kd = sc.kd if kd is None else kd
    return _locus("k", ks, loops.pd_full(sc.pf, sc.h, sc.eta, kp, kd, ks))


def in_knut(sc, knuts, tau1=None, tau2=None):
    """Root locus of (41) in ``K_nut`` (Fig. 8), on the general model."""
    tau1 = sc.tau1 if tau1 is None else tau1
    tau2 = sc.tau2 if tau2 is None else tau2
    return _locus("knut", knuts, loops.nutation_full(sc.pf, sc.h, sc.eta, sc.kp, sc.kd, knuts,
                                                     tau1, tau2))


#: The column of ``Ixz`` in ``pf = [Ix, Iy, Iz, Ixy, Ixz, Iyz, omega_0, gg]``.
PF_IXZ = 4


def in_ixz_factor(sc, eps, k=None):
    """Root locus of (31) in the magnification factor ``epsilon`` of
    ``Ixz = epsilon Ixz0`` (Fig. 5), at roll weighting ``k``, on the general model."""
    k = sc.k if k is None else k
    e = np.asarray(eps, float)
    P = np.tile(np.asarray(sc.pf, float), (e.size, 1))
    P[:, PF_IXZ] = e * sc.Ixz
    return _locus("epsilon", e, loops.pd_full(P, sc.h, sc.eta, sc.kp, sc.kd, k))
