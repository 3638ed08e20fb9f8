"""The flight controller: the paper's two control laws as one discrete law.

Continuous law (the PD law on pitch with weighted roll (25)-(27), the pitch
reference of (32), the nutation control network (37)-(38))::

    hdot_cmd = (KP + KD s / (1 + tau_d s)) (theta - theta_ref + k phi)
               + K_nut s / ((1 + tau1 s)(1 + tau2 s)) phi

saturated to ``+-hdot_max``, and, beside it, the wheel-tilt law (beyond the
paper; :func:`derive.model.laws.tilt_section`, the same derivative filter)::

    etadot_cmd = (K_tp + K_td s / (1 + tau_d s)) phi

saturated to ``+-etadot_max`` (zero tilt gains: the pivot command is 0 and
``hdot_cmd`` is the combined law exactly). ``tau_d`` filters the derivative (the ideal
derivative of (27) has no sampled form); ``K_nut = 0`` switches the network
off and ``k = 0`` the roll weight. ``hdot_cmd`` is the rate of the wheel's
momentum, so the body receives ``-hdot_cmd`` about pitch (13).

Each section is discretised by Tustin's map
(:func:`derive.model.discretize.tustin`), the network optionally prewarped at a
frequency ``omega_pw`` (the nutation frequency, typically), and realised as a
difference equation in transposed direct form II
(:func:`derive.model.discretize.df2t`). The coefficients are expressions of the
parameters, evaluated once by ``bm_ctrl_init``; the step reads them as
symbols. :func:`stateful_spec` packages the zero-tilt law as a spacecraft-free
:class:`~derive.codegen.spec.StatefulSpec` (the CasADi ``controller_*``
functions) and :func:`tilt_spec` the law with the tilt section as a second
result (the C ``bm_ctrl_*`` functions and the CasADi ``controller_tilt_*``),
which the C and CasADi backends (:mod:`derive.codegen.c_backend`,
:mod:`derive.codegen.casadi_backend`) print.
"""
import re
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Tuple

import sympy as sp

from derive.model import discretize, laws, validity
from derive.codegen import c_backend, casadi_backend, cse
from derive.codegen.spec import Clip, Field, Guard, Select, StatefulOutput, StatefulSpec
from derive.errors import ErrorCode
from derive.model.symbols import (dt, etadot_max, hdot_max, k, kd, knut, kp, ktd, ktp, omega_pw,
                                  phi, s, tau1, tau2, tau_d, theta, theta_ref)

#: Tustin constant of the network section (prewarped or 2/dt), chosen at init.
c_nut = sp.Symbol("c_nut", real=True)

#: The step's command before the saturation.
HDOT_LIN = sp.Symbol("hdot_lin", real=True)
#: The step's pivot rate command before the saturation (the tilt section).
ETADOT_LIN = sp.Symbol("etadot_lin", real=True)

#: Largest ``omega_pw * dt`` accepted: 3 rad, 95 % of the Nyquist limit pi,
#: keeps ``tan(omega_pw dt / 2)`` clear of its pole in both precisions
#: (``BM_CTRL_PREWARP_MAX`` of :mod:`derive.model.validity`).
PREWARP_MAX = validity.constant("BM_CTRL_PREWARP_MAX").value

#: Fields of ``bm_ctrl_params``, in order: (name, symbol, meaning, unit).
PARAMS = (
    ("kp", kp, "PD gain on the error, (27)", "torque/rad"),
    ("kd", kd, "PD gain on the error rate, (27)", "torque s/rad"),
    ("k", k, "roll weight in the error, eq. (25)", "-"),
    ("knut", knut, "nutation network gain, eq. (37)", "torque s/rad"),
    ("tau1", tau1, "network time constant, (37), 0 or >= BM_TAU_MIN", "s"),
    ("tau2", tau2, "network time constant, (37), 0 or >= BM_TAU_MIN", "s"),
    ("tau_d", tau_d, "derivative filter time constant", "s"),
    ("dt", dt, "sample period, > 0", "s"),
    ("hdot_max", hdot_max, "wheel torque limit, > 0", "torque"),
    ("omega_pw", omega_pw, "network prewarp frequency, 0: none", "rad/s"),
)
PARAM_NAMES = tuple(p[0] for p in PARAMS)
PARAM_SYMBOLS = tuple(p[1] for p in PARAMS)

