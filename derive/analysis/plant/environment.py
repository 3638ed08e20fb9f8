"""The environmental torques on the spacecraft (beyond the paper): the one
owner of the body-frame torque ``T_body(t, attitude)``.

The paper's model (3)-(6) takes the external torque ``(Tx, Ty, Tz)`` as the
inputs ``u[2:5]`` of ``dynamics`` (``dynamics_full``); its linear model
(8)-(10) and closed loops (31), (41) assume it zero. The ``[environment]``
table of a spacecraft file (:mod:`derive.analysis.plant.config`) gives two kinds:

* ``torque`` -- a constant body torque ``T`` (body axes x = yaw, y = roll,
  z = pitch);
* ``inertial_torque`` -- a torque fixed in inertial space (solar radiation
  pressure, the sun fixed over an orbit), its components ``T_i`` in the orbit
  frame at ``t = 0``. The orbit frame turns at ``omega_0`` about the orbit
  normal (its z axis: at rest in it the body rate is ``C_bo (0, 0,
  omega_0)``), so in the orbit frame the torque is ``R_z(omega_0 t) T_i``
  (the passive rotation, the one of the kinematics behind (7)), and in the
  body

      T_body(t, q) = T + C_bo(q) R_z(omega_0 t) T_i,
      C_bo(q) = R_x(psi) R_y(phi) R_z(theta).

  Its orbit-normal component is constant in the orbit frame; its in-plane
  part turns once per orbit, ``Re(P e^{i omega_0 t})`` with the phasor
  ``P = (T_ix - i T_iy, T_iy + i T_ix, 0)`` (:func:`orbit_phasor`).

The gravity-gradient torque is not here: it is part of ``dynamics_full``
(its scale ``gg`` of ``pf``). The torque is one CasADi expression
(:func:`torque_function`), embedded in the simulations' integrators
(:mod:`derive.analysis.sim.simulate`) and evaluated numerically by
:func:`body_torque`.
"""
import functools

import casadi as ca
import numpy as np

from derive.errors import InputError

#: The environment vector of :func:`torque_function`: the constant body
#: torque, the inertially fixed torque (orbit frame at ``t = 0``), the orbit rate.
ENV_NAMES = ("Tx", "Ty", "Tz", "Tix", "Tiy", "Tiz", "omega_0")


def _rx(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, s), ca.horzcat(0, -s, c))


def _ry(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, 0, -s), ca.horzcat(0, 1, 0), ca.horzcat(s, 0, c))


def _rz(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, s, 0), ca.horzcat(-s, c, 0), ca.horzcat(0, 0, 1))


def body_torque_expr(t, q, env):
    """``T_body(t, q) = T + C_bo(q) R_z(omega_0 t) T_i`` as a CasADi expression.

    Parameters
    ----------
    t : casadi SX/MX scalar
        Time since the orbit frame held the inertial torque's given
        components (s).
    q : casadi (3,)
        Attitude ``(psi, phi, theta)`` relative to the orbit frame (rad).
    env : casadi (7,)
        :data:`ENV_NAMES`.
    """
    T, Ti, w0 = env[0:3], env[3:6], env[6]
    cbo = ca.mtimes(ca.mtimes(_rx(q[0]), _ry(q[1])), _rz(q[2]))
    return T + ca.mtimes(cbo, ca.mtimes(_rz(w0 * t), Ti))


@functools.lru_cache(maxsize=1)
def torque_function():
    """CasADi ``env_torque(t, q (3), env (7)) -> T_body (3)`` of
    :func:`body_torque_expr`."""
    t = ca.SX.sym("t")
    q = ca.SX.sym("q", 3)
    env = ca.SX.sym("env", len(ENV_NAMES))
    return ca.Function("env_torque", [t, q, env], [body_torque_expr(t, q, env)],
                       ["t", "q", "env"], ["T_body"])


def env_vector(plant):
    """The :data:`ENV_NAMES` vector of a plant (:class:`~derive.analysis.plant.types.Plant`
    or anything with ``torque``, ``inertial_torque``, ``omega_0``)."""
    v = np.array([*plant.torque, *plant.inertial_torque, plant.omega_0], float)
    if v.size != len(ENV_NAMES) or not np.all(np.isfinite(v)):
        raise InputError(f"environment: torque and inertial_torque must be 3 finite numbers "
                         f"each, got {plant.torque!r}, {plant.inertial_torque!r}")
    return v


def body_torque(plant, t, attitude):
    """``T_body(t, attitude)`` (3,) of ``plant``'s environment, torque units.

    Parameters
    ----------
    plant : Plant
    t : float
        Seconds since ``t = 0`` of ``inertial_torque``.
    attitude : 3 floats
        ``(psi, phi, theta)`` relative to the orbit frame (rad).
    """
    q = np.asarray(attitude, float).ravel()
    if q.size != 3 or not np.all(np.isfinite(q)) or not np.isfinite(t):
        raise InputError(f"body_torque needs a finite time and 3 finite angles, got t = {t!r}, "
                         f"attitude = {attitude!r}")
    return np.asarray(torque_function()(float(t), q, env_vector(plant))).ravel()


def configured(plant):
    """True when the plant has a nonzero body or inertially fixed torque."""
    return bool(np.any(np.asarray(plant.torque, float) != 0)
                or np.any(np.asarray(plant.inertial_torque, float) != 0))


def orbit_phasor(plant):
    """The phasor ``P`` (3,) complex of the orbit-periodic part of the
    inertially fixed torque in the orbit frame: ``R_z(omega_0 t) T_i =
    Re(P e^{i omega_0 t}) + (0, 0, T_iz)``, ``P = (T_ix - i T_iy,
    T_iy + i T_ix, 0)``."""
    tx, ty, _ = (float(v) for v in plant.inertial_torque)
    return np.array([tx - 1j * ty, ty + 1j * tx, 0.0], complex)



def constant_body_part(plant):
    """The constant part of the torque near the orbit frame: the body torque
    plus the orbit-normal component of the inertially fixed torque (body
    axes at zero attitude)."""
    return np.asarray(plant.torque, float) + np.array([0.0, 0.0, plant.orbit_normal_torque])
