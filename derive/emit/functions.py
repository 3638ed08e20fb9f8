"""What the toolkit emits: the derived expressions packaged as functions with
the fixed conventions of the README (argument orders, names, sizes, guards).

This is the one place where spacecraft meets the code generator: everything
in :mod:`derive.codegen` sees only :class:`~derive.codegen.spec.FunctionSpec`.
"""
import sympy as sp

from derive.model import validity
from derive.codegen.spec import Arg, FunctionSpec, Guard, Out
from derive.errors import ErrorCode
from derive.model.symbols import (P, P_NAMES, U, U_NAMES, X, X_NAMES, eta, h, k, kd, knut, kp,
                                  phi, tau1, tau2)

#: Below this |cos(phi)| the Euler-angle rates are refused (kinematic
#: singularity); its name in the emitted code, defined in ``bias_momentum.h``
#: (the bound belongs to the validity table, :mod:`derive.model.validity`).
COS_PHI_MIN_NAME = "BM_COS_PHI_MIN"
COS_PHI_MIN = validity.constant(COS_PHI_MIN_NAME).value


def _p_arg():
    return Arg("p", P, "parameters [Ix, Iy, Iz, Ixz, omega_0]: inertia (1) of the whole spacecraft, "
               "rotor included [torque s^2], and orbit rate [rad/s]",
               size_macro="BM_NP", element_names=P_NAMES)


def _scalar(sym, name, doc):
    return Arg(name, (sym,), doc, scalar=True)


def table_guards(input_symbols, scopes):
    """The guards of a function with these inputs: the rules of
    :mod:`derive.model.validity` for ``scopes`` whose inputs it has (element ranges,
    then positive-definite inertia (1), the triangle inequality, the range of
    the principal moments), in table order."""
    return tuple(Guard(c, code, doc) for c, code, doc in validity.guards(input_symbols, scopes))


def determinant_guards(outputs, function):
    """Guards on the inertia determinant of model function ``function``
    (its scopes, :data:`derive.model.validity.FUNCTION_SCOPES`, name the
    model: the paper's or the full tensor) where ``outputs``
    divide by it (beyond the paper): each divisor that expands to the
    determinant of :func:`derive.model.validity.implied_determinant` must be
    at least the bound its smallest-moment rule implies, tested on the
    divisor as it is written, so that the code divides by the very value
    tested (a bound an interval analyser reads). Implied by the table's
    rules, so they reject nothing new (float's one exception: a full tensor
    it cannot resolve, :func:`derive.model.validity.implied_determinant`)
    and return the implying rule's code; the tuple is empty when nothing
    divides by the determinant."""
    scopes = validity.FUNCTION_SCOPES[function]
    det, bound, rule = validity.implied_determinant(
        "model_full" if "model_full" in scopes else "model")
    bases = []
    for o in outputs:
        for e in o.exprs:
            for pw in sp.sympify(e).atoms(sp.Pow):
                if (pw.exp.is_negative and pw.base not in bases
                        and sp.expand(pw.base - det) == 0):
                    bases.append(pw.base)
    name = bound.name
    return tuple(Guard(sp.GreaterThan(b, bound), rule.code,
                       f"implied by the smallest principal moment: determinant >= {name} "
                       f"({validity.constant(name).value:g})")
                 for b in sorted(bases, key=sp.default_sort_key))


def _inputs(*args):
    return [s_ for a in args for s_ in a.symbols]


