"""The closed-loop characteristic polynomial of any law of the registry on
the general linear model (8)-(10) (full inertia tensor, gravity gradient,
any pivot angle).

With ``P(s) q + G u = 0`` the Laplace form of (8)-(10) (``P = M s^2 + D s +
K``) and a law driving the inputs ``i`` with ``u_i = (r_i(s) . q) / den_i(s)``,
the closed loop is ``P q + sum_i g_i u_i = 0`` and its characteristic
polynomial the bordered determinant

    chi(s) = det [[P, g_1 ... g_m], [-r_1, ..., -r_m ; diag(c_i)]]
           = prod_i c_i det(P + sum_i g_i r_i / c_i),

``c_i = den_i``. The pivot rate is the one input with a state of its own:
``eta_dot`` integrates to the tilt deviation ``delta_eta``, which enters as
``e delta_eta`` with ``e = dc/deta`` (:func:`derive.model.tilt.tilt_terms`),
so its column is ``g_eta s + e`` and ``c = s den``. At ``m = 1`` this is the
determinant lemma of (31), (41): ``den det P + r adj(P) g``.

The coefficients are computed by polynomial arithmetic on the coefficient
lists of the entries (not multiplied out), as for the bundled laws.
"""
import sympy as sp

from derive.laws import ANGLES
from derive.model import polynomials
from derive.model.symbols import U_NAMES, s
from derive.model.tilt import _pdet, _pneg, tilt_terms
from derive.model.transfer import _plist


def bordered_matrix(law, lin, ideal=True):
    """The bordered polynomial matrix of the module docstring, each entry a
    list of coefficients in ``s`` (ascending)."""
    P = lin.M * s**2 + lin.D * s + lin.K
    e, g_e = tilt_terms(lin)
    rows = law.rows(ideal)
    drives = law.drives
    m = len(drives)
    cols, diag = [], []
    for d in drives:
        row, den = rows[d]
        if d == "eta_dot":
            cols.append([sp.expand(g_e[j] * s + e[j]) for j in range(3)])
            diag.append(sp.expand(s * den))
        else:
            cols.append([lin.G[j, U_NAMES.index(d)] for j in range(3)])
            diag.append(sp.expand(den))
    top = [[_plist(P[i, j]) for j in range(3)] + [_plist(c[i]) for c in cols]
           for i in range(3)]
    bottom = []
    for a, d in enumerate(drives):
        row, _ = rows[d]
        bottom.append([_pneg(_plist(row.get(name, 0))) for name in ANGLES]
                      + [_plist(diag[b]) if b == a else [sp.Integer(0)] for b in range(m)])
    return top + bottom


def charpoly_coefficients(law, lin, ideal=True):
    """Coefficients (descending powers of ``s``) of the characteristic
    polynomial of ``law`` (a :class:`derive.laws.Law`) closed around the
    linear model ``lin`` (:class:`derive.model.linearize.LinearModel`, the
    general one or any special case); ``ideal``: the law at ``tau_d = 0``.
    Each coefficient is exact (unexpanded); zero leading terms are dropped.

    Raises
    ------
    ValueError
        When the polynomial is identically zero (a law that cancels the plant).
    """
    cl = _pdet(bordered_matrix(law, lin, ideal))
    while len(cl) > 1 and polynomials.is_identity(cl[-1], sp.Integer(0)) in (True,):
        cl = cl[:-1]
    if len(cl) == 1 and polynomials.is_identity(cl[0], sp.Integer(0)):
        raise ValueError(f"law {law.name}: the closed-loop polynomial is identically zero")
    return cl[::-1]
