"""Typed data of the design tools: the plant, a design, the uncertainty box,
the simulation settings, and the base of the typed results.

* :class:`Plant` -- the spacecraft the loops act on: inertia (1) with
  ``I13 = -Ixz``, orbit rate, wheel momentum ``h`` and pivot angle ``eta``
  (2), the units, a name.
* :class:`Design` -- the gains of the combined law (25)-(27) + (37)-(38),
  ``h_dot = (KP + KD s)(theta + k phi) + K_nut s / ((1 + tau1 s)(1 + tau2 s)) phi``.
  A design as an array has the column order :data:`DESIGN_COLUMNS`, defined
  here once: :meth:`Design.to_array`, :meth:`Design.from_array` and, for
  populations of designs (``(S, 6)`` arrays), :func:`design_rows`,
  :func:`design_columns`, :func:`designs_of`.
* :class:`Uncertainty` -- the half-widths of the box ``tune`` takes its
  worst case over (:data:`UNCERTAINTY_KEYS`).
* :class:`SimSettings` -- initial rate and duration of the simulations.
* :class:`PivotLimits`, :class:`ControllerSettings`, :class:`WheelLimits` --
  the pivot's limits, the sampled flight law's ``dt, tau_d, hdot_max,
  omega_pw`` (``[controller]``) and the wheel's momentum limits.
* :class:`Record` -- base of the typed, frozen results (``AnalysisResult``
  of :mod:`derive.analysis.report.analyze`, ``TuneResult`` of
  :mod:`derive.analysis.design.tune`): ``to_json()`` gives the JSON object of the
  command's ``--json`` (a contract: its keys do not change), and read-only
  ``record["key"]`` access to it for code written against the dicts these
  records replace.

Validation (the rules of :mod:`derive.model.validity`) is done where a
spacecraft is read, in :mod:`derive.analysis.plant.config`; these classes only
hold values.
"""
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace

import numpy as np

from derive.errors import InputError

#: Column order of a design as an array (:meth:`Design.to_array`): the gains
#: of (27) ``KP, KD``, the roll weighting ``k`` of (25), the network (37)
#: ``K_nut, tau1, tau2``.
DESIGN_COLUMNS = ("kp", "kd", "k", "knut", "tau1", "tau2")

#: The index of each design column.
COLUMN = {n: i for i, n in enumerate(DESIGN_COLUMNS)}

#: The wheel-tilt gains of a design (beyond the paper; 0: the loop off), kept
#: out of :data:`DESIGN_COLUMNS`: ``eta_dot = K_tp phi + K_td phi'``
#: (:data:`derive.model.laws.TILT_GAIN_NAMES`).
TILT_COLUMNS = ("ktp", "ktd")

#: Defaults of the pivot's limits (:class:`PivotLimits`): the sampled law's
#: pivot rate limit (rad/s) and the pivot's travel about its nominal angle
#: (rad) for the simulation's hard stop.
DEFAULT_PIVOT = {"etadot_max": 1.0e-3, "eta_max": 0.1}

#: The plant values that carry numbers (``Plant`` also has ``name, units``
#: and the general model's :data:`PLANT_GENERAL`).
PLANT_VALUES = ("Ix", "Iy", "Iz", "Ixz", "omega_0", "h", "eta")

#: The general model's plant values (default: the paper's model, no torque):
#: the products of inertia ``Ixy, Iyz``, the gravity gradient on or off, the
#: constant body torque ``(Tx, Ty, Tz)`` and the inertially fixed torque given
#: in the orbit frame at ``t = 0``.
PLANT_GENERAL = ("Ixy", "Iyz", "gravity_gradient", "torque", "inertial_torque")

#: The uncertain plant values of the box, in the order of ``tune``'s corners.
UNCERTAIN = ("Ix", "Iy", "Iz", "Ixz", "h")

#: Default relative half-widths of the box (inertia 5 %, Ixz 20 %, h 10 %).
DEFAULT_UNCERTAINTY = {"Ix": 0.05, "Iy": 0.05, "Iz": 0.05, "Ixz": 0.20, "h": 0.10}

