"""The control law's rows and realisations: the paper's laws as SymPy
rational sections in ``s`` (composed once, by the registry
:mod:`derive.model.registry` from :mod:`derive.model.registry.sections`),
and the one numeric state-space realisation built from them.

The paper's two laws and the flight controller's combination of them:

* the error of (25) with the pitch reference of (32),
  ``e = theta - theta_ref + k phi`` (:func:`error`);
* the PD law (27) with the derivative filter ``tau_d`` of the flight code,
  ``C_pd(s) = KP + KD s / (1 + tau_d s)`` (:func:`pd_section`); the ideal PD
  of the paper, ``KP + KD s``, is its ``tau_d = 0`` limit (:func:`pd_law`);
* the nutation control network (37) on roll (38),
  ``G_nut(s) = K_nut s / ((1 + tau1 s)(1 + tau2 s))`` (:func:`network_section`);
* the laws built from them (:data:`LAWS`, :func:`law`): ``"pd"`` the
  PD-plus-roll law (25)-(27) of (31); ``"nutation"`` the network law (38) of
  (41) (``k = 0``); ``"combined"``, the one ``tune`` optimises and the flight
  code flies, ``h_dot = C_pd(s) e + G_nut(s) phi``.

Everything else takes the law from here: the closed-loop polynomials of
:mod:`derive.model.closed_loop` (the feedback rows of the determinants), the
Tustin sections of the flight controller (:mod:`derive.emit.controller`), and
the state-space realisation (:func:`realisation`, :func:`close_loop`) that
``simulate``, ``interop`` and ``modes`` use.
"""
from dataclasses import dataclass
from typing import Tuple

import numpy as np
import sympy as sp

from derive.model import registry
from derive.model.registry.sections import (error, network_section, pd_law,  # noqa: F401
                                            pd_section, tilt_section)
from derive.model.symbols import phi, s, theta, theta_ref

#: The law's inputs, in the order of :class:`Law` and :class:`Realisation`.
INPUTS = (theta, phi, theta_ref)
#: Names of :data:`INPUTS`.
INPUT_NAMES = ("theta", "phi", "theta_ref")
#: The laws :func:`law` builds.
LAWS = ("pd", "nutation", "combined")
#: Gains of the ideal continuous laws, the arguments of :func:`realisation`:
#: the registered combined law's (:mod:`derive.model.registry.combined`).
GAINS = registry.get("combined").gain_symbols
#: Their names (the config's and the C parameters' names), in the same order.
GAIN_NAMES = registry.get("combined").gain_names
#: Gains of the wheel-tilt loop (:func:`tilt_section`), a design option
#: beyond the paper, ``eta_dot = K_tp phi + K_td phi'``: those the registered
#: tilt law adds to the combined law's.
TILT_GAINS = registry.get("tilt").gain_symbols[len(GAINS):]
#: Their names (config, C parameters), in the same order.
TILT_GAIN_NAMES = registry.get("tilt").gain_names[len(GAINS):]


@dataclass(frozen=True)
class Law:
    """A linear law ``h_dot = sum_j (num_j(s) / den(s)) y_j`` over the inputs
    :data:`INPUTS` ``(theta, phi, theta_ref)``, with one common denominator.

    Attributes
    ----------
    name : str
    nums : tuple of sympy.Expr
        Numerators in ``s``, one per input.
    den : sympy.Expr
        Common denominator in ``s`` (1 for the PD-plus-roll law).
    """
    name: str
    nums: Tuple[sp.Expr, ...]
    den: sp.Expr

    def channel(self, name):
        """Numerator of the input ``name`` (``"theta"``, ``"phi"``, ``"theta_ref"``)."""
        return self.nums[INPUT_NAMES.index(name)]


def law(name="combined", filtered=False):
    """One of :data:`LAWS` as a :class:`Law`: the ``h_dot`` rows of the
    registered law ``name`` (:mod:`derive.model.registry`, the one
    composition of the sections).

    ``"pd"``: ``C_pd(s) e`` ((25)-(27), the loop of (31)); ``"nutation"``:
    ``C_pd(s) theta + G_nut(s) phi`` ((38), ``k = 0``, the loop of (41));
    ``"combined"``: ``C_pd(s) e + G_nut(s) phi``. ``filtered`` puts the
    derivative filter ``tau_d`` into ``C_pd`` (:func:`pd_section`); the
    paper's laws (and (31), (41)) are the ideal ones.
    """
    if name not in LAWS:
        raise ValueError(f"law must be one of {', '.join(LAWS)}, got {name!r}")
    row, den = registry.get(name).rows(ideal=not filtered)["h_dot"]
    return Law(name, tuple(sp.expand(row.get(n, 0)) for n in INPUT_NAMES), sp.expand(den))


