"""The validity rules: the one table of what every input of the toolkit may be.

Each :class:`Rule` is a SymPy relation over the model's symbols (inertia (1),
orbit rate, wheel momentum and pivot (2), state and input of (3)-(6), the gains
of (25)-(27) and (37)-(38), the flight controller's sampling parameters and its
measurements), the error code a violation returns in C, the scopes it applies
to and a one-line description with the accepted range.

Everything else is derived from this table, so the three checks cannot drift:

* the C guards of every emitted function (:func:`guards`, printed by the
  C backend; the bounds appear in C as the named constants of
  :data:`CONSTANTS`, defined in ``bias_momentum.h``),
* the Python checks in front of the generated CasADi functions
  (:func:`check`, :func:`violations`),
* the checks of the spacecraft files and command-line options
  (:mod:`derive.analysis.plant.config` calls :func:`check`).

Rules are checked in table order; the first one broken is reported. Element
ranges come first, so that no compound rule can overflow while being
evaluated (``(Ix - I_MIN)(Iz - I_MIN)`` only runs on bounded ``Ix, Iz``).

The ranges are the documented physical range of the toolkit (any consistent
unit system: SI or in-lbf-s): inertia from a small CubeSat to a space station,
any orbit from a 10-minute one to a two-year one, angles within two turns.
Inside them no intermediate of the emitted functions overflows in double or in
float (``tests/test_validity.py`` evaluates every function at the corners of the
box in both precisions).
"""
import math
from dataclasses import dataclass
from typing import Tuple

import sympy as sp

from derive.errors import ErrorCode, InputError
from derive.model.symbols import (Ix, Iy, Iz, Ixy, Ixz, Iyz, gg, w0, h, eta, hdot, etadot, Tx, Ty, Tz, Tix, Tiy, Tiz, nu, psi, phi, theta, wx, wy, wz, kp, kd, k, knut, tau1, tau2, theta_ref, tau_d, dt, hdot_max, omega_pw, ktp, ktd, etadot_max)


@dataclass(frozen=True)
class Constant:
    """A bound of the table: its C name, value, unit and meaning."""
    name: str
    value: float
    unit: str
    doc: str

    @property
    def symbol(self):
        return sp.Symbol(self.name, positive=True)


#: The smallest principal moment of inertia (the value of ``BM_I_MIN``).
_I_MIN_VALUE = 1.0e-4


def _implied_det_min(n):
    """Half of ``BM_I_MIN^n``, the lower bound of the determinant of an
    ``n x n`` inertia (principal 2 x 2 block of (1), or the full tensor)
    whose principal moments are all at least ``BM_I_MIN`` (the determinant
    is their product); halved so that the determinant as computed in float
    or double still clears it (see :func:`implied_determinant`). Computed in
    decimal, so that the header prints a round literal."""
    from decimal import Decimal
    return float(Decimal(repr(_I_MIN_VALUE)) ** n / 2)