#: Fields of ``bm_ctrl_params`` appended for the wheel-tilt loop (beyond the
#: paper), in order: (name, symbol, meaning, unit).
TILT_PARAMS = (
    ("ktp", ktp, "tilt gain on roll (beyond the paper)", "1/s"),
    ("ktd", ktd, "tilt gain on roll rate", "-"),
    ("etadot_max", etadot_max, "pivot rate limit, 0 only if no tilt", "rad/s"),
)
#: Every field of ``bm_ctrl_params``: the zero-tilt law's, then the tilt loop's.
ALL_PARAMS = PARAMS + TILT_PARAMS

#: Memory of the step (transposed direct form II, per section).
MEM = (("pd_w1", "PD section"), ("nut_w1", "network"), ("nut_w2", "network"))
MEM_SYMBOLS = tuple(sp.Symbol(n, real=True) for n, _ in MEM)
#: Memory of the tilt section, after :data:`MEM`.
TILT_MEM = (("tilt_w1", "tilt section"),)
TILT_MEM_SYMBOLS = tuple(sp.Symbol(n, real=True) for n, _ in TILT_MEM)

#: Measurements of the step, in argument order.
MEASUREMENTS = (("theta", theta, "pitch angle [rad]"), ("phi", phi, "roll angle [rad]"),
                ("theta_ref", theta_ref, "pitch reference, (32) [rad]"))


def pd_section():
    """The PD law of (27) with a first-order derivative filter, as a rational
    section ``num / den`` in ``s`` (:func:`derive.model.laws.pd_section`):
    ``KP + KD s / (1 + tau_d s) = ((KP tau_d + KD) s + KP) / (tau_d s + 1)``.
    Its input is the error of (25) with the reference of (32),
    ``e = theta - theta_ref + k phi``."""
    return laws.pd_section(filtered=True)


def network_section():
    """The nutation control network (37),
    ``K_nut s / ((1 + tau1 s)(1 + tau2 s))``, on roll (38)
    (:func:`derive.model.laws.network_section`)."""
    return laws.network_section()


def error():
    """The error of (25) with the pitch reference of (32), ``theta - theta_ref + k phi``
    (:func:`derive.model.laws.error`)."""
    return laws.error()


def continuous_law():
    """``hdot_cmd`` before saturation as a function of ``E(s)`` and ``Phi(s)``:
    returns ``(C_pd(s), G_nut(s))`` with ``hdot = C_pd E + G_nut Phi``."""
    (n1, d1), (n2, d2) = pd_section(), network_section()
    return n1 / d1, n2 / d2


def network_tustin_constant():
    """``(condition, prewarped, plain)``: the network's Tustin constant is
    ``omega_pw / tan(omega_pw dt / 2)`` when ``omega_pw > 0``, else ``2 / dt``
    (:func:`derive.model.discretize.tustin_constant`)."""
    return (sp.StrictGreaterThan(omega_pw, 0), discretize.tustin_constant(dt, omega_pw),
            discretize.tustin_constant(dt))


