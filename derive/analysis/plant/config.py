"""Spacecraft and design description: a TOML file, validated.

A file states the inertia (1), the orbit rate (or the orbit), the wheel
momentum and pivot angle, the gains of (25)-(27) and (37)-(38), the units,
and optionally the uncertainty box for ``tune`` and the initial condition of
the simulations. The paper's values are the built-in default
(``derive/analysis/data/paper.toml``); ``si_example.toml`` is a second,
SI-unit example. Layout::

    name = "..."
    units = "in-lbf-s"          # or "SI"
    [inertia]   Ix, Iy, Iz, Ixz, Ixy, Iyz       in-lbf-s^2 | kg m^2 (Ixy, Iyz default 0)
    [orbit]     omega_0 (rad/s) | period (s) | altitude (km, circular Earth orbit)
    [wheel]     h (in-lbf-s | N m s), eta (rad),
                h_min, h_max   momentum limits of the wheel (optional; default none):
                               a simulation holds h_min <= h <= h_max (the wheel
                               rate is 0 while a command pushes past a limit)
    [pd]        kp, kd, k
    [nutation_network]  knut, tau1 (s), tau2 (s)
    [uncertainty]   Ix, Iy, Iz, Ixz, h          relative half-widths (optional),
                    Ixy, Iyz                    relative half-widths of the products,
                    Ixy_absolute, Iyz_absolute  or absolute ones (inertia units); the
                                                box holds them on the general model
                                                only (gravity gradient or a product)
    [simulation]    initial_rate = [wx, wy, wz] (rad/s), duration (s)  (optional)
    [environment]   gravity_gradient = true | false (default true: the physics),
                    torque = [Tx, Ty, Tz]            constant body torque (default 0),
                    inertial_torque = [Tx, Ty, Tz]   inertially fixed torque, in the
                                                     orbit frame at t = 0 (default 0),
                    or solar_torque = T (>= 0) with solar_direction = [x, y, z]:
                                                     the same as a magnitude and a
                                                     direction (orbit frame at t = 0),
                    pointing_duration (s)            analyze's nonlinear pointing run
                                                     (default 10 orbits)
                                                     (optional)
    [tilt]          ktp (1/s), ktd (-)   wheel-tilt gains, eta_dot = ktp phi + ktd phi'
                                         (beyond the paper; default 0: the loop off),
                    etadot_max (rad/s)   pivot rate limit of the sampled law (the key
                                         of [controller], read here too),
                    eta_max (rad)        pivot travel about eta (the simulation's stop)
                                         (optional)
    [controller]    the sampled flight law, the fields of bm_ctrl_params beside the gains
                    (optional; each absent key its computed default):
                    dt (s)               sample period (default 1/20 of the loop's
                                         shortest period),
                    tau_d (s)            derivative filter (default dt / 2),
                    hdot_max (torque)    wheel torque limit (default BM_TORQUE_MAX = 1e4:
                                         none; given, the continuous law clips too),
                    omega_pw (rad/s)     network prewarp (default the open-loop nutation
                                         frequency; 0: none),
                    etadot_max (rad/s)   pivot rate limit: this table owns it; the same
                                         key of [tilt] is accepted as the same value (a
                                         file giving both with different values is an error)

The products of inertia enter the full tensor
``[[Ix, -Ixy, -Ixz], [-Ixy, Iy, -Iyz], [-Ixz, -Iyz, Iz]]`` (the paper's
(1) at ``Ixy = Iyz = 0``). A file without ``gravity_gradient`` gets the
gravity gradient on; ``paper.toml`` states ``false`` (the paper's model, so
its numbers stay reproducible). Of the inertially fixed torque only its
constant part in the orbit frame -- the orbit-normal (pitch) component --
enters the trim (:mod:`derive.analysis.loops.trim`); its in-plane components turn
once per orbit in the orbit frame and average to zero.

The result is a :class:`Spacecraft`: the typed parts of
:mod:`derive.analysis.plant.types` (``Plant``, ``Design``, ``Uncertainty``,
``SimSettings``, ``PivotLimits``, ``ControllerSettings``, ``WheelLimits``)
and the file it came from, with every value of the file
also an attribute (``sc.Ix``, ``sc.kp``).

Every problem raises :class:`ConfigError` (a ``ValueError``) whose message
names the file and the field: unknown key, missing value, wrong type,
a value outside the rules of :mod:`derive.model.validity` (non-physical inertia,
a range, the network's time constants).
"""
import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from importlib import resources
from pathlib import Path