#: The bounds, in the order the header defines them.
CONSTANTS = (
    Constant("BM_COS_PHI_MIN", 1.0e-6, "-",
             "smallest |cos(phi)| the Euler-angle rates (7) accept"),
    Constant("BM_I_MIN", _I_MIN_VALUE, "inertia", "smallest principal moment of inertia"),
    Constant("BM_I_MAX", 1.0e8, "inertia", "largest Ix, Iy, Iz, |Ixz|"),
    Constant("BM_DET_MIN", _implied_det_min(2), "inertia^2",
             "smallest Ix Iz - Ixz^2 (BM_I_MIN^2, which the smallest-moment rule implies, "
             "halved for rounding)"),
    Constant("BM_DET_FULL_MIN", _implied_det_min(3), "inertia^3",
             "smallest determinant of the full inertia tensor (BM_I_MIN^3, which its "
             "smallest-moment rule implies, halved for rounding)"),
    Constant("BM_OMEGA0_MIN", 1.0e-7, "rad/s", "smallest orbit rate (period ~2 years)"),
    Constant("BM_OMEGA0_MAX", 1.0e-2, "rad/s", "largest orbit rate (period ~10 min)"),
    Constant("BM_H_MAX", 1.0e5, "momentum", "largest |h|, wheel momentum"),
    Constant("BM_ETA_MAX", 1.0, "rad", "largest |eta|, pivot angle"),
    Constant("BM_ANGLE_MAX", 4.0 * math.pi, "rad", "largest |psi|, |phi|, |theta| of a state"),
    Constant("BM_RATE_MAX", 10.0, "rad/s", "largest |wx|, |wy|, |wz|, |eta_dot|"),
    Constant("BM_TORQUE_MAX", 1.0e4, "torque", "largest |h_dot|, |Tx|, |Ty|, |Tz|"),
    Constant("BM_KP_MAX", 1.0e6, "torque/rad", "largest |KP|"),
    Constant("BM_KD_MAX", 1.0e8, "torque s/rad", "largest |KD|"),
    Constant("BM_K_MAX", 1.0e4, "-", "largest |k|, roll weight"),
    Constant("BM_KNUT_MAX", 1.0e10, "torque s/rad", "largest |K_nut|"),
    Constant("BM_KTP_MAX", 10.0, "1/s",
             "largest |K_tp|, wheel-tilt gain on roll (BM_RATE_MAX at 1 rad of roll)"),
    Constant("BM_KTD_MAX", 1.0e3, "-",
             "largest |K_td|, wheel-tilt gain on the roll rate (BM_RATE_MAX at 0.01 rad/s)"),
    Constant("BM_TAU_MIN", 1.0e-6, "s", "smallest nonzero time constant"),
    Constant("BM_TAU_MAX", 1.0e6, "s", "largest time constant"),
    Constant("BM_DT_MIN", 1.0e-4, "s", "shortest sample period"),
    Constant("BM_DT_MAX", 1.0e4, "s", "longest sample period"),
    Constant("BM_CTRL_PREWARP_MAX", 3.0, "rad",
             "largest omega_pw dt (95 % of the Nyquist limit pi)"),
    Constant("BM_ETADOT_MAX_MAX", 10.0, "rad/s", "largest etadot_max, pivot rate limit"),
    Constant("BM_CTRL_PREWARP_MIN", 1.0e-6, "rad",
             "smallest nonzero omega_pw dt (below it prewarping changes nothing)"),
    Constant("BM_MEAS_MAX", math.pi, "rad", "largest |theta|, |phi|, |theta_ref| measured"),
    Constant("BM_DURATION_MAX", 1.0e7, "s", "longest simulation of the design tools"),
    Constant("BM_CTRL_COEF_A_MAX", 4.0, "-",
             "largest |a_i| of the controller's sections (stable: 2 at most, beyond the paper)"),
    Constant("BM_CTRL_COEF_B_MAX", 1.0e15, "-",
             "largest |b_i| and |k| of the controller's sections (2e14 at most, beyond the "
             "paper)"),
    Constant("BM_CTRL_MEM_MAX", 1.0e37, "torque, rad/s",
             "largest |memory| of the controller's step (the filter memory, beyond the paper)"),
)
_C = {c.name: c for c in CONSTANTS}


def constant(name):
    """The :class:`Constant` called ``name`` (e.g. ``"BM_I_MAX"``)."""
    return _C[name]


#: Length of a simulation of the design tools (not an input of any emitted function).
duration = sp.Symbol("duration", real=True)


def _b(name):
    return _C[name].symbol


#: Scopes: ``model`` (p of the model functions), ``state`` (x, u of
#: dynamics), ``wheel`` (h, eta as scalar inputs), ``gains`` (the gains of the
#: characteristic polynomials), ``controller`` (bm_ctrl_params),
#: ``measurement`` (bm_ctrl_step's samples), ``design`` (what the design tools
#: require beyond the model: a bias momentum, the network's time constants),
#: ``simulation`` (the design tools' simulations), ``model_full`` (pf of the
#: general model: the full inertia tensor, the gravity-gradient scale),
#: ``environment`` (the inertially fixed torque and the orbit angle of
#: ``env_torque``, beyond the paper).
SCOPES = ("model", "state", "wheel", "gains", "controller", "measurement", "design",
          "simulation", "model_full", "environment")

#: The scopes the spacecraft files and command-line options are checked against.
DESIGN_SCOPES = ("model", "wheel", "gains", "design", "simulation")


@dataclass(frozen=True)
class Rule:
    """One validity rule.

    Attributes
    ----------
    name : str
        The inputs it constrains, as the user writes them (``"Ix"``, ``"knut, tau1"``).
    condition : sympy.Basic
        True when the inputs are valid (bounds as the symbols of :data:`CONSTANTS`).
    code : derive.errors.ErrorCode
        The C error code returned when it is false.
    doc : str
        The accepted range, one line.
    scopes : tuple of str
        Where it applies (:data:`SCOPES`).
    """
    name: str
    condition: sp.Basic
    code: ErrorCode
    doc: str
    scopes: Tuple[str, ...]

    @property
    def symbols(self):
        return self.condition.free_symbols - {c.symbol for c in CONSTANTS}

    def numeric(self):
        """The condition with the bounds' values substituted."""
        return self.condition.xreplace({c.symbol: sp.Float(c.value, 17) for c in CONSTANTS})