@dataclass(frozen=True)
class DiscreteLaw:
    """The discrete law: named coefficient expressions and the step.

    Attributes
    ----------
    pd, nut : discretize.Section
        The two sections with coefficient expressions (the PD one in the
        parameters, the network in the parameters and ``c_nut``).
    coefficients : tuple of (str, sympy.Expr)
        What ``bm_ctrl_init`` computes, in storage order; coefficients that
        vanish identically (the network's ``b1``) are left out.
    step_output : sympy.Expr
        The unsaturated command, in the coefficient symbols, the memory and
        the measurements.
    step_memory : tuple of sympy.Expr
        The next memory, same variables.
    """
    pd: discretize.Section
    nut: discretize.Section
    coefficients: Tuple[Tuple[str, sp.Expr], ...]
    step_output: sp.Expr
    step_memory: Tuple[sp.Expr, ...]

    @property
    def coefficient_symbols(self):
        return tuple(sp.Symbol(n, real=True) for n, _ in self.coefficients)


def _symbolic_section(prefix, section, sym):
    """The section with its coefficients as the symbols ``sym``
    (``{name: Symbol}``, names ``<prefix>_b<i>``, ``<prefix>_a<i>``; absent
    ones are identically 0): what the step reads."""
    get = lambda n: sym.get(n, sp.Integer(0))
    return discretize.Section(
        tuple(get(f"{prefix}_b{i}") for i in range(section.order + 1)),
        (sp.Integer(1),) + tuple(get(f"{prefix}_a{i}") for i in range(1, section.order + 1)))


@lru_cache(maxsize=None)
def discrete_law():
    """Tustin-discretise the law's two sections and build the step (once:
    the emitted code, the report and the function docs read the same law).

    Returns
    -------
    DiscreteLaw
    """
    num, den = pd_section()
    pd = discretize.tustin(num, den, s, discretize.tustin_constant(dt))
    num, den = network_section()
    nut = discretize.tustin(num, den, s, c_nut)
    named = [("k", k)]
    named += [(f"pd_b{i}", e) for i, e in enumerate(pd.b)]
    named += [(f"pd_a{i}", e) for i, e in enumerate(pd.a) if i > 0]
    named += [(f"nut_b{i}", e) for i, e in enumerate(nut.b)]
    named += [(f"nut_a{i}", e) for i, e in enumerate(nut.a) if i > 0]
    coeffs = tuple((n, e) for n, e in named if e != 0)
    sym = {n: sp.Symbol(n, real=True) for n, _ in coeffs}
    symbolic = lambda prefix, section: _symbolic_section(prefix, section, sym)
    e = error().xreplace({k: sym["k"]})
    y_pd, m_pd = discretize.df2t(symbolic("pd", pd), e, MEM_SYMBOLS[:pd.order])
    y_nut, m_nut = discretize.df2t(symbolic("nut", nut), phi, MEM_SYMBOLS[pd.order:])
    if len(m_pd) + len(m_nut) != len(MEM):
        raise AssertionError("memory layout does not match the sections' orders")
    return DiscreteLaw(pd, nut, coeffs, y_pd + y_nut, m_pd + m_nut)


@dataclass(frozen=True)
class TiltLaw:
    """The discrete wheel-tilt section (beyond the paper).

    Attributes
    ----------
    section : discretize.Section
        Tustin map (``2 / dt``) of :func:`derive.model.laws.tilt_section`.
    coefficients : tuple of (str, sympy.Expr)
        ``tilt_b0, tilt_b1, tilt_a1``: what ``bm_ctrl_init`` adds.
    step_output : sympy.Expr
        The unsaturated pivot rate command.
    step_memory : tuple of sympy.Expr
        The section's next memory (:data:`TILT_MEM`).
    """
    section: discretize.Section
    coefficients: Tuple[Tuple[str, sp.Expr], ...]
    step_output: sp.Expr
    step_memory: Tuple[sp.Expr, ...]