from derive.model import validity
from derive.errors import ConfigError
from derive.analysis.plant import types

#: Gravitational parameter of the Earth (km^3/s^2) and its equatorial radius
#: (km), for an orbit given by its altitude.
MU_EARTH_KM3_S2 = 398600.4418
R_EARTH_KM = 6378.137

UNITS = {
    "in-lbf-s": {"inertia": "in-lbf-s^2", "momentum": "in-lbf-s", "torque": "in-lbf",
                 "kp": "in-lbf/rad", "kd": "in-lbf-s/rad", "knut": "in-lbf-s/rad"},
    "SI": {"inertia": "kg m^2", "momentum": "N m s", "torque": "N m",
           "kp": "N m/rad", "kd": "N m s/rad", "knut": "N m s/rad"},
}

_SCHEMA = {
    "inertia": ("Ix", "Iy", "Iz", "Ixz", "Ixy", "Iyz"),
    "orbit": ("omega_0", "period", "altitude"),
    "wheel": ("h", "eta", "h_min", "h_max"),
    "pd": ("kp", "kd", "k"),
    "nutation_network": ("knut", "tau1", "tau2"),
    "uncertainty": types.UNCERTAINTY_KEYS,
    "simulation": ("initial_rate", "duration"),
    "environment": ("gravity_gradient", "torque", "inertial_torque", "solar_torque",
                    "solar_direction", "pointing_duration"),
    "tilt": ("ktp", "ktd", "etadot_max", "eta_max"),
    "controller": ("dt", "tau_d", "hdot_max", "omega_pw", "etadot_max"),
}
_TOP = ("name", "units")
#: Tables kept raw for the layer that owns them (``[montecarlo]``:
#: :mod:`derive.campaign.spec` validates it), as ``sc.montecarlo``.
_RAW_TABLES = ("montecarlo",)
_OPTIONAL_TABLES = ("uncertainty", "simulation", "environment", "tilt", "controller")
#: The optional wheel limits of the ``[wheel]`` table (:func:`_flight`).
_LIMIT_KEYS = ("h_min", "h_max")
#: Optional keys of the required tables, with their defaults.
_OPTIONAL_KEYS = {"Ixy": 0.0, "Iyz": 0.0}
#: Gravity gradient of a file without ``[environment] gravity_gradient``: on.
DEFAULT_GRAVITY_GRADIENT = True

#: Defaults of the optional tables (:mod:`derive.analysis.plant.types`).
DEFAULT_UNCERTAINTY = types.DEFAULT_UNCERTAINTY
DEFAULT_SIMULATION = types.DEFAULT_SIMULATION

#: The parts of a :class:`Spacecraft` and the flat names each one holds.
_PARTS = {"plant": (types.Plant, tuple(f.name for f in fields(types.Plant))),
          "design": (types.Design, types.DESIGN_COLUMNS + types.TILT_COLUMNS),
          "simulation": (types.SimSettings, tuple(f.name for f in fields(types.SimSettings))),
          "pivot": (types.PivotLimits, tuple(f.name for f in fields(types.PivotLimits))),
          "controller": (types.ControllerSettings,
                         tuple(f.name for f in fields(types.ControllerSettings))),
          "wheel_limits": (types.WheelLimits, _LIMIT_KEYS)}
#: Every flat name of a spacecraft (the fields of the file, ``sc.Ix`` ...).
FLAT_NAMES = tuple(n for _, names in _PARTS.values() for n in names) + ("uncertainty",)


