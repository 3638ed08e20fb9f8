"""Closed-loop characteristic polynomials from the generated CasADi functions,
in double precision and batched (``Function.map``).

Every function takes scalars or equal-length 1-D arrays (broadcast) and
returns coefficients in descending powers of s, one row per case:

* :func:`pd` -- (31), ``Gamma + (KP + KD s)(Delta + k B)`` (any ``eta``);
* :func:`nutation` -- (41) (any ``eta``);
* :func:`combined` -- both laws at once, ``h_dot = (KP + KD s)(theta + k phi) +
  G_nut(s) phi`` (the generated ``charpoly_combined``);
* :func:`tilt` -- the combined law plus the wheel-tilt loop (beyond the
  paper; the generated ``charpoly_tilt``);
* the ``_full`` forms (:func:`pd_full`, :func:`nutation_full`,
  :func:`open_loop_full`, ...) on the general model, what the figures draw.

The parameter vector ``p = [Ix, Iy, Iz, Ixz, omega_0]`` is a 5-vector or an
``(N, 5)`` array; the general model's ``pf`` has 8 columns.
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


def _batch(f, p, *args, width=5):
    """Evaluate CasADi ``f(p, *args)`` over broadcast arguments; rows = cases
    (``p`` of ``width`` 5, the paper's ``p``, or 8, the general model's ``pf``)."""
    P = np.atleast_2d(np.asarray(p, dtype=float))
    if P.shape[-1] != width:
        what = ("[Ix, Iy, Iz, Ixz, omega_0]" if width == 5 else
                "[Ix, Iy, Iz, Ixy, Ixz, Iyz, omega_0, gg]")
        raise ValueError(f"p must have {width} entries {what}, got shape {P.shape}")
    arrs = [np.atleast_1d(np.asarray(a, dtype=float)) for a in args]
    n = max([P.shape[0]] + [a.size for a in arrs])
    for a, name in zip([P[:, 0]] + arrs, ["p"] + [f.name_in(i + 1) for i in range(len(arrs))]):
        if a.size not in (1, n):
            raise ValueError(f"{name}: length {a.size} does not broadcast to {n}")
    F = _fn(f, n)
    out = F(P.T, *[a.reshape(1, -1) for a in arrs])
    return np.asarray(out, dtype=float).T.reshape(n, -1)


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
    (37)-(38), ``h_dot = (KP + KD s)(theta + k phi) + G_nut(s) phi``, from the
    generated ``charpoly_combined`` (any ``eta``)."""
    return _batch(cm.charpoly_combined, p, h, eta, kp, kd, k, knut, tau1, tau2)


def combined_full(pf, h, eta, kp, kd, k, knut, tau1, tau2):
    """The combined law's characteristic polynomial (degree 8) on the general
    model about the orbit frame, from the generated ``charpoly_combined_full``
    (``pf = [Ix, Iy, Iz, Ixy, Ixz, Iyz, omega_0, gg]`` per row); equals
    :func:`combined` at ``Ixy = Iyz = gg = 0``."""
    return _batch(cm.charpoly_combined_full, pf, h, eta, kp, kd, k, knut, tau1, tau2, width=8)


def pd_full(pf, h, eta, kp, kd, k):
    """(31) (degree 6) on the general model: :func:`combined_full` at
    ``K_nut = 0``, ``tau1 = tau2 = 0`` (network denominator 1)."""
    c = combined_full(pf, h, eta, kp, kd, k, 0.0, 0.0, 0.0)
    if np.any(c[:, :2] != 0):
        raise ArithmeticError("charpoly_combined_full at tau1 = tau2 = 0 is not of degree 6 "
                              "(generated functions changed?)")
    return c[:, 2:]


def nutation_full(pf, h, eta, kp, kd, knut, tau1, tau2):
    """(41) (degree 8) on the general model: :func:`combined_full` at
    ``k = 0`` (the network alone on the roll error)."""
    return combined_full(pf, h, eta, kp, kd, 0.0, knut, tau1, tau2)


def open_loop_full(pf, h, eta=0.0):
    """The general model's ``det P(s)`` (degree 6): its open-loop poles about
    the orbit frame, :func:`pd_full` at zero gains."""
    return pd_full(pf, h, eta, 0.0, 0.0, 0.0)


def is_full(p):
    """True when the plant rows ``p`` are the general model's ``pf`` (8 columns)."""
    return np.shape(np.atleast_2d(np.asarray(p, dtype=float)))[-1] == 8


def combined_any(p, h, eta, kp, kd, k, knut, tau1, tau2):
    """:func:`combined_full` for rows ``pf`` (8 columns), else :func:`combined`."""
    f = combined_full if is_full(p) else combined
    return f(p, h, eta, kp, kd, k, knut, tau1, tau2)


def pd_any(p, h, eta, kp, kd, k):
    """:func:`pd_full` for rows ``pf`` (8 columns), else :func:`pd`."""
    return (pd_full if is_full(p) else pd)(p, h, eta, kp, kd, k)


