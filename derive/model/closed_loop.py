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
from derive.model.symbols import U_NAMES, eta, k, s
from derive.model.transfer import _padd, _pdet, _plist, _pmul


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


# --------------------------------------------------------------------------
# Any law closed around the linear model (8)-(10), for any pivot angle
# --------------------------------------------------------------------------

#: The angles a feedback row reads, in the order of ``q``.
ANGLES = ("psi", "phi", "theta")


def pivot_columns(lin):
    """The columns of the tilt deviation ``delta_eta`` and of the pivot rate
    ``eta_dot`` in the implicit linear model ``M q'' + D q' + K q + G u + c +
    e delta_eta = 0``: ``(e, g_e)`` with ``e = dc/deta`` (3 x 1; the tilt
    changes the constant torque) and ``g_e`` the ``eta_dot`` column of ``G``.
    Beyond the paper."""
    e = lin.c.diff(eta).applyfunc(sp.expand)
    return e, lin.G[:, U_NAMES.index("eta_dot")]


def bordered_matrix(rows, lin):
    """The bordered polynomial matrix of a law closed around ``lin``
    (:class:`derive.model.linearize.LinearModel`), each entry a list of
    coefficients in ``s`` (ascending).

    With ``P(s) q + G u = 0`` the Laplace form of (8)-(10) (``P = M s^2 + D
    s + K``) and the law ``u_i = (r_i(s) . q) / den_i(s)`` on the inputs it
    drives (``rows``: ``{input name: ({angle name: r_i entry}, den_i)}``, the
    inputs in the order of ``u``), the matrix is
    ``[[P, g_1 ... g_m], [-r_1 ... -r_m ; diag(c_i)]]``, ``c_i = den_i``. The
    pivot rate is the input with a state of its own: ``eta_dot`` integrates
    to the tilt deviation ``delta_eta``, which enters as ``e delta_eta``,
    ``e = dc/deta``, so its column is ``g_eta s + e`` and ``c = s den``."""
    P = lin.M * s**2 + lin.D * s + lin.K
    e, g_e = pivot_columns(lin)
    drives = [d for d in U_NAMES if d in rows]
    cols, diag = [], []
    for d in drives:
        den = rows[d][1]
        if d == "eta_dot":
            cols.append([sp.expand(g_e[j] * s + e[j]) for j in range(3)])
            diag.append(sp.expand(s * den))
        else:
            cols.append([lin.G[j, U_NAMES.index(d)] for j in range(3)])
            diag.append(sp.expand(den))
    top = [[_plist(P[i, j]) for j in range(3)] + [_plist(c[i]) for c in cols]
           for i in range(3)]
    zero = [sp.Integer(0)]
    bottom = [[[-c for c in _plist(rows[d][0].get(name, 0))] for name in ANGLES]
              + [_plist(diag[b]) if b == a else zero for b in range(len(drives))]
              for a, d in enumerate(drives)]
    return top + bottom


def _det_by_last_row(L):
    """Determinant of a square matrix of coefficient lists, expanded along
    its last row while it is larger than 3 x 3 (the law's rows: sparse, so
    that one drive gives the determinant lemma ``den det P + r adj(P) g``
    of (31), (41)), then along the first row."""
    n = len(L)
    if n <= 3:
        return _pdet(L)
    terms = []
    for j, entry in enumerate(L[-1]):
        if all(c == 0 for c in entry):
            continue
        minor = [[L[r][c] for c in range(n) if c != j] for r in range(n - 1)]
        t = _pmul(entry, _det_by_last_row(minor))
        terms.append(t if (n - 1 + j) % 2 == 0 else [-c for c in t])
    return _padd(*terms) if terms else [sp.Integer(0)]


def charpoly_coefficients(rows, lin):
    """Coefficients (descending powers of ``s``) of the characteristic
    polynomial of the law ``rows`` (:func:`bordered_matrix`) closed around
    ``lin``: the bordered determinant, ``prod_i c_i det(P + sum_i g_i r_i /
    c_i)``, by polynomial arithmetic on the coefficient lists of the entries
    (exact, not multiplied out). Zero leading terms are dropped.

    Raises
    ------
    ValueError
        When the polynomial is identically zero.
    """
    cl = _det_by_last_row(bordered_matrix(rows, lin))
    while len(cl) > 1 and polynomials.is_identity(cl[-1], sp.Integer(0)):
        cl = cl[:-1]
    if len(cl) == 1 and polynomials.is_identity(cl[0], sp.Integer(0)):
        raise ValueError("the closed-loop polynomial is identically zero")
    return cl[::-1]


def as_polynomial(coeffs):
    """The expanded polynomial in ``s`` of descending ``coeffs``."""
    n = len(coeffs) - 1
    return polynomials.expand(sp.Add(*[c * s**(n - i) for i, c in enumerate(coeffs)]))


def nutation_frequency(open_loop_poles):
    """The open-loop nutation frequency (rad/s), the toolkit's one
    definition: the largest ``|Im s|`` of the open-loop poles (the fast
    yaw/roll pair of (22), ``~ |h| / sqrt(Ix Iy)``)."""
    return float(max(abs(complex(z).imag) for z in open_loop_poles))


#: The orbit-rate band, the toolkit's one rule: a closed-loop root with
#: ``|s| < ORBIT_BAND omega_0`` belongs to the orbit-rate pair (the modes at
#: the orbit rate that the wheel alone cannot damp; the nutation is at
#: ``|h| / sqrt(Ix Iy)``, far above).
ORBIT_BAND = 2.0


def in_orbit_band(roots, omega_0):
    """``|s| < ORBIT_BAND omega_0`` for each of ``roots`` (an array of bools
    of their shape): which roots are of the orbit-rate pair."""
    return np.abs(np.asarray(roots)) < ORBIT_BAND * omega_0


def orbit_root(roots, omega_0):
    """The orbit-rate root: the root with ``Im s > 0`` nearest ``j omega_0``
    (the pair is oscillatory; a real root, such as the free tilt's ``s = 0``,
    is taken only when no root has ``Im s > 0``)."""
    roots = np.asarray(roots, dtype=complex)
    up = roots[roots.imag > 0]
    if not up.size:
        up = roots[roots.imag >= 0]
    return up[np.argmin(np.abs(up - 1j * omega_0))]


def nutation_root(roots, omega_nut):
    """The upper root nearest the nutation: the root with positive imaginary
    part closest to ``omega_nut`` (the frequency of the pole named nutation
    by its eigenvector, :mod:`derive.analysis.loops.modes`, where the caller has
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