class _Args:
    """The inputs of the model functions, built once (names, symbols, docs)."""

    def __init__(self):
        self.p = _p_arg()
        self.h = _scalar(h, "h", "wheel angular momentum, the rotor's spin momentum relative to "
                         "the body (sign: spin direction) [torque s]")
        self.eta = _scalar(eta, "eta", "pivot angle about roll [rad]")
        self.x = Arg("x", X, "state [psi, phi, theta, wx, wy, wz, h, eta]: attitude relative to "
                     "the orbit frame [rad], inertial body rates [rad/s] (wz = omega_0 at rest "
                     "in the orbit frame), wheel momentum [torque s], pivot angle [rad]",
                     size_macro="BM_NX", element_names=X_NAMES)
        self.u = Arg("u", U, "input [h_dot, eta_dot, Tx, Ty, Tz]: rate of the wheel momentum "
                     "(the body receives -h_dot) [torque], pivot rate [rad/s], external "
                     "torque [torque]", size_macro="BM_NU", element_names=U_NAMES)
        kp_arg = _scalar(kp, "kp", "proportional gain KP [torque/rad]")
        kd_arg = _scalar(kd, "kd", "derivative gain KD [torque s/rad]")
        k_arg = _scalar(k, "k", "roll weight k, (25) [-]")
        network = (_scalar(knut, "knut", "network gain K_nut, (37) [torque s/rad]"),
                   _scalar(tau1, "tau1", "network time constant tau1 [s]"),
                   _scalar(tau2, "tau2", "network time constant tau2 [s]"))
        base = (self.p, self.h, self.eta, kp_arg, kd_arg)
        self.pd = base + (k_arg,)
        self.nut = base + network
        self.comb = base + (k_arg,) + network


def _spec(name, doc, args, outputs, extra_guards=()):
    """A FunctionSpec whose guards are the validity rules of ``name``'s scopes
    (:data:`derive.model.validity.FUNCTION_SCOPES`) for its inputs."""
    guards = (table_guards(_inputs(*args), validity.FUNCTION_SCOPES[name])
              + determinant_guards(outputs, name) + tuple(extra_guards))
    return FunctionSpec(name, doc, tuple(args), tuple(outputs), guards)


def _charpoly_out(coeffs, degree, size_macro=""):
    """The output of a characteristic polynomial: its ``degree + 1``
    coefficients (descending powers of s, as
    :func:`derive.model.closed_loop.charpoly_coefficients` gives them)."""
    if len(coeffs) != degree + 1:
        raise ValueError(f"expected degree {degree}, got {len(coeffs) - 1}")
    return Out("coeffs", (degree + 1, 1), tuple(coeffs),
               "coefficients, descending powers of s [coefficient of s^n: torque^3 s^n]",
               size_macro=size_macro)


def singularity_guard():
    """The Euler-angle singularity of (7): ``|cos(phi)| >= BM_COS_PHI_MIN``,
    written as ``cos(phi) >= BM_COS_PHI_MIN or cos(phi) <= -BM_COS_PHI_MIN``
    (the same set): each alternative bounds the divisor ``cos(phi)`` itself,
    on one side of zero, which an interval analyser reads (beyond the paper)."""
    bound = validity.constant(COS_PHI_MIN_NAME).symbol
    return Guard(sp.Or(sp.GreaterThan(sp.cos(phi), bound), sp.LessThan(sp.cos(phi), -bound)),
                 ErrorCode.BM_ERR_SINGULAR,
                 f"Euler-angle singularity: |cos(phi)| < BM_COS_PHI_MIN ({COS_PHI_MIN:g})")


def dynamics(d, a):
    """``dynamics(p, x, u) -> xdot``: the nonlinear model (3)-(6), (7)."""
    return _spec(
        "dynamics",
        "Nonlinear model x' = f(x, u): exact Euler-angle kinematics and Euler's "
        "equation (3)-(6) for the rigid body with its pivoted wheel.",
        (a.p, a.x, a.u),
        (Out("xdot", (len(X), 1), tuple(d.dynamics),
             "state derivative, x' [units of x per s]", size_macro="BM_NX"),),
        (singularity_guard(),))


def linear_model(d, a):
    """``linear_model(p, h, eta) -> A, B, c``: the linear model (8)-(10)."""
    A, B, c = d.state_space
    return _spec(
        "linear_model",
        "Linear model about the orbit frame, (8)-(10): z' = A z + B u + c, "
        "z = [psi, phi, theta, psi', phi', theta'], u as for dynamics; c carries "
        "the constant torques (the secular term -Ixz omega_0^2 of (9) included). "
        "For eta != 0 the orbit frame is an equilibrium only under the constant roll "
        "torque omega_0 (h sin(eta) - Ixz omega_0) of c; without it the spacecraft "
        "rests at another roll angle (see generated/DERIVATION.md).",
        (a.p, a.h, a.eta),
        (Out("A", (6, 6), tuple(A), "state matrix, row-major [units of z' per unit of z]",
             size_macro=("BM_NZ", "BM_NZ")),
         Out("B", (6, 5), tuple(B), "input matrix, row-major [units of z' per unit of u]",
             size_macro=("BM_NZ", "BM_NU")),
         Out("c", (6, 1), tuple(c), "constant term, z' at z = 0, u = 0 [units of z']",
             size_macro="BM_NZ")))


