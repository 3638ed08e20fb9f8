"""Closed loops: the PD-plus-roll law (25)-(31) and the nutation control
network (37)-(41), at ``eta = 0`` in the paper's polynomials and for any pivot
angle ``eta`` as the determinant of the closed-loop polynomial matrix. The
laws themselves are defined once, in :mod:`derive.model.laws`; this module
closes them around the plant. Also the one definition of the open-loop
nutation frequency and of the sign of ``k`` / ``K_nut`` that damps nutation
(:func:`damping_sign`).
"""
from dataclasses import dataclass

import numpy as np
import sympy as sp

from derive.model.polynomials import coefficients  # noqa: F401  (re-exported)
from derive.model import laws, polynomials
from derive.model.symbols import k, s


def pd_law():
    """PD compensator (27), ``G_c(s) = KP + KD s`` (:func:`derive.model.laws.pd_law`)."""
    return laws.pd_law()


def nutation_network():
    """Nutation control network (37): numerator and denominator of
    ``G_nut(s) = K_nut s / ((1 + tau1 s)(1 + tau2 s))``
    (:func:`derive.model.laws.network_section`)."""
    return laws.network_section()


def charpoly_pd(tp):
    """Closed-loop characteristic polynomial (31) of the PD-plus-roll law
    (25)-(27), ``Gamma + (KP + KD s)(Delta + k B)``; degree 6, leading
    coefficient ``det(I)`` (the law ``"pd"`` of :mod:`derive.model.laws`)."""
    return laws.charpoly_transfer(tp, "pd")


def charpoly_nutation(tp):
    """Closed-loop characteristic polynomial (41) of the network law (38),
    ``(Gamma + (KP + KD s) Delta)(1 + tau1 s)(1 + tau2 s) + K_nut s B``;
    degree 8, leading coefficient ``det(I) tau1 tau2`` (the law
    ``"nutation"`` of :mod:`derive.model.laws`)."""
    return laws.charpoly_transfer(tp, "nutation")


def _closed_loop_det(P, g, name):
    """``den * det(P + g row / den)`` for the feedback row of the law
    ``name`` (:func:`derive.model.laws.feedback_row`), by the matrix
    determinant lemma: ``den det P + row adj(P) g`` (the feedback is rank one)."""
    row, den = laws.feedback_row(name)
    try:
        return _ring_closed_loop_det(P, g, row, den)
    except polynomials.NotPolynomial:
        pass
    detP = P.det(method="berkowitz")
    adj_g = P.adjugate(method="berkowitz") * g
    return polynomials.expand(den * detP + (row * adj_g)[0, 0])


def _ring_closed_loop_det(P, g, row, den):
    """``den det P + row adj(P) g`` (3 x 3 ``P``) by cofactors in one sparse
    polynomial ring (:func:`derive.model.polynomials.ring_elements`): the
    expanded polynomial, without the unexpanded determinant in between."""
    exprs = list(P) + list(g) + list(row) + [den]
    el = polynomials.ring_elements([(e, None) for e in exprs])
    p = [el[3 * i:3 * i + 3] for i in range(3)]
    gv, rv, dv = el[9:12], el[12:15], el[15]

    def cof(i, j):
        r = [x for x in range(3) if x != i]
        c = [x for x in range(3) if x != j]
        m = p[r[0]][c[0]] * p[r[1]][c[1]] - p[r[0]][c[1]] * p[r[1]][c[0]]
        return m if (i + j) % 2 == 0 else -m
    C = [[cof(i, j) for j in range(3)] for i in range(3)]
    det = sum((p[0][j] * C[0][j] for j in range(3)), dv.ring.zero)
    fb = sum((rv[i] * C[j][i] * gv[j] for i in range(3) for j in range(3)), dv.ring.zero)
    return (dv * det + fb).as_expr()


def charpoly_pd_general(P, g):
    """Characteristic polynomial of the PD-plus-roll law for any pivot angle:
    ``det(P(s) + g (KP + KD s) [0, k, 1])``, with ``P(s) q + g h_dot = 0`` the
    Laplace form of (8)-(10) (spec, "Pivot angle eta != 0"). Leading
    coefficient ``det(I)``; equals (31) at ``eta = 0``."""
    return _closed_loop_det(P, g, "pd")


def charpoly_nutation_general(P, g):
    """Characteristic polynomial of the network law (38) for any pivot angle:
    ``den det(P + g [0, G_nut, KP + KD s])`` with ``den = (1 + tau1 s)(1 + tau2 s)``.
    Leading coefficient ``det(I) tau1 tau2``; equals (41) at ``eta = 0``."""
    return _closed_loop_det(P, g, "nutation")


