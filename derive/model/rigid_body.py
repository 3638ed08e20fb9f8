"""The spacecraft model: inertia (1), the wheel on a pivot, angular momentum (2).

Also the checks that a numeric parameter set is physical (used by every
numeric entry point of the toolkit).
"""
import math

import sympy as sp

from derive.model import kinematics, validity
from derive.model.symbols import Ix, Iy, Iz, Ixy, Ixz, Iyz, Q, gg, w0


def inertia_matrix():
    """Body inertia matrix with the yaw-pitch product of inertia, eq. (1).

    ``I = [[Ix, 0, -Ixz], [0, Iy, 0], [-Ixz, 0, Iz]]`` (x yaw, y roll, z pitch).
    """
    return sp.Matrix([[Ix, 0, -Ixz], [0, Iy, 0], [-Ixz, 0, Iz]])


def inertia_full():
    """Inertia tensor with all three products of inertia, the general form of (1).

    ``I = [[Ix, -Ixy, -Ixz], [-Ixy, Iy, -Iyz], [-Ixz, -Iyz, Iz]]``: the standard
    sign, of which the paper's I13 = -Ixz is the special case ``Ixy = Iyz = 0``.
    """
    return sp.Matrix([[Ix, -Ixy, -Ixz], [-Ixy, Iy, -Iyz], [-Ixz, -Iyz, Iz]])


def local_vertical(q=Q):
    """The local vertical in body axes, ``r = C_bo (1, 0, 0)``.

    The orbit frame of (7) turns at ``+omega_0`` about its z (pitch, orbit
    normal) axis; its x (yaw) axis is the local vertical (zenith with y along
    the velocity, or equally nadir with y against it: (7) fixes only the
    rotation about z). The gravity-gradient torque is even in ``r``, so its
    sign does not enter.
    """
    return kinematics.C_bo(q) * sp.Matrix([1, 0, 0])


def gravity_gradient(q=Q, inertia=None):
    """Gravity-gradient torque of a circular orbit, exact in attitude, scaled
    by ``gg``: ``gg 3 omega_0^2 r x (I r)`` (body axes), ``r`` the
    :func:`local_vertical`, ``I`` the :func:`inertia_full` tensor (general (1)).

    At zero attitude it is ``gg 3 omega_0^2 (0, Ixz, -Ixy)``: a constant roll
    torque (three times the secular term of (9), same sign) and, with
    ``Ixy``, a constant pitch torque. It enters (3) beside ``(Tx, Ty, Tz)``.
    """
    I = inertia_full() if inertia is None else inertia
    r = local_vertical(q)
    return gg * 3 * w0**2 * r.cross(I * r)


def wheel_axis(eta):
    """Unit vector of the wheel momentum in body axes, turned by the pivot
    angle ``eta`` about the roll (y) axis: ``(sin eta, 0, cos eta)`` (Sec. II).

    Enters (2) and, through h_dot and eta_dot, (4)-(6)."""
    return sp.Matrix([sp.sin(eta), 0, sp.cos(eta)])


def wheel_momentum(h, eta):
    """Wheel angular momentum in body axes, ``h (sin eta, 0, cos eta)`` (2)."""
    return h * wheel_axis(eta)


def angular_momentum(w, h, eta, general=False):
    """Total angular momentum ``H = I w + h_w`` in body axes, eq. (2): with the
    inertia (1), or with the full tensor (:func:`inertia_full`) when ``general``."""
    I = inertia_full() if general else inertia_matrix()
    return I * sp.Matrix(w) + wheel_momentum(h, eta)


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
