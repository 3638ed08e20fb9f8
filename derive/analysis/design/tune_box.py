"""The uncertainty box and the scoring of designs over it, below
:mod:`derive.analysis.design.tune` and :mod:`derive.analysis.design.tune_pointing` (both
read it; neither is read here).

The box: the corners of the configured ``[uncertainty]`` around the
spacecraft (:func:`corners`), on the paper's model ``p`` or the general
``pf``; a design's worst-case damping ratio over them (:func:`evaluate`:
the generated characteristic polynomials (31), (41), the combined and the
tilt law, their roots with a-posteriori error bounds); the configured
designs a tuned one is compared with (:func:`configured_designs`); what
:func:`~derive.analysis.design.tune.tune` maximises (:class:`Objective`).
"""
import itertools
import math
from dataclasses import dataclass

import numpy as np

from derive.errors import InputError
from derive.model import closed_loop
from derive.model.symbols import k as K
from derive.analysis.loops import exact
from derive.analysis.loops import locus
from derive.analysis.loops import loops
from derive.analysis.loops import modes
from derive.analysis.plant.types import (DEFAULT_UNCERTAINTY, DESIGN_COLUMNS, UNCERTAIN,
                                         UNCERTAIN_PRODUCTS, design_columns, designs_of)

#: The uncertain values of the box, in the order of the corners' sign columns.
BOX = UNCERTAIN

#: The products of inertia the box gains on the general model (``sc.general``).
BOX_PRODUCTS = UNCERTAIN_PRODUCTS

#: Default half-width of ``Ixy``, ``Iyz`` whose nominal is non-zero (when
#: ``[uncertainty]`` sets neither ``Ixy`` nor ``Ixy_absolute``): relative, as
#: ``Ixz``'s.
PRODUCT_RELATIVE = DEFAULT_UNCERTAINTY["Ixz"]

#: Default half-width of ``Ixy``, ``Iyz`` whose nominal is 0: absolute (a
#: relative width of 0 is 0), this fraction of the largest principal moment
#: of the nominal inertia (1 %).
PRODUCT_ABSOLUTE = 0.01

_PF_INDEX = {"Ix": 0, "Iy": 1, "Iz": 2, "Ixy": 3, "Ixz": 4, "Iyz": 5}

#: The objectives of :func:`tune` (``--objective``): ``"nutation"`` (the
#: default), the worst-case damping with the orbit-rate pair excepted;
#: ``"pointing"`` (beyond the paper), with every pole counted or the
#: worst-case pointing error (:data:`POINTING_METRICS`).
OBJECTIVES = ("nutation", "pointing")

#: What ``--objective pointing`` optimises (``--pointing-metric``):
#: ``"damping"``, the worst-case damping ratio of every closed-loop pole,
#: the orbit-rate pair included; ``"error"``, the worst-case roll and yaw
#: error under the configured disturbance
#: (:mod:`derive.analysis.design.tune_pointing`).
POINTING_METRICS = ("damping", "error")


@dataclass(frozen=True)
class Objective:
    """What :func:`tune` maximises (:data:`OBJECTIVES`,
    :data:`POINTING_METRICS`) and whether the wheel-tilt gains ``K_tp,
    K_td`` are searched too (``tilt``, beyond the paper)."""
    name: str = "nutation"
    metric: str = "damping"
    tilt: bool = False

    @property
    def with_orbit(self):
        """Every pole counts in the damping (the orbit-rate pair included)."""
        return self.name == "pointing"

    @property
    def error(self):
        """The worst-case pointing error is the objective."""
        return self.name == "pointing" and self.metric == "error"


def box_widths(sc):
    """The half-widths of the box around ``sc``: ``(relative, absolute)``, two
    ``{name: half-width}`` dicts. ``relative`` (corners ``value (1 +- w)``):
    the configured ``[uncertainty]`` of :data:`BOX`; ``absolute`` (inertia
    units, corners ``value +- w``). On the general model (``sc.general``)
    ``Ixy``, ``Iyz`` too: as ``[uncertainty]`` sets them (``Ixy`` relative,
    ``Ixy_absolute`` absolute), else by default (:func:`box_defaults`) those
    of non-zero nominal at :data:`PRODUCT_RELATIVE`, those of nominal 0 at
    :data:`PRODUCT_ABSOLUTE` times the largest principal moment."""
    rel = {n: sc.uncertainty.get(n, 0.0) for n in BOX}
    ab = {}
    if getattr(sc, "general", False):
        top = float(np.max(np.linalg.eigvalsh(_tensor(sc.pf))))
        for n in BOX_PRODUCTS:
            kind, w = _configured(sc, n) or (
                ("relative", PRODUCT_RELATIVE) if getattr(sc, n) != 0
                else ("absolute", PRODUCT_ABSOLUTE * top))
            (rel if kind == "relative" else ab)[n] = w
    return rel, ab