def charpoly_combined_general(P, g):
    """Characteristic polynomial of the combined law, the one ``tune``
    optimises and the flight code flies,
    ``h_dot = (KP + KD s)(theta + k phi) + G_nut(s) phi`` ((25)-(27) with
    (37)-(38)), for any pivot angle:
    ``den det(P + g [0, k (KP + KD s) + G_nut, KP + KD s])``,
    ``den = (1 + tau1 s)(1 + tau2 s)``. Degree 8, leading coefficient
    ``det(I) tau1 tau2``; equals ``den`` times (31) at ``K_nut = 0`` and (41)
    at ``k = 0`` (eta = 0)."""
    return _closed_loop_det(P, g, "combined")


def nutation_frequency(open_loop_poles):
    """The open-loop nutation frequency (rad/s), the toolkit's one
    definition: the largest ``|Im s|`` of the open-loop poles (the fast
    yaw/roll pair of (22), ``~ |h| / sqrt(Ix Iy)``)."""
    return float(max(abs(complex(z).imag) for z in open_loop_poles))


def nutation_root(roots, omega_nut):
    """The upper root nearest the nutation: the root with positive imaginary
    part closest to ``omega_nut`` (the frequency of the pole named nutation
    by its eigenvector, :mod:`derive.analysis.modes`, where the caller has
    it; else :func:`nutation_frequency`).

    Picks the nutation pair among the roots of (22), (31) or (41)."""
    roots = np.asarray(roots, dtype=complex)
    up = roots[roots.imag > 0]
    return up[np.argmin(np.abs(up.imag - omega_nut))]


@dataclass(frozen=True)
class DampingSign:
    """Which sign of a loop gain damps nutation (:func:`damping_sign`).

    Attributes
    ----------
    gain : sympy.Symbol
        ``k`` of (31) or ``K_nut`` of (41).
    sign : int
        ``+1`` or ``-1``: small gains of this sign move the nutation pair
        left; ``0``: no sign does (the gain does not move it to first order).
    sensitivity : complex
        ``d s_nut / d gain`` at ``gain = 0`` (1/s per unit gain).
    root : complex
        The nutation root at ``gain = 0``.
    uncoupled : bool
        ``d CL / d gain = 0`` identically: nothing couples nutation to the
        wheel through this gain (e.g. ``Ixz = 0`` at ``eta = 0``: ``B(s) = 0``).
    """
    gain: sp.Symbol
    sign: int
    sensitivity: complex
    root: complex
    uncoupled: bool


def damping_sign(charpoly, gain, omega_nut, values=None):
    """The sign of ``gain`` that damps nutation, the toolkit's one rule (used
    by the report, ``analyze`` and ``tune``), for ``k`` in (31) and for
    ``K_nut`` in (41); the same rule gives the sign of a wheel-tilt gain
    ``K_tp``, ``K_td`` that damps the orbit-rate pair (beyond the paper): pass
    the tilt loop's polynomial and ``omega_0`` as ``omega_nut`` (the pair is
    picked by its frequency, :func:`nutation_root`).

    By implicit differentiation of ``CL(s, g) = 0``:
    ``ds/dg = -(dCL/dg) / (dCL/ds)`` at the nutation root of ``CL(s, 0)``
    (:func:`nutation_root` nearest ``omega_nut``); the damping sign is
    ``-sign(Re ds/dg)``, and 0 when ``Re ds/dg = 0`` or when ``dCL/dg``
    vanishes identically (then ``uncoupled``).

    Parameters
    ----------
    charpoly : sympy.Expr
        Polynomial in ``s`` and ``gain``.
    gain : sympy.Symbol
    omega_nut : float
        Frequency of the nutation pair at ``gain = 0`` (rad/s); ``omega_0``
        for the orbit-rate pair.
    values : dict, optional
        Substitution for every other symbol.

    Returns
    -------
    DampingSign
    """
    cl = polynomials.ring_expand(charpoly, values)
    if cl is None:
        cl = sp.expand(sp.sympify(charpoly).subs(values or {}))
    cl0 = cl.subs(gain, 0)
    coeffs = [complex(c) for c in sp.Poly(cl0, s).all_coeffs()]
    root = complex(nutation_root(np.roots(coeffs), omega_nut))
    dcl = sp.expand(sp.diff(cl, gain).subs(gain, 0))
    if sp.expand(sp.diff(cl, gain)) == 0:
        return DampingSign(gain, 0, 0j, root, True)
    dg = sp.lambdify(s, dcl, "numpy")
    ds = sp.lambdify(s, sp.diff(cl0, s), "numpy")
    sens = -complex(dg(root)) / complex(ds(root))
    sign = -1 if sens.real > 0 else 1 if sens.real < 0 else 0
    return DampingSign(gain, sign, sens, root, False)


def k_damping_sensitivity(charpoly, values, omega_nut):
    """Sensitivity ``d Re(s_nut) / dk`` at ``k = 0`` of the nutation root of (31)
    (:func:`damping_sign` for ``k``). Returns ``(sensitivity, root_at_k0)``."""
    d = damping_sign(charpoly, k, omega_nut, values)
    return d.sensitivity, d.root
