"""The flight controller: the paper's two control laws as one discrete law.

Continuous law (the PD law on pitch with weighted roll (25)-(27), the pitch
reference of (32), the nutation control network (37)-(38))::

    hdot_cmd = (KP + KD s / (1 + tau_d s)) (theta - theta_ref + k phi)
               + K_nut s / ((1 + tau1 s)(1 + tau2 s)) phi

saturated to ``+-hdot_max``. ``tau_d`` filters the derivative (the ideal
derivative of (27) has no sampled form); ``K_nut = 0`` switches the network
off and ``k = 0`` the roll weight. ``hdot_cmd`` is the rate of the wheel's
momentum, so the body receives ``-hdot_cmd`` about pitch (13).

Each of the two sections is discretised by Tustin's map
(:func:`derive.model.discretize.tustin`), the network optionally prewarped at a
frequency ``omega_pw`` (the nutation frequency, typically), and realised as a
difference equation in transposed direct form II
(:func:`derive.model.discretize.df2t`). The coefficients are expressions of the
parameters, evaluated once by ``bm_ctrl_init``; the step reads them as
symbols. The same SymPy expressions are printed to C and to CasADi through
:mod:`derive.codegen.printers`; this module packages them for the templates.
"""
from dataclasses import dataclass
from typing import Tuple

import sympy as sp

from derive.model import discretize, laws, validity
from derive.codegen import printers
from derive.codegen.spec import Guard
from derive.model.symbols import (dt, hdot_max, k, kd, knut, kp, omega_pw, phi, s, tau1, tau2, tau_d, theta, theta_ref)

#: Tustin constant of the network section (prewarped or 2/dt), chosen at init.
c_nut = sp.Symbol("c_nut", real=True)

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

#: Memory of the step (transposed direct form II, per section).
MEM = (("pd_w1", "PD section"), ("nut_w1", "network"), ("nut_w2", "network"))
MEM_SYMBOLS = tuple(sp.Symbol(n, real=True) for n, _ in MEM)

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


