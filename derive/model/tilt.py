"""The wheel-tilt loop, symbolically (a design option beyond the paper): the
linear model with the tilt deviation as a state, and the closed-loop
characteristic polynomial of the combined law plus the tilt loop.

The tilt-state model
--------------------
About a pivot angle ``eta`` the wheel is tilted by a deviation ``delta_eta``
(``eta -> eta + delta_eta``), a state with ``delta_eta' = eta_dot``. The
first-order expansion of ``F(q, q', q'', u; eta + delta_eta) = 0`` (the
implicit equations of :mod:`derive.model.linearize`) about ``q = q' = q'' =
0``, ``u = 0``, ``delta_eta = 0`` is

    M q'' + D q' + K q + G u + c + (dc/deta) delta_eta = 0,

with ``M, D, K, G, c`` of (8)-(10) at the pivot angle ``eta``. The one new
first-order term is ``(dc/deta) delta_eta``: the tilt changes the constant
torque at the reference attitude (for the paper's model the roll torque
``omega_0 h cos(eta) delta_eta``: the tilted wheel's momentum carried round
the orbit; the eta_dot column of ``G``, ``h (cos eta, 0, -sin eta)``, was
already there). ``M`` (the whole spacecraft's inertia, rotor included) does
not depend on ``eta``. Dropped, as second-order products of deviations:
``(dD/deta) q' delta_eta``, ``(dK/deta) q delta_eta`` and ``(dG/deta) u
delta_eta`` (about ``u = 0``; a constant holding torque ``Tx, Ty, Tz`` enters
``G`` through eta-free columns, so the reference may be held by one without
adding a term). In state space, ``z_t = [psi, phi, theta, psi', phi',
theta', delta_eta]``:

    z_t' = [[A, dc_z/deta], [0, 0]] z_t + [[B], [e_eta_dot]] u + [c_z; 0],

``A, B, c_z`` of ``linear_model`` and ``e_eta_dot`` the unit row picking
``eta_dot`` (:func:`tilt_state_space`).

The closed loop
---------------
With the combined law ``h_dot = (row / den) q`` (:func:`derive.model.laws.feedback_row`)
and the tilt law ``eta_dot = t q = (K_tp + K_td s) phi``
(the registry's ``tilt`` law, :mod:`derive.model.registry.tilt`), the Laplace form of the tilt-state
model closes into the 4 x 4 polynomial matrix

    M_t(s) = [[P(s) + g row / den, g_e s + e], [-t, s]]

(``P = M s^2 + D s + K``, ``g`` and ``g_e`` the ``h_dot`` and ``eta_dot``
columns of ``G``, ``e = dc/deta``; the last row is ``s delta_eta = eta_dot``).
Its characteristic polynomial ``den det M_t`` has degree 9 and leading
coefficient ``det(I) tau1 tau2``; by multilinearity in the columns (the
``h_dot`` feedback is rank one) it is ``den det M_0 + sum_j row_j det M_0[j]``
with ``M_0`` the matrix without the ``h_dot`` loop and ``M_0[j]`` it with
column ``j`` replaced by ``(g, 0)`` (the bordered determinant of
:func:`derive.model.closed_loop.charpoly_coefficients`, expanded along the
law's rows). At
``K_tp = K_td = 0`` the last row is ``(0, 0, 0, s)`` and the polynomial is
exactly ``s`` times that of the combined law (``charpoly_combined``): the
uncontrolled tilt is a free integrator.
"""
from dataclasses import dataclass

import numpy as np
import sympy as sp

from derive.errors import NumericalError
from derive.model import closed_loop
from derive.model.symbols import U, eta, etadot

#: Length of the tilt-state vector ``z_t = [z, delta_eta]``.
NZT = 7
#: Degree of the tilt loop's characteristic polynomial (combined law: 8).
DEGREE = 9


def tilt_terms(lin):
    """The columns of ``delta_eta`` and of ``eta_dot`` in the implicit linear
    model ``M q'' + D q' + K q + G u + c + e delta_eta = 0`` (module
    docstring): :func:`derive.model.closed_loop.pivot_columns`."""
    return closed_loop.pivot_columns(lin)