@dataclass(frozen=True, init=False)
class Spacecraft:
    """A spacecraft and its design: the typed parts :class:`~types.Plant`,
    :class:`~types.Design`, :class:`~types.Uncertainty`,
    :class:`~types.SimSettings`, :class:`~types.PivotLimits`, the flight
    law's :class:`~types.ControllerSettings` and the wheel's
    :class:`~types.WheelLimits`, and where it was read from. Angles in rad,
    times in s, the rest in the consistent ``units`` (``"in-lbf-s"`` or
    ``"SI"``).

    Every value of the file is also an attribute (``sc.Ix``, ``sc.kp``,
    ``sc.duration`` ...: properties of the parts), and the constructor takes
    the parts, flat values, or both (flat values replace those of the parts
    given), so ``dataclasses.replace(sc, Ixz=0.0)`` works. Construction does
    not validate; :func:`load`, :func:`from_dict` and :meth:`with_overrides` do.
    """
    plant: types.Plant
    design: types.Design
    uncertainty: types.Uncertainty
    simulation: types.SimSettings
    source: str
    pivot: types.PivotLimits
    controller: types.ControllerSettings
    wheel_limits: types.WheelLimits
    montecarlo: dict = field(default=None, compare=False)   # raw [montecarlo], or None

    def __init__(self, plant=None, design=None, uncertainty=None, simulation=None,
                 source="built-in", pivot=None, controller=None, wheel_limits=None,
                 montecarlo=None, **flat):
        given = {"plant": plant, "design": design, "simulation": simulation, "pivot": pivot,
                 "controller": controller, "wheel_limits": wheel_limits}
        for part, (cls, names) in _PARTS.items():
            sub = {n: flat.pop(n) for n in names if n in flat}
            base = given[part]
            obj = cls(**sub) if base is None else replace(base, **sub) if sub else base
            object.__setattr__(self, part, obj)
        if flat:
            raise TypeError(f"Spacecraft got unknown field(s) {', '.join(flat)}")
        object.__setattr__(self, "uncertainty", types.Uncertainty.of(
            {} if uncertainty is None else uncertainty))
        object.__setattr__(self, "source", source)
        object.__setattr__(self, "montecarlo", montecarlo)

    # the flat names, delegated to the parts
    name = property(lambda self: self.plant.name)
    units = property(lambda self: self.plant.units)
    Ix = property(lambda self: self.plant.Ix)
    Iy = property(lambda self: self.plant.Iy)
    Iz = property(lambda self: self.plant.Iz)
    Ixz = property(lambda self: self.plant.Ixz)
    omega_0 = property(lambda self: self.plant.omega_0)
    h = property(lambda self: self.plant.h)
    eta = property(lambda self: self.plant.eta)
    Ixy = property(lambda self: self.plant.Ixy)
    Iyz = property(lambda self: self.plant.Iyz)
    gravity_gradient = property(lambda self: self.plant.gravity_gradient)
    torque = property(lambda self: self.plant.torque)
    inertial_torque = property(lambda self: self.plant.inertial_torque)
    kp = property(lambda self: self.design.kp)
    kd = property(lambda self: self.design.kd)
    k = property(lambda self: self.design.k)
    knut = property(lambda self: self.design.knut)
    tau1 = property(lambda self: self.design.tau1)
    tau2 = property(lambda self: self.design.tau2)
    ktp = property(lambda self: self.design.ktp)
    ktd = property(lambda self: self.design.ktd)
    etadot_max = property(lambda self: self.pivot.etadot_max)
    eta_max = property(lambda self: self.pivot.eta_max)
    initial_rate = property(lambda self: self.simulation.initial_rate)
    duration = property(lambda self: self.simulation.duration)
    pointing_duration = property(lambda self: self.simulation.pointing_duration)
    dt = property(lambda self: self.controller.dt)
    tau_d = property(lambda self: self.controller.tau_d)
    hdot_max = property(lambda self: self.controller.hdot_max)
    omega_pw = property(lambda self: self.controller.omega_pw)
    h_min = property(lambda self: self.wheel_limits.h_min)
    h_max = property(lambda self: self.wheel_limits.h_max)

    @property
    def p(self):
        """Parameter vector ``[Ix, Iy, Iz, Ixz, omega_0]``."""
        return self.plant.p

    @property
    def pf(self):
        """Parameter vector ``[Ix, Iy, Iz, Ixy, Ixz, Iyz, omega_0, gg]`` of the general model."""
        return self.plant.pf

    @property
    def general(self):
        """True when gravity gradient or a product ``Ixy``, ``Iyz`` is present."""
        return self.plant.general

    @property
    def unit_labels(self):
        """Labels of the units for display."""
        return UNITS[self.units]

    def values(self):
        """``{"Ix": .., ..., "tau2": ..}`` as :func:`derive.model.numeric.substitution` takes."""
        return {**self.plant.values(), **self.design.as_dict()}

    def gains(self):
        """The design: ``{"kp", "kd", "k", "knut", "tau1", "tau2"}``."""
        return self.design.as_dict()

    def with_overrides(self, **kw):
        """A validated copy with the given (non-None) fields replaced, e.g.
        command-line ``--kp``; ValueError naming the bad option. An
        ``uncertainty`` mapping replaces the half-widths it names."""
        kw = {n: v for n, v in kw.items() if v is not None}
        for n in kw:
            if n not in FLAT_NAMES:
                raise ConfigError(f"unknown parameter {n!r}")
        unc = {**self.uncertainty, **kw.pop("uncertainty", {})}
        out = Spacecraft(plant=self.plant, design=self.design, uncertainty=unc,
                         simulation=self.simulation, source=self.source, pivot=self.pivot,
                         controller=self.controller, wheel_limits=self.wheel_limits,
                         montecarlo=self.montecarlo, **{n: _number(f"--{n}", v) for n, v in kw.items()})
        validate(out, where="command line")
        return out