def _abs_le(x, bound):
    return sp.LessThan(sp.Abs(x), _b(bound))


def _in(x, lo, hi):
    return sp.And(sp.GreaterThan(x, _b(lo)), sp.LessThan(x, _b(hi)))


def _tau_ok(t):
    """``t = 0`` or ``BM_TAU_MIN <= t <= BM_TAU_MAX``."""
    return sp.And(sp.GreaterThan(t, 0), sp.LessThan(t, _b("BM_TAU_MAX")),
                  sp.Or(sp.Eq(t, 0), sp.GreaterThan(t, _b("BM_TAU_MIN"))))


def _smallest_moment_at_least(bound):
    """Smallest principal moment of the yaw-pitch block of (1) at least
    ``bound``: ``I - bound E`` positive semidefinite, i.e.
    ``(Ix - bound)(Iz - bound) >= Ixz^2`` (with ``Ix, Iz >= bound`` from their
    own rules). The largest is then at most ``Ix + Iz <= 2 BM_I_MAX``.

    It implies ``Ix Iz - Ixz^2 >= bound (Ix + Iz - bound) >= bound^2``, the
    determinant being the product of the two moments (beyond the paper: the
    bound ``BM_DET_MIN``, half of it, is what the emitted functions test on
    the determinant they divide by, :func:`implied_determinant`)."""
    return sp.GreaterThan((Ix - bound) * (Iz - bound) - Ixz**2, 0)


def _full_inertia():
    return sp.Matrix([[Ix, -Ixy, -Ixz], [-Ixy, Iy, -Iyz], [-Ixz, -Iyz, Iz]])


def _char_coefficients(M):
    """``(e1, e2, e3)`` of a symmetric 3 x 3 ``M``: ``det(l E - M) = l^3 - e1 l^2
    + e2 l - e3`` (trace, sum of the principal 2 x 2 minors, determinant). Its
    roots, the eigenvalues, are real, so ``M`` is positive semidefinite exactly
    when ``e1, e2, e3 >= 0`` (and definite when all are ``> 0``): at a negative
    ``l`` every term of the polynomial would be ``<= 0`` and the first ``< 0``.
    Written through the entries, not multiplied out: near a boundary (a flat
    body, whose principal moments nearly satisfy ``l_3 = l_1 + l_2``) the
    expanded polynomials lose every digit to cancellation."""
    e2 = sum(M[i, i] * M[j, j] - M[i, j] * M[j, i] for i, j in ((0, 1), (0, 2), (1, 2)))
    det = (M[0, 0] * (M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1])
           - M[0, 1] * (M[1, 0] * M[2, 2] - M[1, 2] * M[2, 0])
           + M[0, 2] * (M[1, 0] * M[2, 1] - M[1, 1] * M[2, 0]))
    return M.trace(), e2, det


def _psd(M, strict=False):
    rel = sp.StrictGreaterThan if strict else sp.GreaterThan
    return sp.And(*(rel(e, 0) for e in _char_coefficients(M)))


def full_tensor_rules():
    """The conditions on the full inertia tensor (general form of (1)),
    without eigenvalues: positive definite; the principal moments ``l_i``
    satisfy the triangle inequality, i.e. ``(tr I / 2) E - I`` (eigenvalues
    ``(l_j + l_k - l_i) / 2``) is positive semidefinite; the smallest
    principal moment at least ``BM_I_MIN``, i.e. ``I - BM_I_MIN E`` positive
    semidefinite. Returns ``(definite, triangle, smallest)`` (SymPy relations).

    The smallest-moment rule implies that the determinant, the product of
    the three moments, is at least ``BM_I_MIN^3`` (beyond the paper: the
    bound ``BM_DET_FULL_MIN``, half of it, is what the emitted functions
    test on the determinant they divide by, :func:`implied_determinant`)."""
    I = _full_inertia()
    E = sp.eye(3)
    e1, e2, e3 = _char_coefficients(I)
    m = _I_MIN
    # the coefficients e2, e3 of I - m E, written through those of I (so that
    # the bound enters each guard once and shares nothing with the outputs);
    # its e1 = tr I - 3 m >= 0 already follows from Ix, Iy, Iz >= m
    shifted = (e2 - m * (2 * e1 - 3 * m), e3 - m * (e2 - m * (e1 - m)))
    smallest = sp.And(*(sp.GreaterThan(c, 0) for c in shifted))
    return (_psd(I, strict=True), _psd(I.trace() / 2 * E - I), smallest)


