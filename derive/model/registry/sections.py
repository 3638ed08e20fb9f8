"""The transfer sections of the paper's laws, each defined once (the
registry's bundled laws are built from them):

* the error of (25) with the pitch reference of (32),
  ``e = theta - theta_ref + k phi`` (:func:`error`);
* the PD law (27) with the derivative filter ``tau_d`` of the flight code,
  ``C_pd(s) = KP + KD s / (1 + tau_d s)`` (:func:`pd_section`); the ideal PD
  of the paper, ``KP + KD s``, is its ``tau_d = 0`` limit (:func:`pd_law`);
* the nutation control network (37) on roll (38),
  ``G_nut(s) = K_nut s / ((1 + tau1 s)(1 + tau2 s))`` (:func:`network_section`);
* the wheel-tilt law (beyond the paper), ``eta_dot = (K_tp + K_td s / (1 +
  tau_d s)) phi`` (:func:`tilt_section`).
"""
import sympy as sp

from derive.model.symbols import (k, kd, knut, kp, ktd, ktp, phi, s, tau1, tau2, tau_d, theta,
                                  theta_ref)


def error():
    """The error of (25) with the pitch reference of (32),
    ``e = theta - theta_ref + k phi``."""
    return theta - theta_ref + k * phi


def pd_section(filtered=True):
    """The PD law (27) as a rational section ``(num, den)`` in ``s``.

    Parameters
    ----------
    filtered : bool
        With the flight code's first-order derivative filter ``tau_d``:
        ``KP + KD s / (1 + tau_d s) = ((KP tau_d + KD) s + KP) / (tau_d s + 1)``
        (the ideal derivative of (27) has no sampled form). ``False`` gives the
        paper's ideal ``KP + KD s`` of (27) (``tau_d = 0``, denominator 1).
    """
    num, den = sp.expand((kp * tau_d + kd) * s + kp), tau_d * s + 1
    if not filtered:
        return num.subs(tau_d, 0), den.subs(tau_d, 0)
    return num, den


def pd_law():
    """The ideal PD compensator (27), ``G_c(s) = KP + KD s``
    (:func:`pd_section` at ``tau_d = 0``)."""
    num, den = pd_section(filtered=False)
    return num / den


def network_section():
    """The nutation control network (37) on roll (38), ``(num, den)`` of
    ``K_nut s / ((1 + tau1 s)(1 + tau2 s))``."""
    return knut * s, (1 + tau1 * s) * (1 + tau2 * s)


def tilt_section(filtered=True):
    """The wheel-tilt law, a design option beyond the paper, as a rational
    section ``(num, den)`` in ``s``: the pivot rate commanded from roll,
    ``eta_dot = (K_tp + K_td s / (1 + tau_d s)) phi`` (the wheel's spin
    momentum ``h`` tilted at ``eta_dot`` gives the yaw torque ``h eta_dot``
    of (4)). ``filtered``: with the flight code's derivative filter
    ``tau_d`` (the same filter as :func:`pd_section`); ``False`` gives the
    ideal ``K_tp + K_td s``. Zero gains switch the loop off (the combined law alone).
    """
    num, den = sp.expand((ktp * tau_d + ktd) * s + ktp), tau_d * s + 1
    if not filtered:
        return num.subs(tau_d, 0), den.subs(tau_d, 0)
    return num, den
