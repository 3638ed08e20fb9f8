"""Closed-loop responses to the external torques, numerically, from the
generated ``disturbance_polynomials`` (or ``disturbance_polynomials_full``
for a general plant): the transfer functions from ``Tx, Ty, Tz`` to ``psi,
phi, theta`` of the combined law (25)-(27) + (37)-(38) on the linear model
(8)-(10), beyond the paper (:mod:`derive.model.disturbance` derives them).

``disturbance_response(plant, design)`` returns a
:class:`DisturbanceResponse`: the denominator and numerators, the DC gains
(the steady-state angle per unit constant torque), the complex frequency
response, and the gains at the orbit rate ``omega_0`` (where a torque fixed
in inertial space acts: it turns once per orbit in the orbit frame) and at
the open-loop nutation frequency (:func:`derive.analysis.loops.modes.nutation_frequency`,
the one definition of :func:`derive.model.closed_loop.nutation_frequency`).
"""
from dataclasses import dataclass

import numpy as np

from derive.analysis.loops import modes
from derive.analysis.plant.types import Design
from derive.errors import InputError, NumericalError
from derive.model import validity
from generated import casadi_model as cm

#: Rows (angles) and columns (torques) of the 3 x 3 gains.
OUTPUTS = ("psi", "phi", "theta")
INPUTS = ("Tx", "Ty", "Tz")


@dataclass(frozen=True)
class DisturbanceResponse:
    """``angle_i(s) / T_j(s) = num[i, j](s) / den(s)`` of one plant and design.

    Attributes
    ----------
    den : (9,) ndarray
        Closed-loop characteristic polynomial, descending powers of ``s``
        (equal to ``charpoly_combined``).
    num : (3, 3, 9) ndarray
        ``num[i, j]``: numerator from torque ``j`` (:data:`INPUTS`) to angle
        ``i`` (:data:`OUTPUTS`), descending powers, padded with leading zeros.
    omega_0 : float
        The orbit rate (rad/s).
    omega_nut : float
        The open-loop nutation frequency (rad/s).
    """
    den: np.ndarray
    num: np.ndarray
    omega_0: float
    omega_nut: float

    def dc_gain(self):
        """``|num(0) / den(0)|`` (3 x 3, rad per torque unit; rows psi, phi,
        theta, columns Tx, Ty, Tz): the steady-state angle per unit constant
        torque where the loop is asymptotically stable; ``inf`` where
        ``den(0) = 0`` and the numerator is not (a pole at ``s = 0``), ``nan``
        nowhere (``0`` where both vanish: that input does not reach that angle)."""
        d0, n0 = self.den[-1], self.num[:, :, -1]
        if d0 != 0:
            return np.abs(n0 / d0)
        return np.where(n0 == 0, 0.0, np.inf)

    def at(self, omega):
        """The complex frequency response ``num(j omega) / den(j omega)``,
        (3, 3) for a scalar ``omega`` (rad/s), ``(n, 3, 3)`` for ``n`` of them.

        Raises
        ------
        NumericalError
            When ``den(j omega) = 0`` (a closed-loop pole on the imaginary
            axis at ``omega``)."""
        w = np.asarray(omega, dtype=float)
        s = 1j * np.atleast_1d(w)
        d = np.polyval(self.den, s)
        if np.any(d == 0):
            bad = np.atleast_1d(w)[d == 0][0]
            raise NumericalError(f"disturbance response: omega = {bad:g} rad/s is a "
                                 "closed-loop pole (s = j omega)")
        n = np.stack([np.polyval(c, s) for c in self.num.reshape(9, -1)], axis=-1)
        g = (n / d[:, None]).reshape(-1, 3, 3)
        return g[0] if w.ndim == 0 else g

    frequency_response = at

    def gain(self, omega):
        """``|at(omega)|``: the amplitude of each angle per unit amplitude of a
        sinusoidal torque of frequency ``omega`` (steady state of a stable loop)."""
        return np.abs(self.at(omega))

    def gain_at_omega_0(self):
        """:meth:`gain` at the orbit rate (3 x 3)."""
        return self.gain(self.omega_0)

    def gain_at_nutation(self):
        """:meth:`gain` at the open-loop nutation frequency (3 x 3)."""
        return self.gain(self.omega_nut)


def polynomials(plant, design):
    """``(den (9,), num (3, 3, 9))`` of ``plant`` under ``design``, from the
    generated ``disturbance_polynomials_full`` when the plant is general
    (:attr:`derive.analysis.plant.types.Plant.general`), else
    ``disturbance_polynomials``; inputs checked by the C's rules
    (:func:`derive.model.validity.check_call`, raising
    :class:`~derive.errors.InputError`).

    Raises
    ------
    NumericalError
        When a coefficient is not finite.
    """
    dz = Design.of(design)
    gains = [dz.kp, dz.kd, dz.k, dz.knut, dz.tau1, dz.tau2]
    if plant.general:
        fn, p = cm.disturbance_polynomials_full, [float(v) for v in plant.pf]
    else:
        fn, p = cm.disturbance_polynomials, [float(v) for v in plant.p]
    den, num = validity.check_call(fn, p, float(plant.h), float(plant.eta), *gains)
    den = np.asarray(den, dtype=float).ravel()
    num = np.asarray(num, dtype=float).reshape(3, 3, -1)
    if not (np.all(np.isfinite(den)) and np.all(np.isfinite(num))):
        raise NumericalError(f"{fn.name()}: non-finite coefficients for plant "
                             f"{plant.name or p} and design {dz.as_dict()}")
    return den, num


def disturbance_response(plant, design=None):
    """The closed-loop torque responses of ``plant`` (a
    :class:`~derive.analysis.plant.types.Plant`, or a
    :class:`~derive.analysis.plant.config.Spacecraft`, whose plant is taken, and
    whose design when ``design`` is not given) under ``design`` (a
    :class:`~derive.analysis.plant.types.Design` or its mapping): a
    :class:`DisturbanceResponse` (beyond the paper)."""
    if hasattr(plant, "plant"):
        design = plant.design if design is None else design
        plant = plant.plant
    if design is None:
        raise InputError("disturbance_response: give a design for a plant")
    den, num = polynomials(plant, design)
    return DisturbanceResponse(den, num, float(plant.omega_0),
                               float(modes.nutation_frequency(plant)))
