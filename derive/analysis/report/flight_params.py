"""The configuration the flight code flies: the ``bm_ctrl_params`` of a
design (the gains of (25)-(27), (37)-(38) and the tilt loop, and the sampled
law's ``dt, tau_d, hdot_max, omega_pw, etadot_max`` from ``[controller]`` or
their computed defaults, :func:`derive.analysis.sim.simulate.sampling_parameters`),
with the wheel's momentum limits; ``analyze`` reports it and ``analyze
--emit-params FILE.h`` writes it as the C99 initialiser
(:func:`derive.codegen.c_params.render_params`), so the flight code and the
analysis read one set of numbers.
"""
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from generated import casadi_model as cm

from derive.codegen import c_header, c_params
from derive.errors import InputError
from derive.analysis.plant.types import DEFAULT_PIVOT
from derive.analysis.sim import simulate

#: Where each parameter comes from when the file does not give it.
DEFAULTS = {"dt": "default: 1/20 of the loop's shortest period",
            "tau_d": "default: dt / 2",
            "hdot_max": "default: BM_TORQUE_MAX, no saturation",
            "omega_pw": "default: the open-loop nutation frequency",
            "etadot_max": "[controller] etadot_max (or [tilt] etadot_max), default "
                          f"{DEFAULT_PIVOT['etadot_max']!r} rad/s"}
#: The table of the file that holds each gain.
GAIN_TABLES = {"kp": "pd", "kd": "pd", "k": "pd", "knut": "nutation_network",
               "tau1": "nutation_network", "tau2": "nutation_network", "ktp": "tilt",
               "ktd": "tilt"}


@dataclass(frozen=True)
class FlightController:
    """The flight controller of a design: ``params`` (``{field: value}`` in
    the order of ``bm_ctrl_params``, ``CTRL_TILT_PARAM_NAMES``), the names
    the file's ``[controller]`` gave (``configured``, with ``etadot_max``
    when it is not the default; the others are defaults), the step to call (``bm_ctrl_step`` or ``bm_ctrl_step_tilt``),
    the wheel's momentum limits (None: none) and ``error`` (why the design
    cannot be flown as configured, else None)."""
    params: Optional[dict]
    configured: tuple
    step: str
    h_min: Optional[float] = None
    h_max: Optional[float] = None
    error: Optional[str] = None

    def to_json(self):
        return {"params": self.params, "configured": list(self.configured), "step": self.step,
                "h_min": self.h_min, "h_max": self.h_max, "error": self.error}




def flight_controller(sc, design=None):
    """The :class:`FlightController` of ``design`` (default ``sc``'s) on
    ``sc``; a parameter the flight code rejects, or a default that cannot
    be computed for these numbers, gives ``error``."""
    tilt = simulate.tilt_gains(sc, design)
    step = "bm_ctrl_step" if tilt is None else "bm_ctrl_step_tilt"
    configured = tuple(sc.controller.configured()) + (
        ("etadot_max",) if sc.etadot_max != DEFAULT_PIVOT["etadot_max"] else ())
    try:
        prm = simulate.sampling_parameters(sc, design)
        vals = simulate.tilt_parameters(sc, prm, tilt or {"ktp": 0.0, "ktd": 0.0})
        params, err = dict(zip(cm.CTRL_TILT_PARAM_NAMES, vals)), None
    except InputError as e:
        params, err = None, f"{sc.source}: [controller] {e}"
    except ValueError as e:             # a default of these numbers cannot be computed
        params, err = None, (f"{sc.source}: the default dt cannot be computed for this design "
                             f"({e}): give [controller] dt")
    return FlightController(params, configured, step, sc.h_min, sc.h_max, err)


def _units(ul):
    """The header's generic units (``[torque/rad]``) in the file's units."""
    return {"torque/rad": ul["kp"], "torque s/rad": ul["kd"], "torque": ul["torque"]}


def params_header(sc, path, design=None):
    """The text of ``path`` (a ``.h`` file): the ``bm_ctrl_params``
    initialiser of the design, the spacecraft and each value's source in
    comments, units in the file's ``units``.

    Raises
    ------
    InputError
        When the flight code would reject a parameter (:func:`flight_controller`).
    """
    from derive.analysis.plant.config import UNITS
    fc = flight_controller(sc, design)
    if fc.error:
        raise InputError(f"--emit-params: {fc.error}")
    ul = UNITS[sc.units]
    docs = c_header.field_comments("bm_ctrl_params")
    units = {n: _units(ul).get(docs[n][1], docs[n][1]) for n in fc.params}
    sources = {}
    for n in fc.params:
        origin = (f"[controller] {n}" if n in fc.configured else
                  f"[{GAIN_TABLES[n]}] {n}" if n in GAIN_TABLES else DEFAULTS[n])
        if GAIN_TABLES.get(n) == "tilt" and fc.params[n] == 0:
            origin += " (0: no tilt loop)"
        sources[n] = f"{docs[n][0]}; {origin}"
    lim = ", ".join(f"{n} {getattr(sc, n)!r} {ul['momentum']}" for n in ("h_min", "h_max")
                    if getattr(sc, n) is not None) or "none"
    pl = sc.plant
    lines = (f"Spacecraft: {pl.name} ({sc.source}), units {sc.units}.",
             f"Plant: Ix {pl.Ix!r}, Iy {pl.Iy!r}, Iz {pl.Iz!r}, Ixz {pl.Ixz!r}, "
             f"Ixy {pl.Ixy!r}, Iyz {pl.Iyz!r} {ul['inertia']}; omega_0 {pl.omega_0!r} rad/s; "
             f"h {pl.h!r} {ul['momentum']}; eta {pl.eta!r} rad; gravity gradient "
             f"{'on' if pl.gravity_gradient else 'off'}.",
             f"Wheel momentum limits (the ground check's, not in bm_ctrl_params): {lim}.",
             f"Step: {fc.step}.")
    return c_params.render_params(Path(path).name, fc.params, units, sources, lines,
                                  c_header.model_hash(), fc.step.endswith("_tilt"))


def format_lines(fc, ul):
    """The ``Flight controller`` lines of ``analyze``'s table."""
    L = ["", f"Flight controller (bm_ctrl_params; [controller] or its default), {fc.step}:"]
    if fc.error:
        return L + [f"  cannot be flown as configured: {fc.error}"]
    p = fc.params
    def tag(n):
        return "" if n in fc.configured else " (default)"
    L.append(f"  dt {p['dt']:.6g} s{tag('dt')}   tau_d {p['tau_d']:.6g} s{tag('tau_d')}   "
             f"hdot_max {p['hdot_max']:.6g} {ul['torque']}{tag('hdot_max')}")
    L.append(f"  omega_pw {p['omega_pw']:.6g} rad/s{tag('omega_pw')}   etadot_max "
             f"{p['etadot_max']:.6g} rad/s{tag('etadot_max')}")
    lim = "   ".join(f"{n} {v:g} {ul['momentum']}" for n, v in (("h_min", fc.h_min),
                                                              ("h_max", fc.h_max))
                     if v is not None)
    L.append(f"  wheel momentum limits: {lim or 'none'}")
    return L
