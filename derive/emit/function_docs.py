"""The documentation of the generated CasADi functions, as data.

``generated/casadi_model.py`` carries a ``DOCS`` table (and ``describe(name)``
and each function's ``__doc__`` built from it) with, for every function, its
description and every input and output: name, shape, meaning and the unit of
each element. The text is taken from where the C header takes its comments:
the :class:`~derive.codegen.spec.FunctionSpec` of each model function
(:func:`derive.emit.functions.model_functions`: (3)-(6), (8)-(10), (19), (22),
(31), (41)) and the controller's tables (:data:`derive.emit.controller.PARAMS`,
``MEASUREMENTS``, ``MEM``: the law (25)-(27), (32), (37)-(38)); the element
units of ``p, x, u`` are those of :mod:`derive.model.symbols`.
"""
import pprint
import re

from derive.emit import controller
from derive.model.symbols import (P_NAMES, P_UNITS, PF_NAMES, PF_UNITS, U_NAMES, U_UNITS, X_NAMES,
                                  X_UNITS)

_ELEMENT_UNITS = {"p": dict(zip(P_NAMES, P_UNITS)), "x": dict(zip(X_NAMES, X_UNITS)),
                  "u": dict(zip(U_NAMES, U_UNITS)), "pf": dict(zip(PF_NAMES, PF_UNITS))}
_UNIT = re.compile(r"\[([^\[\]]+)\]\s*$")

#: Descriptions of the two controller functions (the C header describes
#: bm_ctrl_init and bm_ctrl_step, which compute the same).
CONTROLLER_DESCRIPTIONS = {
    "controller_coefficients": (
        "Coefficients of the discrete flight controller, what bm_ctrl_init computes: "
        "the PD law on pitch with weighted roll (25)-(27) and a derivative filter, "
        "hdot_cmd = (kp + kd s / (1 + tau_d s)) (theta - theta_ref + k phi) "
        "+ knut s / ((1 + tau1 s)(1 + tau2 s)) phi (the network (37)-(38)), each "
        "section discretised by Tustin's map (the network prewarped at omega_pw when "
        "omega_pw > 0). Parameters are not validated here (bm_ctrl_validate does)."),
    "controller_step": (
        "One step of the discrete flight controller, what bm_ctrl_step computes on a "
        "good sample: the difference equations (transposed direct form II) of the two "
        "sections, their sum clipped to +-hdot_max. Call it every dt seconds with "
        "samples taken at that instant; hold the command until the next call. "
        "hdot_cmd is the rate of the wheel's momentum: the body receives -hdot_cmd "
        "about pitch (13)."),
    "controller_tilt_coefficients": (
        "Coefficients of the discrete flight controller with the wheel-tilt section "
        "(beyond the paper), what bm_ctrl_init computes: those of controller_coefficients, "
        "then the tilt section etadot_cmd = (ktp + ktd s / (1 + tau_d s)) phi discretised "
        "by Tustin's map (2/dt, the PD section's filter). Parameters are not validated "
        "here (bm_ctrl_validate does)."),
    "controller_tilt_step": (
        "One step of the discrete flight controller with the wheel-tilt section, what "
        "bm_ctrl_step_tilt computes on a good sample: hdot_cmd as controller_step, and the "
        "pivot rate command etadot_cmd of the tilt section (transposed direct form II) "
        "clipped to +-etadot_max. The wheel's momentum tilted at etadot_cmd gives the yaw "
        "torque h etadot_cmd. Zero tilt gains: etadot_cmd = 0 and hdot_cmd is "
        "controller_step's."),
}


def _unit_of(doc):
    """The unit in the trailing ``[...]`` of a doc line, or ``None``."""
    m = _UNIT.search(doc)
    return m.group(1) if m else None


def _entry(name, shape, doc, elements):
    return {"name": name, "shape": tuple(shape), "doc": doc, "elements": tuple(elements)}


_Z_DOT = ("rad/s",) * 3 + ("rad/s^2",) * 3
_Z_UNITS = ("rad",) * 3 + ("rad/s",) * 3
#: The same for the tilt-state z_t = [z, delta_eta] (7 rows: the wheel-tilt loop).
_ZT_DOT = _Z_DOT + ("rad/s",)
_ZT_UNITS = _Z_UNITS + ("rad",)
#: ``numerator / denominator`` for the units that occur in A, B and x'.
_RATIO = {("rad/s", "rad"): "1/s", ("rad/s", "rad/s"): "-", ("rad/s^2", "rad"): "1/s^2",
          ("rad/s^2", "rad/s"): "1/s", ("rad/s", "torque"): "rad/(torque s)",
          ("rad/s^2", "torque"): "rad/(torque s^2)", ("rad", "s"): "rad/s",
          ("rad/s", "s"): "rad/s^2", ("torque s", "s"): "torque"}