def feedback_row(name):
    """``(row, den)`` of the law ``name`` for the closed-loop determinant of the
    linear model in ``q = [psi, phi, theta]``: ``h_dot = (row / den) q``
    (the pitch reference left out)."""
    L = law(name)
    return sp.Matrix([[0, L.channel("phi"), L.channel("theta")]]), L.den


def charpoly_transfer(tp, name):
    """Characteristic polynomial of the law ``name`` closed around the
    ``eta = 0`` transfer functions (21), (24) (``Theta / H_dot = -Delta /
    Gamma``, ``Phi / H_dot = -B / Gamma``):
    ``den Gamma + num_theta Delta + num_phi B``. (31) for ``"pd"``, (41) for
    ``"nutation"``."""
    L = law(name)
    return sp.expand(L.den * tp.Gamma + L.channel("theta") * tp.Delta
                     + L.channel("phi") * tp.B)


# --------------------------------------------------------------------------
# The one state-space realisation (numeric)
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class Realisation:
    """``h_dot = D0 y + D1 y' + C x_c``, ``x_c' = A x_c + B y`` with
    ``y = (theta, phi, theta_ref)`` (:data:`INPUTS`): the ideal continuous law
    with its derivative terms kept as such (the plant's rates are states).

    Attributes
    ----------
    D0, D1 : (3,) ndarray
        Direct gains on the inputs and on their rates.
    A : (n, n) ndarray
    B : (n, 3) ndarray
    C : (n,) ndarray
        The law's own states (controllable canonical form of the strictly
        proper part of each input channel, in input order; the combined law
        has the two of the network (37)).
    """
    D0: np.ndarray
    D1: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray

    def pack(self):
        """All entries as one flat vector (see :func:`unpack`)."""
        return np.concatenate([self.D0, self.D1, self.A.ravel(), self.B.ravel(), self.C])

    @property
    def states(self):
        return self.A.shape[0]


def _symbolic_realisation(name):
    """SymPy ``(D0, D1, A, B, C)`` of the ideal law ``name``: per input, the
    polynomial part of ``num / den`` (degree <= 1: ``D0 + D1 s``) and the
    controllable canonical form of the remainder (input scaled by
    ``1 / den_lead``)."""
    L = law(name)
    dpoly = sp.Poly(L.den, s)
    n = dpoly.degree()
    dc = list(reversed(dpoly.all_coeffs()))          # ascending
    lead = dc[-1]
    D0, D1 = [], []
    blocks = []
    for j, num in enumerate(L.nums):
        q, r = sp.div(sp.Poly(num, s), dpoly)
        qc = list(reversed(q.all_coeffs())) + [0, 0]
        if q.degree() > 1:
            raise ValueError(f"law {name}: input {INPUT_NAMES[j]} is not realisable "
                             "with rates only (degree of num - den > 1)")
        D0.append(sp.sympify(qc[0]))
        D1.append(sp.sympify(qc[1]) if q.degree() >= 1 else sp.Integer(0))
        if not r.is_zero:
            rc = list(reversed(r.all_coeffs())) + [0] * n
            blocks.append((j, [sp.sympify(c) for c in rc[:n]]))
    m = n * len(blocks)
    A, B, C = sp.zeros(m, m), sp.zeros(m, len(INPUTS)), sp.zeros(1, m)
    for b, (j, rc) in enumerate(blocks):
        o = b * n
        for i in range(n - 1):
            A[o + i, o + i + 1] = 1
        for i in range(n):
            A[o + n - 1, o + i] = -dc[i] / lead
            C[0, o + i] = rc[i]
        B[o + n - 1, j] = 1 / lead
    return sp.Matrix([D0]), sp.Matrix([D1]), A, B, C


_LAMBDIFIED = {}