#: The products of inertia the box holds on the general model, with a
#: relative half-width (``Ixy``, ``Iyz``: corners ``value (1 +- w)``) or an
#: absolute one (``Ixy_absolute``, ``Iyz_absolute``: corners ``value +- w``,
#: inertia units); unset, :mod:`derive.analysis.design.tune_box` gives the default.
UNCERTAIN_PRODUCTS = ("Ixy", "Iyz")
UNCERTAIN_ABSOLUTE = tuple(f"{n}_absolute" for n in UNCERTAIN_PRODUCTS)
#: Every key of ``[uncertainty]``.
UNCERTAINTY_KEYS = UNCERTAIN + UNCERTAIN_PRODUCTS + UNCERTAIN_ABSOLUTE

#: Default initial body rate relative to the orbit frame (rad/s about yaw,
#: roll, pitch) and duration (s) of the simulations.
DEFAULT_SIMULATION = {"initial_rate": (1.0e-4, 0.0, 0.0), "duration": 3000.0}

#: Default length of the pointing section's nonlinear run, in orbits.
POINTING_ORBITS = 10


class _FieldMapping(Mapping):
    """Read-only mapping over a frozen dataclass's fields (``d["kp"]``,
    ``dict(d)``, ``**d``); equal to any mapping with the same items."""

    def __getitem__(self, name):
        if name not in self._names():
            raise KeyError(name)
        return getattr(self, name)

    def __iter__(self):
        return iter(self._names())

    def __len__(self):
        return len(self._names())

    def __hash__(self):
        return hash(tuple(self.items()))

    @classmethod
    def _names(cls):
        return tuple(f.name for f in fields(cls))

    def as_dict(self):
        """The fields as a plain ``dict`` (JSON-ready)."""
        return dict(self)


@dataclass(frozen=True)
class Plant:
    """The spacecraft the loops act on.

    Attributes
    ----------
    Ix, Iy, Iz, Ixz : float
        Inertia (1) of the whole spacecraft, rotor included (``I13 = -Ixz``),
        in ``units``.
    omega_0 : float
        Orbit rate (rad/s).
    h : float
        Wheel spin momentum (2), in ``units``.
    eta : float
        Pivot angle of the wheel (rad).
    units : str
        ``"in-lbf-s"`` or ``"SI"`` (:data:`derive.analysis.plant.config.UNITS`).
    name : str
        For display.
    Ixy, Iyz : float
        The other products of inertia of the full tensor
        ``[[Ix, -Ixy, -Ixz], [-Ixy, Iy, -Iyz], [-Ixz, -Iyz, Iz]]`` (0: the
        paper's (1)).
    gravity_gradient : bool
        The gravity-gradient torque ``3 omega_0^2 r x (I r)`` of a circular
        orbit on (``gg = 1``) or off (``gg = 0``, the paper's model).
    torque : tuple of 3 float
        Constant external body torque ``(Tx, Ty, Tz)`` (torque units).
    inertial_torque : tuple of 3 float
        An inertially fixed torque (solar pressure), its components in the
        orbit frame at ``t = 0`` (yaw, roll, pitch = orbit normal). Its
        in-plane part turns once per orbit in the orbit frame; its constant
        part is the orbit-normal component (:attr:`orbit_normal_torque`).
    """
    Ix: float
    Iy: float
    Iz: float
    Ixz: float
    omega_0: float
    h: float
    eta: float
    units: str = "in-lbf-s"
    name: str = ""
    Ixy: float = 0.0
    Iyz: float = 0.0
    gravity_gradient: bool = False
    torque: tuple = (0.0, 0.0, 0.0)
    inertial_torque: tuple = (0.0, 0.0, 0.0)

    @property
    def p(self):
        """Parameter vector ``[Ix, Iy, Iz, Ixz, omega_0]`` of the generated functions."""
        return [self.Ix, self.Iy, self.Iz, self.Ixz, self.omega_0]

    @property
    def gg(self):
        """The gravity-gradient scale of ``pf``: 1.0 when on, 0.0 when off."""
        return 1.0 if self.gravity_gradient else 0.0

    @property
    def pf(self):
        """Parameter vector ``[Ix, Iy, Iz, Ixy, Ixz, Iyz, omega_0, gg]`` of the
        general model's functions (``PF_NAMES``)."""
        return [self.Ix, self.Iy, self.Iz, self.Ixy, self.Ixz, self.Iyz, self.omega_0,
                self.gg]

    @property
    def general(self):
        """True when the plant needs the general model: gravity gradient on,
        or a product of inertia ``Ixy``, ``Iyz`` other than 0."""
        return bool(self.gravity_gradient or self.Ixy != 0 or self.Iyz != 0)

    @property
    def orbit_normal_torque(self):
        """The constant part, in the orbit frame, of the inertially fixed
        torque: its orbit-normal (pitch) component; the in-plane components
        turn at the orbit rate and average to zero over an orbit."""
        return float(self.inertial_torque[2])

    def values(self):
        """``{"Ix": .., ..., "eta": ..}`` (:data:`PLANT_VALUES`)."""
        return {n: getattr(self, n) for n in PLANT_VALUES}