_POLY = re.compile(r"coefficient of s\^n: (.+) s\^(?:n|\(n-(\d)\))")


def _power(base, n):
    return base if n == 0 else f"{base} s" if n == 1 else f"{base} s^{n}"


def _power_shifted(base, n):
    """``base s^n`` for any integer ``n`` (negative: ``base / s^-n``)."""
    if n >= 0:
        return _power(base, n)
    return f"{base}/s" if n == -1 else f"{base}/s^{-n}"


def _output_elements(o, spec):
    """(name, unit) of each element of output ``o`` (row-major)."""
    unit = _unit_of(o.doc)
    rows, cols = o.shape
    if o.name == "xdot":
        return [(n + "_dot", _RATIO[(u, "s")]) for n, u in zip(X_NAMES, X_UNITS)]
    zdot, zunits = (_ZT_DOT, _ZT_UNITS) if rows == len(_ZT_DOT) else (_Z_DOT, _Z_UNITS)
    if o.name in ("A", "B"):
        den = zunits if o.name == "A" else U_UNITS
        return [(f"{o.name}[{i},{j}]", _RATIO[(zdot[i], den[j])])
                for i in range(rows) for j in range(cols)]
    if o.name == "c":
        return [(f"c[{i}]", zdot[i]) for i in range(rows)]
    poly = _POLY.fullmatch(unit or "")
    if poly and cols > 1:       # one polynomial per row (disturbance numerators)
        return [(f"{o.name}[{i},{j}]", _power(poly.group(1), cols - 1 - j))
                for i in range(rows) for j in range(cols)]
    if poly:
        shift = int(poly.group(2) or 0)
        return [(f"{o.name}[{i}]", _power_shifted(poly.group(1), rows - 1 - i - shift))
                for i in range(rows)]
    return [(f"{o.name}[{i}]", unit) for i in range(o.size)]


def _model_entry(spec):
    ins = []
    for a in spec.inputs:
        if a.scalar:
            elements = [(a.name, _unit_of(a.doc))]
        else:
            units = _ELEMENT_UNITS.get(a.name)      # a law's vectors: the doc's unit
            elements = [(n, units[n] if units else _unit_of(a.doc)) for n in a.element_names]
        ins.append(_entry(a.name, (a.size, 1), a.doc, elements))
    outs = []
    for o in spec.outputs:
        outs.append(_entry(o.name, o.shape, o.doc, _output_elements(o, spec)))
    return {"description": spec.doc, "inputs": tuple(ins), "outputs": tuple(outs)}


def _coef_unit(name):
    """Unit of a controller coefficient: numerator coefficients map rad to
    torque, denominator coefficients and the roll weight are pure numbers."""
    return "torque/rad" if re.fullmatch(r"\w+_b\d+", name) else "-"