def _configured(sc, name):
    """``[uncertainty]``'s half-width of the product ``name``: ``("relative" |
    "absolute", w)``, or None when it sets neither ``name`` nor ``name_absolute``."""
    u = sc.uncertainty
    if u.get(name) is not None:
        return "relative", u[name]
    if u.get(f"{name}_absolute") is not None:
        return "absolute", u[f"{name}_absolute"]
    return None


def box_defaults(sc):
    """The names of the box whose half-width ``[uncertainty]`` does not set:
    on the general model the products ``Ixy``, ``Iyz`` left unset there
    (:func:`box_widths` gives their defaults); none on the paper's model."""
    if not getattr(sc, "general", False):
        return ()
    return tuple(n for n in BOX_PRODUCTS if _configured(sc, n) is None)


def corner_count(names):
    """The number of corners of a box over ``names``: ``2^len(names)``."""
    return 2 ** len(names)


def box_text(rel, ab, defaults=()):
    """The box as text: ``"Ix ±5%, ..., Ixy ±0.02 (absolute, default)"``
    (absolute half-widths in inertia units); ``defaults``: the names at
    their default half-width (:func:`box_defaults`)."""
    def tag(n, kind):
        words = [w for w in (kind, "default" if n in defaults else "") if w]
        return f" ({', '.join(words)})" if words else ""
    return ", ".join([f"{n} ±{100 * v:g}%" + tag(n, "") for n, v in rel.items()]
                     + [f"{n} ±{v:.4g}" + tag(n, "absolute") for n, v in ab.items()])


def _tensor(pf):
    """The full inertia tensor (standard sign) of ``pf``."""
    ix, iy, iz, ixy, ixz, iyz = pf[:6]
    return np.array([[ix, -ixy, -ixz], [-ixy, iy, -iyz], [-ixz, -iyz, iz]], float)


def box_names(sc):
    """The names that make corners, in the order of their sign columns:
    :data:`BOX` on the paper's model (as always); on the general model those
    of :data:`BOX` and :data:`BOX_PRODUCTS` whose half-width is non-zero (a
    relative half-width of a zero nominal is zero: that name makes no corners)."""
    if not getattr(sc, "general", False):
        return BOX
    rel, ab = box_widths(sc)
    return tuple(n for n in BOX + BOX_PRODUCTS
                 if rel.get(n, 0.0) * getattr(sc, n) != 0 or ab.get(n, 0.0) != 0)


def _box_values(sc, names, u):
    """Rows ``{name: array}`` of the box at the points ``u`` (``(N, len(names))``
    in ``[-1, 1]``; the corners at ``+-1``)."""
    rel, ab = box_widths(sc)
    out = {}
    for j, n in enumerate(names):
        nom = getattr(sc, n)
        out[n] = nom + u[:, j] * ab[n] if n in ab else nom * (1.0 + u[:, j] * rel[n])
    return out


def _plants(sc, names, u):
    """Plant rows and momenta at the box points ``u``: ``(P, H)`` with ``P``
    the paper's ``p`` (5 columns) or, on the general model, ``pf`` (8)."""
    v = _box_values(sc, names, u)
    H = v.get("h", np.full(u.shape[0], sc.h))
    if not getattr(sc, "general", False):
        P = np.column_stack([v[n] for n in ("Ix", "Iy", "Iz", "Ixz")]
                            + [np.full(u.shape[0], sc.omega_0)])
        return P, H
    P = np.tile(np.asarray(sc.pf, float), (u.shape[0], 1))
    for n, i in _PF_INDEX.items():
        if n in v:
            P[:, i] = v[n]
    return P, H


def nominal_box(sc):
    """The nominal plant as a one-row box (``p`` or, when ``sc.general``, ``pf``)."""
    p = sc.pf if getattr(sc, "general", False) else sc.p
    return np.array([p], float), np.array([sc.h]), None


