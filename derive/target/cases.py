"""Input cases of every emitted C function, read from the function list.

The list is the generated manifest :data:`generated.casadi_model.DOCS`
(each function's inputs with their element names and shapes, its outputs,
in prototype order), restricted to the functions the C header declares, so
a function added to :mod:`derive.emit.functions` is covered without a
change here. Values are per element name:

* typical: the paper's Table I spacecraft and design (``paper.toml``), small
  attitude angles and rates;
* worst: every angle of the validity table (an element bounded by a
  ``rad`` constant of :mod:`derive.model.validity`: ``psi, phi, theta`` by
  ``BM_ANGLE_MAX``, ``eta`` by ``BM_ETA_MAX``) at its bound, ``+`` and ``-``:
  the largest arguments libm's sine and cosine can receive, so the longest
  argument reduction (beyond the paper).

An element without a typical value gets the first of ``0.01, 0.5, 1`` times
a bound of its own rules that satisfies them (an error names it when none
does).
"""
import dataclasses
from dataclasses import dataclass
from typing import Tuple

import sympy as sp

from derive.analysis.plant import config
from derive.errors import ToolkitError
from derive.model import validity

#: The case names, in the order the harness runs them.
CASES = ("typical", "worst+", "worst-")

#: Typical attitude and rates [rad, rad/s], and wheel input [torque]: small
#: values inside the validity table (beyond the paper).
TYPICAL_STATE = {"psi": 0.01, "phi": 0.02, "theta": -0.03, "wx": 1.0e-4, "wy": -2.0e-5,
                 "wz_offset": 3.0e-5, "h_dot": 0.1, "eta_dot": 0.0, "Tx": 1.0e-3,
                 "Ty": -2.0e-3, "Tz": 0.5e-3, "gg": 1.0}


def typical_values(sc=None):
    """``{element name: value}`` of a typical call (Table I and the paper's
    design; the body rate ``wz`` is the orbit rate plus a small offset)."""
    sc = sc or config.load(config.example_path("paper"))
    pl, de = sc.plant, sc.design
    v = {n: float(getattr(pl, n)) for n in ("Ix", "Iy", "Iz", "Ixz", "Ixy", "Iyz", "omega_0",
                                            "h", "eta")}
    v.update({n: float(de[n]) for n in ("kp", "kd", "k", "knut", "tau1", "tau2")})
    v.update({k: val for k, val in TYPICAL_STATE.items() if k != "wz_offset"})
    v["wz"] = v["omega_0"] + TYPICAL_STATE["wz_offset"]
    return v


def _own_rules(sym):
    return [r for r in validity.RULES if r.symbols == {sym}]


def angle_bound(name):
    """The bound of ``|name| <= C`` when ``C`` is an angle constant of the
    validity table (unit ``rad``), else None."""
    sym = validity.SYMBOLS.get(name)
    if sym is None:
        return None
    for r in _own_rules(sym):
        c = r.condition
        if isinstance(c, sp.LessThan) and c.lhs == sp.Abs(sym):
            const = next((k for k in validity.CONSTANTS if k.symbol == c.rhs), None)
            if const is not None and const.unit == "rad":
                return const.value
    return None


def fallback_value(name, where):
    """A value inside the validity table for an element without a typical one."""
    sym = validity.SYMBOLS.get(name)
    rules = _own_rules(sym) if sym is not None else []
    bounds = [k.value for r in rules for k in validity.CONSTANTS
              if k.symbol in r.condition.free_symbols]
    for b in bounds:
        for f in (0.01, 0.5, 1.0):
            if all(bool(r.numeric().subs(sym, f * b)) for r in rules):
                return f * b
    raise ToolkitError(f"target: no typical value for input {name!r} of {where}: add it to "
                       "derive.target.cases.typical_values")


@dataclass(frozen=True)
class Input:
    """One argument of a call: ``values[case]`` is the list of its elements."""
    name: str
    array: bool
    n: int
    values: Tuple[Tuple[float, ...], ...]


@dataclass(frozen=True)
class Output:
    name: str
    n: int