def tilt_state_space(state_space):
    """``A_t (7 x 7), B_t (7 x 5), c_t (7 x 1)`` of the tilt-state model
    ``z_t' = A_t z_t + B_t u + c_t`` (module docstring) from the linear
    model ``(A, B, c)`` of (8)-(10) (``linear_model``'s, or the general
    model's): the column of ``delta_eta`` is ``dc/deta`` of the constant term
    (M does not depend on eta), the row of ``delta_eta`` is ``eta_dot``.
    Beyond the paper."""
    A, B, c = state_space
    n = A.rows
    col = c.diff(eta).applyfunc(lambda x: sp.factor_terms(sp.together(x)))
    A_t = sp.zeros(n + 1, n + 1)
    A_t[:n, :n] = A
    A_t[:n, n] = col
    B_t = sp.zeros(n + 1, B.cols)
    B_t[:n, :] = B
    B_t[n, U.index(etadot)] = 1
    c_t = sp.zeros(n + 1, 1)
    c_t[:n, 0] = c
    return A_t, B_t, c_t


# --------------------------------------------------------------------------
# The orbit-rate pair and the nutation pair of the tilt loop (numeric)
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class TiltPoles:
    """The two pairs of the closed loop that the tilt loop is about (beyond
    the paper): the orbit-rate pair (:func:`derive.model.closed_loop.orbit_root`) and
    the nutation pair (:func:`derive.model.closed_loop.nutation_root`), their
    damping ratios ``-Re s / |s|``, and whether every root is in the open
    left half-plane (double precision; :mod:`derive.model.stability` decides
    exactly); ``tilt_root`` is the real root of least magnitude (at zero
    tilt gains 0, the free tilt; with the loop on, the tilt's return)."""
    orbit: complex
    nutation: complex
    zeta_orbit: float
    zeta_nutation: float
    stable: bool
    tilt_root: float = 0.0


def poles(coeffs, omega_0, omega_nut):
    """:class:`TiltPoles` of the polynomial with descending ``coeffs``;
    ``omega_nut`` the open-loop nutation frequency
    (:func:`derive.model.closed_loop.nutation_frequency`)."""
    c = np.asarray(coeffs, float).ravel()
    if not np.all(np.isfinite(c)):
        raise NumericalError("the tilt loop's characteristic polynomial is not finite")
    return _poles_of(np.roots(c), omega_0, omega_nut)


def _poles_of(r, omega_0, omega_nut):
    """:class:`TiltPoles` of the roots ``r`` (:func:`poles`)."""
    orb = complex(closed_loop.orbit_root(r, omega_0))
    nut = complex(closed_loop.nutation_root(r, omega_nut))
    def zeta(z):
        return -z.real / abs(z) if z != 0 else 0.0
    return TiltPoles(orb, nut, zeta(orb), zeta(nut), bool(np.all(r.real < 0)), _tilt_root(r))


def _roots_many(rows):
    """``np.roots`` of each coefficient row (finite floats), the companion
    matrices of one size solved in one stacked ``eigvals`` call (the same
    LAPACK call per matrix, so the same roots; a search evaluates thousands)."""
    out, groups = [None] * len(rows), {}
    for i, c in enumerate(rows):
        nz = np.nonzero(c)[0]
        if len(nz) == 0:
            out[i] = np.array([])
            continue
        p = c[int(nz[0]):int(nz[-1]) + 1]
        groups.setdefault(len(p), []).append((i, p, len(c) - nz[-1] - 1))
    for n, members in groups.items():
        if n == 1:
            for i, _, trailing in members:
                out[i] = np.zeros(trailing)
            continue
        A = np.zeros((len(members), n - 1, n - 1))
        A[:, np.arange(1, n - 1), np.arange(n - 2)] = 1.0
        for k, (_, p, _) in enumerate(members):
            A[k, 0, :] = -p[1:] / p[0]
        w = np.linalg.eigvals(A)
        for k, (i, _, trailing) in enumerate(members):
            out[i] = np.hstack((w[k], np.zeros(trailing, w.dtype)))
    return out


def poles_many(coeff_rows, omega_0, omega_nut):
    """:func:`poles` of each row of coefficients (the same values), the
    roots computed together (:func:`_roots_many`)."""
    rows = [np.asarray(c, float).ravel() for c in coeff_rows]
    if not all(np.all(np.isfinite(c)) for c in rows):
        raise NumericalError("the tilt loop's characteristic polynomial is not finite")
    return [_poles_of(r, omega_0, omega_nut) for r in _roots_many(rows)]


def _tilt_root(r):
    """The real root of least magnitude (0.0 when there is none)."""
    real = r[np.abs(r.imag) <= 1e-9 * np.abs(r).max()].real
    return float(real[np.argmin(np.abs(real))]) if real.size else 0.0


@dataclass(frozen=True)
class TiltChoice:
    """A tilt design of :func:`choose_gains`: the gains, the poles with them
    and without the tilt loop (at ``K_tp = K_td = 0``; its root at ``s = 0``
    is the free tilt), and the search's settings."""
    ktp: float
    ktd: float
    with_tilt: TiltPoles
    without: TiltPoles
    nutation_loss: float
    margin: float
    evaluated: int