def corners(sc):
    """Every corner of the uncertainty box around ``sc``: ``(P (32, 5), H (32,),
    signs (32, 5))`` on the paper's model; on the general model (``sc.general``)
    ``P`` holds each corner's ``pf = [Ix, Iy, Iz, Ixy, Ixz, Iyz, omega_0, gg]``
    (8 columns) and the sign columns are :func:`box_names` (``2^n`` corners).
    Raises :class:`~derive.errors.InputError` naming the corner when one is
    not a physical rigid body in the documented range."""
    if getattr(sc, "general", False):
        return _corners_full(sc)
    from derive.model import rigid_body as model
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=len(BOX))))
    base = {"Ix": sc.Ix, "Iy": sc.Iy, "Iz": sc.Iz, "Ixz": sc.Ixz, "h": sc.h}
    P, H = [], []
    for sg in signs:
        v = {n: base[n] * (1.0 + sg[i] * sc.uncertainty.get(n, 0.0)) for i, n in enumerate(BOX)}
        try:
            model.validate_parameters(v["Ix"], v["Iy"], v["Iz"], v["Ixz"], sc.omega_0)
        except InputError as e:
            raise InputError(f"[uncertainty] box corner {dict(zip(BOX, sg))} is not physical: "
                             f"{e}") from None
        P.append([v["Ix"], v["Iy"], v["Iz"], v["Ixz"], sc.omega_0])
        H.append(v["h"])
    return np.array(P), np.array(H), signs


def _corners_full(sc):
    """:func:`corners` on the general model, each corner checked by the
    ``model_full`` rules (full tensor positive definite, triangle inequality)."""
    from derive.model import validity
    names = box_names(sc)
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=len(names))))
    P, H = _plants(sc, names, signs)
    for sg, pf in zip(signs, P):
        try:
            validity.check(dict(zip(("Ix", "Iy", "Iz", "Ixy", "Ixz", "Iyz", "omega_0", "gg"),
                                    map(float, pf))), ("model_full",))
        except InputError as e:
            raise InputError(f"[uncertainty] box corner {dict(zip(names, sg))} is not physical: "
                             f"{e}") from None
    return P, H, signs