@dataclass(frozen=True, eq=False)
class Design(_FieldMapping):
    """The gains of the combined law (25)-(27) + (37)-(38).

    ``K_nut = 0`` is the network-free law (31); ``k = 0`` the law (41).
    Also a read-only mapping ``{"kp": .., ..., "tau2": ..}`` of the six
    gains :data:`DESIGN_COLUMNS` (so ``simulate.simulate(sc, design)`` and
    ``**design`` work); the tilt gains are attributes only
    (:meth:`tilt_gains`), with defaults 0 so every design without them has
    the tilt loop off.

    Attributes
    ----------
    kp, kd : float
        ``KP`` (torque/rad), ``KD`` (torque s/rad) of (27).
    k : float
        Roll weighting of (25).
    knut : float
        Network gain ``K_nut`` of (37) (momentum/rad), either sign.
    tau1, tau2 : float
        Network time constants of (37) (s).
    ktp, ktd : float
        Wheel-tilt gains (beyond the paper), ``eta_dot = K_tp phi + K_td phi'``
        (:data:`TILT_COLUMNS`; ``K_tp`` in 1/s, ``K_td`` a pure number); 0:
        the tilt loop off.
    """
    kp: float
    kd: float
    k: float
    knut: float
    tau1: float
    tau2: float
    ktp: float = 0.0
    ktd: float = 0.0

    @classmethod
    def _names(cls):
        return DESIGN_COLUMNS

    def __eq__(self, other):
        same = Mapping.__eq__(self, other)
        if same is True and isinstance(other, Design):
            return self.tilt_gains() == other.tilt_gains()
        return same

    def __hash__(self):
        return hash((tuple(self.items()), tuple(self.tilt_gains().items())))

    def tilt_gains(self):
        """``{"ktp": .., "ktd": ..}`` (:data:`TILT_COLUMNS`)."""
        return {n: getattr(self, n) for n in TILT_COLUMNS}

    @property
    def tilt(self):
        """True when the wheel-tilt loop is on (a tilt gain other than 0)."""
        return any(getattr(self, n) != 0 for n in TILT_COLUMNS)

    def to_array(self):
        """The design as a ``(6,)`` float array in :data:`DESIGN_COLUMNS` order."""
        return np.array([getattr(self, n) for n in DESIGN_COLUMNS], float)

    @classmethod
    def from_array(cls, a):
        """The design of a ``(6,)`` array in :data:`DESIGN_COLUMNS` order."""
        v = np.asarray(a, float).reshape(-1)
        if v.size != len(DESIGN_COLUMNS):
            raise InputError(f"a design has {len(DESIGN_COLUMNS)} values "
                             f"({', '.join(DESIGN_COLUMNS)}), got {v.size}")
        return cls(*(float(x) for x in v))

    @classmethod
    def of(cls, d):
        """A :class:`Design` from a design, a mapping with the six names, or
        a sequence of six numbers in :data:`DESIGN_COLUMNS` order."""
        if isinstance(d, cls):
            return d
        if isinstance(d, Mapping):
            missing = [n for n in DESIGN_COLUMNS if n not in d]
            if missing:
                raise InputError(f"a design needs {', '.join(missing)}")
            return cls(*(float(d[n]) for n in DESIGN_COLUMNS),
                       **{n: float(d[n]) for n in TILT_COLUMNS if n in d})
        return cls.from_array(d)

    def replace(self, **gains):
        """A copy with the given gains replaced."""
        return replace(self, **gains)


