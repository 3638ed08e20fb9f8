"""The emitted functions of any law of the registry (:mod:`derive.model.registry`),
built from its descriptor alone:

* ``charpoly_<law>_full(pf, h, eta, <gains>) -> coeffs``: the closed-loop
  characteristic polynomial on the general linear model
  (:func:`derive.model.registry.closed_loop.charpoly_coefficients`, the ideal law);
* ``law_<law>_coefficients(<gains>, tau_d, dt) -> coef``: the Tustin
  coefficients of its sampled form (:func:`derive.model.registry.sampled.tustin`),
  computed once where the gains are set;
* ``law_<law>_step(coef, mem, y) -> u, mem_next``: one sample, straight-line code.

The specs are :class:`derive.codegen.spec.FunctionSpec`, emitted by the same
backends (C and CasADi) as every other function.
"""
import sympy as sp

from derive.codegen.spec import Arg, FunctionSpec, Guard, Out
from derive.emit.functions import _inputs, _scalar, table_guards
from derive.emit.functions_full import pf_arg
from derive.errors import ErrorCode
from derive.model.registry import closed_loop, sampled
from derive.model.symbols import dt, eta, h, tau_d

#: The unit of each input a law may drive.
DRIVE_UNITS = {"h_dot": "torque", "eta_dot": "rad/s", "Tx": "torque", "Ty": "torque",
               "Tz": "torque"}

#: The validity scopes of a law's characteristic polynomial (as for
#: ``charpoly_combined_full``) and of its sampled coefficients.
CHARPOLY_SCOPES = ("model_full", "wheel", "gains")
SAMPLED_SCOPES = ("controller",)


def _gain_args(law):
    return tuple(_scalar(g.symbol, g.name, f"{g.doc} [{g.unit}]") for g in law.gains)


def _gain_guards(law):
    """Each gain within its descriptor's range (``BM_ERR_PARAM``)."""
    return tuple(Guard(sp.And(sp.GreaterThan(g.symbol, g.lo), sp.LessThan(g.symbol, g.hi)),
                       ErrorCode.BM_ERR_PARAM, f"{g.name} in [{g.lo:g}, {g.hi:g}] {g.unit}")
                 for g in law.gains)


def _charpoly_unit(law):
    """The unit of the coefficients: ``torque^3 s^n``, one power of s less
    when the law drives the pivot rate (its row and its ``c = s den`` are
    per second)."""
    return ("coefficient of s^n: torque^3 s^(n-1)" if "eta_dot" in law.drives
            else "coefficient of s^n: torque^3 s^n")


def charpoly_spec(law, lin):
    """``charpoly_<law>_full``: the law closed around the general model."""
    coeffs = closed_loop.charpoly_coefficients(law, lin)
    args = (pf_arg(), _scalar(h, "h", "wheel angular momentum [torque s]"),
            _scalar(eta, "eta", "pivot angle about roll [rad]")) + _gain_args(law)
    return FunctionSpec(
        f"charpoly_{law.name}_full",
        f"Closed-loop characteristic polynomial of the law {law.name} ({law.title}) on the "
        f"general linear model (linear_model_full): the bordered determinant of "
        f"derive.model.registry.closed_loop. Degree {len(coeffs) - 1}.",
        args, (Out("coeffs", (len(coeffs), 1), tuple(coeffs),
                   f"coefficients, descending powers of s [{_charpoly_unit(law)}]"),),
        table_guards(_inputs(*args), CHARPOLY_SCOPES) + _gain_guards(law))


def coefficients_spec(law, form):
    """``law_<law>_coefficients``: the Tustin coefficients of ``form``
    (:class:`derive.model.registry.sampled.Sampled`) at the gains, ``tau_d`` and ``dt``."""
    args = _gain_args(law) + (
        _scalar(tau_d, "tau_d", "derivative filter time constant (0: none) [s]"),
        _scalar(dt, "dt", "sample period [s]"))
    lead = tuple(Guard(sp.StrictGreaterThan(sp.Abs(ld), 0), ErrorCode.BM_ERR_PARAM,
                       f"the Tustin denominator of {d} has a nonzero leading coefficient")
                 for d, ld in zip(form.drives, form.lead))
    exprs = form.coefficient_exprs()
    return FunctionSpec(
        f"law_{law.name}_coefficients",
        f"Tustin coefficients of the law {law.name} ({law.title}), sampled every dt, in "
        f"the order {', '.join(form.coefficient_names())}.",
        args, (Out("coef", (len(exprs), 1), exprs, "coefficients [-]"),),
        table_guards(_inputs(*args), SAMPLED_SCOPES) + _gain_guards(law) + lead)


def step_spec(law, form):
    """``law_<law>_step``: one sample of ``form`` (transposed direct form II)."""
    names = form.coefficient_names()
    c = tuple(sp.Symbol(f"c_{n}", real=True) for n in names)
    m = tuple(sp.Symbol(f"m_{i}", real=True) for i in range(form.memory))
    y = tuple(sp.Symbol(f"y_{n}", real=True) for n in form.measures)
    u, m_next = form.step_exprs(c, m, y)
    ins = (Arg("coef", c, f"coefficients (law_{law.name}_coefficients) [-]",
               element_names=names),
           Arg("mem", m, "memory, zero at start [-]",
               element_names=tuple(f"mem{i}" for i in range(len(m)))) if m else None,
           Arg("y", y, f"measurements [{', '.join(form.measures)}] [rad]",
               element_names=form.measures))
    units = sorted({DRIVE_UNITS[d] for d in form.drives})
    unit = units[0] if len(units) == 1 else ", ".join(
        f"{DRIVE_UNITS[d]} ({d})" for d in form.drives)
    outs = (Out("u", (len(u), 1), u, f"commands {', '.join(form.drives)} [{unit}]"),) + (
        (Out("mem_next", (len(m_next), 1), m_next, "memory after the step [-]"),) if m else ())
    return FunctionSpec(
        f"law_{law.name}_step", f"One sample of the law {law.name} ({law.title}): the "
        f"commands [{', '.join(form.drives)}] from the measurements and the memory.",
        tuple(a for a in ins if a is not None), outs)


def specs(law, lin):
    """The three FunctionSpecs of ``law`` on the general model ``lin``."""
    form = sampled.tustin(law)
    return [charpoly_spec(law, lin), coefficients_spec(law, form), step_spec(law, form)]