def transfer_polynomials(d, a):
    """``transfer_polynomials(p, h) -> delta, a, b, gamma``: (19) and (22)."""
    docs = ("Delta(s), (19) [coefficient of s^n: torque^2 s^n]",
            "A(s), (19) [coefficient of s^n: torque^2 s^n]",
            "B(s), (19) [coefficient of s^n: torque^2 s^n]",
            "Gamma(s), (22) [coefficient of s^n: torque^3 s^n]")
    return _spec(
        "transfer_polynomials",
        "Transfer-function polynomials at eta = 0, descending powers of s: "
        "Delta, A, B of (19) and Gamma of (22).",
        (a.p, a.h),
        tuple(Out(n, (len(cs), 1), tuple(cs), doc, size_macro=f"BM_NC_{n.upper()}")
              for n, cs, doc in zip(("delta", "a", "b", "gamma"), d.tp_phys.coefficients(),
                                    docs)))


def charpoly_pd(d, a):
    """``charpoly_pd(p, h, eta, kp, kd, k) -> coeffs``: (31) for any pivot angle."""
    return _spec(
        "charpoly_pd",
        "Closed-loop characteristic polynomial of the PD-plus-roll law (25)-(27) "
        "for any pivot angle; equals (31) at eta = 0. Leading coefficient det(I). "
        "For eta != 0, about the orbit frame held by the roll torque of c (linear_model).",
        a.pd, (_charpoly_out(d.cl_coeffs["pd"], 6, "BM_NC_PD"),))


def charpoly_nutation(d, a):
    """``charpoly_nutation(p, h, eta, kp, kd, knut, tau1, tau2) -> coeffs``: (41)
    for any pivot angle."""
    return _spec(
        "charpoly_nutation",
        "Closed-loop characteristic polynomial of the nutation control network "
        "(37)-(38) for any pivot angle; equals (41) at eta = 0. Leading "
        "coefficient det(I) tau1 tau2. For eta != 0, about the orbit frame held by "
        "the roll torque of c (linear_model).",
        a.nut, (_charpoly_out(d.cl_coeffs["nutation"], 8, "BM_NC_NUT"),))


def charpoly_combined(d, a):
    """``charpoly_combined(p, h, eta, kp, kd, k, knut, tau1, tau2) -> coeffs``:
    the combined law (25)-(27) with (37)-(38)."""
    return _spec(
        "charpoly_combined",
        "Closed-loop characteristic polynomial of the combined law h_dot = (KP + KD s)"
        "(theta + k phi) + K_nut s phi / ((1 + tau1 s)(1 + tau2 s)), (25)-(27) with "
        "(37)-(38), the law tune optimises and the flight controller flies, for any "
        "pivot angle. Degree 8, leading coefficient det(I) tau1 tau2; equals "
        "(1 + tau1 s)(1 + tau2 s) times (31) at K_nut = 0 and (41) at k = 0 "
        "(eta = 0). For eta != 0, about the orbit frame held by the roll torque of c "
        "(linear_model).",
        a.comb, (_charpoly_out(d.cl_coeffs["combined"], 8, "BM_NC_COMB"),))


#: The doc of the disturbance numerators (shared with ``disturbance_polynomials_full``).
DISTURBANCE_NUM_DOC = ("numerators, row 3 i + j from torque j (Tx, Ty, Tz) to angle i "
                       "(psi, phi, theta), row-major, each 9 coefficients in descending "
                       "powers of s padded with leading zeros "
                       "[coefficient of s^n: rad torque^2 s^n]")
#: The doc of the disturbance denominator (``{twin}``: the charpoly it equals).
DISTURBANCE_DEN_DOC = ("closed-loop characteristic polynomial, descending powers of s, equal "
                       "to {twin} [coefficient of s^n: torque^3 s^n]")


