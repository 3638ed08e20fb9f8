"""The wheel-tilt loop on a spacecraft (a design option beyond the paper):
exact stable ranges of the tilt gains, the sign of each that damps the
orbit-rate pair, and the two pairs' damping, from the emitted
``charpoly_tilt`` (``charpoly_tilt_full`` for a plant that needs the general
model), replayed in exact arithmetic (:mod:`derive.analysis.loops.exact`).
"""
from dataclasses import dataclass

import numpy as np
import sympy as sp

from derive.analysis.loops import exact
from derive.analysis.plant.types import Design, Plant
from derive.model import closed_loop, stability, tilt
from derive.model.symbols import ktd as KTD, ktp as KTP, s as S


@dataclass(frozen=True)
class TiltAnalysis:
    """What :func:`analyze_tilt` finds.

    Attributes
    ----------
    ktp, ktd : float
        The tilt gains analysed.
    ktp_stability : derive.model.stability.GainStability
        The exact stable set in ``K_tp`` at ``K_td = ktd``.
    ktd_stability : derive.model.stability.GainStability
        The exact stable set in ``K_td`` at ``K_tp = ktp``.
    stable : bool
        The exact verdict at ``(ktp, ktd)``.
    ktp_sign, ktd_sign : derive.model.closed_loop.DampingSign
        Which sign of each gain damps the orbit-rate pair, from
        ``d s / d gain`` at zero tilt gains (the other gain 0).
    poles : derive.model.tilt.TiltPoles
        The orbit-rate and nutation pairs at ``(ktp, ktd)``.
    """
    ktp: float
    ktd: float
    ktp_stability: stability.GainStability
    ktd_stability: stability.GainStability
    stable: bool
    ktp_sign: closed_loop.DampingSign
    ktd_sign: closed_loop.DampingSign
    poles: tilt.TiltPoles


def _function(plant):
    from generated import casadi_model as cm
    return (cm.charpoly_tilt_full, plant.pf) if plant.general else (cm.charpoly_tilt, plant.p)


def exact_charpoly(plant, design, ktp=KTP, ktd=KTD):
    """The tilt loop's characteristic polynomial in ``s`` with exact rational
    coefficients (a polynomial in whichever of ``ktp``, ``ktd`` is left a
    symbol), from the emitted ``charpoly_tilt(_full)``."""
    fn, p = _function(plant)
    d = Design.of(design)
    gens = [g for g in (ktp, ktd) if isinstance(g, sp.Symbol)]
    (c,) = exact.evaluate(fn, [list(p), plant.h, plant.eta, d.kp, d.kd, d.k, d.knut, d.tau1,
                               d.tau2, ktp, ktd], gens)
    n = len(c) - 1
    return sp.Add(*[ci * S**(n - i) for i, ci in enumerate(c)])


def coefficients(plant, design, ktp, ktd):
    """Double-precision coefficients (descending, 10) of the tilt loop."""
    fn, p = _function(plant)
    d = Design.of(design)
    return np.asarray(fn(p, plant.h, plant.eta, d.kp, d.kd, d.k, d.knut, d.tau1, d.tau2,
                         ktp, ktd), float).ravel()


def nutation_frequency(plant):
    """The open-loop nutation frequency of ``plant`` (the toolkit's one
    definition, :func:`derive.model.closed_loop.nutation_frequency`, on the
    tilt loop's polynomial at zero gains)."""
    zero = Design(0.0, 0.0, 0.0, 0.0, 1.0, 1.0)
    c = coefficients(plant, zero, 0.0, 0.0)
    return closed_loop.nutation_frequency(np.roots(c))


def analyze_tilt(plant: Plant, design, ktp: float, ktd: float) -> TiltAnalysis:
    """Exact stable ranges of ``K_tp`` (at ``K_td = ktd``) and of ``K_td`` (at
    ``K_tp = ktp``) for the combined law ``design`` plus the tilt loop on
    ``plant``, the exact verdict at ``(ktp, ktd)``, the sign of each gain
    that damps the orbit-rate pair and the pairs' damping there. Beyond the
    paper."""
    ex = tilt.exact_ranges(exact_charpoly(plant, design), ktp, ktd, plant.omega_0)
    pl = tilt.poles(coefficients(plant, design, ktp, ktd), plant.omega_0,
                    nutation_frequency(plant))
    return TiltAnalysis(float(ktp), float(ktd), ex.ktp_stability, ex.ktd_stability, ex.stable,
                        ex.ktp_sign, ex.ktd_sign, pl)


def choose(plant: Plant, design, nutation_loss=0.01, margin=2.0):
    """A tilt design for ``plant`` and ``design`` by
    :func:`derive.model.tilt.choose_gains` on the emitted polynomial."""
    return tilt.choose_gains(lambda a, b: coefficients(plant, design, a, b), plant.omega_0,
                             nutation_frequency(plant), nutation_loss, margin)