_I_MIN = _b("BM_I_MIN")

#: The codes the rules return (members of :class:`derive.errors.ErrorCode`).
_RANGE, _INERTIA, _PARAM = (ErrorCode.BM_ERR_RANGE, ErrorCode.BM_ERR_INERTIA,
                             ErrorCode.BM_ERR_PARAM)

#: The table. Order matters: element ranges before the compound rules.
RULES = (
    Rule("Ix", _in(Ix, "BM_I_MIN", "BM_I_MAX"), _RANGE,
         "Ix in [1e-4, 1e8] (inertia units)", ("model", "model_full")),
    Rule("Iy", _in(Iy, "BM_I_MIN", "BM_I_MAX"), _RANGE,
         "Iy in [1e-4, 1e8] (inertia units)", ("model", "model_full")),
    Rule("Iz", _in(Iz, "BM_I_MIN", "BM_I_MAX"), _RANGE,
         "Iz in [1e-4, 1e8] (inertia units)", ("model", "model_full")),
    Rule("Ixz", _abs_le(Ixz, "BM_I_MAX"), _RANGE,
         "|Ixz| <= 1e8 (inertia units)", ("model", "model_full")),
    Rule("omega_0", _in(w0, "BM_OMEGA0_MIN", "BM_OMEGA0_MAX"), _RANGE,
         "omega_0 in [1e-7, 1e-2] rad/s", ("model", "model_full")),
    Rule("Ix, Iz, Ixz", sp.StrictGreaterThan(Ix * Iz - Ixz**2, 0), _INERTIA,
         "inertia (1) positive definite: Ix Iz - Ixz^2 > 0", ("model",)),
    Rule("Ix, Iy, Iz, Ixz",
         sp.And(sp.LessThan(Iy, Ix + Iz), sp.LessThan((Ix - Iz)**2 + 4 * Ixz**2, Iy**2)),
         _INERTIA,
         "the triangle inequality of the principal moments (every rigid body does)",
         ("model",)),
    Rule("Ix, Iz, Ixz", _smallest_moment_at_least(_I_MIN), _RANGE,
         "smallest principal moment of (1) >= 1e-4 (inertia units)", ("model",)),
    Rule("Ixy", _abs_le(Ixy, "BM_I_MAX"), _RANGE,
         "|Ixy| <= 1e8 (inertia units)", ("model_full",)),
    Rule("Iyz", _abs_le(Iyz, "BM_I_MAX"), _RANGE,
         "|Iyz| <= 1e8 (inertia units)", ("model_full",)),
    Rule("gg", sp.And(sp.GreaterThan(gg, 0), sp.LessThan(gg, 1)), _RANGE,
         "gg in [0, 1] (gravity-gradient scale: 0 the paper's model, 1 physical)",
         ("model_full",)),
    Rule("Ix, Iy, Iz, Ixy, Ixz, Iyz", full_tensor_rules()[0], _INERTIA,
         "full inertia tensor positive definite (trace, principal 2x2 minors, "
         "determinant > 0)", ("model_full",)),
    Rule("Ix, Iy, Iz, Ixy, Ixz, Iyz", full_tensor_rules()[1], _INERTIA,
         "the triangle inequality of the principal moments of the full tensor: "
         "(tr I / 2) E - I positive semidefinite", ("model_full",)),
    Rule("Ix, Iy, Iz, Ixy, Ixz, Iyz", full_tensor_rules()[2], _RANGE,
         "smallest principal moment of the full tensor >= 1e-4 (inertia units): "
         "I - 1e-4 E positive semidefinite", ("model_full",)),
    Rule("h", _abs_le(h, "BM_H_MAX"), _RANGE, "|h| <= 1e5 (momentum units)",
         ("wheel", "state")),
    Rule("eta", _abs_le(eta, "BM_ETA_MAX"), _RANGE, "|eta| <= 1 rad",
         ("wheel", "state")),
    Rule("psi", _abs_le(psi, "BM_ANGLE_MAX"), _RANGE, "|psi| <= 4 pi rad",
         ("state",)),
    Rule("phi", _abs_le(phi, "BM_ANGLE_MAX"), _RANGE, "|phi| <= 4 pi rad",
         ("state",)),
    Rule("theta", _abs_le(theta, "BM_ANGLE_MAX"), _RANGE, "|theta| <= 4 pi rad",
         ("state",)),
    Rule("wx", _abs_le(wx, "BM_RATE_MAX"), _RANGE, "|wx| <= 10 rad/s", ("state",)),
    Rule("wy", _abs_le(wy, "BM_RATE_MAX"), _RANGE, "|wy| <= 10 rad/s", ("state",)),
    Rule("wz", _abs_le(wz, "BM_RATE_MAX"), _RANGE, "|wz| <= 10 rad/s", ("state",)),
    Rule("h_dot", _abs_le(hdot, "BM_TORQUE_MAX"), _RANGE,
         "|h_dot| <= 1e4 (torque units)", ("state",)),
    Rule("eta_dot", _abs_le(etadot, "BM_RATE_MAX"), _RANGE, "|eta_dot| <= 10 rad/s",
         ("state",)),
    Rule("Tx", _abs_le(Tx, "BM_TORQUE_MAX"), _RANGE, "|Tx| <= 1e4 (torque units)",
         ("state",)),
    Rule("Ty", _abs_le(Ty, "BM_TORQUE_MAX"), _RANGE, "|Ty| <= 1e4 (torque units)",
         ("state",)),
    Rule("Tz", _abs_le(Tz, "BM_TORQUE_MAX"), _RANGE, "|Tz| <= 1e4 (torque units)",
         ("state",)),
    Rule("Tix", _abs_le(Tix, "BM_TORQUE_MAX"), _RANGE,
         "|Tix| <= 1e4 (torque units, inertially fixed torque)", ("environment",)),
    Rule("Tiy", _abs_le(Tiy, "BM_TORQUE_MAX"), _RANGE,
         "|Tiy| <= 1e4 (torque units, inertially fixed torque)", ("environment",)),
    Rule("Tiz", _abs_le(Tiz, "BM_TORQUE_MAX"), _RANGE,
         "|Tiz| <= 1e4 (torque units, inertially fixed torque)", ("environment",)),
    Rule("nu", _abs_le(nu, "BM_ANGLE_MAX"), _RANGE,
         "|nu| <= 4 pi rad (orbit angle omega_0 t, reduced by the caller)", ("environment",)),
    Rule("kp", _abs_le(kp, "BM_KP_MAX"), _RANGE, "|kp| <= 1e6 (torque/rad)",
         ("gains", "controller")),
    Rule("kd", _abs_le(kd, "BM_KD_MAX"), _RANGE, "|kd| <= 1e8 (torque s/rad)",
         ("gains", "controller")),
    Rule("k", _abs_le(k, "BM_K_MAX"), _RANGE, "|k| <= 1e4", ("gains", "controller")),
    Rule("knut", _abs_le(knut, "BM_KNUT_MAX"), _RANGE,
         "|knut| <= 1e10 (torque s/rad)", ("gains", "controller")),
    Rule("tau1", _tau_ok(tau1), _RANGE, "tau1 = 0 or in [1e-6, 1e6] s",
         ("gains", "controller")),
    Rule("tau2", _tau_ok(tau2), _RANGE, "tau2 = 0 or in [1e-6, 1e6] s",
         ("gains", "controller")),
    Rule("ktp", _abs_le(ktp, "BM_KTP_MAX"), _RANGE,
         "|ktp| <= 10 (1/s; wheel-tilt gain on roll)", ("gains",)),
    Rule("ktd", _abs_le(ktd, "BM_KTD_MAX"), _RANGE,
         "|ktd| <= 1e3 (wheel-tilt gain on the roll rate)", ("gains",)),
    Rule("knut, tau1, tau2",
         sp.Or(sp.Eq(knut, 0), sp.And(sp.StrictGreaterThan(tau1, 0),
                                      sp.StrictGreaterThan(tau2, 0))),
         _PARAM,
         "a nutation network (knut != 0) needs tau1 > 0 and tau2 > 0 (else it never "
         "settles)", ("controller", "design")),
    Rule("tau_d", _tau_ok(tau_d), _PARAM, "tau_d = 0 or in [1e-6, 1e6] s",
         ("controller",)),
    Rule("kd, tau_d", sp.Or(sp.Eq(kd, 0), sp.StrictGreaterThan(tau_d, 0)), _PARAM,
         "a derivative term (kd != 0) needs its filter tau_d > 0 in the sampled law (else "
         "it never settles)", ("controller",)),
    Rule("dt", _in(dt, "BM_DT_MIN", "BM_DT_MAX"), _PARAM, "dt in [1e-4, 1e4] s",
         ("controller",)),
    Rule("hdot_max", sp.And(sp.StrictGreaterThan(hdot_max, 0),
                            sp.LessThan(hdot_max, _b("BM_TORQUE_MAX"))), _PARAM,
         "hdot_max in (0, 1e4] (torque units)", ("controller",)),
    Rule("omega_pw, dt", sp.And(sp.GreaterThan(omega_pw, 0),
                                sp.StrictLessThan(omega_pw * dt, _b("BM_CTRL_PREWARP_MAX")),
                                sp.Or(sp.Eq(omega_pw, 0),
                                      sp.GreaterThan(omega_pw * dt, _b("BM_CTRL_PREWARP_MIN")))),
         _PARAM, "omega_pw = 0 or 1e-6 <= omega_pw dt < 3 (prewarp below Nyquist; a "
         "smaller nonzero omega_pw, a denormal one, would make tan(omega_pw dt / 2) "
         "underflow)", ("controller",)),
    Rule("ktp", _abs_le(ktp, "BM_KTP_MAX"), _PARAM,
         "|ktp| <= 10 (1/s, wheel-tilt gain on roll)", ("controller",)),
    Rule("ktd", _abs_le(ktd, "BM_KTD_MAX"), _PARAM,
         "|ktd| <= 1e3 (wheel-tilt gain on roll rate)", ("controller",)),
    Rule("etadot_max", sp.And(sp.GreaterThan(etadot_max, 0),
                              sp.LessThan(etadot_max, _b("BM_ETADOT_MAX_MAX"))), _PARAM,
         "etadot_max in [0, 10] rad/s (pivot rate limit)", ("controller",)),
    Rule("ktp, ktd, etadot_max",
         sp.Or(sp.And(sp.Eq(ktp, 0), sp.Eq(ktd, 0)), sp.StrictGreaterThan(etadot_max, 0)),
         _PARAM, "a tilt loop (ktp or ktd != 0) needs etadot_max > 0", ("controller",)),
    Rule("ktd, tau_d", sp.Or(sp.Eq(ktd, 0), sp.StrictGreaterThan(tau_d, 0)), _PARAM,
         "a tilt rate term (ktd != 0) needs the derivative filter tau_d > 0 in the sampled "
         "law (else it never settles)", ("controller",)),
    Rule("theta", _abs_le(theta, "BM_MEAS_MAX"), _RANGE,
         "|theta| <= pi rad (measured pitch)", ("measurement",)),
    Rule("phi", _abs_le(phi, "BM_MEAS_MAX"), _RANGE, "|phi| <= pi rad (measured roll)",
         ("measurement",)),
    Rule("theta_ref", _abs_le(theta_ref, "BM_MEAS_MAX"), _RANGE,
         "|theta_ref| <= pi rad (pitch reference)", ("measurement",)),
    Rule("h", sp.Ne(h, 0), _RANGE,
         "h != 0 (a bias momentum; negative: the wheel spins the other way)", ("design",)),
    Rule("tau1", sp.StrictGreaterThan(tau1, 0), _PARAM,
         "tau1 > 0 (the design tools analyse the network (41) even at knut = 0)", ("design",)),
    Rule("tau2", sp.StrictGreaterThan(tau2, 0), _PARAM,
         "tau2 > 0 (the design tools analyse the network (41) even at knut = 0)", ("design",)),
    Rule("duration", sp.And(sp.StrictGreaterThan(duration, 0),
                            sp.LessThan(duration, _b("BM_DURATION_MAX"))), _PARAM,
         "duration in (0, 1e7] s (a simulation of at most ~4 months)", ("simulation",)),
)

