"""Names of the modes of the open and closed loops, from their eigenvectors.

The single owner of mode naming in the toolkit (``analyze``, the figures)
and of the open-loop nutation frequency.

A pole is named from the *participation factors* of its mode in the state
matrix of the loop (Perez-Arriaga, Verghese and Schweppe, 1982): for the
eigenvalue ``lambda_m`` with right eigenvector ``v_m`` and left eigenvector
``w_m``, the participation of state ``i`` is ``|w_mi v_mi|``, normalised over
``i`` to sum to 1. The product is invariant under a scaling of the states
(``v -> D v``, ``w -> D^-1 w``), so angles and rates, inch-pound and SI units
weigh alike. The states fall into three groups:

* yaw/roll: ``psi, phi, psi', phi'`` of the linear model (8)-(10);
* pitch: ``theta, theta'``;
* network: the two states of the nutation network (37) (loop (41)).

The state matrices are built by the code that already realises each law
(no law is written again here): the plant ``A`` of the generated
``linear_model`` (8)-(10) for the open loop (22), and
:func:`derive.analysis.loops.interop.closed_loop_matrices` for the PD-plus-roll
law (25)-(27), i.e. (31), and for the network law (37)-(38), i.e. (41).

Names (:func:`name`):

* ``"rigid (s = 0)"`` -- a pole exactly at the origin (the free pitch angle of
  the open loop);
* ``"real"`` -- a real pole;
* ``"nutation"`` -- a yaw/roll mode above ``sqrt(omega_0 omega_nut)`` (the
  geometric mean of the two yaw/roll frequencies of the open loop);
* ``"orbit-rate"`` -- a yaw/roll mode below it (``|s|`` near ``omega_0``);
* ``"pitch"``, ``"network"`` -- modes whose largest participation is in
  those groups;
* two names joined by ``/`` (``"nutation/pitch"``) -- a hybrid, whose two
  largest group shares are within a factor :data:`MIXED` (as at large roll
  weightings, where the roll feedback mixes nutation and pitch).
"""
import functools
from dataclasses import dataclass

import numpy as np

from derive.model import closed_loop, numeric
from derive.analysis.loops import exact
from derive.analysis.loops import interop
from derive.analysis.loops import loops

#: State groups of the loops' state vectors ``[psi, phi, theta, psi', phi',
#: theta', x_c1, x_c2]`` (the network states only in (41)).
GROUPS = {"yaw/roll": (0, 1, 3, 4), "pitch": (2, 5), "network": (6, 7)}
GROUP_NAMES = tuple(GROUPS)

#: A mode is a hybrid of two groups when its second-largest group share is
#: at least this fraction of its largest.
MIXED = 0.75

#: The loops that can be named: the open loop (22), (31), (41), and the
#: combined law (25)-(27) with (37)-(38).
LOOPS = ("open", "pd", "nutation", "combined")


def participation(A):
    """Eigenvalues and participation factors of the square matrix ``A``.

    Parameters
    ----------
    A : (n, n) array_like

    Returns
    -------
    eigenvalues : (n,) complex ndarray
    P : (n, n) ndarray
        ``P[i, m]`` is the participation of state ``i`` in mode ``m``,
        ``|w_mi v_mi| / sum_j |w_mj v_mj|`` (each column sums to 1). For a
        defective eigenvalue, where the products vanish, the column holds the
        energy shares ``|v_mi|^2 / |v_m|^2`` of the right eigenvector instead.
    """
    import scipy.linalg as sl
    A = np.asarray(A, dtype=float)
    lam, wl, vr = sl.eig(A, left=True, right=True)
    prod = np.abs(wl.conj() * vr)
    tot = prod.sum(axis=0)
    scale = np.linalg.norm(wl, axis=0) * np.linalg.norm(vr, axis=0)
    energy = np.abs(vr) ** 2
    energy = energy / energy.sum(axis=0)
    ok = tot > 1e-10 * scale
    P = np.where(ok[None, :], prod / np.where(ok, tot, 1.0)[None, :], energy)
    return lam, P


def group_shares(P):
    """``(n_modes, 3)`` participation of the yaw/roll, pitch and network
    groups (:data:`GROUPS`) in each mode; rows sum to 1."""
    P = np.asarray(P)
    n = P.shape[0]
    return np.stack([P[[i for i in idx if i < n], :].sum(axis=0)
                     for idx in GROUPS.values()], axis=1)


def name(z, shares, omega_0, omega_nut):
    """Name of a pole ``z`` with group participation ``shares`` (yaw/roll,
    pitch, network) in a loop whose open-loop orbit and nutation
    frequencies are ``omega_0`` and ``omega_nut`` (see the module text).

    A mode whose second-largest group share is at least :data:`MIXED` times
    its largest is a hybrid and gets both names, the larger first (e.g.
    ``"nutation/pitch"`` for 53 % yaw/roll, 47 % pitch)."""
    z = complex(z)
    if z == 0:
        return "rigid (s = 0)"
    if z.imag == 0:
        return "real"
    sh = np.asarray(shares, float)
    order = np.argsort(-sh, kind="stable")

    def word(g):
        if GROUP_NAMES[g] == "yaw/roll":
            return "orbit-rate" if abs(z) < np.sqrt(omega_0 * omega_nut) else "nutation"
        return GROUP_NAMES[g]
    first, second = order[0], order[1]
    if sh[second] >= MIXED * sh[first]:
        return f"{word(first)}/{word(second)}"
    return word(first)


