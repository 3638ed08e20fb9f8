"""The emitted functions of the wheel-tilt loop (a design option beyond the
paper): the linear model with the tilt deviation as a state and the
characteristic polynomial of the combined law plus the tilt loop
``eta_dot = K_tp phi + K_td phi'``, for the paper's model (``p``) and the
general one (``pf``).

``linear_model_tilt(p, h, eta) -> A (7x7), B (7x5), c (7)``,
``linear_model_tilt_full(pf, h, eta)``, ``charpoly_tilt(p, h, eta, kp, kd, k,
knut, tau1, tau2, ktp, ktd) -> coeffs (10)``, ``charpoly_tilt_full(pf, ...)``
(:mod:`derive.model.tilt`). Their guards are the rules of
:mod:`derive.model.validity` for their scopes, as for ``linear_model`` and
``charpoly_combined``.
"""
from derive.codegen.spec import FunctionSpec, Out
from derive.emit import functions_full
from derive.emit.functions import _inputs, _p_arg, _scalar, determinant_guards, table_guards
from derive.emit.functions_full import pf_arg
from derive.model import tilt, validity
from derive.model.symbols import eta, h, ktd, ktp

#: Its size macro in the emitted code (``bias_momentum.h`` defines it).
NZT_MACRO = "BM_NZT"


def _wheel_args():
    return (_scalar(h, "h", "wheel angular momentum, the rotor's spin momentum relative to "
                    "the body (sign: spin direction) [torque s]"),
            _scalar(eta, "eta", "pivot angle about roll, the reference of delta_eta [rad]"))


def _gain_args():
    """The combined law's gains (as for ``charpoly_combined``), then the tilt gains."""
    return functions_full._gain_args() + (
            _scalar(ktp, "ktp", "wheel-tilt gain K_tp on roll, eta_dot = K_tp phi + K_td "
                    "phi' [1/s]"),
            _scalar(ktd, "ktd", "wheel-tilt gain K_td on the roll rate [-]"))


_LINEAR_DOC = (
    "Linear model with the tilt deviation as a state (the wheel-tilt loop, beyond the "
    "paper) about the orbit frame and the pivot angle eta: z_t' = A z_t + B u + c, "
    "z_t = [psi, phi, theta, psi', phi', theta', delta_eta], u as for dynamics. The "
    "first six rows are {base}'s; the column of delta_eta is d c / d eta (the tilt "
    "changes the constant torque, e.g. the roll torque omega_0 h cos(eta) delta_eta), "
    "the row of delta_eta is delta_eta' = eta_dot. Products of delta_eta with q, q' or "
    "u are dropped (second order).")


def _linear_outputs(state_space):
    A, B, c = state_space
    return (Out("A", (7, 7), tuple(A), "state matrix, row-major [units of z_t' per unit "
                "of z_t]", size_macro=(NZT_MACRO, NZT_MACRO)),
            Out("B", (7, 5), tuple(B), "input matrix, row-major [units of z_t' per unit "
                "of u]", size_macro=(NZT_MACRO, "BM_NU")),
            Out("c", (7, 1), tuple(c), "constant term, z_t' at z_t = 0, u = 0 [units of "
                "z_t']", size_macro=NZT_MACRO))


def _linear(name, base, p_arg, state_space):
    args = (p_arg,) + _wheel_args()
    outputs = _linear_outputs(state_space)
    return FunctionSpec(name, _LINEAR_DOC.format(base=base), args, outputs,
                        table_guards(_inputs(*args), validity.FUNCTION_SCOPES[name])
                        + determinant_guards(outputs, name))


_CHARPOLY_DOC = (
    "Closed-loop characteristic polynomial of the combined law h_dot = (KP + KD s)(theta "
    "+ k phi) + K_nut s phi / ((1 + tau1 s)(1 + tau2 s)) plus the wheel-tilt loop "
    "eta_dot = K_tp phi + K_td phi' (beyond the paper) on {model}, with the tilt "
    "deviation as a state: (1 + tau1 s)(1 + tau2 s) det of the 4 x 4 polynomial matrix "
    "of q and delta_eta. Degree 9, leading coefficient det(I) tau1 tau2; at K_tp = "
    "K_td = 0 it is s times {base}.")


def _charpoly(name, model, base, p_arg, coeffs):
    args = (p_arg,) + _wheel_args() + _gain_args()
    return FunctionSpec(
        name, _CHARPOLY_DOC.format(model=model, base=base), args,
        (Out("coeffs", (tilt.DEGREE + 1, 1), tuple(coeffs),
             "coefficients, descending powers of s [coefficient of s^n: torque^3 s^(n-1)]"),),
        table_guards(_inputs(*args), validity.FUNCTION_SCOPES[name]))


def specs(d):
    """FunctionSpecs of the tilt loop: ``linear_model_tilt``, ``charpoly_tilt``
    (the paper's model, ``p``) and ``linear_model_tilt_full``,
    ``charpoly_tilt_full`` (the general model, ``pf``)."""
    p, pf = _p_arg(), pf_arg()
    return [
        _linear("linear_model_tilt", "linear_model", p, d.state_space_tilt),
        _charpoly("charpoly_tilt", "the linear model of (8)-(10) (linear_model_tilt)",
                  "charpoly_combined", p, d.cl_tilt),
        _linear("linear_model_tilt_full", "linear_model_full", pf, d.state_space_tilt_full),
        _charpoly("charpoly_tilt_full", "the general linear model (linear_model_tilt_full)",
                  "charpoly_combined_full", pf, d.cl_tilt_full),
    ]