def designs_of(designs):
    """An ``(S, 6)`` array (:data:`DESIGN_COLUMNS` order) of designs given as
    one :class:`Design`, a sequence of them (or of mappings), or an array-like
    of ``(6,)`` or ``(S, 6)`` numbers."""
    if isinstance(designs, Mapping):
        return Design.of(designs).to_array()[None, :]
    if not isinstance(designs, np.ndarray) and len(designs) and \
            isinstance(designs[0], Mapping):
        return np.array([Design.of(d).to_array() for d in designs]).reshape(-1, 6)
    D = np.atleast_2d(np.asarray(designs, float))
    if D.ndim != 2 or D.shape[1] != len(DESIGN_COLUMNS):
        raise InputError(f"designs must be rows of {len(DESIGN_COLUMNS)} values "
                         f"({', '.join(DESIGN_COLUMNS)}), got shape {D.shape}")
    return D


def design_rows(n=None, **columns):
    """The ``(S, 6)`` array of designs whose columns are ``columns`` (every
    name of :data:`DESIGN_COLUMNS`; scalars are broadcast to ``S`` rows,
    ``S`` from the array columns or ``n``)."""
    missing = [c for c in DESIGN_COLUMNS if c not in columns]
    extra = [c for c in columns if c not in COLUMN]
    if missing or extra:
        raise InputError(f"design columns are {', '.join(DESIGN_COLUMNS)}; missing "
                         f"{missing}, unknown {extra}")
    cols = [np.asarray(columns[c], float) for c in DESIGN_COLUMNS]
    S = max([c.size for c in cols if c.ndim] + [1 if n is None else n])
    return np.stack([np.broadcast_to(c, (S,)) for c in cols], axis=1)


def design_columns(D):
    """``{name: column (S,)}`` of an ``(S, 6)`` design array."""
    D = designs_of(D)
    return {n: D[:, i] for i, n in enumerate(DESIGN_COLUMNS)}


@dataclass(frozen=True, eq=False)
class Uncertainty(_FieldMapping):
    """Half-widths of the uncertainty box: relative (each in ``[0, 1)``,
    corners ``value (1 +- width)``) for every name of :data:`UNCERTAIN`, and
    for the products of :data:`UNCERTAIN_PRODUCTS` when set, or absolute
    (``Ixy_absolute``, ``Iyz_absolute``, inertia units, corners ``value +-
    width``); a product left unset (None) gets the default of
    :func:`derive.analysis.design.tune_box.box_widths`. Also a read-only
    mapping ``{"Ix": .., ..., "h": ..}`` of the five and of the products set."""
    Ix: float = DEFAULT_UNCERTAINTY["Ix"]
    Iy: float = DEFAULT_UNCERTAINTY["Iy"]
    Iz: float = DEFAULT_UNCERTAINTY["Iz"]
    Ixz: float = DEFAULT_UNCERTAINTY["Ixz"]
    h: float = DEFAULT_UNCERTAINTY["h"]
    Ixy: float = None
    Iyz: float = None
    Ixy_absolute: float = None
    Iyz_absolute: float = None

    def _names(self):
        return UNCERTAIN + tuple(n for n in UNCERTAIN_PRODUCTS + UNCERTAIN_ABSOLUTE
                                 if getattr(self, n) is not None)

    @classmethod
    def of(cls, u):
        """An :class:`Uncertainty` from one or from a mapping of some names
        (the others keep their defaults)."""
        if isinstance(u, cls):
            return u
        unknown = [n for n in u if n not in UNCERTAINTY_KEYS]
        if unknown:
            raise InputError(f"unknown uncertainty {unknown[0]!r}; accepted: "
                             f"{', '.join(UNCERTAINTY_KEYS)}")
        return cls(**{n: None if v is None else float(v) for n, v in u.items()})

    def widths(self):
        """The half-widths as a ``(5,)`` array in :data:`UNCERTAIN` order."""
        return np.array([getattr(self, n) for n in UNCERTAIN], float)