def open_loop_poles(sc):
    """Poles of the open loop ``det P(s)`` (``Gamma`` (22) at ``eta = 0``),
    roots of the exact polynomial (:mod:`derive.analysis.loops.exact`), sorted by
    decreasing ``|s|``."""
    if getattr(sc, "general", False):
        return list(_open_loop_poles_full(tuple(float(v) for v in sc.pf), float(sc.h),
                                          float(sc.eta)))
    return list(_open_loop_poles(tuple(float(v) for v in sc.p), float(sc.h), float(sc.eta)))


@functools.lru_cache(maxsize=64)
def _open_loop_poles_full(pf, h, eta):
    """:func:`open_loop_poles` of a general plant (``det P(s)`` of
    ``linear_model_full``, from the exact ``charpoly_combined_full`` at zero gains)."""
    ol = exact.pd_full(list(pf), h, eta, 0, 0, 0, 1, 1)
    return tuple(sorted(numeric.roots(ol, {}), key=lambda z: (-abs(z), z.imag)))


@functools.lru_cache(maxsize=64)
def _open_loop_poles(p, h, eta):
    """:func:`open_loop_poles` of a plant, remembered (the exact roots cost
    tens of milliseconds and the design tools ask for them often)."""
    ol = exact.charpoly_pd(list(p), h, eta, 0, 0, 0)
    return tuple(sorted(numeric.roots(ol, {}), key=lambda z: (-abs(z), z.imag)))


def nutation_frequency(sc=None, poles=None):
    """Open-loop nutation frequency (rad/s): the largest ``|Im s|`` of the
    open-loop poles (the fast yaw/roll pair of (22); ``~ |h| / sqrt(Ix Iy)``).
    Give the spacecraft ``sc`` or its open-loop ``poles``."""
    if poles is None:
        poles = open_loop_poles(sc)
    return closed_loop.nutation_frequency(poles)


def state_matrix(sc, loop, **gains):
    """State matrix of ``loop`` (one of :data:`LOOPS`): the plant ``A`` of
    ``linear_model`` (8)-(10) for ``"open"``; the closed loop of (31)
    (``knut = 0``) for ``"pd"``; of (41) (``k = 0``, network states always
    included) for ``"nutation"``; of the combined law (network states always
    included) for ``"combined"``. ``gains`` override ``sc``'s."""
    if loop == "open":
        return loops.plant_model(sc)[0]
    if loop == "pd":
        return interop.closed_loop_matrices(sc, **{**gains, "knut": 0.0})[0]
    if loop == "nutation":
        return interop.closed_loop_matrices(sc, **{**gains, "k": 0.0}, network=True)[0]
    if loop == "combined":
        return interop.closed_loop_matrices(sc, **gains, network=True)[0]
    raise ValueError(f"loop must be one of {', '.join(LOOPS)}, got {loop!r}")


@dataclass
class Mode:
    """One pole with its name and group participation (yaw/roll, pitch, network)."""
    pole: complex
    name: str
    shares: tuple


def _match(poles, lam):
    """Index into ``lam`` of the eigenvalue matching each pole (one to one)."""
    from scipy.optimize import linear_sum_assignment
    z = np.asarray(poles, complex)
    cost = np.abs(z[:, None] - lam[None, :])
    rows, cols = linear_sum_assignment(cost)
    out = np.empty(z.size, int)
    out[rows] = cols
    return out


def label(sc, poles, loop, omega_nut=None, **gains):
    """Name the ``poles`` of ``loop`` (:data:`LOOPS`) of spacecraft ``sc``.

    Each pole is matched (one to one, nearest) to an eigenvalue of
    :func:`state_matrix` and named by :func:`name` from the participation of
    its mode. ``poles`` may be a subset of the loop's poles (e.g. one
    crossing pole); ``omega_nut`` defaults to :func:`nutation_frequency`.

    Returns
    -------
    list of Mode
    """
    poles = [complex(z) for z in poles]
    if omega_nut is None:
        omega_nut = nutation_frequency(sc)
    A = state_matrix(sc, loop, **gains)
    lam, P = participation(A)
    G = group_shares(P)
    idx = _match(poles, lam)
    out = []
    for z, j in zip(poles, idx):
        sh = tuple(float(x) for x in G[j])
        out.append(Mode(z, name(z, sh, sc.omega_0, omega_nut), sh))
    return out


def names(sc, poles, loop, omega_nut=None, **gains):
    """Only the names of :func:`label`."""
    return [m.name for m in label(sc, poles, loop, omega_nut, **gains)]


def find(sc, poles, loop, which="nutation", omega_nut=None, **gains):
    """The pole named ``which`` with the largest imaginary part (the upper
    one of a pair), or None when no pole has that name."""
    ms = [m for m in label(sc, poles, loop, omega_nut, **gains) if m.name == which]
    return max(ms, key=lambda m: m.pole.imag).pole if ms else None
