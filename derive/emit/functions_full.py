"""The emitted functions of the general model: full inertia tensor
(the general form of (1)) and the gravity-gradient torque, with
``pf = [Ix, Iy, Iz, Ixy, Ixz, Iyz, omega_0, gg]``.

``dynamics_full``, ``linear_model_full`` and ``charpoly_combined_full`` are
the general (3)-(6), (8)-(10) and the combined law's characteristic
polynomial ((25)-(27) with (37)-(38)); at ``Ixy = Iyz = gg = 0`` they equal
``dynamics``, ``linear_model`` and ``charpoly_combined`` of
:mod:`derive.emit.functions` (the report shows it symbolically, the tests
numerically). Their guards are the ``model_full`` rules of
:mod:`derive.model.validity`.
"""
from derive.codegen.spec import Arg, FunctionSpec, Out
from derive.emit.functions import (_inputs, _scalar, determinant_guards, disturbance_outputs,
                                   singularity_guard, table_guards)
from derive.model import torque, validity
from derive.model.symbols import (PF, PF_NAMES, U, U_NAMES, X, X_NAMES, Tix, Tiy, Tiz, Tx, Ty,
                                  Tz, eta, h, k, kd, knut, kp, nu, tau1, tau2)


def pf_arg():
    """The parameter vector ``pf`` of the general model (``BM_NPF`` elements)."""
    return Arg("pf", PF, "parameters [Ix, Iy, Iz, Ixy, Ixz, Iyz, omega_0, gg]: inertia "
               "tensor [[Ix, -Ixy, -Ixz], [-Ixy, Iy, -Iyz], [-Ixz, -Iyz, Iz]] of the whole "
               "spacecraft, rotor included [torque s^2], orbit rate [rad/s], and the scale "
               "of the gravity-gradient torque 3 omega_0^2 r x (I r) (0: the paper's model, "
               "1: physical) [-]", size_macro="BM_NPF", element_names=PF_NAMES)


def _dynamics_full(d, pf):
    x_arg = Arg("x", X, "state [psi, phi, theta, wx, wy, wz, h, eta], as for dynamics",
                size_macro="BM_NX", element_names=X_NAMES)
    u_arg = Arg("u", U, "input [h_dot, eta_dot, Tx, Ty, Tz], as for dynamics (Tx, Ty, Tz: "
                "external torques besides the gravity gradient) [torque, rad/s]",
                size_macro="BM_NU", element_names=U_NAMES)
    sing = singularity_guard()
    outputs = (Out("xdot", (len(X), 1), tuple(d.dynamics_full),
                   "state derivative, x' [units of x per s]", size_macro="BM_NX"),)
    return FunctionSpec(
        "dynamics_full",
        "Nonlinear model x' = f(x, u) of the general spacecraft: full inertia tensor, "
        "gravity-gradient torque of a circular orbit (exact in attitude, scaled by gg), "
        "exact Euler-angle kinematics and Euler's equation (3)-(6). Equals dynamics at "
        "Ixy = Iyz = gg = 0.",
        (pf, x_arg, u_arg), outputs,
        table_guards(_inputs(pf, x_arg, u_arg), validity.FUNCTION_SCOPES["dynamics_full"])
        + determinant_guards(outputs, "dynamics_full") + (sing,))


#: The outputs of linear_model_full: name, shape, meaning, size macro (as linear_model's).
_STATE_SPACE_OUTPUTS = (
    ("A", (6, 6), "state matrix, row-major [units of z' per unit of z]", "BM_NZ * BM_NZ"),
    ("B", (6, 5), "input matrix, row-major [units of z' per unit of u]", "BM_NZ * BM_NU"),
    ("c", (6, 1), "constant term, z' at z = 0, u = 0 [units of z']", "BM_NZ"))


def _linear_model_full(d, pf, h_arg, eta_arg):
    A, B, c = d.state_space_full
    outputs = tuple(Out(n, shape, tuple(m), doc, size_macro=macro)
                    for (n, shape, doc, macro), m in zip(_STATE_SPACE_OUTPUTS, (A, B, c)))
    return FunctionSpec(
        "linear_model_full",
        "Linear model of the general spacecraft about the orbit frame, (8)-(10) with the "
        "full inertia tensor and the gravity gradient: z' = A z + B u + c, z and u as for "
        "linear_model; A carries the gravity-gradient stiffnesses, c the constant torques "
        "at zero attitude (secular term, gravity gradient, pivot). Equals linear_model at "
        "Ixy = Iyz = gg = 0.",
        (pf, h_arg, eta_arg), outputs,
        table_guards(_inputs(pf, h_arg, eta_arg), validity.FUNCTION_SCOPES["linear_model_full"])
        + determinant_guards(outputs, "linear_model_full"))


def _gain_args():
    return (_scalar(kp, "kp", "proportional gain KP [torque/rad]"),
            _scalar(kd, "kd", "derivative gain KD [torque s/rad]"),
            _scalar(k, "k", "roll weight k, (25) [-]"),
            _scalar(knut, "knut", "network gain K_nut, (37) [torque s/rad]"),
            _scalar(tau1, "tau1", "network time constant tau1 [s]"),
            _scalar(tau2, "tau2", "network time constant tau2 [s]"))