@lru_cache(maxsize=None)
def discrete_tilt_law():
    """Tustin-discretise the tilt section ``K_tp + K_td s / (1 + tau_d s)``
    on roll (:func:`derive.model.laws.tilt_section`, the PD section's filter
    and Tustin constant ``2 / dt``) and build its step (transposed direct
    form II). Computed once, as :func:`discrete_law`.

    Returns
    -------
    TiltLaw
    """
    num, den = laws.tilt_section(filtered=True)
    sec = discretize.tustin(num, den, s, discretize.tustin_constant(dt))
    named = [(f"tilt_b{i}", e) for i, e in enumerate(sec.b)]
    named += [(f"tilt_a{i}", e) for i, e in enumerate(sec.a) if i > 0]
    coeffs = tuple((n, e) for n, e in named if e != 0)
    sym = {n: sp.Symbol(n, real=True) for n, _ in coeffs}
    y, mem = discretize.df2t(_symbolic_section("tilt", sec, sym), phi, TILT_MEM_SYMBOLS)
    return TiltLaw(sec, coeffs, y, mem)


def parameter_guards(symbols=PARAM_SYMBOLS):
    """Range checks of ``bm_ctrl_validate`` (after the finiteness check): the
    ``controller`` rules of :mod:`derive.model.validity` on ``symbols``, each
    returning ``BM_ERR_PARAM``."""
    return tuple(Guard(c, code, doc) for c, code, doc in
                 validity.guards(symbols, ("controller",), code=ErrorCode.BM_ERR_PARAM))


def measurement_guards():
    """Range checks of ``bm_ctrl_step``'s samples (after the finiteness
    check): the ``measurement`` rules of :mod:`derive.model.validity`; a sample out
    of range is held like a non-finite one (``BM_ERR_RANGE``)."""
    return tuple(Guard(c, code, doc) for c, code, doc in
                 validity.guards([m for _, m, _ in MEASUREMENTS], ("measurement",)))


#: ``omega_pw dt``, tan's argument doubled, and ``tan(omega_pw dt / 2)``: the
#: prewarped Tustin constant's parts that init computes and checks.
PREWARP_ARG = sp.Symbol("pw_arg", positive=True)
PREWARP_TAN = sp.Symbol("pw_tan", positive=True)


def prewarp_checks():
    """The checked parts of the prewarped Tustin constant
    ``omega_pw / tan(omega_pw dt / 2)`` (a
    :attr:`~derive.codegen.spec.Select.checks`, beyond the paper): the
    product ``omega_pw dt`` computed once and bounded to
    ``[BM_CTRL_PREWARP_MIN, BM_CTRL_PREWARP_MAX)`` (what validate accepts
    for ``omega_pw > 0``, the same product), then ``tan`` of its half,
    at least half its argument (``tan y >= y`` on ``[0, pi/2)``, whatever
    the libm's last bits), so that ``c_nut <= 4 / dt`` on a path an
    analyser can follow."""
    lo = validity.constant("BM_CTRL_PREWARP_MIN").symbol
    hi = validity.constant("BM_CTRL_PREWARP_MAX").symbol
    half = PREWARP_ARG / 2
    return ((PREWARP_ARG, dt * omega_pw,
             Guard(sp.And(sp.GreaterThan(PREWARP_ARG, lo), sp.StrictLessThan(PREWARP_ARG, hi)),
                   ErrorCode.BM_ERR_PARAM,
                   "omega_pw dt in [BM_CTRL_PREWARP_MIN, BM_CTRL_PREWARP_MAX), as validated: "
                   "tan's argument, bounded where it is used")),
            (PREWARP_TAN, sp.tan(half),
             Guard(sp.GreaterThan(PREWARP_TAN, half / 2), ErrorCode.BM_ERR_OVERFLOW,
                   "tan(y) >= y on [0, pi/2); half of it bounds c_nut by 4/dt")))


def coefficient_bounds(names):
    """The bound of each coefficient called ``names`` (beyond the paper):
    ``BM_CTRL_COEF_A_MAX`` for a section's denominator (``<section>_a<i>``:
    every section is stable, ``|a_i| <= 2``), ``BM_CTRL_COEF_B_MAX`` for
    the others (numerators and the roll weight ``k``)."""
    a = validity.constant("BM_CTRL_COEF_A_MAX").symbol
    b = validity.constant("BM_CTRL_COEF_B_MAX").symbol
    return tuple(a if re.search(r"_a\d+$", n) else b for n in names)