def _root_stats(C, omega_0, with_orbit=False):
    """Per row of coefficients ``C``: worst damping (the orbit-rate pair,
    ``|s| < 2 omega_0``, excepted unless ``with_orbit``: every pole counts),
    certified stability, worst ``(Re + bound)/|s|``, the roots and the
    slowest non-orbit decay rate."""
    R = locus.batch_roots(C)
    bound = locus.root_error_bound(C, R)
    mag = np.abs(R)
    ok = np.all(R.real + bound < 0, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        viol = np.max((R.real + bound) / np.where(mag > 0, mag, 1.0), axis=1)
    z = loops.damping(R)
    orbit = closed_loop.in_orbit_band(R, omega_0)
    if not with_orbit:
        z = np.where(orbit, np.inf, z)
    decay = np.min(np.where(orbit, np.inf, -R.real), axis=1)
    return np.min(z, axis=1), ok, viol, R, decay


def _group_eval(P, H, eta, kp, kd, k, knut, tau1, tau2, omega_0, with_orbit=False, tilt=None):
    """Rows of (design x corner): worst damping (:func:`_root_stats`),
    certified stability, worst (Re + bound)/|s|; ``tilt`` (rows ``(ktp,
    ktd)``, or None: no tilt loop) closes the wheel-tilt loop too."""
    if tilt is not None:
        C = loops.tilt_any(P, H, eta, kp, kd, k, knut, tau1, tau2, tilt[:, 0], tilt[:, 1])
    elif np.all(knut == 0):
        C = loops.pd_any(P, H, eta, kp, kd, k)
    else:
        C = loops.combined_any(P, H, eta, kp, kd, k, knut, tau1, tau2)
    return _root_stats(C, omega_0, with_orbit)


def evaluate(sc, designs, box=None, return_roots=False, return_decay=False, with_orbit=False,
             tilt=None):
    """Worst-case damping of each design over the box corners.

    ``designs``: a :class:`~derive.analysis.plant.types.Design`, a sequence of
    them, or an ``(S, 6)`` array in :data:`~derive.analysis.plant.types.DESIGN_COLUMNS`
    order (``[kp, kd, k, knut, tau1, tau2]``).
    Returns ``(worst_zeta (S,), stable (S,), violation (S,))``, then with
    ``return_decay`` the slowest decay rate ``min(-Re s)`` over the non-orbit
    poles of every corner (S,), and with ``return_roots`` the roots
    (per design, a list of the corners' root arrays). ``stable`` means every
    pole of every corner certified in the open left half-plane.
    ``worst_zeta`` excepts the orbit-rate pair (``|s| < 2 omega_0``) unless
    ``with_orbit`` (every pole counts: ``tune --objective pointing``).
    ``tilt``: ``(S, 2)`` rows ``(K_tp, K_td)`` of the wheel-tilt loop (beyond
    the paper), closed with the design on the generated ``charpoly_tilt``
    (``None``: no tilt loop, the loops as always).
    """
    P, H, _ = corners(sc) if box is None else box
    D = designs_of(designs)
    S, C = D.shape[0], P.shape[0]
    Pr = np.tile(P, (S, 1))
    Hr = np.tile(H, S)
    cols = {n: np.repeat(c, C) for n, c in design_columns(D).items()}
    net = cols["knut"] != 0
    if tilt is not None:
        tilt = np.repeat(np.atleast_2d(np.asarray(tilt, float)).reshape(S, 2), C, axis=0)
        net = np.ones(S * C, bool)                   # one group: the tilt loop's polynomial
    zeta = np.empty(S * C)
    ok = np.empty(S * C, bool)
    viol = np.empty(S * C)
    dec = np.empty(S * C)
    roots = [None] * (S * C)
    for mask in (net, ~net):
        if not mask.any():
            continue
        z, o, v, R, dc = _group_eval(Pr[mask], Hr[mask], sc.eta,
                                     *(cols[n][mask] for n in DESIGN_COLUMNS), sc.omega_0,
                                     with_orbit, None if tilt is None else tilt[mask])
        zeta[mask], ok[mask], viol[mask], dec[mask] = z, o, v, dc
        if return_roots:
            for i, r in zip(np.nonzero(mask)[0], R):
                roots[i] = r
    zeta = zeta.reshape(S, C).min(axis=1)
    ok = ok.reshape(S, C).all(axis=1)
    viol = viol.reshape(S, C).max(axis=1)
    out = (zeta, ok, viol)
    if return_decay:
        out += (dec.reshape(S, C).min(axis=1),)
    if return_roots:
        out += ([roots[i * C:(i + 1) * C] for i in range(S)],)
    return out


def exact31(sc, k):
    """Exact (31) at the nominal plant with the gain ``k`` (a symbol): the
    general model's (:func:`exact.pd_full`) when ``sc.general``."""
    if getattr(sc, "general", False):
        return exact.pd_full(sc.pf, sc.h, sc.eta, sc.kp, sc.kd, k, 0, 0)
    return exact.charpoly_pd(sc.p, sc.h, sc.eta, sc.kp, sc.kd, k)


def exact41(sc, knut):
    """Exact (41) (the combined law at ``k = 0``) at the nominal plant with the
    gain ``knut`` (a symbol): the general model's when ``sc.general``."""
    if getattr(sc, "general", False):
        return exact.charpoly_combined_full(sc.pf, sc.h, sc.eta, sc.kp, sc.kd, 0, knut,
                                            sc.tau1, sc.tau2)
    return exact.charpoly_nutation(sc.p, sc.h, sc.eta, sc.kp, sc.kd, knut, sc.tau1, sc.tau2)


def configured_designs(sc):
    """The configured designs every tuned one is compared with, ``[(name,
    Design)]``: (31) with the configured ``k``; (31) with ``k`` of the sign
    that damps nutation (when it differs); (41) with the configured network
    (``k = 0``)."""
    cl31 = exact31(sc, K)
    sign = closed_loop.damping_sign(cl31, K, modes.nutation_frequency(sc)).sign
    g = sc.design
    items = [(f"(31) PD + roll, k = {sc.k:g} (configured)", g.replace(knut=0.0))]
    if sign != 0 and sc.k != 0 and math.copysign(1.0, sc.k) != sign:
        items.append((f"(31) PD + roll, k = {sign * abs(sc.k):g} (damping sign)",
                      g.replace(k=sign * abs(sc.k), knut=0.0)))
    items.append((f"(41) network, knut = {sc.knut:g}, tau = {sc.tau1:.4g}/{sc.tau2:.4g} s, "
                  "k = 0", g.replace(k=0.0)))
    return items


#: Search variables of the wheel-tilt gains (log10 of ``|K_tp|``, ``|K_td|``).
TILT_VARIABLES = ("log10_abs_ktp", "log10_abs_ktd")
#: Every sign pair ``(sign K_tp, sign K_td)`` of the wheel-tilt loop.
TILT_SIGN_PAIRS = ((1, 1), (1, -1), (-1, 1), (-1, -1))