def _number(where, v):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(f"{where} must be a number, got {v!r}")
    v = float(v)
    if not math.isfinite(v):
        raise ConfigError(f"{where} must be finite, got {v!r}")
    return v


#: The file's table of each checked field (for messages).
_SECTION = {n: t for t, keys in _SCHEMA.items() if t != "uncertainty" for n in keys}
_SECTION["gg"] = "environment"

#: The torque rules of :mod:`derive.model.validity` (``|T| <= BM_TORQUE_MAX``)
#: by component.
_TORQUE_NAMES = ("Tx", "Ty", "Tz")


def _model_scopes(sc):
    """The validity scopes of ``sc``'s plant: the paper's (1) (``model``)
    without products ``Ixy, Iyz``; the full tensor (``model_full``) always."""
    if sc.Ixy == 0 and sc.Iyz == 0:
        return validity.DESIGN_SCOPES + ("model_full",)
    return tuple(s for s in validity.DESIGN_SCOPES if s != "model") + ("model_full",)


def _validate_torques(sc, pre):
    for field in ("torque", "inertial_torque"):
        for i, (n, v) in enumerate(zip(_TORQUE_NAMES, getattr(sc, field))):
            bad = validity.violations({n: v}, ("state",))
            if bad or not math.isfinite(v):
                raise ConfigError(f"{pre}[environment] {field}[{i}] = {v!r}: must be finite "
                                  f"and satisfy {bad[0].doc if bad else 'the torque range'}")


def _validate_tilt(sc, pre):
    """The ``[tilt]`` table: the ``controller`` rules of
    :mod:`derive.model.validity` on ``ktp, ktd, etadot_max`` (those of
    ``bm_ctrl_validate``), and the pivot's travel ``0 < eta_max`` within the
    rule of ``eta`` (``|eta| <= 1 rad``)."""
    vals = {n: getattr(sc, n) for n in ("ktp", "ktd", "etadot_max")}
    for n, v in {**vals, "eta_max": sc.eta_max}.items():
        if not math.isfinite(v):
            raise ConfigError(f"{pre}[tilt] {n} must be finite, got {v!r}")
    bad = validity.violations(vals, ("controller",))
    if bad:
        raise ConfigError(f"{pre}[tilt] {validity.message(bad[0], vals)}")
    bad = validity.violations({"eta": sc.eta_max}, ("wheel",))
    if not sc.eta_max > 0 or bad:
        rule = next(r for r in validity.rules("wheel") if r.name == "eta")
        raise ConfigError(f"{pre}[tilt] eta_max = {sc.eta_max!r}: must be > 0 and satisfy "
                          f"{rule.doc}")


