"""The spacecraft model: inertia (1), the wheel on a pivot, angular momentum (2).

Also the checks that a numeric parameter set is physical (used by every
numeric entry point of the toolkit).
"""
import math

import sympy as sp

from .symbols import Ix, Iy, Iz, Ixz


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
# Numeric validation
# --------------------------------------------------------------------------

def _finite(name, value):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v!r}")
    return v


def check_finite(**values):
    """Return the values as floats; raise ValueError naming the first one
    that is NaN, infinite or not a number.

    Used before any number enters (1)-(41)."""
    return {name: _finite(name, v) for name, v in values.items()}


def principal_moments(ix, iy, iz, ixz):
    """Principal moments of inertia (1), ascending (yaw-pitch block closed form)."""
    m = 0.5 * (ix + iz)
    r = math.hypot(0.5 * (ix - iz), ixz)
    return tuple(sorted((iy, m - r, m + r)))


def validate_parameters(ix, iy, iz, ixz, omega_0, rel_tol=1e-9):
    """Check that ``p = [Ix, Iy, Iz, Ixz, omega_0]`` describes a rigid body.

    Raises ValueError naming the bad input when a value is NaN/Inf, when the
    inertia (1) is not positive definite, or when its principal moments break
    the triangle inequality (no mass distribution has them). Returns the
    values as floats.
    """
    v = check_finite(Ix=ix, Iy=iy, Iz=iz, Ixz=ixz, omega_0=omega_0)
    ix, iy, iz, ixz = v["Ix"], v["Iy"], v["Iz"], v["Ixz"]
    for name in ("Ix", "Iy", "Iz"):
        if v[name] <= 0.0:
            raise ValueError(f"inertia not positive definite: {name} = {v[name]!r} must be > 0")
    if ix * iz - ixz * ixz <= 0.0:
        raise ValueError(
            f"inertia not positive definite: Ix*Iz - Ixz^2 = {ix * iz - ixz * ixz!r} "
            f"(Ix = {ix!r}, Iz = {iz!r}, Ixz = {ixz!r})")
    a, b, c = principal_moments(ix, iy, iz, ixz)
    if c > (a + b) * (1.0 + rel_tol):
        raise ValueError(
            "inertia not physical: principal moments "
            f"({a:.6g}, {b:.6g}, {c:.6g}) break the triangle inequality "
            f"({c:.6g} > {a:.6g} + {b:.6g}); check Ix, Iy, Iz, Ixz")
    return (ix, iy, iz, ixz, v["omega_0"])