def implied_determinant(scope):
    """The determinant of the inertia of ``scope`` and the lower bound its
    smallest-principal-moment rule implies (beyond the paper).

    ``"model"``: ``Ix Iz - Ixz^2`` of (1), at least ``BM_I_MIN^2``;
    ``"model_full"``: the full tensor's determinant, at least ``BM_I_MIN^3``
    (the docstrings of :func:`_smallest_moment_at_least` and
    :func:`full_tensor_rules`). The named bound is half of that, so that
    the determinant as the C code computes it clears it whenever the rules
    as the C code computes them hold: at ``Ix = Iz = BM_I_MIN`` the rounded
    product may fall an ulp short of ``BM_I_MIN^2``; further in, the rule's
    own margin ``BM_I_MIN (Ix + Iz - 2 BM_I_MIN)`` exceeds the rounding
    errors, and where the products are so large that it does not, their
    difference is a multiple of an ulp far above the bound unless it is 0,
    which the positive-definite rule rejects. A guard with this bound thus
    rejects nothing the table accepts; its code is the implying rule's.
    ``tests/test_determinant_guard.py`` checks it at the corners, on the
    rule's boundary and on random draws, in float and double, with one
    exception in float: a full tensor float cannot resolve (smallest over
    largest moment below about 1e-5), whose expanded determinant float
    computes as at most 0 or far below the bound. The unguarded code then
    divided by zero (``BM_ERR_OVERFLOW``) or returned outputs of a
    determinant off by orders of magnitude; the guard refuses it.

    Returns
    -------
    determinant : sympy.Expr
        Expanded polynomial in the inertia symbols.
    bound : sympy.Symbol
        The named constant (``BM_DET_MIN`` or ``BM_DET_FULL_MIN``).
    rule : Rule
        The smallest-principal-moment rule of ``scope`` that implies it.
    """
    if scope == "model":
        det, name, smallest = Ix * Iz - Ixz**2, "BM_DET_MIN", _smallest_moment_at_least(_I_MIN)
    elif scope == "model_full":
        det, name, smallest = _full_inertia().det(), "BM_DET_FULL_MIN", full_tensor_rules()[2]
    else:
        raise ValueError(f"no inertia determinant in scope {scope!r}")
    rule = next(r for r in RULES if scope in r.scopes and r.condition == smallest)
    return sp.expand(det), _b(name), rule