#: The bound of the step's memory (``BM_CTRL_MEM_MAX``, beyond the paper).
MEMORY_BOUND = validity.constant("BM_CTRL_MEM_MAX").symbol


def stateful_spec(law=None):
    """The flight law as a spacecraft-free
    :class:`~derive.codegen.spec.StatefulSpec`: the parameters
    (:data:`PARAMS`) and their guards, the Tustin constant chosen at init
    (:func:`network_tustin_constant`), the coefficients of (25)-(27), (37)-(38)
    (:func:`discrete_law`), the memory, the measurements and their guards,
    the step and the saturation ``|hdot_cmd| <= hdot_max`` as a
    :class:`~derive.codegen.spec.Clip`."""
    law = law or discrete_law()
    cond, pre, plain = network_tustin_constant()
    return StatefulSpec(
        name="ctrl",
        params=tuple(Field(n, sym, doc, unit) for n, sym, doc, unit in PARAMS),
        param_guards=parameter_guards(),
        select=Select(c_nut, cond, pre, plain,
                      "Tustin constant of the network: prewarped at omega_pw, or 2/dt",
                      prewarp_checks()),
        coefficients=law.coefficients,
        coefficient_bounds=coefficient_bounds([n for n, _ in law.coefficients]),
        memory_bound=MEMORY_BOUND,
        memory=MEM,
        measurements=tuple(Field(n, sym, doc) for n, sym, doc in MEASUREMENTS),
        measurement_guards=measurement_guards(),
        output=Field("hdot_cmd", HDOT_LIN, "wheel momentum rate command", "torque"),
        output_value=law.step_output,
        memory_next=law.step_memory,
        saturation=Clip(HDOT_LIN, -hdot_max, hdot_max),
        held="hdot_last")


def tilt_spec(law=None, tilt=None):
    """The flight law with the wheel-tilt section (beyond the paper): the
    :func:`stateful_spec` with the fields :data:`TILT_PARAMS` appended and
    their guards, the tilt coefficients and memory after the others, and the
    pivot rate command ``etadot_cmd`` as a second result with its own
    saturation ``|etadot_cmd| <= etadot_max``; the step returning both is
    ``step_tilt``."""
    base = stateful_spec(law)
    tilt = tilt or discrete_tilt_law()
    params = tuple(Field(n, sym, doc, unit) for n, sym, doc, unit in ALL_PARAMS)
    pivot = StatefulOutput(Field("etadot_cmd", ETADOT_LIN, "pivot rate command", "rad/s"),
                           tilt.step_output, Clip(ETADOT_LIN, -etadot_max, etadot_max),
                           "etadot_last")
    return replace(base, params=params,
                   param_guards=parameter_guards(tuple(p[1] for p in ALL_PARAMS)),
                   coefficients=base.coefficients + tilt.coefficients,
                   coefficient_bounds=coefficient_bounds(
                       [n for n, _ in base.coefficients + tilt.coefficients]),
                   memory=MEM + TILT_MEM, memory_next=base.memory_next + tilt.step_memory,
                   extra_outputs=(pivot,), step_all="step_tilt")


def blocks(spec):
    """``(init_block, step_block)`` of a spec of :func:`stateful_spec` or
    :func:`tilt_spec`: the CSE of the coefficients, and of the results and
    the next memory (results first). The tilt section (coefficients
    ``tilt_*``, memory :data:`TILT_MEM`) is CSE'd apart from the rest
    (temporaries ``u``), so the zero-tilt law's code is the same with and
    without it."""
    n = len(MEM)
    base = [e for c, e in spec.coefficients if not c.startswith("tilt_")]
    tilt = [e for c, e in spec.coefficients if c.startswith("tilt_")]
    init = cse.cse_block(base, prefix="t")
    step = cse.cse_block([spec.output_value] + list(spec.memory_next[:n]), prefix="t")
    if not spec.extra_outputs:
        return init, step
    init_t = cse.cse_block(tilt, prefix="u")
    k_out = len(spec.extra_outputs)
    step_t = cse.cse_block([o.value for o in spec.extra_outputs] + list(spec.memory_next[n:]),
                           prefix="u")
    init_block = cse.Block(init.temps + init_t.temps, init.outputs + init_t.outputs)
    step_block = cse.Block(step.temps + step_t.temps,
                           (step.outputs[0],) + step_t.outputs[:k_out]
                           + step.outputs[1:] + step_t.outputs[k_out:])
    return init_block, step_block