def _validate_uncertainty(sc, pre):
    """The ``[uncertainty]`` table: relative half-widths in ``[0, 1)``, the
    absolute ones of the products finite and ``>= 0``; a product at most one
    of the two, a relative one only of a non-zero nominal (``0 (1 +- w)`` is
    0 whatever ``w``), and a non-zero one only on the general model (the
    paper's model, without gravity gradient and at ``Ixy = Iyz = 0``, has no
    products in its box)."""
    unc = sc.uncertainty
    for n, v in unc.items():
        if n in types.UNCERTAIN_ABSOLUTE:
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"{pre}[uncertainty] {n} must be an absolute half-width "
                                  f">= 0 ({UNITS[sc.units]['inertia']}), got {v!r}")
        elif not (0 <= v < 1):
            raise ConfigError(f"{pre}[uncertainty] {n} must be a relative half-width in "
                              f"[0, 1), got {v!r}")
    for n in types.UNCERTAIN_PRODUCTS:
        ab = f"{n}_absolute"
        if unc.get(n) is not None and unc.get(ab) is not None:
            raise ConfigError(f"{pre}[uncertainty] give {n} (relative) or {ab} (absolute), "
                              "not both")
        if (unc.get(n) or unc.get(ab)) and not sc.general:
            raise ConfigError(f"{pre}[uncertainty] {n if unc.get(n) else ab}: the box holds "
                              f"{n} on the general model only (gravity gradient on or a "
                              "product of inertia other than 0); this file is the paper's "
                              "model")
        if unc.get(n) and getattr(sc, n) == 0:
            raise ConfigError(f"{pre}[uncertainty] {n} = {unc[n]!r} is a relative half-width "
                              f"but the nominal {n} is 0, so it would make no corners: give "
                              f"the absolute half-width {ab} ({UNITS[sc.units]['inertia']})")
def _validate_flight(sc, pre):
    """The ``[controller]`` values given, with the design's gains, against
    the ``controller`` rules of :mod:`derive.model.validity` (those of
    ``bm_ctrl_validate``; a given ``dt`` without ``tau_d`` with its default
    ``dt / 2``), and the wheel limits: ``h_min < h < h_max``, each within
    the rule of ``h``."""
    given = sc.controller.configured()
    if given:
        vals = {**sc.gains(), **sc.design.tilt_gains(), "etadot_max": sc.etadot_max, **given}
        derived = {"tau_d": 0.5 * given["dt"]} if "dt" in given else {}
        for v in (vals, {**derived, **vals}):       # the given values first
            bad = validity.violations(v, ("controller",))
            if bad:
                raise ConfigError(f"{pre}[controller] {validity.message(bad[0], v)}")
    for n, side in (("h_min", -1.0), ("h_max", 1.0)):
        v = getattr(sc, n)
        if v is None:
            continue
        rule = next(r for r in validity.rules("wheel") if r.name == "h")
        if not (side * (v - sc.h) > 0) or validity.violations({"h": v}, ("wheel",)):
            raise ConfigError(f"{pre}[wheel] {n} = {v!r}: must be {'<' if side < 0 else '>'} "
                              f"h = {sc.h!r} and satisfy {rule.doc}")