def tilt(p, h, eta, kp, kd, k, knut, tau1, tau2, ktp, ktd):
    """Characteristic polynomial (degree 9) of the combined law plus the
    wheel-tilt loop ``eta_dot = K_tp phi + K_td phi'`` (a design option
    beyond the paper), the tilt deviation a state, from the generated
    ``charpoly_tilt`` (10 coefficients)."""
    return _batch(cm.charpoly_tilt, p, h, eta, kp, kd, k, knut, tau1, tau2, ktp, ktd)


def tilt_full(pf, h, eta, kp, kd, k, knut, tau1, tau2, ktp, ktd):
    """:func:`tilt` on the general model (``charpoly_tilt_full``, rows ``pf``)."""
    return _batch(cm.charpoly_tilt_full, pf, h, eta, kp, kd, k, knut, tau1, tau2, ktp, ktd,
                  width=8)


def tilt_any(p, h, eta, kp, kd, k, knut, tau1, tau2, ktp, ktd):
    """:func:`tilt_full` for rows ``pf`` (8 columns), else :func:`tilt`."""
    f = tilt_full if is_full(p) else tilt
    return f(p, h, eta, kp, kd, k, knut, tau1, tau2, ktp, ktd)


def transfer(p, h):
    """``Delta (5), A (5), B (4), Gamma (7)`` of (19), (22) at ``eta = 0``."""
    out = cm.transfer_polynomials(np.asarray(p, dtype=float), float(h))
    return tuple(np.asarray(o, dtype=float).ravel() for o in out)


def linear_model(p, h, eta=0.0):
    """``A (6x6), B (6x5), c (6)`` of the linear model (8)-(10)."""
    A, B, c = cm.linear_model(np.asarray(p, dtype=float), float(h), float(eta))
    return np.asarray(A), np.asarray(B), np.asarray(c).ravel()


def linear_model_full(pf, h, eta=0.0):
    """``A (6x6), B (6x5), c (6)`` of the general model's linear model about
    the orbit frame (``generated.casadi_model.linear_model_full``, ``pf = [Ix,
    Iy, Iz, Ixy, Ixz, Iyz, omega_0, gg]``)."""
    A, B, c = cm.linear_model_full(np.asarray(pf, dtype=float), float(h), float(eta))
    return np.asarray(A), np.asarray(B), np.asarray(c).ravel()


def plant_model(sc):
    """The linear model (8)-(10) of the spacecraft ``sc`` about the orbit
    frame: the general model's (:func:`linear_model_full`) when ``sc.general``
    (gravity gradient, products ``Ixy``, ``Iyz``), else the paper's."""
    if getattr(sc, "general", False):
        return linear_model_full(sc.pf, sc.h, sc.eta)
    return linear_model(sc.p, sc.h, sc.eta)


# --------------------------------------------------------------------------
# Poles
# --------------------------------------------------------------------------

def damping(roots):
    """Damping ratio ``-Re(s)/|s|`` (NaN at ``s = 0``)."""
    r = np.asarray(roots)
    mag = np.abs(r)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(mag > 0, -r.real / np.where(mag > 0, mag, 1.0), np.nan)


# --------------------------------------------------------------------------
# The combined law as a linear map of the gains (fast evaluation for tune)
# --------------------------------------------------------------------------