def views(spec=None, c_config=None, casadi_config=None, names=None):
    """The C and CasADi views of the flight law (what the templates loop
    over): ``{"c": c_backend.StatefulView, "casadi": casadi_backend.StatefulView}``
    (:func:`blocks`); ``names``: the CasADi functions' prefix, the prefix
    of their name lists and the equations their docstrings cite
    (:data:`CASADI_NAMES`; default: the zero-tilt law's)."""
    spec = spec or stateful_spec()
    names = names or CASADI_NAMES["base"]
    init_block, step_block = blocks(spec)
    return dict(c=c_backend.stateful_view(spec, init_block, step_block, c_config),
                casadi=casadi_backend.stateful_view(spec, init_block, step_block,
                                                    casadi_config, *names))


@dataclass(frozen=True)
class Rendered:
    """The controller's rendered pieces (see :func:`render`)."""
    header: str                  # block for the extra declarations of bias_momentum.h
    sources: Tuple[Tuple[str, str], ...]   # (file name under c/, text)
    casadi: str                  # section of casadi_model.py
    casadi_names: Tuple[str, ...]
    view: c_backend.StatefulView   # the C view (for the README)


#: The CasADi functions' prefix and name-list prefix of each spec:
#: the zero-tilt law and the law with the tilt section.
CASADI_NAMES = {
    "base": ("controller", "CTRL", ("(25)-(27), (37)-(38)", "(25)-(27), (32), (37)-(38)")),
    "tilt": ("controller_tilt", "CTRL_TILT",
             ("(25)-(27), (37)-(38) and the tilt section (beyond the paper)",
              "(25)-(27), (32), (37)-(38) and the tilt section (beyond the paper)")),
}


def render(env, common, c_config=None, casadi_config=None):
    """Render the controller's header block, C source and CasADi section
    with the jinja2 ``env``; ``common`` holds ``command`` and ``model_hash``.
    The C is the law with the tilt section (:func:`tilt_spec`); the CasADi
    section has the zero-tilt law (``controller_coefficients``,
    ``controller_step``) and the tilt law (``controller_tilt_*``)."""
    c_config = c_config or c_backend.CConfig()
    casadi_config = casadi_config or casadi_backend.CasadiConfig()
    law = discrete_law()
    base = views(stateful_spec(law), c_config, casadi_config, CASADI_NAMES["base"])
    v = views(tilt_spec(law), c_config, casadi_config, CASADI_NAMES["tilt"])
    c_dir, py_dir = c_config.template_dir, casadi_config.template_dir
    header = env.get_template(f"{c_dir}/controller.h.j2").render(ctl=v["c"], base=base["c"],
                                                                 cfg=c_config, **common)
    source = env.get_template(f"{c_dir}/controller.c.j2").render(ctl=v["c"], base=base["c"],
                                                                 cfg=c_config, **common)
    tpl = env.get_template(f"{py_dir}/controller.py.j2")
    cas = [tpl.render(ctl=x["casadi"], cfg=casadi_config, **common) for x in (base, v)]
    names = tuple(n for x in (base, v) for n in x["casadi"].exported)
    return Rendered(header.rstrip("\n"), (("bm_controller.c", source),),
                    "\n\n\n".join(c.strip("\n") for c in cas) + "\n", names, v["c"])