def realisation(name="combined", **gains):
    """The numeric :class:`Realisation` of the ideal law ``name`` at the
    gains ``kp, kd, k, knut, tau1, tau2`` (:data:`GAIN_NAMES`; absent ones
    are 0), lambdified once from :func:`_symbolic_realisation`.

    With ``K_nut = 0`` the network's output gain is zero and its states are
    uncoupled; ``tau1 tau2 = 0`` is then realised with ``tau1 = tau2 = 1``.

    Raises
    ------
    ValueError
        For an unknown gain name, or a network time constant product
        ``tau1 tau2 = 0`` with ``K_nut != 0``.
    """
    unknown = set(gains) - set(GAIN_NAMES)
    if unknown:
        raise ValueError(f"unknown gain(s): {', '.join(sorted(unknown))}")
    if name not in _LAMBDIFIED:
        mats = _symbolic_realisation(name)
        _LAMBDIFIED[name] = ([M.shape for M in mats],
                             sp.lambdify(GAINS, [list(M) for M in mats], "numpy"))
    shapes, fn = _LAMBDIFIED[name]
    vals = [float(gains.get(g, 0.0)) for g in GAIN_NAMES]
    if name != "pd" and vals[4] * vals[5] == 0:
        if vals[3] != 0:
            raise ValueError("the network (37) needs tau1 tau2 != 0 for a state-space "
                             "realisation")
        vals[4] = vals[5] = 1.0      # K_nut = 0: the network is off, its time constants moot
    out = [np.array(v, dtype=float).reshape(sh) for v, sh in zip(fn(*vals), shapes)]
    D0, D1, A, B, C = out
    return Realisation(D0.ravel(), D1.ravel(), A, B, C.ravel())


def unpack(vec, states):
    """Inverse of :meth:`Realisation.pack` for a law with ``states`` states
    (works on numpy arrays and on CasADi symbols alike: slicing only)."""
    ni = len(INPUTS)
    o = 0

    def take(n):
        nonlocal o
        part = vec[o:o + n]
        o += n
        return part
    D0, D1 = take(ni), take(ni)
    A, B, C = take(states * states), take(states * ni), take(states)
    return D0, D1, A, B, C


def close_loop(A, b, real, Cy, Cyd):
    """Closed loop of a linear plant ``z' = A z + b h_dot`` under the law
    ``real`` (:class:`Realisation`), state ``[z, x_c]``.

    Parameters
    ----------
    A : (nz, nz) array
    b : (nz,) array
        The plant's ``h_dot`` column.
    real : Realisation
    Cy, Cyd : (2, nz) arrays
        Rows giving ``(theta, phi)`` and their rates ``(theta', phi')`` from ``z``
        (the rates must not depend on ``h_dot``: angles and their rates are states).

    Returns
    -------
    Acl : (nz + n, nz + n) ndarray
    bref, bref_rate : (nz + n,) ndarray
        Columns of ``theta_ref`` and of its rate ``theta_ref'``:
        ``[z, x_c]' = Acl [z, x_c] + bref theta_ref + bref_rate theta_ref'``.
    """
    A = np.asarray(A, float)
    b = np.asarray(b, float).ravel()
    nz, n = A.shape[0], real.states
    K = real.D0[:2] @ np.asarray(Cy, float) + real.D1[:2] @ np.asarray(Cyd, float)
    Acl = np.zeros((nz + n, nz + n))
    Acl[:nz, :nz] = A + np.outer(b, K)
    Acl[:nz, nz:] = np.outer(b, real.C)
    Acl[nz:, :nz] = real.B[:, :2] @ np.asarray(Cy, float)
    Acl[nz:, nz:] = real.A
    bb = np.concatenate([b, np.zeros(n)])
    bref = real.D0[2] * bb + np.concatenate([np.zeros(nz), real.B[:, 2]])
    bref_rate = real.D1[2] * bb
    return Acl, bref, bref_rate