@dataclass(frozen=True)
class Function:
    """A C function (``bm_dynamics``) with its inputs per case and outputs."""
    name: str
    inputs: Tuple[Input, ...]
    outputs: Tuple[Output, ...]


def _case_value(name, case, typical, where):
    if case != "typical":
        bound = angle_bound(name)
        if bound is not None:
            return bound if case == "worst+" else -bound
    if name in typical:
        return typical[name]
    return fallback_value(name, where)


def functions(docs, declared, prefix="bm_", typical=None):
    """The :class:`Function` of every entry of ``docs`` (the manifest
    ``DOCS``) whose C name (``prefix + name``) is in ``declared``."""
    typical = typical or typical_values()
    out = []
    for name, d in docs.items():
        cname = prefix + name
        if cname not in declared:
            continue
        ins = []
        for a in d["inputs"]:
            n = a["shape"][0] * a["shape"][1]
            vals = tuple(tuple(_case_value(e, case, typical, cname) for e, _ in a["elements"])
                         for case in CASES)
            ins.append(Input(a["name"], tuple(a["shape"]) != (1, 1), n, vals))
        outs = tuple(Output(o["name"], o["shape"][0] * o["shape"][1]) for o in d["outputs"])
        out.append(Function(cname, tuple(ins), outs))
    return out


#: The closed loop of the flight controller: sample period [s], steps, the
#: initial pitch and roll [rad], and the roll recurrence
#: phi[k+1] = a1 phi[k] - a2 phi[k-1] (a lightly damped oscillation).
LOOP = {"dt": 0.5, "steps": 300, "theta0": 0.02, "phi0": 0.01, "a1": 1.98, "a2": 0.985}

#: Controller parameters beyond the paper's gains (``bm_ctrl_params``).
CTRL_EXTRA = {"tau_d": 1.0, "hdot_max": 0.5, "omega_pw": 0.0}


def ctrl_params(names, typical=None, tilt=None):
    """``(field, value)`` of ``bm_ctrl_params`` for the closed loop: the
    paper's gains with the roll weight's sign that damps nutation for
    Table I (positive, as ``analyze`` computes), no prewarping (so the
    controller needs no libm call and must agree bit for bit). ``tilt``
    (``{"ktp", "ktd", "etadot_max"}``, e.g. :func:`tilt_gains`) adds the
    wheel-tilt section (beyond the paper); its fields are 0 without it."""
    typical = typical or typical_values()
    vals = dict(typical, k=abs(typical["k"]), dt=LOOP["dt"], **CTRL_EXTRA, **(tilt or {}))
    return [(n, vals[n] if n in vals else fallback_value(n, "bm_ctrl_params")) for n in names]


def loop_design(sc=None):
    """The closed loop's combined law as a :class:`~derive.analysis.plant.types.Design`
    (the paper's gains, the roll weight's damping sign; tilt gains 0)."""
    sc = sc or config.load(config.example_path("paper"))
    return dataclasses.replace(sc.design, k=abs(sc.design.k), ktp=0.0, ktd=0.0)


def tilt_gains(sc=None):
    """The tilt loop's gains of the target's second closed loop (beyond the
    paper): ``{"ktp", "ktd", "etadot_max", "margin"}``, the gains
    :func:`derive.analysis.loops.tilt.choose` computes for Table I and
    :func:`loop_design` (the largest orbit-pair damping with every root in
    the left half-plane, also at ``margin`` times the gains) and the
    project's default pivot rate limit. An error when the search finds no
    stable design."""
    from derive.analysis.loops import tilt
    from derive.analysis.plant.types import PivotLimits
    sc = sc or config.load(config.example_path("paper"))
    ch = tilt.choose(sc.plant, loop_design(sc))
    if not ch.with_tilt.stable or (ch.ktp == 0.0 and ch.ktd == 0.0):
        raise ToolkitError("target: tilt.choose found no stable tilt design for the closed loop")
    return {"ktp": float(ch.ktp), "ktd": float(ch.ktd), "etadot_max": PivotLimits().etadot_max,
            "margin": float(ch.margin)}
