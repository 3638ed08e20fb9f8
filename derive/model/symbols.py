"""Every symbol of the derivation, and the orders of the vectors p, x, u, z.

Defined once here; every other stage imports from this module.

Conventions (fixed, see the README):

* body axes: x = yaw, y = roll, z = pitch (the paper's choice, Sec. II);
* ``p = [Ix, Iy, Iz, Ixz, omega_0]``  -- inertia (1) and orbit rate;
* ``x = [psi, phi, theta, wx, wy, wz, h, eta]`` -- yaw, roll, pitch [rad],
  body rates [rad/s], wheel momentum, pivot angle [rad];
* ``u = [h_dot, eta_dot, Tx, Ty, Tz]`` -- wheel torque, pivot rate, external torque;
* linear state ``z = [psi, phi, theta, psi', phi', theta']``.
"""
import sympy as sp

t = sp.Symbol("t", real=True)
s = sp.Symbol("s")

# Mass properties and orbit (p)
Ix, Iy, Iz = sp.symbols("I_x I_y I_z", real=True)
Ixz = sp.Symbol("I_xz", real=True)
w0 = sp.Symbol("omega_0", real=True)

# Wheel on a pivot
h, eta = sp.symbols("h eta", real=True)
hdot, etadot = sp.symbols("hdot etadot", real=True)

# External torques
Tx, Ty, Tz = sp.symbols("T_x T_y T_z", real=True)

# The environment's inertially fixed torque (beyond the paper): its components
# in the orbit frame at t = 0, and the orbit angle nu = omega_0 t the orbit
# frame has turned through since then
Tix, Tiy, Tiz = sp.symbols("T_ix T_iy T_iz", real=True)
nu = sp.Symbol("nu", real=True)

# Attitude angles, their rates and accelerations (plain symbols)
psi, phi, theta = sp.symbols("psi phi theta", real=True)
dpsi, dphi, dtheta = sp.symbols("psi_d phi_d theta_d", real=True)
ddpsi, ddphi, ddtheta = sp.symbols("psi_dd phi_dd theta_dd", real=True)

# Body angular velocity
wx, wy, wz = sp.symbols("omega_x omega_y omega_z", real=True)

# Paper's abbreviations p1..p4 (eqs. 8-10)
p1, p2, p3, p4 = sp.symbols("p_1 p_2 p_3 p_4", real=True)

# Control law gains (25)-(27), (32), (37)-(38)
kp, kd, k = sp.symbols("K_P K_D k", real=True)
knut, tau1, tau2 = sp.symbols("K_nut tau_1 tau_2", real=True)
theta_ref = sp.Symbol("theta_ref", real=True)

# The wheel-tilt loop (a design option beyond the paper): the pivot rate
# eta_dot = K_tp phi + K_td phi' commanded from roll, and its rate limit
ktp, ktd = sp.symbols("K_tp K_td", real=True)
etadot_max = sp.Symbol("etadot_max", real=True)

# Sampled flight law (derive.emit.controller): derivative filter, sample period,
# wheel torque limit, network prewarp frequency
tau_d = sp.Symbol("tau_d", real=True)
dt = sp.Symbol("dt", real=True)
hdot_max = sp.Symbol("hdot_max", real=True)
omega_pw = sp.Symbol("omega_pw", real=True)

#: Parameter vector p (order fixed).
P = (Ix, Iy, Iz, Ixz, w0)
#: State vector x (order fixed).
X = (psi, phi, theta, wx, wy, wz, h, eta)
#: Input vector u (order fixed).
U = (hdot, etadot, Tx, Ty, Tz)
#: Generalised coordinates q and their rates, accelerations.
Q = (psi, phi, theta)
QD = (dpsi, dphi, dtheta)
QDD = (ddpsi, ddphi, ddtheta)
#: Linear state z = [q, q'] (order fixed).
Z = Q + QD

#: Names used in emitted code, in the order of P, X, U.
P_NAMES = ("Ix", "Iy", "Iz", "Ixz", "omega_0")
X_NAMES = ("psi", "phi", "theta", "wx", "wy", "wz", "h", "eta")
U_NAMES = ("h_dot", "eta_dot", "Tx", "Ty", "Tz")
Z_NAMES = ("psi", "phi", "theta", "psi_dot", "phi_dot", "theta_dot")

#: The linear state with the tilt deviation (the wheel-tilt loop, beyond the
#: paper): ``z_t = [psi, phi, theta, psi', phi', theta', delta_eta]``,
#: ``delta_eta`` the pivot angle's deviation from the reference ``eta``.
ZT_NAMES = Z_NAMES + ("delta_eta",)

#: Units of the elements of p, x, u, z, in the same orders. The toolkit works
#: in any consistent units: "torque" is in-lbf or N m, so an inertia
#: ("torque s^2") is in-lbf-s^2 or kg m^2 and a momentum ("torque s") in-lbf-s
#: or N m s. The body rates wx, wy, wz are inertial (not relative to the orbit
#: frame); a wheel momentum h is the rotor's spin momentum relative to the body.
P_UNITS = ("torque s^2", "torque s^2", "torque s^2", "torque s^2", "rad/s")
X_UNITS = ("rad", "rad", "rad", "rad/s", "rad/s", "rad/s", "torque s", "rad")
U_UNITS = ("torque", "rad/s", "torque", "torque", "torque")
Z_UNITS = ("rad", "rad", "rad", "rad/s", "rad/s", "rad/s")
ZT_UNITS = Z_UNITS + ("rad",)

# --------------------------------------------------------------------------
# The general model: all products of inertia, gravity gradient
# --------------------------------------------------------------------------
#: The other two products of inertia, in ``I = [[Ix, -Ixy, -Ixz], [-Ixy, Iy,
#: -Iyz], [-Ixz, -Iyz, Iz]]`` (the sign convention of (1), I13 = -Ixz).
Ixy, Iyz = sp.symbols("I_xy I_yz", real=True)
#: Scale of the gravity-gradient torque: 0 gives the paper's model, 1 the physical one.
gg = sp.Symbol("g_g", real=True)

#: Parameter vector pf of the general model (order fixed).
PF = (Ix, Iy, Iz, Ixy, Ixz, Iyz, w0, gg)
PF_NAMES = ("Ix", "Iy", "Iz", "Ixy", "Ixz", "Iyz", "omega_0", "gg")
PF_UNITS = ("torque s^2", "torque s^2", "torque s^2", "torque s^2", "torque s^2",
            "torque s^2", "rad/s", "-")

#: The substitution that turns the general model into the paper's, exactly.
PAPER_CASE = {Ixy: 0, Iyz: 0, gg: 0}