# --------------------------------------------------------------------------
# The wheel-tilt loop's numeric realisation (beyond the paper)
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class TiltRealisation:
    """The ideal wheel-tilt law ``eta_dot = D0 phi + D1 phi'`` (a design
    option beyond the paper): the coefficients of :func:`tilt_section`
    (``filtered=False``) at given gains, i.e. ``D0 = K_tp``, ``D1 = K_td``.

    Attributes
    ----------
    D0 : float
        Gain on roll [rad/s per rad].
    D1 : float
        Gain on the roll rate [rad/s per rad/s].
    """
    D0: float
    D1: float

    @property
    def active(self):
        """False when both gains are zero (the loop is off: the combined law alone)."""
        return self.D0 != 0.0 or self.D1 != 0.0

    def over_inputs(self):
        """``(D0, D1)`` as gains over :data:`INPUTS` (``(3,)`` each, nonzero
        on ``phi`` only): ``eta_dot = D0 y + D1 y'``, the form the
        simulation's continuous law packs beside :class:`Realisation`'s."""
        D0, D1 = np.zeros(len(INPUTS)), np.zeros(len(INPUTS))
        D0[INPUT_NAMES.index("phi")], D1[INPUT_NAMES.index("phi")] = self.D0, self.D1
        return D0, D1


_TILT_LAMBDIFIED = []


def tilt_realisation(ktp=0.0, ktd=0.0):
    """The numeric :class:`TiltRealisation` of the ideal tilt law at the gains
    ``ktp``, ``ktd`` (:data:`TILT_GAIN_NAMES`), lambdified once from the
    coefficients of :func:`tilt_section` (``filtered=False``), so that the
    law has one definition.

    Raises
    ------
    ValueError
        When the section is not ``D0 + D1 s`` (a changed law) or a gain is
        not finite.
    """
    if not _TILT_LAMBDIFIED:
        num, den = tilt_section(filtered=False)
        if sp.expand(den) != 1 or sp.Poly(num, s).degree() > 1:
            raise ValueError("the ideal tilt law must be D0 + D1 s on roll")
        c = sp.Poly(num, s).all_coeffs()[::-1] + [0]
        _TILT_LAMBDIFIED.append(sp.lambdify(TILT_GAINS, [c[0], c[1]], "math"))
    vals = [float(ktp), float(ktd)]
    if not all(np.isfinite(vals)):
        raise ValueError(f"tilt gains must be finite, got ktp = {ktp!r}, ktd = {ktd!r}")
    d0, d1 = _TILT_LAMBDIFIED[0](*vals)
    return TiltRealisation(float(d0), float(d1))


def close_loop_tilt(A, B, real, tilt, Cy, Cyd):
    """Closed loop of a linear plant with the pivot rate as an input,
    ``z' = A z + B[:, 0] h_dot + B[:, 1] eta_dot``, under the combined-type
    law ``real`` (:class:`Realisation`, on ``h_dot``) and the wheel-tilt law
    ``tilt`` (:class:`TiltRealisation`, ``eta_dot = D0 phi + D1 phi'``), state
    ``[z, x_c]``. A design option beyond the paper.

    The plant is normally the linear model with the tilt deviation as a
    state, ``z = [psi, phi, theta, psi', phi', theta', delta_eta]``
    (``linear_model_tilt``, :mod:`derive.model.tilt`), but any ``z`` whose
    angles and rates ``Cy``, ``Cyd`` read works. The tilt law is static in
    ``(phi, phi')``, so it is the state feedback
    ``A + B[:, 1] (D0 Cy[1] + D1 Cyd[1])`` before :func:`close_loop` closes the
    ``h_dot`` loop.

    Parameters
    ----------
    A : (nz, nz) array
    B : (nz, m) array, m >= 2
        Input columns in the order of ``u``: ``h_dot`` first, ``eta_dot``
        second (the others are not used).
    real : Realisation
    tilt : TiltRealisation
    Cy, Cyd : (2, nz) arrays
        Rows giving ``(theta, phi)`` and their rates ``(theta', phi')`` from ``z``.

    Returns
    -------
    Acl : (nz + n, nz + n) ndarray
    bref, bref_rate : (nz + n,) ndarray
        As for :func:`close_loop` (the tilt law has no reference).
    """
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    if B.ndim != 2 or B.shape[1] < 2:
        raise ValueError("close_loop_tilt needs the h_dot and eta_dot columns of B")
    Cy, Cyd = np.asarray(Cy, float), np.asarray(Cyd, float)
    ktilt = tilt.D0 * Cy[1] + tilt.D1 * Cyd[1]
    return close_loop(A + np.outer(B[:, 1], ktilt), B[:, 0], real, Cy, Cyd)