#: The search grid of :func:`choose_gains`: decades of ``K_tp / omega_0`` and
#: of ``K_td``, both signs and 0.
KTP_DECADES = (-4, 2)
KTD_DECADES = (-3, 1)


def _grid(scale, lo, hi, n):
    mags = scale * np.logspace(lo, hi, n)
    return np.r_[-mags[::-1], 0.0, mags]


def choose_gains(coeffs_of, omega_0, omega_nut, nutation_loss=0.01, margin=2.0, rounds=3):
    """The tilt gains that maximise the orbit-rate pair's damping ratio with
    every root in the open left half-plane, also with both tilt gains
    multiplied by ``margin`` (a gain margin), and the nutation pair's damping
    ratio at least ``(1 - nutation_loss)`` times its value without the tilt
    loop (a design rule beyond the paper).

    A grid search: ``K_tp`` over both signs, ``omega_0 10^-4 .. omega_0
    10^2`` (the tilt rate per radian of roll, scaled by the orbit rate),
    ``K_td`` over both signs, ``10^-3 .. 10`` (dimensionless), and 0; then
    ``rounds - 1`` refinements on a finer grid around the best point.

    Parameters
    ----------
    coeffs_of : callable
        ``(ktp, ktd) -> 10 coefficients`` (descending), e.g. the emitted
        ``charpoly_tilt`` at fixed plant and gains.
    omega_0, omega_nut : float
        Orbit rate; open-loop nutation frequency (rad/s).

    Returns
    -------
    TiltChoice
        ``ktp = ktd = 0`` when no tilt design meets the rule.
    """
    base = poles(coeffs_of(0.0, 0.0), omega_0, omega_nut)
    floor = (1.0 - nutation_loss) * base.zeta_nutation
    best, n = None, 0
    kps, kds = _grid(omega_0, *KTP_DECADES, 25), _grid(1.0, *KTD_DECADES, 33)
    for _ in range(rounds):
        grid = [(a, b) for a in kps for b in kds]
        for (a, b), pl in zip(grid, poles_many([coeffs_of(a, b) for a, b in grid],
                                               omega_0, omega_nut)):
            n += 1
            if pl.stable and pl.zeta_nutation >= floor and (
                    best is None or pl.zeta_orbit > best[2].zeta_orbit) and \
                    poles(coeffs_of(margin * a, margin * b), omega_0, omega_nut).stable:
                best = (a, b, pl)
        if best is None:
            break
        a, b = best[0], best[1]
        kps = a * np.linspace(0.7, 1.3, 13) if a != 0 else kps
        kds = b * np.linspace(0.7, 1.3, 13) if b != 0 else kds
    if best is None:
        return TiltChoice(0.0, 0.0, base, base, nutation_loss, margin, n)
    return TiltChoice(float(best[0]), float(best[1]), best[2], base, nutation_loss, margin, n)


@dataclass(frozen=True)
class TiltStability:
    """Exact stable ranges and damping signs of the tilt gains
    (:func:`exact_ranges`)."""
    ktp_stability: object
    ktd_stability: object
    stable: bool
    ktp_sign: closed_loop.DampingSign
    ktd_sign: closed_loop.DampingSign


def exact_ranges(charpoly, ktp, ktd, omega_0):
    """The exact stable set in ``K_tp`` at ``K_td = ktd`` and in ``K_td`` at
    ``K_tp = ktp`` (:func:`derive.model.stability.stable_gain_set`), the exact
    verdict at ``(ktp, ktd)``, and the sign of each gain that damps the
    orbit-rate pair (:func:`derive.model.closed_loop.damping_sign` at the pair
    nearest ``omega_0``, the other tilt gain 0). Beyond the paper.

    ``charpoly``: the tilt loop's polynomial in ``s``, ``K_tp``, ``K_td`` with
    every other symbol given a rational value.
    """
    from derive.model import stability
    from derive.model.symbols import ktd as KTD, ktp as KTP
    both = sp.expand(charpoly)
    st_p = stability.tilt_gain_stability(both, {"ktd": ktd}, "ktp")
    st_d = stability.tilt_gain_stability(both, {"ktp": ktp}, "ktd")
    sign_p = closed_loop.damping_sign(both, KTP, omega_0, {KTD: 0})
    sign_d = closed_loop.damping_sign(both, KTD, omega_0, {KTP: 0})
    return TiltStability(st_p, st_d, bool(st_p.contains(ktp)), sign_p, sign_d)