def validate(sc, where=""):
    """Check a :class:`Spacecraft` against the design rules of
    :mod:`derive.model.validity` (the same table the C guards come from); raise
    ConfigError naming the field, its value and the accepted range."""
    pre = f"{where}: " if where else ""
    vals = {n: getattr(sc, n) for n in ("Ix", "Iy", "Iz", "Ixz", "Ixy", "Iyz", "omega_0", "h",
                                        "eta", "kp", "kd", "k", "knut", "tau1", "tau2",
                                        "duration")}
    for name, v in vals.items():
        if not math.isfinite(v):
            raise ConfigError(f"{pre}[{_SECTION[name]}] {name} must be finite, got {v!r}")
    vals["gg"] = sc.plant.gg
    bad = validity.violations(vals, _model_scopes(sc))
    if bad:
        first = bad[0].name.split(",")[0].strip()
        raise ConfigError(f"{pre}[{_SECTION[first]}] {validity.message(bad[0], vals)}")
    _validate_torques(sc, pre)
    _validate_tilt(sc, pre)
    _validate_flight(sc, pre)
    if sc.units not in UNITS:
        raise ConfigError(f"{pre}units must be one of {', '.join(UNITS)}, got {sc.units!r}")
    _validate_uncertainty(sc, pre)
    return sc


def _omega_from_orbit(tab, where):
    given = [n for n in ("omega_0", "period", "altitude") if n in tab]
    if len(given) != 1:
        raise ConfigError(f"{where}[orbit]: give exactly one of omega_0 (rad/s), "
                          f"period (s), altitude (km); got "
                          f"{', '.join(given) if given else 'none'}")
    n = given[0]
    v = _number(f"{where}[orbit] {n}", tab[n])
    if v <= 0:
        raise ConfigError(f"{where}[orbit] {n} must be > 0, got {v!r}")
    if n == "omega_0":
        return v
    if n == "period":
        return 2.0 * math.pi / v
    a = R_EARTH_KM + v
    return math.sqrt(MU_EARTH_KM3_S2 / a**3)


def _triple(where, v, what):
    """Three finite numbers (a TOML array) as a tuple of floats."""
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise ConfigError(f"{where} must be a list of 3 numbers ({what}), got {v!r}")
    return tuple(_number(f"{where}[{i}]", r) for i, r in enumerate(v))


def _solar(tab, where):
    """``solar_torque`` (magnitude, >= 0) times the unit vector of
    ``solar_direction`` (orbit frame at t = 0): an inertially fixed torque."""
    pre = f"{where}[environment] "
    if "solar_torque" not in tab or "solar_direction" not in tab:
        given = "solar_torque" if "solar_torque" in tab else "solar_direction"
        raise ConfigError(f"{pre}{given} needs solar_torque (magnitude) and solar_direction "
                          "([x, y, z], orbit frame at t = 0) together")
    if "inertial_torque" in tab:
        raise ConfigError(f"{pre}give inertial_torque or solar_torque with solar_direction, "
                          "not both")
    mag = _number(f"{pre}solar_torque", tab["solar_torque"])
    if mag < 0:
        raise ConfigError(f"{pre}solar_torque must be >= 0 (a magnitude), got {mag!r}")
    d = _triple(f"{pre}solar_direction", tab["solar_direction"],
                "direction x, y, z in the orbit frame at t = 0")
    norm = math.sqrt(sum(v * v for v in d))
    if not norm > 0:
        raise ConfigError(f"{pre}solar_direction must not be zero, got {list(d)!r}")
    return tuple(mag * v / norm + 0.0 for v in d)


def _environment(tab, where):
    """The ``[environment]`` table as the :class:`~types.Plant` fields
    ``gravity_gradient``, ``torque``, ``inertial_torque`` (given as such or
    as ``solar_torque`` with ``solar_direction``) and the
    ``pointing_duration`` of :class:`~types.SimSettings` (None when absent)."""
    gg = tab.get("gravity_gradient", DEFAULT_GRAVITY_GRADIENT)
    if not isinstance(gg, bool):
        raise ConfigError(f"{where}[environment] gravity_gradient must be true or false, "
                          f"got {gg!r}")
    zero = (0.0, 0.0, 0.0)
    if "solar_torque" in tab or "solar_direction" in tab:
        inertial = _solar(tab, where)
    else:
        inertial = _triple(f"{where}[environment] inertial_torque",
                           tab.get("inertial_torque", zero),
                           "inertially fixed torque in the orbit frame at t = 0")
    dur = tab.get("pointing_duration")
    if dur is not None:
        dur = _number(f"{where}[environment] pointing_duration", dur)
        if dur <= 0:
            raise ConfigError(f"{where}[environment] pointing_duration must be > 0 s, "
                              f"got {dur!r}")
    return {"gravity_gradient": gg,
            "torque": _triple(f"{where}[environment] torque", tab.get("torque", zero),
                              "constant body torque Tx, Ty, Tz"),
            "inertial_torque": inertial}, dur