class CombinedBasis:
    """The characteristic polynomials of (31) and of the combined law, for a
    fixed set of plants (e.g. the corners of an uncertainty box), as linear
    maps of a feature vector of the gains.

    The loop is rank one (a single input ``h_dot``), so its determinant is
    affine in the feedback row ``[C_theta(s), C_phi(s)]``:

    * (31): ``CL31 = G + (KP + KD s) N_theta + k (KP + KD s) N_phi``, i.e.
      ``G + KP A_p + KD A_d + k KP B_p + k KD B_d`` with ``G = det P(s)`` and
      ``A_p, A_d, B_p, B_d`` the gain-free pieces (``Gamma``, ``Delta``,
      ``B`` of (19), (22) at ``eta = 0``);
    * (41) and the combined law: ``CL = (1 + tau1 s)(1 + tau2 s) CL31(k) +
      K_nut s N_phi`` (the left side of (41) at ``k = 0``).

    The pieces are taken once from the generated CasADi function
    ``charpoly_combined`` at ``tau1 = tau2 = 0`` (where its network
    denominator is 1; differences of evaluations at
    reference gains ``kp_ref, kd_ref, knut_ref``, chosen of the size of the
    gains searched so that the differences lose no digits); after that a
    whole population of designs at every plant is one matrix product. The
    construction is checked against :func:`combined` and :func:`pd` at
    reference designs (ArithmeticError when they disagree).

    Parameters
    ----------
    p : array (C, 5) or (C, 8)
        Plants ``[Ix, Iy, Iz, Ixz, omega_0]``, or the general model's ``pf =
        [Ix, Iy, Iz, Ixy, Ixz, Iyz, omega_0, gg]`` (then the pieces come from
        ``charpoly_combined_full``).
    h : array (C,)
        Wheel momentum per plant.
    eta : float
        Pivot angle (rad).
    kp_ref, kd_ref, knut_ref : float
        Non-zero reference gains (scales only: the result does not depend
        on them beyond rounding).
    """

    def __init__(self, p, h, eta, kp_ref=1.0, kd_ref=1.0, knut_ref=1.0):
        P = np.atleast_2d(np.asarray(p, float))
        H = np.broadcast_to(np.asarray(h, float), (P.shape[0],))
        for name, v in (("kp_ref", kp_ref), ("kd_ref", kd_ref), ("knut_ref", knut_ref)):
            if not (np.isfinite(v) and v != 0):
                raise ValueError(f"{name} must be finite and non-zero, got {v!r}")
        self.refs = (float(kp_ref), float(kd_ref), float(knut_ref))
        self.plants = P.shape[0]
        def cl(kp, kd, k, knut):
            # the combined law at tau1 = tau2 = 0: den = 1, degree 6 in the 9 slots
            c = combined_any(P, H, eta, kp, kd, k, knut, 0.0, 0.0)
            if np.any(c[:, :2] != 0):
                raise ArithmeticError("charpoly_combined at tau1 = tau2 = 0 is not of degree 6 "
                                      "(generated functions changed?)")
            return c[:, 2:]
        G = cl(0.0, 0.0, 0.0, 0.0)
        p0 = cl(kp_ref, 0.0, 0.0, 0.0)
        d0 = cl(0.0, kd_ref, 0.0, 0.0)
        pieces = [G, p0 - G, d0 - G, cl(kp_ref, 0.0, 1.0, 0.0) - p0,
                  cl(0.0, kd_ref, 1.0, 0.0) - d0]
        net = np.concatenate([np.zeros((self.plants, 2)), cl(0.0, 0.0, 0.0, knut_ref) - G],
                             axis=1)
        n31 = G.shape[1]                             # 7 coefficients (degree 6)
        self.W31 = np.stack(pieces, axis=2)          # (C, 7, 5)
        W = np.zeros((self.plants, n31 + 2, 16))     # (C, 9, 16)
        for j, piece in enumerate(pieces):
            for i in range(3):                       # times s^(2 - i) of the denominator
                W[:, i:i + n31, 3 * j + i] = piece
        W[:, :, 15] = net
        self.W = W
        # (features, plants x coefficients) matrices of the products below
        self._M = {True: np.ascontiguousarray(W.transpose(2, 0, 1).reshape(16, -1)),
                   False: np.ascontiguousarray(self.W31.transpose(2, 0, 1).reshape(5, -1))}
        self._check(P, H, eta)

    def _features31(self, D):
        kp_r, kd_r, _ = self.refs
        a, b, k = D[:, 0] / kp_r, D[:, 1] / kd_r, D[:, 2]
        return np.stack([np.ones_like(a), a, b, k * a, k * b], axis=1)

    def features(self, designs, network=True):
        """Feature rows of designs ``[kp, kd, k, knut, tau1, tau2]`` (N, 6):
        (N, 16) for the combined law, (N, 5) for (31) (``network=False``)."""
        D = np.atleast_2d(np.asarray(designs, float))
        f31 = self._features31(D)
        if not network:
            return f31
        den = network_denominator(D[:, 4], D[:, 5])              # (N, 3)
        F = np.empty((D.shape[0], 16))
        F[:, :15] = (f31[:, :, None] * den[:, None, :]).reshape(D.shape[0], 15)
        F[:, 15] = D[:, 3] / self.refs[2]
        return F

    def coefficients(self, designs, network=True):
        """Coefficients ``(N, C, 9)`` of the combined law (``(N, C, 7)`` of
        (31) with ``network=False``) of every design at every plant."""
        F = self.features(designs, network)
        m = (self.W if network else self.W31).shape[1]
        return (F @ self._M[network]).reshape(F.shape[0], self.plants, m)

    def _check(self, P, H, eta):
        kp_r, kd_r, kn_r = self.refs
        D = np.array([[kp_r, kd_r, 0.7, 1.3 * kn_r, 3.0, 5.0],
                      [2.0 * kp_r, 0.5 * kd_r, -1.9, -0.6 * kn_r, 0.4, 11.0]])
        for net in (True, False):
            got = self.coefficients(D, net)
            for i, d in enumerate(D):
                ref = (combined_any(P, H, eta, *d) if net else pd_any(P, H, eta, *d[:3]))
                scale = np.abs(ref).max(axis=1, keepdims=True)
                if not np.all(np.abs(got[i] - ref) <= 1e-9 * scale):
                    raise ArithmeticError("the combined law is not affine in its feedback row "
                                          "as CombinedBasis assumes (generated functions changed?)")