def _law_entries(fn, lists, table, coefs, mem, mem_unit, limits, pivot=False):
    """The entries of ``<fn>_coefficients`` and ``<fn>_step``: the parameters
    ``table`` (rows of :data:`derive.emit.controller.PARAMS`), the
    coefficients and memory ``(name, unit)``, the memory's unit in its doc,
    the saturation limits the step takes, and (``pivot``) the pivot rate
    command as a second result; ``lists`` prefixes the name lists."""
    params = [(n, unit) for n, _, _, unit in table]
    unit = dict(params)
    step_in = [_entry("coef", (len(coefs), 1), f"coefficients, {lists}_COEF_NAMES, from "
                      f"{fn}_coefficients [see elements]", coefs),
               _entry("mem", (len(mem), 1), f"filter memory, {lists}_MEM_NAMES (transposed "
                      f"direct form II; zeros at start) [{mem_unit}]", mem)]
    for n, _, doc in controller.MEASUREMENTS:
        step_in.append(_entry(n, (1, 1), doc, [(n, _unit_of(doc))]))
    for lim in limits:
        doc = next(d for n, _, d, _ in table if n == lim)
        step_in.append(_entry(lim, (1, 1), f"{doc} [{unit[lim]}]", [(lim, unit[lim])]))
    prm_doc = (f"the fields of bm_ctrl_params in order, {lists}_PARAM_NAMES: "
               + "; ".join(f"{n}: {doc} [{u}]" for n, _, doc, u in table))
    results = [_entry("hdot_cmd", (1, 1), "wheel momentum rate command, |hdot_cmd| <= "
                      "hdot_max; the body receives -hdot_cmd about pitch [torque]",
                      [("hdot_cmd", "torque")])]
    if pivot:
        results.append(_entry("etadot_cmd", (1, 1), "pivot rate command, |etadot_cmd| <= "
                              "etadot_max [rad/s]", [("etadot_cmd", "rad/s")]))
    results.append(_entry("mem_next", (len(mem), 1), "filter memory for the next step, "
                          f"{lists}_MEM_NAMES [{mem_unit}]", mem))
    return {
        f"{fn}_coefficients": {
            "description": CONTROLLER_DESCRIPTIONS[f"{fn}_coefficients"],
            "inputs": (_entry("prm", (len(params), 1), prm_doc, params),),
            "outputs": (_entry("coef", (len(coefs), 1),
                               f"coefficients, {lists}_COEF_NAMES, for {fn}_step "
                               "[see elements]", coefs),)},
        f"{fn}_step": {
            "description": CONTROLLER_DESCRIPTIONS[f"{fn}_step"],
            "inputs": tuple(step_in),
            "outputs": tuple(results)},
    }


def _tilt_entries():
    """The entries of ``controller_tilt_coefficients`` and
    ``controller_tilt_step``: the zero-tilt law's, the tilt section's
    parameters, coefficients (numerators 1/s: rad of roll to rad/s of pivot)
    and memory (rad/s) appended, the pivot rate command a second result."""
    law, tilt = controller.discrete_law(), controller.discrete_tilt_law()
    coefs = ([(n, _coef_unit(n)) for n, _ in law.coefficients]
             + [(n, "1/s" if _coef_unit(n) != "-" else "-") for n, _ in tilt.coefficients])
    mem = [(n, "torque") for n, _ in controller.MEM] + [(n, "rad/s") for n, _ in
                                                          controller.TILT_MEM]
    return _law_entries("controller_tilt", "CTRL_TILT", controller.ALL_PARAMS, coefs, mem,
                        "see elements", ("hdot_max", "etadot_max"), pivot=True)


def _controller_entries():
    """The entries of ``controller_coefficients`` and ``controller_step``
    (the zero-tilt law (25)-(27), (32), (37)-(38))."""
    law = controller.discrete_law()
    coefs = [(n, _coef_unit(n)) for n, _ in law.coefficients]
    mem = [(n, "torque") for n, _ in controller.MEM]
    return _law_entries("controller", "CTRL", controller.PARAMS, coefs, mem, "torque",
                        ("hdot_max",))


def casadi_docs(specs):
    """The documentation table of the CasADi functions.

    Parameters
    ----------
    specs : sequence of derive.codegen.spec.FunctionSpec
        The model functions, :func:`derive.emit.functions.model_functions`
        ((3)-(6), (8)-(10), (19), (22), (31), (41)).

    Returns
    -------
    dict
        ``{function name: {"description", "inputs", "outputs"}}`` for the
        model functions and the two controller functions ((25)-(27), (32),
        (37)-(38)); each input and output is ``{"name", "shape", "doc",
        "elements": ((name, unit), ...)}`` (row-major elements).

    Raises
    ------
    AssertionError
        When an element has no unit (a spec's doc lacks its ``[unit]``).
    """
    docs = {s.name: _model_entry(s) for s in specs}
    docs.update(_controller_entries())
    docs.update(_tilt_entries())
    for fn, entry in docs.items():
        for io in entry["inputs"] + entry["outputs"]:
            missing = [n for n, u in io["elements"] if not u]
            if missing:
                raise AssertionError(f"{fn}: no unit for {io['name']} {missing}")
    return docs


def literal(specs):
    """:func:`casadi_docs` as a Python literal for the CasADi template.

    Parameters
    ----------
    specs : sequence of derive.codegen.spec.FunctionSpec

    Returns
    -------
    str
        Deterministic (insertion order), so generated/ stays reproducible.
    """
    return pprint.pformat(casadi_docs(specs), width=96, sort_dicts=False)
