"""The spacecraft model: inertia (1), the wheel on a pivot, angular momentum (2).

Also the checks that a numeric parameter set is physical (used by every
numeric entry point of the toolkit).
"""
import math

import sympy as sp

from derive.model import validity
from derive.model.symbols import Ix, Iy, Iz, Ixz


def inertia_matrix():
    """Body inertia matrix with the yaw-pitch product of inertia, eq. (1).

    ``I = [[Ix, 0, -Ixz], [0, Iy, 0], [-Ixz, 0, Iz]]`` (x yaw, y roll, z pitch).
    """
    return sp.Matrix([[Ix, 0, -Ixz], [0, Iy, 0], [-Ixz, 0, Iz]])


def wheel_axis(eta):
    """Unit vector of the wheel momentum in body axes, turned by the pivot
    angle ``eta`` about the roll (y) axis: ``(sin eta, 0, cos eta)`` (Sec. II).

    Enters (2) and, through h_dot and eta_dot, (4)-(6)."""
    return sp.Matrix([sp.sin(eta), 0, sp.cos(eta)])


def wheel_momentum(h, eta):
    """Wheel angular momentum in body axes, ``h (sin eta, 0, cos eta)`` (2)."""
    return h * wheel_axis(eta)


def angular_momentum(w, h, eta):
    """Total angular momentum ``H = I w + h_w`` in body axes, eq. (2)."""
    return inertia_matrix() * sp.Matrix(w) + wheel_momentum(h, eta)


# --------------------------------------------------------------------------
# Numeric validation (the rules themselves are the table of derive.model.validity)
# --------------------------------------------------------------------------

def check_finite(**values):
    """Return the values as floats; raise :class:`~derive.errors.InputError`
    naming the first one that is NaN, infinite or not a number.

    Used before any number enters (1)-(41)."""
    return {name: validity._finite(name, v) for name, v in values.items()}


def principal_moments(ix, iy, iz, ixz):
    """Principal moments of inertia (1), ascending (yaw-pitch block closed form)."""
    m = 0.5 * (ix + iz)
    r = math.hypot(0.5 * (ix - iz), ixz)
    return tuple(sorted((iy, m - r, m + r)))


def validate_parameters(ix, iy, iz, ixz, omega_0):
    """Check that ``p = [Ix, Iy, Iz, Ixz, omega_0]`` describes a rigid body in
    the documented range: the ``model`` rules of :mod:`derive.model.validity` (each
    value in its range, the inertia (1) positive definite, its principal
    moments satisfying the triangle inequality and at least ``BM_I_MIN``), the
    same rules the C guards apply.

    Raises :class:`~derive.errors.InputError` (a ValueError) naming the bad
    input and the accepted range. Returns the values as floats.
    """
    v = validity.check(dict(Ix=ix, Iy=iy, Iz=iz, Ixz=ixz, omega_0=omega_0), ("model",))
    return (v["Ix"], v["Iy"], v["Iz"], v["Ixz"], v["omega_0"])