#: Symbol of each name a user writes (config fields, controller fields).
SYMBOLS = {"Ix": Ix, "Iy": Iy, "Iz": Iz, "Ixz": Ixz, "Ixy": Ixy, "Iyz": Iyz, "gg": gg, "omega_0": w0, "h": h, "eta": eta,
           "psi": psi, "phi": phi, "theta": theta, "wx": wx, "wy": wy, "wz": wz,
           "h_dot": hdot, "eta_dot": etadot, "Tx": Tx, "Ty": Ty, "Tz": Tz,
           "Tix": Tix, "Tiy": Tiy, "Tiz": Tiz, "nu": nu, "kp": kp, "kd": kd, "k": k, "knut": knut, "tau1": tau1, "tau2": tau2,
           "tau_d": tau_d, "dt": dt, "hdot_max": hdot_max, "omega_pw": omega_pw,
           "theta_ref": theta_ref, "duration": duration, "ktp": ktp, "ktd": ktd,
           "etadot_max": etadot_max}
_NAME = {v: n for n, v in SYMBOLS.items()}


def rules(*scopes):
    """The rules of the given scopes, in table order."""
    return tuple(r for r in RULES if set(r.scopes) & set(scopes))


_COMPILED = {}


def _compiled(rule):
    if rule not in _COMPILED:
        syms = sorted(rule.symbols, key=lambda s_: s_.name)
        _COMPILED[rule] = (syms, sp.lambdify(syms, rule.numeric(), "math"))
    return _COMPILED[rule]