def _gain_spec(name, doc, wheel, outputs):
    """A FunctionSpec of ``(pf, h, eta, kp, kd, k, knut, tau1, tau2)`` (``wheel``:
    the ``pf, h, eta`` arguments) with its scope's guards."""
    args = tuple(wheel) + _gain_args()
    return FunctionSpec(name, doc, args, tuple(outputs),
                        table_guards(_inputs(*args), validity.FUNCTION_SCOPES[name]))


def _charpoly_combined_full(d, wheel):
    return _gain_spec(
        "charpoly_combined_full",
        "Closed-loop characteristic polynomial of the combined law h_dot = (KP + KD s)"
        "(theta + k phi) + K_nut s phi / ((1 + tau1 s)(1 + tau2 s)) on the general linear "
        "model (linear_model_full), about the orbit frame held by the torques of c: "
        "(1 + tau1 s)(1 + tau2 s) det(P(s) + g [0, k (KP + KD s) + G_nut, KP + KD s]). "
        "Degree 8, leading coefficient det(I) tau1 tau2. Equals charpoly_combined at "
        "Ixy = Iyz = gg = 0.",
        wheel,
        (Out("coeffs", (9, 1), tuple(d.cl_comb_full),
             "coefficients, descending powers of s [coefficient of s^n: torque^3 s^n]",
             size_macro="BM_NC_COMB"),))


def _disturbance_polynomials_full(d, wheel):
    return _gain_spec(
        "disturbance_polynomials_full",
        "Closed-loop transfer functions from the external torques Tx, Ty, Tz (besides the "
        "gravity gradient) to psi, phi, theta under the combined law on the general linear "
        "model (linear_model_full), about the orbit frame held by the torques of c: "
        "angle_i(s) / T_j(s) = num[3 i + j](s) / den(s); den equals charpoly_combined_full. "
        "Equals disturbance_polynomials at Ixy = Iyz = gg = 0.",
        wheel, disturbance_outputs(d.dist_full, "charpoly_combined_full", d.cl_comb_full))


def _env_torque():
    x_arg = Arg("x", X, "state [psi, phi, theta, wx, wy, wz, h, eta], as for dynamics (the "
                "attitude psi, phi, theta relative to the orbit frame is used)",
                size_macro="BM_NX", element_names=X_NAMES)
    scalars = (_scalar(nu, "nu", "orbit angle omega_0 t through which the orbit frame has "
                       "turned since t = 0, reduced to |nu| <= 4 pi by the caller [rad]"),
               *(_scalar(s, n, f"constant body torque about {a} [torque]")
                 for s, n, a in ((Tx, "Tx", "x (yaw)"), (Ty, "Ty", "y (roll)"),
                                 (Tz, "Tz", "z (pitch)"))),
               *(_scalar(s, n, f"inertially fixed torque, orbit-frame {a} component at "
                         "t = 0 [torque]")
                 for s, n, a in ((Tix, "Tix", "x"), (Tiy, "Tiy", "y"), (Tiz, "Tiz", "z"))))
    out = Out("torque", (3, 1), tuple(torque.body_torque()),
              "external torque in body axes, the Tx, Ty, Tz of u for dynamics_full [torque]")
    return FunctionSpec(
        "env_torque",
        "The environment's torque in body axes (beyond the paper): T_body = T + C_bo(q) "
        "R_z(nu) T_i, a constant body torque T and an inertially fixed one T_i (solar "
        "pressure; orbit frame at t = 0) seen after the orbit frame has turned through nu = "
        "omega_0 t, C_bo = R_x(psi) R_y(phi) R_z(theta). The gravity gradient is inside "
        "dynamics_full.",
        (x_arg, *scalars), (out,),
        table_guards(_inputs(x_arg, *scalars), validity.FUNCTION_SCOPES["env_torque"]))


def specs(d):
    """FunctionSpecs of the general model: ``dynamics_full(pf, x, u)``,
    ``linear_model_full(pf, h, eta)``, ``charpoly_combined_full(pf, h, eta, kp,
    kd, k, knut, tau1, tau2)``, ``disturbance_polynomials_full(pf, h, eta, kp,
    kd, k, knut, tau1, tau2)`` (general (3)-(6), (8)-(10), and the combined law
    (25)-(27) with (37)-(38): its characteristic polynomial and its responses to
    the external torques, beyond the paper), and ``env_torque(x, nu, Tx, Ty, Tz,
    Tix, Tiy, Tiz)``, the environment's torque in the body (beyond the paper)."""
    pf = pf_arg()
    h_arg = _scalar(h, "h", "wheel angular momentum, the rotor's spin momentum relative to "
                   "the body (sign: spin direction) [torque s]")
    eta_arg = _scalar(eta, "eta", "pivot angle about roll [rad]")
    return [_dynamics_full(d, pf), _linear_model_full(d, pf, h_arg, eta_arg),
            _charpoly_combined_full(d, (pf, h_arg, eta_arg)),
            _disturbance_polynomials_full(d, (pf, h_arg, eta_arg)), _env_torque()]


def casadi_section(env):
    """The CasADi module's ``PF_NAMES`` (the order of ``pf``), rendered from
    ``templates/casadi/general_names.py.j2``."""
    return env.get_template("casadi/general_names.py.j2").render(pf_names=repr(list(PF_NAMES)))