def _keys_text(tname, keys):
    """What a required table holds, for the missing-table error: its required
    keys and, apart, the optional ones with their defaults (``[orbit]``:
    exactly one of its keys)."""
    if tname == "orbit":
        return f"exactly one of {', '.join(keys)}"
    req = [k for k in keys if k not in _OPTIONAL_KEYS]
    opt = [f"{k} = {_OPTIONAL_KEYS[k]:g}" for k in keys if k in _OPTIONAL_KEYS]
    return f"with {', '.join(req)}" + (f"; optional {', '.join(opt)}" if opt else "")


def _tables(data, where):
    """The tables of ``data``, each checked for unknown keys (an absent
    optional table is empty)."""
    if not isinstance(data, dict):
        raise ConfigError(f"{where}not a TOML table")
    for key in data:
        if key not in _TOP and key not in _SCHEMA and key not in _RAW_TABLES:
            raise ConfigError(f"{where}unknown key {key!r}; expected {', '.join(_TOP)} and "
                              f"tables [{'], ['.join((*_SCHEMA, *_RAW_TABLES))}]")
    tabs = {}
    for tname, keys in _SCHEMA.items():
        tab = data.get(tname)
        if tab is None:
            if tname in _OPTIONAL_TABLES:
                tabs[tname] = {}
                continue
            raise ConfigError(f"{where}missing table [{tname}] ({_keys_text(tname, keys)})")
        if not isinstance(tab, dict):
            raise ConfigError(f"{where}{tname} must be a table [{tname}]")
        for key in tab:
            if key not in keys:
                raise ConfigError(f"{where}unknown key {key!r} in [{tname}]; expected one of "
                                  f"{', '.join(keys)}")
        tabs[tname] = tab
    return tabs


def _values(tabs, where):
    """The numbers of the inertia, wheel and gain tables, and ``omega_0``."""
    vals = {}
    for tname in ("inertia", "wheel", "pd", "nutation_network"):
        for key in _SCHEMA[tname]:
            if key in _LIMIT_KEYS:
                continue
            if key not in tabs[tname]:
                if key in _OPTIONAL_KEYS:
                    vals[key] = _OPTIONAL_KEYS[key]
                    continue
                raise ConfigError(f"{where}missing value [{tname}] {key}")
            vals[key] = _number(f"{where}[{tname}] {key}", tabs[tname][key])
    vals["omega_0"] = _omega_from_orbit(tabs["orbit"], where)
    return vals


def _name_units(data, source, where):
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str):
        raise ConfigError(f"{where}name must be a string, got {name!r}")
    units = data.get("units")
    if units is None:
        raise ConfigError(f"{where}missing value units (one of {', '.join(UNITS)})")
    if units not in UNITS:
        raise ConfigError(f"{where}units must be one of {', '.join(UNITS)}, got {units!r}")
    return name, units