def discrete_law():
    """Tustin-discretise the law's two sections and build the step.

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

    def symbolic(prefix, section):
        get = lambda n: sym.get(n, sp.Integer(0))
        return discretize.Section(
            tuple(get(f"{prefix}_b{i}") for i in range(section.order + 1)),
            (sp.Integer(1),) + tuple(get(f"{prefix}_a{i}") for i in range(1, section.order + 1)))

    e = error().xreplace({k: sym["k"]})
    y_pd, m_pd = discretize.df2t(symbolic("pd", pd), e, MEM_SYMBOLS[:pd.order])
    y_nut, m_nut = discretize.df2t(symbolic("nut", nut), phi, MEM_SYMBOLS[pd.order:])
    if len(m_pd) + len(m_nut) != len(MEM):
        raise AssertionError("memory layout does not match the sections' orders")
    return DiscreteLaw(pd, nut, coeffs, y_pd + y_nut, m_pd + m_nut)


def parameter_guards():
    """Range checks of ``bm_ctrl_validate`` (after the finiteness check): the
    ``controller`` rules of :mod:`derive.model.validity`, each returning
    ``BM_ERR_PARAM``."""
    return tuple(Guard(c, code, doc) for c, code, doc in
                 validity.guards(PARAM_SYMBOLS, ("controller",), code="BM_ERR_PARAM"))


def measurement_guards():
    """Range checks of ``bm_ctrl_step``'s samples (after the finiteness
    check): the ``measurement`` rules of :mod:`derive.model.validity`; a sample out
    of range is held like a non-finite one (``BM_ERR_RANGE``)."""
    return tuple(Guard(c, code, doc) for c, code, doc in
                 validity.guards([m for _, m, _ in MEASUREMENTS], ("measurement",)))


# --------------------------------------------------------------------------
# Printed views for the templates (all expression printing happens here,
# through the spacecraft-free printers of derive.codegen)
# --------------------------------------------------------------------------

def _names():
    ren = {p[1]: p[0] for p in PARAMS}
    ren.update({sym: n for n, sym, _ in MEASUREMENTS})
    return printers.rename_map(ren)


def _used(exprs):
    out = set()
    for e in exprs:
        out |= sp.sympify(e).free_symbols
    return out


def views(law=None):
    """Everything the controller's C, header, CasADi and README templates
    loop over, printed. Returns a dict (plain strings and lists)."""
    law = law or discrete_law()
    ren = _names()
    cond, pre, plain = network_tustin_constant()
    coef_exprs = [e for _, e in law.coefficients]
    init_block = printers.cse_block(coef_exprs, prefix="t")
    step_exprs = [law.step_output] + list(law.step_memory)
    step_block = printers.cse_block(step_exprs, prefix="t")
    guards = parameter_guards()
    mguards = measurement_guards()

    used_init = printers.used_symbols(init_block) | _used([cond, pre, plain])
    used_guard = _used([g.condition for g in guards])
    unpack_init = [(n, f"prm->{n}") for n, sym, _, _ in PARAMS if sym in used_init]
    unpack_guard = [(n, f"prm->{n}") for n, sym, _, _ in PARAMS if sym in used_guard]
    csyms = law.coefficient_symbols
    used_step = printers.used_symbols(step_block)
    unpack_coef = [(str(c), i) for i, c in enumerate(csyms) if c in used_step]
    unpack_mem = [(str(m), i) for i, m in enumerate(MEM_SYMBOLS) if m in used_step]

    def c(e):
        return printers.print_c(e, ren)

    def py(e):
        return printers.print_casadi(e, ren)

    c_view = dict(
        params=[(n, doc, unit) for n, _, doc, unit in PARAMS],
        param_names=list(PARAM_NAMES),
        finite_check=" || ".join(f"(isfinite(prm->{n}) == 0)" for n in PARAM_NAMES),
        unpack_guard=unpack_guard,
        guards=[(c(g.condition), g.code, g.doc) for g in guards],
        measurement_guards=[(c(g.condition), g.code, g.doc) for g in mguards],
        unpack_init=unpack_init,
        select=dict(name=str(c_nut), cond=c(cond), then=c(pre), other=c(plain),
                    doc="Tustin constant of the network: prewarped at omega_pw, or 2/dt"),
        init_temps=[(str(t), c(e)) for t, e in init_block.temps],
        init_assigns=[(f"coef[{i}]", c(e), name) for i, ((name, _), e) in
                      enumerate(zip(law.coefficients, init_block.outputs))],
        init_ops=init_block.op_count(),
        unpack_coef=unpack_coef, unpack_mem=unpack_mem,
        measurements=[(n, doc) for n, _, doc in MEASUREMENTS],
        step_temps=[(str(t), c(e)) for t, e in step_block.temps],
        step_output=c(step_block.outputs[0]),
        step_memory=[(f"mem_next[{i}]", c(e)) for i, e in enumerate(step_block.outputs[1:])],
        step_ops=step_block.op_count(),
        ncoef=len(csyms), nmem=len(MEM),
        coef_names=[n for n, _ in law.coefficients],
        mem_docs=[f"{n} ({doc})" for n, doc in MEM],
        prewarp_max=f"{PREWARP_MAX:g}",
    )
    cas_view = dict(
        nparam=len(PARAMS), ncoef=len(csyms), nmem=len(MEM),
        param_names=repr(list(PARAM_NAMES)), coef_names=repr([n for n, _ in law.coefficients]),
        mem_names=repr([n for n, _ in MEM]),
        unpack_init=[(n, i) for i, (n, sym, _, _) in enumerate(PARAMS) if sym in used_init],
        select=dict(name=str(c_nut), cond=py(cond), then=py(pre), other=py(plain)),
        init_temps=[(str(t), py(e)) for t, e in init_block.temps],
        init_outputs=", ".join(py(e) for e in init_block.outputs),
        init_ops=init_block.op_count(),
        unpack_coef=unpack_coef, unpack_mem=unpack_mem,
        step_temps=[(str(t), py(e)) for t, e in step_block.temps],
        step_output=py(step_block.outputs[0]),
        step_memory=", ".join(py(e) for e in step_block.outputs[1:]),
        step_ops=step_block.op_count(),
    )
    return dict(c=c_view, casadi=cas_view)


@dataclass(frozen=True)
class Rendered:
    """The controller's rendered pieces (see :func:`render`)."""
    header: str                  # block for the extra declarations of bias_momentum.h
    sources: Tuple[Tuple[str, str], ...]   # (file name under c/, text)
    casadi: str                  # section of casadi_model.py
    casadi_names: Tuple[str, ...]
    view: dict                   # the printed C view (for the README)


def render(env, common):
    """Render the controller's header block, C source and CasADi section
    with the jinja2 ``env``; ``common`` holds ``command`` and ``model_hash``."""
    v = views()
    header = env.get_template("c/controller.h.j2").render(ctl=v["c"], **common)
    source = env.get_template("c/controller.c.j2").render(ctl=v["c"], **common)
    cas = env.get_template("casadi/controller.py.j2").render(ctl=v["casadi"], **common)
    return Rendered(header.rstrip("\n"), (("bm_controller.c", source),), cas,
                    ("controller_coefficients", "controller_step"), v["c"])