def disturbance_outputs(dp, twin, den=None):
    """The outputs ``den`` (9) and ``num`` (9 x 9) of the disturbance
    functions from ``dp``
    (:class:`derive.model.disturbance.DisturbancePolynomials`); ``den``
    (descending coefficients) replaces its denominator, e.g. by the
    expressions ``charpoly_combined_full`` emits (the same polynomial; the
    tests check it); ``twin`` names the characteristic polynomial function
    that ``den`` equals."""
    own, num = dp.descending()
    den = own if den is None else den
    return (Out("den", (len(den), 1), tuple(den), DISTURBANCE_DEN_DOC.format(twin=twin)),
            Out("num", (len(num), len(den)), tuple(c for r in num for c in r),
                DISTURBANCE_NUM_DOC))


def disturbance_polynomials(d, a):
    """``disturbance_polynomials(p, h, eta, kp, kd, k, knut, tau1, tau2) -> den,
    num``: the combined law's closed-loop responses to the external torques
    (beyond the paper; :mod:`derive.model.disturbance`)."""
    return _spec(
        "disturbance_polynomials",
        "Closed-loop transfer functions from the external torques Tx, Ty, Tz to psi, phi, "
        "theta under the combined law h_dot = (KP + KD s)(theta + k phi) + K_nut s phi / "
        "((1 + tau1 s)(1 + tau2 s)) ((25)-(27) with (37)-(38); (31) at K_nut = 0, (41) at "
        "k = 0), for any pivot angle, on the linear model (8)-(10): angle_i(s) / T_j(s) = "
        "num[3 i + j](s) / den(s). den equals charpoly_combined. For eta != 0, about the "
        "orbit frame held by the roll torque of c (linear_model).",
        a.comb, disturbance_outputs(d.dist["combined"], "charpoly_combined"))


#: The builders of the emitted model functions, in emission order.
BUILDERS = (dynamics, linear_model, transfer_polynomials, charpoly_pd, charpoly_nutation,
            charpoly_combined, disturbance_polynomials)


def length_macro(spec, out):
    """The named length of output ``out`` of ``spec``: its own ``size_macro``
    when it has one (``BM_NC_PD``), else ``BM_N_<FUNCTION>_<OUTPUT>`` (so a new
    function's outputs get theirs without a hand-kept list)."""
    if out.size_macro:
        return out.size_macro
    return f"BM_N_{spec.name.upper()}_{out.name.upper()}"


def _is_name(macro):
    return isinstance(macro, str) and macro.replace("_", "").isalnum()


def named_lengths(specs):
    """``(specs, lengths)``: ``specs`` with every output's length named
    (:func:`length_macro`), and ``(name, length, doc)`` of each name the
    header must define (those that are not a product of sizes, like
    ``BM_NZ * BM_NU``, nor one of :data:`derive.emit.files.SIZES`), in order
    of first use. One name used for two different lengths is an error."""
    import dataclasses
    out_specs, lengths = [], {}
    for spec in specs:
        outs = []
        for o in spec.outputs:
            macro = length_macro(spec, o)
            outs.append(dataclasses.replace(o, size_macro=macro))
            if not _is_name(macro):
                continue
            if macro in lengths and lengths[macro][0] != o.size:
                raise ValueError(f"{macro}: length {o.size} of {spec.name}.{o.name}, "
                                 f"but {lengths[macro][0]} of {lengths[macro][1]}")
            lengths.setdefault(macro, (o.size, f"{spec.name}.{o.name}"))
        out_specs.append(dataclasses.replace(spec, outputs=tuple(outs)))
    table = tuple((m, n, f"length of {where}") for m, (n, where) in lengths.items())
    return out_specs, table


def model_functions(d):
    """FunctionSpecs of the model: dynamics, linear_model, transfer_polynomials,
    charpoly_pd, charpoly_nutation, charpoly_combined, disturbance_polynomials (eqs. (3)-(6), (8)-(10),
    (19)/(22), (31), (41), and the combined law (25)-(27) with (37)-(38), its
    characteristic polynomial and its responses to the external torques).
    Each function's guards are the rules of :mod:`derive.model.validity` for its
    inputs (:data:`derive.model.validity.FUNCTION_SCOPES`)."""
    a = _Args()
    return [build(d, a) for build in BUILDERS]