def _flight(tabs, where):
    """The flight controller's ``[controller]`` table and the wheel limits
    of ``[wheel]``: ``(ControllerSettings, WheelLimits, etadot_max or
    None)``; ``etadot_max`` from ``[controller]`` (its owner) or ``[tilt]``,
    a ConfigError when both give it with different values."""
    ctl = {n: _number(f"{where}[controller] {n}", v) for n, v in tabs["controller"].items()}
    lim = {n: _number(f"{where}[wheel] {n}", tabs["wheel"][n])
           for n in _LIMIT_KEYS if n in tabs["wheel"]}
    etadot = ctl.pop("etadot_max", None)
    if "etadot_max" in tabs["tilt"]:
        old = _number(f"{where}[tilt] etadot_max", tabs["tilt"]["etadot_max"])
        if etadot is not None and etadot != old:
            raise ConfigError(f"{where}[controller] etadot_max = {etadot!r} and [tilt] "
                              f"etadot_max = {old!r} differ: give it once, in [controller]")
        etadot = old
    return types.ControllerSettings(**ctl), types.WheelLimits(**lim), etadot


def from_dict(data, source="<dict>"):
    """Build and validate a :class:`Spacecraft` from parsed TOML ``data``."""
    where = f"{source}: "
    tabs = _tables(data, where)
    vals = _values(tabs, where)
    unc = dict(DEFAULT_UNCERTAINTY)
    for key, v in tabs["uncertainty"].items():
        unc[key] = _number(f"{where}[uncertainty] {key}", v)
    sim = tabs["simulation"]
    rate = _triple(f"{where}[simulation] initial_rate",
                   sim.get("initial_rate", DEFAULT_SIMULATION["initial_rate"]),
                   "rad/s about yaw, roll, pitch")
    env, pointing_duration = _environment(tabs["environment"], where)
    tilt = {n: _number(f"{where}[tilt] {n}", v) for n, v in tabs["tilt"].items()}
    ctl, limits, etadot = _flight(tabs, where)
    tilt.pop("etadot_max", None)
    if etadot is not None:
        tilt["etadot_max"] = etadot
    duration = _number(f"{where}[simulation] duration",
                       sim.get("duration", DEFAULT_SIMULATION["duration"]))
    name, units = _name_units(data, source, where)
    sc = Spacecraft(
        plant=types.Plant(**{n: vals[n] for n in types.PLANT_VALUES}, units=units, name=name,
                          Ixy=vals["Ixy"], Iyz=vals["Iyz"], **env),
        design=types.Design(**{n: vals[n] for n in types.DESIGN_COLUMNS},
                            **{n: tilt[n] for n in types.TILT_COLUMNS if n in tilt}),
        uncertainty=types.Uncertainty.of(unc),
        simulation=types.SimSettings(initial_rate=rate, duration=duration,
                                     pointing_duration=pointing_duration), source=source,
        pivot=types.PivotLimits(**{n: tilt[n] for n in ("etadot_max", "eta_max") if n in tilt}),
        controller=ctl, wheel_limits=limits, montecarlo=_raw(data, "montecarlo", where))
    return validate(sc, where=source)


def _raw(data, tname, where):
    """A table of :data:`_RAW_TABLES` as given (a dict), or None when absent."""
    tab = data.get(tname)
    if tab is not None and not isinstance(tab, dict):
        raise ConfigError(f"{where}{tname} must be a table [{tname}]")
    return tab


def load(path=None):
    """Load and validate a spacecraft file; ``None`` gives the paper's
    built-in values. Raises :class:`ConfigError` naming the file and field."""
    if path is None:
        return example("paper")
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"{p}: cannot read ({e.__class__.__name__}: {e})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{p}: not valid TOML: {e}") from None
    return from_dict(data, source=str(p))


#: The bundled spacecraft files (``derive/analysis/data/NAME.toml``).
EXAMPLES = ("paper", "si_example", "leo_small", "geo_solar")


def example_path(name):
    """Path-like of a bundled example (one of :data:`EXAMPLES`)."""
    if name not in EXAMPLES:
        raise ConfigError(f"unknown example {name!r}; bundled: {', '.join(EXAMPLES)}")
    return resources.files("derive.analysis") / "data" / f"{name}.toml"


def example(name="paper"):
    """A bundled example (one of :data:`EXAMPLES`; ``"paper"`` by default)."""
    res = example_path(name)
    data = tomllib.loads(res.read_text(encoding="utf-8"))
    label = "built-in paper values" if name == "paper" else f"built-in {name}"
    return from_dict(data, source=label)
