"""The environment's torque on the body (beyond the paper): a constant body
torque ``T`` and a torque fixed in inertial space (solar radiation pressure),
its components ``T_i`` in the orbit frame at ``t = 0``. The orbit frame has
turned through ``nu = omega_0 t`` about its z axis since then, so in the
body

    T_body = T + C_bo(q) R_z(nu) T_i,    C_bo(q) = R_x(psi) R_y(phi) R_z(theta),

the frame rotations of :mod:`derive.model.kinematics` (those behind (7)).
The gravity-gradient torque is not here: it is part of the general
dynamics (``dynamics_full``)."""
import sympy as sp

from derive.model.kinematics import C_bo, R_z
from derive.model.symbols import Q, Tix, Tiy, Tiz, Tx, Ty, Tz, nu


def body_torque(q=Q, orbit_angle=nu, T=(Tx, Ty, Tz), Ti=(Tix, Tiy, Tiz)):
    """``T_body`` (3x1) of the module docstring at attitude ``q``."""
    return sp.Matrix(T) + C_bo(q) * R_z(orbit_angle) * sp.Matrix(Ti)