def violations(values, scopes):
    """The rules of ``scopes`` that ``values`` (``{name: number}``) break, in
    table order. Rules on names absent from ``values`` are skipped; a
    non-finite value breaks every rule it enters."""
    out = []
    for r in rules(*scopes):
        syms, fn = _compiled(r)
        names = [_NAME[s_] for s_ in syms]
        if any(n not in values for n in names):
            continue
        args = [float(values[n]) for n in names]
        if not all(math.isfinite(a) for a in args):
            out.append(r)
            continue
        try:
            ok = bool(fn(*args))
        except (OverflowError, ValueError):
            ok = False
        if not ok:
            out.append(r)
    return out


def _finite(name, v):
    if isinstance(v, bool):
        raise InputError(f"{name} must be a number, got {v!r}")
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a real number, got {v!r}") from None
    if not math.isfinite(f):
        raise InputError(f"{name} must be finite, got {f!r}")
    return f


def message(rule, values):
    """One line naming the inputs of ``rule``, their values and the rule."""
    got = ", ".join(f"{n.strip()} = {float(values[n.strip()])!r}"
                    for n in rule.name.split(",") if n.strip() in values)
    return f"{got}: must satisfy {rule.doc}"


def check(values, scopes, where=""):
    """Raise :class:`~derive.errors.InputError` for the first rule of
    ``scopes`` that ``values`` break (the message names the inputs, their
    values and the accepted range); return the values as floats."""
    vals = {n: _finite(n, v) for n, v in values.items()}
    bad = violations(vals, scopes)
    if bad:
        pre = f"{where}: " if where else ""
        raise InputError(pre + message(bad[0], vals))
    return vals