@dataclass(frozen=True)
class PivotLimits:
    """The limits of the wheel's pivot for the tilt loop (beyond the paper).

    Attributes
    ----------
    etadot_max : float
        Pivot rate limit of the sampled law (rad/s), ``bm_ctrl_params``'s
        ``etadot_max``.
    eta_max : float
        The pivot's travel (rad): the simulation holds
        ``|eta - eta_nominal| <= eta_max`` with a hard stop.
    """
    etadot_max: float = DEFAULT_PIVOT["etadot_max"]
    eta_max: float = DEFAULT_PIVOT["eta_max"]


@dataclass(frozen=True)
class ControllerSettings:
    """The sampled flight law's configuration (``[controller]``, the fields
    of ``bm_ctrl_params`` beside the gains); None: the computed default of
    :func:`derive.analysis.sim.simulate.sampling_parameters`.

    Attributes
    ----------
    dt : float or None
        Sample period (s).
    tau_d : float or None
        Derivative filter time constant (s).
    hdot_max : float or None
        Wheel torque limit (torque units): the sampled law clips its command
        at it; the continuous law too when it is given.
    omega_pw : float or None
        Prewarp frequency of the network (rad/s, 0: none).
    """
    dt: float = None
    tau_d: float = None
    hdot_max: float = None
    omega_pw: float = None

    def configured(self):
        """``{name: value}`` of the fields the file gave."""
        return {f.name: getattr(self, f.name) for f in fields(self)
                if getattr(self, f.name) is not None}


@dataclass(frozen=True)
class WheelLimits:
    """The wheel's momentum limits (``[wheel] h_min, h_max``, momentum
    units); None: no limit. A simulation holds ``h_min <= h <= h_max``: a
    command pushing past a limit gives a wheel rate 0 there
    (:func:`derive.analysis.sim.simulate.wheel_rate`)."""
    h_min: float = None
    h_max: float = None

    @property
    def limited(self):
        """True when a limit is given."""
        return self.h_min is not None or self.h_max is not None


@dataclass(frozen=True)
class SimSettings:
    """Initial condition and length of the simulations.

    Attributes
    ----------
    initial_rate : tuple of 3 float
        Body rate relative to the orbit frame at ``t = 0`` (rad/s about yaw,
        roll, pitch); the orbit rate is added by
        :func:`derive.analysis.sim.simulate.initial_state`.
    duration : float
        Seconds.
    pointing_duration : float or None
        Seconds of the nonlinear run of ``analyze``'s pointing section
        (``[environment] pointing_duration``); None: :data:`POINTING_ORBITS`
        orbits.
    """
    initial_rate: tuple = DEFAULT_SIMULATION["initial_rate"]
    duration: float = DEFAULT_SIMULATION["duration"]
    pointing_duration: float = None


def _json(v):
    """A field's JSON form: records by their ``to_json``, tuples as lists."""
    if hasattr(v, "to_json"):
        return v.to_json()
    if isinstance(v, tuple):
        return [_json(x) for x in v]
    return v


class Record:
    """Base of the typed results (frozen dataclasses): ``to_json()`` -- by
    default every field in order, records by their own ``to_json``, tuples
    as lists; a subclass whose JSON differs defines it -- and read-only
    ``record["key"]``, ``key in record``, ``set(record)`` on that JSON
    object (serialised once per record), for readers that index a record
    like a dict."""

    def to_json(self):
        """The JSON object of this record (a ``dict``)."""
        return {f.name: _json(getattr(self, f.name)) for f in fields(self)}

    def _view(self):
        """:meth:`to_json`, computed once per record (records are frozen), for
        the mapping access below."""
        if "_json_view" not in self.__dict__:
            object.__setattr__(self, "_json_view", self.to_json())
        return self.__dict__["_json_view"]

    def __getitem__(self, key):
        return self._view()[key]

    def __contains__(self, key):
        return key in self._view()

    def __iter__(self):
        return iter(self._view())

    def keys(self):
        """The keys of :meth:`to_json`."""
        return self._view().keys()

    def get(self, key, default=None):
        """``to_json().get(key, default)``."""
        return self._view().get(key, default)