#: The scopes of each emitted model function's inputs (C and CasADi alike).
FUNCTION_SCOPES = {
    "dynamics": ("model", "state"),
    "linear_model": ("model", "wheel"),
    "transfer_polynomials": ("model", "wheel"),
    "charpoly_pd": ("model", "wheel", "gains"),
    "charpoly_nutation": ("model", "wheel", "gains"),
    "charpoly_combined": ("model", "wheel", "gains"),
    "dynamics_full": ("model_full", "state"),
    "linear_model_full": ("model_full", "wheel"),
    "charpoly_combined_full": ("model_full", "wheel", "gains"),
    "disturbance_polynomials": ("model", "wheel", "gains"),
    "disturbance_polynomials_full": ("model_full", "wheel", "gains"),
    "linear_model_tilt": ("model", "wheel"),
    "linear_model_tilt_full": ("model_full", "wheel"),
    "charpoly_tilt": ("model", "wheel", "gains"),
    "charpoly_tilt_full": ("model_full", "wheel", "gains"),
    "env_torque": ("state", "environment"),
}


def call_values(function, args):
    """``{name: value}`` of a call of the generated CasADi ``function``
    (a ``casadi.Function`` of :mod:`generated.casadi_model`) with ``args``:
    vector inputs ``p``, ``x``, ``u`` split into their elements."""
    from derive.model.symbols import P_NAMES, PF_NAMES, U_NAMES, X_NAMES
    vec = {"p": P_NAMES, "pf": PF_NAMES, "x": X_NAMES, "u": U_NAMES}
    out = {}
    for i, a in enumerate(args):
        name = function.name_in(i)
        if name in vec:
            elems = [float(v) for v in _flat(a)]
            if len(elems) != len(vec[name]):
                raise InputError(f"{function.name()}: {name} needs {len(vec[name])} values, "
                                 f"got {len(elems)}")
            out.update(zip(vec[name], elems))
        else:
            out[name] = a
    return out


def _flat(a):
    try:
        import numpy as np
        return np.asarray(a, dtype=float).ravel().tolist()
    except (TypeError, ValueError):
        raise InputError(f"not a vector of numbers: {a!r}") from None


def call_code(function, args):
    """The error code the C twin of ``function`` returns for ``args``:
    the name of an :class:`~derive.errors.ErrorCode` (``"BM_OK"``,
    ``"BM_ERR_NONFINITE"``) or of the code of the first rule broken
    (the singularity guard of ``dynamics`` is not part of the table)."""
    vals = call_values(function, args)
    for v in vals.values():
        try:
            f = float(v)
        except (TypeError, ValueError):
            return ErrorCode.BM_ERR_NONFINITE.name
        if not math.isfinite(f):
            return ErrorCode.BM_ERR_NONFINITE.name
    bad = violations(vals, FUNCTION_SCOPES[function.name()])
    return (bad[0].code if bad else ErrorCode.BM_OK).name


def check_call(function, *args):
    """Check a call of the generated CasADi ``function`` against the rules
    its C twin applies (:data:`FUNCTION_SCOPES`); raise
    :class:`~derive.errors.InputError` naming the input, else return
    ``function(*args)``."""
    vals = call_values(function, args)
    check(vals, FUNCTION_SCOPES[function.name()], where=function.name())
    return function(*args)


def guards(input_symbols, scopes, code=None):
    """The rules of ``scopes`` whose symbols are all among ``input_symbols``,
    as ``(condition, code, doc)`` for the code generator (bounds as the named
    constants of :data:`CONSTANTS`, codes as :class:`~derive.errors.ErrorCode`
    members); ``code`` replaces every rule's own code (the flight controller
    reports every bad parameter as ``ErrorCode.BM_ERR_PARAM``)."""
    have = set(input_symbols)
    return tuple((r.condition, code or r.code, r.doc) for r in rules(*scopes)
                 if r.symbols <= have)


def table_rows():
    """``(inputs, accepted range, C error code, scopes)`` per rule, for the
    documentation."""
    return [(r.name, r.doc, r.code.name, ", ".join(r.scopes)) for r in RULES]
